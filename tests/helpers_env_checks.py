"""Checks every registered env family passes alike: the Gymnasium and SB3 env checkers
without a warning, and an unstable simulation truncating the episode with a finite
observation."""

from __future__ import annotations

import warnings
from collections.abc import Iterable

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env as gym_check_env


def assert_gymnasium_check_env_silent(env_id: str) -> None:
    """Gymnasium's env checker passes on the unwrapped env without any warning."""
    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def assert_sb3_check_env_silent(env_id: str) -> None:
    """stable-baselines3's env checker passes on the made env without any warning."""
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def assert_instability_truncates(env: gym.Env, action: np.ndarray,
                                 reward_keys: Iterable[str]) -> None:
    """After one step of ``action`` from seed 0, a blown-up velocity truncates the episode
    (not a termination) flagged ``sim_unstable``, with a finite observation, no reward and
    every reward term (``reward_keys`` of info) 0; a NaN state without a MuJoCo warning is
    caught the same way. MuJoCo logs its warning to ./MUJOCO_LOG.TXT: run it in a tmp_path."""
    env.reset(seed=0)
    env.step(action)
    env.unwrapped.data.qvel[:] = 1e12
    obs, r, term, trunc, info = env.step(action)
    assert trunc and not term and info["sim_unstable"]
    assert np.all(np.isfinite(obs)) and r == 0.0
    assert all(info[k] == 0.0 for k in reward_keys)
    env.unwrapped.data.qpos[0] = np.nan  # a NaN state without a warning is caught too
    obs, _, _, trunc, info = env.step(action)
    assert trunc and info["sim_unstable"] and np.all(np.isfinite(obs))
