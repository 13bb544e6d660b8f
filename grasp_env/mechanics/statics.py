"""Tendon statics on a MuJoCo model: contact forces -> joint torques -> tendon tensions.

Everything here works on any ``mujoco.MjModel`` / ``mujoco.MjData`` pair (no hand is
imported), in SI units: forces in N, torques in N m (hinge) or N (slide), lengths in m,
tendon tensions in N.

Conventions (MuJoCo's, stated once because every sign below follows from them):

* Generalised forces are ``(nv,)`` vectors in MuJoCo's dof order (``qfrc_*`` convention):
  a positive entry pushes the dof towards positive velocity.
* The tendon Jacobian ``J_t = d(ten_length) / dq`` has shape ``(ntendon, nv)``; for a fixed
  tendon its entries are the joint coefficients.  A tendon *force* ``F`` (MuJoCo's sign: a
  positive force lengthens the tendon) gives ``qfrc = J_t^T F``.  A cable can only pull,
  i.e. shorten itself, so a tension ``T >= 0`` is the force ``F = -T`` and produces
  ``tau_tendon = -J_t^T T``.  A tendon motor actuator (gear 1) with ``ctrl = -T``
  reproduces exactly this ``qfrc_actuator`` (tested).
* The seed's moment arm ``d`` (tau = T d) is therefore ``d = -J_t``: the torque per newton
  of tension, positive in the direction the tendon flexes the joint.

``data`` must hold the kinematics of the configuration of interest (call
``mujoco.mj_forward`` or at least ``mj_kinematics`` + ``mj_comPos`` + ``mj_tendon``); the
functions read it and never step the simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import lsq_linear, nnls

from grasp_env.mechanics.backend import check_backend, require_compiled_twin
from grasp_env.mechanics.checks import as_vector

__all__ = [
    "BALL",
    "FREE",
    "HINGE",
    "SLIDE",
    "ContactTorques",
    "TendonStatics",
    "TendonTensionResult",
    "body_contact_forces",
    "body_contact_joint_torques",
    "contact_joint_torques",
    "contacts_joint_torques",
    "gravity_torques",
    "joint_spring_torques",
    "seed_joint_split",
    "seed_tendon_torque",
    "spring_torques",
    "static_holding_torques",
    "tendon_moment_arms",
    "tendon_spring_forces",
    "tendon_tensions_for_torques",
]

#: MuJoCo joint types as ints (``model.jnt_type`` entries compare unequal to the enums).
HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
BALL = int(mujoco.mjtJoint.mjJNT_BALL)
FREE = int(mujoco.mjtJoint.mjJNT_FREE)
_WRAP_JOINT = int(mujoco.mjtWrap.mjWRAP_JOINT)


# --------------------------------------------------------------------------- validation
def _body_id(model: mujoco.MjModel, body: int | str, name: str = "body") -> int:
    """Resolve a body id or name; ValueError for unknown names or out-of-range ids."""
    if isinstance(body, str):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if bid < 0:
            raise ValueError(f"{name}: no body named {body!r} in the model")
        return int(bid)
    if isinstance(body, bool) or not isinstance(body, (int, np.integer)):
        raise ValueError(f"{name} must be a body id (int) or name (str), got {body!r}")
    if not 0 <= int(body) < model.nbody:
        raise ValueError(f"{name}: body id {body} out of range [0, {model.nbody})")
    return int(body)


def _index_list(ids: object, upper: int, name: str) -> np.ndarray:
    """Validate a list of distinct integer ids in [0, upper)."""
    arr = np.asarray(ids)
    if arr.ndim != 1 or arr.size == 0 or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name} must be a non-empty 1-D sequence of ints, got {ids!r}")
    if np.any(arr < 0) or np.any(arr >= upper):
        raise ValueError(f"{name} entries must lie in [0, {upper}), got {arr}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must not repeat ids, got {arr}")
    return arr.astype(int)


# ------------------------------------------------------------------ contact -> joint torque
def contact_joint_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body_id_or_name: int | str,
    point: Sequence[float] | np.ndarray,
    force: Sequence[float] | np.ndarray,
    torque: Sequence[float] | np.ndarray | None = None,
) -> np.ndarray:
    """Generalised force of a world-frame force applied at a world point on a body.

    ``tau = J_p(p)^T f + J_r^T m`` with ``J_p`` (3, nv) the translational Jacobian of the point
    ``p`` rigidly attached to the body and ``J_r`` its rotational Jacobian (both from
    ``mujoco.mj_jac``); ``f`` in N, ``m`` (optional pure torque) in N m.  This is what the
    joints feel from a contact force acting *on* that body; the torque the actuators must
    supply to hold it statically is ``-tau``.  Same result as ``mujoco.mj_applyFT``.
    """
    bid = _body_id(model, body_id_or_name, "body_id_or_name")
    p = as_vector(point, "point", 3)
    f = as_vector(force, "force", 3)
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, jacr, p, bid)
    tau = jacp.T @ f
    if torque is not None:
        tau += jacr.T @ as_vector(torque, "torque", 3)
    return tau


def contacts_joint_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    bodies: Sequence[int | str],
    points: np.ndarray,
    forces: np.ndarray,
) -> np.ndarray:
    """Sum of ``J_p(p_i)^T f_i`` over a list of contacts ``(body_i, p_i, f_i)``.

    ``points`` and ``forces`` are (k, 3) world-frame arrays (m, N); ``bodies`` has k entries.
    """
    pts = np.asarray(points, dtype=float)
    frc = np.asarray(forces, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (k, 3), got {pts.shape}")
    if frc.shape != pts.shape:
        raise ValueError(f"forces must have the shape of points {pts.shape}, got {frc.shape}")
    if len(bodies) != pts.shape[0]:
        raise ValueError(f"bodies must have {pts.shape[0]} entries, got {len(bodies)}")
    tau = np.zeros(model.nv)
    for i, body in enumerate(bodies):
        tau += contact_joint_torques(model, data, body, pts[i], frc[i])
    return tau


@dataclass(frozen=True)
class ContactTorques:
    """MuJoCo contacts acting on one body, in world frame (see `body_contact_forces`)."""

    contact_ids: np.ndarray  # (k,) indices into data.contact
    points: np.ndarray  # (k, 3) contact positions, m
    forces: np.ndarray  # (k, 3) force on the body, N
    torques: np.ndarray  # (k, 3) torsional/rolling torque on the body, N m (condim > 3)


def body_contact_forces(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int | str,
    other: int | str | None = None,
) -> ContactTorques:
    """World-frame forces that MuJoCo's active contacts exert *on* ``body``.

    For contact i, ``mj_contactForce`` gives ``f6`` in the contact frame, whose first row is
    the normal pointing from geom1 to geom2, and ``f6[0] >= 0`` pushes the geoms apart.  So
    the world force on geom2's body is ``frame.reshape(3, 3).T @ f6[:3]`` and the force on
    geom1's body is its negative (likewise the torque ``f6[3:]`` for condim 4/6).  Only
    contacts in the constraint solver (``efc_address >= 0``) count.  ``other`` restricts to
    contacts with one other body (e.g. the object); the world body is id 0.
    """
    bid = _body_id(model, body, "body")
    oid = None if other is None else _body_id(model, other, "other")
    if oid == bid:
        raise ValueError(f"other must differ from body, both are {bid}")
    ids, pts, frcs, trqs = [], [], [], []
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:
            continue
        b1 = int(model.geom_bodyid[con.geom1]) if con.geom1 >= 0 else -1
        b2 = int(model.geom_bodyid[con.geom2]) if con.geom2 >= 0 else -1
        if b2 == bid and (oid is None or b1 == oid):
            sign = 1.0
        elif b1 == bid and (oid is None or b2 == oid):
            sign = -1.0
        else:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        frame = np.asarray(con.frame).reshape(3, 3)
        ids.append(i)
        pts.append(np.array(con.pos))
        frcs.append(sign * frame.T @ f6[:3])
        trqs.append(sign * frame.T @ f6[3:])
    k = len(ids)
    return ContactTorques(
        contact_ids=np.asarray(ids, dtype=int),
        points=np.asarray(pts, dtype=float).reshape(k, 3),
        forces=np.asarray(frcs, dtype=float).reshape(k, 3),
        torques=np.asarray(trqs, dtype=float).reshape(k, 3),
    )


def body_contact_joint_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int | str,
    other: int | str | None = None,
) -> np.ndarray:
    """``sum_i J_p(p_i)^T f_i + J_r^T m_i`` over MuJoCo's contacts on ``body`` (N m).

    When ``other`` is static (e.g. the world), this equals MuJoCo's own ``qfrc_constraint``
    from those contacts; otherwise it is the share acting through ``body``'s joints.
    """
    contacts = body_contact_forces(model, data, body, other)
    tau = np.zeros(model.nv)
    for p, f, m in zip(contacts.points, contacts.forces, contacts.torques, strict=True):
        tau += contact_joint_torques(model, data, body, p, f, m)
    return tau


def gravity_torques(
    model: mujoco.MjModel, data: mujoco.MjData, include_gravcomp: bool = True
) -> np.ndarray:
    """Generalised force of gravity on the joints, ``sum_b m_b J_com,b^T g`` (nv,), N m.

    qfrc sign: what gravity does to the dofs (equal to ``-qfrc_bias`` at zero velocity).
    With ``include_gravcomp`` each body's weight is scaled by ``1 - body_gravcomp`` when
    its compensation is passive (MuJoCo adds it to ``qfrc_passive``); compensation routed to
    actuators (``jnt_actgravcomp``) is left in, since the actuators must then supply it.
    Uses ``data`` kinematics only (no velocities), so it is valid whatever ``data.qvel``.
    """
    g = np.asarray(model.opt.gravity, dtype=float)
    tau = np.zeros(model.nv)
    if int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY) or not g.any():
        return tau
    jacp = np.zeros((3, model.nv))
    actgc = np.asarray(getattr(model, "jnt_actgravcomp", np.zeros(model.njnt)), dtype=bool)
    for b in range(1, model.nbody):
        mass = float(model.body_mass[b])
        if mass == 0.0:
            continue
        mujoco.mj_jacBodyCom(model, data, jacp, None, b)
        col = jacp.T @ (mass * g)
        tau += col
        gc = float(model.body_gravcomp[b]) if include_gravcomp else 0.0
        if gc != 0.0:
            passive = np.ones(model.nv, dtype=bool)
            if actgc.any():
                passive = ~actgc[np.asarray(model.dof_jntid)]
            tau -= gc * np.where(passive, col, 0.0)
    return tau


def static_holding_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    bodies: Sequence[int | str] = (),
    points: np.ndarray | None = None,
    forces: np.ndarray | None = None,
    include_gravity: bool = True,
) -> np.ndarray:
    """Joint torque (nv,) the tendons and springs must supply to hold the hand still.

    Static equilibrium at rest: ``tau_hold + J_c^T f + tau_g = 0``, so ``tau_hold =
    -(sum_i J(p_i)^T f_i) - tau_g``, where ``f_i`` is the world force the *environment exerts
    on* hand body ``bodies[i]`` at ``points[i]`` (for forces the fingers apply to an object,
    e.g. from ``min_grip_forces``, pass their negatives) and ``tau_g`` = `gravity_torques`.
    Feed the result to `tendon_tensions_for_torques` as ``tau_required``.
    """
    tau = np.zeros(model.nv)
    if len(bodies):
        if points is None or forces is None:
            raise ValueError("points and forces are required when bodies are given")
        tau -= contacts_joint_torques(model, data, bodies, points, forces)
    elif points is not None or forces is not None:
        raise ValueError("bodies must name the body of each contact in points/forces")
    if include_gravity:
        tau -= gravity_torques(model, data)
    return tau


# ------------------------------------------------------------------------ tendon geometry
def tendon_moment_arms(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense tendon Jacobian ``J_t[i, j] = d ten_length_i / d q_j``, shape (ntendon, nv).

    Units m/rad for hinges (dimensionless for slides).  The seed's moment arm is ``-J_t``
    (a pulling tension T gives ``tau = -J_t^T T``).  Reads ``data.ten_J`` (filled by
    ``mj_tendon``/``mj_forward``), which is sparse (CSR with ``model.ten_J_rownnz/rowadr/
    colind``) since MuJoCo 3.6 and dense before.
    """
    nt, nv = model.ntendon, model.nv
    dense = np.zeros((nt, nv))
    if nt == 0:
        return dense
    tj = np.asarray(data.ten_J, dtype=float).ravel()
    if hasattr(model, "ten_J_rownnz"):
        mujoco.mju_sparse2dense(
            dense,
            tj,
            np.asarray(model.ten_J_rownnz, dtype=np.int32),
            np.asarray(model.ten_J_rowadr, dtype=np.int32),
            np.asarray(model.ten_J_colind, dtype=np.int32),
        )
    else:  # pragma: no cover - MuJoCo < 3.6 stores it dense
        dense[:] = tj.reshape(nt, nv)
    return dense


# ------------------------------------------------------------------------------- springs
def _springs_disabled(model: mujoco.MjModel) -> bool:
    return bool(int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_SPRING))


def _check_linear_springs(model: mujoco.MjModel) -> None:
    for field in ("jnt_stiffnesspoly", "jnt_springyield", "tendon_stiffnesspoly",
                  "tendon_springyield"):
        values = getattr(model, field, None)
        if values is not None and np.any(np.asarray(values) != 0):
            raise ValueError(
                f"model.{field} is nonzero: only linear springs are modelled here "
                "(use data.qfrc_spring from MuJoCo for nonlinear ones)"
            )


def joint_spring_torques(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Joint spring torques ``tau_s = -k (q - q_spring)``, shape (nv,).

    ``k = model.jnt_stiffness`` (N m/rad or N/m) and ``q_spring = model.qpos_spring``
    (the joint's ``springref``).  A linear torsional spring: this, not the seed's
    ``1/2 l^2 sin(theta)``, is what a hinge stiffness gives.  Ball/free rotations use the
    quaternion difference as a rotation vector, as MuJoCo does.
    """
    _check_linear_springs(model)
    q = as_vector(qpos, "qpos", model.nq)
    tau = np.zeros(model.nv)
    if _springs_disabled(model):  # mjDSBL_SPRING: MuJoCo applies none either
        return tau
    rot = np.zeros(3)
    for j in range(model.njnt):
        k = float(model.jnt_stiffness[j])
        if k == 0.0:
            continue
        qa, da, jt = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]), int(model.jnt_type[j])
        ref = model.qpos_spring
        if jt in (HINGE, SLIDE):
            tau[da] = -k * (q[qa] - ref[qa])
        elif jt == BALL:
            mujoco.mju_subQuat(rot, q[qa:qa + 4], ref[qa:qa + 4])
            tau[da:da + 3] = -k * rot
        elif jt == FREE:
            tau[da:da + 3] = -k * (q[qa:qa + 3] - ref[qa:qa + 3])
            mujoco.mju_subQuat(rot, q[qa + 3:qa + 7], ref[qa + 3:qa + 7])
            tau[da + 3:da + 6] = -k * rot
    return tau


def tendon_spring_forces(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Tendon spring forces (MuJoCo sign, N), shape (ntendon,).

    ``F = -k (L - L_hi)`` above and ``-k (L - L_lo)`` below the dead band
    ``model.tendon_lengthspring = [L_lo, L_hi]``, zero inside it.
    """
    _check_linear_springs(model)
    length = np.asarray(data.ten_length, dtype=float)
    lo, hi = np.asarray(model.tendon_lengthspring, dtype=float).reshape(-1, 2).T
    k = np.asarray(model.tendon_stiffness, dtype=float) * (not _springs_disabled(model))
    stretch = np.where(length > hi, length - hi, np.where(length < lo, length - lo, 0.0))
    return -k * stretch


def spring_torques(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """All linear spring torques at ``data.qpos``: joint springs plus ``J_t^T F_spring``.

    Equals MuJoCo's ``data.qfrc_spring`` after ``mj_forward`` (tested); computed from the
    model so that callers can evaluate it without the passive stage.
    """
    tau = joint_spring_torques(model, data.qpos)
    if model.ntendon:
        tau += tendon_moment_arms(model, data).T @ tendon_spring_forces(model, data)
    return tau


# -------------------------------------------------------------------- tensions for torques
@dataclass(frozen=True)
class TendonTensionResult:
    """Tendon tensions that best produce a required joint torque.

    ``tensions`` (N, >= 0) for ``tendon_ids``; ``tendon_torques = -J^T T`` (nv-space rows
    ``dof_ids``); ``spring_torques`` the passive part; ``residual = tendon_torques +
    spring_torques - tau_required`` (N m); ``feasible`` when ``|residual|`` is within tolerance.
    """

    tensions: np.ndarray
    residual: np.ndarray
    feasible: bool
    tendon_ids: np.ndarray
    dof_ids: np.ndarray
    tendon_torques: np.ndarray
    spring_torques: np.ndarray

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def actuator_forces(self) -> np.ndarray:
        """The same tensions as MuJoCo tendon forces (``-T``), e.g. ``ctrl`` for gear-1 motors."""
        return -self.tensions


def tendon_tensions_for_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    tau_required: Sequence[float] | np.ndarray,
    tendon_ids: Sequence[int] | np.ndarray | None = None,
    include_springs: bool = True,
    max_tension: float | Sequence[float] | np.ndarray | None = None,
    dof_ids: Sequence[int] | np.ndarray | None = None,
    rtol: float = 1e-7,
    atol: float = 1e-9,
) -> TendonTensionResult:
    """Non-negative tendon tensions T with ``-J_t^T T + tau_spring = tau_required``.

    ``tau_required`` (N m) is the generalised force the tendons and springs must supply
    together, e.g. ``-(contact torques) - gravity`` for a static grasp, restricted to the rows
    ``dof_ids`` (default: all nv dofs; then ``tau_required`` has length nv, else
    ``len(dof_ids)``).  ``J_t`` is `tendon_moment_arms` at ``data`` (rows ``tendon_ids``,
    default all tendons); ``tau_spring`` = `spring_torques` (zero if ``include_springs`` is
    False).  Solves ``min |A T - b|`` with ``A = -J_t^T``, ``b = tau_required - tau_spring``,
    ``T >= 0`` by ``scipy.optimize.nnls``, or ``0 <= T <= max_tension`` by bounded
    least squares (``lsq_linear``, BVLS).  A torque that only a pushing tendon could give
    leaves a positive residual and ``feasible=False``; the tolerance is
    ``atol + rtol * (|tau_required| + |tau_spring|)``.  With more tendons than independent
    torque directions (co-contraction) the solution is not unique; NNLS returns one of them.
    """
    nv = model.nv
    if model.ntendon == 0:
        raise ValueError("model has no tendons (model.ntendon == 0)")
    tids = (np.arange(model.ntendon) if tendon_ids is None
            else _index_list(tendon_ids, model.ntendon, "tendon_ids"))
    dids = np.arange(nv) if dof_ids is None else _index_list(dof_ids, nv, "dof_ids")
    tau_req = as_vector(tau_required, "tau_required", dids.size)
    if not (np.isfinite(rtol) and rtol >= 0 and np.isfinite(atol) and atol >= 0):
        raise ValueError(f"rtol and atol must be finite and >= 0, got {rtol}, {atol}")

    jac = tendon_moment_arms(model, data)[np.ix_(tids, dids)]
    a = -jac.T
    tau_s = spring_torques(model, data)[dids] if include_springs else np.zeros(dids.size)
    b = tau_req - tau_s

    tensions = _nonnegative_tensions(a, b, max_tension, tids.size)
    tau_t = a @ tensions
    residual = tau_t + tau_s - tau_req
    scale = np.linalg.norm(tau_req) + np.linalg.norm(tau_s)
    feasible = bool(np.linalg.norm(residual) <= atol + rtol * scale)
    return TendonTensionResult(
        tensions=tensions,
        residual=residual,
        feasible=feasible,
        tendon_ids=tids,
        dof_ids=dids,
        tendon_torques=tau_t,
        spring_torques=tau_s,
    )


def _upper_bounds(max_tension: object, n: int) -> np.ndarray:
    upper = np.broadcast_to(np.asarray(max_tension, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(upper)) or np.any(upper <= 0):
        raise ValueError(f"max_tension must be finite and > 0, got {max_tension!r}")
    return upper


def _nonnegative_tensions(a: np.ndarray, b: np.ndarray, max_tension: object, n: int
                          ) -> np.ndarray:
    """argmin |a T - b| over T >= 0 (NNLS), or 0 <= T <= max_tension (BVLS) when given."""
    if max_tension is None:
        tensions, _ = nnls(a, b)
    else:
        upper = _upper_bounds(max_tension, n)
        tensions = lsq_linear(a, b, bounds=(np.zeros(n), upper), method="bvls", tol=1e-14).x
        tensions = np.clip(tensions, 0.0, upper)
    return np.maximum(tensions, 0.0)


# -------------------------------------------------------------------- one hand's statics
class TendonStatics:
    """The tendon statics of one hand: built once from the model, evaluated on each state.

    ``TendonStatics(model, tendon_ids, dof_ids)``; then ``tensions(data, bodies, points,
    forces_on_object)`` gives the tendon tensions T >= 0 that hold the posture in ``data``
    while the fingers (bodies ``bodies[i]``) push the object with ``forces_on_object[i]`` at
    ``points[i]``: ``-J_t^T T + tau_spring = -J_c^T (-f)`` on the hand dofs, by NNLS (BVLS with
    ``max_tension``). Quasi-static: gravity and velocity terms are left out (the hand model
    gravity-compensates its fingers, as in the seed's tendon statics).

    ``backend`` (``grasp_env.mechanics.backend``): "reference" evaluates
    :func:`contacts_joint_torques` (mj_jac) and :func:`tendon_tensions_for_torques` at
    ``data``; "compiled" uses what a hand with only fixed (joint) tendons, hinge joints and
    linear joint springs allows: ``J_t`` constant (computed here), ``tau_j = a_j . ((p - x_j)
    x f)`` over the hinges between each touched body and the world (``statics_compiled.
    hinge_contact_torques``, ~20 us instead of ~300 us) and ``-k (q - q_spring)``.
    ``compiled_unsupported`` says why a model does not allow it (None when it does).
    """

    def __init__(self, model: mujoco.MjModel, tendon_ids: Sequence[int] | np.ndarray,
                 dof_ids: Sequence[int] | np.ndarray) -> None:
        self.model = model
        self.tendon_ids = _index_list(tendon_ids, model.ntendon, "tendon_ids")
        self.dof_ids = _index_list(dof_ids, model.nv, "dof_ids")
        joints = model.dof_jntid[self.dof_ids]
        self.qpos_ids = model.jnt_qposadr[joints] + (self.dof_ids - model.jnt_dofadr[joints])
        self.compiled_unsupported = self._unsupported()
        if self.compiled_unsupported is None:
            self._fixed_arms(model)
            self._hinge_chains(model)

    def _unsupported(self) -> str | None:
        m = self.model
        for t in self.tendon_ids:
            adr, num = m.tendon_adr[t], m.tendon_num[t]
            if np.any(m.wrap_type[adr:adr + num] != _WRAP_JOINT):
                return f"tendon {t} is not a fixed tendon: its Jacobian varies"
        if np.any(m.tendon_stiffness[self.tendon_ids] != 0):
            return "tendon springs are not modelled by the compiled statics"
        try:
            _check_linear_springs(m)
        except ValueError as exc:
            return str(exc)
        for j in m.dof_jntid[self.dof_ids]:
            if int(m.jnt_type[j]) != HINGE:
                return f"hand joint {j} is not a hinge"
        return None

    def _fixed_arms(self, model: mujoco.MjModel) -> None:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        jt = tendon_moment_arms(model, data)[np.ix_(self.tendon_ids, self.dof_ids)]
        self._arms = np.ascontiguousarray(-jt.T)  # (ndof, ntendon): torque per newton
        joints = model.dof_jntid[self.dof_ids]
        self._stiffness = model.jnt_stiffness[joints].copy()
        if _springs_disabled(model):
            self._stiffness[:] = 0.0
        self._spring_ref = model.qpos_spring[self.qpos_ids].copy()

    def _hinge_chains(self, model: mujoco.MjModel) -> None:
        """Per body, the hand hinges between it and the world (CSR: adr, num, joint, row)."""
        row_of_dof = {int(d): r for r, d in enumerate(self.dof_ids)}
        adr, num, jnt, row = [], [], [], []
        for b in range(model.nbody):
            adr.append(len(jnt))
            body = b
            while body > 0:
                for j in range(model.body_jntadr[body],
                               model.body_jntadr[body] + model.body_jntnum[body]):
                    d = int(model.jnt_dofadr[j])
                    if d in row_of_dof:
                        jnt.append(j)
                        row.append(row_of_dof[d])
                body = int(model.body_parentid[body])
            num.append(len(jnt) - adr[-1])
        self._chain = tuple(np.array(x, dtype=np.int64) for x in (adr, num, jnt, row))
        self._tau = np.zeros(self.dof_ids.size)

    def _compiled(self) -> None:
        require_compiled_twin("statics")
        if self.compiled_unsupported is not None:
            raise ValueError(f'backend="compiled" is not available: {self.compiled_unsupported}')

    def spring_torques(self, data: mujoco.MjData, backend: str = "compiled") -> np.ndarray:
        """Joint spring torques on the hand dofs (N m)."""
        if check_backend(backend) == "reference":
            return spring_torques(self.model, data)[self.dof_ids]
        self._compiled()
        return -self._stiffness * (data.qpos[self.qpos_ids] - self._spring_ref)

    def contact_torques(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                        forces: np.ndarray, backend: str = "compiled") -> np.ndarray:
        """``sum_i J_p(p_i)^T f_i`` on the hand dofs for forces ``f_i`` ON the bodies."""
        if check_backend(backend) == "reference":
            return contacts_joint_torques(self.model, data, bodies, points, forces)[self.dof_ids]
        self._compiled()
        adr, num, jnt, row = self._chain
        require_compiled_twin("statics").hinge_contact_torques(
            np.ascontiguousarray(bodies, dtype=np.int64),
            np.ascontiguousarray(points, dtype=np.float64),
            np.ascontiguousarray(forces, dtype=np.float64), adr, num, jnt, row, data.xaxis,
            data.xanchor, self._tau)
        return self._tau.copy()

    def tensions(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                 forces_on_object: np.ndarray, max_tension: object = None,
                 backend: str = "compiled") -> np.ndarray:
        """Tendon tensions (N, ``tendon_ids`` order) holding the posture against the contacts.

        The object pushes each finger with -f, so the tendons and springs must supply
        ``-J_c^T(-f)``; ``max_tension`` (scalar or per tendon) bounds T from above.
        """
        if check_backend(backend) == "reference":
            tau = -contacts_joint_torques(self.model, data, bodies, points,
                                          -np.asarray(forces_on_object, dtype=float))
            return tendon_tensions_for_torques(
                self.model, data, tau[self.dof_ids], tendon_ids=self.tendon_ids,
                dof_ids=self.dof_ids, max_tension=max_tension).tensions
        b = self.contact_torques(data, bodies, points, forces_on_object)
        b -= self.spring_torques(data)
        return self.solve_tensions(b, max_tension)

    def solve_tensions(self, torques: np.ndarray, max_tension: object = None) -> np.ndarray:
        """T >= 0 (<= ``max_tension``) with ``-J_t^T T`` closest to ``torques`` (hand dofs, N m:
        the contact torques minus the spring torques), compiled backend's constant ``J_t``."""
        self._compiled()
        return _nonnegative_tensions(self._arms, torques, max_tension, self.tendon_ids.size)

    def kernel_inputs(self, data: mujoco.MjData) -> tuple:
        """What ``assess_compiled.assess_pass`` needs of this hand at ``data`` (compiled backend):
        the hinge chains, ``xaxis``/``xanchor``, ``qpos`` with the hand's qpos ids, spring
        stiffness and reference, and the torque buffer."""
        self._compiled()
        adr, num, jnt, row = self._chain
        return (adr, num, jnt, row, data.xaxis, data.xanchor, data.qpos, self.qpos_ids,
                self._stiffness, self._spring_ref, self._tau)


# ------------------------------------------------------------------------ the seed's case
def seed_tendon_torque(tension: float | np.ndarray, d: float | np.ndarray) -> np.ndarray:
    """The seed's ``tau = T d`` (section 3.2): tension T (N, >= 0) times moment arm d (m).

    The special case of ``-J_t^T T`` for one tendon with a single coefficient ``-d``.
    """
    t = np.asarray(tension, dtype=float)
    arm = np.asarray(d, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"tension must be finite and >= 0 (a cable cannot push), got {tension}")
    if not np.all(np.isfinite(arm)):
        raise ValueError(f"d must be finite, got {d}")
    return t * arm


def seed_joint_split(
    tau: float | np.ndarray, alpha: float, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """The seed's ``tau_1 = alpha tau, tau_2 = beta tau`` for one tendon over two joints.

    With ``tau = T d`` this is ``-J_t^T T`` for a tendon whose moment arms are
    ``d_1 = alpha d`` and ``d_2 = beta d`` (fixed-tendon coefficients ``-alpha d``,
    ``-beta d``), so the seed's split ratios are ratios of moment arms, not free gains.
    """
    t = np.asarray(tau, dtype=float)
    for name, value in (("tau", t), ("alpha", alpha), ("beta", beta)):
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise ValueError(f"{name} must be finite, got {value}")
    return float(alpha) * t, float(beta) * t
