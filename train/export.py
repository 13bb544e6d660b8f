"""``python -m train.export RUN_DIR OUT_DIR``: copy what a shipped baseline needs out of a run.

Copies one model (``best`` or ``final``) with its matching VecNormalize statistics, the run's
``config.yaml``, ``command.txt``, ``versions.json``, ``seed.txt``, ``state.json`` and the
``progress.csv`` logs (for learning curves); no TensorBoard events, monitor files or
intermediate checkpoints. The result is itself a run folder for ``python -m eval
--checkpoint OUT_DIR`` (and for ``--plots`` learning curves). Checkpoints are pickles: ship
and load only files you produced.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from run_tools.atomic import atomic_write_text
from run_tools.checkpoints import read_state, resolve_checkpoint
from run_tools.errors import UsageError, run_cli

RUN_FILES = ("config.yaml", "command.txt", "versions.json", "seed.txt", "state.json")


def export_run(run_dir: Path, out_dir: Path, which: str = "best") -> Path:
    """Copy model + statistics + provenance of ``run_dir`` into ``out_dir``; return out_dir."""
    if which not in ("best", "final"):
        raise UsageError(f"--model must be best or final, got {which!r}")
    if not (run_dir / "config.yaml").is_file():
        raise UsageError(f"{run_dir} is not a run folder (no config.yaml)")
    files = resolve_checkpoint(run_dir, which, arg="RUN_DIR")
    if out_dir.exists() and any(out_dir.iterdir()):
        raise UsageError(f"OUT_DIR {out_dir} exists and is not empty")
    out_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy2(files.model, out_dir / files.model.name)
    if files.vecnormalize is not None:
        shutil.copy2(files.vecnormalize, out_dir / files.vecnormalize.name)
    for name in RUN_FILES:
        if (run_dir / name).is_file():
            shutil.copy2(run_dir / name, out_dir / name)
    for csv in sorted(run_dir.glob("logs/session_*/progress.csv")):
        dest = out_dir / csv.relative_to(run_dir)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(csv, dest)
    state = read_state(run_dir) or {}
    atomic_write_text(out_dir / "export.json", json.dumps({
        "source_run": str(run_dir),
        "model": files.model.name,
        "vecnormalize": files.vecnormalize.name if files.vecnormalize else None,
        "model_timesteps": state.get("best_timesteps") if which == "best"
        else state.get("num_timesteps"),
        "run_timesteps": state.get("num_timesteps"),
        "run_wall_clock_s": state.get("wall_clock_s"),
    }, indent=2) + "\n")
    return out_dir


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m train.export", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path, metavar="RUN_DIR")
    parser.add_argument("out_dir", type=Path, metavar="OUT_DIR")
    parser.add_argument("--model", choices=("best", "final"), default="best",
                        help="which model of the run to ship")
    args = parser.parse_args(argv)
    out = export_run(args.run_dir, args.out_dir, args.model)
    print(f"exported {args.run_dir} ({args.model}) -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
