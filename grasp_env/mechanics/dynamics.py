"""Joint torques by inverse dynamics: MuJoCo's exact ``mj_inverse`` beside the seed's model.

The seed (section 3.2) writes the Euler-Lagrange torque of joint i as

    tau_i = sum_j d_ij qdd_j + sum_jk h_ijk qd_j qd_k + c_i + tau_d,i + tau_s,i

and then keeps only the diagonal inertia ``d_ii``, drops the Coriolis/centrifugal terms
``h_ijk``, and adds damping ``tau_d,i = c_d,i qd_i`` and a spring term ``tau_s,i``.  Here
that *simplified* model is evaluated with MuJoCo's own quantities, so the only difference
from the exact torque is the simplification itself:

    tau_simplified = diag(M(q)) qdd + g(q) + c_d qd + k (q - q_spring)

with ``M`` from ``mj_fullM`` (armature included), ``g`` = ``qfrc_bias`` at zero velocity
(gravity; less MuJoCo's passive ``gravcomp`` where a model compensates link weights, as the
project's hand does, so both models see the same gravity), ``c_d = model.dof_damping`` and
``k = model.jnt_stiffness`` about ``model.qpos_spring``.  The exact torque is
``mujoco.mj_inverse``'s ``qfrc_inverse``:

    tau_full = M(q) qdd + C(q, qd) qd + g(q) - qfrc_passive - qfrc_constraint

i.e. the generalised force that actuators plus applied forces must supply (tested: feeding
it back as ``qfrc_applied`` through ``mj_forward`` reproduces ``qdd``).

The seed's spring term ``tau_s = 1/2 l^2 sin(theta)`` is dimensionally wrong: ``l^2`` has
units m^2, not N m; a stiffness is missing.  A zero-rest-length linear spring of stiffness k
(N/m) between a point at distance l on one link and l/2 on the next (angle theta between
the two rays at the pivot) stores ``V = 1/2 k s^2`` with ``s^2 = l^2 + l^2/4 - l^2 cos
theta``, hence ``tau = dV/dtheta = 1/2 k l^2 sin(theta)`` (`seed_spring_torque`, checked
against a MuJoCo spatial tendon spring).  A linear torsional spring, MuJoCo's joint
stiffness, gives ``k_theta (theta - theta_ref)`` instead; the two agree to first order
with ``k_theta = 1/2 k l^2`` and differ by ``1 - sin(theta)/theta`` (17 % at 60 deg).
The seed's joint-1 term summing ``sin theta_1 + sin theta_2`` has no derivation given.

All functions overwrite ``data.qpos/qvel/qacc`` and its derived quantities; SI units.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from grasp_env.mechanics.checks import as_vector
from grasp_env.mechanics.statics import HINGE, SLIDE, gravity_torques, joint_spring_torques

Vector = Sequence[float] | np.ndarray

__all__ = [
    "closing_trajectory",
    "compare_torques",
    "format_torque_table",
    "inverse_dynamics",
    "lagrange_terms",
    "minimum_jerk_trajectory",
    "seed_spring_torque",
    "simplified_lagrange_torques",
    "summarize_torque_comparison",
]



def _series(value: object, name: str, width: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != width or arr.shape[0] == 0:
        raise ValueError(f"{name} must have shape (N, {width}) with N >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


# ------------------------------------------------------------------------- exact torques
def inverse_dynamics(model: mujoco.MjModel, data: mujoco.MjData, qpos: Vector, qvel: Vector,
                     qacc: Vector) -> np.ndarray:
    """Exact generalised force (nv,) that yields ``qacc`` at ``(qpos, qvel)``: ``qfrc_inverse``.

    ``tau = M qdd + C qd + g - qfrc_passive - qfrc_constraint`` (``mujoco.mj_inverse``,
    continuous time); actuator forces are *not* subtracted, so ``tau`` is what actuators
    plus ``qfrc_applied`` must provide together.
    """
    data.qpos[:] = as_vector(qpos, "qpos", model.nq)
    data.qvel[:] = as_vector(qvel, "qvel", model.nv)
    data.qacc[:] = as_vector(qacc, "qacc", model.nv)
    mujoco.mj_inverse(model, data)
    return np.array(data.qfrc_inverse)


def lagrange_terms(model: mujoco.MjModel, data: mujoco.MjData, qpos: Vector, qvel: Vector,
                   qacc: Vector) -> dict[str, np.ndarray]:
    """The Euler-Lagrange terms at one state, each (nv,), from MuJoCo.

    Keys: ``inertia_diag = diag(M) qdd``, ``inertia_offdiag = (M - diag(M)) qdd``,
    ``coriolis = C(q, qd) qd`` (``qfrc_bias`` minus its zero-velocity value), ``gravity``
    (``qfrc_bias`` at zero velocity, net of MuJoCo's passive gravity compensation
    ``body_gravcomp`` if the model uses it, see `statics.gravity_torques`),
    ``damping = c_d qd`` and ``spring = k (q - q_spring)`` (both linear; nonlinear ``*poly``
    coefficients raise ValueError).  Their sum is ``mj_inverse``'s torque when the model has
    no tendon springs/dampers, fluid forces or active constraints.
    """
    q = as_vector(qpos, "qpos", model.nq)
    qd = as_vector(qvel, "qvel", model.nv)
    qdd = as_vector(qacc, "qacc", model.nv)
    if np.any(np.asarray(model.dof_dampingpoly) != 0):
        raise ValueError("model.dof_dampingpoly is nonzero: only linear damping is modelled")
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mujoco.mj_fwdPosition(model, data)
    mujoco.mj_comVel(model, data)
    gravity = np.zeros(model.nv)
    mujoco.mj_rne(model, data, 0, gravity)
    data.qvel[:] = qd
    mujoco.mj_comVel(model, data)
    bias = np.zeros(model.nv)
    mujoco.mj_rne(model, data, 0, bias)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    diag = np.diag(mass)
    damper_off = bool(int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_DAMPER))
    return {
        "inertia_diag": diag * qdd,
        "inertia_offdiag": mass @ qdd - diag * qdd,
        "coriolis": bias - gravity,
        "gravity": -gravity_torques(model, data, include_gravcomp=True),
        "damping": np.asarray(model.dof_damping, dtype=float) * qd * (not damper_off),
        "spring": -joint_spring_torques(model, q),
    }


def simplified_lagrange_torques(model: mujoco.MjModel, data: mujoco.MjData, qpos: Vector,
                                qvel: Vector, qacc: Vector) -> np.ndarray:
    """The seed's simplified model (nv,): ``diag(M) qdd + g + c_d qd + k (q - q_spring)``.

    No off-diagonal inertia, no Coriolis/centrifugal terms, and no tendon springs/dampers,
    fluid or constraint forces (which ``inverse_dynamics`` includes); gravity is net of
    passive ``gravcomp`` as in MuJoCo.  It is exact for decoupled joints (diagonal M, e.g. a
    single hinge) and, at rest (``qd = qdd = 0``), for any model whose passive forces are
    joint springs, joint damping and gravity compensation.
    """
    t = lagrange_terms(model, data, qpos, qvel, qacc)
    return t["inertia_diag"] + t["gravity"] + t["damping"] + t["spring"]


def seed_spring_torque(
    theta: float | np.ndarray, l: float, k: float
) -> np.ndarray:
    """The seed's ``1/2 l^2 sin(theta)`` with the missing stiffness restored: ``1/2 k l^2 sin``.

    ``k`` in N/m, ``l`` in m, ``theta`` in rad; the magnitude of the restoring torque of a
    zero-rest-length linear spring between points at distances ``l`` and ``l/2`` from the
    pivot, ``theta`` the angle between them (derivation in the module docstring).
    """
    th = np.asarray(theta, dtype=float)
    for name, value in (("theta", th), ("l", l), ("k", k)):
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise ValueError(f"{name} must be finite, got {value}")
    if l <= 0:
        raise ValueError(f"l must be > 0, got {l}")
    if k < 0:
        raise ValueError(f"k must be >= 0, got {k}")
    return 0.5 * k * l * l * np.sin(th)


# ------------------------------------------------------------------------- trajectories
def minimum_jerk_trajectory(
    q_start: Sequence[float] | np.ndarray,
    q_end: Sequence[float] | np.ndarray,
    duration: float,
    num_points: int = 101,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk motion ``q(t) = q0 + (q1 - q0) s(t/T)``, ``s = 10u^3 - 15u^4 + 6u^5``.

    Returns ``(t, q, qd, qdd)`` with shapes (N,), (N, n), (N, n), (N, n); velocity and
    acceleration are zero at both ends, as in a smooth finger closing.
    """
    q0 = np.asarray(q_start, dtype=float)
    q1 = np.asarray(q_end, dtype=float)
    if q0.ndim != 1 or not np.all(np.isfinite(q0)):
        raise ValueError(f"q_start must be a finite 1-D array, got {q_start!r}")
    if q1.shape != q0.shape or not np.all(np.isfinite(q1)):
        raise ValueError(f"q_end must be finite with the shape of q_start {q0.shape}")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be finite and > 0, got {duration}")
    if int(num_points) != num_points or num_points < 2:
        raise ValueError(f"num_points must be an int >= 2, got {num_points}")
    t = np.linspace(0.0, duration, int(num_points))
    u = t / duration
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    ds = (30 * u**2 - 60 * u**3 + 30 * u**4) / duration
    dds = (60 * u - 180 * u**2 + 120 * u**3) / duration**2
    dq = q1 - q0
    return t, q0 + np.outer(s, dq), np.outer(ds, dq), np.outer(dds, dq)


def closing_trajectory(
    model: mujoco.MjModel,
    targets: Mapping[str, float],
    duration: float = 1.0,
    num_points: int = 101,
    q_start: Sequence[float] | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk motion of named hinge/slide joints to target positions (rad or m).

    Other joints stay at ``q_start`` (default ``model.qpos0``) at rest.  Returns
    ``(t, qpos (N, nq), qvel (N, nv), qacc (N, nv))`` for `compare_torques`.
    """
    if not targets:
        raise ValueError("targets must name at least one joint")
    base = np.array(model.qpos0) if q_start is None else as_vector(q_start, "q_start", model.nq)
    qadr, dadr, goal = [], [], []
    for name, value in targets.items():
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ValueError(f"targets: no joint named {name!r}")
        if int(model.jnt_type[jid]) not in (HINGE, SLIDE):
            raise ValueError(f"targets: joint {name!r} is not a hinge or slide joint")
        if not np.isfinite(value):
            raise ValueError(f"targets: value for {name!r} must be finite, got {value}")
        qadr.append(int(model.jnt_qposadr[jid]))
        dadr.append(int(model.jnt_dofadr[jid]))
        goal.append(float(value))
    t, q, qd, qdd = minimum_jerk_trajectory(base[qadr], goal, duration, num_points)
    n = t.size
    qpos = np.tile(base, (n, 1))
    qvel = np.zeros((n, model.nv))
    qacc = np.zeros((n, model.nv))
    qpos[:, qadr] = q
    qvel[:, dadr] = qd
    qacc[:, dadr] = qdd
    return t, qpos, qvel, qacc


# -------------------------------------------------------------------------- comparison
def compare_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qacc: np.ndarray,
) -> dict[str, np.ndarray]:
    """Exact vs simplified torques along a trajectory; every value is (N, nv) in N m.

    Keys: ``full`` (`inverse_dynamics`), ``simplified`` (`simplified_lagrange_torques`),
    ``difference = full - simplified``, and its parts ``inertia_offdiag``, ``coriolis`` and
    ``other`` (the rest: tendon springs/damping, gravity compensation, constraints, fluid);
    ``dynamic = M qdd + C qd``, the exact velocity/acceleration-dependent part that the
    simplification approximates (gravity, springs and damping it keeps exactly).
    """
    qp = _series(qpos, "qpos", model.nq)
    qv = _series(qvel, "qvel", model.nv)
    qa = _series(qacc, "qacc", model.nv)
    if not qp.shape[0] == qv.shape[0] == qa.shape[0]:
        raise ValueError(f"qpos, qvel, qacc must have the same length, got "
                         f"{qp.shape[0]}, {qv.shape[0]}, {qa.shape[0]}")
    n = qp.shape[0]
    out = {key: np.zeros((n, model.nv)) for key in
           ("full", "simplified", "inertia_offdiag", "coriolis", "dynamic")}
    for i in range(n):
        terms = lagrange_terms(model, data, qp[i], qv[i], qa[i])
        out["simplified"][i] = (terms["inertia_diag"] + terms["gravity"] + terms["damping"]
                                + terms["spring"])
        out["inertia_offdiag"][i] = terms["inertia_offdiag"]
        out["coriolis"][i] = terms["coriolis"]
        out["dynamic"][i] = (terms["inertia_diag"] + terms["inertia_offdiag"]
                             + terms["coriolis"])
        out["full"][i] = inverse_dynamics(model, data, qp[i], qv[i], qa[i])
    out["difference"] = out["full"] - out["simplified"]
    out["other"] = out["difference"] - out["inertia_offdiag"] - out["coriolis"]
    return out


def _dof_names(model: mujoco.MjModel) -> list[str]:
    names = []
    for dof in range(model.nv):
        jid = int(model.dof_jntid[dof])
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, jid) or f"joint{jid}"
        offset = dof - int(model.jnt_dofadr[jid])
        names.append(name if offset == 0 and int(model.jnt_type[jid]) in (HINGE, SLIDE)
                     else f"{name}[{offset}]")
    return names


def _ratio(num: float, den: float) -> float:
    if den > 0:
        return num / den
    return 0.0 if num == 0 else float("inf")


def summarize_torque_comparison(
    comparison: Mapping[str, np.ndarray],
    model: mujoco.MjModel | None = None,
    dof_ids: Sequence[int] | None = None,
) -> dict[str, dict[str, float]]:
    """Per-dof maxima over the trajectory (N m) and the relative error.

    ``{dof_name: {max_abs_full, max_abs_simplified, max_abs_difference, relative_error,
    relative_error_dynamic, max_abs_offdiag, max_abs_coriolis}}`` with ``relative_error =
    max|difference| / max|full|`` and ``relative_error_dynamic = max|difference| /
    max|M qdd + C qd|`` (0 when both are zero, inf when only the denominator is).
    Names come from ``model`` (joint names) when given, else ``dof0, dof1, ...``.
    """
    for key in ("full", "simplified", "difference"):
        if key not in comparison:
            raise ValueError(f"comparison must contain {key!r} (from compare_torques)")
    full = np.asarray(comparison["full"])
    nv = full.shape[1]
    names = _dof_names(model) if model is not None else [f"dof{i}" for i in range(nv)]
    if len(names) != nv:
        raise ValueError(f"model has {len(names)} dofs but comparison has {nv}")
    ids = range(nv) if dof_ids is None else list(dof_ids)
    summary: dict[str, dict[str, float]] = {}
    for i in ids:
        if not 0 <= i < nv:
            raise ValueError(f"dof_ids entry {i} out of range [0, {nv})")
        mf = float(np.max(np.abs(full[:, i])))
        md = float(np.max(np.abs(comparison["difference"][:, i])))
        row = {
            "max_abs_full": mf,
            "max_abs_simplified": float(np.max(np.abs(comparison["simplified"][:, i]))),
            "max_abs_difference": md,
            "relative_error": _ratio(md, mf),
        }
        if "dynamic" in comparison:
            row["relative_error_dynamic"] = _ratio(
                md, float(np.max(np.abs(comparison["dynamic"][:, i]))))
        for key, label in (("inertia_offdiag", "max_abs_offdiag"),
                           ("coriolis", "max_abs_coriolis")):
            if key in comparison:
                row[label] = float(np.max(np.abs(comparison[key][:, i])))
        summary[names[i]] = row
    return summary


def format_torque_table(summary: Mapping[str, Mapping[str, float]]) -> str:
    """A fixed-width text table of `summarize_torque_comparison` (torques in mN m)."""
    def pct(value: float) -> str:
        return f"{100 * value:7.2f}%" if np.isfinite(value) else f"{'inf':>8}"

    header = (f"{'dof':<16} {'max|full|':>11} {'max|simpl|':>11} {'max|diff|':>11} "
              f"{'rel.err':>8} {'rel.dyn':>8} {'offdiag':>9} {'coriolis':>9}")
    lines = [header, "-" * len(header)]
    for name, row in summary.items():
        lines.append(
            f"{name:<16} {1e3 * row['max_abs_full']:11.4f} "
            f"{1e3 * row['max_abs_simplified']:11.4f} {1e3 * row['max_abs_difference']:11.4f} "
            f"{pct(row['relative_error'])} {pct(row.get('relative_error_dynamic', np.nan))} "
            f"{1e3 * row.get('max_abs_offdiag', np.nan):9.4f} "
            f"{1e3 * row.get('max_abs_coriolis', np.nan):9.4f}"
        )
    lines.append("torques in mN m (mN for slide joints); rel.err = max|diff| / max|full|;")
    lines.append("rel.dyn = max|diff| / max|M qdd + C qd|; offdiag, coriolis: max|.| of the "
                 "dropped terms")
    return "\n".join(lines)


# ------------------------------------------------------------------------------- CLI
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m grasp_env.mechanics.dynamics MODEL.xml``: closing-motion torque table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="MJCF file")
    parser.add_argument("--fraction", type=float, default=0.8,
                        help="close every limited hinge to lower + fraction * (upper - lower)")
    parser.add_argument("--duration", type=float, default=1.0, help="motion duration, s")
    parser.add_argument("--points", type=int, default=101, help="samples along the motion")
    args = parser.parse_args(argv)
    model = mujoco.MjModel.from_xml_path(args.model)
    data = mujoco.MjData(model)
    targets = {}
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if name and int(model.jnt_type[j]) == HINGE and model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            targets[name] = lo + args.fraction * (hi - lo)
    if not targets:
        print("the model has no named, limited hinge joints to close", file=sys.stderr)
        return 2
    _, qpos, qvel, qacc = closing_trajectory(model, targets, args.duration, args.points)
    comparison = compare_torques(model, data, qpos, qvel, qacc)
    dofs = [int(model.jnt_dofadr[model.joint(n).id]) for n in targets]
    print(format_torque_table(summarize_torque_comparison(comparison, model, dofs)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
