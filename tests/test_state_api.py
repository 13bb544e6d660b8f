"""The state API: ``get_state`` / ``set_state`` / ``reset(options={"state": s})`` replay
bitwise, in the same env and in a fresh one, on every registered id; bad states are named."""

from __future__ import annotations

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.state import CorruptStateError, EnvState, StateMismatchError

#: Every registered id.
IDS = tuple(sorted(i for i in gym.registry if i.startswith("grasp_env/")))
#: Steps replayed after the snapshot (the TimeLimit restarts counting at a restore, so the
#: replay stays inside the horizon).
REPLAY = 12


def _bits(value: object) -> object:
    """A value reduced to something ``==`` compares bit for bit (floats by their bytes)."""
    if isinstance(value, dict):
        return {k: _bits(v) for k, v in value.items()}
    if isinstance(value, (float, np.floating, np.ndarray)):
        arr = np.asarray(value)
        return (arr.dtype.str, arr.shape, arr.tobytes())
    return value


def _replay(env: gym.Env, actions: list[np.ndarray]) -> list[object]:
    out = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((_bits(obs), _bits(reward), terminated, truncated, _bits(info)))
        if terminated or truncated:
            break
    return out


def _actions(env: gym.Env, n: int, seed: int) -> list[np.ndarray]:
    env.action_space.seed(seed)
    return [env.action_space.sample() for _ in range(n)]


@pytest.mark.parametrize("env_id", IDS)
def test_restore_replays_bitwise_in_the_same_and_a_fresh_env(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=11)
    actions = _actions(env, 8 + REPLAY, seed=5)
    # k = 0 (just reset), in the hold tasks' settle phase (release still to come), after it
    for k in (0, 3, 8):
        env.reset(seed=11)
        for a in actions[:k]:
            env.step(a)
        state = env.unwrapped.get_state()
        obs_k = env.unwrapped.observe()
        reference = _replay(env, actions[k:])
        assert reference, "the episode ended at the snapshot"
        for target in (env, gym.make(env_id)):
            obs, info = target.reset(options={"state": state})
            assert _bits(obs) == _bits(obs_k)
            assert target.unwrapped.step_count == k
            assert _replay(target, actions[k:]) == reference, (env_id, k)


@pytest.mark.parametrize("kwargs", [
    {"disturbance_pulses": 3, "disturbance_force": 2.0},
    {"crush_scale": 0.5, "observe_object": True, "object_condim": 4},
])
def test_restore_replays_disturbances_and_crush_windows(kwargs: dict) -> None:
    """The drawn pulse schedule, the crush window and the object block are restored."""
    env_id = "grasp_env/GraspCylinder-v0"
    env = gym.make(env_id, **kwargs)
    env.reset(seed=2)
    actions = [np.ones(16, np.float32)] * 30
    for a in actions[:14]:
        env.step(a)
    state = env.unwrapped.get_state()
    reference = _replay(env, actions[14:])
    env.unwrapped.set_state(state)  # beneath the wrappers: the TimeLimit keeps counting
    assert _replay(env.unwrapped, actions[14:]) == reference
    fresh = gym.make(env_id, **kwargs)
    fresh.reset(options={"state": pickle.loads(pickle.dumps(state))})
    assert _replay(fresh, actions[14:]) == reference


def test_the_random_stream_continues_from_the_state() -> None:
    """The next plain reset after a restore draws what it would have drawn."""
    env_id = "grasp_env/LiftPyramid-v0"
    env = gym.make(env_id)
    env.reset(seed=4)
    state = env.unwrapped.get_state()
    want, _ = env.reset()
    fresh = gym.make(env_id)
    fresh.reset(options={"state": state})
    got, _ = fresh.reset()
    assert _bits(got) == _bits(want)


def test_a_state_is_read_only_and_picklable() -> None:
    env = gym.make("grasp_env/GraspPyramid-v0")
    env.reset(seed=0)
    state = env.unwrapped.get_state()
    assert isinstance(state, EnvState)
    with pytest.raises(ValueError):
        state.physics[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.step = 3  # type: ignore[misc]
    again = pickle.loads(pickle.dumps(state))
    assert again.checksum == state.checksum and again.time == state.time


def test_states_of_other_envs_are_named_mismatches() -> None:
    cylinder = gym.make("grasp_env/GraspCylinder-v0")
    cylinder.reset(seed=0)
    state = cylinder.unwrapped.get_state()
    with pytest.raises(StateMismatchError, match="GraspPyramidEnv"):
        gym.make("grasp_env/GraspPyramid-v0").reset(options={"state": state})
    with pytest.raises(StateMismatchError, match="LiftCylinderEnv"):
        gym.make("grasp_env/LiftCylinder-v0").unwrapped.set_state(state)
    with pytest.raises(StateMismatchError, match="settle_time"):
        gym.make("grasp_env/GraspCylinder-v0", settle_time=0.3).unwrapped.set_state(state)
    with pytest.raises(StateMismatchError, match="horizon"):
        gym.make("grasp_env/GraspCylinder-v0", max_episode_steps=60).reset(
            options={"state": state})
    # rendering is not part of the dynamics: a rendering env takes the state
    gym.make("grasp_env/GraspCylinder-v0", render_mode="rgb_array", width=64,
             height=64).unwrapped.set_state(state)


def test_corrupted_states_are_named() -> None:
    env = gym.make("grasp_env/LiftCylinder-v0")
    env.reset(seed=0)
    state = env.unwrapped.get_state()
    physics = np.array(state.physics)
    physics[3] += 1e-9
    with pytest.raises(CorruptStateError, match="checksum"):
        env.unwrapped.set_state(dataclasses.replace(state, physics=physics))
    with pytest.raises(CorruptStateError, match="physics"):
        env.unwrapped.set_state(dataclasses.replace(state, physics=physics[:-1]))
    physics[0] = np.nan
    with pytest.raises(CorruptStateError, match="not finite"):
        env.unwrapped.set_state(dataclasses.replace(state, physics=physics))
    with pytest.raises(CorruptStateError, match="EnvState"):
        env.reset(options={"state": {"qpos": [0.0]}})
    with pytest.raises(ValueError, match="not both"):
        env.reset(seed=1, options={"state": state})
    with pytest.raises(RuntimeError, match="reset"):
        gym.make("grasp_env/LiftCylinder-v0").unwrapped.get_state()
