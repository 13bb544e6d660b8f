"""Episode outcome of the lift tasks: lift-off, dropped, at height, success (no physics calls).

*Rise*: the object centre's height above its resting pose (where it was at reset, on the
table). *Lift-off*: the rise first reaches ``lift_off_height``; the object's position in the
palm frame is then recorded. *Dropped*: after lift-off the object moved more than
``drop_distance`` in the palm frame from that position (it slipped out of or fell from the
hand). *Success*: not dropped or crushed, and the rise has been at least ``lift_height`` on
each of the last ``hold_steps`` steps (so a lift must be held, not thrown: the flag at the
end of the episode is the episode's outcome).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LiftOutcome", "LiftTracker"]


@dataclass(frozen=True)
class LiftOutcome:
    """One step's outcome (see the module docstring)."""

    rise: float
    lifted: bool
    at_height: bool
    dropped: bool
    success: bool


class LiftTracker:
    """Tracks one episode's lift-off, drop and success (reset by :meth:`start`)."""

    def __init__(self, lift_height: float, lift_off_height: float, drop_distance: float,
                 hold_steps: int) -> None:
        self.lift_height = lift_height
        self.lift_off_height = lift_off_height
        self.drop_distance = drop_distance
        self.hold_steps = hold_steps
        self.start(np.zeros(3))

    def start(self, rest_pos: np.ndarray) -> None:
        """A new episode with the object resting at ``rest_pos`` (world)."""
        self._rest_z = float(rest_pos[2])
        self._lifted = False
        self._grip_pos = np.zeros(3)
        self._steps_at_height = 0
        self._failed = False

    def fail(self) -> None:
        """The episode failed otherwise (crushed): no success from now on."""
        self._failed = True

    def episode_state(self) -> dict[str, object]:
        """This episode's tracked values (copies), for env snapshots (``envs.state``)."""
        return {"rest_z": self._rest_z, "lifted": self._lifted,
                "grip_pos": self._grip_pos.copy(), "steps_at_height": self._steps_at_height,
                "failed": self._failed}

    def restore_episode(self, state: dict[str, object]) -> None:
        """Put back an :meth:`episode_state` value."""
        self._rest_z = float(state["rest_z"])
        self._lifted = bool(state["lifted"])
        self._grip_pos = np.array(state["grip_pos"], dtype=float)
        self._steps_at_height = int(state["steps_at_height"])
        self._failed = bool(state["failed"])

    def update(self, pos: np.ndarray, pos_in_palm: np.ndarray) -> LiftOutcome:
        """The outcome with the object at ``pos`` (world) and ``pos_in_palm`` (palm frame)."""
        rise = float(pos[2]) - self._rest_z
        dropped = False
        if not self._lifted and rise >= self.lift_off_height:
            self._lifted = True
            self._grip_pos = np.array(pos_in_palm, dtype=float)
        elif self._lifted:
            off = pos_in_palm - self._grip_pos
            dropped = math.sqrt(float(off @ off)) > self.drop_distance
        at_height = self._lifted and rise >= self.lift_height and not dropped
        self._steps_at_height = self._steps_at_height + 1 if at_height else 0
        self._failed = self._failed or dropped
        success = not self._failed and self._steps_at_height >= max(self.hold_steps, 1)
        return LiftOutcome(rise=rise, lifted=self._lifted, at_height=at_height,
                           dropped=dropped, success=success)
