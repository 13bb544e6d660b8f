"""Per-episode hand sizes (``hand_length_range`` / ``hand_breadth_range``): drawn from the
seeded generator, observed, compiled without warnings, bad ranges named; off, nothing moves."""

from __future__ import annotations

import logging
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env import MUJOCO_LOGGER
from grasp_env.envs.config import HAND_BREADTH_RANGE, HAND_LENGTH_RANGE
from grasp_env.envs.hand_sizes import REFERENCE_HANDS, HandSizeRangeError
from grasp_env.envs.observation import observation_slice
from grasp_env.envs.state import StateMismatchError
from grasp_env.hand.params import HandParams

IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0",
       "grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0")
#: The whole plausible range.
EVERY_HAND = {"hand_length_range": HAND_LENGTH_RANGE, "hand_breadth_range": HAND_BREADTH_RANGE}


def _hand_size(env: gym.Env, obs: np.ndarray) -> np.ndarray:
    return obs[observation_slice(env.unwrapped.obs_layout, "hand_size")]


@pytest.mark.parametrize("env_id", IDS)
def test_a_randomised_env_passes_check_env(env_id: str) -> None:
    env = gym.make(env_id, **EVERY_HAND)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_the_observation_carries_the_hand_used(env_id: str) -> None:
    env = gym.make(env_id, **EVERY_HAND)
    plain = gym.make(env_id)
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 2
    seen = set()
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        hand = env.unwrapped.params
        seen.add(hand)
        assert HAND_LENGTH_RANGE[0] <= hand.hand_length <= HAND_LENGTH_RANGE[1]
        assert HAND_BREADTH_RANGE[0] <= hand.hand_breadth <= HAND_BREADTH_RANGE[1]
        want = np.array([hand.hand_length, hand.hand_breadth], np.float32)
        assert np.array_equal(_hand_size(env, obs), want)
        obs, *_ = env.step(env.action_space.sample())
        assert np.array_equal(_hand_size(env, obs), want)
        assert env.observation_space.contains(obs)
    assert len(seen) == 4


def test_the_same_seed_gives_the_same_hands_and_trajectories() -> None:
    def episode(env: gym.Env, seed: int) -> list[bytes]:
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs.tobytes(), repr(env.unwrapped.params).encode()]
        for _ in range(15):
            obs, reward, *_ = env.step(env.action_space.sample())
            out += [obs.tobytes(), np.float64(reward).tobytes()]
        return out

    env_id = "grasp_env/LiftCylinder-v0"
    first, second = gym.make(env_id, **EVERY_HAND), gym.make(env_id, **EVERY_HAND)
    for seed in (3, 8, 3):  # 3 again: from the size cache, the same episode
        assert episode(first, seed) == episode(second, seed)
    assert episode(first, 3) != episode(first, 8)


def test_a_drawn_hand_runs_as_the_env_made_with_that_hand() -> None:
    """The episode of a drawn hand is the fixed-hand env's (same object, same steps)."""
    env_id = "grasp_env/GraspPyramid-v0"
    rand = gym.make(env_id, hand_length_range=(0.17, 0.21))
    obs, info = rand.reset(seed=5)
    hand = rand.unwrapped.params
    fixed = gym.make(env_id, hand_length=hand.hand_length)
    fixed.unwrapped.np_random = np.random.default_rng(5)
    fixed.unwrapped.np_random.uniform(0.17, 0.21)  # the hand's draw, for the same stream
    fixed_obs, fixed_info = fixed.reset()
    assert fixed_info["object"] == info["object"]
    assert np.array_equal(fixed_obs, obs[:-2])
    action = np.full(16, 0.3, np.float32)
    for _ in range(10):
        a, *_ = rand.step(action)
        b, *_ = fixed.step(action)
        assert np.array_equal(a[:-2], b)


def test_every_sampled_hand_compiles_without_a_mujoco_warning(caplog) -> None:
    caplog.set_level(logging.WARNING, logger=MUJOCO_LOGGER)
    for env_id in ("grasp_env/GraspCylinder-v0", "grasp_env/LiftPyramid-v0"):
        env = gym.make(env_id, **EVERY_HAND)
        for seed in range(12):
            env.reset(seed=seed)
            for _ in range(3):
                env.step(env.action_space.sample())
            data = env.unwrapped.data
            assert all(data.warning[i].number == 0 for i in range(len(data.warning)))
    # the extreme hands and the reference hands, as fixed sizes
    corners = [HandParams(hl, hb) for hl in HAND_LENGTH_RANGE for hb in HAND_BREADTH_RANGE]
    for hand in (*corners, *REFERENCE_HANDS):
        env = gym.make("grasp_env/GraspCylinder-v0", hand_length=hand.hand_length,
                       hand_breadth=hand.hand_breadth)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    assert not caplog.records, [r.getMessage() for r in caplog.records]


def test_off_changes_nothing() -> None:
    env_id = "grasp_env/GraspCylinder-v0"
    a, b = gym.make(env_id), gym.make(env_id, hand_length_range=None, hand_breadth_range=None)
    assert a.observation_space == b.observation_space
    assert "hand_size" not in a.unwrapped.obs_layout
    obs_a, _ = a.reset(seed=1)
    obs_b, _ = b.reset(seed=1)
    assert obs_a.tobytes() == obs_b.tobytes()


@pytest.mark.parametrize("kwargs, match", [
    ({"hand_length_range": (0.12, 0.2)}, "hand_length_range"),
    ({"hand_length_range": (0.17, 0.25)}, "hand_length_range"),
    ({"hand_breadth_range": (0.05, 0.09)}, "hand_breadth_range"),
    ({"hand_length_range": (0.2, 0.17)}, "low <= high"),
    ({"hand_length_range": (0.17, math.nan)}, "finite"),
    ({"hand_breadth_range": (math.inf, 0.09)}, "finite"),
    ({"hand_length_range": 0.19}, "pair"),
    ({"hand_length_range": "wide"}, "pair"),
])
def test_bad_ranges_raise_a_named_error(kwargs: dict, match: str) -> None:
    with pytest.raises(HandSizeRangeError, match=match):
        gym.make("grasp_env/GraspCylinder-v0", **kwargs)


def test_allow_any_hand_size_lifts_the_plausible_bounds() -> None:
    env = gym.make("grasp_env/GraspCylinder-v0", hand_length_range=(0.14, 0.24),
                   allow_any_hand_size=True)
    env.reset(seed=0)
    assert 0.14 <= env.unwrapped.params.hand_length <= 0.24
    with pytest.raises(HandSizeRangeError, match="low <= high"):
        gym.make("grasp_env/GraspCylinder-v0", hand_length_range=(0.24, 0.14),
                 allow_any_hand_size=True)


def test_size_bounds_are_checked_on_the_extreme_hands_at_make() -> None:
    """A given object range that does not fit the smallest drawn hand raises at make."""
    with pytest.raises(ValueError, match="hand_length_range"):
        gym.make("grasp_env/GraspCylinder-v0", radius_range=(0.03, 0.045),
                 hand_length_range=(0.15, 0.2))


def test_states_carry_their_hand() -> None:
    env_id = "grasp_env/GraspCylinder-v0"
    env = gym.make(env_id, **EVERY_HAND)
    env.reset(seed=2)
    env.step(env.action_space.sample())
    state = env.unwrapped.get_state()
    action = np.full(16, 0.5, np.float32)
    want = [env.step(action)[0].tobytes() for _ in range(5)]
    fresh = gym.make(env_id, **EVERY_HAND)
    fresh.reset(seed=9)  # another hand first
    fresh.reset(options={"state": state})
    assert fresh.unwrapped.params == state.hand
    assert [fresh.step(action)[0].tobytes() for _ in range(5)] == want
    with pytest.raises(StateMismatchError, match="hand"):
        gym.make(env_id, hand_length_range=(0.15, 0.16)).reset(options={"state": state})


def test_the_scripted_agent_follows_the_drawn_hand() -> None:
    """It reads T_max and the tendon statics from the episode's model, so it keeps
    holding on drawn hands (the reference agents' success per size: docs/hand_sizes.md)."""
    from agents.scripted import MechanicsGripAgent

    env = gym.make("grasp_env/GraspCylinder-v0", **EVERY_HAND)
    agent = MechanicsGripAgent(env)
    successes = 0
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        agent.reset(obs, info)
        assert agent.statics.model is env.unwrapped.model
        for _ in range(40):
            obs, _, terminated, truncated, info = env.step(agent.predict(obs))
            if terminated or truncated:
                break
        successes += bool(info["is_success"])
    assert successes >= 5
