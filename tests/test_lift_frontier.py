"""benchmarks/lift_frontier.py on tiny synthetic run folders: the frontier log across a resume,
passage and dwell, the rollout rows a resume replaces, the move-rule chain against the
curriculum wrapper's own rule, the session overlaps and the command."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from collections import deque
from datetime import datetime, timedelta, timezone
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers_runs import write_progress

from benchmarks import lift_frontier
from grasp_env.wrappers.start_states import CurriculumSchedule, StartStateCurriculum

ROOT = Path(__file__).resolve().parents[1]
ENV = "grasp_env/LiftCylinder-v1"
COLUMNS = ("time/total_timesteps", "time/time_elapsed", "curriculum/frontier",
           "curriculum/success_rate", "curriculum/state_starts", "metrics/fingers_in_contact",
           "eval/success_rate")
T0 = datetime(2026, 1, 1, 12, 0, tzinfo=timezone.utc)


def write_session(run: Path, session: int, rows: list[dict]) -> None:
    write_progress(run, session, COLUMNS, rows)


def make_run(folder: Path, seed: int = 0, sessions: list[dict] | None = None) -> Path:
    """A curriculum run folder: config with a schedule, seed, state with ``sessions``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.yaml").write_text(
        f"train_config: {{env: {ENV}}}\n"
        f"resolved: {{env_id: {ENV}, seed: {seed}, env_kwargs: {{}}, start_states: "
        "{every: 5, schedule: {plain_fraction: 0.25, threshold: 0.5, window: 20, step: 5, "
        "span: 10}}}\n")
    (folder / "seed.txt").write_text(f"{seed}\n")
    (folder / "state.json").write_text(json.dumps({"sessions": sessions or [
        {"session": 0, "start_timesteps": 0, "end_timesteps": 0, "wall_clock_s": 1.0,
         "started_utc": T0.isoformat()}]}))
    return folder


def rollout(steps: int, elapsed: float, frontier: float, success: float, starts: float,
            fingers: float = 1.0) -> dict:
    return {"time/total_timesteps": steps, "time/time_elapsed": elapsed,
            "curriculum/frontier": frontier, "curriculum/success_rate": success,
            "curriculum/state_starts": starts, "metrics/fingers_in_contact": fingers}


def test_frontier_log_keeps_the_resumed_session_and_skips_a_cut_line(tmp_path):
    run = make_run(tmp_path / "r")
    lines = [{"timesteps": 100, "frontiers": [20, 20]}, {"timesteps": 200, "frontiers": [15, 20]},
             {"timesteps": 300, "frontiers": [10, 15]}]
    # killed after the 300 record; resumed from the checkpoint at 200
    text = "\n".join(json.dumps(x) for x in lines) + '\n{"timesteps": 3'
    text += "\n" + json.dumps({"timesteps": 250, "frontiers": [15, 15]})
    text += "\n" + json.dumps({"timesteps": 350, "frontiers": [10, 10]}) + "\n"
    (run / "start_states.jsonl").write_text(text)
    log = lift_frontier.read_frontier_log(run)
    assert list(log.steps) == [100, 200, 250, 350]
    assert log.frontiers.tolist() == [[20, 20], [15, 20], [15, 15], [10, 10]]
    assert lift_frontier.first_passage(log, 15) == 250
    assert lift_frontier.first_passage(log, 15, every_worker=False) == 200
    assert lift_frontier.first_passage(log, 5) is None
    assert lift_frontier.last_move(log) == 350
    with pytest.raises(lift_frontier.UsageError, match="start_states.jsonl"):
        lift_frontier.read_frontier_log(tmp_path)


def test_rollouts_of_a_session_past_the_resumed_checkpoint_are_dropped(tmp_path):
    run = make_run(tmp_path / "r", sessions=[{"session": 0, "start_timesteps": 0},
                                             {"session": 1, "start_timesteps": 200}])
    write_session(run, 0, [rollout(100, 10, 20, 0.5, 10), rollout(200, 20, 15, 0.5, 20),
                           {"time/total_timesteps": 200, "eval/success_rate": 0.0},
                           rollout(300, 30, 10, 0.9, 30)])
    write_session(run, 1, [rollout(300, 10, 10, 0.1, 12), rollout(400, 20, 10, 0.2, 25)])
    r = lift_frontier.read_rollouts(run)
    assert list(r["time/total_timesteps"]) == [100, 200, 300, 400]  # no validation row
    assert list(r["curriculum/success_rate"]) == [0.5, 0.5, 0.1, 0.2]
    assert list(r["session"]) == [0, 0, 1, 1]


def test_dwell_success_and_episodes_per_worker_across_a_resume(tmp_path):
    run = make_run(tmp_path / "arm" / "s0", sessions=[{"session": 0, "start_timesteps": 0},
                                                      {"session": 1, "start_timesteps": 300}])
    write_session(run, 0, [rollout(100, 1, 12, 0.4, 40), rollout(200, 2, 10, 0.3, 80),
                           rollout(300, 3, 10, 0.1, 120)])
    # a session's state_starts sum starts again at 0
    write_session(run, 1, [rollout(400, 1, 10, 0.2, 40), rollout(500, 2, 5, 0.0, 80)])
    records = [(100, [15, 10]), (200, [10, 10]), (300, [10, 10]), (400, [10, 10]),
               (500, [5, 5])]
    (run / "start_states.jsonl").write_text("".join(
        json.dumps({"timesteps": s, "frontiers": f}) + "\n" for s, f in records))
    r = lift_frontier.read_run(run)
    assert r.label == "arm s0" and r.task == "LiftCylinder-v1" and r.workers == 2
    assert r.schedule["window"] == 20 and r.schedule["every"] == 5
    d = lift_frontier.dwells(r)
    assert [(x.frontier, x.start, x.end, x.left) for x in d] == [(10, 200, 400, True),
                                                                  (5, 500, 500, False)]
    assert d[0].success == pytest.approx((0.3 + 0.1 + 0.2) / 3)
    # state starts after step 200 up to 400: logs/session_000 120 - 80, logs/session_001
    # 40 - 0; 2 workers
    assert d[0].episodes_per_worker == pytest.approx(40.0)
    assert lift_frontier.binned_mean(r.rollouts["time/total_timesteps"],
                                     r.rollouts["curriculum/success_rate"], 200, 500) == \
        pytest.approx([0.35, 0.15, 0.0])


def wrapper_rule_moves(outcomes: tuple[bool, ...], window: int, threshold: float) -> bool:
    """Whether StartStateCurriculum's own ``_record`` moves the frontier on ``outcomes``."""
    fake = SimpleNamespace(_results=deque(maxlen=window), frontier=50, moves=0,
                           schedule=CurriculumSchedule(window=window, threshold=threshold))
    for success in outcomes:
        StartStateCurriculum._record(fake, success)
        if fake.moves:
            return True
    return False


@pytest.mark.parametrize("window,threshold", [(4, 0.5), (3, 0.6), (5, 0.25)])
def test_move_chance_is_the_wrappers_rule_summed_over_every_outcome_sequence(window,
                                                                              threshold):
    p, n = 0.3, 9
    exact = 0.0
    for seq in itertools.product((False, True), repeat=n):
        if wrapper_rule_moves(seq, window, threshold):
            k = sum(seq)
            exact += p ** k * (1 - p) ** (n - k)
    assert lift_frontier.move_chance(p, n, window, threshold) == pytest.approx(exact, abs=1e-12)
    curve = lift_frontier.move_chance_curve(p, n, window, threshold)
    assert np.all(np.diff(curve) >= -1e-15) and curve[window - 1] == 0.0


def test_move_chance_edges():
    assert lift_frontier.move_chance(0.0, 100, 20, 0.5) == 0.0
    assert lift_frontier.move_chance(1.0, 20, 20, 0.5) == pytest.approx(1.0)
    assert lift_frontier.move_chance(1.0, 19, 20, 0.5) == 0.0  # the record is not full yet
    # one full window: the binomial tail
    from scipy.stats import binom
    assert lift_frontier.move_chance(0.3, 20, 20, 0.5) == pytest.approx(binom.sf(9, 20, 0.3))
    with pytest.raises(lift_frontier.UsageError, match="window"):
        lift_frontier.move_chance(0.5, 10, 30, 0.5)


def test_sessions_overlap_and_the_plan(tmp_path):
    a = lift_frontier.Session("a s0", 0, T0, 3600, 3600.0, True)
    b = lift_frontier.Session("b s0", 0, T0 + timedelta(minutes=30), 100, 3600.0, True)
    assert lift_frontier.overlap_s(a, b) == pytest.approx(1800.0) and a.rate == 1.0
    root = tmp_path / "archive"
    for seed, (start, wall) in enumerate(((0, 3600.0), (20, 7200.0))):
        run = make_run(root / "Lift" / "default" / f"s{seed}", seed, sessions=[
            {"session": 0, "start_timesteps": 0, "end_timesteps": 720_000,
             "wall_clock_s": wall, "started_utc": (T0 + timedelta(minutes=start)).isoformat()}])
        (run / "start_states.jsonl").write_text('{"timesteps": 1, "frontiers": [5]}\n')
    text = "\n".join(lift_frontier.throughput_tables(root, [("x", 3_600_000)]))
    # 200 and 100 steps/s, 40 min side by side: 300 together
    assert "| default s0 #0 + default s1 #0 | 40 min | 200 + 100 = 300 |" in text
    assert "| x | 3.60 M | 10.0 | 6.7 | 5.0 | 3.3 | 3.3 |" in text
    assert lift_frontier.parse_plan(["x=1e6", "a=b=20"]) == [("x", 1_000_000), ("a=b", 20)]
    with pytest.raises(lift_frontier.UsageError, match="NAME=STEPS"):
        lift_frontier.parse_plan(["nothing"])


def test_command_on_an_archive(tmp_path):
    root = tmp_path / "archive"
    for seed, final in ((0, 0), (1, 5)):
        run = make_run(root / "LiftCylinder-v1" / "default" / f"s{seed}", seed, sessions=[
            {"session": 0, "start_timesteps": 0, "end_timesteps": 200_000,
             "wall_clock_s": 1000.0 * (seed + 1),
             "started_utc": (T0 + timedelta(minutes=10 * seed)).isoformat()}])
        write_session(run, 0, [rollout(100_000, 500, 10, 0.3, 100),
                               rollout(200_000, 1000, final, 0.2, 200)])
        (run / "start_states.jsonl").write_text(
            json.dumps({"timesteps": 100_000, "frontiers": [10, 10]}) + "\n"
            + json.dumps({"timesteps": 200_000, "frontiers": [final, final]}) + "\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = tmp_path / "frontier.md"
    done = subprocess.run([sys.executable, "-m", "benchmarks.lift_frontier", "--root", str(root),
                           "--plan", "ten=2000000", "--chance-n", "20", "30", "--out", str(out)],
                          env=env, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert out.read_text() == done.stdout
    text = done.stdout
    assert "| default s0 | LiftCylinder-v1 | 5 / 5 / 10 / 20 / 0.5 | 200 k |" in text
    assert "| default s1 | 10 | 100 k | 100 k | 0 k | 0.300 |" in text
    # 200 k steps in 1000 s and 2000 s: 200 and 100 steps/s; 2 M steps at each
    # 16.7 min of overlap: not side by side (30 min), so no pair column
    assert "| ten | 2.00 M | 5.6 | 3.7 | 2.8 |\n" in text and "side by side" not in text
    assert "| 0.5 | 0.588 |" in text  # P(Bin(20, 0.5) >= 10) for N = 20
    assert "default s1 #0 (7 min)" in text  # 10 min apart, the first lasts 16.7 min
    bad = subprocess.run([sys.executable, "-m", "benchmarks.lift_frontier", "--root",
                          str(tmp_path / "none")], env=env, cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert bad.returncode == 2 and "no curriculum run" in bad.stderr


def test_schedule_label_names_each_stage():
    plain = {"every": 5, "step": 5, "span": 10, "window": 20, "threshold": 0.5}
    assert lift_frontier.schedule_label(plain) == "5 / 5 / 10 / 20 / 0.5"
    staged = dict(plain, every=2, stages=[{"below": 10, "step": 1, "span": 4},
                                          {"below": 25, "step": 2, "span": 6}])
    assert lift_frontier.schedule_label(staged) == (
        "2 / 5 (2 below 25) (1 below 10) / 10 (6 below 25) (4 below 10) / 20 / 0.5")
