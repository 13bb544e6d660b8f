"""Generalised forces on the joints of a MuJoCo model from contacts and gravity (``J^T f``).

Conventions: the ``grasp_env.mechanics.statics`` package docstring. What the tendons and
springs must supply to hold a hand still is the negative of these (:func:`static_holding_torques`).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from grasp_env.mechanics.checks import as_vector

__all__ = ["BALL", "FREE", "HINGE", "SLIDE", "body_id", "contact_joint_torques",
           "contacts_joint_torques", "gravity_torques", "static_holding_torques"]

#: MuJoCo joint types as ints (``model.jnt_type`` entries compare unequal to the enums).
HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
BALL = int(mujoco.mjtJoint.mjJNT_BALL)
FREE = int(mujoco.mjtJoint.mjJNT_FREE)


def body_id(model: mujoco.MjModel, body: int | str, name: str = "body") -> int:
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
    bid = body_id(model, body_id_or_name, "body_id_or_name")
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
