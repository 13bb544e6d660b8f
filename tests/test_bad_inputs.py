"""Bad inputs found by fuzzing configs and actions: each raises where it is given, naming it.

Configs that were accepted at ``make`` and failed later (at the first step, at reset, or by
blowing up every step), high friction rejected with the advice to raise friction, and
``materials`` values and actions whose errors were numpy's own.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.config import DEFAULT_RANGES, V1_CANDIDATE_KWARGS
from grasp_env.envs.liftability import liftability_advice
from grasp_env.envs.objects import FRICTION_LIMITS, MASS_LIMITS, MATERIALS, ObjectRanges
from grasp_env.shapes import Cylinder
from grasp_env.tasks.lift import LIFT_DEFAULT_RANGES

HOLD_CYL, HOLD_PYR = "grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"
LIFT_CYL, LIFT_PYR = "grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"
IDS = (HOLD_CYL, HOLD_PYR, LIFT_CYL, LIFT_PYR)


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's deprecation notes on the v0 ids
        return gym.make(env_id, **kwargs)


# mass and friction: physical bounds, checked at make ----------------------------------------
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mass_range", [(1e-200, 1e-200), (1e200, 1e200), (1e-4, 0.1),
                                        (0.1, 50.0)])
def test_masses_outside_the_physical_bounds_raise_at_make(env_id, mass_range):
    with pytest.raises(ValueError, match=r"mass_range\[[01]\].* kg"):
        _make(env_id, mass_range=mass_range)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mu_range", [(1e200, 1e200), (1e180, 1e180), (1e4, 1e4), (0.3, 5.0),
                                      (1e-3, 0.3)])
def test_friction_outside_the_physical_bounds_raises_at_make(env_id, mu_range):
    with pytest.raises(ValueError, match=r"mu_range\[[01]\]") as err:
        _make(env_id, mu_range=mu_range)
    assert "raise mu" not in str(err.value)


@pytest.mark.parametrize("env_id", IDS)
def test_the_bounds_themselves_are_accepted_and_step(env_id):
    env = _make(env_id, mass_range=MASS_LIMITS, mu_range=(1.0, FRICTION_LIMITS[1]))
    env.reset(seed=0)
    obs, reward, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward)
    env.close()


def test_defaults_materials_and_candidate_kwargs_lie_inside_the_bounds():
    for ranges in (DEFAULT_RANGES, LIFT_DEFAULT_RANGES):
        for kind in ranges.values():
            assert MASS_LIMITS[0] <= kind["mass"][0] <= kind["mass"][1] <= MASS_LIMITS[1]
    for material in MATERIALS.values():
        assert FRICTION_LIMITS[0] <= material.mu[0] <= material.mu[1] <= FRICTION_LIMITS[1]
    for kwargs in V1_CANDIDATE_KWARGS.values():
        assert MASS_LIMITS[0] <= kwargs["mass_range"][0] <= kwargs["mass_range"][1] \
            <= MASS_LIMITS[1]


def test_the_bounds_are_in_the_docstrings():
    doc = type(_make(LIFT_CYL).unwrapped).__doc__
    assert f"[{MASS_LIMITS[0]:g}, {MASS_LIMITS[1]:g}]" in doc
    assert f"[{FRICTION_LIMITS[0]:g}, {FRICTION_LIMITS[1]:g}]" in doc


# liftability: raised at make, with advice that fits -----------------------------------------
def test_ranges_where_few_objects_are_liftable_raise_at_make_not_at_reset():
    """mu >= 0.9999 only: about 1 draw in 6000 is liftable, so a reset could draw 1000
    without one; make raises naming max_grip_weights instead."""
    with pytest.raises(ValueError, match="max_grip_weights") as err:
        _make(LIFT_CYL, max_grip_weights=1.0001)
    assert "liftable" in str(err.value)


def test_a_pyramid_no_squeeze_can_lift_is_told_to_raise_mu_above_tan_a_or_steepen_it():
    with pytest.raises(ValueError, match="no object in these ranges can be lifted") as err:
        _make(LIFT_PYR, mu_range=(0.1, 0.2))  # below tan(face tilt) >= 0.25
    msg = str(err.value)
    assert "any squeeze" in msg and "raise mu above tan a = 0.25" in msg
    assert "steeper faces" in msg


def test_low_friction_pyramid_is_told_the_squeeze_it_needs():
    with pytest.raises(ValueError, match="no object in these ranges can be lifted") as err:
        _make(LIFT_PYR, materials=("metal",))  # mu <= 0.3, just above tan a = 0.25
    msg = str(err.value)
    assert "raise max_grip_weights to at least 20.6" in msg
    assert "raise mu" in msg and "steeper faces" in msg


def test_at_the_friction_bound_more_friction_is_not_advised():
    shape = Cylinder(0.03, 0.1)
    top = ObjectRanges(shape, (0.02, 0.03), (0.08, 0.1), (0.1, 0.2), ("rubber",),
                       (0.5, FRICTION_LIMITS[1]))
    assert "raise mu" not in liftability_advice(top, 1.0 / FRICTION_LIMITS[1] + 1e-6)
    below = ObjectRanges(shape, (0.02, 0.03), (0.08, 0.1), (0.1, 0.2), ("rubber",), (0.5, 2.5))
    assert "raise mu" in liftability_advice(below, 1.0 / 2.5 + 1e-6)


# materials: names, in order ------------------------------------------------------------------
@pytest.mark.parametrize("materials", [5, [["rubber"]], ("rubber", 3), {"rubber", "metal"},
                                       None, b"rubber"])
def test_materials_that_are_not_names_are_rejected_by_name(materials):
    with pytest.raises(ValueError, match="materials"):
        _make(HOLD_CYL, materials=materials)


@pytest.mark.parametrize("materials", ["rubber", ["rubber", "metal"], ("glass",)])
def test_material_names_are_accepted(materials):
    env = _make(HOLD_CYL, materials=materials)
    names = (materials,) if isinstance(materials, str) else tuple(materials)
    assert env.unwrapped.object_ranges["materials"] == names


# actions -------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=[HOLD_CYL, LIFT_CYL])
def stepped_env(request):
    env = _make(request.param)
    env.reset(seed=0)
    yield env.unwrapped
    env.close()


def _size(env) -> int:
    return env.action_space.shape[0]


@pytest.mark.parametrize(("make_action", "error", "words"), [
    (lambda n: {"a": 1}, TypeError, "dict"),
    (lambda n: "hello", TypeError, "str"),
    (lambda n: np.array(["0.5"] * n), TypeError, "<U3"),
    (lambda n: ["1e300"] * n, TypeError, "str"),
    (lambda n: [0.1] * (n - 1) + ["0.5"], TypeError, "str"),
    (lambda n: np.zeros(n, bool), TypeError, "bool"),
    (lambda n: None, TypeError, "NoneType"),
    (lambda n: np.array([0.0] * (n - 1) + ["x"], dtype=object), TypeError, "object"),
    (lambda n: [[0.1], [0.1, 0.2]] + [0.0] * (n - 2), ValueError, "ragged"),
    (lambda n: np.zeros(n + 1), ValueError, "shape"),
    (lambda n: [0.0] * (n - 1), ValueError, "shape"),
])
def test_actions_that_are_not_arrays_of_numbers_raise_naming_the_action(stepped_env,
                                                                        make_action, error,
                                                                        words):
    with pytest.raises(error, match="action") as err:
        stepped_env.step(make_action(_size(stepped_env)))
    assert words in str(err.value)


@pytest.mark.parametrize("make_action", [
    lambda n: [0.25] * n, lambda n: tuple([0] * n), lambda n: np.zeros(n, np.int64),
    lambda n: np.full(n, 0.25, np.float32), lambda n: np.full(n, 0.25, np.float16),
    lambda n: np.array([0.25] * n, dtype=object), lambda n: [np.float32(0.25)] * n,
])
def test_numbers_in_any_numeric_container_are_actions(make_action):
    """Lists, tuples, integer and other float arrays step exactly as the float64 array."""
    envs = [_make(LIFT_CYL).unwrapped for _ in range(2)]
    for env in envs:
        env.reset(seed=0)
    n = _size(envs[0])
    action = make_action(n)
    want = np.asarray(np.asarray(action).tolist(), dtype=np.float64)
    got, ref = envs[0].step(action), envs[1].step(want)
    np.testing.assert_array_equal(got[0], ref[0])
    assert got[1] == ref[1]


def test_a_float_array_of_the_right_shape_takes_the_fast_path(monkeypatch):
    """A float ndarray of the right shape skips the full conversion (its speed is measured by
    benchmarks, not here); float64 comes back without a copy, anything else is converted."""
    from grasp_env.envs import actions

    calls = []
    real = actions.converted_action
    monkeypatch.setattr(actions, "converted_action",
                        lambda a, shape: calls.append(shape) or real(a, shape))
    a64 = np.zeros(22)
    assert actions.as_action_array(a64, (22,)) is a64
    out = actions.as_action_array(np.zeros(22, np.float32), (22,))
    assert out.dtype == np.float64 and calls == []
    actions.as_action_array([0.0] * 22, (22,))
    actions.as_action_array(np.zeros(22, np.int64), (22,))
    assert calls == [(22,), (22,)]
