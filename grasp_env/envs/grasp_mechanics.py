"""The env's one call into the grasp mechanics: ``mechanics.assess`` of the contacts, cached.

The step's :class:`~grasp_env.envs.features.ContactSet` becomes a
:class:`~grasp_env.mechanics.Grasp` about the object's com, and
:func:`grasp_env.mechanics.assess` gives the Ferrari-Canny epsilon (force closure = epsilon > 0),
the minimum-grip LP for the object's weight and the tendon tensions that LP's contact forces
need (:class:`~grasp_env.mechanics.statics.TendonStatics`, springs included; with no feasible
grip, the tension that holds the current posture). Everything is recomputed only
when the set of touching hand geoms (or the contact count) changes or a contact moved more
than :data:`CACHE_POS_TOL` (normal more than :data:`CACHE_NORMAL_TOL`) in the object frame
since the last evaluation; otherwise the cached values are returned.

This is the only place the env calls mechanics; the scripted agent calls the same ``assess``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env.envs.features import ContactSet
from grasp_env.mechanics import assess
from grasp_env.mechanics.statics import TendonStatics

__all__ = ["CACHE_NORMAL_TOL", "CACHE_POS_TOL", "CONE_EDGES", "GraspMechanics", "GraspMetrics"]

#: Contact movement in the object frame (m) below which the cached result is reused.
CACHE_POS_TOL = 1e-3
#: Change of a contact normal, max-norm of the difference (about 1.1 degrees).
CACHE_NORMAL_TOL = 0.02
#: Friction-cone edges per contact for epsilon.
CONE_EDGES = 8


@dataclass(frozen=True)
class GraspMetrics:
    """Mechanics of one contact set: epsilon, force closure, whether the weight can be carried,
    the least total normal force that carries it (inf if none) and T_needed (N, summed)."""

    epsilon: float = 0.0
    force_closure: bool = False
    grip_feasible: bool = False
    min_grip_force: float = math.inf
    tension_needed: float = 0.0


class GraspMechanics:
    """Cached mechanics for one scene (tendon statics prepared once from the model)."""

    def __init__(self, model: mujoco.MjModel, tendons: np.ndarray, hand_dof: np.ndarray,
                 hand_qpos: np.ndarray) -> None:
        self._statics = TendonStatics(model, tendons, hand_dof)
        if not np.array_equal(self._statics.qpos_ids, hand_qpos):
            raise ValueError(f"hand_qpos {hand_qpos} are not the qpos of hand_dof {hand_dof}")
        if self._statics.compiled_unsupported is not None:  # the env needs the fast route
            raise ValueError(self._statics.compiled_unsupported)
        self._geom_body = model.geom_bodyid.copy()
        self.reset()

    def reset(self) -> GraspMetrics:
        """Forget the cache (a new episode); returns the metrics of no contact."""
        self._key: tuple[int, ...] | None = None
        self._local: tuple[np.ndarray, np.ndarray] | None = None
        self.metrics = GraspMetrics()
        return self.metrics

    def evaluate(self, data: mujoco.MjData, contacts: ContactSet,
                 com: np.ndarray, p_local: np.ndarray, n_local: np.ndarray,
                 weight_force: np.ndarray, torque_scale: float) -> GraspMetrics:
        """The metrics of ``contacts`` (world frame) carrying ``weight_force`` (3,) at ``com``.

        ``p_local``/``n_local``: the contact points (about the com) and normals in the object
        frame (the cache key); ``torque_scale``: length (m) dividing torques in epsilon.
        """
        cs = contacts
        key = cs.signature() + (cs.count,)
        if key == self._key and self._local is not None:
            p0, n0 = self._local
            if (np.abs(p_local - p0).max(initial=0.0) <= CACHE_POS_TOL
                    and np.abs(n_local - n0).max(initial=0.0) <= CACHE_NORMAL_TOL):
                return self.metrics
        self._key, self._local = key, (p_local, n_local)
        grasp = cs.as_grasp(com, torque_scale)
        load = np.zeros(6)
        load[:3] = weight_force
        quality = assess(grasp, load, num_edges=CONE_EDGES, statics=self._statics, data=data,
                         bodies=self._geom_body[cs.hand_geoms])
        self.metrics = GraspMetrics(
            epsilon=quality.epsilon, force_closure=quality.force_closure,
            grip_feasible=quality.grip_feasible, min_grip_force=quality.grip_total,
            tension_needed=float(quality.tensions.sum()))
        return self.metrics
