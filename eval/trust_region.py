"""``python -m eval.trust_region RUN_DIR [RUN_DIR ...]``: did PPO stay inside its trust region?

Per run folder written by ``python -m train``: the number of logged PPO updates and the median
and 90th percentile of ``train/approx_kl`` and ``train/clip_fraction`` over them (SB3 logs one
value per rollout: the mean over that update's minibatches), and the share of updates above
the bounds (default approx_kl 0.05, clip fraction 0.3: the bar the trust-region review set).
A run that overshoots (the v0 pyramid baseline: median approx_kl ~0.27, clip fraction ~0.65)
takes policy steps far larger than the clipped objective assumes.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.plots import read_progress, series
from run_tools.errors import UsageError, run_cli


@dataclass(frozen=True)
class TrustRegion:
    """Trust-region statistics of one run's PPO updates."""

    updates: int
    kl_median: float
    kl_p90: float
    clip_median: float
    clip_p90: float
    kl_over: float  # share of updates with approx_kl above the bound
    clip_over: float


def trust_region(run_dir: Path, kl_bound: float = 0.05, clip_bound: float = 0.3
                 ) -> TrustRegion:
    """The statistics of ``run_dir``'s logs (a UsageError if it logged no PPO update)."""
    cols = read_progress(run_dir)
    _, kl = series(cols, "train/approx_kl") if cols else (None, np.array([]))
    _, clip = series(cols, "train/clip_fraction") if cols else (None, np.array([]))
    if kl.size == 0 or clip.size == 0:
        raise UsageError(f"{run_dir}: no train/approx_kl or train/clip_fraction in its logs")
    return TrustRegion(int(kl.size), float(np.median(kl)), float(np.percentile(kl, 90)),
                       float(np.median(clip)), float(np.percentile(clip, 90)),
                       float(np.mean(kl > kl_bound)), float(np.mean(clip > clip_bound)))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.trust_region", description=__doc__)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders written by python -m train")
    parser.add_argument("--kl", type=float, default=0.05, help="approx_kl bound")
    parser.add_argument("--clip", type=float, default=0.3, help="clip fraction bound")
    args = parser.parse_args(argv)
    print(f"| run | updates | approx_kl median (p90) | > {args.kl:g} | clip fraction median "
          f"(p90) | > {args.clip:g} |")
    print("|---|---|---|---|---|---|")
    for run in args.runs:
        if not (run / "logs").is_dir():
            raise UsageError(f"{run} is not a run folder (no logs/)")
        t = trust_region(run, args.kl, args.clip)
        print(f"| {run} | {t.updates} | {t.kl_median:.3f} ({t.kl_p90:.3f}) | "
              f"{100 * t.kl_over:.0f} % | {t.clip_median:.2f} ({t.clip_p90:.2f}) | "
              f"{100 * t.clip_over:.0f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
