"""A screen of MuJoCo solver options on the lift tasks: what each saves of a grasp step and
what it does to the scripted lift (the lever the mechanics shortcuts are not).

Every setting (:data:`SETTINGS`, ``physics_probes.PhysicsSetting`` written into the env by
``physics_probes.apply_physics`` on top of ``--kwargs``, the base physics) runs the
scripted lift on the same seeds (``--seed-base`` + i), one episode of each setting per seed
in an order that rotates with the seed, so the machine's load falls on all alike. Per
setting: the scripted success with its paired difference from the first setting (95 %
interval, seeds lost / gained), the median wall time of the steps with hand-object contact
(the grasp) and of the steps of the lifting phase (lifted off, below ``lift_height``), the
ratio of the grasp steps' summed time to the first setting's, and the Newton iterations per
MuJoCo step in the grasp (mean).

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.lift_solver_screen --episodes 30 \\
        --kwargs '{"timestep": 0.004, "frame_skip": 10}'
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import grasp_env  # noqa: F401  (registers the ids)
from benchmarks.bench_setup import episode_limit, scripted_agent
from benchmarks.mechanics_shortcuts import ENV_IDS, SEED_BASE
from benchmarks.physics_probes import PhysicsSetting, apply_physics, paired_difference
from benchmarks.profile_step import lift_phase

#: The settings screened; the first is the reference of the paired differences.
SETTINGS = (
    PhysicsSetting("base"),
    PhysicsSetting("iter 20, tol 1e-6", iterations=20, tolerance=1e-6),
    PhysicsSetting("tol 1e-5", tolerance=1e-5),
    PhysicsSetting("pyramidal", cone="pyramidal"),
)


def episode(env: Any, env_id: str, seed: int) -> dict[str, Any]:
    """One scripted lift: success, the grasp and lifting steps' times (ms), and the Newton
    iterations of each MuJoCo step of the grasp."""
    obs, info = env.reset(seed=seed)
    agent = scripted_agent(env)
    agent.reset(obs, info)
    grasp, lifting, iterations = [], [], []
    real_step = mujoco.mj_step
    counted: list[int] = []

    def counting(m, d, nstep=1):
        for _ in range(nstep):
            real_step(m, d)
            counted.append(int(d.solver_niter[0]))
    for _ in range(episode_limit(env_id)):
        action = agent.predict(obs)
        counted.clear()
        mujoco.mj_step = counting
        try:
            t0 = time.perf_counter_ns()
            obs, _, term, trunc, info = env.step(action)
            ms = (time.perf_counter_ns() - t0) * 1e-6
        finally:
            mujoco.mj_step = real_step
        if info["contact_count"] > 0:
            grasp.append(ms)
            iterations.extend(counted)
        if lift_phase(info, env.config.lift_height) == "lifting":
            lifting.append(ms)
        if term or trunc:
            break
    return {"success": bool(info["is_success"]), "grasp": grasp, "lifting": lifting,
            "iterations": iterations}


def screen(env_id: str, episodes: int, kwargs: dict[str, Any], seed_base: int
           ) -> dict[str, list[dict[str, Any]]]:
    """Every setting's episodes on seeds ``seed_base`` + i (see the module docstring)."""
    envs = {}
    for setting in SETTINGS:
        env = gym.make(env_id, **kwargs).unwrapped
        apply_physics(env, setting)
        envs[setting.name] = env
    names = list(envs)
    found: dict[str, list[dict[str, Any]]] = {name: [] for name in names}
    for i in range(episodes):
        shift = i % len(names)
        for name in names[shift:] + names[:shift]:
            found[name].append(episode(envs[name], env_id, seed_base + i))
    for env in envs.values():
        env.close()
    return found


def report(env_id: str, found: dict[str, list[dict[str, Any]]]) -> str:
    """One env's table."""
    names = list(found)
    base = found[names[0]]
    base_ok = np.array([e["success"] for e in base])
    base_sum = sum(sum(e["grasp"]) for e in base)
    lines = [f"{env_id}: {len(base)} seeds per setting", "",
             "| setting | success | vs first, paired (points, 95 % CI, lost / gained) | grasp "
             "step ms (median) | lifting step ms (median) | grasp time vs first | Newton "
             "iter per MuJoCo step in the grasp (mean) |", "|---" * 7 + "|"]
    for name in names:
        eps = found[name]
        ok = np.array([e["success"] for e in eps])
        d, lo, hi, lost, gained = paired_difference(base_ok, ok)
        grasp = [t for e in eps for t in e["grasp"]]
        lifting = [t for e in eps for t in e["lifting"]]
        iterations = [n for e in eps for n in e["iterations"]]
        lines.append(f"| {name} | {ok.mean() * 100:.1f} % | {d * 100:+.1f} [{lo * 100:+.1f}, "
                     f"{hi * 100:+.1f}] ({lost} / {gained}) | {np.median(grasp):.2f} | "
                     f"{np.median(lifting) if lifting else float('nan'):.2f} | "
                     f"{sum(grasp) / base_sum:.3f} | {np.mean(iterations):.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=30, help="seeds per env")
    parser.add_argument("--seed-base", type=int, default=SEED_BASE)
    parser.add_argument("--envs", nargs="+", choices=ENV_IDS, default=list(ENV_IDS))
    parser.add_argument("--kwargs", type=json.loads, default={},
                        help="JSON object of gymnasium.make kwargs (the base physics)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    print(f"solver screen, scripted lift, base kwargs {args.kwargs}, seeds {args.seed_base}...")
    for env_id in args.envs:
        screen(env_id, 1, args.kwargs, 0)  # warm-up: numba kernels, not reported
        started = time.perf_counter()
        found = screen(env_id, args.episodes, args.kwargs, args.seed_base)
        print()
        print(report(env_id, found))
        print(f"({time.perf_counter() - started:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
