"""Linear spring torques of a MuJoCo model's joints and tendons, as MuJoCo applies them.

Computed from the model (``jnt_stiffness``, ``qpos_spring``, ``tendon_lengthspring``) so that
callers need not run the passive stage; equal to ``data.qfrc_spring`` (tested). Nonlinear
springs (``*_stiffnesspoly``, ``*_springyield``) are refused by :func:`check_linear_springs`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasp_env.mechanics.checks import as_vector
from grasp_env.mechanics.statics.joint_torques import BALL, FREE, HINGE, SLIDE
from grasp_env.mechanics.statics.tendon_arms import tendon_moment_arms

__all__ = ["check_linear_springs", "joint_spring_torques", "spring_torques", "springs_disabled",
           "tendon_spring_forces"]


def springs_disabled(model: mujoco.MjModel) -> bool:
    """Whether the model disables springs (``mjDSBL_SPRING``): MuJoCo then applies none."""
    return bool(int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_SPRING))


def check_linear_springs(model: mujoco.MjModel) -> None:
    """ValueError naming the field when the model has a nonlinear spring (not modelled here)."""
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
    check_linear_springs(model)
    q = as_vector(qpos, "qpos", model.nq)
    tau = np.zeros(model.nv)
    if springs_disabled(model):  # mjDSBL_SPRING: MuJoCo applies none either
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
    check_linear_springs(model)
    length = np.asarray(data.ten_length, dtype=float)
    lo, hi = np.asarray(model.tendon_lengthspring, dtype=float).reshape(-1, 2).T
    k = np.asarray(model.tendon_stiffness, dtype=float) * (not springs_disabled(model))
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
