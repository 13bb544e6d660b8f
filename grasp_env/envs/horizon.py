"""Hands the TimeLimit's ``max_episode_steps`` to the env, for its ``time`` observation.

Gymnasium (1.x) gives the env itself no view of the TimeLimit that ``gymnasium.make`` puts
around it (``env.unwrapped.spec.max_episode_steps`` is None), so the grasp envs register this
wrapper as an ``additional_wrappers`` entry: ``make`` applies it outside the TimeLimit and it
tells the env the step limit the caller chose (``gymnasium.make(id, max_episode_steps=n)``).
"""

from __future__ import annotations

import gymnasium as gym

__all__ = ["SyncTimeHorizon"]


class SyncTimeHorizon(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """No-op wrapper whose constructor sets the env's horizon to the TimeLimit's, if any."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        limit = env.spec.max_episode_steps if env.spec is not None else None
        if limit is not None:
            env.unwrapped.set_time_horizon(limit)
