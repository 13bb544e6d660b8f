"""The compiled hand + object scene and the writes every task makes to it (no task logic).

Resetting must take a few milliseconds, so the scene is compiled once and each episode's
object is written into the compiled model by the shape's writer (``grasp_env.shapes``,
checked against a fresh compile in ``tests/test_shapes.py``). Reads of MuJoCo state are
``envs.features``; this module holds the writes all tasks share: the object (size, mass,
friction, contact model), the reset to the hand's rest pose, the object's pose, the tendon
commands and the reset after a blow-up. A task adds its own (the hold tasks' support and
release, the lift tasks' wrist) in its module under ``grasp_env.tasks``.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from grasp_env import constants
from grasp_env.envs.features import SceneIds
from grasp_env.hand.params import HandParams
from grasp_env.shapes import ObjectShape, SceneObject, ShapeWriter

__all__ = ["HandScene", "compile_scene", "resolve_ids", "tendon_max_tensions"]


def compile_scene(build: Callable[[], mujoco.MjSpec], params: HandParams) -> mujoco.MjModel:
    """Build (``build()``, a hand scene for ``params``) and compile the scene; a hand size
    MuJoCo cannot compile (degenerate links) raises ValueError naming it."""
    try:
        return build().compile()
    except ValueError as exc:
        raise ValueError(f"hand_length={params.hand_length!r}, hand_breadth="
                         f"{params.hand_breadth!r}: MuJoCo cannot compile this hand "
                         f"({str(exc).strip()})") from exc


def resolve_ids(model: mujoco.MjModel) -> SceneIds:
    """All ids the env needs, from ``grasp_env.constants`` (raises KeyError on a missing name)."""
    n_f = len(constants.FINGERS)
    geom_finger = -np.ones(model.ngeom, dtype=np.int64)
    for i, f in enumerate(constants.FINGERS):
        for g in (*constants.LINK_GEOMS[f], constants.PAD_GEOMS[f]):
            geom_finger[model.geom(g).id] = i
    geom_finger[model.geom(constants.PALM_GEOM).id] = n_f
    obj_body = model.body(constants.OBJECT_BODY).id
    obj_geoms = np.flatnonzero(model.geom_bodyid == obj_body)
    mask = np.zeros(model.ngeom, dtype=bool)
    mask[obj_geoms] = True
    mask.flags.writeable = False
    geom_finger.flags.writeable = False
    joints = [model.joint(j).id for j in constants.ALL_JOINTS]
    obj_joint = model.joint(constants.OBJECT_JOINT).id
    fingers = constants.FINGERS
    touch = np.array([model.sensor_adr[model.sensor(constants.TOUCH_SENSORS[f]).id]
                      for f in fingers])
    return SceneIds(
        object_body=obj_body,
        object_geoms=obj_geoms,
        palm_body=model.body(constants.PALM_BODY).id,
        geom_finger=geom_finger,
        n_fingers=n_f,
        tip_sites=np.array([model.site(constants.FINGERTIP_SITES[f]).id for f in fingers]),
        tendons=np.array([model.tendon(t).id for t in constants.ALL_TENDONS]),
        actuators=np.array([model.actuator(a).id for a in constants.ALL_ACTUATORS]),
        hand_qpos=np.array([model.jnt_qposadr[j] for j in joints]),
        hand_dof=np.array([model.jnt_dofadr[j] for j in joints]),
        object_qpos=int(model.jnt_qposadr[obj_joint]),
        object_dof=int(model.jnt_dofadr[obj_joint]),
        touch_adr=touch,
        object_geom_mask=mask,
        touch_all=np.r_[touch, model.sensor_adr[model.sensor(constants.PALM_TOUCH_SENSOR).id]]
        .astype(int),
    )


def tendon_max_tensions(model: mujoco.MjModel, actuators: np.ndarray) -> np.ndarray:
    """T_max (N) of each tendon motor: ``ctrlrange = [-T_max, 0]`` (pulling is negative)."""
    lo, hi = model.actuator_ctrlrange[actuators].T
    if np.any(hi != 0.0) or np.any(lo >= 0.0):
        raise ValueError("tendon actuators must have ctrlrange [-T_max, 0]")
    return -lo.copy()


class HandScene:
    """The compiled model and data of one env, and the writes every episode makes to them."""

    def __init__(self, model: mujoco.MjModel, shape: ObjectShape, object_condim: int,
                 torsion: float) -> None:
        self.model = m = model
        self.data = mujoco.MjData(m)
        self.ids: SceneIds = resolve_ids(m)
        self.object_geom = m.geom(constants.OBJECT_GEOM).id
        m.geom_condim[self.object_geom] = object_condim
        m.geom_friction[self.object_geom, 1] = torsion
        self.writer: ShapeWriter = shape.bind(m, self.object_geom)
        self.t_max = tendon_max_tensions(m, self.ids.actuators)
        self.t_max.flags.writeable = False

    def write_object(self, obj: SceneObject) -> None:
        """Write ``obj`` (size, mass, inertia, friction) into the model."""
        self.writer.write(self.model, obj.shape, obj.mass)
        self.model.geom_friction[self.object_geom, 0] = obj.mu

    def reset_data(self) -> None:
        """MuJoCo's default state with the hand at its springs' rest pose."""
        m, d, ids = self.model, self.data, self.ids
        mujoco.mj_resetData(m, d)
        mujoco.mj_setConst(m, d)
        d.qpos[ids.hand_qpos] = m.qpos_spring[ids.hand_qpos]

    def set_object_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """The object's free joint at ``pos`` / ``quat`` (world; no forward pass)."""
        d, ids = self.data, self.ids
        d.qpos[ids.object_qpos:ids.object_qpos + 3] = pos
        d.qpos[ids.object_qpos + 3:ids.object_qpos + 7] = quat

    def command(self, tension: np.ndarray) -> None:
        """Tendon tensions (N, >= 0) to the motors (a pulling cable is a negative force)."""
        self.data.ctrl[self.ids.actuators] = -tension

    def reset_to_finite_state(self) -> None:
        """After a blow-up: MuJoCo's default state, so the last observation is finite."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
