"""An actuated wrist for the hand: 3 slides and 3 hinges on the palm, position-servoed.

The hand model (``hand.model``) is mounted fixed; :func:`add_wrist` turns its palm into the
end of a 6-dof arm, so the hand itself stays task-free and the wrist is a separate part of
the model. Joints, in order, all on the palm body (MuJoCo applies a body's joints in order,
each in the frame the previous ones left):

* ``wrist_x``, ``wrist_y``, ``wrist_z``: slides along the world axes (the palm's mounting
  orientation is undone in their axes), metres from the mounting pose;
* ``wrist_yaw``: hinge about the world vertical through the palm-frame origin;
* ``wrist_pitch``: hinge about the palm normal (palm z), tilting the fingers up/down;
* ``wrist_roll``: hinge about the finger axis (palm x), turning the palm face.

Each joint has a position actuator ``act_<joint>`` (ctrl = target, within the joint range;
gains :data:`SLIDE_GAINS` / :data:`HINGE_GAINS`, force limits :data:`SLIDE_FORCE` /
:data:`HINGE_TORQUE`), so the arm is a stiff servo a task commands by moving targets, at
most :data:`MAX_LINEAR_SPEED` / :data:`MAX_ANGULAR_SPEED` (a human arm: ~0.5 m/s, ~2 rad/s).
The hand's own weight is gravity-compensated (palm ``gravcomp`` 1; the fingers already are),
so the servos carry only the payload and the contact forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env import constants
from grasp_env.hand.model import LIMIT_SOLIMP, LIMIT_SOLREF

__all__ = ["HINGE_GAINS", "HINGE_TORQUE", "MAX_ANGULAR_SPEED", "MAX_LINEAR_SPEED",
           "SLIDE_FORCE", "SLIDE_GAINS", "WRIST_ACTUATORS", "WRIST_ARMATURE", "WRIST_JOINTS",
           "WristLimits", "add_wrist"]

#: Wrist joints in model order (3 slides, then 3 hinges).
WRIST_JOINTS: tuple[str, ...] = ("wrist_x", "wrist_y", "wrist_z", "wrist_yaw", "wrist_pitch",
                                 "wrist_roll")
WRIST_ACTUATORS: tuple[str, ...] = tuple(f"act_{j}" for j in WRIST_JOINTS)
#: Speed limits of the commanded targets: order of a human arm's reaching motions.
MAX_LINEAR_SPEED = 0.5  # m/s
MAX_ANGULAR_SPEED = 2.0  # rad/s
#: Position-servo gains (kp, kv): slides N/m, N s/m; hinges N m/rad, N m s/rad. With the
#: armature below both are about critically damped; a target ramped at the speed limit is
#: followed with a lag of kv/kp x speed (slides ~6 mm at 0.5 m/s, hinges ~0.06 rad at
#: 2 rad/s; ``tests/test_lift_model.py`` measures it).
SLIDE_GAINS = (5000.0, 60.0)
HINGE_GAINS = (50.0, 1.5)
#: Servo force limits: enough for the payload (<= 0.25 kg) plus accelerations, small enough
#: that a hand pressed onto the table does not crush through it.
SLIDE_FORCE = 20.0  # N
HINGE_TORQUE = 2.0  # N m
#: Rotor-like inertia added to each wrist dof (kg for slides, kg m^2 for hinges): it keeps
#: the stiff servo stable at the 2 ms timestep.
WRIST_ARMATURE = (0.05, 0.005)


@dataclass(frozen=True)
class WristLimits:
    """Joint ranges of the wrist, relative to the mounting pose: slides (low, high) in m
    along world x, y, z; hinges (low, high) in rad."""

    x: tuple[float, float] = (-0.15, 0.15)
    y: tuple[float, float] = (-0.10, 0.25)
    z: tuple[float, float] = (-0.15, 0.25)
    yaw: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    pitch: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    roll: tuple[float, float] = (-math.pi / 2, math.pi / 2)

    def __post_init__(self) -> None:
        for name in ("x", "y", "z", "yaw", "pitch", "roll"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < 0.0 < hi):
                raise ValueError(f"wrist {name} range must be finite with low < 0 < high (the "
                                 f"mounting pose inside it), got {(lo, hi)!r}")

    def ranges(self) -> np.ndarray:
        """(6, 2) ranges in :data:`WRIST_JOINTS` order."""
        return np.array([self.x, self.y, self.z, self.yaw, self.pitch, self.roll])


def add_wrist(spec: mujoco.MjSpec, limits: WristLimits | None = None) -> mujoco.MjSpec:
    """Give the palm of a hand built by ``build_hand`` a 6-dof servoed wrist (in place).

    Call before anything else adds joints, so the wrist dofs come first. Returns ``spec``.
    """
    limits = WristLimits() if limits is None else limits
    palm = spec.body(constants.PALM_BODY)
    if palm is None:
        raise ValueError(f"the spec has no body {constants.PALM_BODY!r} (build it with build_hand)")
    if len(palm.joints) != 0:
        raise ValueError("the palm already has joints: add_wrist was applied twice")
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(palm.quat, dtype=float))
    to_palm = rot.reshape(3, 3).T  # world axes expressed in the palm's mounting frame
    axes = [to_palm[:, 0], to_palm[:, 1], to_palm[:, 2], to_palm[:, 2], [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0]]
    ranges = limits.ranges()
    palm.gravcomp = 1.0
    for i, (name, axis) in enumerate(zip(WRIST_JOINTS, axes, strict=True)):
        slide = i < 3
        joint = palm.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_SLIDE if slide else mujoco.mjtJoint.mjJNT_HINGE,
            axis=[float(a) for a in axis],
            pos=[0.0, 0.0, 0.0],
            range=ranges[i].tolist(),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=WRIST_ARMATURE[0 if slide else 1],
        )
        joint.solref_limit = list(LIMIT_SOLREF)  # the hand's stiff limits (< 5 deg overshoot)
        joint.solimp_limit = list(LIMIT_SOLIMP)
        kp, kv = SLIDE_GAINS if slide else HINGE_GAINS
        act = spec.add_actuator(name=f"act_{name}", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                                target=joint.name)
        act.set_to_position(kp=kp, kv=kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = ranges[i].tolist()
        limit = SLIDE_FORCE if slide else HINGE_TORQUE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit, limit]
    return spec
