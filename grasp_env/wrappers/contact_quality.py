"""One step's analytic grasp quality of any MuJoCo hand-object scene, the env's way.

:class:`ContactQuality` runs the same chain as our envs' step (``envs.engine``), on ids it
is given instead of our scene's: the hand-object contacts with each contact's own friction,
condim and solver force (``envs.features.hand_object_contacts``), the wrench residual and the
object-frame contact key (``envs.contact_summary.contact_metrics``), epsilon, force closure
and the least grip for the object's weight (``envs.grasp_mechanics.GraspMechanics``, with its
cache) and the applied forces' load margin (``GraspMechanics.applied``). Nothing here is a
second copy of a formula: on our own envs the figures equal their ``info`` bit for bit.

``ContactQuality.measure`` runs those stages as one compiled call,
``contact_quality_compiled.measure_pass``, the same kernels in the same order, and asks the
stages (:meth:`ContactQuality.measure_stages`, the reference) only for what that call cannot
decide. ``epsilon_every`` > 1 (opt-in) evaluates the mechanics only on every N-th step of a
lasting grasp: in a grasp of many soft contacts the certified epsilon is most of the
wrapper's cost.

The friction cone is the model's own by default (``num_edges=None``, :func:`model_cone_edges`):
on a pyramidal-cone model each contact's own pyramid, MuJoCo's in its contact frame
(``wrappers.model_cone``), on an elliptic one (our envs) our envs' 8-edge circle.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import NamedTuple

import mujoco
import numpy as np

from grasp_env.envs.contact_summary import contact_metrics
from grasp_env.envs.features import (
    ContactSet,
    hand_contact_rows,
    hand_object_contacts,
    pyramidal_cones,
)
from grasp_env.envs.grasp_mechanics import (
    CACHE_NORMAL_TOL,
    CACHE_POS_TOL,
    CONE_EDGES,
    GraspMechanics,
    GraspMetrics,
)
from grasp_env.mechanics import closure, hull_epsilon
from grasp_env.mechanics.assess import MIN_CONTACTS_FOR_CLOSURE
from grasp_env.mechanics.checks import check_num_edges
from grasp_env.mechanics.contacts import PYRAMID_EDGES, edge_trig
from grasp_env.wrappers.model_cone import ConeContacts, PyramidMechanics, pyramid_axes

__all__ = ["CACHE_ROWS", "ContactQuality", "MechanicsTally", "QualityReading",
           "check_epsilon_every", "compiled_measure", "model_cone_edges"]

#: Contacts the compiled pass's mechanics cache holds at first (it grows to a step's count).
CACHE_ROWS = 64
_NO_SITES = np.zeros(0, dtype=np.int64)
_NO_SITES.flags.writeable = False
#: (epsilon, force closure, least grip) before any evaluation: GraspMetrics()'s figures.
_NO_FIGURES = (GraspMetrics().epsilon, GraspMetrics().force_closure,
               GraspMetrics().min_grip_force)
_new_tuple = tuple.__new__


class QualityReading(NamedTuple):
    """The analytic quality of one instant (the wrapper's ``info`` keys, unprefixed).

    A named tuple: built on every step, it costs a tenth of a frozen dataclass."""

    epsilon: float
    force_closure: bool
    min_grip_force: float
    wrench_residual: float
    load_margin: float
    contact_count: int

    @classmethod
    def info_keys(cls, prefix: str) -> tuple[str, ...]:
        """``prefix + field`` for each field, in field order (resolve them once per prefix)."""
        return tuple(prefix + name for name in cls._fields)

    def as_info(self, prefix: str) -> dict[str, float | bool | int]:
        """``{prefix + field: value}`` in field order."""
        return dict(zip(self.info_keys(prefix), self, strict=True))


@dataclass
class MechanicsTally:
    """How the mechanics answered :meth:`ContactQuality.measure` (counts since construction).

    ``measured``: calls; ``evaluated``: calls that asked the mechanics (the others reused the
    last figures, ``epsilon_every`` > 1); ``recomputed``: evaluations that the mechanics cache
    (contacts unchanged within ``CACHE_POS_TOL``/``CACHE_NORMAL_TOL``) did not answer."""

    measured: int = 0
    evaluated: int = 0
    recomputed: int = 0


def compiled_measure() -> ModuleType | None:
    """``contact_quality_compiled`` (it imports numba), or None where numba cannot be
    imported (then :meth:`ContactQuality.measure` runs the stages)."""
    try:
        return importlib.import_module("grasp_env.wrappers.contact_quality_compiled")
    except ImportError:
        return None


def model_cone_edges(model: mujoco.MjModel, num_edges: int | None) -> tuple[int, bool]:
    """(edges per contact, whether they are the contacts' own pyramids) for ``num_edges``:
    an int (>= 3) keeps our circle of that many edges; None is the model's own cone: MuJoCo's
    pyramid on a pyramidal-cone model (``PYRAMID_EDGES``), our envs' ``CONE_EDGES`` circle
    on an elliptic one (an inscribed linearisation of the cone the solver enforces there).
    Anything else: a ValueError naming it."""
    if num_edges is None:
        pyramid = pyramidal_cones(model)
        return (PYRAMID_EDGES if pyramid else CONE_EDGES), pyramid
    try:
        return check_num_edges(num_edges), False
    except ValueError as exc:
        raise ValueError(f"{exc} (or None: the model's own friction cone)") from None


def check_epsilon_every(epsilon_every: object) -> int:
    """``epsilon_every`` if it is an int >= 1, else a ValueError."""
    if isinstance(epsilon_every, bool) or not isinstance(epsilon_every, int) \
            or epsilon_every < 1:
        raise ValueError(f"epsilon_every must be an int >= 1, got {epsilon_every!r}")
    return epsilon_every


class ContactQuality:
    """The grasp quality of ``object_body`` held by the geoms of ``hand_geom`` (0 for the
    hand's geoms, -1 elsewhere) in ``model``, in each contact's friction cone:
    ``num_edges`` None (the default) is the model's own (MuJoCo's pyramid in its contact
    frame on a pyramidal-cone model, our envs' 8-edge circle on an elliptic one), an int our
    circle of that many edges (``model_cone_edges``).

    ``epsilon_every``: 1 (the default, our envs' way) evaluates epsilon, force closure and
    the least grip on every step. N > 1 evaluates them on every N-th step only; on the steps
    between, the last evaluation's three figures stand, as long as both that evaluation and
    this step have at least the contacts force closure needs (``MIN_CONTACTS_FOR_CLOSURE``:
    2 soft, 3 point). A step with fewer contacts, and the first after one, is evaluated, so
    a lost grasp reads epsilon 0 at once. The residual, load margin and contact count are of
    every step.

    :meth:`start` reads the object's mass and gravity (call it whenever the model's object
    or physics may have changed, e.g. on reset) and forgets the mechanics cache.

    ``compiled``: run each step as one compiled call (the stages only where it cannot
    decide); False: always the stages (the reference)."""

    def __init__(self, model: mujoco.MjModel, object_body: int, object_mask: np.ndarray,
                 hand_geom: np.ndarray, num_edges: int | None = None,
                 epsilon_every: int = 1, *, compiled: bool = True) -> None:
        self._model = model
        self._body = int(object_body)
        self._object_mask = object_mask
        self._hand_geom = hand_geom
        edges, self._own_pyramid = model_cone_edges(model, num_edges)
        self._mechanics = (PyramidMechanics.of_model(model) if self._own_pyramid
                           else GraspMechanics.contacts_only(model, edges))
        self._every = check_epsilon_every(epsilon_every)
        self._since = 0  # steps since the last evaluation
        self._grasping = False  # the last evaluation had enough contacts for force closure
        self.tally = MechanicsTally()
        self._mass = 0.0
        self._gravity = np.zeros(3)
        self._weight_force = np.zeros(3)
        self._length = 1.0
        # resolved once for the compiled pass
        self._twin = compiled_measure() if compiled else None
        self._entry = None if self._twin is None else _entry_point(self._twin.measure_pass)
        self._run = self._entry
        self._reuse = np.array([self._every, 0, 0], dtype=np.int64)  # the pass's reuse rule
        self._pyramidal = pyramidal_cones(model)
        self._geom_body = model.geom_bodyid.astype(np.int64)
        self._trig = edge_trig(self._mechanics.num_edges)
        self._load = np.zeros(6)  # the weight's wrench, the least grip's load
        self._cache = _cache_buffers(CACHE_ROWS)
        self._figures = _NO_FIGURES  # the compiled pass's last (epsilon, closure, least grip)
        # the compiled pass's arguments after the step's contact arrays, built once per MjData,
        # episode, cache and kernel workspace (_pass_inputs)
        self._inputs_data: mujoco.MjData | None = None
        self._contact_list = None  # data.contact (MuJoCo reads ncon on every field access)
        self._contact_data: mujoco.MjData | None = None  # the MjData of _contact_list
        self._contact_views: tuple = ()  # its fields the pass reads (_read_contact_views)
        self._inputs: tuple = ()
        self._args: tuple = ()  # the contact views, then _inputs
        self._inputs_workspace: tuple = ()

    @property
    def object_mask(self) -> np.ndarray:
        """(ngeom,) bool: the object's geoms."""
        return self._object_mask

    @property
    def hand_geom(self) -> np.ndarray:
        """(ngeom,) int64: 0 for the hand's geoms, -1 elsewhere."""
        return self._hand_geom

    @property
    def num_edges(self) -> int:
        """Friction-cone edges per contact of epsilon and the least grip (4 for the
        contacts' own pyramids)."""
        return self._mechanics.num_edges

    @property
    def own_pyramid(self) -> bool:
        """Whether epsilon and the least grip use each contact's own pyramid (MuJoCo's, in
        its contact frame; ``num_edges`` None on a pyramidal-cone model)."""
        return self._own_pyramid

    @property
    def epsilon_every(self) -> int:
        """Evaluate the mechanics on every N-th step of a lasting grasp (1: every step)."""
        return self._every

    @property
    def cache_rows(self) -> int:
        """Contacts the compiled pass's mechanics cache can hold now."""
        return self._cache[0].shape[0]

    @property
    def weight_force(self) -> np.ndarray:
        """(3,) the object's weight (N) as :meth:`start` read it: the load of the least grip."""
        return self._weight_force

    @property
    def torque_scale(self) -> float:
        """The length (m) dividing torques in epsilon and the residual, this episode."""
        return self._length

    def start(self, torque_scale: float) -> None:
        """A new episode: the object's current mass, the model's gravity, ``torque_scale``."""
        m = self._model
        self._mass = float(m.body_mass[self._body])
        self._gravity = m.opt.gravity.copy()
        self._weight_force = self._mass * self._gravity
        self._length = float(torque_scale)
        self._load[:3] = self._weight_force
        self._mechanics.reset()
        self._grasping = False
        self._reuse[2] = 0
        self._cache[1][0] = 0  # the compiled pass's cache holds no set
        self._figures = _NO_FIGURES
        self._inputs_data = None  # the pass's inputs hold the episode's mass and scale

    def measure(self, data: mujoco.MjData) -> QualityReading:
        """The quality of the contacts in ``data`` (after ``mj_step``/``mj_forward``):
        :meth:`measure_stages`' figures, bit for bit, through one compiled call where it can
        (numba importable, the certified kernel in use)."""
        twin = self._twin
        if twin is None or closure.hull_kernel is not hull_epsilon:
            return self.measure_stages(data)
        # the epsilon kernel's workspace as it is: a step that needs more goes to the stages,
        # which grow it
        workspace = hull_epsilon.workspace_args(0)
        run = self._run
        if data is not self._inputs_data or workspace is not self._inputs_workspace:
            self._pass_inputs(data, workspace)
            run = twin.measure_pass  # numba's type dispatch checks every argument once
        while True:
            status, count, residual, epsilon, feasible, grip, flag, margin = run(
                self._contact_list.dim, data.efc_force, *self._args)
            if status == twin.VIEWS_STALE:  # more contacts than the kept views hold
                self._read_contact_views()
            elif status == twin.CACHE_SHORT:
                self._cache = _grown(self._cache, count)
                self._pass_inputs(data, workspace)
                run = twin.measure_pass
            else:
                break
        if run is twin.measure_pass:  # numba's checks just passed: the entry of the one
            # signature it holds (the dispatcher itself once it holds several, so that the
            # entry is never one compiled for other argument types)
            self._entry = _entry_point(twin.measure_pass)
        self._run = self._entry
        tally = self.tally
        tally.measured += 1
        tally.evaluated += status != twin.REUSED
        contacts = None
        if status == twin.EVALUATED:
            tally.recomputed += 1
            self._figures = (epsilon, epsilon > 0.0, grip)
        elif status == twin.NEEDS_REFERENCE:
            tally.recomputed += 1
            contacts = self.contacts(data)
            grasp = self._mechanics.assess(data, contacts, data.xipos[self._body],
                                           self._weight_force, self._length)
            self._figures = (grasp.epsilon, grasp.force_closure, grasp.min_grip_force)
        if flag == twin.MARGIN_UNSURE:
            margin = self.load_margin(data, self.contacts(data) if contacts is None else contacts)
        epsilon, closure_now, grip = self._figures
        # tuple.__new__: the named tuple without its Python-level __new__ (a step's frame)
        return _new_tuple(QualityReading, (epsilon, closure_now, grip, residual, margin, count))

    def _pass_inputs(self, data: mujoco.MjData, workspace: tuple) -> None:
        """Resolve the compiled pass's arguments that stay the same from step to step: views
        that stay valid for ``data`` (the body poses, the statics' arrays, and its contact
        views: :meth:`_read_contact_views`), the episode's object and load, the mechanics
        cache and the kernel's ``workspace``. :meth:`start` and a grown cache resolve them
        again (the contact views only for another MjData)."""
        self._inputs = (
            self._object_mask, self._hand_geom, self._pyramidal, self._own_pyramid, data.xipos,
            data.xmat, data.xpos, self._body, self._mass, self._gravity, self._length,
            self._geom_body, self._reuse, *self._cache, CACHE_POS_TOL, CACHE_NORMAL_TOL,
            *self._trig, self._load, *workspace, *self._mechanics.statics.kernel_inputs(data))
        self._inputs_data = data
        self._inputs_workspace = workspace
        if self._contact_data is data:
            self._args = (*self._contact_views, *self._inputs)
        else:
            self._contact_list = data.contact
            self._contact_data = data
            self._read_contact_views()

    def _read_contact_views(self) -> None:
        """The contact fields the compiled pass reads, at this step's contact count. MuJoCo
        keeps an MjData's contact array in place (only the count changes), so the pass reads
        them up to each later step's count, until a step has more contacts than they hold or
        the array has moved (the pass checks both): then this reads them again."""
        con = self._contact_list
        self._contact_views = (con.geom, con.exclude, con.efc_address, con.dim, con.frame,
                               con.friction, con.pos)
        self._args = (*self._contact_views, *self._inputs)

    def measure_stages(self, data: mujoco.MjData) -> QualityReading:
        """The quality of the contacts in ``data``: the four stages below, in order (the
        reference of :meth:`measure`'s compiled pass)."""
        contacts = self.contacts(data)
        residual, p_local, n_local = self.residual(data, contacts)
        grasp = self.grasp(data, contacts, p_local, n_local)
        load_margin = self.load_margin(data, contacts)
        return QualityReading(grasp.epsilon, grasp.force_closure, grasp.min_grip_force,
                              residual, load_margin, contacts.count)

    def contacts(self, data: mujoco.MjData) -> ContactSet:
        """Stage 1: the hand-object contacts (``envs.features.hand_object_contacts``); with
        :attr:`own_pyramid`, a :class:`~grasp_env.wrappers.model_cone.ConeContacts` that
        also carries each contact's pyramid (``model_cone.pyramid_axes``)."""
        contacts = hand_object_contacts(self._model, data, self._object_mask, self._hand_geom,
                                        self._pyramidal)
        if not self._own_pyramid:
            return contacts
        con = data.contact
        rows = hand_contact_rows(con.geom, con.exclude, con.efc_address, self._object_mask,
                                 self._hand_geom)
        return ConeContacts.of(contacts, pyramid_axes(rows, con.geom, con.dim, con.frame,
                                                      con.friction, self._object_mask))

    def residual(self, data: mujoco.MjData, contacts: ContactSet
                 ) -> tuple[float, np.ndarray, np.ndarray]:
        """Stage 2: the wrench residual of the contact forces and gravity, and the contacts'
        points (about the com) and normals in the object frame (the mechanics cache key)."""
        d = data
        residual, _, _, p_local, n_local = contact_metrics(
            contacts.positions, contacts.forces, contacts.normals, contacts.fingers, 1, d.xipos,
            d.xmat, d.xpos, self._body, self._mass, self._gravity, self._length, d.site_xpos,
            _NO_SITES, 0.0, 0.0)
        return residual, p_local, n_local

    def grasp(self, data: mujoco.MjData, contacts: ContactSet, p_local: np.ndarray,
              n_local: np.ndarray) -> GraspMetrics:
        """Stage 3: epsilon, force closure and the least grip, evaluated through the
        mechanics cache, or (``epsilon_every`` > 1, between evaluations) the last ones."""
        tally = self.tally
        tally.measured += 1
        if self._every > 1:
            grasping = contacts.count >= MIN_CONTACTS_FOR_CLOSURE[contacts.contact_model]
            self._since += 1
            if self._since < self._every and grasping and self._grasping:
                return self._mechanics.metrics
            self._since, self._grasping = 0, grasping
        before = self._mechanics.metrics
        grasp = self._mechanics.evaluate(data, contacts, data.xipos[self._body], p_local,
                                         n_local, self._weight_force, self._length)
        tally.evaluated += 1
        tally.recomputed += grasp is not before  # a cache hit returns the same metrics
        return grasp

    def load_margin(self, data: mujoco.MjData, contacts: ContactSet) -> float:
        """Stage 4: the load margin of the applied contact forces (``GraspMechanics.applied``)."""
        return self._mechanics.applied(contacts, data.xipos[self._body],
                                       self._weight_force).load_margin


def _entry_point(dispatcher):
    """The compiled function behind numba's dispatcher ``dispatcher`` (its one signature),
    which skips the dispatcher's type resolution of every argument: on the wrapped step's
    52 arguments that resolution costs more than the contact read. :meth:`ContactQuality.
    measure` calls it only with arguments that passed the dispatcher's checks (the same
    objects, and MuJoCo's fields of fixed type), since the entry converts by item size
    only. The dispatcher itself where numba does not expose the entry (a numba release
    without ``overloads``/``entry_point``, or ``NUMBA_DISABLE_JIT``)."""
    try:
        (signature,) = dispatcher.signatures
        entry = dispatcher.overloads[signature].entry_point
    except (AttributeError, KeyError, TypeError, ValueError):
        return dispatcher
    return entry if callable(entry) else dispatcher


def _cache_buffers(rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The compiled pass's mechanics cache for up to ``rows`` contacts: (hand geoms, [holds a
    set, contact count, distinct geoms], object-frame points, normals)."""
    return (np.zeros(rows, dtype=np.int64), np.zeros(3, dtype=np.int64), np.zeros((rows, 3)),
            np.zeros((rows, 3)))


def _grown(cache: tuple[np.ndarray, ...], rows: int) -> tuple[np.ndarray, ...]:
    """``cache`` with room for ``rows`` contacts (at least twice its rows), its set kept."""
    geoms, state, points, normals = cache
    bigger = _cache_buffers(max(rows, 2 * geoms.shape[0]))
    bigger[0][:geoms.shape[0]] = geoms
    bigger[1][:] = state
    bigger[2][:points.shape[0]] = points
    bigger[3][:normals.shape[0]] = normals
    return bigger
