"""``python -m eval.suite MANIFEST.yml --out DIR``: several evaluations and one results table.

The manifest (YAML, read with ``safe_load``) holds defaults and a list of evaluations; every
key is a ``python -m eval`` option (underscored)::

    episodes: 200
    seed: 0
    runs:
      - {env: grasp_env/GraspCylinder-v0, agent: ppo, label: PPO,
         checkpoint: agents/baselines/GraspCylinder-v0, plots: true, video: 1}
      - {env: grasp_env/GraspCylinder-v0, agent: scripted}
      - {env: grasp_env/GraspCylinder-v0, agent: random}

Each evaluation goes to ``DIR/<nn>_<agent>_<env>/``; the combined table to
``DIR/results_table.md``. ``--episodes``/``--video`` on the command line override the
manifest (e.g. a quick look with ``--episodes 20``).
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
from pathlib import Path
from typing import Any

import yaml

from eval.config import EvalConfig
from run_tools.atomic import atomic_write_text
from run_tools.errors import UsageError, run_cli

_FIELDS = {f.name for f in dataclasses.fields(EvalConfig)} - {"out"}


def load_manifest(path: Path) -> list[dict[str, Any]]:
    """The manifest's evaluations, each merged over the top-level defaults."""
    if not path.is_file():
        raise UsageError(f"MANIFEST {path} does not exist")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise UsageError(f"MANIFEST {path} is not valid YAML ({' '.join(str(exc).split())})") \
            from None
    if not isinstance(data, dict) or not isinstance(data.get("runs"), list) or not data["runs"]:
        raise UsageError(f"MANIFEST {path} needs a non-empty 'runs' list")
    defaults = {k: v for k, v in data.items() if k != "runs"}
    runs = []
    for i, entry in enumerate(data["runs"]):
        if not isinstance(entry, dict):
            raise UsageError(f"MANIFEST {path}: runs[{i}] must be a mapping")
        merged = {**defaults, **entry}
        unknown = set(merged) - _FIELDS
        if unknown:
            raise UsageError(f"MANIFEST {path}: runs[{i}] has unknown keys {sorted(unknown)} "
                             f"(allowed: {', '.join(sorted(_FIELDS))})")
        if "env" not in merged:
            raise UsageError(f"MANIFEST {path}: runs[{i}] has no env")
        runs.append(merged)
    return runs


def _slug(i: int, entry: dict[str, Any]) -> str:
    name = f"{i:02d}_{entry.get('label') or entry.get('agent', 'ppo')}_{entry['env']}"
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def run_suite(manifest: Path, out: Path, overrides: dict[str, Any]) -> str:
    """Run every evaluation of ``manifest`` into ``out``; return the combined table."""
    from eval.cli import evaluate
    from eval.table import results_table

    entries = load_manifest(manifest)
    folders = []
    for i, entry in enumerate(entries):
        entry = {**entry, **{k: v for k, v in overrides.items() if v is not None}}
        if "video" in entry and "episodes" in entry:
            entry["video"] = min(entry["video"], entry["episodes"])
        folder = out / _slug(i, entry)
        if isinstance(entry.get("env_kwargs"), dict):  # allow a mapping in YAML
            entry["env_kwargs"] = [f"{k}={yaml.safe_dump(v).strip()}"
                                   for k, v in entry["env_kwargs"].items()]
        try:
            cfg = EvalConfig(out=str(folder), **entry)
        except TypeError as exc:
            raise UsageError(f"MANIFEST {manifest}: runs[{i}]: {exc}") from None
        print(f"[{i + 1}/{len(entries)}] {cfg.agent} on {cfg.env} -> {folder}", flush=True)
        evaluate(cfg)
        folders.append(folder)
    table = results_table(folders)
    atomic_write_text(out / "results_table.md", table)
    return table


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.suite", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("manifest", type=Path, metavar="MANIFEST")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--episodes", type=int, default=None, help="override every entry")
    parser.add_argument("--video", type=int, default=None, help="override every entry")
    args = parser.parse_args(argv)
    table = run_suite(args.manifest, args.out, {"episodes": args.episodes,
                                                "video": args.video})
    sys.stdout.write(table)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
