"""``benchmarks.hand_measure`` (the model card's contact measurements) runs, and its solver options
reject bad values by name. (A refactor once left it importing a name that had moved.)"""

from __future__ import annotations

import math

import pytest

from benchmarks import hand_measure


def test_a_short_hold_trial_runs_and_reports_slip():
    out = hand_measure.hold_trial(friction=0.5, solver=hand_measure.SolverOptions(timestep=0.005))
    assert math.isfinite(out["slip_mm"]) and abs(out["slip_mm"]) < 5.0, out


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"timestep": 0.0}, "timestep"), ({"timestep": math.nan}, "timestep"),
    ({"timestep": 0.1}, "timestep"), ({"timestep": "0.005"}, "timestep"),
    ({"timestep": True}, "timestep"), ({"iterations": 0}, "iterations"),
    ({"iterations": 2.5}, "iterations"), ({"iterations": True}, "iterations"),
    ({"tolerance": -1e-9}, "tolerance"), ({"tolerance": math.inf}, "tolerance"),
])
def test_solver_options_reject_bad_values_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        hand_measure.SolverOptions(**kwargs)


def test_default_solver_options_change_nothing():
    assert hand_measure.SolverOptions() == hand_measure.MODEL_SOLVER
    model = hand_measure.MODEL_SOLVER
    assert (model.timestep, model.iterations, model.tolerance) == (None, None, None)
