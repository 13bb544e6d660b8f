"""env.step time vs the physics time of the same steps, measured in one run; reset time.

Episodes of two policies - uniform random actions (seeded) and the id's scripted agent
(``agents.scripted.MechanicsGripAgent`` on the hold ids, ``agents.scripted_lift.
ScriptedLiftAgent`` on the lift ids), each up to the id's step limit - are recorded first,
then replayed (the envs are deterministic):
for each step the state before it is copied into a second MjData; ``env.step`` (reward
computed, as on every step) is timed on the env and ``mj_step(nstep=frame_skip)`` with the
same ctrl and mocap is timed on the copy (MuJoCo alone), so both columns cover exactly the
same physics, interleaved in one run. Every episode is replayed ``--repeats`` times (3) and
each step's time is the minimum over the replays, for both columns (noise filter, as in
``timeit``).
Reported per env step: mean times, the ratio of the means and of the medians, and the
reset time, per env and policy::

    .venv/bin/python -m benchmarks.bench_env --episodes 20
    .venv/bin/python -m benchmarks.bench_env --episodes 20 --policies random
    .venv/bin/python -m benchmarks.bench_env --physics v1   # 5 ms x 8 (hold -v1) on every id
    .venv/bin/python -m benchmarks.bench_env --physics v1-soft   # and condim 4

Env ids: every registered ``grasp_env/`` id (``--envs`` to pick); ``--physics v1`` writes the
5 ms x 8 physics of the ``-v1`` ids into each env, ``v1-soft`` also soft-finger contacts
(``benchmarks/bench_setup.py``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import grasp_env  # noqa: F401
from benchmarks.bench_setup import (
    add_physics_option,
    describe,
    episode_limit,
    make_env,
    registered_env_ids,
    scripted_agent,
)

POLICIES = ("scripted", "random")


def record_actions(env_id: str, episodes: int, policy: str = "scripted",
                   physics: str = "v0") -> list[list[np.ndarray]]:
    """Action sequences of ``policy`` (``scripted`` or seeded uniform ``random``), recorded
    first so that no agent computation runs between the timed steps (it would evict the
    caches and bill the env for it)."""
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    env = make_env(env_id, physics, wrapped=True)
    agent = scripted_agent(env) if policy == "scripted" else None
    out = []
    for ep in range(episodes):
        obs, info = env.reset(seed=10_000 + ep)
        rng = np.random.default_rng(10_000 + ep)
        if agent is not None:
            agent.reset(obs, info)
        acts = []
        for _ in range(episode_limit(env_id)):
            a = (agent.predict(obs) if agent is not None
                 else rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32))
            acts.append(a)
            obs, _, term, trunc, _ = env.step(a)
            if term or trunc:
                break
        out.append(acts)
    return out


def bench(env_id: str, episodes: list[list[np.ndarray]], wrapped: bool,
          repeats: int = 3, physics: str = "v0") -> dict[str, float]:
    """Per-step times (s) of env.step and of the same physics, each the minimum over
    ``repeats`` replays (as ``timeit`` does: the minimum filters out interference from
    other processes on a shared machine; it does not favour either column)."""
    made = make_env(env_id, physics, wrapped=True)
    env = made if wrapped else made.unwrapped
    base = made.unwrapped
    shadow = mujoco.MjData(base.model)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(base.model, spec))
    n_steps = sum(len(a) for a in episodes)
    t_env = np.full((repeats, n_steps), np.inf)
    t_phys = np.full((repeats, n_steps), np.inf)
    t_reset = []
    for rep in range(repeats + 1):  # replay 0 warms up numba and the caches
        k = 0
        for ep, actions in enumerate(episodes):
            t0 = time.perf_counter()
            env.reset(seed=10_000 + ep)
            t1 = time.perf_counter()
            for action in actions:
                mujoco.mj_getState(base.model, base.data, state, spec)
                t2 = time.perf_counter()
                _, _, term, trunc, _ = env.step(action)
                t3 = time.perf_counter()
                # the same physics on a copy: same state, same ctrl, same model
                mujoco.mj_setState(base.model, shadow, state, spec)
                shadow.ctrl[:] = base.data.ctrl
                shadow.mocap_pos[:] = base.data.mocap_pos
                t4 = time.perf_counter()
                mujoco.mj_step(base.model, shadow, nstep=base.frame_skip)
                t5 = time.perf_counter()
                if rep:
                    t_env[rep - 1, k] = t3 - t2
                    t_phys[rep - 1, k] = t5 - t4
                k += 1
                if term or trunc:
                    break
            if rep:
                t_reset.append(t1 - t0)
    e = t_env.min(axis=0) * 1e3
    p = t_phys.min(axis=0) * 1e3
    return {"steps": e.size, "env_ms_median": float(np.median(e)), "env_ms_mean": e.mean(),
            "phys_ms_median": float(np.median(p)), "phys_ms_mean": p.mean(),
            "ratio_mean": e.mean() / p.mean(), "ratio_median": float(np.median(e) / np.median(p)),
            "reset_ms_median": float(np.median(t_reset) * 1e3),
            "reset_ms_max": float(np.max(t_reset) * 1e3)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--policies", nargs="+", choices=POLICIES, default=list(POLICIES))
    parser.add_argument("--envs", nargs="+", default=None,
                        help="env ids (default: every registered grasp_env/ id)")
    parser.add_argument("--wrappers", nargs="+", choices=("none", "make"),
                        default=["none", "make"],
                        help="time the unwrapped env, gymnasium.make's wrapped env, or both")
    parser.add_argument("--repeats", type=int, default=3,
                        help="timed replays per episode; each step's time is their minimum")
    add_physics_option(parser)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    env_ids = registered_env_ids() if args.envs is None else tuple(args.envs)
    unknown = [e for e in env_ids if e not in gym.registry]
    if unknown:
        parser.error(f"--envs: not registered: {unknown}")
    print(f"physics: {describe(args.physics)}")
    print(f"{'env':<20}{'policy':<10}{'wrappers':<10}{'steps':>6}{'env.step ms':>13}"
          f"{'physics ms':>12}{'ratio(mean)':>13}{'ratio(med)':>12}{'reset ms':>10}")
    for env_id in env_ids:
        for policy in args.policies:
            episodes = record_actions(env_id, args.episodes, policy, args.physics)
            for wrappers in args.wrappers:
                r = bench(env_id, episodes, wrappers == "make", args.repeats, args.physics)
                print(f"{env_id.split('/')[-1]:<20}{policy:<10}{wrappers:<10}"
                      f"{r['steps']:>6d}{r['env_ms_mean']:>13.3f}{r['phys_ms_mean']:>12.3f}"
                      f"{r['ratio_mean']:>13.3f}{r['ratio_median']:>12.3f}"
                      f"{r['reset_ms_median']:>10.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
