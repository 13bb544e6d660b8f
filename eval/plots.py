"""PNG plots for evaluations and training runs (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from eval.report import agent_name  # noqa: E402


def save_figure(fig: Any, out: Path, dpi: int = 110) -> Path:
    """Lay out, write (creating the folder) and close a figure: every PNG of ``eval`` is
    saved the same way, and a closed figure frees its memory in long evaluation suites."""
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def read_progress(run_dir: Path) -> dict[str, np.ndarray]:
    """Concatenate the SB3 ``progress.csv`` of every session of a run, sorted by timesteps.

    Returns column -> float array (NaN where a row lacks the value); empty if no logs.
    """
    rows: list[dict[str, str]] = []
    for path in sorted(Path(run_dir).glob("logs/session_*/progress.csv")):
        with open(path, newline="") as fh:
            rows += list(csv.DictReader(fh))
    if not rows:
        return {}
    keys = sorted({k for r in rows for k in r})
    cols = {k: np.array([_num(r.get(k)) for r in rows]) for k in keys}
    x = cols.get("time/total_timesteps")
    if x is None:
        return {}
    order = np.argsort(x, kind="stable")
    return {k: v[order] for k, v in cols.items()}


def _num(s: str | None) -> float:
    try:
        return float(s) if s not in (None, "") else math.nan
    except ValueError:
        return math.nan


def series(cols: dict[str, np.ndarray], key: str) -> tuple[np.ndarray, np.ndarray]:
    """(timesteps, values) of column ``key`` of :func:`read_progress`, finite rows only
    (empty for a run that has not logged yet: ``read_progress`` gave ``{}``)."""
    x, y = cols.get("time/total_timesteps"), cols.get(key)
    if x is None or y is None:
        return np.array([]), np.array([])
    ok = np.isfinite(x) & np.isfinite(y)
    return x[ok], y[ok]


def plot_learning_curves(run_dirs: Sequence[Path], out: Path,
                         labels: Sequence[str] | None = None) -> Path | None:
    """Return, success rate and reward terms against timesteps; None if no run has logs."""
    runs = [(Path(d), read_progress(Path(d))) for d in run_dirs]
    runs = [(d, c) for d, c in runs if c]
    if not runs:
        return None
    labels = list(labels) if labels else [d.name for d, _ in runs]
    has_success = any(k in c for _, c in runs for k in ("eval/success_rate",
                                                         "rollout/success_rate"))
    term_runs = [(cols, label) for (_, cols), label in zip(runs, labels, strict=False)
                 if any(k.startswith("reward/") for k in cols)]
    n_panels = 1 + has_success + len(term_runs)  # one reward-term panel per run that has terms
    fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4), squeeze=False)
    ax = axes[0][0]
    for (_, cols), label in zip(runs, labels, strict=False):
        for key, style in (("rollout/ep_rew_mean", "-"), ("eval/mean_reward", "o--")):
            x, y = series(cols, key)
            if x.size:
                ax.plot(x, y, style, ms=3, label=f"{label}: {key.split('/')[0]}")
    ax.set(xlabel="timesteps", ylabel="episode return", title="Return")
    ax.legend(fontsize=7)
    i = 1
    if has_success:
        ax = axes[0][i]
        i += 1
        for (_, cols), label in zip(runs, labels, strict=False):
            for key, style in (("rollout/success_rate", "-"), ("eval/success_rate", "o--")):
                x, y = series(cols, key)
                if x.size:
                    ax.plot(x, 100 * y, style, ms=3, label=f"{label}: {key.split('/')[0]}")
        ax.set(xlabel="timesteps", ylabel="success (%)", title="Success rate", ylim=(-2, 102))
        ax.legend(fontsize=7)
    for cols, label in term_runs:
        ax = axes[0][i]
        i += 1
        for key in sorted(k for k in cols if k.startswith("reward/")):
            x, y = series(cols, key)
            if x.size:
                ax.plot(x, y, label=key)
        ax.set(xlabel="timesteps", ylabel="mean per step", title=f"Reward terms ({label})")
        ax.legend(fontsize=7)
    return save_figure(fig, out)


def plot_success_bins(results: dict[str, Any], name: str, out: Path) -> Path | None:
    """Bar chart of success rate (with 95 % Wilson error bars) per bin of ``name``."""
    block = results["breakdown"].get(name)
    if not block or not any("success" in b for b in block["bins"]):
        return None
    bins = [b for b in block["bins"] if "success" in b]
    labels = [b["value"] if "value" in b else
              (f"{b['low']:.3g}" if b["low"] == b["high"] else f"{b['low']:.3g}–{b['high']:.3g}")
              for b in bins]
    rate = np.array([100 * b["success"]["rate"] for b in bins])
    lo = np.array([100 * b["success"]["ci95"][0] for b in bins])
    hi = np.array([100 * b["success"]["ci95"][1] for b in bins])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.bar(range(len(bins)), rate, yerr=[rate - lo, hi - rate], capsize=4, color="tab:blue")
    ax.set_xticks(range(len(bins)), labels, rotation=20)
    unit = {"size": " (m)", "weight": " (N)"}.get(name, "")
    for i, b in enumerate(bins):
        ax.text(i, 2, f"n={b['n']}", ha="center", fontsize=8, color="white")
    ax.set(ylim=(0, 105), ylabel="success (%)", xlabel=f"object {block['key']}{unit}",
           title=f"{agent_name(results)} on {results.get('env')}: success by {name}")
    return save_figure(fig, out)


def _fit_line(ax: Any, x: np.ndarray, y: np.ndarray, style: str, color: str, name: str) -> None:
    """Least-squares line y = a W + b (drawn only with two or more distinct weights)."""
    if np.unique(x).size < 2:
        return
    slope, icpt = np.polyfit(x, y, 1)
    xs = np.linspace(x.min(), x.max(), 50)
    ax.plot(xs, slope * xs + icpt, style, color=color, lw=1.2,
            label=f"fit {name}: {slope:.3g}·W + {icpt:.3g}")


def plot_tension_vs_weight(results: dict[str, Any], out: Path) -> Path | None:
    """Mean tendon tension per episode against object weight, beside the analytic minima the
    env reports: ``tension_needed`` (the same quantity from tendon statics) and
    ``min_grip_force`` (minimum total contact normal force from the grip LP)."""
    eps = [e for e in results["episodes"]
           if "tendon_tension" in e["metrics"] and isinstance(e["object"].get("weight"),
                                                              float | int)]
    if not eps:
        return None
    w = np.array([e["object"]["weight"] for e in eps], dtype=float)
    t = np.array([e["metrics"]["tendon_tension"] for e in eps])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    if all(e["success"] is None for e in eps):
        ax.scatter(w, t, s=12, label="measured", color="tab:blue")
    else:
        ok = np.array([bool(e["success"]) for e in eps])
        if ok.any():
            ax.scatter(w[ok], t[ok], s=12, label="measured, success", color="tab:blue")
        if not ok.all():
            ax.scatter(w[~ok], t[~ok], s=12, label="measured, failure", color="tab:red",
                       marker="x")
    _fit_line(ax, w, t, "--", "tab:blue", "measured")
    for key, marker, color, label in (
        ("tension_needed", "s", "black", "analytic minimum tension (tension_needed)"),
        ("min_grip_force", "^", "tab:gray", "analytic minimum grip force (min_grip_force)"),
    ):
        with_min = [e for e in eps if key in e["metrics"]]
        if with_min:
            wm = np.array([e["object"]["weight"] for e in with_min], dtype=float)
            fm = np.array([e["metrics"][key] for e in with_min])
            ax.scatter(wm, fm, s=14, marker=marker, facecolors="none", edgecolors=color,
                       label=label)
            _fit_line(ax, wm, fm, "-", color, key)
    # A few episodes whose contacts barely hold need huge analytic tensions (episode means of
    # thousands of N); they would squash every other point, so the axis stops above the bulk
    # and the figure says how many points lie beyond it (the fits still use every point).
    values = np.concatenate([np.asarray(c.get_offsets())[:, 1] for c in ax.collections])
    top = 1.5 * float(np.percentile(values, 97)) if values.size else 0.0
    if top > 0 and np.any(values > top):
        ax.set_ylim(0.0, top)
        ax.text(0.99, 0.01, f"{int(np.sum(values > top))} point(s) above {top:.0f} N not shown",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
    ax.set(xlabel="object weight W (N)", ylabel="episode mean force (N)",
           title=f"{agent_name(results)} on {results.get('env')}: tension vs weight")
    ax.legend(fontsize=7)
    return save_figure(fig, out)
