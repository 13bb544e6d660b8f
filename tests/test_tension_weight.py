"""eval/tension_weight.py: per-episode reduction of the held steps, weight bins, fits, the
summary, and one real scripted lift."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from agents.policies import make_agent
from eval import tension_weight


def test_an_episode_point_is_the_mean_applied_and_the_median_finite_need():
    h = tension_weight.hold_of_steps(3, 7, 1.5, True, [100.0, 110.0, 120.0],
                                     [50.0, math.inf, 2000.0, 60.0])
    assert (h.episode, h.seed, h.weight, h.success, h.held_steps) == (3, 7, 1.5, True, 3)
    assert h.applied == pytest.approx(110.0)
    assert h.needed == pytest.approx(60.0) and h.needed_infinite == 1  # median of 50, 60, 2000
    never = tension_weight.hold_of_steps(0, 0, 1.0, False, [], [])
    assert never.held_steps == 0 and math.isnan(never.applied) and math.isnan(never.needed)


def _holds(weights, applied, needed):
    return [tension_weight.hold_of_steps(i, i, w, True, [a], [n])
            for i, (w, a, n) in enumerate(zip(weights, applied, needed, strict=True))]


def test_bins_count_each_held_episode_once_and_fits_recover_a_line():
    weights = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    applied = [100 + 40 * w for w in weights]  # grips harder with weight
    needed = [20 + 30 * w for w in weights]
    holds = _holds(weights, applied, needed)
    holds.append(tension_weight.hold_of_steps(9, 9, 0.7, False, [], []))  # never held: out
    bins = tension_weight.weight_bins(holds, n_bins=3)
    assert [b.episodes for b in bins] == [2, 2, 2]
    assert bins[0].applied == pytest.approx(100 + 40 * 0.75)
    assert bins[0].needed == pytest.approx(20 + 30 * 0.75)
    assert bins[0].ratio == pytest.approx(130 / 42.5)
    fits = tension_weight.fits_of(holds)
    assert fits["applied"].slope == pytest.approx(40.0)
    assert fits["applied"].intercept == pytest.approx(100.0)
    assert fits["applied"].r == pytest.approx(1.0) and fits["applied"].episodes == 6
    assert fits["needed"].slope == pytest.approx(30.0)
    flat = tension_weight.fits_of(_holds(weights, [200.0] * 6, needed))
    assert flat["applied"].slope == pytest.approx(0.0, abs=1e-9)
    assert tension_weight.fit_against_weight([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]) is None


def test_summary_names_the_held_episodes_bins_and_slopes():
    holds = _holds([1.0, 2.0, 3.0], [140.0, 180.0, 220.0], [50.0, 80.0, 110.0])
    holds.append(tension_weight.hold_of_steps(3, 3, 2.5, False, [], []))
    bins, fits = tension_weight.weight_bins(holds, 3), tension_weight.fits_of(holds)
    text = tension_weight.summary_markdown(holds, bins, fits, "t")
    assert "3 of 4 episodes held the object" in text and "(3 successes)" in text
    assert "| 1.000-1.000 | 1 | 140.0 | 50.0 | 2.80 |" in text
    assert "| applied | 40.0 | 100.0 | 1.000 |" in text
    assert "| needed | 30.0 | 20.0 | 1.000 |" in text


def test_the_plot_is_a_png_with_both_fits_in_its_legend(tmp_path):
    import matplotlib.figure

    holds = _holds([1.0, 2.0, 3.0], [140.0, 180.0, 220.0], [50.0, 80.0, 110.0])
    holds.append(tension_weight.hold_of_steps(3, 3, 2.5, False, [], []))  # never held: out
    saved = []
    original = matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        saved.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])
        return original(fig, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(matplotlib.figure.Figure, "savefig", keep)
        out = tension_weight.plot_holds(holds, tension_weight.fits_of(holds), "t on x",
                                        tmp_path / "plots" / "tension_vs_weight.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert saved == [["applied tension", "fit: 40·W + 100 N (r 1.00)",
                      "tension_needed (analytic)", "fit: 30·W + 20 N (r 1.00)"]]


def test_a_scripted_lift_reports_its_tendon_tension_while_held():
    env = gym.make("grasp_env/LiftCylinder-v0")
    try:
        agent = make_agent("scripted_lift", env)
        (hold,) = tension_weight.roll_holds(env, agent, [20_000_000_000])
        assert hold.held_steps > 0 and hold.success
        # the applied sum is over the tendons; the need is the statics' for a held object
        assert 0.0 < hold.applied <= env.unwrapped.tensions.size * 1e3
        assert np.isfinite(hold.needed) and hold.needed > 0.0
        assert hold.weight == pytest.approx(env.unwrapped.obj.mass * 9.81)
    finally:
        env.close()
