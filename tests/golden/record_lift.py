"""Record seeded episodes of the Lift envs: the guard for work on ``LiftEnv.step``.

Per Lift id, ``N_RANDOM`` episodes of seeded uniform actions and ``N_SCRIPTED`` of the
shipped reference (``agents.scripted_lift.ScriptedLiftAgent``). Per step: the action, reward,
termination flags and every numeric ``info`` entry (``tasks.lift.STEP_INFO``); per
episode the final MuJoCo state; observations as SHA-256 digests. Replayed by
``tests/test_golden_lift.py`` with the recorded actions (the scripted agent's own action
recomputed beside them).

    python tests/golden/record_lift.py       # writes tests/golden/episodes_lift_v0.npz
    python tests/golden/record_lift.py --version v1   # tests/golden/episodes_lift_v1.npz

Recorded at commit 24e2b2f, before the Lift step's overhead work. The ``-v1`` ids (4 ms x 10,
:data:`VERSIONS`) are recorded the same way with 6 + 6 episodes per env, on v0's first seeds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(Path(__file__).resolve().parent))

from record import (  # noqa: E402,F401  (the hold recording's; same: for the replays)
    Recording,
    digest,
    plan_episodes,
    play_episode,
    play_plan,
    recorder_cli,
    same,
)

import grasp_env  # noqa: E402,F401  (registers the envs)
from grasp_env.tasks.lift import STEP_INFO_KEYS as LIFT_STEP_INFO_KEYS  # noqa: E402

ENV_IDS = ("grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0")
N_RANDOM = 12
N_SCRIPTED = 12
SEED_BASE = 8_000_000
#: Every numeric step-info key, in the contract's order (reward terms included).
INFO_KEYS = LIFT_STEP_INFO_KEYS
PATH = Path(__file__).with_name("episodes_lift_v0.npz")
#: The recordings by version (v1: the same tasks on 4 ms x 10 physics, docs/v1_physics.md).
VERSIONS: dict[str, Recording] = {
    "v0": Recording(ENV_IDS, N_RANDOM, N_SCRIPTED, PATH),
    "v1": Recording(tuple(e.replace("-v0", "-v1") for e in ENV_IDS), 6, 6,
                    Path(__file__).with_name("episodes_lift_v1.npz")),
}


def episode_plan(version: str = "v0") -> list[tuple[str, str, int]]:
    """(env id, policy, seed) of every recorded episode of ``version``, in recording order."""
    return plan_episodes(VERSIONS[version], SEED_BASE)


def run_episode(env: gym.Env, policy: str, seed: int,
                actions: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """One episode; with ``actions``, replay them (the agent's own action kept beside)."""
    from agents.scripted_lift import ScriptedLiftAgent

    agent_type = ScriptedLiftAgent if policy == "scripted" else None
    out, _ = play_episode(env, agent_type, seed, INFO_KEYS, actions)
    for k in ("obs", "reset_obs"):
        out[k] = np.array(digest(out[k]))
    return out


def record(version: str = "v0") -> dict[str, np.ndarray]:
    """The recording of ``version``: episode lengths, values concatenated over episodes,
    observation digests one per episode."""
    episodes = play_plan(VERSIONS[version].env_ids, episode_plan(version), run_episode)
    out = {"steps": np.array([len(e["reward"]) for e in episodes])}
    for k in episodes[0]:
        out[k] = (np.array([e[k] for e in episodes]) if k in ("obs", "reset_obs")
                  else np.concatenate([np.atleast_1d(e[k]) for e in episodes]))
    return out


def unpack(z: dict[str, np.ndarray]) -> list[dict[str, np.ndarray]]:
    """Inverse of :func:`record`: per episode, its arrays by key (the digests as strings)."""
    steps = z["steps"]
    cut = np.cumsum(steps)[:-1]
    n_state = z["final_state"].size // steps.size
    episodes = [{} for _ in steps]
    for k, a in z.items():
        if k == "steps":
            continue
        parts = (list(a) if k in ("obs", "reset_obs")
                 else np.split(a, np.arange(1, steps.size) * n_state) if k == "final_state"
                 else np.split(a, cut))
        for e, v in zip(episodes, parts, strict=True):
            e[k] = v
    return episodes


def main(argv: list[str] | None = None) -> int:
    return recorder_cli(__doc__.splitlines()[0], VERSIONS, record, argv)


if __name__ == "__main__":
    raise SystemExit(main())
