"""``python -m eval.tension_weight``: does a lift policy grip heavier objects harder?

The env's claim is that grasp mechanics say how hard a hand must grip: ``tension_needed`` is
the sum of the tendon tensions the statics need for the minimum grip of the current
contacts. This tool rolls a policy (a PPO run folder or model .zip with its VecNormalize,
or a scripted agent such as ``scripted_lift``) on a lift env for N held-out episodes (the
seeds of ``python -m eval``) and, at every step where the object is held at the lift height
(``env.unwrapped.outcome.at_height``), records the applied tendon tension
(``info["tendon_tension"]``, the sum over the tendons of ``env.unwrapped.tensions``) and
``info["tension_needed"]``, beside the object's weight (mass times the model's gravity).

Each episode with held steps gives one point: the mean applied tension and the median
needed tension over its held steps (the need jumps to thousands of N, or to infinity, on
steps whose contacts barely hold; the median keeps one such step from deciding an episode;
non-finite needs are left out and counted). Outputs in ``--out``: ``episodes.csv`` (one row
per episode), ``summary.md`` (weight bins with equal episode counts: mean applied, mean
needed, their ratio; least-squares slopes and correlations against weight) and
``tension_vs_weight.png`` (both against weight, one point per episode).

    python -m eval.tension_weight --env grasp_env/LiftCylinder-v0 \\
        --checkpoint agents/baselines/LiftCylinder-v0 --episodes 50 --out DIR
    python -m eval.tension_weight --env grasp_env/LiftCylinder-v0 --agent scripted_lift \\
        --episodes 50 --out DIR
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from eval.episodes import gravity_of, object_params  # noqa: E402
from eval.stats import assign_bin, quantile_bins  # noqa: E402
from eval.training_env import check_training_env, trained_env  # noqa: E402
from run_tools.argparse_bridge import parse_key_values  # noqa: E402
from run_tools.errors import UsageError, run_cli  # noqa: E402


@dataclass(frozen=True)
class EpisodeHold:
    """One episode's grip while the object was held at the lift height."""

    episode: int
    seed: int
    weight: float  # N
    success: bool
    held_steps: int
    applied: float  # mean applied tendon tension over the held steps, N
    needed: float  # median finite tension_needed over the held steps, N (nan: none finite)
    needed_infinite: int  # held steps whose tension_needed was not finite


def hold_of_steps(episode: int, seed: int, weight: float, success: bool,
                  applied: Sequence[float], needed: Sequence[float]) -> EpisodeHold:
    """Reduce one episode's held steps (applied and needed tension per step) to its point."""
    need = np.asarray(needed, dtype=float)
    finite = need[np.isfinite(need)]
    return EpisodeHold(episode, seed, float(weight), bool(success), len(applied),
                       float(np.mean(applied)) if len(applied) else float("nan"),
                       float(np.median(finite)) if finite.size else float("nan"),
                       int(need.size - finite.size))


def roll_holds(env: Any, agent: Any, seeds: Sequence[int],
               deterministic: bool = True) -> list[EpisodeHold]:
    """Play one episode per seed and keep each one's grip at height (episodes that never hold
    the object at the lift height come back with ``held_steps == 0``)."""
    holds = []
    gravity = gravity_of(env)
    for i, seed in enumerate(seeds):
        obs, info = env.reset(seed=int(seed))
        reset_hook = getattr(agent, "reset", None)
        if callable(reset_hook):
            reset_hook(obs, info)
        weight = object_params(info, gravity).get("weight", float("nan"))
        applied: list[float] = []
        needed: list[float] = []
        success = False
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(
                agent.predict(obs, deterministic=deterministic))
            success = bool(info.get("is_success", success))
            outcome = env.unwrapped.outcome
            if outcome is not None and outcome.at_height:
                applied.append(float(info["tendon_tension"]))
                needed.append(float(info["tension_needed"]))
        holds.append(hold_of_steps(i, int(seed), weight, success, applied, needed))
    return holds


@dataclass(frozen=True)
class WeightBin:
    """The held episodes of one weight range."""

    low: float
    high: float
    episodes: int
    applied: float  # mean over the episodes of their mean applied tension, N
    needed: float  # mean over the episodes of their median needed tension, N

    @property
    def ratio(self) -> float:
        return self.applied / self.needed if self.needed > 0 else float("nan")


def weight_bins(holds: Sequence[EpisodeHold], n_bins: int = 4) -> list[WeightBin]:
    """Bins of roughly equal episode counts over the weights of the episodes that held the
    object (and have a finite need); each episode counts once."""
    held = [h for h in holds if h.held_steps and np.isfinite(h.needed)]
    bins = quantile_bins([h.weight for h in held], n_bins)
    members: list[list[EpisodeHold]] = [[] for _ in bins]
    for h in held:
        members[assign_bin(h.weight, bins)].append(h)
    return [WeightBin(low, high, len(m), float(np.mean([h.applied for h in m])),
                      float(np.mean([h.needed for h in m])))
            for (low, high), m in zip(bins, members, strict=True) if m]


@dataclass(frozen=True)
class WeightFit:
    """Least-squares line of a force against the weight, over the held episodes."""

    slope: float  # N of force per N of weight
    intercept: float  # N
    r: float  # Pearson correlation
    p: float  # two-sided p-value of a zero slope
    episodes: int


def fit_against_weight(weights: Sequence[float], forces: Sequence[float]) -> WeightFit | None:
    """The fit of ``forces`` on ``weights`` (None with fewer than 3 points or one weight)."""
    from scipy.stats import linregress

    x, y = np.asarray(weights, dtype=float), np.asarray(forces, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.unique(x).size < 2:
        return None
    fit = linregress(x, y)
    return WeightFit(float(fit.slope), float(fit.intercept), float(fit.rvalue),
                     float(fit.pvalue), int(x.size))


def fits_of(holds: Sequence[EpisodeHold]) -> dict[str, WeightFit | None]:
    """Applied and needed tension against weight over the held episodes."""
    held = [h for h in holds if h.held_steps and np.isfinite(h.needed)]
    w = [h.weight for h in held]
    return {"applied": fit_against_weight(w, [h.applied for h in held]),
            "needed": fit_against_weight(w, [h.needed for h in held])}


def summary_markdown(holds: Sequence[EpisodeHold], bins: Sequence[WeightBin],
                     fits: dict[str, WeightFit | None], title: str) -> str:
    """The summary: how many episodes held, the weight bins and the fits."""
    held = [h for h in holds if h.held_steps]
    infinite = sum(h.needed_infinite for h in held)
    steps = sum(h.held_steps for h in held)
    lines = [f"# {title}", "",
             f"{len(held)} of {len(holds)} episodes held the object at the lift height "
             f"({sum(h.success for h in holds)} successes); {steps} held steps, "
             f"{infinite} of them with a non-finite tension_needed (left out).", "",
             "| weight (N) | episodes | applied tension (N) | tension_needed (N) | applied / "
             "needed |", "|---|---|---|---|---|"]
    lines += [f"| {b.low:.3f}-{b.high:.3f} | {b.episodes} | {b.applied:.1f} | {b.needed:.1f} | "
              f"{b.ratio:.2f} |" for b in bins]
    lines += ["", "| against weight | slope (N per N) | intercept (N) | Pearson r | p (slope 0) "
              "| episodes |", "|---|---|---|---|---|---|"]
    for name, fit in fits.items():
        lines.append(f"| {name} | - | - | - | - | - |" if fit is None else
                     f"| {name} | {fit.slope:.1f} | {fit.intercept:.1f} | {fit.r:.3f} | "
                     f"{fit.p:.2g} | {fit.episodes} |")
    return "\n".join(lines) + "\n"


def write_episodes_csv(holds: Sequence[EpisodeHold], path: Path) -> None:
    fields = list(asdict(holds[0]))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fields)
        writer.writeheader()
        writer.writerows(asdict(h) for h in holds)


def plot_holds(holds: Sequence[EpisodeHold], fits: dict[str, WeightFit | None],
               title: str, out: Path) -> Path:
    """Applied and needed tension against weight, one point per held episode, with fits."""
    import matplotlib.pyplot as plt

    from eval.plots import save_figure  # sets the Agg backend

    held = [h for h in holds if h.held_steps]
    w = np.array([h.weight for h in held])
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for key, colour, marker, label in (("applied", "tab:blue", "o", "applied tension"),
                                       ("needed", "black", "s", "tension_needed (analytic)")):
        y = np.array([getattr(h, key) for h in held])
        ax.scatter(w, y, s=16, marker=marker, facecolors=colour if key == "applied" else "none",
                   edgecolors=colour, label=label)
        fit = fits.get(key)
        if fit is not None:
            xs = np.linspace(w.min(), w.max(), 20)
            ax.plot(xs, fit.slope * xs + fit.intercept, color=colour, lw=1,
                    label=f"fit: {fit.slope:.0f}·W + {fit.intercept:.0f} N (r {fit.r:.2f})")
    ax.set(xlabel="object weight W (N)", ylabel="tendon tension, sum (N)", ylim=(0, None))
    ax.set_title(title.replace(" on ", "\non ", 1), fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return save_figure(fig, out)


def run_folder_of(checkpoint: str | None) -> Path | None:
    """The ``python -m train`` run folder of a checkpoint (the folder itself, or the one
    holding a model .zip, directly or in checkpoints/); None when there is none."""
    if checkpoint is None:
        return None
    path = Path(checkpoint)
    for folder in (path, path.parent, path.parent.parent):
        if (folder / "config.yaml").is_file():
            return folder
    return None


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.tension_weight",
                                     description=__doc__.split("\n\n")[1])
    parser.add_argument("--env", required=True, help="a lift env id")
    parser.add_argument("--agent", default="ppo", help="ppo (needs --checkpoint) or a "
                                                       "registered scripted agent")
    parser.add_argument("--checkpoint", default=None, help="PPO run folder or model .zip")
    parser.add_argument("--model", default="best", choices=("auto", "best", "final", "latest"))
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0, help="held-out seed set of python -m eval")
    parser.add_argument("--env-kwargs", action="append", default=[], metavar="KEY=VALUE",
                        help="gym.make argument (default for a run folder: its training env's)")
    parser.add_argument("--bins", type=int, default=4, help="weight bins")
    parser.add_argument("--label", default=None, help="the policy's name in titles")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    args = parser.parse_args(argv)
    from agents.policies import make_agent
    from run_tools.envs import make_env
    from run_tools.seeds import eval_episode_seeds

    seeds = eval_episode_seeds(args.seed, args.episodes)
    kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    trained = trained_env(run_folder_of(args.checkpoint))
    if trained is not None and not args.env_kwargs:
        kwargs = dict(trained["env_kwargs"])
    check_training_env(trained, args.env, kwargs, allow=False)
    env = make_env(args.env, kwargs)
    if not hasattr(env.unwrapped, "wrist"):
        raise UsageError(f"--env {args.env}: not a lift env (no wrist, no lift height)")
    extra = {"which": args.model} if args.agent == "ppo" else {}
    agent = make_agent(args.agent, env, checkpoint=args.checkpoint, seed=args.seed, **extra)
    try:
        holds = roll_holds(env, agent, seeds)
    finally:
        env.close()
    label = args.label or (f"{args.agent} {args.checkpoint}" if args.checkpoint else args.agent)
    title = f"{label} on {args.env}: tension vs weight"
    bins, fits = weight_bins(holds, args.bins), fits_of(holds)
    args.out.mkdir(parents=True, exist_ok=True)
    write_episodes_csv(holds, args.out / "episodes.csv")
    text = summary_markdown(holds, bins, fits, title)
    (args.out / "summary.md").write_text(text)
    (args.out / "run.json").write_text(json.dumps({
        "env": args.env, "env_kwargs": kwargs, "agent": args.agent,
        "checkpoint": args.checkpoint, "model": args.model if args.checkpoint else None,
        "episodes": args.episodes, "seed": args.seed, "eval_seeds": [seeds[0], seeds[-1]],
        "created_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "fits": {k: None if f is None else asdict(f) for k, f in fits.items()}}, indent=2)
        + "\n")
    if any(h.held_steps for h in holds):
        plot_holds(holds, fits, title, args.out / "tension_vs_weight.png")
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
