"""Reset cost with per-episode hand sizes: ms per ``reset()`` on every v0 task.

Rows per env id: ``fixed hand`` (the registered id, no size drawn: the baseline),
``new size every reset`` (``hand_length_range`` and ``hand_breadth_range`` over the whole
plausible range: a continuous draw never repeats, so each reset compiles the new hand's
scene through MjSpec), and ``cached sizes`` (a size seen before: the scene comes from the
env's size cache; measured by re-seeding a few seeds in turn). Medians over ``--resets``
resets after two warm-up resets, in one process. The goal is <= 50 ms per reset on 2 cores.
Run: ``python -m benchmarks.bench_hand_reset [--resets 40]``; docs/hand_sizes.md quotes it.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gymnasium as gym

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.config import HAND_BREADTH_RANGE, HAND_LENGTH_RANGE
from grasp_env.envs.hand_sizes import CACHE_SIZE

IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0",
       "grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0")
EVERY_HAND = {"hand_length_range": HAND_LENGTH_RANGE, "hand_breadth_range": HAND_BREADTH_RANGE}
#: Seeds cycled for the cached row (fewer than the cache holds, so every size stays cached).
CACHED_SEEDS = 4


def reset_ms(env: gym.Env, seeds: list[int | None]) -> float:
    """Median wall time of ``env.reset(seed=s)`` over ``seeds``, ms."""
    times = []
    for seed in seeds:
        start = time.perf_counter()
        env.reset(seed=seed)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resets", type=int, default=40, help="timed resets per row")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    assert CACHED_SEEDS < CACHE_SIZE
    n = args.resets
    print(f"ms per reset, median of {n} (after 2 warm-up resets); size cache {CACHE_SIZE}")
    print(f"{'env id':32s} {'fixed hand':>11s} {'new size every reset':>21s} "
          f"{'cached sizes':>13s}")
    for env_id in IDS:
        fixed = gym.make(env_id)
        fixed.reset(seed=0)
        fixed.reset()
        base = reset_ms(fixed, [None] * n)
        drawn = gym.make(env_id, **EVERY_HAND)
        drawn.reset(seed=0)
        drawn.reset()
        new = reset_ms(drawn, [None] * n)
        cached_env = gym.make(env_id, **EVERY_HAND)
        for seed in range(CACHED_SEEDS):
            cached_env.reset(seed=seed)
        cached = reset_ms(cached_env, [i % CACHED_SEEDS for i in range(n)])
        print(f"{env_id:32s} {base:11.2f} {new:21.2f} {cached:13.2f}")


if __name__ == "__main__":
    main()
