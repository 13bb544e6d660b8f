"""``grasp_env.hand.measure`` (the model card's contact measurements) runs, and its solver options
reject bad values by name. (A refactor once left it importing a name that had moved.)"""

from __future__ import annotations

import math

import pytest

from grasp_env.hand import measure as M


def test_a_short_hold_trial_runs_and_reports_slip():
    out = M.hold_trial(friction=0.5, solver=M.SolverOptions(timestep=0.005))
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
        M.SolverOptions(**kwargs)


def test_default_solver_options_change_nothing():
    assert M.SolverOptions() == M.MODEL_SOLVER
    assert (M.MODEL_SOLVER.timestep, M.MODEL_SOLVER.iterations, M.MODEL_SOLVER.tolerance) == (
        None, None, None)
