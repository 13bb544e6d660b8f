"""Hand-size generalisation: the shipped baselines and reference agents on five hand sizes.

Every PPO baseline and scripted reference agent of the manifest (``agents/baselines/
manifest.yml``; the trivial policies are left out) is evaluated on each of the five
reference hands (``envs.hand_sizes.REFERENCE_HANDS``: the 5th-percentile woman to the
95th-percentile man, the default 190 x 85 mm hand among them) as a fixed size
(``hand_length`` / ``hand_breadth`` kwargs; the PPO baselines were trained on the 190 mm
hand, so they are evaluated with ``allow_env_mismatch``), over the held-out seeds of
``python -m eval`` (2e10 + i): success with its 95 % Wilson interval. Writes
``results.json`` (every cell), ``table.md`` and ``success_vs_hand_length.png`` to ``--out``;
``--table-only`` rebuilds the table and the plot from the committed ``results.json``.

``--trained-across-sizes RUN_DIR`` adds the row of a PPO run trained with
``hand_length_range`` / ``hand_breadth_range``: its policy observes the ``hand_size`` block,
so each reference hand is given as a zero-width range (``hand_length_range=[HL, HL]``),
which draws nothing: the block equals the hand and every episode is the fixed-size env's
episode of the same seed, so the rows compare on the same episodes.

Run: ``python -m benchmarks.hand_size_generalisation [--episodes 200] [--out DIR]``;
docs/hand_sizes.md quotes the table.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

os.environ.setdefault("MUJOCO_GL", "egl")

if TYPE_CHECKING:
    from grasp_env.hand.params import HandParams

REPO = Path(__file__).resolve().parents[1]
MANIFEST = REPO / "agents" / "baselines" / "manifest.yml"
OUT = REPO / "benchmarks" / "results" / "hand_size_generalisation"
#: The manifest's agents this table evaluates (learned baselines and reference scripts).
AGENTS = ("ppo", "scripted", "scripted_lift")


def cells(manifest: Path, agents: tuple[str, ...], envs: tuple[str, ...] | None
          ) -> list[dict[str, Any]]:
    """The manifest's runs of ``agents`` (on ``envs``, if given), in manifest order."""
    from eval.suite import load_manifest

    runs = [r for r in load_manifest(manifest) if r.get("agent", "ppo") in agents]
    return [r for r in runs if envs is None or r["env"] in envs]


#: The env kwargs of a per-episode hand size (a run trained with them observes HL, HB).
RANGE_KWARGS = ("hand_length_range", "hand_breadth_range")
#: The row label of a run trained across hand sizes, unless ``--label`` says otherwise.
ACROSS_SIZES_LABEL = "PPO (BC + DAgger start, randomised hands)"


def run_trained_across_sizes(run_dir: Path, label: str) -> dict[str, Any]:
    """A manifest-style run for a ``python -m train`` folder trained with hand-size ranges
    (its ``config.yaml`` names the env and kwargs; ValueError if it has no range)."""
    import yaml

    resolved = yaml.safe_load((run_dir / "config.yaml").read_text())["resolved"]
    kwargs = dict(resolved.get("env_kwargs") or {})
    if not any(kwargs.get(k) is not None for k in RANGE_KWARGS):
        raise ValueError(f"{run_dir} was not trained with {' or '.join(RANGE_KWARGS)} "
                         f"(env kwargs {kwargs})")
    return {"env": resolved["env_id"], "agent": "ppo", "label": label,
            "checkpoint": str(run_dir.resolve()), "hand_size_observed": True,
            "env_kwargs": {k: v for k, v in kwargs.items() if k not in RANGE_KWARGS}}


def hand_env_kwargs(run: dict[str, Any], hand_length: float, hand_breadth: float
                    ) -> list[str]:
    """``--env-kwargs`` for ``run`` on one fixed hand: the ``hand_length`` /
    ``hand_breadth`` arguments, or, for a policy that observes the hand, zero-width ranges
    (the ``hand_size`` block present and equal to the hand), after the run's own kwargs."""
    own = [f"{k}={json.dumps(v)}" for k, v in run.get("env_kwargs", {}).items()]
    if run.get("hand_size_observed"):
        return [*own, f"hand_length_range=[{hand_length},{hand_length}]",
                f"hand_breadth_range=[{hand_breadth},{hand_breadth}]"]
    return [*own, f"hand_length={hand_length}", f"hand_breadth={hand_breadth}"]


def reference_hands(lengths_mm: list[float] | None) -> tuple[HandParams, ...]:
    """The reference hands of these lengths in mm (None: all five; ValueError naming
    the lengths that match none)."""
    from grasp_env.envs.hand_sizes import REFERENCE_HANDS

    if lengths_mm is None:
        return REFERENCE_HANDS
    unknown = [ln for ln in lengths_mm
               if not any(abs(1e3 * h.hand_length - ln) < 0.5 for h in REFERENCE_HANDS)]
    if unknown:
        raise ValueError(f"--hands {unknown}: not a reference hand length (mm: "
                         f"{', '.join(f'{1e3 * h.hand_length:.0f}' for h in REFERENCE_HANDS)})")
    return tuple(h for h in REFERENCE_HANDS
                 if any(abs(1e3 * h.hand_length - ln) < 0.5 for ln in lengths_mm))


def evaluate_cell(run: dict[str, Any], hand_length: float, hand_breadth: float,
                  episodes: int, workdir: Path) -> dict[str, Any]:
    """One agent on one hand size: the success summary and the wall time."""
    from eval.cli import evaluate
    from eval.config import EvalConfig

    agent = run.get("agent", "ppo")
    checkpoint = run.get("checkpoint")
    cfg = EvalConfig(
        env=run["env"], out=str(workdir), agent=agent,
        checkpoint=None if checkpoint is None else str(REPO / checkpoint),
        episodes=episodes, seed=int(run.get("seed", 0)),
        env_kwargs=hand_env_kwargs(run, hand_length, hand_breadth),
        allow_env_mismatch=True)
    start = time.monotonic()
    results = evaluate(cfg)
    return {"env": run["env"], "agent": run.get("label") or agent,
            "hand_length": hand_length, "hand_breadth": hand_breadth,
            "success": results["summary"]["success"],
            "wall_clock_s": round(time.monotonic() - start, 1)}


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown: one row per (env, agent), one column per hand length."""
    lengths = sorted({r["hand_length"] for r in rows})
    by_hand = {ln: next(r["hand_breadth"] for r in rows if r["hand_length"] == ln)
               for ln in lengths}
    head = ["env", "agent", "episodes per cell",
            *(f"HL {1e3 * ln:.0f} x HB {1e3 * by_hand[ln]:.0f} mm" for ln in lengths)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    keys = sorted({(r["env"], r["agent"]) for r in rows})  # env, then PPO before scripts
    for env, agent in keys:
        counts = sorted({r["success"]["n"] for r in rows if (r["env"], r["agent"]) ==
                         (env, agent)})
        cells_ = []
        for ln in lengths:
            hit = [r for r in rows if (r["env"], r["agent"], r["hand_length"]) ==
                   (env, agent, ln)]
            if not hit:
                cells_.append("–")
                continue
            s = hit[0]["success"]
            lo, hi = s["ci95"]
            # a row measured at several counts names each cell's own
            count = f" ({s['n']} ep.)" if len(counts) > 1 else ""
            cells_.append(f"{100 * s['rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]{count}")
        lines.append("| " + " | ".join([env.removeprefix("grasp_env/"), agent,
                                         "/".join(map(str, counts)), *cells_]) + " |")
    lines.append("")
    lines.append("Success with its 95 % Wilson interval.")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Success against hand length, one panel per task family (hold, lift), one line per
    (env, agent), 95 % intervals as bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({(r["env"], r["agent"]) for r in rows})  # env, then PPO before scripts
    families = [("hold", "grasp_env/Grasp"), ("lift", "grasp_env/Lift")]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, (family, prefix) in zip(axes, families, strict=True):
        for env, agent in (k for k in keys if k[0].startswith(prefix)):
            pts = sorted((r for r in rows if (r["env"], r["agent"]) == (env, agent)),
                         key=lambda r: r["hand_length"])
            x = [1e3 * r["hand_length"] for r in pts]
            y = [100 * r["success"]["rate"] for r in pts]
            err = [[100 * (r["success"]["rate"] - r["success"]["ci95"][0]) for r in pts],
                   [100 * (r["success"]["ci95"][1] - r["success"]["rate"]) for r in pts]]
            style = ("-^" if "randomised" in agent else "-o" if agent.startswith("PPO")
                     else "--s")
            ax.errorbar(x, y, yerr=err, fmt=style, capsize=3, markersize=4,
                        label=f"{env.removeprefix('grasp_env/')} {agent}")
        ax.axvline(190, color="0.6", lw=0.8, ls=":")
        ax.set_title(f"{family} tasks")
        ax.set_xlabel("hand length HL, mm (baselines trained at 190)")
        ax.set_ylim(-3, 103)
        if ax.get_legend_handles_labels()[0]:  # a table of one family leaves one empty
            ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("success, % (95 % interval)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cell_key(row: dict[str, Any]) -> tuple[str, str, float]:
    """A cell's identity: env, agent label and hand length."""
    return row["env"], row["agent"], row["hand_length"]


def save_cell(results_file: Path, row: dict[str, Any], manifest: Path
              ) -> list[dict[str, Any]]:
    """Merge ``row`` into ``results_file`` and return every cell.

    The file is read again just before the write, under a lock, and replaced atomically,
    so runs measuring different cells into the same folder at once keep each other's
    cells.
    """
    import fcntl

    results_file.parent.mkdir(parents=True, exist_ok=True)
    label = (str(manifest.relative_to(REPO)) if manifest.is_relative_to(REPO)
             else str(manifest))
    folder = os.open(results_file.parent, os.O_RDONLY)
    try:
        fcntl.flock(folder, fcntl.LOCK_EX)  # one read-merge-write at a time (freed at close)
        rows = (json.loads(results_file.read_text())["cells"] if results_file.is_file()
                else [])
        rows = [r for r in rows if cell_key(r) != cell_key(row)] + [row]
        with tempfile.NamedTemporaryFile("w", dir=results_file.parent, suffix=".tmp",
                                         delete=False) as tmp:
            tmp.write(json.dumps({"manifest": label, "cells": rows}, indent=1) + "\n")
        os.replace(tmp.name, results_file)
    finally:
        os.close(folder)
    return rows


def write_outputs(rows: list[dict[str, Any]], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table(rows))
    plot(rows, out / "success_vs_hand_length.png")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="episodes per cell")
    parser.add_argument("--out", type=Path, default=OUT, help="output folder")
    parser.add_argument("--manifest", type=Path, default=MANIFEST)
    parser.add_argument("--agents", nargs="+", default=list(AGENTS),
                        help=f"manifest agents to evaluate (default: {' '.join(AGENTS)})")
    parser.add_argument("--envs", nargs="+", default=None, help="only these env ids")
    parser.add_argument("--hands", nargs="+", type=float, default=None, metavar="HL_MM",
                        help="only the reference hands of these lengths in mm (e.g. 159 205)"
                             "; runs on different hands may share --out at once")
    parser.add_argument("--table-only", action="store_true",
                        help="rebuild table.md and the plot from --out/results.json")
    parser.add_argument("--trained-across-sizes", type=Path, default=None, metavar="RUN_DIR",
                        help="evaluate this python -m train folder (trained with hand-size "
                             "ranges; its best model) instead of the manifest's runs")
    parser.add_argument("--label", default=ACROSS_SIZES_LABEL,
                        help="row label of --trained-across-sizes")
    args = parser.parse_args(argv)
    results_file = args.out / "results.json"
    if args.table_only:
        write_outputs(json.loads(results_file.read_text())["cells"], args.out)
        return
    rows: list[dict[str, Any]] = []
    if results_file.is_file():  # resume / extend: keep every cell, redo those of other n
        rows = json.loads(results_file.read_text())["cells"]
    done = {cell_key(r) for r in rows if r["success"]["n"] == args.episodes}
    hands = reference_hands(args.hands)
    runs = ([run_trained_across_sizes(args.trained_across_sizes, args.label)]
            if args.trained_across_sizes is not None else
            cells(args.manifest, tuple(args.agents), args.envs and tuple(args.envs)))
    for run in runs:
        label = run.get("label") or run.get("agent", "ppo")
        for hand in hands:
            if (run["env"], label, hand.hand_length) in done:
                continue
            with tempfile.TemporaryDirectory() as tmp:
                row = evaluate_cell(run, hand.hand_length, hand.hand_breadth, args.episodes,
                                    Path(tmp))
            s = row["success"]
            print(f"{run['env']:30s} {label:26s} HL {1e3 * hand.hand_length:5.1f} mm: "
                  f"{100 * s['rate']:5.1f} % [{100 * s['ci95'][0]:.1f}, "
                  f"{100 * s['ci95'][1]:.1f}] ({row['wall_clock_s']} s)", flush=True)
            rows = save_cell(results_file, row, args.manifest)
    write_outputs(rows, args.out)


if __name__ == "__main__":
    main()
