"""The observation every task starts from: its layout, the meaning of each block, its assembly.

The engine's blocks (:func:`observation_layout`: hand, object in the palm frame, touch, phase,
time, dimensions) are followed by the task's own (``Task.observation_extras``: the hold
tasks' ``object_props``, the lift tasks' wrist and table blocks) and, with per-episode hand
sizes on (``envs.hand_sizes``), by ``hand_size``. :data:`OBSERVATION_DOC` is
what the docstrings' tables are rendered from; :class:`ObservationBuilder` fills the vector
from MuJoCo state in one compiled pass (:func:`fill_observation`, the twin of the readable
assembly in ``tests/test_env_kernels.py``), lets the task write its blocks, then clips and
casts (:func:`clipped_float32`).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Mapping

import mujoco
import numba
import numpy as np
from gymnasium import spaces

from grasp_env import constants
from grasp_env.envs.features import SceneIds

__all__ = ["OBSERVATION_DOC", "OBS_CLIP", "ObservationBuilder", "clipped_float32",
           "fill_observation", "gather_into", "copy_into", "observation_into",
           "observation_layout", "observation_slice"]

#: Observation bound: values are clipped to +-OBS_CLIP (only a blown-up simulation reaches it).
OBS_CLIP = 1e6


def observation_layout(n_joints: int = constants.NUM_JOINTS,
                       n_tendons: int = len(constants.ALL_TENDONS),
                       n_fingers: int = len(constants.FINGERS),
                       extras: Mapping[str, int] | None = None) -> OrderedDict[str, int]:
    """Ordered ``name -> size`` of the observation vector (the documented layout): the
    engine's blocks, then a task's ``extras`` (name -> size)."""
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
    layout.update(extras or {})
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
    "hand_size": ("the episode's hand (HL, HB), m; the last block, only with "
                  "hand_length_range / hand_breadth_range (docs/hand_sizes.md)"),
}

#: A task's writer of its own blocks: ``(buffer, index of its first block)``.
ExtrasWriter = Callable[[np.ndarray, int], None]


class ObservationBuilder:
    """The observation space of one scene and a reusable buffer to assemble it in."""

    def __init__(self, ids: SceneIds, extras: Mapping[str, int] | None = None) -> None:
        self.layout = observation_layout(len(ids.hand_qpos), len(ids.tendons), ids.n_fingers,
                                         extras)
        self.size = sum(self.layout.values())
        #: index of the first task block (the engine's blocks come first)
        self.extras_at = self.size - sum((extras or {}).values())
        self.space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.size,), np.float32)
        self._buf = np.zeros(self.size)

    def build(self, data: mujoco.MjData, ids: SceneIds, tension_fraction: np.ndarray,
              phase: float, time: float, dims: np.ndarray,
              write_extras: ExtrasWriter | None = None) -> np.ndarray:
        """A new float32 observation (never sharing memory), within the bounds: the engine's
        blocks, then ``write_extras(buffer, extras_at)``; NaN reads 0 and +-inf the bound."""
        buf = self._buf
        observation_into(buf, data, ids, tension_fraction, phase, time, dims)
        if write_extras is not None:
            write_extras(buf, self.extras_at)
        return clipped_float32(buf, OBS_CLIP)  # = np.clip(nan_to_num(buf), +-OBS_CLIP), float32


def observation_into(buf: np.ndarray, data: mujoco.MjData, ids: SceneIds,
                     tension_fraction: np.ndarray, phase: float, time: float,
                     dims: np.ndarray) -> None:
    """Write the engine's blocks (:func:`observation_layout`) into ``buf``: MuJoCo state in
    the palm frame, then the task's ``tension_fraction``, ``phase``, ``time`` and object
    ``dims`` (compiled, :func:`fill_observation`)."""
    d = data
    fill_observation(buf, d.qpos, d.qvel, ids.hand_qpos, ids.hand_dof, d.ten_length,
                     ids.tendons, tension_fraction, d.site_xpos, ids.tip_sites, d.xpos, d.xmat,
                     d.xquat, ids.palm_body, ids.object_body, ids.object_dof, d.sensordata,
                     ids.touch_all, phase, time, dims)


@numba.njit(cache=True)
def gather_into(buf, j, src, idx):
    """``buf[j:j + n] = src[idx]``; returns the index after the block."""
    for i in range(idx.shape[0]):
        buf[j + i] = src[idx[i]]
    return j + idx.shape[0]


@numba.njit(cache=True)
def copy_into(buf, j, src):
    """``buf[j:j + n] = src``; returns the index after the block."""
    for i in range(src.shape[0]):
        buf[j + i] = src[i]
    return j + src.shape[0]


@numba.njit(cache=True)
def fill_observation(buf, qpos, qvel, hand_qpos, hand_dof, ten_length, tendons, tension_frac,
                     site_xpos, tip_sites, xpos, xmat, xquat, palm, obj, obj_dof,
                     sensordata, touch_adr, phase, time, dims):
    """Write the engine's blocks (layout of :func:`observation_layout`) into ``buf``.

    Object velocities come from the free joint's qvel (linear: world frame at the body
    origin; angular: body frame), rotated into the palm frame.
    """
    j = gather_into(buf, 0, qpos, hand_qpos)
    j = gather_into(buf, j, qvel, hand_dof)
    j = gather_into(buf, j, ten_length, tendons)
    j = copy_into(buf, j, tension_frac)
    rp = xmat[palm].reshape(3, 3)
    pp = xpos[palm]
    for s in range(tip_sites.shape[0]):
        for q in range(3):
            buf[j] = ((site_xpos[tip_sites[s], 0] - pp[0]) * rp[0, q]
                      + (site_xpos[tip_sites[s], 1] - pp[1]) * rp[1, q]
                      + (site_xpos[tip_sites[s], 2] - pp[2]) * rp[2, q])
            j += 1
    for q in range(3):
        buf[j] = ((xpos[obj, 0] - pp[0]) * rp[0, q] + (xpos[obj, 1] - pp[1]) * rp[1, q]
                  + (xpos[obj, 2] - pp[2]) * rp[2, q])
        j += 1
    # q_rel = conj(q_palm) * q_obj, w >= 0
    aw, ax, ay, az = xquat[palm, 0], -xquat[palm, 1], -xquat[palm, 2], -xquat[palm, 3]
    bw, bx, by, bz = xquat[obj, 0], xquat[obj, 1], xquat[obj, 2], xquat[obj, 3]
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    s = -1.0 if w < 0.0 else 1.0
    buf[j] = s * w
    buf[j + 1] = s * x
    buf[j + 2] = s * y
    buf[j + 3] = s * z
    j += 4
    for q in range(3):  # linear velocity (world) -> palm axes
        buf[j] = (qvel[obj_dof] * rp[0, q] + qvel[obj_dof + 1] * rp[1, q]
                  + qvel[obj_dof + 2] * rp[2, q])
        j += 1
    ro = xmat[obj].reshape(3, 3)
    wx = ro[0, 0] * qvel[obj_dof + 3] + ro[0, 1] * qvel[obj_dof + 4] + ro[0, 2] * qvel[obj_dof + 5]
    wy = ro[1, 0] * qvel[obj_dof + 3] + ro[1, 1] * qvel[obj_dof + 4] + ro[1, 2] * qvel[obj_dof + 5]
    wz = ro[2, 0] * qvel[obj_dof + 3] + ro[2, 1] * qvel[obj_dof + 4] + ro[2, 2] * qvel[obj_dof + 5]
    for q in range(3):  # angular velocity: body -> world -> palm axes
        buf[j] = wx * rp[0, q] + wy * rp[1, q] + wz * rp[2, q]
        j += 1
    for i in range(touch_adr.shape[0]):
        buf[j] = sensordata[touch_adr[i]]
        j += 1
    buf[j] = phase
    buf[j + 1] = time
    buf[j + 2] = dims[0]
    buf[j + 3] = dims[1]
    return j + 4


@numba.njit(cache=True)
def clipped_float32(buf, bound):
    """``np.clip(nan_to_num(buf), -bound, bound).astype(float32)`` (NaN -> 0, +-inf -> +-bound),
    a new array; the observation's last step."""
    out = np.empty(buf.shape[0], np.float32)
    for i in range(buf.shape[0]):
        x = buf[i]
        if x != x:
            x = 0.0
        elif x < -bound:
            x = -bound
        elif x > bound:
            x = bound
        out[i] = x
    return out
