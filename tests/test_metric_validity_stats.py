"""The metric-validity benchmark's statistics: AUC against hand counts, bootstrap, deciles."""

import numpy as np
import pytest

from benchmarks import metric_validity


def _pair_count_auc(score, label):
    """P(score of a positive > score of a negative), ties half: the definition, by pairs."""
    pos, neg = score[label], score[~label]
    wins = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return wins / (pos.size * neg.size)


def test_auc_extremes_and_ties():
    y = np.array([0, 0, 1, 1], bool)
    assert metric_validity.auc(np.array([1.0, 2, 3, 4]), y) == 1.0
    assert metric_validity.auc(np.array([4.0, 3, 2, 1]), y) == 0.0
    assert metric_validity.auc(np.ones(4), y) == 0.5
    # inf ranks like a number
    assert metric_validity.auc(np.array([1.0, np.inf, -np.inf, 2]), y) == 0.25
    assert np.isnan(metric_validity.auc(np.arange(3.0), np.ones(3, bool)))


@pytest.mark.parametrize("seed", range(5))
def test_auc_equals_the_pair_count(seed):
    rng = np.random.default_rng(seed)
    score = rng.integers(0, 6, 60).astype(float)  # many ties
    label = rng.random(60) < 0.4
    want = _pair_count_auc(score, label)
    assert metric_validity.auc(score, label) == pytest.approx(want, abs=1e-12)


def test_bootstrap_interval_brackets_the_estimate_and_narrows_with_n():
    rng = np.random.default_rng(0)
    widths = []
    for n in (60, 600):
        label = rng.random(n) < 0.5
        score = label + rng.normal(0, 1.0, n)
        lo, hi = metric_validity.bootstrap_auc(score, label, 400, np.random.default_rng(1))
        assert lo < metric_validity.auc(score, label) < hi
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 2


def test_deciles_are_equal_count_success_rates():
    score = np.arange(100.0)
    label = score >= 70
    np.testing.assert_array_equal(metric_validity.deciles(score, label), [0] * 7 + [1] * 3)


def test_lift_episodes_are_read_before_the_lift_and_at_lift_off():
    """Two Lift episodes of the benchmark's mix: the grasped moment is read in every episode
    the scripted reach closes on (its metrics come from the step before the wrist rises, so
    the object is still on the table: rise < lift-off height), lift-off only where lifted."""
    records = metric_validity.run_lift_episodes("grasp_env/LiftPyramid-v0", 2, seed=0)
    assert [r["policy"] for r in records] == ["grip_perturbed", "grip_perturbed"]
    for r in records:
        assert "grasped" in r
        assert set(metric_validity.STEP_METRICS) - {"tension_ratio"} <= set(r["grasped"])
        assert ("lift_off" in r) == r["lifted"]
        assert not r["success"] or r["lifted"]
    assert metric_validity.moments_of("grasp_env/LiftPyramid-v0") == ("lift_start", "wrist_up",
                                                                     "lift_off", "grasped")
    assert metric_validity.moments_of("grasp_env/GraspPyramid-v0") == ("pre_release", "hold_start")
    rows = metric_validity.auc_table(records, boot=100, seed=0,
                                     moments=metric_validity.LIFT_MOMENTS)
    assert {row["moment"] for row in rows} <= set(metric_validity.LIFT_MOMENTS)


def _lp(positions, normals, fn, mu, weight, com=(0.0, 0.0, 0.0)):
    """``lp_utilisation`` of contacts with one normal force ``fn`` and friction ``mu``."""
    positions, normals = np.asarray(positions, float), np.asarray(normals, float)
    k = len(positions)
    return metric_validity.lp_utilisation(positions, normals, np.full(k, mu),
                                          np.full(k, float(fn)), np.asarray(com, float),
                                          np.asarray(weight, float))


PINCH = ([[0.03, 0, 0], [-0.03, 0, 0]], [[-1, 0, 0], [1, 0, 0]])


def test_lp_utilisation_of_a_pinch_is_its_closed_form():
    """Two opposed contacts level with the com carry the weight W by friction alone, half
    each, along an edge normal of the inscribed 8-gon: s = W / (2 mu f_n cos(pi / 8))."""
    mu, fn, weight = 0.5, 4.0, [0.0, 0.0, -1.5]
    want = 1.5 / (2 * mu * fn * np.cos(np.pi / 8))
    assert _lp(*PINCH, fn, mu, weight) == pytest.approx(want, rel=1e-7)
    # twice the squeeze halves it
    assert _lp(*PINCH, 2 * fn, mu, weight) == pytest.approx(want / 2, rel=1e-7)


def test_lp_utilisation_on_the_mechanics_frames_equals_its_own_frames_on_axis_grasps():
    """Built on ``grasp_matrix``'s tangent frames (before: its own helper-axis frames), the LP
    gives the values it gave before on grasps whose normals lie on world axes (the two frames
    then differ by a multiple of 45 degrees, a symmetry of the 8-gon): recorded before."""
    assert _lp([[0, 0, 0.03], [0, 0, -0.03]], [[0, 0, -1], [0, 0, 1]], 4.0, 0.5,
               [0.0, -1.5, 0.0]) == pytest.approx(0.40589707510964773, rel=1e-9)
    tripod = ([[0.03, 0, 0], [-0.03, 0, 0], [0, 0.03, 0]], [[-1, 0, 0], [1, 0, 0], [0, -1, 0]])
    assert _lp(*tripod, 4.0, 0.5, [0.0, 0.0, -1.5]) == pytest.approx(1.082392200292394,
                                                                     rel=1e-9)


def test_lp_utilisation_is_inf_when_friction_cannot_balance():
    weight = [0.0, 0.0, -1.0]
    assert _lp(np.zeros((0, 3)), np.zeros((0, 3)), 1.0, 0.5, weight) == np.inf
    # one contact pushing sideways: nothing balances its normal push
    assert _lp([[0.03, 0, 0]], [[-1, 0, 0]], 2.0, 0.5, weight) == np.inf


def test_per_step_table_counts_only_the_episodes_still_open_and_ranks_each_step():
    """Step 1: every episode, epsilon separates perfectly (AUC 1); step 2: the dropped
    episode has no row, and epsilon there ranks the wrong way (AUC 0); a missing metric
    ranks as the worst, which here is chance (0.5 with all tied)."""
    def row(eps):
        return {k: 0.0 for k in metric_validity.STEP_METRICS} | {"epsilon": eps}

    records = [
        {"success": True, "per_step": {"1": row(0.9), "2": row(0.1)}},
        {"success": True, "per_step": {"1": row(0.8), "2": row(0.2)}},
        {"success": False, "per_step": {"1": row(0.1), "2": row(0.9)}},
        {"success": False, "per_step": {"1": row(0.2)}},  # dropped after step 1
    ]
    lines = metric_validity.per_step_table(records)
    col = 3 + metric_validity.STEP_METRICS.index("epsilon")
    one = [c.strip() for c in lines[2].strip("|").split("|")]
    two = [c.strip() for c in lines[3].strip("|").split("|")]
    assert one[:3] == ["1", "4", "50%"] and float(one[col]) == 1.0
    assert two[:3] == ["2", "3", "67%"] and float(two[col]) == 0.0
    assert float(one[3 + metric_validity.STEP_METRICS.index("load_margin")]) == 0.5
