"""The compiled grasp scene and every write the task makes to it (no task logic).

Resetting must take a few milliseconds, so the scene is compiled once and each episode's
object is written into the compiled model by the shape's writer (``grasp_env.shapes``,
checked against a fresh compile in ``tests/test_shapes.py``). Reads of MuJoCo state are
``envs.features``; this module holds the writes: the object, its start pose, the settle
phase's support and damper, the release, the tendon commands, the
external disturbance wrench.
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasp_env import constants as C
from grasp_env.envs.features import SceneIds
from grasp_env.hand.params import HandParams
from grasp_env.hand.scene import build_scene, release_support
from grasp_env.shapes import ObjectShape, SceneObject, ShapeWriter

__all__ = ["SETTLE_DAMPING", "GraspScene", "compile_scene", "resolve_ids",
           "tendon_max_tensions"]

#: Settle phase: the object is weightless and held by a viscous "hand-over" damper on its
#: free joint (N s/m for translation, N m s/rad for rotation), so closing fingers can
#: centre it but not knock it away. Both are removed at release.
SETTLE_DAMPING = (200.0, 2.0)


def compile_scene(params: HandParams, shape: ObjectShape) -> mujoco.MjModel:
    """Compile the hand + object scene; ``shape`` is the reference every reset rescales.

    A hand size MuJoCo cannot compile (degenerate links) raises ValueError naming it."""
    try:
        return build_scene(params, obj=SceneObject(shape)).compile()
    except ValueError as exc:
        raise ValueError(f"hand_length={params.hand_length!r}, hand_breadth="
                         f"{params.hand_breadth!r}: MuJoCo cannot compile this hand "
                         f"({str(exc).strip()})") from exc


def resolve_ids(model: mujoco.MjModel) -> SceneIds:
    """All ids the env needs, from ``grasp_env.constants`` (raises KeyError on a missing name)."""
    n_f = len(C.FINGERS)
    geom_finger = -np.ones(model.ngeom, dtype=np.int64)
    for i, f in enumerate(C.FINGERS):
        for g in (*C.LINK_GEOMS[f], C.PAD_GEOMS[f]):
            geom_finger[model.geom(g).id] = i
    geom_finger[model.geom(C.PALM_GEOM).id] = n_f
    obj_body = model.body(C.OBJECT_BODY).id
    obj_geoms = np.flatnonzero(model.geom_bodyid == obj_body)
    mask = np.zeros(model.ngeom, dtype=bool)
    mask[obj_geoms] = True
    mask.flags.writeable = False
    geom_finger.flags.writeable = False
    joints = [model.joint(j).id for j in C.ALL_JOINTS]
    obj_joint = model.joint(C.OBJECT_JOINT).id
    touch = np.array([model.sensor_adr[model.sensor(C.TOUCH_SENSORS[f]).id] for f in C.FINGERS])
    return SceneIds(
        object_body=obj_body,
        object_geoms=obj_geoms,
        palm_body=model.body(C.PALM_BODY).id,
        geom_finger=geom_finger,
        n_fingers=n_f,
        tip_sites=np.array([model.site(C.FINGERTIP_SITES[f]).id for f in C.FINGERS]),
        tendons=np.array([model.tendon(t).id for t in C.ALL_TENDONS]),
        actuators=np.array([model.actuator(a).id for a in C.ALL_ACTUATORS]),
        hand_qpos=np.array([model.jnt_qposadr[j] for j in joints]),
        hand_dof=np.array([model.jnt_dofadr[j] for j in joints]),
        object_qpos=int(model.jnt_qposadr[obj_joint]),
        object_dof=int(model.jnt_dofadr[obj_joint]),
        touch_adr=touch,
        object_geom_mask=mask,
        touch_all=np.r_[touch, model.sensor_adr[model.sensor(C.PALM_TOUCH_SENSOR).id]]
        .astype(int),
    )


def tendon_max_tensions(model: mujoco.MjModel, actuators: np.ndarray) -> np.ndarray:
    """T_max (N) of each tendon motor: ``ctrlrange = [-T_max, 0]`` (pulling is negative)."""
    lo, hi = model.actuator_ctrlrange[actuators].T
    if np.any(hi != 0.0) or np.any(lo >= 0.0):
        raise ValueError("tendon actuators must have ctrlrange [-T_max, 0]")
    return -lo.copy()


class GraspScene:
    """The compiled model and data of one env, and the writes an episode makes to them."""

    def __init__(self, params: HandParams, shape: ObjectShape, object_condim: int,
                 torsion: float) -> None:
        self.model = compile_scene(params, shape)
        self.data = mujoco.MjData(self.model)
        self.ids = resolve_ids(self.model)
        m = self.model
        self.object_geom = m.geom(C.OBJECT_GEOM).id
        m.geom_condim[self.object_geom] = object_condim
        m.geom_friction[self.object_geom, 1] = torsion
        self.writer: ShapeWriter = shape.bind(m, self.object_geom)
        self.t_max = tendon_max_tensions(m, self.ids.actuators)
        self.t_max.flags.writeable = False
        self._support_mocap = int(m.body(C.SUPPORT_BODY).mocapid[0])
        self._support_half_z = float(m.geom_size[m.geom(C.SUPPORT_GEOM).id, 2])

    def load_object(self, obj: SceneObject) -> None:
        """Write ``obj`` (size, mass, inertia, friction) into the model and start the settle
        phase (weightless, damped); reset the data to the springs' rest pose."""
        m, d, ids = self.model, self.data, self.ids
        self.writer.write(m, obj.shape, obj.mass)
        m.geom_friction[self.object_geom, 0] = obj.mu
        m.body_gravcomp[ids.object_body] = 1.0
        m.dof_damping[ids.object_dof:ids.object_dof + 3] = SETTLE_DAMPING[0]
        m.dof_damping[ids.object_dof + 3:ids.object_dof + 6] = SETTLE_DAMPING[1]
        mujoco.mj_resetData(m, d)
        mujoco.mj_setConst(m, d)
        d.qpos[ids.hand_qpos] = m.qpos_spring[ids.hand_qpos]  # the springs' rest pose
        mujoco.mj_kinematics(m, d)

    def place_object(self, shape: ObjectShape, pos: np.ndarray, quat: np.ndarray) -> None:
        """Object at ``pos``/``quat`` (world); a shape that rests on the support gets the
        support column under it, others have it parked. Runs ``mj_forward``."""
        m, d, ids = self.model, self.data, self.ids
        d.qpos[ids.object_qpos:ids.object_qpos + 3] = pos
        d.qpos[ids.object_qpos + 3:ids.object_qpos + 7] = quat
        if shape.rests_on_support:
            top = pos[2] - 0.5 * shape.height
            d.mocap_pos[self._support_mocap] = [pos[0], pos[1], top - self._support_half_z]
        else:
            release_support(m, d)
        mujoco.mj_forward(m, d)

    def shift_object(self, shape: ObjectShape, shift: np.ndarray) -> None:
        """Translate the object (and the support under it, if it rests on one); mj_forward."""
        d, ids = self.data, self.ids
        d.qpos[ids.object_qpos:ids.object_qpos + 3] += shift
        if shape.rests_on_support:
            d.mocap_pos[self._support_mocap] += shift
        mujoco.mj_forward(self.model, d)

    def release(self) -> None:
        """End of the settle phase: support, damper and gravity compensation removed."""
        m, ids = self.model, self.ids
        release_support(m, self.data)
        m.body_gravcomp[ids.object_body] = 0.0
        m.dof_damping[ids.object_dof:ids.object_dof + 6] = 0.0

    def command(self, tension: np.ndarray) -> None:
        """Tendon tensions (N, >= 0) to the motors (a pulling cable is a negative force)."""
        self.data.ctrl[self.ids.actuators] = -tension

    def push_object(self, wrench: np.ndarray) -> None:
        """External wrench on the object (world force N, torque N m, about its com) for the
        next physics steps: ``data.xfrc_applied`` (``envs.disturbance`` decides it)."""
        self.data.xfrc_applied[self.ids.object_body] = wrench

    def reset_to_finite_state(self) -> None:
        """After a blow-up: MuJoCo's default state, so the last observation is finite."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
