"""Episode outcome of the grasp tasks: dropped, held, and the success flag (no physics calls).

The object is *dropped* once its centre is more than ``drop_distance`` from where it started.
After release the grip yields while the weight comes on (soft contacts, finger springs), so
the *hold pose* is taken at the end of a load-transfer window (``hold_delay``); from then on
the object is *held* while it stays within ``success_distance`` and ``success_angle`` (tilt
of its axis; spin about the axis is ignored) of that pose and, with ``upright_angle`` set
(v1 rules), within ``upright_angle`` of the axis it had at reset: a hold pose may not
itself be tilted (a glass held 30 degrees off upright spills). Success: never dropped and
held on every step from the hold pose to the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["HoldTracker", "Outcome", "axis_tilt"]


def _z_axis(quat: np.ndarray) -> tuple[float, float, float]:
    """The z axis (world) of a unit quaternion's rotation: its matrix's third column."""
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, quat)
    return float(rot[2]), float(rot[5]), float(rot[8])


def _angle(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return math.acos(max(-1.0, min(1.0, c)))


def axis_tilt(quat_now: np.ndarray, quat_ref: np.ndarray) -> float:
    """Angle (rad) between the z axes of two orientations (unit quaternions, w first)."""
    return _angle(_z_axis(quat_now), _z_axis(quat_ref))


@dataclass(frozen=True)
class Outcome:
    """One step's outcome: ``held_now`` (within tolerance now, or inside the window),
    ``dropped`` and ``success`` (the episode's flag so far)."""

    held_now: bool
    dropped: bool
    success: bool


class HoldTracker:
    """Tracks one episode's drop, hold pose and success (reset by :meth:`start`)."""

    def __init__(self, drop_distance: float, success_distance: float, success_angle: float,
                 hold_step: int, upright_angle: float | None = None) -> None:
        self.drop_distance = drop_distance
        self.success_distance = success_distance
        self.success_angle = success_angle
        #: largest tilt from the reset orientation on a hold step (None: unbounded, v0).
        self.upright_angle = upright_angle
        #: the step at which the hold pose is taken (release step + load-transfer window).
        self.hold_step = hold_step
        self._start = np.zeros(3)
        self._hold_pos = np.zeros(3)
        self._start_axis = self._hold_axis = (0.0, 0.0, 1.0)  # z axes of reset / hold pose
        self._held = True

    def start(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """A new episode with the object at ``pos`` (world) and orientation ``quat``."""
        self._start = pos.copy()
        self._start_axis = _z_axis(quat)
        self.set_hold_pose(pos, quat)
        self._held = True

    def set_hold_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Measure the hold from this pose (the env also sets it at release)."""
        self._hold_pos = pos.copy()
        self._hold_axis = _z_axis(quat)  # the reference axis, computed once

    def fail(self) -> None:
        """The episode failed otherwise (the object was crushed): no success from now on."""
        self._held = False

    def episode_state(self) -> dict[str, object]:
        """This episode's tracked values (copies), for env snapshots (``envs.state``)."""
        return {"start": self._start.copy(), "hold_pos": self._hold_pos.copy(),
                "start_axis": self._start_axis, "hold_axis": self._hold_axis,
                "held": self._held}

    def restore_episode(self, state: dict[str, object]) -> None:
        """Put back an :meth:`episode_state` value."""
        self._start = np.array(state["start"], dtype=float)
        self._hold_pos = np.array(state["hold_pos"], dtype=float)
        self._start_axis = state["start_axis"]
        self._hold_axis = state["hold_axis"]
        self._held = bool(state["held"])

    def tilt_from_start(self, quat: np.ndarray) -> float:
        """Tilt (rad) of the object's axis from its orientation at reset."""
        return _angle(_z_axis(quat), self._start_axis)  # = axis_tilt(quat, start quat)

    def update(self, step: int, released: bool, pos: np.ndarray, quat: np.ndarray) -> Outcome:
        """The outcome after env step ``step`` with the object at ``pos`` / ``quat``."""
        moved = pos - self._start
        dropped = math.sqrt(float(moved @ moved)) > self.drop_distance
        within = False
        if released:
            if step == self.hold_step:  # end of the load-transfer window
                self.set_hold_pose(pos, quat)
            if step >= self.hold_step:
                off = pos - self._hold_pos
                within = math.sqrt(float(off @ off)) <= self.success_distance
                if within:  # = axis_tilt(quat, hold quat) and tilt_from_start(quat) bounds
                    axis = _z_axis(quat)
                    within = (_angle(axis, self._hold_axis) <= self.success_angle
                              and (self.upright_angle is None
                                   or _angle(axis, self._start_axis) <= self.upright_angle))
            else:
                within = True
            self._held = self._held and within and not dropped
        success = bool(step >= self.hold_step and released and self._held)
        return Outcome(held_now=within, dropped=dropped, success=success)
