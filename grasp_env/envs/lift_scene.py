"""The compiled table scene of the lift tasks and every write an episode makes to it.

Like ``envs.scene`` for the hold tasks (compile once, write each episode's object with the
shape's writer), with the wrist (``hand.wrist``) and the table (``hand.scene.
build_table_scene``) instead of the support: reset puts the object at rest on the table and
the wrist at its start pose; each step writes the tendon tensions and the wrist servo
targets. Reads of MuJoCo state stay in ``envs.features``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env import constants as C
from grasp_env.envs.features import SceneIds
from grasp_env.envs.scene import resolve_ids, tendon_max_tensions
from grasp_env.hand.params import HandParams
from grasp_env.hand.scene import build_table_scene
from grasp_env.hand.wrist import WRIST_ACTUATORS, WRIST_JOINTS, WristLimits
from grasp_env.shapes import ObjectShape, SceneObject, ShapeWriter

__all__ = ["LiftScene", "WristIds"]


@dataclass(frozen=True)
class WristIds:
    """Ids of the wrist: qpos / dof addresses of its 6 joints, its 6 actuators, their ranges
    ((6, 2): m for the slides, rad for the hinges), and the table geom."""

    qpos: np.ndarray
    dof: np.ndarray
    actuators: np.ndarray
    ranges: np.ndarray
    table_geom: int


class LiftScene:
    """The compiled model and data of one lift env, and the writes an episode makes."""

    def __init__(self, params: HandParams, shape: ObjectShape, object_condim: int = 3,
                 torsion: float = 0.0, limits: WristLimits | None = None) -> None:
        try:
            self.model = build_table_scene(params, SceneObject(shape), limits).compile()
        except ValueError as exc:
            raise ValueError(f"hand_length={params.hand_length!r}, hand_breadth="
                             f"{params.hand_breadth!r}: MuJoCo cannot compile this hand "
                             f"({str(exc).strip()})") from exc
        m = self.model
        self.data = mujoco.MjData(m)
        self.ids: SceneIds = resolve_ids(m)
        joints = [m.joint(j).id for j in WRIST_JOINTS]
        ranges = m.jnt_range[joints].copy()
        ranges.flags.writeable = False
        self.wrist = WristIds(
            qpos=m.jnt_qposadr[joints].copy(), dof=m.jnt_dofadr[joints].copy(),
            actuators=np.array([m.actuator(a).id for a in WRIST_ACTUATORS]), ranges=ranges,
            table_geom=m.geom(C.TABLE_GEOM).id)
        self.object_geom = m.geom(C.OBJECT_GEOM).id
        m.geom_condim[self.object_geom] = object_condim  # the contact model, as the hold tasks
        m.geom_friction[self.object_geom, 1] = torsion
        self.writer: ShapeWriter = shape.bind(m, self.object_geom)
        self.t_max = tendon_max_tensions(m, self.ids.actuators)
        self.t_max.flags.writeable = False

    def load_object(self, obj: SceneObject) -> None:
        """Write ``obj`` (size, mass, inertia, friction) into the model; reset the data with
        the hand at its springs' rest pose and the wrist at zero."""
        m, d, ids = self.model, self.data, self.ids
        self.writer.write(m, obj.shape, obj.mass)
        m.geom_friction[self.object_geom, 0] = obj.mu
        mujoco.mj_resetData(m, d)
        mujoco.mj_setConst(m, d)
        d.qpos[ids.hand_qpos] = m.qpos_spring[ids.hand_qpos]

    def place(self, shape: ObjectShape, xy: np.ndarray, yaw: float,
              wrist_q: np.ndarray) -> None:
        """Object at rest on the table (its base on z = 0) at ``xy``, yawed by ``yaw``;
        wrist joints and servo targets at ``wrist_q``. Runs ``mj_forward``."""
        d, ids, w = self.data, self.ids, self.wrist
        quat = np.array([np.cos(0.5 * yaw), 0.0, 0.0, np.sin(0.5 * yaw)])
        d.qpos[ids.object_qpos:ids.object_qpos + 3] = [xy[0], xy[1], 0.5 * shape.height]
        d.qpos[ids.object_qpos + 3:ids.object_qpos + 7] = quat
        d.qpos[w.qpos] = wrist_q
        d.ctrl[w.actuators] = wrist_q
        mujoco.mj_forward(self.model, d)

    def command(self, tension: np.ndarray, wrist_target: np.ndarray) -> None:
        """Tendon tensions (N, >= 0; a pulling cable is a negative motor force) and wrist
        servo targets (m, rad) to the actuators."""
        self.data.ctrl[self.ids.actuators] = -tension
        self.data.ctrl[self.wrist.actuators] = wrist_target

    def reset_to_finite_state(self) -> None:
        """After a blow-up: MuJoCo's default state, so the last observation is finite."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
