"""Which envs and which physics the speed benchmarks run: every registered ``grasp_env/`` id,
and ``--physics``: ``v0`` (each id as registered), ``v1`` (5 ms x 8, the hold tasks' ``-v1``
physics, written into the env by ``physics_probes.apply_physics``, so it can be measured on
any id; on an id that already runs 5 ms x 8 it changes nothing, and on the lift ``-v1`` ids,
which run 4 ms x 10, it measures 5 ms x 8, not their physics) or
``v1-soft`` (the same with soft-finger contacts, ``object_condim=4``, the v1 candidate's
contact model: MuJoCo's torsional rows and 10 instead of 8 primitive wrenches per contact).
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import grasp_env  # noqa: F401  (registers the ids)
from benchmarks.physics_probes import PhysicsSetting, apply_physics

_V1 = PhysicsSetting("5 ms x 8", timestep=0.005, frame_skip=8)
#: ``--physics`` choices: (setting written into the env or None, ``gym.make`` kwargs).
PHYSICS: dict[str, tuple[PhysicsSetting | None, dict]] = {
    "v0": (None, {}),
    "v1": (_V1, {}),
    "v1-soft": (_V1, {"object_condim": 4}),
}


def describe(physics: str) -> str:
    """One line for a report's header."""
    setting, kwargs = PHYSICS[physics]
    what = "as registered" if setting is None else setting.name
    return f"{physics} ({what}{''.join(f', {k}={v}' for k, v in kwargs.items())})"


def registered_env_ids() -> tuple[str, ...]:
    """Every ``grasp_env/`` id in gymnasium's registry (the v1 rows appear once registered)."""
    return tuple(sorted(i for i in gym.registry if i.startswith("grasp_env/")))


def add_physics_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--physics", choices=tuple(PHYSICS), default="v0",
                        help="v0: each id's own physics; v1: 5 ms x 8 (the hold -v1 physics) "
                        "written into the env; "
                        "v1-soft: 5 ms x 8 with object_condim=4")


def make_env(env_id: str, physics: str = "v0", wrapped: bool = False) -> gym.Env:
    """``gym.make(env_id)`` (unwrapped unless ``wrapped``) with ``physics`` applied."""
    if physics not in PHYSICS:
        raise ValueError(f"physics must be one of {tuple(PHYSICS)}, got {physics!r}")
    setting, kwargs = PHYSICS[physics]
    made = gym.make(env_id, **kwargs)
    if setting is not None:
        apply_physics(made.unwrapped, setting)
    return made if wrapped else made.unwrapped


def is_lift(env: gym.Env) -> bool:
    """Whether ``env`` (wrapped or not) is a lift task (wrist commands first in its action)."""
    from grasp_env.envs.lift import LiftEnv

    return isinstance(env.unwrapped, LiftEnv)


def scripted_agent(env: gym.Env):
    """The id's privileged scripted agent: the mechanics grip (hold ids) or the scripted
    reach-close-lift (lift ids); both take ``reset(obs, info)`` and ``predict(obs)``."""
    if is_lift(env):
        from agents.scripted_lift import ScriptedLiftAgent

        return ScriptedLiftAgent(env)
    from agents.scripted import MechanicsGripAgent

    return MechanicsGripAgent(env)


def episode_limit(env_id: str) -> int:
    """The id's registered step limit (``max_episode_steps``)."""
    steps = gym.spec(env_id).max_episode_steps
    if steps is None:
        raise ValueError(f"{env_id} is registered without max_episode_steps")
    return int(steps)
