"""The candidate v1 rules as env kwargs: disturbances, crush limit, upright bound.

v0 with the options off is guarded bitwise by ``test_golden_episodes.py``; here: the options
do what they say, are deterministic, off means off, and every bad value fails at make.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from agents.scripted import MechanicsGripAgent
from grasp_env.envs.config import V1_CANDIDATE_KWARGS
from grasp_env.envs.disturbance import LOW_FRACTION, DisturbanceSpec, draw_schedule
from grasp_env.envs.fragility import (
    CRUSH_MULTIPLES,
    CrushMonitor,
    FragilitySpec,
    crush_limit,
    minimum_grip,
)
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.shapes import Cylinder, Pyramid
from grasp_env.tasks.hold import REWARD_TERMS
from grasp_env.tasks.hold_outcome import HoldTracker

CYL, PYR = "grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"
KIND = {CYL: "cylinder", PYR: "pyramid"}


def _episode(env, policy: str = "scripted", seed: int = 3, steps: int = 40):
    """(observations, rewards, infos, terminated) of one episode."""
    obs, info0 = env.reset(seed=seed)
    agent = MechanicsGripAgent(env) if policy == "scripted" else None
    out = ([obs], [], [info0], False)
    for _ in range(steps):
        a = agent.predict(obs) if agent else np.ones(16, np.float32)
        obs, r, term, trunc, info = env.step(a)
        out[0].append(obs)
        out[1].append(r)
        out[2].append(info)
        if term or trunc:
            return out[0], out[1], out[2], term
    return out[0], out[1], out[2], False


# disturbances ---------------------------------------------------------------------------------
def test_schedule_times_and_magnitudes_are_within_the_documented_bounds():
    spec = DisturbanceSpec(pulses=50, force_scale=2.0, torque_scale=0.5,
                           duration_range=(0.04, 0.2))
    s = draw_schedule(spec, np.random.default_rng(0), 14, 40, 0.04, 3.0, 0.05)
    assert s.start.min() >= 14 and s.start.max() <= 40
    assert np.all(s.stop - s.start >= 1) and np.all(s.stop - s.start <= 5)
    f = np.linalg.norm(s.wrench[:, :3], axis=1)
    t = np.linalg.norm(s.wrench[:, 3:], axis=1)
    assert np.all(f >= LOW_FRACTION * 2.0 * 3.0 - 1e-12) and np.all(f <= 2.0 * 3.0 + 1e-12)
    assert np.all(t >= LOW_FRACTION * 0.5 * 3.0 * 0.05 - 1e-12)
    assert np.all(t <= 0.5 * 3.0 * 0.05 + 1e-12)
    step = int(s.start[0])
    on = (s.start <= step) & (step < s.stop)
    np.testing.assert_allclose(s.at(step), s.wrench[on].sum(axis=0))
    assert not s.at(13).any() and not s.at(int(s.stop.max())).any()


def test_no_pulses_draws_nothing_from_the_generator():
    rng = np.random.default_rng(5)
    draw_schedule(DisturbanceSpec(pulses=0), rng, 14, 40, 0.04, 1.0, 0.05)
    assert rng.uniform() == np.random.default_rng(5).uniform()


def test_same_seed_same_pulses_and_trajectory():
    kw = {"disturbance_pulses": 3, "disturbance_force": 2.0}
    a, b = gym.make(CYL, **kw), gym.make(CYL, **kw)
    obs_a, _, inf_a, _ = _episode(a)
    obs_b, _, inf_b, _ = _episode(b)
    pushes = np.array([i["disturbance_force"] for i in inf_a[1:]])
    assert np.abs(pushes).sum() > 0.0  # the pulses really act
    hold_step = a.unwrapped.hold_step
    assert not pushes[:hold_step].any()  # never before the hold pose is taken
    np.testing.assert_array_equal(pushes, [i["disturbance_force"] for i in inf_b[1:]])
    np.testing.assert_array_equal(np.array(obs_a), np.array(obs_b))
    _, _, inf_c, _ = _episode(a, seed=4)
    assert not np.array_equal(pushes, [i["disturbance_force"] for i in inf_c[1:]])


def test_pulses_move_the_object_and_zero_pulses_reproduce_the_disturbance_free_hold():
    off = gym.make(CYL)
    zero = gym.make(CYL, disturbance_pulses=3, disturbance_force=0.0, disturbance_torque=0.0)
    on = gym.make(CYL, disturbance_pulses=3, disturbance_force=3.0)
    obs_off, r_off, _, _ = _episode(off)
    obs_zero, r_zero, inf_zero, _ = _episode(zero)
    obs_on, _, _, _ = _episode(on)
    np.testing.assert_array_equal(np.array(obs_zero), np.array(obs_off), strict=True)
    np.testing.assert_array_equal(r_zero, r_off, strict=True)
    assert all(not i["disturbance_force"].any() for i in inf_zero[1:])
    assert not np.array_equal(np.array(obs_on[-1]), np.array(obs_off[-1]))


# crush limit ----------------------------------------------------------------------------------
def test_minimum_grip_and_limit_formulas():
    assert minimum_grip(2.0, 0.5, 0.0) == pytest.approx(4.0)
    a = math.radians(20.0)
    assert minimum_grip(2.0, 0.3, a) == pytest.approx(2.0 / (math.sin(a) + 0.3 * math.cos(a)))
    assert crush_limit(FragilitySpec(), "metal", 2.0, 0.5, 0.0) == math.inf
    assert crush_limit(FragilitySpec(scale=2.0), "metal", 2.0, 0.5, 0.0) == pytest.approx(
        2.0 * CRUSH_MULTIPLES["metal"] * 4.0)
    assert Cylinder().side_face_tilt == 0.0
    p = Pyramid(base=0.06, height=0.08, apex_up=False)
    assert p.side_face_tilt == pytest.approx(math.atan2(0.03, 0.08))
    with pytest.raises(ValueError, match="no friction grip"):
        minimum_grip(1.0, 0.1, Pyramid(base=0.06, height=0.08, apex_up=True).side_face_tilt)


def test_crush_monitor_averages_over_its_window():
    m = CrushMonitor(3)
    m.start(10.0)
    assert m.update(30.0) == (10.0, False)  # the window starts at 0 N
    assert m.update(30.0) == (20.0, True)
    m.start(10.0)
    assert m.update(0.0) == (0.0, False)
    assert m.update(0.0) == (0.0, False)
    assert m.update(29.0) == (pytest.approx(29.0 / 3), False)  # one spike is not a crush
    assert m.update(29.0)[1]


@pytest.mark.parametrize("env_id", [CYL, PYR])
def test_max_squeeze_crushes_and_ends_the_episode(env_id):
    env = gym.make(env_id, crush_scale=1.0)
    _, rewards, infos, terminated = _episode(env, policy="max_squeeze", seed=1)
    last = infos[-1]
    assert terminated and last["crushed"] and not last["is_success"]
    assert last["grip_force"] > infos[0]["crush_limit"]
    assert not any(i["crushed"] for i in infos[1:-1])
    assert last[REWARD_PREFIX + "drop"] != 0.0
    plain = gym.make(env_id)
    _, _, infos_v0, _ = _episode(plain, policy="max_squeeze", seed=1)
    assert len(infos_v0) > len(infos) and not any(i["crushed"] for i in infos_v0[1:])
    assert infos_v0[0]["crush_limit"] == math.inf


# upright bound --------------------------------------------------------------------------------
def test_hold_tracker_upright_bound_uses_the_reset_orientation():
    tilt = 0.2
    q_tilted = np.array([math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0])
    q_up = np.array([1.0, 0.0, 0.0, 0.0])
    pos = np.zeros(3)
    for bound, held in [(None, True), (0.25, True), (0.15, False)]:
        t = HoldTracker(0.05, 0.01, 0.25, hold_step=2, upright_angle=bound)
        t.start(pos, q_up)
        t.update(1, True, pos, q_up)
        out = t.update(2, True, pos, q_tilted)  # the hold pose itself is tilted
        assert out.held_now is held and out.success is held
        assert t.tilt_from_start(q_tilted) == pytest.approx(tilt)


def test_tight_upright_bound_fails_a_scripted_hold_that_succeeds_without_it():
    _, _, free, _ = _episode(gym.make(CYL), seed=0)
    _, _, bounded, _ = _episode(gym.make(CYL, upright_angle=0.01), seed=0)
    assert free[-1]["is_success"] and not bounded[-1]["is_success"]


# the candidate configuration -----------------------------------------------------------------
@pytest.mark.parametrize("env_id", [CYL, PYR])
def test_reward_is_the_sum_of_its_terms_with_the_candidate_rules(env_id):
    env = gym.make(env_id, **V1_CANDIDATE_KWARGS[KIND[env_id]])
    for policy in ("scripted", "max_squeeze"):
        _, rewards, infos, _ = _episode(env, policy=policy, seed=2)
        for r, info in zip(rewards, infos[1:], strict=True):
            assert r == pytest.approx(sum(info[REWARD_PREFIX + t] for t in REWARD_TERMS),
                                      abs=1e-12)


@pytest.mark.parametrize("env_id", [CYL, PYR])
def test_check_env_with_the_candidate_rules(env_id):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env

    kwargs = V1_CANDIDATE_KWARGS[KIND[env_id]]
    # made outside the check: gymnasium's make notes that a -v1 of the id exists
    bare, wrapped = gym.make(env_id, **kwargs).unwrapped, gym.make(env_id, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(bare, skip_render_check=True)
        check_env(wrapped, warn=True)
    assert [str(w.message) for w in caught] == []


# bad values -----------------------------------------------------------------------------------
BAD = [
    ("disturbance_pulses", -1), ("disturbance_pulses", 1.5), ("disturbance_pulses", True),
    ("disturbance_pulses", "2"), ("disturbance_pulses", 101),
    ("disturbance_force", -0.1), ("disturbance_force", math.nan), ("disturbance_force", math.inf),
    ("disturbance_force", True), ("disturbance_force", "1"),
    ("disturbance_torque", -1.0), ("disturbance_torque", math.nan), ("disturbance_torque", False),
    ("disturbance_duration", (0.2, 0.1)), ("disturbance_duration", (0.0, 0.1)),
    ("disturbance_duration", (-0.1, 0.1)), ("disturbance_duration", (0.1, math.inf)),
    ("disturbance_duration", 0.1), ("disturbance_duration", "0.1"),
    ("crush_scale", 0.0), ("crush_scale", -1.0), ("crush_scale", math.nan),
    ("crush_scale", math.inf), ("crush_scale", True), ("crush_scale", "1"),
    ("crush_window", 0), ("crush_window", 2.0), ("crush_window", True), ("crush_window", 51),
    ("upright_angle", 0.0), ("upright_angle", -0.1), ("upright_angle", 4.0),
    ("upright_angle", math.nan), ("upright_angle", True), ("upright_angle", "0.3"),
    ("timestep", 0.0), ("timestep", -0.001), ("timestep", 0.02), ("timestep", math.nan),
    ("timestep", math.inf), ("timestep", True), ("timestep", "0.005"),
    ("observe_object", 1), ("observe_object", "yes"), ("observe_object", None),
]


@pytest.mark.parametrize(("name", "value"), BAD, ids=[f"{n}={v!r}" for n, v in BAD])
def test_bad_values_fail_at_make_naming_the_argument(name, value):
    with pytest.raises(ValueError, match=name):
        gym.make(CYL, **{name: value})


def test_horizon_shorter_than_the_hold_is_refused_with_pulses():
    env = gym.make(CYL, disturbance_pulses=1, max_episode_steps=5)
    with pytest.raises(ValueError, match="no hold steps for disturbances"):
        env.reset(seed=0)


def test_reset_info_has_the_documented_reset_keys():
    from grasp_env.tasks.hold import RESET_INFO

    _, info = gym.make(PYR, crush_scale=1.0).reset(seed=0)
    assert set(RESET_INFO) <= set(info)
    assert 0.0 < info["crush_limit"] < math.inf


# v1 physics and the observed object --------------------------------------------------------
def test_timestep_sets_the_physics_step_and_the_env_step():
    env = gym.make(CYL, timestep=0.005, frame_skip=8).unwrapped
    assert env.model.opt.timestep == 0.005 and env.dt == pytest.approx(0.04, abs=1e-15)
    assert env.metadata["render_fps"] == 25


def test_timestep_times_frame_skip_longer_than_a_second_is_refused():
    with pytest.raises(ValueError, match="timestep x frame_skip"):
        gym.make(CYL, timestep=0.01, frame_skip=101)


@pytest.mark.parametrize("env_id", [CYL, PYR])
def test_observed_object_block_holds_weight_friction_and_crush_limit(env_id):
    plain = gym.make(env_id, crush_scale=1.0)
    seen = gym.make(env_id, crush_scale=1.0, observe_object=True)
    layout = seen.unwrapped.obs_layout
    assert list(layout)[-1] == "object_props" and layout["object_props"] == 3
    assert seen.observation_space.shape[0] == plain.observation_space.shape[0] + 3
    o0, _ = plain.reset(seed=4)
    o1, info = seen.reset(seed=4)
    obj = info["object"]
    weight = obj["mass"] * 9.81
    np.testing.assert_allclose(o1[-3:], [weight, obj["mu"], info["crush_limit"]], rtol=1e-6)
    np.testing.assert_array_equal(o1[:-3], o0)  # the rest of the layout is unchanged
    a = np.zeros(16, np.float32)
    p0, *_ = plain.step(a)
    p1, *_ = seen.step(a)
    np.testing.assert_array_equal(p1[:-3], p0)
    np.testing.assert_array_equal(p1[-3:], o1[-3:])


def test_observed_crush_limit_is_zero_when_objects_never_crush():
    obs, info = gym.make(CYL, observe_object=True).reset(seed=1)
    assert info["crush_limit"] == math.inf and obs[-1] == 0.0


# the sparse success term (the reward ablation) -----------------------------------------------
@pytest.mark.parametrize("policy", ["scripted", "max_squeeze"])
def test_success_term_pays_once_on_the_last_step_of_a_successful_episode(policy):
    env = gym.make(PYR, success_weight=3.0)
    _, rewards, infos, terminated = _episode(env, policy=policy, seed=5)
    paid = [i["reward_success"] for i in infos[1:]]
    if infos[-1]["is_success"] and not terminated:
        assert paid[:-1] == [0.0] * (len(paid) - 1) and paid[-1] == 3.0
    else:
        assert paid == [0.0] * len(paid)


def test_success_term_is_off_by_default_and_follows_the_horizon():
    _, _, infos, _ = _episode(gym.make(PYR), seed=5)
    assert all(i["reward_success"] == 0.0 for i in infos[1:]) and infos[-1]["is_success"]
    # with a 30-step limit the bonus comes on step 30, when the episode ends
    _, _, infos, _ = _episode(gym.make(PYR, success_weight=1.0, max_episode_steps=30), seed=5,
                              steps=30)
    assert [i["reward_success"] for i in infos[1:]] == [0.0] * 29 + [1.0]
