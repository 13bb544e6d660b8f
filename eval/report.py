"""Aggregate episode records into ``results.json`` and a Markdown report."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from eval.episodes import EpisodeRecord
from eval.stats import assign_bin, quantile_bins, success_summary
from grasp_env.envs.info import METRIC_KEYS

#: Object parameters the breakdowns use, in order of preference for "size".
SIZE_KEYS = ("radius", "base", "size")
BREAKDOWN_METRICS = ("epsilon", "tension_over_min")


def _outcomes(records: Sequence[EpisodeRecord]) -> list[bool] | None:
    """Episode successes; None if the env never reports ``is_success``. An episode that
    reported nothing while others did counts as a failure (never silently dropped)."""
    if all(r.success is None for r in records):
        return None
    return [bool(r.success) for r in records]


def _mean_metric(records: Sequence[EpisodeRecord], key: str) -> dict[str, Any] | None:
    vals = [r.metrics[key] for r in records if key in r.metrics]
    if not vals:
        return None
    arr = np.asarray(vals, dtype=float)
    return {"mean": float(arr.mean()), "std": float(arr.std()), "n": int(arr.size)}


def _group_stats(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    out: dict[str, Any] = {"n": len(records)}
    outcomes = _outcomes(records)
    if outcomes is not None:
        out["success"] = success_summary(outcomes)
    for key in BREAKDOWN_METRICS:
        m = _mean_metric(records, key)
        if m is not None:
            out[key] = m["mean"]
    return out


def size_key(records: Sequence[EpisodeRecord]) -> str | None:
    """The object parameter used as "size" (radius for cylinders, base for pyramids)."""
    for key in SIZE_KEYS:
        if any(isinstance(r.object.get(key), float | int) for r in records):
            return key
    return None


def breakdown(records: Sequence[EpisodeRecord], n_bins: int = 3) -> dict[str, Any]:
    """Success (with CI) and metrics per object size, weight and material bin."""
    out: dict[str, Any] = {}
    numeric = {"size": size_key(records), "weight": "weight"}
    for name, key in numeric.items():
        if key is None:
            continue
        rows = [r for r in records if isinstance(r.object.get(key), float | int)]
        if not rows:
            continue
        bins = quantile_bins([r.object[key] for r in rows], n_bins)
        groups: list[list[EpisodeRecord]] = [[] for _ in bins]
        for r in rows:
            groups[assign_bin(float(r.object[key]), bins)].append(r)
        out[name] = {
            "key": key,
            "bins": [{"low": lo, "high": hi, **_group_stats(g)}
                     for (lo, hi), g in zip(bins, groups, strict=True) if g],
        }
    for name in ("material", "kind"):
        rows = [r for r in records if isinstance(r.object.get(name), str)]
        if rows:
            values = sorted({r.object[name] for r in rows})
            out[name] = {"key": name, "bins": [
                {"value": v, **_group_stats([r for r in rows if r.object[name] == v])}
                for v in values]}
    return out


def summarize(records: Sequence[EpisodeRecord], meta: dict[str, Any]) -> dict[str, Any]:
    """The full ``results.json`` content: meta, summary, breakdowns and every episode."""
    if not records:
        raise ValueError("no episodes to summarise")
    outcomes = _outcomes(records)
    metrics = {}
    for key in (*METRIC_KEYS, "tension_over_min"):
        m = _mean_metric(records, key)
        if m is not None:
            metrics[key] = m
    terms = sorted({t for r in records for t in r.reward_terms})
    returns = np.asarray([r.episode_return for r in records])
    if "tension_over_min" in metrics:
        basis = ("tension_needed" if any("tension_needed" in r.metrics for r in records)
                 else "min_grip_force")
        metrics["tension_over_min"]["basis"] = basis
    summary: dict[str, Any] = {
        "episodes": len(records),
        "success": success_summary(outcomes) if outcomes is not None else None,
        "mean_return": float(returns.mean()),
        "std_return": float(returns.std()),
        "mean_length": float(np.mean([r.length for r in records])),
        "terminated": int(sum(r.terminated for r in records)),
        "truncated": int(sum(r.truncated for r in records)),
        "sim_unstable": int(sum(r.sim_unstable for r in records)),
        "metrics": metrics,
        "reward_terms": {
            t: float(np.mean([r.reward_terms.get(t, 0.0) for r in records])) for t in terms
        },
    }
    return {**meta, "summary": summary, "breakdown": breakdown(records),
            "episodes": [r.to_dict() for r in records]}


# --------------------------------------------------------------------------- Markdown
TABLE_COLUMNS = ("agent", "env", "success [95% CI]", "episodes", "timesteps", "wall-clock",
                 "mean epsilon", "mean tension/min")


def _fmt(x: Any, spec: str = ".3g") -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        return format(x, spec)
    return str(x)


def fmt_success(success: dict[str, Any] | None) -> str:
    if not success:
        return "–"
    lo, hi = success["ci95"]
    return f"{100 * success['rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def fmt_duration(seconds: float | None) -> str:
    if seconds is None:
        return "–"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


def table_row(results: dict[str, Any]) -> list[str]:
    """One row of the results table (columns :data:`TABLE_COLUMNS`)."""
    s = results["summary"]
    train = results.get("training") or {}
    metric = s["metrics"]
    timesteps = train.get("model_timesteps")
    return [
        agent_name(results),
        str(results.get("env", "?")),
        fmt_success(s.get("success")),
        str(s["episodes"]),
        f"{timesteps:,}" if isinstance(timesteps, int) else "–",
        fmt_duration(train.get("run_wall_clock_s")),
        _fmt(metric.get("epsilon", {}).get("mean")),
        _fmt(metric.get("tension_over_min", {}).get("mean")),
    ]


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def agent_name(results: dict[str, Any]) -> str:
    """The agent as tables and plot titles show it: ``--label`` if given, else its name."""
    return str(results.get("agent_label") or results.get("agent", "?"))


def results_markdown(results: dict[str, Any]) -> str:
    """A human-readable report of one evaluation."""
    s = results["summary"]
    parts = [
        f"# Evaluation: {agent_name(results)} on {results.get('env')}\n",
        f"- checkpoint: `{results.get('checkpoint') or '–'}`",
        f"- episodes: {s['episodes']} (held-out reset seeds {results['eval_seeds'][0]}"
        f"..{results['eval_seeds'][1]}), deterministic actions: {results.get('deterministic')}",
        f"- mean return {s['mean_return']:.4g} ± {s['std_return']:.3g}, mean length "
        f"{s['mean_length']:.1f}, terminated {s['terminated']}, truncated {s['truncated']}, "
        f"unstable {s['sim_unstable']}",
        *[f"- **warning**: {w}" for w in results.get("warnings") or ()],
        "- success interval: 95 % Wilson score interval\n",
        markdown_table(TABLE_COLUMNS, [table_row(results)]),
    ]
    if s["metrics"]:
        parts.append("## Grasp metrics (episode means of per-step values)\n")
        parts.append(markdown_table(
            ("metric", "mean", "std", "episodes"),
            [[k + (f" (tendon_tension / {v['basis']})" if "basis" in v else ""),
              _fmt(v["mean"]), _fmt(v["std"]), str(v["n"])] for k, v in s["metrics"].items()],
        ))
    if s["reward_terms"]:
        parts.append("## Reward terms (mean episode sum)\n")
        parts.append(markdown_table(("term", "mean"),
                                    [[k, _fmt(v)] for k, v in s["reward_terms"].items()]))
    for name, block in results["breakdown"].items():
        parts.append(f"## By {name} (`{block['key']}`)\n")
        rows = []
        for b in block["bins"]:
            label = b["value"] if "value" in b else (
                f"{b['low']:.4g}" if b["low"] == b["high"] else f"{b['low']:.4g}–{b['high']:.4g}")
            rows.append([label, str(b["n"]), fmt_success(b.get("success")),
                         _fmt(b.get("epsilon")), _fmt(b.get("tension_over_min"))])
        parts.append(markdown_table((name, "episodes", "success [95% CI]", "mean epsilon",
                                     "mean tension/min"), rows))
    return "\n".join(parts)
