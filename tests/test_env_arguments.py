"""Env arguments: every bad value fails at make, naming the argument.

Each test here failed on the code before the fix (checked on c5823cb).
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.config import DEFAULT_RANGES

CYL, PYR = "grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"


def _make(env_id: str = CYL, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own warnings (e.g. render_mode) first
        return gym.make(env_id, **kwargs)


def _time(env, obs) -> float:
    """The ``time`` entry of an observation."""
    from grasp_env.envs.observation import observation_slice

    return float(obs[observation_slice(env.unwrapped.obs_layout, "time")][0])


# 1. the TimeLimit the caller sets reaches the time observation ------------------------------
@pytest.mark.parametrize("limit", [100, 7])
def test_time_observation_follows_make_max_episode_steps(limit):
    env = _make(max_episode_steps=limit)
    obs, _ = env.reset(seed=0)
    for _ in range(2):
        obs, *_ = env.step(np.zeros(16, np.float32))
    assert _time(env, obs) == pytest.approx(2 / limit)
    again = gym.make(env.spec)  # the spec round-trips, the horizon with it
    assert again.unwrapped.time_horizon == limit


def test_without_a_time_limit_the_hint_is_the_horizon():
    env = _make(max_episode_steps=-1, max_episode_steps_hint=10)
    assert env.unwrapped.time_horizon == 10
    assert _make().unwrapped.time_horizon == grasp_env.MAX_EPISODE_STEPS


@pytest.mark.parametrize("bad", [math.nan, -5, 0, 2.5, "40", True])
def test_bad_horizon_hint_is_rejected_by_name(bad):
    with pytest.raises(ValueError, match="max_episode_steps_hint"):
        _make(max_episode_steps_hint=bad)


# 2. hand size within a documented plausible range --------------------------------------------
@pytest.mark.parametrize("kwargs", [{"hand_breadth": 1e-3},
                                    {"hand_length": 1.0, "hand_breadth": 0.01},
                                    {"hand_length": 0.10}])
def test_implausible_hand_sizes_are_rejected_by_name(kwargs):
    with pytest.raises(ValueError, match="|".join(kwargs)) as err:
        _make(**kwargs)
    assert "allow_any_hand_size" in str(err.value)


def test_allow_any_hand_size_goes_outside_on_purpose_and_compile_errors_name_the_hand():
    env = _make(hand_length=0.25, hand_breadth=0.11, allow_any_hand_size=True)
    assert env.unwrapped.params.hand_length == 0.25
    with pytest.raises(ValueError, match="hand_breadth=0.001"):
        _make(hand_breadth=1e-3, allow_any_hand_size=True)
    with pytest.raises(ValueError, match="allow_any_hand_size"):
        _make(allow_any_hand_size="yes")


# 3. values that used to blow up the simulation, stall, overflow or fail at render ------------
@pytest.mark.parametrize(("kwargs", "name"), [
    ({"hand_length": 1e12}, "hand_length"),
    ({"position_jitter": 1e12}, "position_jitter"),
    ({"object_condim": 4, "torsion": 1e12}, "torsion"),
    ({"frame_skip": 100000}, "frame_skip"),
    ({"frame_skip": 2**40}, "frame_skip"),
    ({"hold_weight": 1e308}, "hold_weight"),
    ({"width": 100000}, "width"),
])
def test_extreme_values_are_rejected_at_make(kwargs, name):
    with pytest.raises(ValueError, match=name):
        _make(**kwargs)


def test_frame_wider_than_the_default_offscreen_buffer_renders():
    env = _make(render_mode="rgb_array", width=1400, height=48)  # default buffer: 1280 x 960
    env.reset(seed=0)
    assert env.render().shape == (48, 1400, 3)
    env.close()


# 4. bools, numeric strings and complex numbers are not numbers here -------------------------
@pytest.mark.parametrize(("kwargs", "name"), [
    ({"hold_weight": "2.5"}, "hold_weight"),
    ({"settle_time": True}, "settle_time"),
    ({"mass_range": ("0.1", 0.2)}, "mass_range"),
    ({"radius_range": ("0.02", 0.03)}, "radius_range"),
    ({"object_condim": 3.0}, "object_condim"),
    ({"success_angle": "0.2"}, "success_angle"),
    ({"position_jitter": False}, "position_jitter"),
])
def test_non_numbers_are_rejected_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        _make(**kwargs)


def test_complex_action_is_rejected():
    env = _make()
    env.reset(seed=0)
    a = np.zeros(16, dtype=np.complex128)
    a[3] = 0.5j
    with pytest.raises(TypeError, match="complex"):
        env.unwrapped.step(a)


# 5. unknown arguments: the valid ones and the nearest ---------------------------------------
@pytest.mark.parametrize(("env_id", "name", "nearest"), [
    (PYR, "radius_range", "base_range"), (CYL, "base_range", "radius_range"),
    (CYL, "setle_time", "settle_time"), (CYL, "hold_weigth", "hold_weight"),
])
def test_unknown_argument_lists_valid_ones_and_suggests_nearest(env_id, name, nearest):
    with pytest.raises(ValueError, match=name) as err:
        _make(env_id, **{name: 1})
    msg = str(err.value)
    assert f"did you mean {nearest!r}" in msg
    for valid in ("settle_time", "hand_length", "mass_range", "hold_weight", "camera"):
        assert valid in msg


# 6. default object ranges scale with the hand, documented and visible ------------------------
def test_default_ranges_scale_with_hand_length_and_are_reported():
    small = _make(hand_length=0.171).unwrapped
    r = DEFAULT_RANGES["cylinder"]
    got = small.object_ranges
    np.testing.assert_allclose(got["radius_range"], np.array(r["size"]) * 0.9)
    np.testing.assert_allclose(got["height_range"], np.array(r["height"]) * 0.9)
    assert got["mass_range"] == r["mass"]  # masses do not scale
    assert "hand_length / 0.19" in type(small).__doc__
    _, info = small.reset(seed=0)
    assert got["radius_range"][0] <= info["object"]["radius"] <= got["radius_range"][1]


# 7. gymnasium's checker headless --------------------------------------------------------------
def test_check_env_headless_names_the_one_flag(monkeypatch):
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = _make(PYR).unwrapped
    assert "skip_render_check=True" in type(env).__doc__
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(RuntimeError, match="skip_render_check=True"):
            check_env(env)


# 8. physics variants are arguments of every task -------------------------------------------
@pytest.mark.parametrize("env_id", [CYL, "grasp_env/LiftCylinder-v0"])
def test_physics_variants_are_keyword_arguments(env_id):
    """Timestep, frame skip and friction cone reach the model on the hold and lift tasks
    alike, so a variant id (other physics) is registration data, not a new class."""
    import mujoco

    default = gym.make(env_id).unwrapped
    assert default.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    env = gym.make(env_id, timestep=0.005, frame_skip=8, cone="pyramidal").unwrapped
    assert env.model.opt.timestep == 0.005 and env.dt == pytest.approx(0.04)
    assert env.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    env.reset(seed=0)
    assert np.isfinite(env.step(env.action_space.sample())[1])
    with pytest.raises(ValueError, match="cone"):
        gym.make(env_id, cone="exact")
