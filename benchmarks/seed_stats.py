"""Seed-level statistics of the PPO studies: each training seed is one sample of an arm.

A run's own success rate has a binomial interval (``eval.stats.wilson_interval``); these
intervals are over seeds instead, so they say how well a handful of seeds pins what an arm
gets on average, and whether two arms differ by more than their seeds do.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import t as t_dist


def seed_summary(rates: list[float]) -> tuple[float, float, float]:
    """(mean, 95 % t-interval low, high) of per-seed success rates: the seeds are the sample,
    so the interval says how well 3 seeds pin the arm's expected end result."""
    x = np.asarray(rates, float)
    if x.size < 2:
        raise ValueError(f"need >= 2 seeds for an interval, got {x.size}")
    half = float(t_dist.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return float(x.mean()), float(x.mean() - half), float(x.mean() + half)


def welch_difference(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """(mean(a) - mean(b), 95 % Welch interval): the seed-level difference of two arms."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.size < 2 or y.size < 2:
        raise ValueError(f"need >= 2 seeds per arm, got {x.size} and {y.size}")
    vx, vy = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    d = float(x.mean() - y.mean())
    if vx + vy == 0.0:
        return d, d, d
    dof = (vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1))
    half = float(t_dist.ppf(0.975, dof) * math.sqrt(vx + vy))
    return d, d - half, d + half
