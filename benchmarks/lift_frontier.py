"""Where a reset-state curriculum stalls: the archived lift-learning runs' curriculum logs,
training statistics and throughput side by side, from the archive alone.

The lift study's curriculum runs (``benchmarks/results/lift_learning/<env>/<arm>/s<seed>/``,
docs/lift_learning.md) keep each worker's frontier after every rollout
(``start_states.jsonl``) and SB3's rollout statistics (``logs/session_*/progress.csv``: the
curriculum's ``curriculum/*``, the reward terms ``reward/*``, the grasp ``metrics/*``,
PPO's ``train/*``). This command reads them for every curriculum run (or the folders given)
and prints, as markdown:

* **frontier passage**: the first step count at which every worker's frontier was at or
  before env step 100, 50, 20, 10, 5 and 0, the last step count at which a frontier moved,
  and the frontiers at the end;
* **dwell at the last starts**: each stretch over which every worker sat at the same frontier
  of step 10 or before: its steps, the workers' mean success over their last ``window``
  frontier episodes (``curriculum/success_rate``), and the frontier episodes per worker;
* **matched steps**: one table per statistic, a row per ``--every`` steps (the mean of the
  rollouts in it), a column per run;
* **the move rule by chance**: the exact probability that the frontier moves within N
  frontier episodes when each succeeds with probability p independently, under the rule
  of ``grasp_env.wrappers.start_states.StartStateCurriculum`` (move once ``threshold`` of
  the last ``window`` frontier episodes succeeded, the record then cleared);
* **throughput**: every archived session's steps, hours and steps/s (``state.json``: the
  session's env steps over its wall-clock, validation and checkpoints included), the
  archived sessions that ran beside it, what two curriculum sessions side by side gave
  together, and the hours a number of env steps takes at the curriculum sessions' slowest,
  median and fastest rate and at the side-by-side rates (``--plan NAME=STEPS``).

    python -m benchmarks.lift_frontier --until 1200000 \
        --out benchmarks/results/lift_learning/frontier.md

A session killed between checkpoints was resumed from the last one: its rollouts (and
frontier records) past that checkpoint were trained again, and only the later session's
are read, as ``benchmarks.learning_curves`` does for validation points.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.learning_curves import session_starts
from benchmarks.lift_learning import ARCHIVE, fmt_steps, registered_equivalent, run_identity
from eval.training_env import trained_env
from run_tools.errors import UsageError, run_cli

#: The curriculum's per-worker frontier log in a run (archive) folder.
FRONTIER_LOG = "start_states.jsonl"
#: Frontier steps whose first passage (every worker at or before it) the report gives.
PASSAGE_AT = (100, 50, 20, 10, 5, 0)
#: Frontiers at or before this step get a dwell table (the reach and the closing).
DWELL_BELOW = 10
#: The statistics of the matched-steps tables (progress.csv columns).
DEFAULT_METRICS = ("curriculum/frontier", "curriculum/success_rate",
                   "metrics/fingers_in_contact", "reward/lift", "rollout/ep_rew_mean",
                   "train/std", "train/approx_kl", "train/value_loss",
                   "train/explained_variance")
#: Success probabilities and episode counts of the move-rule table.
CHANCE_P = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5)
CHANCE_N = (50, 100, 200, 400)
#: Default --plan: the study's step budgets (3 seeds x 10 M per Lift id; the ablation on the
#: staged config: arms (b), (c), (d) x 3 seeds and the sparse arm x 1 seed, 1.5 M each, its
#: arm (a) being the staged seeds' first 1.5 M).
DEFAULT_PLAN = ("3 seeds x 1.5 M (one schedule, one Lift id)=4500000",
                "one run to 10 M=10000000", "3 seeds x 10 M (one Lift id)=30000000",
                "3 seeds x 10 M on both Lift ids=60000000",
                "ablation: 3 arms x 3 seeds + sparse x 1, 1.5 M each=15000000",
                "both: 3 seeds x 10 M on both ids + the ablation's 10 runs x 1.5 M=75000000")
#: Sessions shorter than this are left out of the rate range (a resume that only saved).
MIN_SESSION_S = 600.0
#: Two curriculum sessions that overlapped this long count as run side by side.
SIDE_BY_SIDE_S = 1800.0


@dataclass(frozen=True)
class FrontierLog:
    """Each worker's frontier after every rollout: ``steps`` (n,), ``frontiers`` (n, workers)."""

    steps: np.ndarray
    frontiers: np.ndarray


def read_frontier_log(folder: Path) -> FrontierLog:
    """The run's ``start_states.jsonl``; a record at or before an earlier one's step count
    starts a resumed session, which replaces the records from that count on (a line cut by
    a kill is skipped)."""
    path = Path(folder) / FRONTIER_LOG
    if not path.is_file():
        raise UsageError(f"{folder} has no {FRONTIER_LOG} (not a curriculum run)")
    kept: list[tuple[int, list[int]]] = []
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
            steps, frontiers = int(record["timesteps"]), [int(f) for f in record["frontiers"]]
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            continue
        while kept and kept[-1][0] >= steps:
            kept.pop()
        kept.append((steps, frontiers))
    if not kept:
        raise UsageError(f"{path} holds no frontier record")
    widths = {len(f) for _, f in kept}
    if len(widths) != 1:
        raise UsageError(f"{path}: the worker count changes ({sorted(widths)})")
    return FrontierLog(np.array([s for s, _ in kept], dtype=np.int64),
                       np.array([f for _, f in kept], dtype=np.int64))


def read_rollouts(folder: Path) -> dict[str, np.ndarray]:
    """Every progress.csv column of the run's rollout rows (those with an elapsed time; the
    validation rows have none), over its sessions, each session cut where the next one
    resumed; ``"session"`` is the session number of each row. NaN where a row lacks a value."""
    starts = session_starts(folder)
    rows: list[dict[str, float]] = []
    for path in sorted(Path(folder).glob("logs/session_*/progress.csv")):
        session = int(path.parent.name.rpartition("_")[2])
        cut = starts.get(session + 1, math.inf)
        with open(path, newline="") as fh:
            for raw in csv.DictReader(fh):
                row = {}
                for key, text in raw.items():
                    try:
                        row[key] = float(text) if text not in (None, "") else math.nan
                    except ValueError:
                        row[key] = math.nan
                steps = row.get("time/total_timesteps", math.nan)
                if not math.isfinite(row.get("time/time_elapsed", math.nan)) \
                        or not math.isfinite(steps) or steps > cut:
                    continue
                row["session"] = float(session)
                rows.append(row)
    rows.sort(key=lambda r: r["time/total_timesteps"])
    keys = sorted({k for r in rows for k in r if k is not None})
    return {k: np.array([r.get(k, math.nan) for r in rows], dtype=float) for k in keys}


@dataclass(frozen=True)
class CurriculumRun:
    """One archived curriculum run as this report reads it."""

    label: str  # "<arm> s<seed>"
    task: str  # the registered id it amounts to (LiftCylinder-v1 for v0 + the v1 physics)
    folder: Path
    schedule: dict[str, Any]  # window, threshold, step, span, plain_fraction
    frontier: FrontierLog
    rollouts: dict[str, np.ndarray]

    @property
    def workers(self) -> int:
        return int(self.frontier.frontiers.shape[1])

    @property
    def last_steps(self) -> int:
        return int(self.frontier.steps[-1])


def read_schedule(folder: Path) -> dict[str, Any]:
    """The run's curriculum schedule from its config.yaml (``resolved.start_states``)."""
    import yaml

    config = yaml.safe_load((Path(folder) / "config.yaml").read_text()) or {}
    start_states = (config.get("resolved") or {}).get("start_states") or {}
    schedule = dict(start_states.get("schedule") or {})
    if "window" not in schedule or "threshold" not in schedule:
        raise UsageError(f"{folder}/config.yaml has no curriculum schedule")
    schedule["every"] = start_states.get("every")
    return schedule


def read_run(folder: Path) -> CurriculumRun:
    folder = Path(folder)
    env_id, seed = run_identity(folder)
    env = env_id.split("/")[-1]
    trained = trained_env(folder) or {}
    task = registered_equivalent(env, dict(trained.get("env_kwargs") or {})) or env
    return CurriculumRun(f"{folder.parent.name} s{seed}", task, folder, read_schedule(folder),
                         read_frontier_log(folder), read_rollouts(folder))


def curriculum_folders(root: Path) -> list[Path]:
    """The archive's run folders with a frontier log, sorted by arm, seed and env folder."""
    found = [p.parent for p in Path(root).glob(f"*/*/s*/{FRONTIER_LOG}")]
    return sorted(found, key=lambda p: (p.parent.name, int(p.name[1:]), p.parent.parent.name))


def schedule_label(s: dict[str, Any]) -> str:
    """``every / step / span / window / threshold``; a staged schedule's step and span carry
    each stage's own after it, e.g. ``5 (2 below 25)``."""
    stages = sorted(s.get("stages") or (), key=lambda st: -int(st["below"]))
    step, span = str(s.get("step")), str(s.get("span"))
    for st in stages:
        step += f" ({st['step']} below {st['below']})"
        span += f" ({st['span']} below {st['below']})"
    return f"{s.get('every')} / {step} / {span} / {s.get('window')} / {s.get('threshold')}"


# ---------------------------------------------------------------------- frontier passage
def first_passage(log: FrontierLog, at: int, every_worker: bool = True) -> int | None:
    """The first step count at which every worker's frontier (``every_worker=False``: some
    worker's) is at or before ``at``."""
    reach = log.frontiers.max(axis=1) if every_worker else log.frontiers.min(axis=1)
    hit = np.flatnonzero(reach <= at)
    return int(log.steps[hit[0]]) if hit.size else None


def last_move(log: FrontierLog) -> int | None:
    """The step count of the last record in which some worker's frontier had changed."""
    changed = np.flatnonzero(np.any(np.diff(log.frontiers, axis=0) != 0, axis=1))
    return int(log.steps[changed[-1] + 1]) if changed.size else None


@dataclass(frozen=True)
class Dwell:
    """A stretch of records over which every worker sat at ``frontier``."""

    frontier: int
    start: int  # step count of its first record
    end: int  # step count of its last record
    success: float  # mean curriculum/success_rate of its rollouts (NaN: none logged)
    episodes_per_worker: float  # frontier episodes per worker over the stretch (state starts)
    left: bool  # whether a frontier moved after it


def state_starts_between(run: CurriculumRun, start: int, end: int) -> float:
    """State starts (summed over the workers) in the rollouts after ``start`` up to ``end``:
    the logged ``curriculum/state_starts`` is a per-session running sum."""
    r = run.rollouts
    steps, starts, session = (r.get("time/total_timesteps"), r.get("curriculum/state_starts"),
                              r.get("session"))
    if steps is None or starts is None:
        return math.nan
    total = 0.0
    for s in np.unique(session):
        mine = (session == s) & np.isfinite(starts)
        x, y = steps[mine], starts[mine]
        inside = (x > start) & (x <= end)
        if not inside.any():
            continue
        earlier = y[x <= start]
        base = float(earlier[-1]) if earlier.size else 0.0  # each session's sum starts at 0
        total += float(y[inside][-1]) - base
    return total


def dwells(run: CurriculumRun, below: int = DWELL_BELOW) -> list[Dwell]:
    """Every stretch over which all workers shared one frontier at or before ``below``."""
    log = run.frontier
    same = log.frontiers.min(axis=1) == log.frontiers.max(axis=1)
    value = log.frontiers[:, 0]
    out = []
    i = 0
    n = log.steps.size
    while i < n:
        if not (same[i] and value[i] <= below):
            i += 1
            continue
        j = i
        while j + 1 < n and same[j + 1] and value[j + 1] == value[i]:
            j += 1
        start, end = int(log.steps[i]), int(log.steps[j])
        r = run.rollouts
        rate = r.get("curriculum/success_rate")
        steps = r.get("time/total_timesteps")
        success = math.nan
        if rate is not None and steps is not None:
            inside = (steps >= start) & (steps <= end) & np.isfinite(rate)
            if inside.any():
                success = float(rate[inside].mean())
        episodes = state_starts_between(run, start, end) / run.workers
        out.append(Dwell(int(value[i]), start, end, success, episodes, j + 1 < n))
        i = j + 1
    return out


# ---------------------------------------------------------------------- matched steps
def binned_mean(steps: np.ndarray, values: np.ndarray, every: int,
                until: int) -> list[float]:
    """Mean of ``values`` over the rows in each bin (b * every, (b + 1) * every], for the
    bins up to ``until`` (NaN for a bin without a finite value)."""
    out = []
    for b in range(int(math.ceil(until / every))):
        inside = (steps > b * every) & (steps <= (b + 1) * every) & np.isfinite(values)
        out.append(float(values[inside].mean()) if inside.any() else math.nan)
    return out


def fmt_value(x: float) -> str:
    if not math.isfinite(x):
        return "-"
    if abs(x) >= 100:
        return f"{x:.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    if abs(x) >= 1:
        return f"{x:.2f}"
    return f"{x:.3f}"


# ---------------------------------------------------------------------- the move rule
def move_chance_curve(p: float, episodes: int, window: int = 20,
                      threshold: float = 0.5) -> np.ndarray:
    """P(the frontier has moved within k frontier episodes) for k = 0 .. ``episodes``, each
    episode a success with probability ``p`` independently, under StartStateCurriculum's
    rule: after each episode, once ``window`` are recorded, move if at least ``threshold``
    of the last ``window`` succeeded. Exact: a chain over the last ``window`` outcomes."""
    if not 0.0 <= p <= 1.0:
        raise UsageError(f"p must be in [0, 1], got {p}")
    if not 1 <= window <= 22:
        raise UsageError(f"window must be in [1, 22] for the exact chain, got {window}")
    need = math.ceil(threshold * window - 1e-9)  # mean >= threshold <=> count >= need
    size = 1 << window
    counts = np.zeros(size, dtype=np.int64)
    for bit in range(window):
        counts += (np.arange(size) >> bit) & 1
    moves = (counts >= need).astype(float)
    stays = 1.0 - moves
    prob = np.zeros(size)
    prob[0] = 1.0  # no outcome yet: the bits before the first episode read as failures
    half = size >> 1
    curve = np.zeros(episodes + 1)
    moved = 0.0
    for k in range(1, episodes + 1):
        kept = prob[:half] + prob[half:]  # the outcome leaving the window
        prob = np.empty(size)
        prob[0::2] = kept * (1.0 - p)
        prob[1::2] = kept * p
        if k >= window:
            moved += float(prob @ moves)
            prob *= stays
        curve[k] = moved
    return curve


def move_chance(p: float, episodes: int, window: int = 20, threshold: float = 0.5) -> float:
    """P(the frontier moves within ``episodes`` frontier episodes) (:func:`move_chance_curve`)."""
    return float(move_chance_curve(p, episodes, window, threshold)[episodes])


# ---------------------------------------------------------------------- throughput
@dataclass(frozen=True)
class Session:
    label: str
    session: int
    started: datetime
    steps: int
    wall_s: float
    curriculum: bool

    @property
    def rate(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else math.nan

    @property
    def ended(self) -> float:
        return self.started.timestamp() + self.wall_s


def archived_sessions(root: Path) -> list[Session]:
    """Every session of every archived run (``state.json``), in start order."""
    out = []
    for state in Path(root).glob("*/*/s*/state.json"):
        folder = state.parent
        data = json.loads(state.read_text())
        curriculum = (folder / FRONTIER_LOG).is_file()
        label = f"{folder.parent.name} s{folder.name[1:]}"
        for s in data.get("sessions") or []:
            try:
                started = datetime.fromisoformat(s["started_utc"])
                steps = int(s["end_timesteps"]) - int(s["start_timesteps"])
                wall = float(s["wall_clock_s"])
            except (KeyError, TypeError, ValueError):
                continue
            out.append(Session(label, int(s["session"]), started, steps, wall, curriculum))
    return sorted(out, key=lambda s: s.started)


def overlap_s(a: Session, b: Session) -> float:
    return max(0.0, min(a.ended, b.ended) - max(a.started.timestamp(), b.started.timestamp()))


def parse_plan(items: list[str]) -> list[tuple[str, int]]:
    plan = []
    for item in items:
        name, sep, steps = item.rpartition("=")
        try:
            n = int(float(steps))
        except ValueError:
            n = -1
        if not sep or not name or n <= 0:
            raise UsageError(f"--plan {item!r}: use NAME=STEPS with STEPS > 0")
        plan.append((name, n))
    return plan


# ---------------------------------------------------------------------- the report
def passage_table(runs: list[CurriculumRun]) -> list[str]:
    lines = ["## Frontier passage", "",
             "First step count at which every worker's frontier was at or before env step X "
             "(the reference episodes' steps; 0 is the reset), the last step count at which "
             "a frontier moved, and the workers' frontiers at the end.", "",
             "| run | env | schedule (every / step / span / window / threshold) | trained | "
             + " | ".join(f"all <= {x}" for x in PASSAGE_AT) + " | last move at | "
             "frontiers at the end |",
             "|---|---|---|---|" + "---|" * len(PASSAGE_AT) + "---|---|"]
    for run in runs:
        sched = schedule_label(run.schedule)
        cells = []
        for x in PASSAGE_AT:
            hit = first_passage(run.frontier, x)
            cells.append("-" if hit is None else fmt_steps(hit))
        moved = last_move(run.frontier)
        end = ", ".join(str(int(f)) for f in run.frontier.frontiers[-1])
        lines.append(f"| {run.label} | {run.task} | {sched} | {fmt_steps(run.last_steps)} | "
                     + " | ".join(cells) + f" | {'-' if moved is None else fmt_steps(moved)}"
                     f" | {end} |")
    lines += ["", "The same for the first worker to get there:", "",
              "| run | " + " | ".join(f"first <= {x}" for x in PASSAGE_AT) + " |",
              "|---|" + "---|" * len(PASSAGE_AT)]
    for run in runs:
        cells = []
        for x in PASSAGE_AT:
            hit = first_passage(run.frontier, x, every_worker=False)
            cells.append("-" if hit is None else fmt_steps(hit))
        lines.append(f"| {run.label} | " + " | ".join(cells) + " |")
    return lines + [""]


def dwell_table(runs: list[CurriculumRun]) -> list[str]:
    lines = [f"## Dwell at the last starts (every worker at one frontier <= {DWELL_BELOW})", "",
             "Success: the mean over the stretch's rollouts of the workers' success over "
             "their last `window` frontier episodes (curriculum/success_rate). Episodes: "
             "frontier episodes (state starts) per worker over the stretch. Move chance: "
             "`move_chance` at that success and that many episodes (independent episodes "
             "at a constant rate), per worker.", "",
             "| run | frontier | from | to | steps | success at the frontier | episodes per "
             "worker | moved after | move chance per worker at that rate |",
             "|---|---|---|---|---|---|---|---|---|"]
    for run in runs:
        s = run.schedule
        for d in dwells(run):
            chance = "-"
            if math.isfinite(d.success) and math.isfinite(d.episodes_per_worker) \
                    and d.frontier > 0:
                p = move_chance(d.success, int(round(d.episodes_per_worker)),
                                int(s["window"]), float(s["threshold"]))
                chance = f"{p:.3f}"
            lines.append(
                f"| {run.label} | {d.frontier} | {fmt_steps(d.start)} | {fmt_steps(d.end)} | "
                f"{fmt_steps(d.end - d.start)} | {fmt_value(d.success)} | "
                f"{fmt_value(d.episodes_per_worker)} | "
                f"{'yes' if d.left else 'no (run ends)'} | {chance} |")
    return lines + [""]


def matched_tables(runs: list[CurriculumRun], metrics: tuple[str, ...], every: int,
                   until: int) -> list[str]:
    lines = ["## Matched steps", "",
             f"Mean of the rollouts in each {fmt_steps(every)} steps (the row's steps are the "
             "bin's end; '-': the run has no rollout there).", ""]
    for metric in metrics:
        lines += [f"### {metric}", "", "| steps | " + " | ".join(r.label for r in runs) + " |",
                  "|---|" + "---|" * len(runs)]
        columns = []
        for run in runs:
            values = run.rollouts.get(metric)
            steps = run.rollouts.get("time/total_timesteps")
            if values is None or steps is None:
                columns.append([math.nan] * int(math.ceil(until / every)))
            else:
                columns.append(binned_mean(steps, values, every, until))
        for b in range(int(math.ceil(until / every))):
            lines.append(f"| {fmt_steps((b + 1) * every)} | "
                         + " | ".join(fmt_value(col[b]) for col in columns) + " |")
        lines.append("")
    return lines


def chance_table(window: int, threshold: float,
                 episodes: tuple[int, ...] = CHANCE_N) -> list[str]:
    lines = ["## The move rule by chance", "",
             f"P(the frontier moves within N frontier episodes) when each succeeds with "
             f"probability p independently; window {window}, threshold {threshold:g} "
             "(StartStateCurriculum's rule, exact).", "",
             "| p | " + " | ".join(f"N = {n}" for n in episodes) + " |",
             "|---|" + "---|" * len(episodes)]
    for p in CHANCE_P:
        curve = move_chance_curve(p, max(episodes), window, threshold)
        lines.append(f"| {p:g} | " + " | ".join(f"{curve[n]:.3f}" for n in episodes) + " |")
    return lines + [""]


def throughput_tables(root: Path, plan: list[tuple[str, int]]) -> list[str]:
    sessions = archived_sessions(root)
    lines = ["## Throughput", "",
             "Every archived session: env steps over wall-clock (validation and checkpoints "
             "included), and the archived sessions that ran beside it (minutes of overlap). "
             "Other work on the machine is not in the archive.", "",
             "| run | session | started (UTC) | steps | hours | steps/s | beside it |",
             "|---|---|---|---|---|---|---|"]
    for s in sessions:
        beside = [f"{o.label} #{o.session} ({overlap_s(s, o) / 60:.0f} min)"
                  for o in sessions if o is not s and overlap_s(s, o) > 0]
        lines.append(f"| {s.label} | {s.session} | {s.started:%Y-%m-%d %H:%M} | "
                     f"{fmt_steps(s.steps)} | {s.wall_s / 3600:.2f} | {s.rate:.0f} | "
                     f"{', '.join(beside) or 'none'} |")
    long = [s for s in sessions if s.curriculum and s.wall_s >= MIN_SESSION_S]
    rates = sorted(s.rate for s in long)
    pairs = [(a, b) for i, a in enumerate(long) for b in long[i + 1:]
             if overlap_s(a, b) >= SIDE_BY_SIDE_S]
    sums = sorted(a.rate + b.rate for a, b in pairs)
    if pairs:
        lines += ["", f"Two curriculum sessions side by side (at least "
                      f"{SIDE_BY_SIDE_S / 60:.0f} min of overlap): the sum of their session "
                      "rates, what the machine gave the two together.", "",
                  "| sessions | overlap | steps/s together |", "|---|---|---|"]
        for a, b in pairs:
            lines.append(f"| {a.label} #{a.session} + {b.label} #{b.session} | "
                         f"{overlap_s(a, b) / 60:.0f} min | {a.rate:.0f} + {b.rate:.0f} = "
                         f"{a.rate + b.rate:.0f} |")
    if rates:
        lo, mid, hi = rates[0], float(np.median(rates)), rates[-1]
        lines += ["", f"Curriculum sessions of at least {MIN_SESSION_S / 60:.0f} min: "
                      f"{len(rates)}, steps/s slowest {lo:.0f}, median {mid:.0f}, fastest "
                      f"{hi:.0f}.", ""]
        head = (f"| plan | env steps | hours at {lo:.0f} steps/s | at {mid:.0f} | at "
                f"{hi:.0f} |")
        rule = "|---|---|---|---|---|"
        if sums:
            head += f" two side by side: hours at {sums[0]:.0f} | at {sums[-1]:.0f} |"
            rule += "---|---|"
        lines += [head, rule]
        for name, steps in plan:
            row = (f"| {name} | {fmt_steps(steps)} | {steps / lo / 3600:.1f} | "
                   f"{steps / mid / 3600:.1f} | {steps / hi / 3600:.1f} |")
            if sums:
                row += f" {steps / sums[0] / 3600:.1f} | {steps / sums[-1] / 3600:.1f} |"
            lines.append(row)
    return lines + [""]


def report(runs: list[CurriculumRun], root: Path, metrics: tuple[str, ...], every: int,
           until: int | None, plan: list[tuple[str, int]],
           chance_n: tuple[int, ...] = CHANCE_N) -> str:
    until = until if until is not None else max(r.last_steps for r in runs)
    schedules = {(int(r.schedule["window"]), float(r.schedule["threshold"])) for r in runs}
    lines = passage_table(runs) + dwell_table(runs)
    lines += matched_tables(runs, metrics, every, until)
    for window, threshold in sorted(schedules):
        lines += chance_table(window, threshold, chance_n)
    lines += throughput_tables(root, plan)
    return "\n".join(lines).rstrip("\n") + "\n"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.lift_frontier",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*", metavar="RUN_FOLDER",
                    help="archived (or live) curriculum run folders; default: every archived "
                         "run with a frontier log")
    ap.add_argument("--root", default=str(ARCHIVE), help="the archive folder")
    ap.add_argument("--every", type=int, default=100_000, help="steps per matched-steps row")
    ap.add_argument("--until", type=int, default=None,
                    help="last step of the matched-steps tables (default: the longest run)")
    ap.add_argument("--metrics", nargs="+", default=list(DEFAULT_METRICS),
                    help="progress.csv columns of the matched-steps tables")
    ap.add_argument("--plan", nargs="+", default=list(DEFAULT_PLAN), metavar="NAME=STEPS",
                    help="step budgets to turn into hours at the logged rates")
    ap.add_argument("--chance-n", nargs="+", type=int, default=list(CHANCE_N), metavar="N",
                    help="frontier-episode counts of the move-rule table")
    ap.add_argument("--out", default=None, help="also write the report to this file")
    return ap


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if args.every <= 0 or (args.until is not None and args.until <= 0) \
            or min(args.chance_n) <= 0:
        raise UsageError("--every, --until and --chance-n must be positive")
    folders = [Path(p) for p in args.runs] or curriculum_folders(Path(args.root))
    if not folders:
        raise UsageError(f"no curriculum run (with {FRONTIER_LOG}) under {args.root}")
    runs = [read_run(f) for f in folders]
    text = report(runs, Path(args.root), tuple(args.metrics), args.every, args.until,
                  parse_plan(args.plan), tuple(args.chance_n))
    print(text, end="")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
