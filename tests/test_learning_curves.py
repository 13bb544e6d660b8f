"""benchmarks/learning_curves.py: a run folder's validation curve and the sample-efficiency
numbers read off it (steps to a level, mean success over training)."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.learning_curves import mean_validation, steps_to, validation_curve


def test_steps_to_a_level_is_the_first_validation_point_reaching_it():
    steps = np.array([10, 20, 30, 40])
    rates = np.array([0.1, 0.55, 0.45, 0.85])
    assert steps_to(steps, rates, 0.5) == 20
    assert steps_to(steps, rates, 0.8) == 40
    assert steps_to(steps, rates, 0.9) is None


def test_mean_validation_is_the_area_under_the_curve_from_zero():
    steps = np.array([100, 200, 300, 400])
    rates = np.array([0.2, 0.4, 0.4, 1.0])
    # trapezoids from (0, 0): 10 + 30 + 40 + 70 = 150 over 400 steps
    assert mean_validation(steps, rates, 400) == pytest.approx(150 / 400)
    assert mean_validation(steps, np.ones(4), 400) == pytest.approx(1 - 50 / 400)
    with pytest.raises(ValueError, match="before the budget 500"):
        mean_validation(steps, rates, 500)


def test_a_run_that_has_not_logged_yet_has_an_empty_curve(tmp_path):
    """A run stopped before its first progress row (state.json, empty progress.csv) must not
    break the report: its curve is empty and it counts as not reaching any level."""
    logs = tmp_path / "logs" / "session_000"
    logs.mkdir(parents=True)
    (logs / "progress.csv").write_text("")
    steps, rates = validation_curve(tmp_path)
    assert steps.size == 0 and rates.size == 0
    assert steps_to(steps, rates, 0.5) is None
