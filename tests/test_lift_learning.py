"""benchmarks/lift_learning.py on a tiny synthetic archive: steps and wall-clock to a level,
resumed sessions, seed-level means, the Welch difference (between the reward ablation's arms
only, or those named), the trust-region flag, archiving and the ``report`` command."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers_runs import write_progress

import grasp_env
from benchmarks import lift_learning
from benchmarks.learning_curves import validation_timeline
from eval.stats import success_summary

ROOT = Path(__file__).resolve().parents[1]
ENV = "grasp_env/LiftCylinder-v0"
COLUMNS = ("time/total_timesteps", "time/time_elapsed", "eval/success_rate",
           "train/approx_kl", "train/clip_fraction")


def write_session(run: Path, session: int, rollouts: list[tuple[int, float]],
                  evals: list[tuple[int, float]], kl: float = 0.02, clip: float = 0.1) -> None:
    """One session's progress.csv: rollout rows (steps, elapsed s) with PPO statistics, and
    validation rows (steps, success) without an elapsed time, as SB3 logs them."""
    rows = [{"time/total_timesteps": s, "time/time_elapsed": e, "train/approx_kl": kl,
             "train/clip_fraction": clip} for s, e in rollouts]
    rows += [{"time/total_timesteps": s, "eval/success_rate": r} for s, r in evals]
    rows.sort(key=lambda r: r["time/total_timesteps"])
    write_progress(run, session, COLUMNS, rows)


def make_run(folder: Path, seed: int, evals: list[tuple[int, float]], kl: float = 0.02,
             clip: float = 0.1, held_out: float | None = None, episodes: int = 200) -> Path:
    """A one-session run folder (or archive folder): a rollout row every 50 k steps at
    100 s per 50 k, validation at ``evals``; held-out results if ``held_out`` is given."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.yaml").write_text(
        f"train_config: {{env: {ENV}}}\nresolved: {{env_id: {ENV}, seed: {seed}, "
        "env_kwargs: {timestep: 0.004, frame_skip: 10}}\n")
    (folder / "seed.txt").write_text(f"{seed}\n")
    last = max(s for s, _ in evals)
    (folder / "state.json").write_text(json.dumps(
        {"num_timesteps": last, "best_timesteps": last,
         "sessions": [{"session": 0, "start_timesteps": 0}]}))
    write_session(folder, 0, [(s, s / 500) for s in range(50_000, last + 1, 50_000)], evals,
                  kl, clip)
    if held_out is not None:
        k = round(held_out * episodes)
        out = folder / f"heldout_{episodes}" / "results.json"
        out.parent.mkdir(parents=True)
        out.write_text(json.dumps({
            "summary": {"episodes": episodes,
                        "success": success_summary([True] * k + [False] * (episodes - k))},
            "training": {"model_timesteps": last}}))
    return folder


def test_steps_and_wall_clock_to_a_level_and_the_best_point_otherwise(tmp_path):
    run = make_run(tmp_path / "a", 0, [(100_000, 0.2), (200_000, 0.6), (300_000, 0.9)])
    summary = lift_learning.summarise_run(run)
    # the validation rows carry no elapsed time: it is read between the rollout rows
    assert summary.level(0.5) == (200_000, pytest.approx(400.0))
    assert summary.level(0.8) == (300_000, pytest.approx(600.0))
    assert summary.level(0.95) is None
    assert lift_learning.fmt_level(summary, 0.95) == "not reached, best 90 % at 300 k"
    # trapezoids from (0, 0): 10 k + 40 k + 75 k over 300 k steps
    assert summary.mean_validation() == pytest.approx(125 / 300)
    early = lift_learning.summarise_run(run, budget=200_000)
    assert early.level(0.8) is None and early.mean_validation() == pytest.approx(50 / 200)
    assert lift_learning.summarise_run(run, budget=400_000).mean_validation() is None


def test_a_resumed_session_replaces_the_points_it_trained_again(tmp_path):
    """The run's first training validated up to 300 k but was killed after its 200 k
    checkpoint; the resumed training started from 200 k: its own 300 k point counts, and its
    clock starts where the first one's stopped (the lost compute is still wall-clock)."""
    run = make_run(tmp_path / "r", 0, [(100_000, 0.1), (200_000, 0.3), (300_000, 0.9)])
    (run / "state.json").write_text(json.dumps(
        {"sessions": [{"session": 0, "start_timesteps": 0},
                      {"session": 1, "start_timesteps": 200_000}]}))
    write_session(run, 1, [(250_000, 100.0), (300_000, 200.0), (350_000, 300.0),
                           (400_000, 400.0)], [(300_000, 0.4), (400_000, 0.7)])
    t = validation_timeline(run)
    assert list(t.steps) == [100_000, 200_000, 300_000, 400_000]
    assert list(t.rates) == [0.1, 0.3, 0.4, 0.7]
    assert t.wall_s == pytest.approx([200.0, 400.0, 600.0 + 200.0, 600.0 + 400.0])


REFERENCE = lift_learning.REFERENCE_ARM  # staged_no_analytic


def test_seed_means_welch_difference_and_trust_flag_in_the_report(tmp_path):
    root = tmp_path / "archive"
    for seed, rate in enumerate((0.80, 0.85, 0.90)):
        make_run(lift_learning.archive_folder(root, ENV, "staged", seed), seed,
                 [(100_000, 0.5), (200_000, rate)], held_out=rate)
    for seed in range(3):
        make_run(lift_learning.archive_folder(root, ENV, REFERENCE, seed), seed,
                 [(100_000, 0.2), (200_000, 0.7)], held_out=0.70,
                 kl=0.1 if seed == 2 else 0.02)
    runs = lift_learning.archived_runs(root)
    assert [(r.arm, r.seed) for r in runs] == [("staged", 0), ("staged", 1), ("staged", 2),
                                               (REFERENCE, 0), (REFERENCE, 1),
                                               (REFERENCE, 2)]
    assert [r.trust_outside() for r in runs] == [False, False, False, False, False, True]
    assert runs[5].trust.kl_median == pytest.approx(0.1)
    text = lift_learning.report_markdown(runs)
    shaped = next(ln for ln in text.splitlines() if ln.startswith("| staged | 3 |"))
    assert "| timestep=0.004, frame_skip=10 (= LiftCylinder-v1) |" in shaped
    # mean 85, sd 5: half width t(0.975, 2) * 5 / sqrt(3) = 12.42; the reference has no spread
    half = 4.302652729911275 * 5 / np.sqrt(3)
    assert f"85.0 % [{85 - half:.1f}, {85 + half:.1f}] (3 seeds)" in shaped
    assert f"+15.0 [{15 - half:+.1f}, {15 + half:+.1f}]" in shaped
    assert "| 3/3, median 100 k | 3/3, median 200 k |" in shaped
    reference = next(ln for ln in text.splitlines() if ln.startswith(f"| {REFERENCE} | 3 |"))
    assert reference.endswith("| 2/3 |") and "0/3" in reference  # never reached 80 %
    assert "0.100 / 0.10 **outside**" in text
    assert text.count("**outside**") == 1
    assert "not archived" not in text and "`-` for" not in text  # no arm outside the ablation


def _arm_row(text: str, arm: str) -> list[str]:
    """The cells of ``arm``'s row in the per-arm table (its second cell: the run count)."""
    rows = ([c.strip() for c in ln.strip("|").split("|")] for ln in text.splitlines()
            if ln.startswith(f"| {arm} | "))
    return next(r for r in rows if r[1].isdigit())


def test_only_the_reward_ablations_arms_are_compared_with_its_reference(tmp_path):
    """An arm of another config (here ``default``, the old config's shipped reward) gets no
    Welch difference to the ablation's reference, with the reason in the caption; an arm of
    the ablation does. ``--reference`` outside the ablation compares every arm;
    ``--compare`` names the arms."""
    root = tmp_path / "archive"
    for arm, rates in (("staged", (0.8, 0.9)), ("staged_sparse", (0.1, 0.2)),
                       ("default", (0.5, 0.7)), (REFERENCE, (0.6, 0.6))):
        for seed, rate in enumerate(rates):
            make_run(lift_learning.archive_folder(root, ENV, arm, seed), seed,
                     [(100_000, rate)], held_out=rate)
    runs = lift_learning.archived_runs(root)
    text = lift_learning.report_markdown(runs)
    held, valid = 6, 8  # the Welch columns (held-out, mean validation)
    assert _arm_row(text, "staged")[held].startswith("+25.0 [")
    assert _arm_row(text, "staged_sparse")[held].startswith("-45.0 [")
    # mean validation: from 0 at step 0 to the one point, half its rate
    assert _arm_row(text, "staged_sparse")[valid].startswith("-22.5 [")
    assert _arm_row(text, "default")[held] == _arm_row(text, "default")[valid] == "-"
    assert _arm_row(text, REFERENCE)[held] == "-"
    caption = next(ln for ln in text.splitlines() if ln.startswith("Per arm"))
    assert "`staged`, `staged_gate_load_margin`, `staged_gate_contacts`, `staged_sparse`" in (
        caption)
    assert "`-` for `default`: trained on another config" in caption
    # a reference outside the ablation: every arm is compared with it
    other = lift_learning.report_markdown(runs, reference="default")
    assert _arm_row(other, REFERENCE)[held].startswith("+0.0 [")  # 60, 60 against 50, 70
    assert _arm_row(other, "staged")[held].startswith("+25.0 [")
    assert "`-` for" not in other
    # named arms only
    named = lift_learning.report_markdown(runs, reference="default", compared=["staged"])
    assert _arm_row(named, "staged")[held].startswith("+25.0 [")
    assert _arm_row(named, "staged_sparse")[held] == "-"
    assert "`-` for `staged_no_analytic`, `staged_sparse`: not in --compare" in named
    # the reference not archived: said, and no difference anywhere
    alone = lift_learning.report_markdown([r for r in runs if r.arm != REFERENCE])
    assert f"`{REFERENCE}` is not archived." in alone
    assert _arm_row(alone, "staged")[held] == "-"


def test_archive_keeps_no_model_and_replaces_what_grew(tmp_path):
    run = make_run(tmp_path / "runs" / "x_s4", 4, [(100_000, 0.0)])
    for big in ("best_model.zip", "best_vecnormalize.pkl", "checkpoints/model_100000_steps.zip",
                "start_states.pkl"):
        (run / big).parent.mkdir(parents=True, exist_ok=True)
        (run / big).write_bytes(b"model")
    (run / "start_states.jsonl").write_text('{"frontier": [40, 40, 40, 40]}\n')
    root = tmp_path / "archive"
    dest = lift_learning.archive_run(run, "curriculum", root)
    assert dest == root / "LiftCylinder-v0" / "curriculum" / "s4"
    kept = {p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file()}
    assert kept == {"config.yaml", "seed.txt", "state.json", "logs/session_000/progress.csv",
                    "start_states.jsonl"}
    write_session(run, 0, [(50_000, 100.0), (100_000, 200.0), (150_000, 300.0)],
                  [(100_000, 0.0), (150_000, 0.25)])
    lift_learning.archive_run(run, "curriculum", root)
    assert list(validation_timeline(dest).rates) == [0.0, 0.25]
    with pytest.raises(lift_learning.UsageError, match="--arm"):
        lift_learning.archive_run(run, "../up", root)


def test_held_out_evaluates_the_best_model_on_the_run_env(tmp_path):
    run = make_run(tmp_path / "run", 0, [(100_000, 0.0)])
    cmd = lift_learning.held_out_command(run, tmp_path / "out", 200, 0)
    assert cmd[cmd.index("--env") + 1] == ENV and cmd[cmd.index("--model") + 1] == "best"
    kwargs = [cmd[i + 1] for i, c in enumerate(cmd) if c == "--env-kwargs"]
    assert kwargs == ["timestep=0.004", "frame_skip=10"]


def test_report_command_rebuilds_the_tables_from_the_archive(tmp_path):
    root = tmp_path / "archive"
    for arm, offset in ((REFERENCE, 0.0), ("staged_gate_contacts", 0.2), ("default", 0.3)):
        for seed in range(2):
            make_run(lift_learning.archive_folder(root, ENV, arm, seed), seed,
                     [(100_000, 0.1 * seed), (200_000, 0.6)],
                     held_out=0.5 + 0.1 * seed + offset)
    out = tmp_path / "report.md"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "benchmarks.lift_learning", "report",
                           "--root", str(root), "--out", str(out)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert out.read_text() == done.stdout
    assert f"| {REFERENCE} | s1 | 200 k (0.11 h) |" in done.stdout
    assert "55.0 % [" in done.stdout  # the two seeds' held-out mean
    assert f"| minus {REFERENCE} |" in done.stdout
    assert _arm_row(done.stdout, "staged_gate_contacts")[6].startswith("+20.0 [")
    assert _arm_row(done.stdout, "default")[6] == "-"
    picked = subprocess.run([sys.executable, "-m", "benchmarks.lift_learning", "report",
                             "--root", str(root), "--reference", "default", "--compare",
                             REFERENCE], env=env, cwd=ROOT, capture_output=True, text=True,
                            timeout=300)
    assert picked.returncode == 0, picked.stdout + picked.stderr
    assert _arm_row(picked.stdout, REFERENCE)[6].startswith("-30.0 [")
    assert _arm_row(picked.stdout, "staged_gate_contacts")[6] == "-"
    empty = subprocess.run([sys.executable, "-m", "benchmarks.lift_learning", "report",
                            "--root", str(tmp_path / "none")], env=env, cwd=ROOT,
                           capture_output=True, text=True, timeout=300)
    assert empty.returncode == 2 and "no archived run" in empty.stderr


def test_a_run_on_v0_with_the_v1_physics_is_named_as_the_v1_id():
    physics = dict(grasp_env.LIFT_V1_PHYSICS)
    assert lift_learning.registered_equivalent("LiftCylinder-v0", physics) == "LiftCylinder-v1"
    assert lift_learning.registered_equivalent("LiftPyramid-v0", physics) == "LiftPyramid-v1"
    assert lift_learning.registered_equivalent("LiftCylinder-v0", {}) is None
    assert lift_learning.registered_equivalent(
        "LiftCylinder-v0", {**physics, "frame_skip": 8}) is None
    # the hold tasks' v1 physics is not the lift tasks'
    hold_v1 = dict(grasp_env.V1_PHYSICS)
    assert lift_learning.registered_equivalent("LiftCylinder-v0", hold_v1) is None


def test_runs_on_v0_with_the_v1_physics_and_runs_on_the_v1_id_share_one_section(tmp_path):
    root = tmp_path / "archive"
    make_run(lift_learning.archive_folder(root, ENV, "default", 0), 0, [(100_000, 0.6)])
    on_v1 = make_run(lift_learning.archive_folder(root, "grasp_env/LiftCylinder-v1", "default",
                                                  2), 2, [(100_000, 0.0)])
    (on_v1 / "config.yaml").write_text(
        "train_config: {env: grasp_env/LiftCylinder-v1}\n"
        "resolved: {env_id: grasp_env/LiftCylinder-v1, seed: 2, env_kwargs: {}}\n")
    plain_v0 = make_run(lift_learning.archive_folder(root, ENV, "bc", 0), 0, [(100_000, 0.9)])
    (plain_v0 / "config.yaml").write_text(
        f"train_config: {{env: {ENV}}}\nresolved: {{env_id: {ENV}, seed: 0, env_kwargs: {{}}}}\n")
    runs = lift_learning.archived_runs(root)
    assert [(r.task, r.arm, r.seed) for r in runs] == [
        ("LiftCylinder-v0", "bc", 0), ("LiftCylinder-v1", "default", 0),
        ("LiftCylinder-v1", "default", 2)]
    text = lift_learning.report_markdown(runs)
    assert "## LiftCylinder-v1: 2 run(s)" in text and "## LiftCylinder-v0: 1 run(s)" in text
    assert "| default | 2 |" in text
    kept = lift_learning.archived_runs(root, envs=["grasp_env/LiftCylinder-v1"])
    assert [(r.arm, r.seed) for r in kept] == [("default", 0), ("default", 2)]


def _held_out_model(folder: Path, model_file: str, model_timesteps: int) -> None:
    path = folder / "heldout_200" / "results.json"
    results = json.loads(path.read_text())
    results["training"].update(model_file=f"runs/x/{model_file}", model_timesteps=model_timesteps)
    path.write_text(json.dumps(results))


def test_held_out_note_asks_again_only_for_a_stale_model(tmp_path):
    """A best model that is no longer the best, or a final model of a run that trained on,
    reads "evaluate again"; the current final model (the hold baselines ship it) reads
    "final model"."""
    run = make_run(tmp_path / "ppo" / "s0", 0, [(100_000, 0.5), (200_000, 0.9)], held_out=0.9)
    cell = lambda: lift_learning.fmt_held_out(lift_learning.summarise_run(run))  # noqa: E731
    assert cell().endswith("(200 ep.)")  # the best model, still the best: no note
    _held_out_model(run, "final_model.zip", 200_000)
    assert cell().endswith(", final model")
    _held_out_model(run, "final_model.zip", 100_000)
    assert cell().endswith(", final model of 100 k: the run is now at 200 k, evaluate again")
    _held_out_model(run, "best_model.zip", 100_000)
    assert cell().endswith("model of 100 k: the best is now 200 k, evaluate again")
