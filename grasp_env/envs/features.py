"""Physics features of a hand-object scene: pure functions of a MuJoCo (model, data).

This module is where the environments read MuJoCo state (the per-step compiled passes over
it are ``envs.contact_summary`` and ``envs.observation``; writes - placing, releasing,
actuating - are ``envs.scene`` and the tasks). It knows nothing about rewards or episodes:
every function takes ids resolved once at init (see :class:`SceneIds`) and returns numpy
arrays in SI units, so the task logic can be tested against hand-built scenes and the
conventions live in one place.

Conventions (checked by ``tests/test_env_features.py``):

* contact normals point INTO the object (the convention of ``grasp_env.mechanics``);
  MuJoCo's contact frame normal points from ``geom1`` to ``geom2``, so it is flipped
  when the object is ``geom1``;
* contact forces are the world-frame forces the hand applies ON the object
  (``mj_contactForce`` returns the force on ``geom2``);
* the friction coefficient of a contact is MuJoCo's mixed ``contact.friction[0]``
  (the max of the two geoms' coefficients unless a pair overrides it), and
  ``condim`` 3 maps to the point-contact-with-friction model, ``condim`` 4 to the
  soft-finger model with torsional coefficient ``contact.friction[2]`` (a length, m).
  ``condim`` 1 (frictionless) is reported with ``mu = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from grasp_env.mechanics import Grasp

__all__ = [
    "ContactSet",
    "SceneIds",
    "contact_array",
    "contact_fields",
    "deepest_hand_contact",
    "geom_object_contacts",
    "hand_contact_rows",
    "hand_object_contacts",
    "object_com",
    "object_pose",
    "palm_pose",
    "points_in_frame",
    "vectors_in_frame",
    "body_pose_in_frame",
    "body_velocity_in_frame",
    "quat_angle",
    "warning_counts",
    "sim_is_unstable",
    "instability",
    "INSTABILITY_WARNINGS",
    "pair_contact_count",
    "pyramidal_cones",
]

_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
_WARN_INSTABILITY = (
    int(mujoco.mjtWarning.mjWARN_BADQACC),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADCTRL),
)
#: ``data.warning`` indices of the instability warnings (bad qacc/qvel/qpos/ctrl).
INSTABILITY_WARNINGS = np.array(_WARN_INSTABILITY)


@dataclass(frozen=True)
class SceneIds:
    """Integer ids a grasp scene needs, resolved once from names.

    Attributes:
        object_body: body id of the free object.
        object_geoms: geom ids belonging to the object, shape (g,).
        palm_body: body id whose frame observations are expressed in.
        geom_finger: (ngeom,) int array: finger index of every hand geom, ``n_fingers``
            for palm geoms, -1 for geoms that are not part of the hand.
        n_fingers: number of fingers (thumb included).
        tip_sites: fingertip site ids, one per finger, shape (n_fingers,).
        tendons: tendon ids driven by the actuators, shape (n_act,).
        actuators: actuator ids, shape (n_act,).
        hand_qpos: qpos addresses of the hand joints, shape (nj,).
        hand_dof: dof addresses of the hand joints, shape (nj,).
        object_qpos: qpos address of the object's free joint (7 values).
        object_dof: dof address of the object's free joint (6 values).
        touch_adr: sensordata addresses of one scalar touch sensor per finger, shape (n_fingers,).
    """

    object_body: int
    object_geoms: np.ndarray
    palm_body: int
    geom_finger: np.ndarray
    n_fingers: int
    tip_sites: np.ndarray
    tendons: np.ndarray
    actuators: np.ndarray
    hand_qpos: np.ndarray
    hand_dof: np.ndarray
    object_qpos: int
    object_dof: int
    touch_adr: np.ndarray
    #: (ngeom,) bool, True for the object's geoms.
    object_geom_mask: np.ndarray
    #: sensordata addresses of the touch sensors: one per finger, then the palm's.
    touch_all: np.ndarray


@dataclass(frozen=True)
class ContactSet:
    """Active hand-object contacts at one instant (k contacts, world frame, SI).

    Attributes:
        positions: (k, 3) contact points, m.
        normals: (k, 3) unit normals pointing into the object.
        mu: (k,) Coulomb friction coefficient of each contact (0 for condim 1).
        torsion: (k,) torsional friction coefficient (m) for condim >= 4, else 0.
        condim: (k,) MuJoCo contact dimensionality.
        forces: (k, 3) force the hand applies on the object at each contact, N.
        normal_forces: (k,) component of ``forces`` along ``normals``, N (>= 0).
        fingers: (k,) finger index of the hand geom (``n_fingers`` = palm).
        hand_geoms: (k,) hand geom id of each contact.
    """

    positions: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    torsion: np.ndarray
    condim: np.ndarray
    forces: np.ndarray
    normal_forces: np.ndarray
    fingers: np.ndarray
    hand_geoms: np.ndarray

    @property
    def count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def contact_model(self) -> str:
        """``"soft"`` if any contact has torsional friction (condim >= 4), else ``"point"``."""
        # max over a Python list: ~0.5 us against ~3 for np.any(condim >= 4) on a few contacts
        return "soft" if self.count and max(self.condim.tolist()) >= 4 else "point"

    def fingers_in_contact(self, n_fingers: int) -> int:
        """Number of distinct fingers (palm excluded) touching the object."""
        f = self.fingers[self.fingers < n_fingers]
        return int(np.unique(f).size)

    def signature(self) -> tuple[int, ...]:
        """Sorted hand geom ids in contact: a cheap key for caching per-contact-set results."""
        return tuple(sorted(set(self.hand_geoms.tolist())))

    def as_grasp(self, center: np.ndarray, torque_scale: float | None = None) -> Grasp:
        """These contacts as a :class:`grasp_env.mechanics.Grasp` about ``center`` (world, m):
        each contact's own mu and torsion, the soft-finger model if any contact has condim 4."""
        return Grasp(self.positions, self.normals, self.mu, center, model=self.contact_model,
                     torsion=self.torsion, torque_scale=torque_scale)


_EMPTY3 = np.zeros((0, 3))
_EMPTYF = np.zeros(0)
_EMPTYI = np.zeros(0, dtype=np.int64)


def _empty_contacts() -> ContactSet:
    return ContactSet(_EMPTY3, _EMPTY3, _EMPTYF, _EMPTYF, _EMPTYI, _EMPTY3, _EMPTYF, _EMPTYI,
                      _EMPTYI)


def hand_object_contacts(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    object_geom_mask: np.ndarray,
    geom_finger: np.ndarray,
    pyramidal: bool | None = None,
) -> ContactSet:
    """Active contacts between the hand and the object, in the mechanics conventions.

    Args:
        model, data: the MuJoCo scene after ``mj_forward``/``mj_step``.
        object_geom_mask: (ngeom,) bool, True for the object's geoms.
        geom_finger: (ngeom,) int, finger index of hand geoms and -1 elsewhere.
        pyramidal: whether ``model`` has pyramidal friction cones (:func:`pyramidal_cones`);
            None reads it from the model (about 4 us: callers on a per-step path resolve it
            once).

    Only contacts that produced constraint rows (``efc_address >= 0``, not excluded) are
    returned, so a near-miss inside the contact margin does not count.
    """
    if data.ncon == 0:
        return _empty_contacts()
    con = data.contact
    geom, efc_address = con.geom, con.efc_address
    rows = hand_contact_rows(geom, con.exclude, efc_address, object_geom_mask, geom_finger)
    if rows.shape[0] == 0:  # the common case before a grasp: skip the other fields
        return _empty_contacts()
    if pyramidal is None:
        pyramidal = pyramidal_cones(model)
    return ContactSet(*contact_fields(rows, geom, efc_address, con.dim, con.frame,
                                      con.friction, con.pos, data.efc_force, object_geom_mask,
                                      geom_finger, pyramidal))


def pyramidal_cones(model: mujoco.MjModel) -> bool:
    """Whether ``model``'s friction cones are pyramidal. Why it matters: for elliptic cones the
    constraint force rows ARE the contact-frame force (what ``mj_contactForce`` copies); for
    pyramidal ones :func:`contact_fields` combines the edge forces as ``mj_contactForce``
    does."""
    return int(model.opt.cone) != _ELLIPTIC


def contact_array(dtype: numba.types.Type, ndim: int) -> numba.types.Array:
    """The argument type of a kernel over MuJoCo's contact fields: any layout, read-only.

    Why: ``data.contact`` fields are strided views, C-contiguous only when ``ncon == 1``, so
    a lazily typed kernel compiles a second variant mid-episode the first time a step has
    exactly one contact (which the warm-up cannot provoke on every id). Kernels taking
    contact fields declare their signature with this type: every layout and writability
    converts to it, so one compiled variant serves all."""
    return numba.types.Array(dtype, ndim, "A", readonly=True)


_I32, _I64, _F64 = numba.types.int32, numba.types.int64, numba.types.float64
_CONTACT_I2, _CONTACT_I1 = contact_array(_I32, 2), contact_array(_I32, 1)
_CONTACT_F2, _CONTACT_F1 = contact_array(_F64, 2), contact_array(_F64, 1)
_IDS, _MASK = contact_array(_I64, 1), contact_array(numba.types.boolean, 1)


@numba.njit((_CONTACT_I2, _CONTACT_I1, _CONTACT_I1, _MASK, _IDS), cache=True)
def hand_contact_rows(geom, exclude, efc_address, obj_mask, geom_finger):
    """Indices of the active (not excluded, with constraint rows) hand-object contacts."""
    n = geom.shape[0]
    sel = np.empty(n, dtype=np.int64)
    k = 0
    for i in range(n):
        g1, g2 = geom[i, 0], geom[i, 1]
        if exclude[i] != 0 or efc_address[i] < 0:
            continue
        if (obj_mask[g1] and geom_finger[g2] >= 0) or (obj_mask[g2] and geom_finger[g1] >= 0):
            sel[k] = i
            k += 1
    return sel[:k]


@numba.njit((_IDS, _CONTACT_I2, _CONTACT_I1, _CONTACT_I1, _CONTACT_F2, _CONTACT_F2, _CONTACT_F2,
             _CONTACT_F1, _MASK, _IDS, numba.types.boolean), cache=True)
def contact_fields(sel, geom, efc_address, dim, frame, friction, pos, efc_force, obj_mask,
                   geom_finger, pyramidal):
    """Compiled hand_object_contacts over the contacts ``sel`` of :func:`hand_contact_rows`
    (same conventions, see above). The contact-frame force is MuJoCo's ``mj_contactForce``:
    the first rows of ``efc_force`` for elliptic cones; for ``pyramidal`` ones its
    ``mju_decodePyramid`` (normal = the sum of the 2 (dim - 1) edge forces, in their order;
    tangent i = (edge 2i - edge 2i+1) x friction[i])."""
    k = sel.shape[0]
    positions = np.empty((k, 3))
    normals = np.empty((k, 3))
    mu = np.zeros(k)
    torsion = np.zeros(k)
    condim = np.empty(k, dtype=np.int64)
    forces = np.empty((k, 3))
    normal_forces = np.empty(k)
    fingers = np.empty(k, dtype=np.int64)
    hand_geoms = np.empty(k, dtype=np.int64)
    for j in range(k):
        i = sel[j]
        first = obj_mask[geom[i, 0]]
        sign = -1.0 if first else 1.0
        hg = geom[i, 1] if first else geom[i, 0]
        c = dim[i]
        adr = efc_address[i]
        if pyramidal and c > 1:
            fl0 = 0.0
            for e in range(2 * (c - 1)):
                fl0 += efc_force[adr + e]
            fl1 = (efc_force[adr] - efc_force[adr + 1]) * friction[i, 0]
            fl2 = (efc_force[adr + 2] - efc_force[adr + 3]) * friction[i, 1]
        else:
            fl0 = efc_force[adr]
            fl1 = efc_force[adr + 1] if c >= 3 else 0.0
            fl2 = efc_force[adr + 2] if c >= 3 else 0.0
        for q in range(3):
            positions[j, q] = pos[i, q]
            normals[j, q] = sign * frame[i, q]
            forces[j, q] = sign * (frame[i, q] * fl0 + frame[i, 3 + q] * fl1
                                   + frame[i, 6 + q] * fl2)
        if c >= 3:
            mu[j] = friction[i, 0]
        if c >= 4:
            torsion[j] = friction[i, 2]
        condim[j] = c
        normal_forces[j] = fl0
        hand_geoms[j] = hg
        fingers[j] = geom_finger[hg]
    return (positions, normals, mu, torsion, condim, forces, normal_forces, fingers,
            hand_geoms)


def points_in_frame(data: mujoco.MjData, body: int, points: np.ndarray) -> np.ndarray:
    """World points (n, 3) expressed in the frame of ``body`` (its origin and axes)."""
    rot = data.xmat[body].reshape(3, 3)
    return (points - data.xpos[body]) @ rot


def vectors_in_frame(data: mujoco.MjData, body: int, vectors: np.ndarray) -> np.ndarray:
    """World free vectors (n, 3) or (3,) rotated into the frame of ``body``."""
    return vectors @ data.xmat[body].reshape(3, 3)


def body_pose_in_frame(
    data: mujoco.MjData, body: int, frame_body: int
) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) and unit quaternion (4,, w first, w >= 0) of ``body`` in ``frame_body``."""
    pos = points_in_frame(data, frame_body, data.xpos[body])
    qf = np.empty(4)
    mujoco.mju_negQuat(qf, data.xquat[frame_body])
    q = np.empty(4)
    mujoco.mju_mulQuat(q, qf, data.xquat[body])
    if q[0] < 0.0:
        q = -q
    return pos, q


def body_velocity_in_frame(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, frame_body: int
) -> tuple[np.ndarray, np.ndarray]:
    """Linear velocity of the body's com and its angular velocity (rad/s), in ``frame_body``.

    Assumes ``frame_body`` is static (the palm is welded to the world in these scenes).
    """
    v6 = np.empty(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, v6, 0)
    # v6 is (angular, linear) in world orientation at the body's frame origin.
    ang = vectors_in_frame(data, frame_body, v6[0:3])
    lin = vectors_in_frame(data, frame_body, v6[3:6])
    return lin, ang


def quat_angle(q: np.ndarray) -> float:
    """Rotation angle (rad, in [0, pi]) of a unit quaternion."""
    w = min(1.0, abs(float(q[0])))
    return 2.0 * float(np.arccos(w))


def warning_counts(data: mujoco.MjData) -> np.ndarray:
    """Counts of MuJoCo's instability warnings (bad qacc/qvel/qpos/ctrl) so far."""
    return data.warning.number[INSTABILITY_WARNINGS].astype(np.int64)


def sim_is_unstable(data: mujoco.MjData, counts_before: np.ndarray) -> bool:
    """True if an instability warning fired since ``counts_before`` or the state is not finite.

    MuJoCo resets the data itself when it detects a bad qacc, so checking only for
    NaN would miss the blow-up; the warning counters catch it. Not finite: any NaN/inf in
    qpos or qvel, or a sum of their squares that overflows (one compiled pass,
    :func:`instability`).
    """
    before = np.asarray(counts_before, dtype=np.int64)  # no copy for warning_counts' own
    return bool(instability(data.warning.number, INSTABILITY_WARNINGS, before, data.qpos,
                            data.qvel))


@numba.njit(cache=True)
def instability(numbers, idx, before, qpos, qvel):
    """True if a warning count ``numbers[idx[i]]`` moved from ``before[i]`` or the state is
    not finite: a NaN/inf entry, or a sum of squares that overflows (:func:`sim_is_unstable`'s
    test, where ``q @ q`` is not finite)."""
    for i in range(idx.shape[0]):
        if numbers[idx[i]] != before[i]:
            return True
    for q in (qpos, qvel):
        s = 0.0
        for i in range(q.shape[0]):
            s += q[i] * q[i]
        if not math.isfinite(s):
            return True
    return False


def object_pose(data: mujoco.MjData, ids: SceneIds) -> tuple[np.ndarray, np.ndarray]:
    """The object's frame origin (bounding-box centre) and quaternion, world (views)."""
    return data.xpos[ids.object_body], data.xquat[ids.object_body]


def object_com(data: mujoco.MjData, ids: SceneIds) -> np.ndarray:
    """The object's centre of mass, world (a view)."""
    return data.xipos[ids.object_body]


def palm_pose(data: mujoco.MjData, ids: SceneIds) -> tuple[np.ndarray, np.ndarray]:
    """Palm frame origin (3,) and rotation (3, 3), world (copies)."""
    return data.xpos[ids.palm_body].copy(), data.xmat[ids.palm_body].reshape(3, 3).copy()


def deepest_hand_contact(data: mujoco.MjData,
                         ids: SceneIds) -> tuple[float, np.ndarray] | None:
    """Distance (m, < 0 when penetrating) and unit normal pointing INTO the object of the
    deepest hand-object contact in ``data.contact`` (exclusions included), or None."""
    con, mask, finger = data.contact, ids.object_geom_mask, ids.geom_finger
    g = con.geom
    hand = [i for i in range(data.ncon) if mask[g[i]].any() and (finger[g[i]] >= 0).any()]
    if not hand:
        return None
    i = min(hand, key=lambda j: con.dist[j])
    normal = con.frame[i, :3] * (1.0 if mask[g[i, 1]] else -1.0)
    return float(con.dist[i]), normal


def geom_object_contacts(data: mujoco.MjData, geom: int, object_geom_mask: np.ndarray) -> int:
    """Number of active contacts (not excluded, with constraint rows) between ``geom`` (e.g.
    the table) and the object's geoms (compiled: :func:`pair_contact_count`)."""
    if data.ncon == 0:
        return 0
    con = data.contact
    return pair_contact_count(con.geom, con.exclude, con.efc_address, geom, object_geom_mask)


@numba.njit(_I64(_CONTACT_I2, _CONTACT_I1, _CONTACT_I1, _I64, _MASK), cache=True)
def pair_contact_count(geom, exclude, efc_address, other, obj_mask):
    """Active contacts (not excluded, with constraint rows) between geom ``other`` and any
    geom in ``obj_mask`` (:func:`geom_object_contacts`)."""
    n = 0
    for i in range(geom.shape[0]):
        if exclude[i] != 0 or efc_address[i] < 0:
            continue
        g1, g2 = geom[i, 0], geom[i, 1]
        if (g1 == other and obj_mask[g2]) or (g2 == other and obj_mask[g1]):
            n += 1
    return n
