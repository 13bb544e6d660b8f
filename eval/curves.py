"""``python -m eval.curves RUN_DIR [RUN_DIR ...] --out FILE.png``: learning curves of runs
(return, success rate, reward terms) from their SB3 progress.csv logs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from run_tools.errors import UsageError, run_cli


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.curves", description=__doc__)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders written by python -m train")
    parser.add_argument("--out", type=Path, required=True, help="PNG file to write")
    parser.add_argument("--labels", nargs="*", default=None, help="one label per run")
    args = parser.parse_args(argv)
    for run in args.runs:
        if not (run / "logs").is_dir():
            raise UsageError(f"{run} is not a run folder (no logs/)")
    if args.labels and len(args.labels) != len(args.runs):
        raise UsageError(f"--labels needs {len(args.runs)} labels, got {len(args.labels)}")
    from eval.plots import plot_learning_curves

    if plot_learning_curves(args.runs, args.out, args.labels) is None:
        raise UsageError("no progress.csv with time/total_timesteps in the given runs")
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
