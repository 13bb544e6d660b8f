"""Does an off-centre centre of mass make the grip's *pattern* depend on the object?

A fixed grip force covers a fixed-ratio window of objects (docs/hold_v1_rules.md), so the v1
tasks need a demand whose *direction* changes per episode: an off-centre com (a partly filled
bottle) needs a counter-torque whose axis follows the offset. This probe moves the object's com
``--offset`` m from its axis along one body-frame direction and, per direction, searches the
best per-tendon constant (``trivial_policies.search_per_tendon``) and scores it on held-out
seeds in *every* direction. If each direction's best holds its own direction well but not the
others, the demand is directional and a fixed grip cannot meet it.

    python -m benchmarks.com_offset_probe --offset 0.012 --episodes 20

The offset is a probe hook (the object body's ``body_ipos`` after each load, its BVH box
refreshed), not an env kwarg.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks import trivial_policies
from grasp_env.envs.config import V1_CANDIDATE_KWARGS
from grasp_env.shapes import refresh_body_bvh

#: Body-frame directions of the offset (the object's frame is the world's up to the yaw
#: jitter): x+ toward the fingertips, y+ away from the palm.
DIRECTIONS = {"x+": (1.0, 0.0), "x-": (-1.0, 0.0), "y+": (0.0, 1.0), "y-": (0.0, -1.0)}


def offset_com(env, offset: np.ndarray) -> None:
    """Make every later reset load its object with the com moved by ``offset`` (body frame):
    the task's ``load_object`` (which writes the episode's object into the model) is wrapped."""
    task = env.task
    original = task.load_object

    def load(obj):
        original(obj)
        m = env.model
        body = int(env.ids.object_body)
        g = int(np.flatnonzero(m.geom_bodyid == body)[0])
        m.body_ipos[body] = m.geom_pos[g] + offset
        m.body_sameframe[body] = 0  # the com no longer sits at the body frame
        m.body_simple[body] = 0
        refresh_body_bvh(m, body)

    task.load_object = load


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", choices=sorted(trivial_policies.ENVS), default="cylinder")
    ap.add_argument("--offset", type=float, default=0.012, help="com offset, m")
    ap.add_argument("--episodes", type=int, default=20, help="held-out episodes per cell")
    ap.add_argument("--search-episodes", type=int, default=10)
    ap.add_argument("--search", type=int, default=24)
    ap.add_argument("--horizon", type=int, default=40)
    ap.add_argument("--directions", nargs="*", default=list(DIRECTIONS))
    args = ap.parse_args(argv)
    kwargs = dict(V1_CANDIDATE_KWARGS[args.env])
    kwargs.pop("observe_object", None)
    first = trivial_policies.HELD_OUT_SEED_BASE
    held_out = range(first, first + args.episodes)
    envs = {}
    for name in args.directions:
        env = trivial_policies.ENVS[args.env](max_episode_steps_hint=args.horizon, **kwargs)
        dx, dy = DIRECTIONS[name]
        offset_com(env, args.offset * np.array([dx, dy, 0.0]))
        envs[name] = env
    best: dict[str, np.ndarray] = {}
    t0 = time.perf_counter()
    for name, env in envs.items():
        a, rate = trivial_policies.search_per_tendon(env, args.search, args.search_episodes,
                                                     args.horizon, np.random.default_rng(0))
        best[name] = a
        sc = trivial_policies.run(env, trivial_policies.scripted(env), held_out, args.horizon)
        print(f"{name}: search {rate:.0%}, scripted {trivial_policies.row('', sc)}  "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        print(f"    best {np.round(a, 2).tolist()}", flush=True)
    print(f"\nrows: constant found for direction; columns: evaluated in direction "
          f"(offset {args.offset * 1000:.0f} mm, {args.episodes} held-out episodes each)")
    print("found \\ eval " + " ".join(f"{n:>6s}" for n in envs))
    for found, a in best.items():
        cells = []
        for env in envs.values():
            c = trivial_policies.run(env, trivial_policies.constant(a), held_out, args.horizon)
            cells.append(f"{c['success'] / c['n']:6.0%}")
        print(f"{found:>12s} " + " ".join(cells), flush=True)


if __name__ == "__main__":
    main()
