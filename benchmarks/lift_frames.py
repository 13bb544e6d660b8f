"""Frames of the scripted lift (reach, grasp, lift) for the docs: docs/img/lift_<kind>.png.

    MUJOCO_GL=egl python -m benchmarks.lift_frames [--seed 3000000]

One episode per lift id with ``agents.scripted_lift.ScriptedLiftAgent``; the frame of the
first step of each phase ``approach`` (reach), ``lift`` (grasped) and the last step (held),
side by side, from the ``front`` camera.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import numpy as np  # noqa: E402

import grasp_env  # noqa: E402,F401
from agents.scripted_lift import ScriptedLiftAgent  # noqa: E402


def frames(env_id: str, seed: int) -> tuple[np.ndarray, bool]:
    env = gym.make(env_id, render_mode="rgb_array", width=360, height=360,
                   camera="front")
    agent = ScriptedLiftAgent(env)
    obs, _ = env.reset(seed=seed)
    agent.reset()
    shots, seen = [], set()
    while True:
        obs, _, term, trunc, info = env.step(agent.predict(obs))
        if agent.phase in ("approach", "lift") and agent.phase not in seen:
            seen.add(agent.phase)
            shots.append(env.render())
        if term or trunc:
            shots.append(env.render())
            break
    env.close()
    return np.concatenate(shots, axis=1), bool(info["is_success"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=3_000_000)
    p.add_argument("--out", default=str(ROOT / "docs" / "img"))
    args = p.parse_args(argv)
    for env_id, kind in (("grasp_env/LiftCylinder-v0", "cylinder"),
                         ("grasp_env/LiftPyramid-v0", "pyramid")):
        image, success = frames(env_id, args.seed)
        path = Path(args.out) / f"lift_{kind}.png"
        imageio.imwrite(path, image)
        print(f"{env_id} seed {args.seed}: success {success} -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
