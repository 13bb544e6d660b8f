"""Validation curves of ``python -m train`` run folders, and the sample-efficiency numbers the
PPO studies read off them (steps to a success level, mean success over training).

A run may span several training sessions (``--resume``); a session killed without a final
checkpoint is resumed from its last checkpoint, so the validation points it logged past that
checkpoint were trained again by the next session. :func:`validation_timeline` drops them
(the curve then has one point per step count) but keeps their wall-clock: that compute was
spent.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The progress.csv column of the seeded validation (``python -m train --eval-freq``).
VALIDATION_KEY = "eval/success_rate"


@dataclass(frozen=True)
class ValidationTimeline:
    """One run's validation points: env steps, success rate, wall-clock seconds since the
    run's first session started (training, validation and checkpoints included)."""

    steps: np.ndarray
    rates: np.ndarray
    wall_s: np.ndarray


def _session_columns(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Columns ``keys`` of one session's progress.csv as floats (NaN where a row lacks one)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for key in keys:
        values = []
        for row in rows:
            text = row.get(key)
            try:
                values.append(float(text) if text not in (None, "") else math.nan)
            except ValueError:
                values.append(math.nan)
        out[key] = np.array(values, dtype=float)
    return out


def session_starts(run_dir: Path) -> dict[int, int]:
    """Session number -> the step count it started from (``state.json``; empty if absent)."""
    path = Path(run_dir) / "state.json"
    if not path.is_file():
        return {}
    sessions = json.loads(path.read_text()).get("sessions") or []
    return {int(s["session"]): int(s["start_timesteps"]) for s in sessions
            if "session" in s and "start_timesteps" in s}


def validation_timeline(run_dir: Path) -> ValidationTimeline:
    """The run's validation points over all its sessions, sorted by steps.

    Wall-clock of a point: the durations of the earlier sessions (their last
    ``time/time_elapsed``) plus its own session's elapsed time at that step count
    (interpolated between the rollout rows around it; SB3 logs the validation row without
    one). Points of a session at or past the step count the next session resumed from are
    dropped, except the one at that count itself."""
    keys = ("time/total_timesteps", "time/time_elapsed", VALIDATION_KEY)
    starts = session_starts(run_dir)
    steps: list[float] = []
    rates: list[float] = []
    wall: list[float] = []
    offset = 0.0
    for path in sorted(Path(run_dir).glob("logs/session_*/progress.csv")):
        session = int(path.parent.name.rpartition("_")[2])
        cols = _session_columns(path, keys)
        x, elapsed, rate = (cols[k] for k in keys)
        timed = np.isfinite(x) & np.isfinite(elapsed)
        cut = starts.get(session + 1, math.inf)
        point = np.isfinite(x) & np.isfinite(rate) & (x <= cut)
        at = (np.interp(x[point], x[timed], elapsed[timed]) if timed.any()
              else np.zeros(int(point.sum())))
        steps += list(x[point])
        rates += list(rate[point])
        wall += list(offset + at)
        offset += float(elapsed[timed].max()) if timed.any() else 0.0
    order = np.argsort(np.asarray(steps, dtype=float), kind="stable")
    return ValidationTimeline(np.asarray(steps, dtype=np.int64)[order],
                              np.asarray(rates, dtype=float)[order],
                              np.asarray(wall, dtype=float)[order])


def validation_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(timesteps, validation success rate) of one run, over all its sessions."""
    timeline = validation_timeline(run_dir)
    return timeline.steps, timeline.rates


def steps_to(steps: np.ndarray, rates: np.ndarray, level: float) -> int | None:
    """First validation point at or above ``level`` (None: never reached)."""
    hit = np.flatnonzero(rates >= level)
    return int(steps[hit[0]]) if hit.size else None


def mean_validation(steps: np.ndarray, rates: np.ndarray, budget: int) -> float:
    """Validation success averaged over training: the area under the curve from 0 to
    ``budget`` steps (0 % at step 0, linear between validation points) over ``budget``. One
    number for sample efficiency that uses every validation point, not only the first one
    that crosses a level (20 validation episodes make single points noisy)."""
    x = np.concatenate([[0.0], steps.astype(float)])
    y = np.concatenate([[0.0], rates.astype(float)])
    keep = x <= budget
    x, y = x[keep], y[keep]
    if x[-1] < budget:
        raise ValueError(f"curve ends at {int(x[-1])} steps, before the budget {budget}")
    return float(np.sum((x[1:] - x[:-1]) * (y[1:] + y[:-1]) / 2.0) / budget)
