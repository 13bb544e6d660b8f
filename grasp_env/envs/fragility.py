"""Fragile objects: a per-object crush limit on the grip (pure numpy; planned for the v1 tasks).

Measure: the *grip force* is the total normal force the hand's contacts press into the object
(``sum normal_forces`` of ``envs.features.hand_object_contacts``, N) at the end of each env
step, averaged over the last ``window`` env steps, steps before the episode counting as
0 N (a crush needs sustained load; the impact of closing fingers or one solver spike of a
fresh contact must not break a glass).

Limit: ``scale x CRUSH_MULTIPLES[material] x G_min`` with ``G_min = m g / (sin a + mu cos a)``
the analytic minimum total normal force of a friction grip on side faces tilted by ``a`` from
vertical (``ObjectShape.side_face_tilt``; the cylinder's wall: a = 0, G_min = m g / mu; the
apex-down pyramid's faces: a = atan(half base / height), their normals point up, so the squeeze
itself carries part of the weight like a wedge). So the limit reads "this many times the least
squeeze that could hold it": a grip of a few times the minimum fits under it, max squeeze (~190
N on objects of 1-10 N) does not. Because the limit follows the object's own weight and
friction, it is meant to keep one constant command from both holding the heavy, slippery
objects and sparing the light, grippy ones; measured, it does not do that yet (the best
constants still hold 56 % / 82 %: docs/hold_v1_rules.md). Exceeding the
limit crushes the object: the episode fails and terminates with ``info["crushed"] = True``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ["CRUSH_MULTIPLES", "CrushMonitor", "FragilitySpec", "crush_limit", "minimum_grip"]

#: Crush limit per material, in multiples of the object's analytic minimum grip
#: (:func:`minimum_grip`): metal (a can) takes the most, thin plastic cups and rubber less.
CRUSH_MULTIPLES: dict[str, float] = {
    "plastic": 6.0,
    "metal": 8.0,
    "rubber": 12.0,
    "glass": 5.0,
}


@dataclass(frozen=True)
class FragilitySpec:
    """Validated crush settings (``envs.config``): ``scale`` on :data:`CRUSH_MULTIPLES`
    (None = objects never crush, v0) and the averaging window in env steps."""

    scale: float | None = None
    window: int = 3

    @property
    def active(self) -> bool:
        return self.scale is not None


def minimum_grip(weight: float, mu: float, tilt: float) -> float:
    """Least total normal force (N) on faces tilted by ``tilt`` that carries ``weight`` (N):
    each newton of normal force lifts ``sin(tilt) + mu cos(tilt)``."""
    lift = math.sin(tilt) + mu * math.cos(tilt)
    if not lift > 0.0:
        raise ValueError(f"no friction grip carries the object: mu={mu!r} on faces tilted "
                         f"{math.degrees(tilt):.1f} degrees (sin + mu cos = {lift:.3g} <= 0)")
    return weight / lift


def crush_limit(spec: FragilitySpec, material: str, weight: float, mu: float,
                tilt: float) -> float:
    """The crush limit (N of total normal force) of one object; inf when crushing is off."""
    if spec.scale is None:
        return math.inf
    return spec.scale * CRUSH_MULTIPLES[material] * minimum_grip(weight, mu, tilt)


class CrushMonitor:
    """Window mean of the grip force, compared with one episode's limit."""

    def __init__(self, window: int) -> None:
        self._window = window
        self._forces: deque[float] = deque(maxlen=window)
        self.limit = math.inf

    def start(self, limit: float) -> None:
        """A new episode whose object crushes above ``limit`` N; the window starts at 0 N."""
        self._forces.clear()
        self._forces.extend([0.0] * self._window)
        self.limit = limit

    def window_state(self) -> tuple[float, tuple[float, ...]]:
        """The limit and the window's grip forces (N), for env snapshots (``envs.state``)."""
        return self.limit, tuple(self._forces)

    def restore_window(self, state: tuple[float, tuple[float, ...]]) -> None:
        """Put back a :meth:`window_state` value."""
        limit, forces = state
        if len(forces) != self._window:
            raise ValueError(f"the crush window holds {self._window} forces, got {len(forces)}")
        self.limit = limit
        self._forces.clear()
        self._forces.extend(forces)

    def update(self, total_normal_force: float) -> tuple[float, bool]:
        """Add this step's grip force (N); the window mean and whether it crushed."""
        self._forces.append(total_normal_force)
        mean = sum(self._forces) / self._window
        return mean, mean > self.limit
