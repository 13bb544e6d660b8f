"""benchmarks/reward_ablation.py: the arms' weights, the compare command, and a tiny real
run (train, resume, report, archive)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks import reward_ablation
from benchmarks.learning_curves import validation_curve
from grasp_env.tasks.hold import DEFAULT_WEIGHTS, REWARD_TERMS

ROOT = Path(__file__).resolve().parents[1]


def test_arms_switch_off_exactly_what_they_say():
    assert reward_ablation.weights_of("default") == DEFAULT_WEIGHTS
    assert DEFAULT_WEIGHTS["success"] == 0.0
    sparse = reward_ablation.weights_of("sparse")
    assert [t for t in REWARD_TERMS if sparse[t] != 0.0] == ["success"]
    hold = reward_ablation.weights_of("hold_only")
    assert {t for t in REWARD_TERMS if hold[t] != 0.0} == set(reward_ablation.HOLD_TERMS)
    for t in reward_ablation.ANALYTIC_TERMS:
        w = reward_ablation.weights_of(f"no_{t}")
        assert w[t] == 0.0 and all(w[u] == DEFAULT_WEIGHTS[u] for u in REWARD_TERMS if u != t)
    redesign = reward_ablation.weights_of("hold_effort")
    hold_terms = set(reward_ablation.HOLD_TERMS)
    assert {t for t in REWARD_TERMS if redesign[t] != 0.0} == hold_terms | {"effort"}
    margin = reward_ablation.weights_of("hold_margin")
    assert {t for t in REWARD_TERMS if margin[t] != 0.0} == hold_terms | {"margin"}
    assert margin["margin"] == DEFAULT_WEIGHTS["closure"] and DEFAULT_WEIGHTS["margin"] == 0.0
    swap = reward_ablation.weights_of("margin_for_closure")
    assert swap["closure"] == 0.0 and swap["margin"] == DEFAULT_WEIGHTS["closure"]
    assert all(swap[t] == DEFAULT_WEIGHTS[t]
               for t in REWARD_TERMS if t not in ("closure", "margin"))
    with pytest.raises(KeyError, match="nope"):
        reward_ablation.weights_of("nope")


def test_a_tiny_ablation_trains_resumes_and_reports(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    script = ["-m", "benchmarks.reward_ablation"]
    common = ["--env", "grasp_env/GraspPyramid-v0", "--arms", "sparse", "--seeds", "0",
              "--root", str(tmp_path)]
    tiny = ["--eval-freq", "64", "--n-envs", "1", "--hp", "n_steps=64", "--hp",
            "batch_size=32"]
    run = [sys.executable, *script, "run", *common, "--timesteps", "128", *tiny]
    out = subprocess.run(run, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    folder = tmp_path / "GraspPyramid-v0" / "sparse" / "s0"
    assert reward_ablation.finished(folder, 128)
    steps, rates = validation_curve(folder)
    assert list(steps) == [64, 128] and np.all((0 <= rates) & (rates <= 1))
    # a second call skips the finished run; a larger budget resumes it
    again = subprocess.run(run, env=env, capture_output=True, text=True, timeout=600)
    assert "done     sparse s0" in again.stdout
    more = subprocess.run([sys.executable, *script, "run", *common, "--timesteps", "192", *tiny],
                          env=env, capture_output=True, text=True, timeout=600)
    assert more.returncode == 0 and reward_ablation.finished(folder, 192), more.stdout + more.stderr
    assert list(validation_curve(folder)[0]) == [64, 128, 192]
    rep = subprocess.run([sys.executable, *script, "report", *common, "--timesteps", "192",
                          "--episodes", "2", "--plot", str(tmp_path / "c.png")], env=env,
                         capture_output=True, text=True, timeout=600)
    assert rep.returncode == 0, rep.stdout + rep.stderr
    assert "| sparse | 1/1 |" in rep.stdout and (tmp_path / "c.png").stat().st_size > 0
    # the archive keeps what the report reads and no model; the report reads it alike
    dest = tmp_path / "archive"
    arc = subprocess.run([sys.executable, *script, "archive", *common, "--timesteps", "192",
                          "--dest", str(dest)], env=env, capture_output=True, text=True,
                         timeout=600)
    assert arc.returncode == 0 and "archived 1 finished run(s)" in arc.stdout, arc.stdout
    kept = {p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file()}
    assert not [p for p in kept if p.endswith((".zip", ".pkl"))], kept
    assert "GraspPyramid-v0/sparse/s0/heldout_2/results.json" in kept
    common_arc = [*common[:-1], str(dest)]
    rep2 = subprocess.run([sys.executable, *script, "report", *common_arc, "--timesteps", "192",
                           "--episodes", "2"], env=env, capture_output=True, text=True,
                          timeout=600)
    assert rep2.returncode == 0, rep2.stdout + rep2.stderr
    row = [ln for ln in rep.stdout.splitlines() if ln.startswith("| sparse")]
    assert row == [ln for ln in rep2.stdout.splitlines() if ln.startswith("| sparse")]


def test_compare_names_a_bad_rate_list(capsys):
    with pytest.raises(SystemExit):
        reward_ablation.main(["compare", "default=87,x"])
    assert "ARM=R1,R2" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="nope"):
        reward_ablation.main(["compare", "a=1,2", "b=3,4", "--reference", "nope"])
    assert reward_ablation.main(["compare", "default=87,91,84", "hold_only=91,87,90"]) == 0
    assert "| hold_only | 3 | 89.3 | [84.2, 94.5] | +2.0 [-5.2, +9.2] |" in capsys.readouterr().out
