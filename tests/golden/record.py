"""Record (or replay and compare) seeded episodes of every hold env: the refactor guard.

Each env runs ``N_RANDOM`` episodes with seeded uniform actions and ``N_SCRIPTED`` with the
privileged scripted agent. Per step we keep the action, observation, reward, termination
flags and every numeric ``info`` entry; per episode the reset observation, the reset
``info["object"]`` and the final MuJoCo state (qpos, qvel, act, ctrl, time).

Replaying (``tests/test_golden_episodes.py``) feeds the *recorded* actions back, so one
deviation cannot snowball through the scripted agent's feedback; the scripted agent's own
action is recomputed on every replayed step and compared with the recorded one.

    python tests/golden/record.py            # writes tests/golden/episodes_v0.npz
    python tests/golden/record.py --version v1   # tests/golden/episodes_v1.npz

The ``-v1`` ids (:data:`VERSIONS`) are recorded the same way with fewer episodes (25 + 25 per
env, ~0.3 MB), on the same seeds as v0's first ones.

The recording was made on main at commit bd540d9 (before the mechanics/env refactor), first
stored one array per episode and key (7.3 MB, commit 9e74bf2), then repacked without
re-running anything into the compact layout of :func:`pack` (~1.5 MB): per-step values of all
episodes concatenated, with the episode lengths; observations (float32 copies of MuJoCo state,
always compared bitwise) kept as SHA-256 digests of their bytes.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import grasp_env  # noqa: E402,F401  (registers the envs)

ENV_IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0")
N_RANDOM = 100
N_SCRIPTED = 100
SEED_BASE = 7_000_000
#: info keys recorded per step (numbers and bools; ``object`` is recorded at reset).
INFO_KEYS = (
    "epsilon", "force_closure", "wrench_residual", "contact_count", "fingers_in_contact",
    "min_grip_force", "grip_feasible", "tendon_tension", "tension_needed", "is_success",
    "released", "sim_unstable",
    "reward_approach", "reward_contact", "reward_closure", "reward_force_closure",
    "reward_equilibrium", "reward_hold", "reward_effort", "reward_drop",
)
OBJECT_KEYS = ("size", "height", "mass", "mu")
#: Per-step arrays stored as values (concatenated over episodes).
STEP_KEYS = ("action", "reward", "terminated", "truncated", *INFO_KEYS)
#: Per-episode arrays stored as values (concatenated, with their lengths).
EPISODE_KEYS = ("object", "final_state")
#: Arrays stored as a SHA-256 digest only (compared bitwise, never within a tolerance).
DIGEST_KEYS = ("obs", "reset_obs")
PATH = Path(__file__).with_name("episodes_v0.npz")


class Recording(NamedTuple):
    """One version's recording: its env ids, episodes per env and policy, and file (a
    NamedTuple: this module is also loaded by path, outside ``sys.modules``)."""

    env_ids: tuple[str, ...]
    n_random: int
    n_scripted: int
    path: Path


#: The recordings by version (v0: made before the refactor; v1: at the ids' registration).
VERSIONS: dict[str, Recording] = {
    "v0": Recording(ENV_IDS, N_RANDOM, N_SCRIPTED, PATH),
    "v1": Recording(tuple(e.replace("-v0", "-v1") for e in ENV_IDS), 25, 25,
                    Path(__file__).with_name("episodes_v1.npz")),
}


#: key -> why the replays compare it within :data:`TOL` instead of bitwise.
HOST_DEPENDENT: dict[str, str] = {
    # Not a code change: on another host CPU (AMD EPYC, 2026-12-23; the recording and every
    # earlier CI run matched bitwise) with the same package versions (numpy 2.4.6, scipy
    # 1.17.1, numba 0.68.1, mujoco 4.0.1), the tendon statics' NNLS result differs in its
    # last bits (at most 9.3e-12 N on tensions of ~10-300 N) while the physics, the
    # observations, every other info value and the scripted agent's actions stay bitwise
    # over all 400 episodes. OPENBLAS_CORETYPE (Haswell / Zen / Sandybridge) does not move it,
    # so the source is not pinned down beyond "host-dependent floating point".
    "tension_needed": "host-dependent last bits of the statics' NNLS",
    "reward_effort": "computed from tension_needed",
    "reward": "sums reward_effort",
}
TOL = 1e-12


def same(key: str, got: np.ndarray, want: np.ndarray) -> None:
    """Assert a replayed array equals the recorded one: bitwise (NaN/inf included), or within
    :data:`TOL` for the :data:`HOST_DEPENDENT` keys (``key``'s last ``/`` part)."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, f"{key}: shape {got.shape} != recorded {want.shape}"
    if key.split("/")[-1] in HOST_DEPENDENT:
        np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL, err_msg=key)
    else:
        np.testing.assert_array_equal(got, want, err_msg=key, strict=True)


def save(arrays: dict[str, np.ndarray], out: Path) -> None:
    """Write a recording (compressed) and say what was written."""
    np.savez_compressed(out, **arrays)
    print(f"wrote {out} ({arrays['steps'].size} episodes, {arrays['steps'].sum()} steps, "
          f"{out.stat().st_size / 1e6:.2f} MB)")


def digest(a: np.ndarray) -> str:
    """SHA-256 of an array's dtype, shape and C-order bytes."""
    a = np.ascontiguousarray(a)
    return hashlib.sha256(f"{a.dtype.str}{a.shape}".encode() + a.tobytes()).hexdigest()


def pack(episodes: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The file layout: episode lengths, concatenated values, digests (see the module doc)."""
    out: dict[str, np.ndarray] = {"steps": np.array([len(e["reward"]) for e in episodes])}
    for k in STEP_KEYS:
        out[k] = np.concatenate([e[k] for e in episodes])
    for k in EPISODE_KEYS:
        out[k] = np.concatenate([e[k] for e in episodes])
        out[k + "_len"] = np.array([len(e[k]) for e in episodes])
    for k in DIGEST_KEYS:
        out[k + "_sha256"] = np.array([digest(e[k]) for e in episodes])
    return out


def unpack(z: dict[str, np.ndarray]) -> list[dict[str, object]]:
    """Inverse of :func:`pack`: per episode, values by key and ``<key>_sha256`` digests."""
    def split(a: np.ndarray, lengths: np.ndarray) -> list[np.ndarray]:
        return np.split(a, np.cumsum(lengths)[:-1])

    steps = z["steps"]
    episodes: list[dict[str, object]] = [{} for _ in steps]
    for k in STEP_KEYS:
        for e, v in zip(episodes, split(z[k], steps), strict=True):
            e[k] = v
    for k in EPISODE_KEYS:
        for e, v in zip(episodes, split(z[k], z[k + "_len"]), strict=True):
            e[k] = v
    for k in DIGEST_KEYS:
        for e, v in zip(episodes, z[k + "_sha256"], strict=True):
            e[k + "_sha256"] = str(v)
    return episodes


def plan_episodes(rec: Recording, seed_base: int) -> list[tuple[str, str, int]]:
    """(env id, policy, seed) of every episode of ``rec``, in recording order: per env (the
    e-th) ``n_random`` random episodes on seeds ``seed_base + 10000 e + i``, then
    ``n_scripted`` scripted ones from ``seed_base + 10000 e + 5000``."""
    plan = []
    for e, env_id in enumerate(rec.env_ids):
        plan += [(env_id, "random", seed_base + 10_000 * e + i) for i in range(rec.n_random)]
        plan += [(env_id, "scripted", seed_base + 10_000 * e + 5_000 + i)
                 for i in range(rec.n_scripted)]
    return plan


def episode_plan(version: str = "v0") -> list[tuple[str, str, int]]:
    """(env id, policy, seed) of every recorded episode of ``version``, in recording order."""
    return plan_episodes(VERSIONS[version], SEED_BASE)


def play_episode(env: gym.Env, agent_type: Callable[[gym.Env], Any] | None, seed: int,
                 info_keys: Sequence[str], actions: np.ndarray | None = None
                 ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """One episode from ``reset(seed=seed)``, driven by ``agent_type(env)`` (made after the
    reset) or, with None, by uniform actions seeded with ``seed``; with ``actions`` given,
    those are replayed instead and the agent's own action is kept beside each. Returns the
    per-step arrays (``action``, ``agent_action``, ``obs``, ``reward``, ``terminated``,
    ``truncated`` and ``info_keys`` as floats), ``reset_obs`` and the final MuJoCo state
    (qpos, qvel, act, ctrl, time), and the reset info."""
    obs, reset_info = env.reset(seed=seed)
    agent = agent_type(env) if agent_type is not None else None
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {k: [] for k in ("action", "agent_action", "obs", "reward",
                                             "terminated", "truncated", *info_keys)}
    reset_obs = obs
    t = 0
    while True:
        own = (np.asarray(agent.predict(obs), dtype=np.float32) if agent is not None
               else rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32))
        if actions is not None and t >= len(actions):
            raise AssertionError(f"episode {seed} runs longer than recorded ({t} steps)")
        act = own if actions is None else actions[t]
        obs, reward, terminated, truncated, info = env.step(act)
        for k, v in (("action", act), ("agent_action", own), ("obs", obs), ("reward", reward),
                     ("terminated", terminated), ("truncated", truncated)):
            rows[k].append(v)
        for k in info_keys:
            rows[k].append(float(info[k]))
        t += 1
        if terminated or truncated:
            break
    d = env.unwrapped.data
    out = {k: np.asarray(v) for k, v in rows.items()}
    out["reset_obs"] = np.asarray(reset_obs)
    out["final_state"] = np.concatenate([d.qpos, d.qvel, d.act, d.ctrl, [d.time]])
    return out, reset_info


def _object_size(obj: dict[str, Any]) -> float:
    """The recorded size of a reset's ``info["object"]``: a cylinder's radius, a pyramid's
    base."""
    return float(obj["radius"] if "radius" in obj else obj["base"])


def run_episode(env: gym.Env, policy: str, seed: int,
                actions: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """One episode; with ``actions`` given, replay them (and record the scripted agent's
    own action beside each, in ``agent_action``)."""
    from agents.scripted import MechanicsGripAgent

    agent_type = MechanicsGripAgent if policy == "scripted" else None
    out, reset_info = play_episode(env, agent_type, seed, INFO_KEYS, actions)
    obj = reset_info["object"]
    out["object"] = np.array([_object_size(obj), *(float(obj[k]) for k in OBJECT_KEYS[1:])])
    return out


def play_plan(env_ids: Sequence[str], plan: list[tuple[str, str, int]],
              run: Callable[[gym.Env, str, int], dict[str, np.ndarray]]
              ) -> list[dict[str, np.ndarray]]:
    """``run(env, policy, seed)`` for every planned episode, one env per id (closed after)."""
    envs = {env_id: gym.make(env_id) for env_id in env_ids}
    try:
        return [run(envs[env_id], policy, seed) for env_id, policy, seed in plan]
    finally:
        for env in envs.values():
            env.close()


def record(version: str = "v0") -> dict[str, np.ndarray]:
    """The recording of ``version`` in the file layout of :func:`pack`."""
    return pack(play_plan(VERSIONS[version].env_ids, episode_plan(version), run_episode))


def recorder_cli(description: str, versions: dict[str, Recording],
                 record_version: Callable[[str], dict[str, np.ndarray]],
                 argv: list[str] | None = None) -> int:
    """The recorders' command line: ``--version`` (one of ``versions``) and ``--out``
    (default: the version's file)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--version", choices=sorted(versions), default="v0")
    p.add_argument("--out", type=Path, default=None, help="default: the version's file")
    args = p.parse_args(argv)
    save(record_version(args.version), args.out or versions[args.version].path)
    return 0


def main(argv: list[str] | None = None) -> int:
    return recorder_cli(__doc__.splitlines()[0], VERSIONS, record, argv)


if __name__ == "__main__":
    raise SystemExit(main())
