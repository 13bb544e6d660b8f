"""benchmarks/constant_grip_bound.py: the fixed-grip share against its closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.constant_grip_bound import best_fixed_grip
from grasp_env.envs.fragility import CRUSH_MULTIPLES
from grasp_env.envs.objects import MATERIALS


def test_a_limit_far_above_the_need_lets_one_grip_hold_everything():
    share, grip = best_fixed_grip((0.15, 0.6), ("glass", "rubber"), 1e3, 1.7, False, 4000,
                                  np.random.default_rng(1))
    # the least such grip is 1.7 x the heaviest, most slippery object's G_min
    assert share == 1.0 and grip <= 1.7 * 0.6 * 9.81 / MATERIALS["glass"].mu[0] * 1.02


def test_log_uniform_share_follows_the_log_window_over_the_log_spread():
    # one material with a narrow mu range: G_min is log-uniform over the mass spread (times
    # the mu spread), so the best share is log(multiple / need) / log(spread)
    lo, hi = 0.01, 1.0
    need = 2.0
    mu_lo, mu_hi = MATERIALS["rubber"].mu
    share, _ = best_fixed_grip((lo, hi), ("rubber",), 1.0, need, True, 40000,
                               np.random.default_rng(2))
    spread = (hi / lo) * (mu_hi / mu_lo)
    expected = math.log(CRUSH_MULTIPLES["rubber"] / need) / math.log(spread)
    assert share == pytest.approx(expected, abs=0.04)
