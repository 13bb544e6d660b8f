"""What runs inside RLlib's env runners: the env creator, its seeding, the info metrics.

The gymnasium registry does not travel to Ray workers, so the creator is a picklable object
that imports the env's package (``run_tools.envs.make_env`` does ``import grasp_env``) in
whichever process builds the env - on this machine or on any node of a cluster.

Seeds follow :mod:`run_tools.seeds`: env ``rank`` of a session starts from
``train_env_seed(seed, session) + rank``, rank = ``(worker_index - 1) * envs_per_runner +
vector_index`` (worker 0, the driver's own runner, samples only with ``num_env_runners=0``).
RLlib itself resets vector env ``i`` of runner ``w`` with ``config.seed + w + i``, which
overlaps between runners; :class:`RankSeed` maps that seed back to ``i`` and replaces it.

Rewards: RLlib has no reward normaliser, so with ``normalize_reward`` each env is wrapped in
gymnasium's ``NormalizeReward`` (divide by the running std of the discounted return, as
SB3's VecNormalize does, here per env) and ``ClipReward``; ``RecordEpisodeStatistics``
inside them keeps the raw episode return for the logs.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import gymnasium as gym
import numpy as np

from grasp_env.envs.info import REWARD_PREFIX
from run_tools.info_scalars import info_scalars


def env_rank(worker_index: int, vector_index: int, envs_per_runner: int) -> int:
    """The env's rank in the session (0-based, dense over all runners)."""
    return max(int(worker_index) - 1, 0) * int(envs_per_runner) + int(vector_index)


class RankSeed(gym.Wrapper):
    """Replace RLlib's first-reset seed ``base + worker_index + i`` by ``base + rank``."""

    def __init__(self, env: gym.Env, base_seed: int, worker_index: int,
                 envs_per_runner: int) -> None:
        super().__init__(env)
        self.base_seed = int(base_seed)
        self.worker_index = int(worker_index)
        self.envs_per_runner = int(envs_per_runner)
        self.rank: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> Any:
        if seed is not None:
            vector_index = int(seed) - self.base_seed - self.worker_index
            if not 0 <= vector_index < self.envs_per_runner:
                raise RuntimeError(
                    f"RLlib reset env runner {self.worker_index} with seed {seed}, not "
                    f"base {self.base_seed} + worker + index < {self.envs_per_runner}: its "
                    "seeding scheme changed, fix train/rllib/envs.py")
            self.rank = env_rank(self.worker_index, vector_index, self.envs_per_runner)
            seed = self.base_seed + self.rank
        return self.env.reset(seed=seed, options=options)


class EnvCreator:
    """Picklable ``env_creator(env_context)`` for RLlib (``config.environment(env=...)``)."""

    def __init__(self, env_id: str, env_kwargs: dict[str, Any], base_seed: int,
                 envs_per_runner: int, mujoco_log: str | None = None,
                 reward_gamma: float | None = None, clip_reward: float | None = None) -> None:
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.base_seed = int(base_seed)
        self.envs_per_runner = int(envs_per_runner)
        self.mujoco_log = mujoco_log
        self.reward_gamma = reward_gamma  # None: rewards as the env gives them
        self.clip_reward = clip_reward

    def __call__(self, env_context: Any) -> gym.Env:
        from run_tools.envs import make_env
        from run_tools.runtime import route_mujoco_warnings

        route_mujoco_warnings(self.mujoco_log)
        env = make_env(self.env_id, self.env_kwargs)
        worker_index = int(getattr(env_context, "worker_index", 0) or 0)
        env = RankSeed(env, self.base_seed, worker_index, self.envs_per_runner)
        env = gym.wrappers.RecordEpisodeStatistics(env, stats_key=EPISODE_STATS)
        if self.reward_gamma is not None:
            env = gym.wrappers.NormalizeReward(env, gamma=self.reward_gamma)
            if self.clip_reward is not None:
                env = gym.wrappers.ClipReward(env, -self.clip_reward, self.clip_reward)
        return env


#: The info key of RecordEpisodeStatistics' raw episode return ("r") and length ("l").
EPISODE_STATS = "episode"


def _metric_name(key: str) -> str:
    return f"reward/{key[len(REWARD_PREFIX):]}" if key.startswith(REWARD_PREFIX) \
        else f"metrics/{key}"


def info_metrics_callback() -> type:
    """The RLlibCallback class that sums the step infos (built lazily: ray is optional)."""
    from ray.rllib.callbacks.callbacks import RLlibCallback

    class InfoMetrics(RLlibCallback):
        """Per env runner: sum every ``reward_<term>`` and grasp metric over the sampled
        steps, count successes and add up raw returns and lengths of finished episodes
        (RecordEpisodeStatistics' info, before any reward normalisation); logged once per
        sample call as
        sums (RLlib adds them over runners), divided on the driver by the step/episode
        counts, so ``reward/<term>`` is the step mean of the iteration, as in the SB3 path.
        """

        def __init__(self) -> None:
            super().__init__()
            self._sums: dict[str, float] = defaultdict(float)
            self._counts: dict[str, int] = defaultdict(int)
            self._episodes = 0
            self._successes = 0
            self._with_success = 0
            self._raw_return = 0.0
            self._raw_length = 0

        def on_episode_step(self, *, episode: Any, **kwargs: Any) -> None:
            for key, value in info_scalars(episode.get_infos(-1)).items():
                self._sums[key] += value
                self._counts[key] += 1

        def on_episode_end(self, *, episode: Any, **kwargs: Any) -> None:
            self._episodes += 1
            last = episode.get_infos(-1)
            stats = last.get(EPISODE_STATS) or {}
            self._raw_return += float(np.asarray(stats.get("r", np.nan)).sum())
            self._raw_length += int(np.asarray(stats.get("l", 0)).sum())
            success = last.get("is_success")
            if success is not None:
                self._with_success += 1
                self._successes += int(bool(success))

        def on_sample_end(self, *, metrics_logger: Any = None, **kwargs: Any) -> None:
            if metrics_logger is None:
                return
            for key, total in self._sums.items():
                name = _metric_name(key)
                metrics_logger.log_value(("info_sums", name), total, reduce="sum")
                metrics_logger.log_value(("info_counts", name), self._counts[key],
                                         reduce="sum")
            metrics_logger.log_value(("info_sums", "episodes"), self._episodes, reduce="sum")
            metrics_logger.log_value(("info_sums", "raw_return"), self._raw_return,
                                     reduce="sum")
            metrics_logger.log_value(("info_sums", "raw_length"), self._raw_length,
                                     reduce="sum")
            metrics_logger.log_value(("info_sums", "successes"), self._successes,
                                     reduce="sum")
            metrics_logger.log_value(("info_sums", "episodes_with_success"),
                                     self._with_success, reduce="sum")
            self._sums.clear()
            self._counts.clear()
            self._episodes = self._successes = self._with_success = self._raw_length = 0
            self._raw_return = 0.0

    return InfoMetrics
