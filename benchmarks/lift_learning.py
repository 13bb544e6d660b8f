"""Learning to lift from the reward: the archive, tables and curves of the PPO-from-scratch runs.

The lift study trains PPO from scratch (no demonstration, no cloned start) on the lift tasks,
one run folder per (arm, seed) written by ``python -m train`` (validation every 100 k steps on
50 fixed episodes of the plain env). Those folders hold models and checkpoints and live
outside git; this command keeps their small files in the repository and rebuilds every table
and curve from there:

* ``archive RUN_DIR... --arm NAME``: copy each run's config, command, versions, state,
  progress and validation logs, curriculum log (no model, statistics, checkpoint or
  start-state bank) into
  ``benchmarks/results/lift_learning/<env>/<arm>/s<seed>/``; archiving a run again after it
  trained on replaces its files. ``--with-checkpoint`` also keeps what a resume on another
  machine needs: the run's latest complete checkpoint (model and VecNormalize statistics),
  its best model and statistics and a curriculum's start-state bank, replacing the
  checkpoint kept before (only the newest stays); it prints their size, which each such
  archive adds to the repository's history.
* ``restore ARCHIVE_FOLDER --to RUN_DIR``: rebuild a run folder from an archive folder kept
  with its checkpoint; ``python -m train --resume RUN_DIR`` continues it from that
  checkpoint's step count, statistics and curriculum frontiers. It never overwrites a run
  folder.
* ``held-out RUN_DIR --arm NAME --episodes 200``: archive the run, then evaluate its best
  (validation-picked) model with ``python -m eval`` on the plain registered id with its
  normal reset and the run's env kwargs (a reset-state curriculum wraps only the training
  envs, so it is not among them); the results land in the run's archive folder,
  ``heldout_<N>/results.json``, where ``report`` reads them.
* ``report [--out FILE]``: from the archive alone, per run: steps and wall-clock to 50 % and
  80 % validation success (or the best point reached), the last validation point, the mean
  validation success over training, held-out success with its 95 % Wilson interval, and
  PPO's trust-region figures (``eval.trust_region``; a run whose median approx_kl exceeds
  0.05 or whose median clip fraction exceeds 0.3 is flagged). Per arm: the seed-level mean
  with its 95 % t-interval and, for the arms of the reward ablation
  (``benchmarks.lift_arms.ABLATION_ARMS``: one PPO config, only the reward differs), the
  Welch difference to its reference ``staged_no_analytic`` (the reward without analytic
  terms) when that is archived; an arm of another config gets none, since its difference
  would mix the config with the reward. ``--reference ARM`` takes the differences to
  another arm: those of its ablation when it is one of the ablation's arms, else every arm;
  ``--compare ARM...`` names the arms.
* ``plot --out PNG``: validation success against env steps and against wall-clock hours,
  every arm and seed.

    python -m benchmarks.lift_learning archive runs/lift_scratch/nocurriculum_s0 \\
        --arm no_curriculum
    python -m benchmarks.lift_learning archive runs/lift_scratch/nocurriculum_s0 \\
        --arm no_curriculum --with-checkpoint
    python -m benchmarks.lift_learning restore \\
        benchmarks/results/lift_learning/LiftCylinder-v0/no_curriculum/s0 \\
        --to runs/lift_scratch/nocurriculum_s0
    python -m benchmarks.lift_learning held-out runs/lift_scratch/nocurriculum_s0 \\
        --arm no_curriculum --episodes 200
    python -m benchmarks.lift_learning report --out benchmarks/results/lift_learning/report.md
    python -m benchmarks.lift_learning plot --out docs/img/lift_learning.png

How the study runs and what it found: docs/lift_learning.md.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import grasp_env

ROOT = Path(__file__).resolve().parents[1]

from benchmarks.learning_curves import (  # noqa: E402
    ValidationTimeline,
    mean_validation,
    steps_to,
    validation_timeline,
)
from benchmarks.lift_arms import ABLATION_ARMS, REFERENCE_ARM  # noqa: E402
from benchmarks.run_archive import (  # noqa: E402
    ARCHIVED,
    CARRIED_EXTRAS,
    CHECKPOINT_DIR,
    carried_checkpoint,
    copy_checkpoint,
    copy_run_files,
    restore_run,
)
from benchmarks.seed_stats import seed_summary, welch_difference  # noqa: E402
from eval.training_env import trained_env  # noqa: E402
from eval.trust_region import TrustRegion, trust_region  # noqa: E402
from run_tools.errors import CheckpointError, UsageError, run_cli  # noqa: E402
from run_tools.run_lock import RunFolderLock  # noqa: E402

#: The committed archive of the study's runs.
ARCHIVE = Path("benchmarks/results/lift_learning")
#: What the archive keeps of a run: the reward ablation's files, the validation episodes'
#: own log (SB3's evaluations.npz: every validation episode's return and outcome) and a
#: reset-state curriculum's frontier log (``start_states.jsonl``; its bank, a pickle, stays).
LIFT_ARCHIVED = (*ARCHIVED, "logs/session_*/evaluations.npz", "start_states.jsonl")
# ABLATION_ARMS and REFERENCE_ARM (benchmarks.lift_arms): the reward ablation's archive arms
# and the one the report compares them with, the reward without analytic terms (reach,
# contact, lift, hold and drop only) on the same config. By default the report takes Welch
# differences between these only.
#: Validation success levels whose first crossing the report gives.
LEVELS = (0.5, 0.8)
#: PPO's trust region as the study bounds it (median over a run's updates).
KL_BOUND, CLIP_BOUND = 0.05, 0.3
ARM_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def run_identity(run_dir: Path) -> tuple[str, int]:
    """(env id, seed) of a ``python -m train`` run folder, from its config.yaml and seed.txt."""
    trained = trained_env(run_dir)
    seed_file = Path(run_dir) / "seed.txt"
    if trained is None or not seed_file.is_file():
        raise UsageError(f"{run_dir} is not a python -m train run folder "
                         "(no config.yaml or seed.txt)")
    return trained["env"], int(seed_file.read_text().strip())


def archive_folder(root: Path, env_id: str, arm: str, seed: int) -> Path:
    """Where the archive keeps one run: ``<root>/<env name>/<arm>/s<seed>``."""
    return Path(root) / env_id.split("/")[-1] / arm / f"s{seed}"


def check_arm(arm: str) -> str:
    """An arm name usable as a folder name (a UsageError names a bad one)."""
    if not ARM_NAME.fullmatch(arm):
        raise UsageError(f"--arm {arm!r}: use letters, digits, '_', '-' or '.'")
    return arm


def archive_run(run_dir: Path, arm: str, root: Path = ARCHIVE,
                with_checkpoint: bool = False) -> Path:
    """Copy ``run_dir``'s small files into its archive folder (replacing older copies); with
    ``with_checkpoint`` also its latest checkpoint, best model and start-state bank
    (``benchmarks.run_archive.copy_checkpoint``), while holding the run folder's lock, so a
    training cannot write the folder meanwhile (one that is training is refused)."""
    env_id, seed = run_identity(run_dir)
    dest = archive_folder(root, env_id, check_arm(arm), seed)
    if not with_checkpoint:
        if not copy_run_files(run_dir, dest, LIFT_ARCHIVED):
            raise UsageError(f"{run_dir}: nothing to archive")
        return dest
    with RunFolderLock(Path(run_dir), "archive --with-checkpoint"):
        copy_checkpoint(Path(run_dir), dest)  # the checkpoint first, then the state naming it
        copy_run_files(run_dir, dest, LIFT_ARCHIVED)
    return dest


def carried_files(dest: Path) -> list[Path]:
    """The model files an archive folder carries (``archive --with-checkpoint``)."""
    names = [*(carried_checkpoint(dest) or []),
             *(n for n in CARRIED_EXTRAS if (dest / n).is_file())]
    return [dest / n for n in names]


@dataclass(frozen=True)
class HeldOut:
    """A run's held-out evaluation as ``report`` reads it back."""

    episodes: int
    rate: float
    ci95: tuple[float, float]
    model_timesteps: int | None  # the evaluated model's step count
    final_model: bool = False  # it evaluated the run's final model (``--model final``)


@dataclass(frozen=True)
class RunSummary:
    """What the report says about one archived run."""

    env: str
    arm: str
    seed: int
    timeline: ValidationTimeline
    budget: int | None  # the steps the figures are read up to (None: the whole run)
    env_kwargs: dict[str, Any]  # the gym.make arguments it trained with (its physics)
    held_out: HeldOut | None
    best_timesteps: int | None  # step count of the run's best (validation-picked) model
    trust: TrustRegion | None
    final_timesteps: int | None = None  # step count of the run's final model (state.json)

    @property
    def task(self) -> str:
        """The env the run trained on, by the registered id it amounts to: a run on a v0 id
        with a -v1 id's physics is a run on that -v1 (the report's sections and filters)."""
        return registered_equivalent(self.env, self.env_kwargs) or self.env

    def level(self, level: float) -> tuple[int, float] | None:
        """(steps, wall-clock s) of the first validation point at or above ``level``."""
        t = self.timeline
        at = steps_to(t.steps, t.rates, level)
        return None if at is None else (at, float(t.wall_s[np.flatnonzero(t.steps == at)[0]]))

    def mean_validation(self) -> float | None:
        """Validation success averaged over training up to the budget (or the last point);
        None for a run without a point, or one that stops before the budget."""
        t = self.timeline
        if not t.steps.size:
            return None
        budget = self.budget if self.budget is not None else int(t.steps[-1])
        if t.steps[-1] < budget:
            return None
        return mean_validation(t.steps, t.rates, budget)

    def trust_outside(self) -> bool:
        """True when the median approx_kl or clip fraction is beyond the study's bounds."""
        return self.trust is not None and (self.trust.kl_median > KL_BOUND
                                           or self.trust.clip_median > CLIP_BOUND)


def read_held_out(folder: Path) -> HeldOut | None:
    """The largest held-out evaluation in ``folder`` (``heldout_<N>/results.json``)."""
    found = []
    for path in folder.glob("heldout_*/results.json"):
        results = json.loads(path.read_text())
        summary = results["summary"]
        training = results.get("training") or {}
        success = summary["success"]
        found.append(HeldOut(int(summary["episodes"]), float(success["rate"]),
                             (float(success["ci95"][0]), float(success["ci95"][1])),
                             training.get("model_timesteps"),
                             Path(str(training.get("model_file", ""))).name == "final_model.zip"))
    return max(found, key=lambda h: h.episodes) if found else None


def summarise_run(folder: Path, budget: int | None = None) -> RunSummary:
    """The report's view of one archive folder ``<env>/<arm>/s<seed>`` (env and seed from
    its config.yaml and seed.txt, the arm from the folder above)."""
    timeline = validation_timeline(folder)
    if budget is not None:
        keep = timeline.steps <= budget
        timeline = ValidationTimeline(timeline.steps[keep], timeline.rates[keep],
                                      timeline.wall_s[keep])
    state_path = folder / "state.json"
    state = json.loads(state_path.read_text()) if state_path.is_file() else {}
    try:
        trust = trust_region(folder, KL_BOUND, CLIP_BOUND)
    except UsageError:  # no PPO update logged yet
        trust = None
    env_id, seed = run_identity(folder)
    trained = trained_env(folder) or {}
    return RunSummary(env_id.split("/")[-1], folder.parent.name, seed, timeline, budget,
                      dict(trained.get("env_kwargs") or {}), read_held_out(folder),
                      state.get("best_timesteps"), trust, state.get("num_timesteps"))


def archived_runs(root: Path, envs: list[str] | None = None,
                  budget: int | None = None) -> list[RunSummary]:
    """Every run of the archive (``<root>/<env>/<arm>/s<seed>`` with a config.yaml), sorted
    by the env it amounts to (:attr:`RunSummary.task`), arm and seed; ``envs`` (env names or
    ids) keeps only the runs on those."""
    names = None if envs is None else {e.split("/")[-1] for e in envs}
    runs = [summarise_run(config.parent, budget)
            for config in Path(root).glob("*/*/s*/config.yaml")
            if re.fullmatch(r"s\d+", config.parent.name)]
    if names is not None:
        runs = [r for r in runs if r.task in names]
    return sorted(runs, key=lambda r: (r.task, r.arm, r.seed))


def fmt_steps(n: float) -> str:
    """Env steps for a table: 1.25 M, 400 k."""
    return f"{n / 1e6:.2f} M" if n >= 1e6 else f"{n / 1e3:.0f} k"


def fmt_hours(seconds: float) -> str:
    """Wall-clock for a table: 0.25 h, 3.4 h."""
    hours = seconds / 3600
    return f"{hours:.1f} h" if hours >= 1 else f"{hours:.2f} h"


def fmt_level(run: RunSummary, level: float) -> str:
    """Steps and wall-clock to ``level``, or the best point when it was not reached."""
    hit = run.level(level)
    if hit is not None:
        return f"{fmt_steps(hit[0])} ({fmt_hours(hit[1])})"
    t = run.timeline
    if not t.steps.size:
        return "no validation yet"
    best = int(np.argmax(t.rates))
    return f"not reached, best {100 * t.rates[best]:.0f} % at {fmt_steps(t.steps[best])}"


def fmt_held_out(run: RunSummary) -> str:
    h = run.held_out
    if h is None:
        return "-"
    text = (f"{100 * h.rate:.1f} % [{100 * h.ci95[0]:.1f}, {100 * h.ci95[1]:.1f}] "
            f"({h.episodes} ep.)")
    if h.final_model:  # the final model on purpose (the hold baselines ship it)
        text += ", final model"
        if run.final_timesteps is not None and h.model_timesteps not in (None,
                                                                          run.final_timesteps):
            text += (f" of {fmt_steps(h.model_timesteps)}: the run is now at "
                     f"{fmt_steps(run.final_timesteps)}, evaluate again")
    elif run.best_timesteps is not None and h.model_timesteps not in (None, run.best_timesteps):
        text += (f", model of {fmt_steps(h.model_timesteps)}: the best is now "
                 f"{fmt_steps(run.best_timesteps)}, evaluate again")
    return text


def fmt_trust(run: RunSummary) -> str:
    t = run.trust
    if t is None:
        return "-"
    flag = " **outside**" if run.trust_outside() else ""
    return f"{t.kl_median:.3f} / {t.clip_median:.2f}{flag}"


def run_row(run: RunSummary) -> str:
    t = run.timeline
    last = (f"{100 * t.rates[-1]:.0f} % at {fmt_steps(t.steps[-1])} ({fmt_hours(t.wall_s[-1])})"
            if t.steps.size else "-")
    mean = run.mean_validation()
    cells = [run.arm, f"s{run.seed}", *(fmt_level(run, lv) for lv in LEVELS), last,
             "-" if mean is None else f"{100 * mean:.1f} %", fmt_held_out(run), fmt_trust(run)]
    return "| " + " | ".join(cells) + " |"


def fmt_seed_mean(values: list[float]) -> str:
    """Seed-level mean (in %) with its 95 % t-interval (the mean alone for one seed)."""
    if not values:
        return "-"
    if len(values) == 1:
        return f"{100 * values[0]:.1f} % (1 seed)"
    m, lo, hi = seed_summary([100 * v for v in values])
    return f"{m:.1f} % [{lo:.1f}, {hi:.1f}] ({len(values)} seeds)"


def fmt_welch(values: list[float], reference: list[float] | None) -> str:
    if reference is None or len(values) < 2 or len(reference) < 2:
        return "-"
    d, lo, hi = welch_difference([100 * v for v in values], [100 * v for v in reference])
    return f"{d:+.1f} [{lo:+.1f}, {hi:+.1f}]"


def fmt_reached(runs: list[RunSummary], level: float) -> str:
    hits = [h[0] for h in (r.level(level) for r in runs) if h is not None]
    if not hits:
        return f"0/{len(runs)}"
    return f"{len(hits)}/{len(runs)}, median {fmt_steps(float(np.median(hits)))}"


def registered_equivalent(env: str, env_kwargs: dict[str, Any]) -> str | None:
    """The registered id that is ``env`` (a name such as ``LiftCylinder-v0``) made with
    ``env_kwargs``, when they are exactly a -v1 id's physics (``grasp_env.V1_TASKS``): runs
    started before that id existed name it this way."""
    physics = grasp_env.V1_TASKS.get(f"grasp_env/{env}")
    if physics is None or dict(env_kwargs) != dict(physics):
        return None
    return env.replace("-v0", "-v1")


def fmt_env_kwargs(runs: list[RunSummary]) -> str:
    """The env kwargs of an arm's runs (each distinct set once; "-" for the defaults), with the
    registered id they amount to."""
    sets = set()
    for r in runs:
        text = ", ".join(f"{k}={v}" for k, v in r.env_kwargs.items()) or "-"
        same = registered_equivalent(r.env, r.env_kwargs)
        sets.add(text + (f" (= {same})" if same else ""))
    return "; ".join(sorted(sets))


def arm_values(runs: list[RunSummary]) -> dict[str, list[float]]:
    """Per-seed held-out success and mean validation success of one arm's runs."""
    means = [r.mean_validation() for r in runs]
    return {"held_out": [r.held_out.rate for r in runs if r.held_out is not None],
            "mean_validation": [m for m in means if m is not None]}


def compared_arms(reference: str = REFERENCE_ARM,
                  compared: list[str] | tuple[str, ...] | None = None
                  ) -> tuple[tuple[str, ...] | None, str]:
    """(the arms whose Welch differences to ``reference`` the report takes, None for every
    arm; why the others get none). ``compared`` names them; without it, a reference of the
    reward ablation compares with the ablation's arms only (:data:`ABLATION_ARMS`), any other
    reference with every arm."""
    if compared is not None:
        return tuple(compared), "not in --compare"
    if reference in ABLATION_ARMS:
        return ABLATION_ARMS, ("trained on another config, so a difference would mix "
                               "config and reward")
    return None, ""


def welch_caption(reference: str, arms: list[str], compared: tuple[str, ...] | None,
                  why: str, archived: bool) -> str:
    """The per-arm table's caption: what the Welch columns compare, and why an arm's are
    "-"."""
    text = "Per arm: seed-level mean, 95 % t-interval; "
    diff = f"the difference to `{reference}` with its 95 % Welch interval (points)"
    others = [a for a in arms if a != reference and compared is not None and a not in compared]
    if others:
        peers = ", ".join(f"`{a}`" for a in compared if a != reference) or "no arm"
        text += (f"for the arms of the reward ablation (one PPO config, only the reward "
                 f"differs: {peers})" if compared == ABLATION_ARMS else f"for {peers}")
        text += f", {diff}; `-` for {', '.join(f'`{a}`' for a in others)}: {why}"
    else:
        text += diff
    return text + "." + ("" if archived else f" `{reference}` is not archived.")


def report_markdown(runs: list[RunSummary], reference: str = REFERENCE_ARM,
                    compared: list[str] | tuple[str, ...] | None = None) -> str:
    """The report's tables, one section per env a run amounts to (:attr:`RunSummary.task`);
    Welch differences to ``reference`` for the arms :func:`compared_arms` gives."""
    peers, why = compared_arms(reference, compared)
    lines = []
    for env in sorted({r.task for r in runs}):
        env_runs = [r for r in runs if r.task == env]
        budget = env_runs[0].budget
        reach = "up to " + fmt_steps(budget) if budget is not None else "whole runs"
        lines += [f"## {env}: {len(env_runs)} run(s), {reach}", "",
                  "| arm | seed | 50 % validation at (steps, wall-clock) | 80 % at | last "
                  "validation | mean validation over training | held-out success, 95 % "
                  "Wilson | approx_kl / clip fraction (median) |",
                  "|---|---|---|---|---|---|---|---|"]
        lines += [run_row(r) for r in env_runs]
        arms = sorted({r.arm for r in env_runs})
        values = {a: arm_values([r for r in env_runs if r.arm == a]) for a in arms}
        ref = values.get(reference)
        lines += ["", welch_caption(reference, arms, peers, why, bool(ref)), "",
                  "| arm | runs | env kwargs | reached 50 % | reached 80 % | held-out "
                  f"success | minus {reference} | mean validation over training | minus "
                  f"{reference} | trust region kept |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for arm in arms:
            arm_runs = [r for r in env_runs if r.arm == arm]
            v = values[arm]
            no_diff = arm == reference or (peers is not None and arm not in peers)
            kept = [r for r in arm_runs if r.trust is not None and not r.trust_outside()]
            with_trust = [r for r in arm_runs if r.trust is not None]
            lines.append(
                f"| {arm} | {len(arm_runs)} | {fmt_env_kwargs(arm_runs)} | "
                f"{fmt_reached(arm_runs, LEVELS[0])} | "
                f"{fmt_reached(arm_runs, LEVELS[1])} | {fmt_seed_mean(v['held_out'])} | "
                + ("-" if no_diff else fmt_welch(v["held_out"], ref and ref["held_out"]))
                + f" | {fmt_seed_mean(v['mean_validation'])} | "
                + ("-" if no_diff else fmt_welch(v["mean_validation"],
                                                ref and ref["mean_validation"]))
                + f" | {len(kept)}/{len(with_trust)} |")
        lines.append("")
    if runs and runs[0].budget is None:
        lines += ["Each run is read over its own steps: runs of different lengths compare "
                  "fairly only with --budget (the same steps for every run).", ""]
    lines.append(f"Trust region: median approx_kl <= {KL_BOUND:g} and median clip fraction "
                 f"<= {CLIP_BOUND:g} over a run's PPO updates (python -m eval.trust_region).")
    return "\n".join(lines) + "\n"


def fmt_mb(n_bytes: int) -> str:
    return f"{n_bytes / 1e6:.2f} MB"


def cmd_archive(args: argparse.Namespace) -> int:
    for run in args.runs:
        dest = archive_run(Path(run), args.arm, Path(args.root), args.with_checkpoint)
        t = validation_timeline(dest)
        got = f"{t.steps.size} validation point(s)" + (
            f", last at {fmt_steps(t.steps[-1])}" if t.steps.size else "")
        print(f"archived {run} -> {dest} ({got})")
        if args.with_checkpoint:
            state = json.loads((dest / "state.json").read_text())
            files = carried_files(dest)
            for f in files:
                print(f"  kept {f.relative_to(dest)} ({fmt_mb(f.stat().st_size)})")
            print(f"  checkpoint of {state['num_timesteps']} timesteps: "
                  f"{fmt_mb(sum(f.stat().st_size for f in files))} in all (each archive "
                  "with a new checkpoint adds its model files to the repository's history)")
            continue
        try:
            carried_checkpoint(dest)
        except CheckpointError:
            print(f"  note: {dest / CHECKPOINT_DIR} keeps an older checkpoint than the run's; "
                  "archive it with --with-checkpoint to carry the newest")
    return 0


def cmd_restore(args: argparse.Namespace) -> int:
    state = restore_run(Path(args.archive), Path(args.to))
    best = state.get("best_timesteps")
    print(f"restored {args.archive} -> {args.to} (checkpoint of {state['num_timesteps']} "
          f"timesteps, {len(state.get('sessions', []))} training session(s)"
          + (f", best model of {best} timesteps" if best is not None else "") + ")")
    print(f"continue it with: python -m train --resume {args.to}")
    return 0


def held_out_command(run_dir: Path, out: Path, episodes: int, seed: int) -> list[str]:
    """``python -m eval`` on the run's registered id and env kwargs, its best model."""
    trained = trained_env(run_dir)
    if trained is None:
        raise UsageError(f"{run_dir} is not a python -m train run folder (no config.yaml)")
    cmd = [sys.executable, "-m", "eval", "--env", trained["env"], "--checkpoint", str(run_dir),
           "--model", "best", "--episodes", str(episodes), "--seed", str(seed),
           "--out", str(out)]
    for key, value in trained["env_kwargs"].items():
        cmd += ["--env-kwargs", f"{key}={json.dumps(value)}"]
    return cmd


def cmd_held_out(args: argparse.Namespace) -> int:
    run_dir = Path(args.run)
    if not (run_dir / "best_model.zip").is_file():
        raise UsageError(f"{run_dir} has no best_model.zip (no validation yet?)")
    dest = archive_run(run_dir, args.arm, Path(args.root))
    out = dest / f"heldout_{args.episodes}"
    cmd = held_out_command(run_dir, out, args.episodes, args.seed)
    print("$ " + " ".join(cmd), flush=True)
    subprocess.check_call(cmd, cwd=ROOT)
    h = read_held_out(dest)
    if h is not None:
        print(f"held-out {100 * h.rate:.1f} % [{100 * h.ci95[0]:.1f}, {100 * h.ci95[1]:.1f}] "
              f"on {h.episodes} episodes -> {out / 'results.json'}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    runs = archived_runs(Path(args.root), args.env, args.budget)
    if not runs:
        raise UsageError(f"no archived run under {args.root}")
    text = report_markdown(runs, args.reference, args.compare)
    print(text, end="")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return 0


def plot_curves(runs: list[RunSummary], out: Path) -> Path:
    """Validation success against env steps (left) and wall-clock hours (right): one row
    per env, one colour per arm, one line style per seed."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt

    envs = sorted({r.task for r in runs})
    arms = sorted({r.arm for r in runs})
    colours = {a: plt.get_cmap("tab10")(i % 10) for i, a in enumerate(arms)}
    styles = ("-", "--", ":", "-.")
    fig, axes = plt.subplots(len(envs), 2, figsize=(11, 4 * len(envs)), squeeze=False)
    for row, env in zip(axes, envs, strict=True):
        for run in (r for r in runs if r.task == env):
            t = run.timeline
            if not t.steps.size:
                continue
            style = dict(color=colours[run.arm], ls=styles[run.seed % len(styles)],
                         marker="o", ms=2.5, label=f"{run.arm} s{run.seed}")
            row[0].plot(t.steps / 1e6, 100 * t.rates, **style)
            row[1].plot(t.wall_s / 3600, 100 * t.rates, **style)
        row[0].set(xlabel="env steps (millions)", ylabel="validation success (%)",
                   ylim=(-2, 102), title=f"{env}: validation success")
        row[1].set(xlabel="wall-clock (hours)", ylim=(-2, 102), title=f"{env}: by wall-clock")
        for ax in row:
            ax.grid(alpha=0.3)
        row[1].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def cmd_plot(args: argparse.Namespace) -> int:
    runs = archived_runs(Path(args.root), args.env, args.budget)
    if not any(r.timeline.steps.size for r in runs):
        raise UsageError(f"no archived run under {args.root} has a validation point")
    print(plot_curves(runs, Path(args.out)))
    return 0


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.lift_learning",
                                 description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    archive = sub.add_parser("archive", help="copy run folders' small files into the archive")
    archive.add_argument("runs", nargs="+", metavar="RUN_DIR")
    archive.add_argument("--with-checkpoint", action="store_true",
                         help="also keep the latest checkpoint, the best model and a "
                              "curriculum's bank (what restore needs; replaces the "
                              "checkpoint kept before)")
    restore = sub.add_parser("restore", help="rebuild a run folder from an archive folder "
                                             "kept --with-checkpoint, to --resume it")
    restore.add_argument("archive", metavar="ARCHIVE_FOLDER",
                         help="<root>/<env>/<arm>/s<seed> of the archive")
    restore.add_argument("--to", required=True, metavar="RUN_DIR",
                         help="the run folder to write (must not exist or be empty)")
    held = sub.add_parser("held-out", help="archive a run and evaluate its best model")
    held.add_argument("run", metavar="RUN_DIR")
    held.add_argument("--episodes", type=int, default=200)
    held.add_argument("--seed", type=int, default=0, help="python -m eval --seed")
    for p in (archive, held):
        p.add_argument("--arm", required=True, help="the run's arm (archive folder name)")
    report = sub.add_parser("report", help="markdown tables from the archive")
    report.add_argument("--out", default=None, help="also write the tables to this file")
    report.add_argument("--reference", default=REFERENCE_ARM,
                        help="arm the Welch differences are taken to (default: the reward "
                             "ablation's reference, %(default)s)")
    report.add_argument("--compare", nargs="+", default=None, metavar="ARM",
                        help="the arms compared with --reference (default: the reward "
                             "ablation's arms when the reference is one of them, else every "
                             "arm)")
    plot = sub.add_parser("plot", help="validation curves of every archived run, one PNG")
    plot.add_argument("--out", required=True)
    for p in (report, plot):
        p.add_argument("--env", nargs="+", default=None, help="only these env ids or names")
        p.add_argument("--budget", type=int, default=None,
                       help="read every run up to this many env steps (default: all)")
    for p in (archive, held, report, plot):
        p.add_argument("--root", default=str(ARCHIVE), help="the archive folder")
    return ap


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    commands: dict[str, Any] = {"archive": cmd_archive, "restore": cmd_restore,
                                "held-out": cmd_held_out, "report": cmd_report,
                                "plot": cmd_plot}
    return commands[args.cmd](args)


if __name__ == "__main__":
    sys.exit(run_cli(main))
