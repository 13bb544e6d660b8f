"""benchmarks/seed_stats.py: the t interval of a mean over seeds and Welch's interval of a
difference of two arms' means."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.seed_stats import seed_summary, welch_difference


def test_seed_summary_is_the_t_interval_of_the_mean():
    # 3 seeds 80 / 85 / 90: mean 85, sd 5, half width t(0.975, 2) * 5 / sqrt(3)
    m, lo, hi = seed_summary([80, 85, 90])
    assert m == 85.0 and hi - m == pytest.approx(4.302652729911275 * 5 / np.sqrt(3))
    assert m - lo == pytest.approx(hi - m)
    with pytest.raises(ValueError, match="got 1"):
        seed_summary([90])


def test_welch_difference_matches_its_closed_form():
    a, b = [80, 85, 90], [70, 70, 70]  # b has no spread: the interval is a's alone
    d, lo, hi = welch_difference(a, b)
    assert d == 15.0 and (hi - lo) / 2 == pytest.approx(4.302652729911275 * 5 / np.sqrt(3))
    assert welch_difference([70, 70], [70, 70]) == (0.0, 0.0, 0.0)
    # equal spreads, equal sizes: Welch's dof is 2 (n - 1) = 4
    d, lo, hi = welch_difference([1, 2, 3], [2, 3, 4])
    assert d == -1.0 and (hi - lo) / 2 == pytest.approx(2.7764451051977987 * np.sqrt(2 / 3))
