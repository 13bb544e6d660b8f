"""The lift reference agents: the scripted lift succeeds on held-out seeds and reports its
phases; the trivial agents (fingers never closing, wrist frozen) never lift. The 200-episode
rates are benchmarks/lift_reference_agents.py's (docs/lift.md)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from agents.scripted_lift import FrozenWristAgent, ScriptedLiftAgent

IDS = ["grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"]
SEEDS = (3_000_000, 3_000_001, 3_000_002)


def _episode(env, agent, seed):
    obs, info = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset(obs, info)
    top, phases = 0.0, []
    while True:
        obs, _, term, trunc, info = env.step(agent.predict(obs))
        top = max(top, info["object_rise"])
        phase = getattr(agent, "phase", None)
        if phase is not None and (not phases or phases[-1] != phase):
            phases.append(phase)
        if term or trunc:
            return info, top, phases


@pytest.mark.parametrize("env_id", IDS)
def test_scripted_lift_succeeds_on_held_out_seeds(env_id):
    env = gym.make(env_id)
    agent = ScriptedLiftAgent(env)
    outcomes = [_episode(env, agent, s) for s in SEEDS]
    assert sum(info["is_success"] for info, _, _ in outcomes) >= 2
    for info, top, phases in outcomes:
        assert phases == ["pregrasp", "approach", "close", "lift"]
        if info["is_success"]:
            assert top >= env.unwrapped.config.lift_height and info["lifted"]


@pytest.mark.parametrize("env_id", IDS)
def test_trivial_agents_never_lift(env_id):
    env = gym.make(env_id)
    lift_off = env.unwrapped.config.lift_off_height
    for agent in (ScriptedLiftAgent(env, close=False), FrozenWristAgent(env, tendon=1.0),
                  FrozenWristAgent(env, tendon=-1.0)):
        info, top, _ = _episode(env, agent, SEEDS[0])
        assert not info["is_success"] and top < lift_off, (agent, top)


def test_frozen_wrist_agent_holds_the_wrist_still():
    env = gym.make(IDS[0])
    agent = FrozenWristAgent(env, tendon=0.5)
    obs, _ = env.reset(seed=1)
    start = env.unwrapped.wrist_target
    for _ in range(5):
        obs = env.step(agent.predict(obs))[0]
    np.testing.assert_array_equal(env.unwrapped.wrist_target, start)
    with pytest.raises(ValueError, match="tendon"):
        FrozenWristAgent(env, tendon=2.0)


def test_yaw_periods_of_the_shapes():
    import math

    from grasp_env.shapes import Cylinder, Pyramid

    assert math.isinf(Cylinder().yaw_period)
    p = Pyramid(base=0.06, height=0.09)
    assert p.yaw_period == pytest.approx(math.pi / 2)
    v = p.vertices()
    c, s = math.cos(p.yaw_period), math.sin(p.yaw_period)
    turned = v @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    assert {tuple(np.round(x, 12)) for x in turned} == {tuple(np.round(x, 12)) for x in v}


def test_markov_teacher_decides_its_phase_from_the_state():
    """The DAgger teacher (``scripted_lift_markov``) lifts a cylinder, and its decision is a
    function of the state: a fresh teacher, asked on the same state mid-episode, gives the
    same action as the one that has been running (the grip latch aside, the only memory)."""
    from agents.scripted_lift import MarkovLiftAgent

    env = gym.make(IDS[0])
    outcomes = [_episode(env, MarkovLiftAgent(env), s) for s in SEEDS]
    # its rate is measured in docs/lift.md; here: it lifts, and only through its phases
    assert sum(info["is_success"] for info, _, _ in outcomes) >= 1
    for info, top, phases in outcomes:
        assert phases[:2] == ["pregrasp", "approach"]
        if info["is_success"]:
            assert top >= env.unwrapped.config.lift_height and phases[-1] == "lift"
    obs, reset_info = env.reset(seed=SEEDS[1])
    running = MarkovLiftAgent(env)
    running.reset(obs, reset_info)
    for _ in range(12):  # still reaching: no grip, so no latch yet
        obs, *_ = env.step(running.predict(obs))
    fresh = MarkovLiftAgent(env)
    fresh.reset(obs, reset_info)
    np.testing.assert_array_equal(fresh.predict(obs), running.predict(obs))


def test_markov_pyramid_teacher_keeps_no_memory():
    """Under the pyramid rules (tensions ramped from the observed ones, the latch read from
    the observation) the teacher is a function of the state alone: a fresh one, asked while
    the fingers are closing and again during the lift, answers exactly as the running one."""
    from agents.scripted_lift import MARKOV_RULES, MarkovLiftAgent

    assert MARKOV_RULES["pyramid"]["ramp_steps"] is not None
    env = gym.make(IDS[1])
    obs, reset_info = env.reset(seed=SEEDS[0])
    running = MarkovLiftAgent(env)
    running.reset(obs, reset_info)
    seen = set()
    for _ in range(60):
        action = running.predict(obs)
        if running.phase in ("close", "lift") and running.phase not in seen:
            seen.add(running.phase)
            fresh = MarkovLiftAgent(env)
            fresh.reset(obs, reset_info)
            np.testing.assert_array_equal(fresh.predict(obs), action)
        obs, *_ = env.step(action)
    assert seen == {"close", "lift"}


def test_markov_pyramid_ramp_limits_the_tension_rise():
    """The ramp: no tendon's tension rises by more than T_max / ramp_steps in one step."""
    from agents.scripted_lift import MARKOV_RULES, MarkovLiftAgent

    env = gym.make(IDS[1])
    obs, info = env.reset(seed=SEEDS[1])
    agent = MarkovLiftAgent(env)
    agent.reset(obs, info)
    t_max = env.unwrapped.agent_view.t_max
    from grasp_env.envs.observation import observation_slice

    tension_obs = observation_slice(env.unwrapped.obs_layout, "tendon_tension")
    rate = t_max / MARKOV_RULES["pyramid"]["ramp_steps"]
    previous = np.zeros_like(t_max)
    rose = False
    for _ in range(50):
        obs, *_ = env.step(agent.predict(obs))
        tension = obs[tension_obs] * t_max
        assert np.all(tension - previous <= rate * (1 + 1e-5) + 1e-4)
        rose = rose or bool(np.any(tension > previous + 0.5 * rate))
        previous = tension
    assert rose


def test_markov_cylinder_teacher_is_the_one_its_baseline_was_cloned_from():
    """The cylinder's rules stay as they were when agents/baselines/LiftCylinder-v0 was
    cloned: the actions of three episodes hash to those recorded with that commit (0caf807)."""
    import hashlib

    from agents.scripted_lift import MarkovLiftAgent

    env = gym.make(IDS[0])
    digest = hashlib.sha256()
    for seed in SEEDS:
        obs, info = env.reset(seed=seed)
        agent = MarkovLiftAgent(env)
        agent.reset(obs, info)
        while True:
            action = agent.predict(obs)
            digest.update(np.asarray(action, np.float32).tobytes())
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
    assert digest.hexdigest() == (
        "9c26160d96aa5308bf54eef440c87010ed20c17e8e41b53e0f69b1ba8d175a05")


def test_markov_pyramid_teacher_lifts():
    """Under the pyramid rules the state-driven teacher lifts (its rate over 200 held-out
    episodes is in docs/lift.md), through its phases."""
    from agents.scripted_lift import MarkovLiftAgent

    env = gym.make(IDS[1])
    outcomes = [_episode(env, MarkovLiftAgent(env), s) for s in SEEDS]
    assert sum(info["is_success"] for info, _, _ in outcomes) >= 2
    for info, top, phases in outcomes:
        assert phases[0] == "pregrasp" and "close" in phases
        if info["is_success"]:
            assert top >= env.unwrapped.config.lift_height and phases[-1] == "lift"
