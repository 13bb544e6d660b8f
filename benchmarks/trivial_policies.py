"""Do trivial policies hold the objects under the candidate v1 rules? (docs/hold_v1_rules.md)

For each env with ``grasp_env.envs.config.V1_CANDIDATE_KWARGS`` (not registered yet: the v0
classes with the candidate kwargs), over held-out seeds, the success rate (Wilson 95 %
interval) and crush / drop rates of:

* every constant command on all tendons at each level in {-1.0, -0.9, ..., 1.0}
  (level 1.0 is max squeeze, ``agents.scripted.ConstantTensionAgent(fraction=1)``),
* ``random``: uniform actions (seeded per episode),
* the best per-tendon constant of a small search: ``--search`` candidate 16-vectors
  (uniform in [-1, 1]), every all-tendon level and the scripted agent's mean hold action,
  then ``--refine`` rounds of hill climbing around the best, each scored on
  ``--search-episodes`` seeds *disjoint from the held-out ones*; the best is re-scored on the
  held-out seeds,
* ``scripted``: the privileged ``MechanicsGripAgent`` adapted to the rules.

    python -m benchmarks.trivial_policies                      # 100 / 200 episodes per env
    python -m benchmarks.trivial_policies --episodes 30 --scripted-episodes 60   # quicker
    python -m benchmarks.trivial_policies --probe '{"mass_range": [0.5, 0.6]}'  # scripted only
    python -m benchmarks.trivial_policies --probe '{}' --agent '{"safety": 2.0}'  # agent probe
    python -m benchmarks.trivial_policies --env pyramid --apex-up \\
        --kwargs '{"materials": ["rubber"]}' --episodes 30     # the whole table, other rules

Targets of the v1 rules: every trivial policy <= 20 %, scripted >= 85 %.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable

import numpy as np

from agents.scripted import MechanicsGripAgent
from grasp_env.envs.config import V1_CANDIDATE_KWARGS
from grasp_env.envs.grasp import GraspCylinderEnv, GraspEnv, GraspPyramidEnv
from grasp_env.shapes import Pyramid

ENVS = {"cylinder": GraspCylinderEnv, "pyramid": GraspPyramidEnv}
LEVELS = tuple(round(-1.0 + 0.1 * i, 1) for i in range(21))
#: Held-out evaluation seeds start here; the per-tendon search uses SEARCH_SEED_BASE + i.
HELD_OUT_SEED_BASE = 900_000
SEARCH_SEED_BASE = 800_000
Policy = Callable[[np.ndarray], np.ndarray]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n <= 0:
        raise ValueError(f"n must be > 0, got {n!r}")
    p = successes / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def run(env, make_policy: Callable[[int], Policy], seeds: range,
        horizon: int) -> dict[str, int]:
    """Outcome counts (success, crushed, dropped, n) of one policy over ``seeds``."""
    counts = {"success": 0, "crushed": 0, "dropped": 0, "n": 0}
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        policy = make_policy(seed)
        info: dict = {}
        for _ in range(horizon):
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        counts["n"] += 1
        counts["success"] += bool(info.get("is_success", False))
        counts["crushed"] += bool(info.get("crushed", False))
        counts["dropped"] += bool(terminated and not info.get("crushed", False))
    return counts


def constant(action: np.ndarray) -> Callable[[int], Policy]:
    a = np.asarray(action, dtype=np.float32)
    return lambda seed: (lambda obs: a)


def random_policy(env) -> Callable[[int], Policy]:
    def make(seed: int) -> Policy:
        rng = np.random.default_rng(seed)
        return lambda obs: rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
    return make


def scripted(env, **agent_kwargs) -> Callable[[int], Policy]:
    def make(seed: int) -> Policy:
        agent = MechanicsGripAgent(env, **agent_kwargs)
        return agent.predict
    return make


def scripted_mean_action(env, seeds: range, horizon: int) -> np.ndarray:
    """The scripted agent's mean action over the hold steps of ``seeds``: the constant that
    copies the reference's average grip (the strongest single guess for a constant)."""
    actions = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        agent = MechanicsGripAgent(env)
        for t in range(horizon):
            a = agent.predict(obs)
            if t >= horizon // 2:
                actions.append(a)
            obs, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                break
    return np.mean(actions, axis=0) if actions else np.zeros(16)


def search_per_tendon(env, candidates: int, episodes: int, horizon: int,
                      rng: np.random.Generator, refine: int = 2,
                      perturbations: int = 12) -> tuple[np.ndarray, float]:
    """Best per-tendon constant (and its search success rate) on the search seeds: among
    the all-tendon levels, ``candidates`` uniform random 16-vectors and the scripted agent's
    mean action, then ``refine`` rounds of hill climbing (``perturbations`` Gaussian steps of
    0.2 around the best so far, clipped to [-1, 1])."""
    seeds = range(SEARCH_SEED_BASE, SEARCH_SEED_BASE + episodes)
    pool = [np.full(16, lv) for lv in LEVELS]
    pool += [rng.uniform(-1.0, 1.0, 16) for _ in range(candidates)]
    pool.append(scripted_mean_action(env, seeds, horizon))
    best, best_rate = pool[0], -1.0

    def score(pool_: list[np.ndarray]) -> None:
        nonlocal best, best_rate
        for a in pool_:
            rate = run(env, constant(a), seeds, horizon)["success"] / episodes
            if rate > best_rate:
                best, best_rate = a, rate

    score(pool)
    for _ in range(refine):
        score([np.clip(best + rng.normal(0.0, 0.2, 16), -1.0, 1.0)
               for _ in range(perturbations)])
    return best, best_rate


def row(name: str, c: dict[str, int]) -> str:
    lo, hi = wilson(c["success"], c["n"])
    return (f"{name:<28s} {c['success'] / c['n']:6.1%}  [{lo:5.1%}, {hi:5.1%}]  "
            f"crushed {c['crushed'] / c['n']:6.1%}  dropped {c['dropped'] / c['n']:6.1%}  "
            f"n={c['n']}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", choices=sorted(ENVS), nargs="*", default=sorted(ENVS))
    ap.add_argument("--episodes", type=int, default=100, help="held-out episodes, trivial")
    ap.add_argument("--scripted-episodes", type=int, default=200)
    ap.add_argument("--search", type=int, default=24, help="random per-tendon candidates")
    ap.add_argument("--search-episodes", type=int, default=10)
    ap.add_argument("--refine", type=int, default=2, help="hill-climbing rounds of the search")
    ap.add_argument("--horizon", type=int, default=40, help="steps per episode (v0 TimeLimit)")
    ap.add_argument("--probe", type=str, default=None,
                    help="JSON kwargs over the candidate; runs only the scripted agent")
    ap.add_argument("--agent", type=str, default="{}",
                    help="JSON kwargs of the scripted agent (MechanicsGripAgent)")
    ap.add_argument("--kwargs", type=str, default=None,
                    help="JSON kwargs over the candidate for the whole table")
    ap.add_argument("--apex-up", action="store_true",
                    help="pyramid only: apex up (the anti-wedge) instead of the env's apex down")
    args = ap.parse_args(argv)
    for kind in args.env:
        kwargs = dict(V1_CANDIDATE_KWARGS[kind])
        kwargs.pop("observe_object", None)  # the trivial policies ignore the observation
        if args.kwargs:
            kwargs.update(json.loads(args.kwargs))
        if args.probe:
            kwargs.update(json.loads(args.probe))
        if args.apex_up and kind != "pyramid":
            ap.error("--apex-up is for --env pyramid")
        if args.apex_up:
            env = GraspEnv(Pyramid(base=0.06, height=0.08, apex_up=True),
                           max_episode_steps_hint=args.horizon, **kwargs)
        else:
            env = ENVS[kind](max_episode_steps_hint=args.horizon, **kwargs)
        print(f"## {kind}{' (apex up)' if args.apex_up else ''}: {kwargs}")
        t0 = time.perf_counter()
        held_out = range(HELD_OUT_SEED_BASE, HELD_OUT_SEED_BASE + args.episodes)
        scripted_seeds = range(HELD_OUT_SEED_BASE, HELD_OUT_SEED_BASE + args.scripted_episodes)
        if not args.probe:
            for lv in LEVELS:
                name = f"constant {lv:+.1f}" + (" (max squeeze)" if lv == 1.0 else "")
                print(row(name, run(env, constant(np.full(16, lv)), held_out, args.horizon)),
                      flush=True)
            print(row("random", run(env, random_policy(env), held_out, args.horizon)))
            best, rate = search_per_tendon(env, args.search, args.search_episodes,
                                           args.horizon, np.random.default_rng(0),
                                           refine=args.refine)
            print(row("best per-tendon constant", run(env, constant(best), held_out,
                                                      args.horizon)))
            print(f"    (search success {rate:.0%}; action {np.round(best, 2).tolist()})")
        agent = scripted(env, **json.loads(args.agent))
        print(row("scripted", run(env, agent, scripted_seeds, args.horizon)))
        print(f"    ({time.perf_counter() - t0:.0f} s)", flush=True)
        env.close()


if __name__ == "__main__":
    main()
