"""The seeding scheme of ``train`` and ``eval``: disjoint blocks, so no episode is reused.

All seeds are non-negative integers; the blocks never overlap:

* training worker ``rank`` of training session ``session`` (0 for the first run, 1 for the
  first resume, ...) is seeded once with ``seed * 100_000 + session * 100 + rank``; every later
  episode of that worker continues its RNG stream. Seeds are < 1e10.
* the validation env used by the EvalCallback during training is re-seeded before every
  evaluation with ``1e10 + seed * 100_000`` (a fixed validation set, so "best model" compares
  like with like);
* ``python -m eval`` resets episode ``i`` with ``2e10 + seed * 1_000_000 + i``: held out from
  both of the above by construction;
* demonstrations (``DEMO_SEED_BASE``, 2e11) and the reference episodes whose states start a
  reset-state curriculum (``REFERENCE_STATE_SEED_BASE``, 2e12) lie above all of them.
"""

from __future__ import annotations

import numpy as np

from run_tools.errors import UsageError

MAX_SEED = 100_000  # exclusive; keeps the seed blocks below disjoint
MAX_ENVS = 100  # workers per session (ranks 0..99 fit in a session's block of 100)
MAX_SESSIONS = 1_000
MAX_EVAL_EPISODES = 1_000_000
VALIDATION_SEED_BASE = 10**10
EVAL_SEED_BASE = 2 * 10**10


def check_seed(seed: int, arg: str = "--seed") -> int:
    """Validate a user seed; the range keeps train/validation/eval seed blocks disjoint."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise UsageError(f"{arg} must be an integer, got {seed!r}")
    if not 0 <= int(seed) < MAX_SEED:
        raise UsageError(f"{arg} must be in [0, {MAX_SEED}), got {seed}")
    return int(seed)


def check_n_envs(n_envs: object, arg: str = "--n-envs") -> int:
    """Validate a worker count: each session's seed block has room for MAX_ENVS workers."""
    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or not 1 <= n_envs <= MAX_ENVS:
        raise UsageError(f"{arg} must be an integer in [1, {MAX_ENVS}], got {n_envs!r}")
    return n_envs


def train_env_seed(seed: int, session: int = 0) -> int:
    """Seed of training worker 0 in a session; worker ``rank`` gets this plus ``rank``."""
    check_seed(seed)
    if not 0 <= session < MAX_SESSIONS:
        raise UsageError(f"session must be in [0, {MAX_SESSIONS}), got {session}")
    return seed * 100_000 + session * 100


def validation_seed(seed: int) -> int:
    """Seed of the training-time validation env (EvalCallback)."""
    return VALIDATION_SEED_BASE + check_seed(seed) * 100_000


def eval_episode_seeds(seed: int, n_episodes: int) -> list[int]:
    """Reset seeds of the held-out evaluation episodes of ``python -m eval``."""
    check_seed(seed)
    if not 1 <= n_episodes <= MAX_EVAL_EPISODES:
        raise UsageError(f"--episodes must be in [1, {MAX_EVAL_EPISODES}], got {n_episodes}")
    base = EVAL_SEED_BASE + seed * 1_000_000
    return [base + i for i in range(n_episodes)]


#: Demonstrations and imitation, above every evaluation block (2e10 + 99,999 x 1e6 + i <
#: 1.2e11): ``python -m eval.collect --seed 200000000000`` for the scripted datasets of the
#: lift baselines, ``python -m train.bc`` round r episode i (run seed s; round 0: the
#: noisy-expert DART episodes, rounds >= 1: DAgger)
#: ``DEMO_SEED_BASE + s * 10_000_000 + r * 100_000 + 50_000 + i``.
DEMO_SEED_BASE = 2 * 10**11


def dagger_episode_seed(seed: int, round_: int, episode: int) -> int:
    """Reset seed of imitation round ``round_`` (0: DART, >= 1: DAgger), episode
    ``episode`` (< 50,000)."""
    check_seed(seed)
    if not 0 <= round_ < 100 or not 0 <= episode < 50_000:
        raise UsageError(f"imitation round {round_} / episode {episode} outside the seed "
                         "block (rounds 0-99, episodes < 50000)")
    return DEMO_SEED_BASE + seed * 10_000_000 + round_ * 100_000 + 50_000 + episode


#: Reference-state banks of reset-state curricula (``agents.reference_states``), above every
#: block before (demonstrations end below 2e11 + 99,999 x 1e7 + 1e7 < 1.2e12): scripted
#: reference episode ``i`` (< 1,000,000) of bank seed ``s`` is reset with
#: ``REFERENCE_STATE_SEED_BASE + s * 1_000_000 + i`` (< 2.1e12).
REFERENCE_STATE_SEED_BASE = 2 * 10**12
MAX_REFERENCE_EPISODES = 1_000_000


def reference_state_seed(seed: int, episode: int) -> int:
    """Reset seed of scripted reference episode ``episode`` of a state bank of ``seed``."""
    check_seed(seed)
    if isinstance(episode, bool) or not isinstance(episode, int) or not (
            0 <= episode < MAX_REFERENCE_EPISODES):
        raise UsageError(f"reference episode {episode!r} outside the seed block "
                         f"(0 <= episode < {MAX_REFERENCE_EPISODES})")
    return REFERENCE_STATE_SEED_BASE + seed * MAX_REFERENCE_EPISODES + episode


def set_global_seed(seed: int) -> None:
    """Seed Python, NumPy and torch (torch only if it is importable)."""
    import random

    random.seed(seed)
    np.random.seed(seed % 2**32)  # noqa: NPY002 - seeds legacy-RNG users (e.g. SB3 utils)
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is a train dependency
        return
    torch.manual_seed(seed)
