"""Fragile objects: a per-object crush limit on the grip (pure numpy; planned for the v1 tasks).

Measure: the *grip force* is the total normal force the hand's contacts press into the object
(``sum normal_forces`` of ``envs.features.hand_object_contacts``, N) at the end of each env
step, averaged over the last ``window`` env steps (a crush needs sustained load; one
solver spike of a fresh contact must not break a glass).

Limit: ``scale x CRUSH_MULTIPLES[material] x m g / mu``. ``m g / mu`` is the analytic minimum
total normal force of a friction grip whose normals are horizontal (friction ``mu N`` must
carry the weight ``m g``), so the limit is "this many times the least squeeze that could
hold it": a grip of a few times the minimum fits under it, max squeeze (~190 N on objects of
1-10 N) does not. Because the limit follows the object's own weight and friction, and those
span a wide range, one constant command cannot both hold the heavy, slippery objects and
spare the light, grippy ones. Exceeding the limit crushes the object: the episode fails and
terminates with ``info["crushed"] = True``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

__all__ = ["CRUSH_MULTIPLES", "CrushMonitor", "FragilitySpec", "crush_limit"]

#: Crush limit per material, in multiples of the object's friction-limited minimum grip
#: ``m g / mu``: metal (a can) takes the most, glass-like "plastic" cups and rubber less.
CRUSH_MULTIPLES: dict[str, float] = {
    "plastic": 6.0,
    "metal": 8.0,
    "rubber": 6.0,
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


def crush_limit(spec: FragilitySpec, material: str, mass: float, mu: float,
                gravity: float) -> float:
    """The crush limit (N of total normal force) of one object; inf when crushing is off."""
    if spec.scale is None:
        return float("inf")
    if mu <= 0.0:
        raise ValueError(f"crush limit needs mu > 0, got mu={mu!r}")
    return spec.scale * CRUSH_MULTIPLES[material] * mass * gravity / mu


class CrushMonitor:
    """Window mean of the grip force, compared with one episode's limit."""

    def __init__(self, window: int) -> None:
        self._forces: deque[float] = deque(maxlen=window)
        self.limit = float("inf")

    def start(self, limit: float) -> None:
        """A new episode whose object crushes above ``limit`` N."""
        self._forces.clear()
        self.limit = limit

    def update(self, total_normal_force: float) -> tuple[float, bool]:
        """Add this step's grip force (N); the window mean and whether it crushed."""
        self._forces.append(total_normal_force)
        mean = sum(self._forces) / len(self._forces)
        return mean, mean > self.limit
