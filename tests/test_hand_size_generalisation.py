"""Tests of the hand-size generalisation table script: merged cells and the row of a run
trained across hand sizes (evaluated on zero-width ranges, so it observes each hand)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from benchmarks import hand_size_generalisation as generalisation
from grasp_env.envs.hand_sizes import REFERENCE_HANDS
from run_tools.argparse_bridge import parse_key_values

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from test_train_cli import run_module  # noqa: E402  (shared subprocess helper)

ENV = "grasp_env/GraspCylinder-v0"
RANGES = ["hand_length_range=[0.159,0.205]", "hand_breadth_range=[0.069,0.095]"]


def _cell(hand_length: float, n: int, agent: str = "PPO") -> dict:
    return {"env": ENV, "agent": agent, "hand_length": hand_length, "hand_breadth": 0.085,
            "success": {"n": n, "rate": 0.5, "ci95": [0.2, 0.8]}}


def test_save_cell_merges_with_what_another_run_wrote(tmp_path: Path) -> None:
    results = tmp_path / "results.json"
    generalisation.save_cell(results, _cell(0.19, 10), generalisation.MANIFEST)
    # another run writes its own cell in between: it is kept
    generalisation.save_cell(results, _cell(0.205, 10, "scripted"), generalisation.MANIFEST)
    rows = generalisation.save_cell(results, _cell(0.19, 20), generalisation.MANIFEST)
    assert json.loads(results.read_text())["cells"] == rows
    assert sorted((r["agent"], r["hand_length"], r["success"]["n"]) for r in rows) == [
        ("PPO", 0.19, 20), ("scripted", 0.205, 10)]
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]  # no temporary left


def test_a_policy_that_observes_the_hand_gets_the_hand_as_a_zero_width_range() -> None:
    hand = REFERENCE_HANDS[-1]
    run = {"env": ENV, "hand_size_observed": True, "env_kwargs": {"object_kind": "any"}}
    kwargs = generalisation.hand_env_kwargs(run, hand.hand_length, hand.hand_breadth)
    assert kwargs[0] == 'object_kind="any"'
    fixed = generalisation.hand_env_kwargs({"env": ENV}, hand.hand_length, hand.hand_breadth)
    assert fixed == [f"hand_length={hand.hand_length}", f"hand_breadth={hand.hand_breadth}"]
    # the zero-width env: the block equals the hand and the episode is the fixed env's
    observed = gym.make(ENV, **parse_key_values(kwargs[1:], "--env-kwargs"))
    plain = gym.make(ENV, **parse_key_values(fixed, "--env-kwargs"))
    for seed in (0, 7):
        obs, _ = observed.reset(seed=seed)
        ref, _ = plain.reset(seed=seed)
        assert np.allclose(obs[-2:], [hand.hand_length, hand.hand_breadth])
        assert np.array_equal(obs[:-2], ref)
        action = observed.action_space.sample()
        assert np.array_equal(observed.step(action)[0][:-2], plain.step(action)[0])


def test_a_run_without_hand_ranges_is_refused(tmp_path: Path) -> None:
    (tmp_path / "config.yaml").write_text(
        "resolved:\n  env_id: grasp_env/GraspCylinder-v0\n  env_kwargs: {}\n")
    with pytest.raises(ValueError, match="hand_length_range"):
        generalisation.run_trained_across_sizes(tmp_path, "x")


def test_a_tiny_run_trained_across_sizes_becomes_a_row(tmp_path: Path) -> None:
    run = tmp_path / "run"
    ranges = [a for kv in RANGES for a in ("--env-kwargs", kv)]
    proc = run_module("train", "--env", ENV, *ranges, "--timesteps", "128", "--n-envs", "1",
                      "--hp", "n_steps=64", "--hp", "batch_size=32", "--eval-freq", "64",
                      "--eval-episodes", "1", "--run-dir", str(run), "--no-progress-bar",
                      "--verbose", "0")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "table"
    generalisation.main(["--trained-across-sizes", str(run), "--label", "PPO (randomised)",
                         "--episodes", "2", "--out", str(out)])
    rows = json.loads((out / "results.json").read_text())["cells"]
    assert sorted(r["hand_length"] for r in rows) == [h.hand_length for h in REFERENCE_HANDS]
    assert {(r["env"], r["agent"], r["success"]["n"]) for r in rows} == {
        (ENV, "PPO (randomised)", 2)}
    assert "| GraspCylinder-v0 | PPO (randomised) | 2 |" in (out / "table.md").read_text()
    assert (out / "success_vs_hand_length.png").stat().st_size > 0


def test_a_row_measured_at_two_counts_names_each_cells_count() -> None:
    mixed = generalisation.table([_cell(0.159, 200), _cell(0.19, 100)])
    assert "| GraspCylinder-v0 | PPO | 100/200 | 50.0 % [20.0, 80.0] (200 ep.) | " \
           "50.0 % [20.0, 80.0] (100 ep.) |" in mixed
    assert "ep.)" not in generalisation.table([_cell(0.159, 200), _cell(0.19, 200)])


def test_hands_are_chosen_by_their_length_in_mm() -> None:
    assert generalisation.reference_hands(None) == REFERENCE_HANDS
    assert generalisation.reference_hands([205, 159.0]) == (REFERENCE_HANDS[0],
                                                            REFERENCE_HANDS[-1])
    with pytest.raises(ValueError, match="180"):
        generalisation.reference_hands([180])
