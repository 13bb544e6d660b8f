"""Random external wrench pulses on the held object (pure numpy; planned for the v1 tasks).

A held grasp must resist more than the object's weight: the Ferrari-Canny epsilon is the
largest wrench a unit grip resists in every direction. So after the load-transfer window,
``pulses`` rectangular wrench pulses act on the object's centre of mass. Each pulse has

* a start step uniform over the hold (after the hold pose is taken, before the horizon ends),
* a duration uniform in ``duration_range`` (s, rounded to whole env steps, at least one),
* a force of magnitude ``U(0.5, 1) x force_scale x m g`` in a uniformly random direction,
* a torque of magnitude ``U(0.5, 1) x torque_scale x m g x L`` in an independent uniformly
  random direction (``L`` the object's largest half-dimension, the env's torque length).

Overlapping pulses add. The schedule is drawn once per episode from the env's seeded
generator, after everything the v0 reset draws, and only when ``pulses > 0``, so a
disturbance-free env's random stream is exactly v0's. The scene writes the wrench into
``data.xfrc_applied`` (``envs.scene``); this module only decides it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LOW_FRACTION", "DisturbanceSpec", "PulseSchedule", "draw_schedule"]

#: Each pulse's magnitude is uniform in [LOW_FRACTION, 1] x its maximum: a pulse is always a
#: real test of the grip, never a negligible nudge.
LOW_FRACTION = 0.5


@dataclass(frozen=True)
class DisturbanceSpec:
    """Validated disturbance settings (``envs.config``): pulses per episode (0 = off), force
    and torque maxima in weights and weight x L, pulse duration range (s)."""

    pulses: int = 0
    force_scale: float = 1.0
    torque_scale: float = 0.5
    duration_range: tuple[float, float] = (0.08, 0.24)

    @property
    def active(self) -> bool:
        return self.pulses > 0


@dataclass(frozen=True)
class PulseSchedule:
    """One episode's pulses: env step ranges ``[start, stop)`` and world wrenches (k, 6)."""

    start: np.ndarray
    stop: np.ndarray
    wrench: np.ndarray

    def at(self, step: int) -> np.ndarray:
        """The wrench (force N, torque N m; world, about the com) acting during env step
        ``step`` (1-based: the step that advances the physics from ``step - 1``)."""
        on = (self.start <= step) & (step < self.stop)
        return self.wrench[on].sum(axis=0) if on.any() else np.zeros(6)

    @property
    def peak_force(self) -> float:
        """Largest force magnitude of any single pulse (N); 0 with no pulses."""
        return float(np.linalg.norm(self.wrench[:, :3], axis=1).max(initial=0.0))


NO_PULSES = PulseSchedule(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 6)))


def _unit_vectors(rng: np.random.Generator, k: int) -> np.ndarray:
    v = rng.normal(size=(k, 3))
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def draw_schedule(spec: DisturbanceSpec, rng: np.random.Generator, first_step: int,
                  last_step: int, dt: float, weight: float, length: float) -> PulseSchedule:
    """The pulses of one episode, starting in env steps ``first_step..last_step``.

    ``weight`` (N) and ``length`` (m) scale the force and torque; ``dt`` is the env step (s).
    Draws nothing when ``spec.pulses == 0``."""
    k = spec.pulses
    if k == 0:
        return NO_PULSES
    if last_step < first_step:
        raise ValueError(f"no hold steps for disturbances: first_step={first_step}, "
                         f"last_step={last_step} (is the horizon shorter than settle_time + "
                         "hold_delay?)")
    start = rng.integers(first_step, last_step + 1, size=k)
    seconds = rng.uniform(*spec.duration_range, size=k)
    steps = np.maximum(1, np.rint(seconds / dt).astype(np.int64))
    f_mag = rng.uniform(LOW_FRACTION, 1.0, size=k) * spec.force_scale * weight
    t_mag = rng.uniform(LOW_FRACTION, 1.0, size=k) * spec.torque_scale * weight * length
    wrench = np.hstack([_unit_vectors(rng, k) * f_mag[:, None],
                        _unit_vectors(rng, k) * t_mag[:, None]])
    return PulseSchedule(start.astype(np.int64), start + steps, wrench)
