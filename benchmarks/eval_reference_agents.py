"""Reference-agent table: scripted / random / max-squeeze / half-tension on both grasp envs.

Runs the committed eval CLI (``python -m eval``) for every (agent, env) pair and joins the
results with ``python -m eval.table``::

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.eval_reference_agents --episodes 100 \
        --out outputs/reference_agents

The table (success with 95 % Wilson interval, mean epsilon, mean tension / analytic
minimum) goes to ``<out>/table.md`` and stdout; it is the README's reference-agent table.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

AGENTS = ("scripted", "random", "max_squeeze", "half_tension")
ENVS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/reference_agents"))
    args = parser.parse_args(argv)
    results = []
    for env_id in ENVS:
        for agent in AGENTS:
            out = args.out / f"{env_id.split('/')[-1]}_{agent}"
            cmd = [sys.executable, "-m", "eval", "--env", env_id, "--agent", agent,
                   "--episodes", str(args.episodes), "--seed", str(args.seed),
                   "--out", str(out), "--label", agent]
            print("+", " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            results.append(str(out))
    table = args.out / "table.md"
    subprocess.run([sys.executable, "-m", "eval.table", *results, "--out", str(table)],
                   check=True)
    print(table.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
