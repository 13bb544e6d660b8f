"""Per-episode hand sizes: the ranges a reset draws HL and HB from, and the documented sizes.

The hand is built from two measures, hand length HL and breadth HB (``grasp_env.hand``), so
the most meaningful randomisation of this env is the hand itself. With
``hand_length_range`` and/or ``hand_breadth_range`` set, every reset draws the episode's
hand, uniform in each range, from the env's seeded generator, before the object (whose
default ranges scale with the drawn hand), and the observation gains a ``hand_size`` block
(HL, HB in m) so a policy can adapt. A range left None keeps that measure at its fixed
argument (``hand_length`` / ``hand_breadth``). With both None (the default) nothing is drawn
and the observation is the registered ids' own, bit for bit.

The engine builds the scene of a new size through MjSpec (``TaskEnv``) and keeps the last
:data:`CACHE_SIZE` sizes compiled. Bad ranges raise :class:`HandSizeRangeError` naming the
argument: inverted, non-finite, or outside the plausible adult hands
(``config.HAND_LENGTH_RANGE`` / ``HAND_BREADTH_RANGE``) unless ``allow_any_hand_size``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasp_env.envs import arguments
from grasp_env.hand.params import HandParams

__all__ = ["CACHE_SIZE", "HAND_SIZE_BLOCK", "HandSizeRangeError", "HandSizeRanges",
           "REFERENCE_HANDS", "hand_size_ranges"]

#: Compiled scenes (hand sizes) an env keeps; a size drawn again while cached costs no
#: compile.
CACHE_SIZE = 16
#: The observation block a randomised env appends: name -> size (HL, HB in m).
HAND_SIZE_BLOCK: dict[str, int] = {"hand_size": 2}

#: Five hands spanning the plausible adult range, smallest to largest (HL, HB in m): about
#: the 5th-percentile woman (159 x 69 mm) and the 95th-percentile man (205 x 95 mm) of
#: Pheasant & Haslegrave's British adults (``config.HAND_LENGTH_RANGE``), the default
#: 190 x 85 mm hand (50th-percentile man) and two sizes between.
REFERENCE_HANDS: tuple[HandParams, ...] = (
    HandParams(0.159, 0.069),
    HandParams(0.174, 0.076),
    HandParams(0.190, 0.085),
    HandParams(0.198, 0.090),
    HandParams(0.205, 0.095),
)


class HandSizeRangeError(ValueError):
    """A hand-size range argument is malformed, inverted, non-finite or implausible."""


@dataclass(frozen=True)
class HandSizeRanges:
    """Validated per-episode hand-size ranges (m): each ``(low, high)``; a fixed measure has
    ``low == high`` and draws nothing."""

    length_range: tuple[float, float]
    breadth_range: tuple[float, float]

    def sample(self, rng: np.random.Generator) -> HandParams:
        """The episode's hand: HL then HB, each uniform in its range (a fixed one: no draw)."""
        return HandParams(self._draw(rng, self.length_range),
                          self._draw(rng, self.breadth_range))

    @staticmethod
    def _draw(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
        low, high = bounds
        return low if low == high else float(rng.uniform(low, high))

    def corners(self) -> tuple[HandParams, ...]:
        """The four extreme hands (every size-dependent bound is checked on them at make)."""
        return tuple(HandParams(hl, hb) for hl in self.length_range
                     for hb in self.breadth_range)

    def contains(self, hand: HandParams) -> bool:
        """True if ``hand`` can be drawn from these ranges."""
        (l_lo, l_hi), (b_lo, b_hi) = self.length_range, self.breadth_range
        return l_lo <= hand.hand_length <= l_hi and b_lo <= hand.hand_breadth <= b_hi


def _pair(value: object, name: str, bounds: tuple[float, float], allow_any: bool,
          fixed: float) -> tuple[float, float]:
    if value is None:
        return fixed, fixed
    low, high = (0.0, math.inf) if allow_any else bounds
    why = "" if allow_any else (" (plausible adult hands; allow_any_hand_size=True to go "
                                "outside)")
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise HandSizeRangeError(f"{name} must be a (low, high) pair of lengths in m, got "
                                 f"{value!r}")
    try:
        lo = arguments.real(value[0], f"{name}[0]", low, high, low_open=allow_any, why=why)
        hi = arguments.real(value[1], f"{name}[1]", low, high, low_open=allow_any, why=why)
    except ValueError as exc:
        raise HandSizeRangeError(str(exc)) from exc
    if lo > hi:
        raise HandSizeRangeError(f"{name} must have low <= high, got {value!r}")
    return lo, hi


def hand_size_ranges(length_range: object, breadth_range: object, hand: HandParams,
                     length_bounds: tuple[float, float], breadth_bounds: tuple[float, float],
                     allow_any: bool) -> HandSizeRanges | None:
    """The validated ranges (None: both off, the hand is ``hand`` every episode)."""
    if length_range is None and breadth_range is None:
        return None
    ranges = HandSizeRanges(
        _pair(length_range, "hand_length_range", length_bounds, allow_any, hand.hand_length),
        _pair(breadth_range, "hand_breadth_range", breadth_bounds, allow_any,
              hand.hand_breadth))
    if ranges.breadth_range[1] > ranges.length_range[0]:
        raise HandSizeRangeError(
            f"hand_breadth_range {ranges.breadth_range} must stay below hand_length_range "
            f"{ranges.length_range} (no hand is broader than it is long)")
    return ranges
