"""Which envs and which physics the speed benchmarks run: every registered ``grasp_env/`` id,
and ``--physics v0`` (each id as registered) or ``v1`` (the 5 ms x 8 physics the ``-v1`` ids
take, written into a v0 env by ``physics_probes.apply_physics``, so it can be measured before
those ids exist; on an id that already runs 5 ms x 8 it changes nothing).
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import grasp_env  # noqa: F401  (registers the ids)
from benchmarks.physics_probes import PhysicsSetting, apply_physics

#: ``--physics`` choices: None = the id's own physics.
PHYSICS: dict[str, PhysicsSetting | None] = {
    "v0": None,
    "v1": PhysicsSetting("5 ms x 8", timestep=0.005, frame_skip=8),
}


def registered_env_ids() -> tuple[str, ...]:
    """Every ``grasp_env/`` id in gymnasium's registry (the v1 rows appear once registered)."""
    return tuple(sorted(i for i in gym.registry if i.startswith("grasp_env/")))


def add_physics_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--physics", choices=tuple(PHYSICS), default="v0",
                        help="v0: each id's own physics; v1: 5 ms x 8 written into the env")


def make_env(env_id: str, physics: str = "v0", wrapped: bool = False) -> gym.Env:
    """``gym.make(env_id)`` (unwrapped unless ``wrapped``) with ``physics`` applied."""
    if physics not in PHYSICS:
        raise ValueError(f"physics must be one of {tuple(PHYSICS)}, got {physics!r}")
    made = gym.make(env_id)
    setting = PHYSICS[physics]
    if setting is not None:
        apply_physics(made.unwrapped, setting)
    return made if wrapped else made.unwrapped
