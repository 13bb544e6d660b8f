"""The metric-validity benchmark's statistics: AUC against hand counts, bootstrap, deciles."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "metric_validity.py"
_SPEC = importlib.util.spec_from_file_location("metric_validity", _PATH)
MV = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(MV)


def _pair_count_auc(score, label):
    """P(score of a positive > score of a negative), ties half: the definition, by pairs."""
    pos, neg = score[label], score[~label]
    wins = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return wins / (pos.size * neg.size)


def test_auc_extremes_and_ties():
    y = np.array([0, 0, 1, 1], bool)
    assert MV.auc(np.array([1.0, 2, 3, 4]), y) == 1.0
    assert MV.auc(np.array([4.0, 3, 2, 1]), y) == 0.0
    assert MV.auc(np.ones(4), y) == 0.5
    assert MV.auc(np.array([1.0, np.inf, -np.inf, 2]), y) == 0.25  # inf ranks like a number
    assert np.isnan(MV.auc(np.arange(3.0), np.ones(3, bool)))


@pytest.mark.parametrize("seed", range(5))
def test_auc_equals_the_pair_count(seed):
    rng = np.random.default_rng(seed)
    score = rng.integers(0, 6, 60).astype(float)  # many ties
    label = rng.random(60) < 0.4
    assert MV.auc(score, label) == pytest.approx(_pair_count_auc(score, label), abs=1e-12)


def test_bootstrap_interval_brackets_the_estimate_and_narrows_with_n():
    rng = np.random.default_rng(0)
    widths = []
    for n in (60, 600):
        label = rng.random(n) < 0.5
        score = label + rng.normal(0, 1.0, n)
        lo, hi = MV.bootstrap_auc(score, label, 400, np.random.default_rng(1))
        assert lo < MV.auc(score, label) < hi
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 2


def test_deciles_are_equal_count_success_rates():
    score = np.arange(100.0)
    label = score >= 70
    np.testing.assert_array_equal(MV.deciles(score, label), [0] * 7 + [1] * 3)


def test_lift_episodes_are_read_before_the_lift_and_at_lift_off():
    """Two Lift episodes of the benchmark's mix: the grasped moment is read in every episode
    the scripted reach closes on (its metrics come from the step before the wrist rises, so
    the object is still on the table: rise < lift-off height), lift-off only where lifted."""
    records = MV.run_lift_episodes("grasp_env/LiftPyramid-v0", 2, seed=0)
    assert [r["policy"] for r in records] == ["grip_perturbed", "grip_perturbed"]
    for r in records:
        assert "grasped" in r and set(MV.METRICS) - {"tension_ratio"} <= set(r["grasped"])
        assert ("lift_off" in r) == r["lifted"]
        assert not r["success"] or r["lifted"]
    assert MV.moments_of("grasp_env/LiftPyramid-v0") == ("grasped", "lift_off")
    assert MV.moments_of("grasp_env/GraspPyramid-v0") == ("pre_release", "hold_start")
    rows = MV.auc_table(records, boot=100, seed=0, moments=MV.LIFT_MOMENTS)
    assert {row["moment"] for row in rows} <= set(MV.LIFT_MOMENTS)
