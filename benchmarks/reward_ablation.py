"""Does the analytic reward help? PPO reward ablations with several seeds.

Every arm trains the same PPO configuration (``agents/hyperparams/ppo.yml`` for the env id) to
the same step budget; only the reward weights differ (env kwargs ``<term>_weight``):

* ``default``: the shipped weights;
* ``sparse``: every term 0 except ``success`` (1 on the last step of a successful episode);
* ``hold_only``: approach, contact, hold and drop; no analytic term (closure, force_closure,
  equilibrium, effort at 0);
* ``no_<term>``: the default minus one analytic term, for each of closure, force_closure,
  equilibrium and effort;
* ``hold_effort``: hold_only plus the effort term (excess tension over the statics' need),
  the redesign candidate: in the first 17 GraspPyramid-v0 runs removing closure,
  force_closure or equilibrium each sped learning up and removing effort slowed it.
* ``hold_margin``: hold_only plus the ``margin`` term (the applied forces' spare friction
  along the weight, ``info["load_margin"]``, saturating at one weight; weight
  :data:`MARGIN_ARM_WEIGHT`), the second redesign candidate: of the analytic qualities in
  ``info`` it is the best pre-release predictor of a pyramid hold (docs/metric_validity.md),
  where epsilon, which ``closure`` rewards, barely predicts.
* ``margin_for_closure``: the default with ``closure`` (epsilon) replaced by ``margin`` at
  the same weight: the analytic reward redesigned around the quality that predicts.

``run`` trains the (arm, seed) runs in seed-major order (every arm's seed 0 first), one at a
time, each through ``python -m train`` into ``<root>/<env>/<arm>/s<seed>`` with its own log;
a run folder that exists is resumed (``--resume``), a finished one skipped, so the command can
be stopped and started again at any point (training is checkpointed every
``--checkpoint-freq`` steps; Ctrl-C checkpoints too). ``report`` reads the runs' validation
curves (``eval/success_rate`` every ``--eval-freq`` steps, 20 fixed validation episodes),
evaluates each finished run's final model once on ``--episodes`` held-out episodes
(``python -m eval``, cached in the run folder) and prints, per arm: runs done, steps to reach
50 % and 80 % validation success (median over seeds, and how many seeds got there), final
held-out success (mean over seeds, each seed's Wilson interval), applied tendon tension and
its ratio to the statics' need, the crush rate once ``python -m eval`` reports one (not yet:
"n/a") and the PPO trust-region statistics (``eval.trust_region``); plus a plot of
the validation curves with the seeds' band.

    python -m benchmarks.reward_ablation run --env grasp_env/GraspPyramid-v0 --seeds 0 1 2
    python -m benchmarks.reward_ablation report --env grasp_env/GraspPyramid-v0 \\
        --plot docs/img/ablation_GraspPyramid-v0.png
    python -m benchmarks.reward_ablation archive --env grasp_env/GraspPyramid-v0
    python -m benchmarks.reward_ablation report --env grasp_env/GraspPyramid-v0 \\
        --root benchmarks/results/reward_ablation   # the committed runs, no model needed
    python -m benchmarks.reward_ablation compare default=87,91,84 hold_only=91,87,90
        # seed-level mean, 95 % t-interval, Welch difference to --reference (default)

``archive`` copies each finished run's small files (state, config, command, versions,
progress logs, cached held-out results) into ``benchmarks/results/reward_ablation``, which is
committed: the run root itself (models, checkpoints) lives outside git and is lost with the
machine.

Results and conclusions: docs/reward_ablation.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from benchmarks.learning_curves import mean_validation, steps_to, validation_curve  # noqa: E402
from benchmarks.run_archive import ARCHIVED, copy_run_files  # noqa: E402
from benchmarks.seed_stats import seed_summary, welch_difference  # noqa: E402
from eval.trust_region import trust_region  # noqa: E402
from grasp_env.tasks.hold import DEFAULT_WEIGHTS, REWARD_TERMS  # noqa: E402

#: The reward terms computed from the grasp analytics (epsilon, force closure, wrench
#: residual, tendon statics); the others are task bookkeeping.
ANALYTIC_TERMS = ("closure", "force_closure", "equilibrium", "effort")
HOLD_TERMS = ("approach", "contact", "hold", "drop")
#: Weight of the sparse arm's success term (the other terms are 0; rewards are normalised by
#: VecNormalize, so the scale only sets the return's size).
SPARSE_SUCCESS_WEIGHT = 10.0
#: Weight of ``margin`` in the hold_margin arm: that of ``closure``, the term it stands in for.
MARGIN_ARM_WEIGHT = DEFAULT_WEIGHTS["closure"]


def _arms() -> dict[str, dict[str, float]]:
    arms: dict[str, dict[str, float]] = {"default": {}}
    arms["sparse"] = {t: 0.0 for t in REWARD_TERMS if t != "success"}
    arms["sparse"]["success"] = SPARSE_SUCCESS_WEIGHT
    arms["hold_only"] = {t: 0.0 for t in REWARD_TERMS if t not in HOLD_TERMS}
    for t in ANALYTIC_TERMS:
        arms[f"no_{t}"] = {t: 0.0}
    # the redesign candidate, chosen from the first 17 GraspPyramid-v0 runs before it ran:
    # each of closure / force_closure / equilibrium slowed learning there, effort helped
    arms["hold_effort"] = {t: 0.0 for t in REWARD_TERMS if t not in (*HOLD_TERMS, "effort")}
    # the second, chosen from the metric study (docs/metric_validity.md) after the 24 v0 runs above
    arms["hold_margin"] = {**arms["hold_only"], "margin": MARGIN_ARM_WEIGHT}
    arms["margin_for_closure"] = {"closure": 0.0, "margin": MARGIN_ARM_WEIGHT}
    return arms


#: Arm name -> weight overrides over :data:`DEFAULT_WEIGHTS`.
ARMS: dict[str, dict[str, float]] = _arms()


@dataclass(frozen=True)
class RunSpec:
    env: str
    arm: str
    seed: int

    def folder(self, root: Path) -> Path:
        return root / self.env.split("/")[-1] / self.arm / f"s{self.seed}"


def weights_of(arm: str) -> dict[str, float]:
    """The full weight mapping of ``arm`` (a KeyError names an unknown arm)."""
    if arm not in ARMS:
        raise KeyError(f"unknown arm {arm!r}; arms: {sorted(ARMS)}")
    return {**DEFAULT_WEIGHTS, **ARMS[arm]}


def train_command(spec: RunSpec, root: Path, timesteps: int, eval_freq: int,
                  checkpoint_freq: int, n_envs: int | None,
                  hp: list[str] | None = None) -> list[str]:
    """The ``python -m train`` command of one run: new, or resumed if its folder exists."""
    folder = spec.folder(root)
    if (folder / "state.json").exists():
        return [sys.executable, "-m", "train", "--resume", str(folder), "--timesteps",
                str(timesteps), "--no-progress-bar"]
    cmd = [sys.executable, "-m", "train", "--env", spec.env, "--seed", str(spec.seed),
           "--run-dir", str(folder), "--timesteps", str(timesteps), "--eval-freq",
           str(eval_freq), "--eval-episodes", "20", "--checkpoint-freq",
           str(checkpoint_freq), "--no-progress-bar"]
    if n_envs is not None:
        cmd += ["--n-envs", str(n_envs)]
    for item in hp or []:
        cmd += ["--hp", item]
    for term, w in ARMS[spec.arm].items():
        cmd += ["--env-kwargs", f"{term}_weight={w!r}"]
    return cmd


def finished(folder: Path, timesteps: int) -> bool:
    state = folder / "state.json"
    if not state.exists():
        return False
    s = json.loads(state.read_text())
    return bool(s.get("finished")) and int(s.get("num_timesteps", 0)) >= timesteps


def cmd_run(args: argparse.Namespace) -> int:
    root = Path(args.root)
    specs = [RunSpec(args.env, arm, seed) for seed in args.seeds for arm in args.arms]
    for spec in specs:
        folder = spec.folder(root)
        if finished(folder, args.timesteps):
            print(f"done     {spec.arm} s{spec.seed}", flush=True)
            continue
        folder.parent.mkdir(parents=True, exist_ok=True)
        cmd = train_command(spec, root, args.timesteps, args.eval_freq, args.checkpoint_freq,
                            args.n_envs, args.hp)
        log = folder.parent / f"s{spec.seed}.log"
        print(f"training {spec.arm} s{spec.seed} -> {folder} (log {log})", flush=True)
        with open(log, "a") as fh:
            fh.write("$ " + " ".join(cmd) + "\n")
            fh.flush()
            rc = subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)
        if rc != 0:
            print(f"FAILED   {spec.arm} s{spec.seed}: exit {rc}, see {log}", flush=True)
            return rc
    return 0


def held_out(spec: RunSpec, root: Path, episodes: int) -> dict:
    """The final model's held-out results (``python -m eval`` on the env the run trained on,
    reward weights included; cached in the run folder)."""
    folder = spec.folder(root)
    out = folder / f"heldout_{episodes}"
    path = out / "results.json"
    if not path.exists():
        cmd = [sys.executable, "-m", "eval", "--env", spec.env, "--checkpoint", str(folder),
               "--model", "final", "--episodes", str(episodes), "--out", str(out),
               "--no-plots"]
        for term, w in ARMS[spec.arm].items():
            cmd += ["--env-kwargs", f"{term}_weight={w!r}"]
        subprocess.check_call(cmd, cwd=ROOT, stdout=subprocess.DEVNULL)
    return json.loads(path.read_text())["summary"]


def _median_or_dash(values: list[int | None], total: int) -> str:
    got = sorted(v for v in values if v is not None)
    if not got:
        return f"- (0/{total})"
    return f"{int(np.median(got)) / 1000:.0f}k ({len(got)}/{total})"


def cmd_report(args: argparse.Namespace) -> int:
    root = Path(args.root)
    rows, curves = [], {}
    for arm in args.arms:
        done, s50, s80, final, tension, ratio, crush, kl = 0, [], [], [], [], [], [], []
        area: list[float] = []
        for seed in args.seeds:
            spec = RunSpec(args.env, arm, seed)
            folder = spec.folder(root)
            if not (folder / "state.json").exists():
                continue
            steps, rates = validation_curve(folder)
            if not steps.size:  # started but stopped before its first validation point
                continue
            curves.setdefault(arm, []).append((steps, rates))
            s50.append(steps_to(steps, rates, 0.5))
            s80.append(steps_to(steps, rates, 0.8))
            t = trust_region(folder)
            kl.append((t.kl_median, t.clip_median))
            if not finished(folder, args.timesteps):
                continue
            done += 1
            area.append(mean_validation(steps, rates, args.timesteps))
            summ = held_out(spec, root, args.episodes)
            final.append(summ["success"])
            m = summ["metrics"]
            tension.append(m.get("tendon_tension", {}).get("mean", math.nan))
            ratio.append(m.get("tension_over_min", {}).get("mean", math.nan))
            crushed = summ.get("crushed")
            crush.append(math.nan if crushed is None else crushed / summ["episodes"])
        n = len(curves.get(arm, []))
        rates = [f["rate"] for f in final]
        cis = " ".join(f"[{100 * f['ci95'][0]:.0f},{100 * f['ci95'][1]:.0f}]" for f in final)
        rows.append(f"| {arm} | {done}/{len(args.seeds)} | {_median_or_dash(s50, n)} | "
                    f"{_median_or_dash(s80, n)} | "
                    + (f"{100 * np.mean(area):.0f} %" if area else "-") + " | "
                    + (f"{100 * np.mean(rates):.1f} % {cis}" if rates else "-") + " | "
                    + (f"{np.nanmean(tension):.0f} N, {np.nanmean(ratio):.2f}x" if tension
                       else "-") + " | "
                    + ("n/a" if not crush or all(math.isnan(c) for c in crush)
                       else f"{100 * np.nanmean(crush):.1f} %") + " | "
                    + (f"{max(k for k, _ in kl):.3f} / {max(c for _, c in kl):.2f}" if kl
                       else "-") + " |")
    print(f"## {args.env}: {args.timesteps:,} steps per run, seeds {args.seeds}, held-out "
          f"{args.episodes} episodes per finished run")
    print("| arm | runs done | steps to 50 % (median, seeds) | steps to 80 % | mean validation "
          "success over training | final held-out "
          "success (mean; per seed 95 % CI) | applied tension, / needed | crushed | "
          "median approx_kl / clip fraction (worst seed) |")
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    if args.plot and curves:
        _plot(curves, args.env, Path(args.plot))
        print(f"(curves: {args.plot})")
    return 0


def _plot(curves: dict[str, list[tuple[np.ndarray, np.ndarray]]], env: str,
          path: Path) -> None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for arm, runs in curves.items():
        grid = np.unique(np.concatenate([s for s, _ in runs]))
        if grid.size == 0:
            continue
        stack = np.array([np.interp(grid, s, r, right=np.nan) if s.size else
                          np.full(grid.shape, np.nan) for s, r in runs])
        mean = np.nanmean(stack, axis=0)
        line, = ax.plot(grid, 100 * mean, label=f"{arm} ({len(runs)} seeds)")
        ax.fill_between(grid, 100 * np.nanmin(stack, axis=0), 100 * np.nanmax(stack, axis=0),
                        color=line.get_color(), alpha=0.15)
    ax.set(xlabel="timesteps", ylabel="validation success (%)", ylim=(-2, 102),
           title=f"{env}: reward ablation (mean, band = min-max over seeds)")
    ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_archive(args: argparse.Namespace) -> int:
    """Copy the finished runs' small files into ``--dest`` (committed with the docs), so the
    report can be rebuilt on another machine: ``report --root DEST`` reads them as it reads
    the run root (the held-out results are cached there, no model needed)."""
    root, dest = Path(args.root), Path(args.dest)
    copied = 0
    for seed in args.seeds:
        for arm in args.arms:
            spec = RunSpec(args.env, arm, seed)
            src = spec.folder(root)
            if not finished(src, args.timesteps):
                continue
            if not list(src.glob("heldout_*/results.json")):
                print(f"skip     {arm} s{seed}: no held-out results yet (run report first)")
                continue
            copy_run_files(src, spec.folder(dest), ARCHIVED)
            copied += 1
    print(f"archived {copied} finished run(s) of {args.env} into {dest}")
    return 0


def _arm_rates(text: str) -> tuple[str, list[float]]:
    name, _, values = text.partition("=")
    try:
        rates = [float(v) for v in values.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected ARM=R1,R2,... (per-seed rates in %), got {text!r}") from None
    if not name or len(rates) < 2:
        raise argparse.ArgumentTypeError(
            f"expected ARM=R1,R2,... with >= 2 rates, got {text!r}")
    return name, rates


def cmd_compare(args: argparse.Namespace) -> int:
    arms = dict(args.rates)
    if args.reference not in arms:
        raise SystemExit(f"--reference {args.reference!r} is not among the arms {list(arms)}")
    ref = arms[args.reference]
    print(f"| arm | seeds | mean % | 95 % t-interval of the mean | minus {args.reference} "
          "(95 % Welch) |")
    print("|---|---|---|---|---|")
    for name, rates in arms.items():
        m, lo, hi = seed_summary(rates)
        d, dlo, dhi = welch_difference(rates, ref)
        diff = "-" if name == args.reference else f"{d:+.1f} [{dlo:+.1f}, {dhi:+.1f}]"
        print(f"| {name} | {len(rates)} | {m:.1f} | [{lo:.1f}, {hi:.1f}] | {diff} |")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("run", "report", "archive"):
        p = sub.add_parser(name)
        p.add_argument("--env", required=True)
        p.add_argument("--arms", nargs="+", default=list(ARMS), choices=list(ARMS))
        p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
        p.add_argument("--timesteps", type=int, default=300_000)
        p.add_argument("--root", default="runs/ablation")
    run_p, report_p = sub.choices["run"], sub.choices["report"]
    sub.choices["archive"].add_argument("--dest", default="benchmarks/results/reward_ablation")
    run_p.add_argument("--eval-freq", type=int, default=20_000)
    run_p.add_argument("--checkpoint-freq", type=int, default=25_000)
    run_p.add_argument("--n-envs", type=int, default=None)
    run_p.add_argument("--hp", action="append", metavar="KEY=VALUE",
                       help="hyperparameter override for new runs, as python -m train --hp "
                            "(every arm gets the same; default: none)")
    report_p.add_argument("--episodes", type=int, default=100)
    report_p.add_argument("--plot", default=None)
    compare_p = sub.add_parser("compare", help="seed-level means and differences of given "
                                               "per-seed held-out rates (e.g. the docs' table)")
    compare_p.add_argument("rates", nargs="+", type=_arm_rates, metavar="ARM=R1,R2,...")
    compare_p.add_argument("--reference", default="default")
    args = ap.parse_args(argv)
    return {"run": cmd_run, "report": cmd_report, "archive": cmd_archive,
            "compare": cmd_compare}[args.cmd](args)


if __name__ == "__main__":
    raise SystemExit(main())
