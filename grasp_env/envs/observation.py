"""The grasp tasks' observation: its layout, the meaning of each block, and its assembly.

The layout (:func:`observation_layout`) and :data:`OBSERVATION_DOC` are what the docstring's
table is rendered from; :class:`ObservationBuilder` fills the vector from MuJoCo state
(``features.observation_into``) and the task's own quantities.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import mujoco
import numpy as np
from gymnasium import spaces

from grasp_env import constants as C
from grasp_env.envs import features as F
from grasp_env.envs.kernels import clipped_float32

__all__ = ["OBSERVATION_DOC", "OBS_CLIP", "ObservationBuilder", "observation_layout",
           "observation_slice"]

#: Observation bound: values are clipped to +-OBS_CLIP (only a blown-up simulation reaches it).
OBS_CLIP = 1e6


def observation_layout(n_joints: int = C.NUM_JOINTS, n_tendons: int = len(C.ALL_TENDONS),
                       n_fingers: int = len(C.FINGERS),
                       object_props: bool = False) -> OrderedDict[str, int]:
    """Ordered ``name -> size`` of the observation vector (the documented layout);
    ``object_props`` appends the known object's weight, friction and crush limit (v1)."""
    layout = OrderedDict(
        joint_pos=n_joints,
        joint_vel=n_joints,
        tendon_length=n_tendons,
        tendon_tension=n_tendons,
        fingertip_pos=3 * n_fingers,
        object_pos=3,
        object_quat=4,
        object_linvel=3,
        object_angvel=3,
        touch=n_fingers + 1,
        phase=1,
        time=1,
        object_dims=2,
    )
    if object_props:
        layout["object_props"] = 3
    return layout


def observation_slice(layout: dict[str, int], name: str) -> slice:
    """Where the block ``name`` of an observation layout (``env.unwrapped.obs_layout``) lies."""
    if name not in layout:
        raise KeyError(f"no observation block {name!r}; the blocks are {list(layout)}")
    names = list(layout)
    start = sum(layout[n] for n in names[:names.index(name)])
    return slice(start, start + layout[name])


OBSERVATION_DOC: dict[str, str] = {
    "joint_pos": "hinge angles, rad (order of grasp_env.constants.ALL_JOINTS)",
    "joint_vel": "hinge angular velocities, rad/s",
    "tendon_length": "fixed-tendon lengths, m (ALL_TENDONS order)",
    "tendon_tension": "applied tension / T_max of each tendon, in [0, 1]",
    "fingertip_pos": "fingertip sites (thumb, index, middle, ring), palm frame, m",
    "object_pos": "object frame origin (bounding-box centre), palm frame, m",
    "object_quat": "object orientation in the palm frame (w, x, y, z), w >= 0",
    "object_linvel": "object origin velocity (free-joint qvel), palm axes, m/s",
    "object_angvel": "object angular velocity (free-joint qvel), palm axes, rad/s",
    "touch": "touch-sensor normal force per fingertip pad, then palm, N",
    "phase": "0 before the support is released, 1 after",
    "time": "elapsed steps / the episode's step limit (see Episode End), in [0, 1]",
    "object_dims": "known shape: (radius or base side, height), m",
    "object_props": "known object (``observe_object=True``, v1): weight m g (N), friction "
                    "mu, crush limit (N of grip force, 0 when objects never crush)",
}


class ObservationBuilder:
    """The observation space of one scene and a reusable buffer to assemble it in."""

    def __init__(self, ids: F.SceneIds, object_props: bool = False) -> None:
        self.layout = observation_layout(len(ids.hand_qpos), len(ids.tendons), ids.n_fingers,
                                         object_props)
        self.size = sum(self.layout.values())
        self._props_at = self.size - 3 if object_props else None
        self.space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.size,), np.float32)
        self._buf = np.zeros(self.size)

    def build(self, data: mujoco.MjData, ids: F.SceneIds, tension_fraction: np.ndarray,
              phase: float, time: float, dims: np.ndarray,
              props: np.ndarray | None = None) -> np.ndarray:
        """A new float32 observation (never sharing memory), finite and within the bounds;
        ``props`` (weight N, mu, crush limit N) fills the ``object_props`` block if any."""
        buf = self._buf
        F.observation_into(buf, data, ids, tension_fraction, phase, time, dims)
        if self._props_at is not None:
            buf[self._props_at:] = props
        if not math.isfinite(float(buf @ buf)):
            np.nan_to_num(buf, copy=False, nan=0.0)
        return clipped_float32(buf, OBS_CLIP)  # = np.clip(buf, -OBS_CLIP, OBS_CLIP) as float32
