"""The env's one call into the grasp mechanics: epsilon, minimum grip and T_needed, cached.

Given the step's :class:`~grasp_env.envs.features.ContactSet` this computes the Ferrari-Canny
epsilon (force closure = epsilon > 0), the minimum-grip LP for the object's weight and the
tendon tensions that LP's contact forces need (tendon statics, springs included; with no
feasible grip, the tension that holds the current posture). Everything is recomputed only
when the set of touching hand geoms (or the contact count) changes or a contact moved more
than :data:`CACHE_POS_TOL` (normal more than :data:`CACHE_NORMAL_TOL`) in the object frame
since the last evaluation; otherwise the cached values are returned.

This is the only place the env calls mechanics, so moving it to ``mechanics.assess`` is local.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env.envs.fast_grip import min_total_normal_force, primitive_wrenches
from grasp_env.envs.features import ContactSet
from grasp_env.envs.tendon_statics import FixedTendonStatics
from grasp_env.mechanics import epsilon_from_wrenches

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
        self._statics = FixedTendonStatics(model, tendons, hand_dof, hand_qpos)
        self._geom_body = model.geom_bodyid.copy()
        self.reset()

    def reset(self) -> GraspMetrics:
        """Forget the cache (a new episode); returns the metrics of no contact."""
        self._key: tuple[int, ...] | None = None
        self._local: tuple[np.ndarray, np.ndarray] | None = None
        self.metrics = GraspMetrics()
        return self.metrics

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData, contacts: ContactSet,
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
        soft = cs.contact_model == "soft"
        # Point contacts at <= 2 distinct points cannot resist a torque about the line
        # through them (rank < 6), so epsilon is exactly 0 without building a hull.
        if cs.count >= 3 or (soft and cs.count == 2):
            w = primitive_wrenches(cs.positions, cs.normals, cs.mu, com, CONE_EDGES,
                                   torque_scale, soft=soft, torsion=cs.torsion)
            epsilon = float(epsilon_from_wrenches(w))
        else:
            epsilon = 0.0
        load = np.zeros(6)
        load[:3] = weight_force
        if cs.count:
            ok, normal, forces = min_total_normal_force(cs.positions, cs.normals, cs.mu, com,
                                                        load)
        else:
            ok, normal, forces = False, np.zeros(0), np.zeros((0, 3))
        if not ok:  # nothing to hold: the tension that keeps the current posture
            forces = np.zeros((cs.count, 3))
        bodies = self._geom_body[cs.hand_geoms]
        t_needed = float(self._statics.tensions(model, data, bodies, cs.positions,
                                                forces).sum())
        self.metrics = GraspMetrics(
            epsilon=epsilon, force_closure=epsilon > 0.0, grip_feasible=bool(ok),
            min_grip_force=float(normal.sum()) if ok else math.inf, tension_needed=t_needed)
        return self.metrics
