"""The env's one call into the grasp mechanics: ``mechanics.assess`` of the contacts, cached.

The step's :class:`~grasp_env.envs.features.ContactSet` becomes a
:class:`~grasp_env.mechanics.Grasp` about the object's com, and
:func:`grasp_env.mechanics.assess` gives the Ferrari-Canny epsilon (force closure = epsilon > 0),
the minimum-grip LP for the object's weight and the tendon tensions that LP's contact forces
need (:class:`~grasp_env.mechanics.statics.TendonStatics`, springs included; with no feasible
grip, the tension that holds the current posture), all through
:func:`~grasp_env.mechanics.assess.assess_contacts` (``assess`` on the raw contact arrays in
one compiled pass, the same figures bit for bit). Everything is recomputed only
when the set of touching hand geoms (or the contact count) changes or a contact moved more
than :data:`CACHE_POS_TOL` (normal more than :data:`CACHE_NORMAL_TOL`) in the object frame
since the last evaluation; otherwise the cached values are returned.
:class:`MechanicsShortcuts` (env arguments ``cone_edges``, ``cache_pos_tol``,
``cache_normal_tol``, ``mechanics_every``; v0: none taken) trades exactness for speed: fewer
cone edges, a looser cache, or the last figures kept for up to N steps while the contact set
(touching geoms and count) lasts, however far the contacts move
(docs/performance.md, "Mechanics shortcuts on the lift tasks", measures each).

:meth:`GraspMechanics.applied` grades the contact forces the hand applies at this step
(``mechanics.load_margin`` and ``mechanics.friction_margin``, compiled in one pass by
``mechanics.applied_margins``); the forces change every step, so they are not cached.

:func:`assess_hand_contacts` is the one assembly of "hand contacts -> load -> assess" that the
env, the scripted agents and the probes share (compiled for the env's step, the numpy
reference for the agents).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numba
import numpy as np

from grasp_env.envs.features import ContactSet
from grasp_env.mechanics import applied_compiled, applied_margins, assess
from grasp_env.mechanics.assess import GraspQuality, assess_contacts
from grasp_env.mechanics.statics import TendonStatics

__all__ = ["CACHE_NORMAL_TOL", "CACHE_POS_TOL", "CONE_EDGES", "EXACT", "NO_CONTACT_FORCES",
           "AppliedMetrics", "GraspMechanics", "GraspMetrics", "MechanicsShortcuts",
           "NoTendonStatics", "assess_hand_contacts", "within"]

#: Contact movement in the object frame (m) below which the cached result is reused.
CACHE_POS_TOL = 1e-3
#: Change of a contact normal, max-norm of the difference (about 1.1 degrees).
CACHE_NORMAL_TOL = 0.02
#: Friction-cone edges per contact for epsilon.
CONE_EDGES = 8


@dataclass(frozen=True)
class MechanicsShortcuts:
    """How exactly the env's step evaluates the mechanics; the defaults are v0's (exact up
    to the cache of :data:`CACHE_POS_TOL` / :data:`CACHE_NORMAL_TOL`).

    ``cone_edges``: friction-cone edges per contact for epsilon and the grip LP (fewer:
    cheaper, a smaller epsilon); ``cache_pos_tol`` (m) / ``cache_normal_tol``: how far the
    contacts may move in the object frame before the figures are recomputed;
    ``mechanics_every`` N: the last evaluation's figures stand for the next N - 1 steps
    while the contact set (touching hand geoms and contact count) is the same, however far
    the contacts move; from the N-th step on, the tolerances decide again."""

    cone_edges: int = CONE_EDGES
    cache_pos_tol: float = CACHE_POS_TOL
    cache_normal_tol: float = CACHE_NORMAL_TOL
    mechanics_every: int = 1


#: No shortcut: v0's mechanics.
EXACT = MechanicsShortcuts()


@dataclass(frozen=True)
class GraspMetrics:
    """Mechanics of one contact set: epsilon, force closure, whether the weight can be carried,
    the least total normal force that carries it (inf if none) and T_needed (N, summed)."""

    epsilon: float = 0.0
    force_closure: bool = False
    grip_feasible: bool = False
    min_grip_force: float = math.inf
    tension_needed: float = 0.0


@dataclass(frozen=True)
class AppliedMetrics:
    """Qualities of the applied contact forces: spare friction along the weight (in weights)
    and the unused share of the contacts' friction (``grasp_env.mechanics.applied``)."""

    load_margin: float
    friction_margin: float


#: What the two qualities are with no contact (-1: nothing carries the load; 0: no friction).
NO_CONTACT_FORCES = AppliedMetrics(load_margin=-1.0, friction_margin=0.0)


class NoTendonStatics:
    """The statics of a hand whose tendons are not modelled (any MuJoCo hand): no tendons,
    so no tensions. It stands in for :class:`TendonStatics` where ``mechanics.assess`` and
    ``assess_contacts`` take one, so that the compiled one-pass route serves such hands too
    (its epsilon and grip do not depend on the statics)."""

    compiled_unsupported = None

    def __init__(self, model: mujoco.MjModel) -> None:
        none_int, none_float = np.zeros(0, dtype=np.int64), np.zeros(0)
        no_chain = np.zeros(model.nbody, dtype=np.int64)  # no hinge on any body's chain
        self._chain = (no_chain, no_chain, none_int, none_int)
        self._dofs = (none_int, none_float, none_float, np.zeros(0))
        self._none = none_float

    def kernel_inputs(self, data: mujoco.MjData) -> tuple:
        """``TendonStatics.kernel_inputs`` of a hand with no tendon dofs."""
        qpos_ids, stiffness, spring_ref, tau = self._dofs
        return (*self._chain, data.xaxis, data.xanchor, data.qpos, qpos_ids, stiffness,
                spring_ref, tau)

    def solve_tensions(self, torques: np.ndarray, max_tension: object = None) -> np.ndarray:
        """No tendons: an empty tension vector."""
        return self._none.copy()

    def tensions(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                 forces_on_object: np.ndarray, max_tension: object = None,
                 backend: str = "compiled") -> np.ndarray:
        """No tendons: an empty tension vector."""
        return self._none.copy()


def assess_hand_contacts(contacts: ContactSet, com: np.ndarray, load_force: np.ndarray,
                         statics: TendonStatics | NoTendonStatics, data: mujoco.MjData,
                         geom_body: np.ndarray, *,
                         backend: str = "compiled", quality: bool = True,
                         torque_scale: float | None = None, num_edges: int = CONE_EDGES,
                         max_tension: np.ndarray | None = None) -> GraspQuality:
    """``mechanics.assess`` of the hand's ``contacts`` (world frame) carrying ``load_force``
    (3,) at ``com``, the tendon statics at ``data`` included (``geom_body``: the model's
    ``geom_bodyid``).

    The compiled backend with ``quality`` and no ``max_tension`` (the env's per-step call)
    runs ``mechanics.assess_contacts`` on the raw contact arrays, the same figures bit for
    bit as ``assess`` of the Grasp; anything else builds the Grasp and calls ``assess``.
    """
    cs = contacts
    load = np.zeros(6)
    load[:3] = load_force
    bodies = geom_body[cs.hand_geoms]
    if backend == "compiled" and quality and max_tension is None and torque_scale is not None:
        return assess_contacts(cs.positions, cs.normals, cs.mu, cs.torsion, com, load,
                               model=cs.contact_model, torque_scale=torque_scale,
                               statics=statics, data=data, bodies=bodies, num_edges=num_edges)
    return assess(cs.as_grasp(com, torque_scale), load, num_edges=num_edges, backend=backend,
                  quality=quality, statics=statics, data=data, bodies=bodies,
                  max_tension=max_tension)


class GraspMechanics:
    """Cached mechanics for one scene (tendon statics prepared once from the model)."""

    def __init__(self, model: mujoco.MjModel, tendons: np.ndarray, hand_dof: np.ndarray,
                 hand_qpos: np.ndarray, shortcuts: MechanicsShortcuts = EXACT) -> None:
        statics = TendonStatics(model, tendons, hand_dof)
        if not np.array_equal(statics.qpos_ids, hand_qpos):
            raise ValueError(f"hand_qpos {hand_qpos} are not the qpos of hand_dof {hand_dof}")
        if statics.compiled_unsupported is not None:  # the env needs the fast route
            raise ValueError(statics.compiled_unsupported)
        self._start(model, statics, shortcuts.cone_edges, shortcuts)

    @classmethod
    def contacts_only(cls, model: mujoco.MjModel, num_edges: int = CONE_EDGES
                      ) -> GraspMechanics:
        """The mechanics of any MuJoCo hand, whose tendons (if any) are not modelled: the same
        epsilon, force closure and minimum grip, with ``tension_needed`` 0
        (:class:`NoTendonStatics`); ``num_edges`` friction-cone edges per contact (fewer:
        faster, a smaller epsilon)."""
        mechanics = cls.__new__(cls)
        mechanics._start(model, NoTendonStatics(model), num_edges, EXACT)
        return mechanics

    def _start(self, model: mujoco.MjModel, statics: TendonStatics | NoTendonStatics,
               num_edges: int, shortcuts: MechanicsShortcuts) -> None:
        self._statics = statics
        self._num_edges = num_edges
        self._pos_tol = shortcuts.cache_pos_tol
        self._normal_tol = shortcuts.cache_normal_tol
        self._every = shortcuts.mechanics_every
        self._geom_body = model.geom_bodyid.astype(np.int64)  # the kernels' index type
        self.reset()

    @property
    def statics(self) -> TendonStatics | NoTendonStatics:
        """The hand's tendon statics, prepared once from the model."""
        return self._statics

    @property
    def num_edges(self) -> int:
        """Friction-cone edges per contact of epsilon and the grip LP."""
        return self._num_edges

    def reset(self) -> GraspMetrics:
        """Forget the cache (a new episode); returns the metrics of no contact."""
        self._key: tuple[int, ...] | None = None
        self._local: tuple[np.ndarray, np.ndarray] | None = None
        self._age = 0  # steps since the last evaluation (``mechanics_every``)
        self.metrics = GraspMetrics()
        return self.metrics

    def cache_state(self) -> tuple[Any, ...]:
        """The cache (key, object-frame contacts, metrics, steps since the evaluation) as a
        value, for env snapshots (``envs.state``): its reuse decides the next steps' figures."""
        local = None if self._local is None else tuple(a.copy() for a in self._local)
        return self._key, local, self.metrics, self._age

    def restore_cache(self, cache: tuple[Any, ...]) -> None:
        """Put back a :meth:`cache_state` value (one of three entries, from before
        ``mechanics_every``, has age 0: what it was recorded under)."""
        key, local, metrics, *age = cache
        self._key = key
        self._local = None if local is None else tuple(a.copy() for a in local)
        self.metrics = metrics
        self._age = age[0] if age else 0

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
            self._age += 1
            if self._age < self._every:  # mechanics_every: the contact set lasts
                return self.metrics
            p0, n0 = self._local
            # max|p_local - p0| <= cache_pos_tol and max|n_local - n0| <= cache_normal_tol
            if within(p_local, p0, self._pos_tol, n_local, n0, self._normal_tol):
                return self.metrics
        self._key, self._local, self._age = key, (p_local, n_local), 0
        self.metrics = self.assess(data, cs, com, weight_force, torque_scale)
        return self.metrics

    def assess(self, data: mujoco.MjData, contacts: ContactSet, com: np.ndarray,
               weight_force: np.ndarray, torque_scale: float) -> GraspMetrics:
        """The metrics of ``contacts`` carrying ``weight_force`` at ``com``, computed now (what
        :meth:`evaluate` does on a cache miss; the cache is neither read nor changed)."""
        quality = assess_hand_contacts(contacts, com, weight_force, self._statics, data,
                                       self._geom_body, torque_scale=torque_scale,
                                       num_edges=self._num_edges)
        return GraspMetrics(
            epsilon=quality.epsilon, force_closure=quality.force_closure,
            grip_feasible=quality.grip_feasible, min_grip_force=quality.grip_total,
            tension_needed=float(quality.tensions.sum()))

    def applied(self, contacts: ContactSet, com: np.ndarray,
                weight_force: np.ndarray) -> AppliedMetrics:
        """Load and friction margins of the forces ``contacts`` apply, the load being
        ``weight_force`` (3,) (before release too: the weight the grip is about to carry).

        MuJoCo's contact normals are unit already, so the compiled twin runs on the contact
        arrays without building a Grasp (~1 us instead of ~15); equal to
        ``mechanics.applied_margins(contacts.as_grasp(com), ...)`` to 1e-12 (tested)."""
        status, load_m, spare = applied_compiled.applied_margins(
            contacts.normals, contacts.mu, contacts.forces, weight_force)
        if status != applied_compiled.OK:  # the reference raises, naming the bad value
            load = np.zeros(6)
            load[:3] = weight_force
            return AppliedMetrics(*applied_margins(contacts.as_grasp(com), contacts.forces,
                                                   load))
        return AppliedMetrics(load_m, spare)


@numba.njit(cache=True)
def within(a, b, tol_a, c, d, tol_c):
    """``np.abs(a - b).max(initial=0.0) <= tol_a and np.abs(c - d).max(initial=0.0) <= tol_c``
    over same-shape 2-D arrays (False on NaN; empty arrays compare 0.0): the mechanics cache
    test in one pass."""
    if not (0.0 <= tol_a and 0.0 <= tol_c):  # the initial 0.0 of the max
        return False
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not abs(a[i, j] - b[i, j]) <= tol_a:
                return False
    for i in range(c.shape[0]):
        for j in range(c.shape[1]):
            if not abs(c[i, j] - d[i, j]) <= tol_c:
                return False
    return True
