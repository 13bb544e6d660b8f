"""What ``grasp_env.wrappers.GraspQuality`` adds to a foreign hand env's step.

Gymnasium-Robotics' ``HandManipulateBlock-v1`` (Shadow hand, block in the palm, 20 substeps of
2 ms) with and without the wrapper, in one process, in lockstep (:func:`run`): the same seeded
resets and actions for both (uniform random, then the scripted close-and-hold; see
:data:`POLICIES`), every step timed on both arms back to back, for each ``--num-edges`` (the
wrapper's friction-cone edges: our envs' 8, and 4). The table gives each arm's median and mean
``env.step`` time, wall clock and the thread's CPU time, and the overhead: wrapped / plain - 1
of the CPU-time medians (the goal: <= 15 %). CPU time because on a shared machine the wall
clock of a 2 ms step mostly measures who else ran (MuJoCo's step and our kernels are
single-threaded, so the thread's CPU time is the step's).
Results: ``docs/grasp_quality_wrapper.md``.

``--frame PATH`` also renders the picture of that page: the Shadow hand closed on the block by
:func:`shadow_close_action` (``CLOSE_STEPS`` steps from ``reset(seed=0)``; the goal block moved
out of view), captioned with the wrapper's epsilon (MUJOCO_GL=egl).

Needs the ``foreign`` extra (gymnasium-robotics 1.4.2); its joint-type comparisons are fixed
for this process by ``benchmarks.robotics_joint_fix.load_gymnasium_robotics``.

    .venv/bin/python -m benchmarks.bench_grasp_quality --frame docs/img/shadow_grasp_quality.png
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

from benchmarks.bench_training import GR_ID
from benchmarks.robotics_joint_fix import load_gymnasium_robotics
from grasp_env.envs.grasp_mechanics import CONE_EDGES
from grasp_env.wrappers import GraspQuality

#: The goal: the wrapper adds at most this share to the env's step.
OVERHEAD_GOAL = 0.15
#: Steps of :func:`shadow_close_action` after which the Shadow hand holds the block.
CLOSE_STEPS = 6


def shadow_close_action(model: mujoco.MjModel) -> np.ndarray:
    """Normalised action that curls the Shadow hand's fingers (J2, J1 of each) over a block
    lying in its palm and opposes its thumb."""
    action = np.zeros(model.nu, dtype=np.float32)
    for i in range(model.nu):
        name = model.actuator(i).name.rsplit("_", 1)[-1]
        if name.startswith(("FF", "MF", "RF", "LF")) and name.endswith(("J2", "J1")):
            action[i] = 1.0
        elif name in ("THJ4", "THJ3", "THJ1"):
            action[i] = 1.0
        elif name == "THJ0":
            action[i] = -1.0
    return action


#: The action sequences timed: uniform random actions (the contacts change every step, so
#: the mechanics run every step) and the scripted close (the hand closes on the block, then
#: holds it: the mechanics cache answers once the contacts settle).
POLICIES = ("random", "close")


def run(rounds: int, steps: int, seed: int = 0, policy: str = "random",
        num_edges: int = CONE_EDGES) -> dict[str, object]:
    """Both arms over ``rounds`` rounds of ``steps`` steps, in lockstep: each round resets
    both with the same seed (not timed), then every step times both arms on the same action
    (``policy``: one of :data:`POLICIES`), the order alternating (A B, B A, ...), so that load
    and the physics of the moment hit both alike; ``num_edges``: the wrapper's argument."""
    arms = {"plain": gym.make(GR_ID),
            "wrapped": GraspQuality(gym.make(GR_ID), "object", num_edges=num_edges)}
    rng = np.random.default_rng(seed)
    shape = arms["plain"].action_space.shape
    close = shadow_close_action(arms["plain"].unwrapped.model)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in arms}
    touching = 0
    for r in range(-1, rounds):  # round -1 warms up (numba, caches) and is not kept
        for env in arms.values():
            env.reset(seed=seed + max(r, 0))
        actions = (rng.uniform(-1.0, 1.0, (steps, *shape)).astype(np.float32)
                   if policy == "random" else np.tile(close, (steps, 1)))
        this = {name: [] for name in arms}
        for t, action in enumerate(actions):
            for name in (("plain", "wrapped") if t % 2 == 0 else ("wrapped", "plain")):
                start, cpu = time.perf_counter(), time.thread_time()
                _, _, terminated, truncated, info = arms[name].step(action)
                this[name].append((time.perf_counter() - start, time.thread_time() - cpu))
                if name == "wrapped":
                    touching += (r >= 0) and info["grasp_contact_count"] > 0
                if terminated or truncated:
                    arms[name].reset()
        if r >= 0:
            for name in arms:
                times[name] += this[name]
    for env in arms.values():
        env.close()
    return {"policy": policy, "num_edges": num_edges, "times": times, "touching": touching,
            "steps": rounds * steps}


def report(result: dict[str, object]) -> str:
    """The result table (markdown) and the overhead line (from the CPU-time medians)."""
    times = result["times"]
    clocks = ("wall", "cpu")
    med = {(arm, c): statistics.median(t[i] for t in times[arm])
           for arm in times for i, c in enumerate(clocks)}
    mean = {(arm, c): statistics.fmean(t[i] for t in times[arm])
            for arm in times for i, c in enumerate(clocks)}
    lines = [f"{result['policy']} actions, num_edges={result['num_edges']}:", "",
             "| arm | median wall (ms) | mean wall (ms) | median CPU (ms) | mean CPU (ms) |",
             "|---|---|---|---|---|"]
    for arm in ("plain", "wrapped"):
        lines.append(f"| {arm} | {med[arm, 'wall'] * 1e3:.3f} | {mean[arm, 'wall'] * 1e3:.3f} | "
                     f"{med[arm, 'cpu'] * 1e3:.3f} | {mean[arm, 'cpu'] * 1e3:.3f} |")
    over = {c: med["wrapped", c] / med["plain", c] - 1.0 for c in clocks}
    over_mean = mean["wrapped", "cpu"] / mean["plain", "cpu"] - 1.0
    verdict = "meets" if over["cpu"] <= OVERHEAD_GOAL else "misses"
    lines.append("")
    lines.append(f"overhead: {over['cpu'] * 100:+.1f} % per step (CPU-time medians; {verdict} "
                 f"the <= {OVERHEAD_GOAL * 100:.0f} % goal), {over_mean * 100:+.1f} % of the "
                 f"CPU-time means, {over['wall'] * 100:+.1f} % of the wall-clock medians; "
                 f"hand-object contact on {result['touching']} of {result['steps']} wrapped "
                 "steps")
    return "\n".join(lines)


def render_grasp(path: Path, size: int = 320) -> str:
    """Render the scripted Shadow-hand grasp to ``path`` (PNG) with its epsilon as caption;
    returns the caption."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = GraspQuality(gym.make(GR_ID, render_mode="rgb_array", width=size, height=size),
                       object_body="object")
    env.reset(seed=0)
    action = shadow_close_action(env.unwrapped.model)
    for _ in range(CLOSE_STEPS):
        _, _, _, _, info = env.step(action)
    model, data = env.unwrapped.model, env.unwrapped.data
    goal = model.jnt_qposadr[model.joint("target:joint").id]
    data.qpos[goal + 2] += 1.0  # the translucent goal block out of the picture
    mujoco.mj_forward(model, data)
    frame = env.render()
    env.close()
    caption = (f"{GR_ID} + GraspQuality: epsilon = {info['grasp_epsilon']:.3f}, "
               f"{'force closure' if info['grasp_force_closure'] else 'no force closure'}, "
               f"{info['grasp_contact_count']} contacts")
    fig = plt.figure(figsize=(size / 100, size / 100 + 0.3), dpi=100)
    fig.add_axes((0, 0.3 / (size / 100 + 0.3), 1, 1 - 0.3 / (size / 100 + 0.3))).imshow(frame)
    for ax in fig.axes:
        ax.axis("off")
    fig.text(0.5, 0.02, caption.replace(": ", ":\n", 1), ha="center", va="bottom", fontsize=6.5)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return caption


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=40)
    parser.add_argument("--steps", type=int, default=25, help="timed steps per arm and round")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num-edges", type=int, nargs="+", default=[CONE_EDGES, 4],
                        help="the wrapper's num_edges, one table each (default: 8 4)")
    parser.add_argument("--frame", type=Path, default=None,
                        help="also render the scripted grasp with its epsilon to this PNG")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    if not load_gymnasium_robotics():
        print(f"{GR_ID} needs gymnasium-robotics (pip install -e '.[foreign]')",
              file=sys.stderr)
        return 2
    print(f"{GR_ID}: {args.rounds} rounds x {args.steps} steps per arm, interleaved")
    for policy in POLICIES:
        for num_edges in args.num_edges:
            print()
            print(report(run(args.rounds, args.steps, args.seed, policy, num_edges)))
    if args.frame is not None:
        print(f"{args.frame}: {render_grasp(args.frame)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
