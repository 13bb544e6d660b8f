"""Observation statistics that stay fixed during training (for runs started from a clone).

A policy cloned by ``python -m train.bc`` was fitted to observations normalised with the
demonstrations' statistics. If PPO's VecNormalize kept updating them, the entries nearly
constant in the demonstrations (floored there, see ``--obs-std-floor``) would shrink back to
their tiny running variance and saturate the inputs the clone never saw so scaled: measured
on LiftCylinder-v0 (docs/lift_baseline.md, runs A and B), a clone whose actor was frozen for the
first 20k steps scored 0 % validation success there with updating statistics, 25 % with
them fixed. ``python -m train --init-policy`` therefore keeps
the clone's observation statistics as they are (the reward statistics still update).
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd

__all__ = ["FrozenRunningMeanStd"]


class FrozenRunningMeanStd(RunningMeanStd):
    """A :class:`RunningMeanStd` whose updates do nothing (it pickles like its parent, so
    VecNormalize files holding it load wherever ``run_tools`` is importable)."""

    @classmethod
    def of(cls, stats: RunningMeanStd) -> FrozenRunningMeanStd:
        frozen = cls(shape=stats.mean.shape)
        frozen.mean = np.array(stats.mean, dtype=np.float64)
        frozen.var = np.array(stats.var, dtype=np.float64)
        frozen.count = float(stats.count)
        return frozen

    def update(self, arr: np.ndarray) -> None:
        return None

    def update_from_moments(self, batch_mean: np.ndarray, batch_var: np.ndarray,
                            batch_count: float) -> None:
        return None
