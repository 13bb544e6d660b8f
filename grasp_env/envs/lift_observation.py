"""The lift tasks' observation: the hold tasks' vector (``envs.observation``) + wrist and table.

The first block is the hold tasks' layout, filled by the same builder (palm-frame object
pose and velocity, fingertips, touch, ...; ``phase`` there reads 0 before lift-off, 1
after); then the wrist state and the object's pose relative to the table.
"""

from __future__ import annotations

from collections import OrderedDict

import mujoco
import numpy as np
from gymnasium import spaces

from grasp_env.envs import features as F
from grasp_env.envs.kernels import clipped_float32, fill_lift_extra
from grasp_env.envs.observation import OBS_CLIP, OBSERVATION_DOC, ObservationBuilder

__all__ = ["LIFT_OBSERVATION_DOC", "LiftObservationBuilder", "lift_observation_layout"]

#: Blocks added after the hold tasks' layout: name -> size.
_EXTRA = OrderedDict(wrist_pos=6, wrist_vel=6, wrist_target=6, obj_table_pos=3,
                     obj_table_quat=4, object_rise=1)

LIFT_OBSERVATION_DOC: dict[str, str] = {
    **OBSERVATION_DOC,
    "phase": "0 before lift-off, 1 after (see Episode End)",
    "wrist_pos": "wrist joints (x, y, z m along world axes from the mounting pose; yaw, pitch, "
                 "roll rad)",
    "wrist_vel": "wrist joint velocities, m/s and rad/s",
    "wrist_target": "wrist servo targets (same units; what the wrist commands move)",
    "obj_table_pos": "object frame origin in the table frame (table-top centre, world "
                        "axes), m",
    "obj_table_quat": "object orientation in the table frame (w, x, y, z), w >= 0",
    "object_rise": "object centre's height above its resting pose, m",
}


def lift_observation_layout(hold_layout: OrderedDict[str, int]) -> OrderedDict[str, int]:
    """Ordered ``name -> size`` of the lift observation (the hold layout, then the extras)."""
    return OrderedDict(**hold_layout, **_EXTRA)


class LiftObservationBuilder:
    """The lift observation space of one scene and a reusable buffer to assemble it in."""

    def __init__(self, ids: F.SceneIds, wrist_qpos: np.ndarray, wrist_dof: np.ndarray) -> None:
        hold = ObservationBuilder(ids)
        self.layout = lift_observation_layout(hold.layout)
        self.size = sum(self.layout.values())
        self.space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.size,), np.float32)
        self._wrist_qpos, self._wrist_dof = wrist_qpos, wrist_dof
        self._buf = np.zeros(self.size)
        self._hold_size = hold.size
        self._hold_buf = self._buf[:hold.size]  # a view: the hold blocks are written in place

    def build(self, data: mujoco.MjData, ids: F.SceneIds, tension_fraction: np.ndarray,
              lifted: float, time: float, dims: np.ndarray, wrist_target: np.ndarray,
              rise: float) -> np.ndarray:
        """A new float32 observation (never sharing memory), finite and within the bounds:
        the hold blocks (``features.observation_into``), then the extras
        (``kernels.fill_lift_extra``); NaN reads 0 and +-inf the bound, as in the hold
        tasks."""
        d = data
        F.observation_into(self._hold_buf, d, ids, tension_fraction, lifted, time, dims)
        fill_lift_extra(self._buf, self._hold_size, d.qpos, self._wrist_qpos, d.qvel,
                        self._wrist_dof, wrist_target, d.xpos, d.xquat, ids.object_body, rise)
        return clipped_float32(self._buf, OBS_CLIP)
