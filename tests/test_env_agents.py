"""Reference agents: registered, shaped right, and the scripted one actually holds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from agents.policies import available_agents, make_agent


def _run(env, agent, seed):
    obs, info = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset(obs, info)
    while True:
        a = agent.predict(obs)
        assert a.shape == env.action_space.shape and env.action_space.contains(a)
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            return info


def test_agents_are_registered():
    agents = available_agents()
    assert {"scripted", "max_squeeze", "half_tension", "random"} <= set(agents)


def test_half_tension_agent_commands_half_of_every_tmax():
    env = gym.make("grasp_env/GraspCylinder-v0")
    info = _run(env, make_agent("half_tension", env), 3)
    assert info["tendon_tension"] == pytest.approx(0.5 * env.unwrapped.agent_view.t_max.sum())


@pytest.mark.parametrize("env_id", ["grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"])
def test_scripted_agent_holds_and_uses_less_tension_than_max_squeeze(env_id):
    env = gym.make(env_id)
    scripted = make_agent("scripted", env)
    held = [_run(env, scripted, seed) for seed in (3, 4, 5)]
    assert sum(i["is_success"] for i in held) >= 2
    assert all(i["tendon_tension"] < 0.8 * env.unwrapped.agent_view.t_max.sum() for i in held)
    squeeze = make_agent("max_squeeze", env)
    info = _run(env, squeeze, 3)
    assert info["tendon_tension"] == pytest.approx(env.unwrapped.agent_view.t_max.sum())


def test_scripted_agent_rejects_other_envs():
    with pytest.raises(ValueError, match="grasp_env"):
        make_agent("scripted", gym.make("CartPole-v1"))


def test_random_agent_rarely_holds():
    env = gym.make("grasp_env/GraspCylinder-v0")
    agent = make_agent("random", env, seed=0)
    assert sum(_run(env, agent, s)["is_success"] for s in range(4)) <= 1
    assert np.isfinite(env.unwrapped.data.qpos).all()
