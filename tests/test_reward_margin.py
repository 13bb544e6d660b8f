"""The ``margin`` reward term: the applied forces' load margin, clipped; off by default."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.tasks import hold
from grasp_env.tasks.rewards import MARGIN_SCALE

_COMMON = dict(tip_gaps=np.zeros(4), fingers_in_contact=4, n_fingers=4, epsilon=0.01,
               force_closure=True, residual=0.0, released=True, held_now=True, dropped=False,
               applied_tension=10.0, tension_needed=5.0, max_tension=100.0)


@pytest.mark.parametrize(("load_margin", "want"), [
    (0.0, 0.0), (0.5, 0.5 / MARGIN_SCALE), (-0.25, -0.25 / MARGIN_SCALE),
    (7.0, 1.0), (-1.0, -1.0), (-3.0, -1.0), (float("nan"), -1.0), (float("inf"), -1.0)])
def test_margin_is_the_clipped_load_margin(load_margin, want):
    assert hold.reward_terms(**_COMMON, load_margin=load_margin)["margin"] == want


def test_margin_changes_no_other_term():
    a = hold.reward_terms(**_COMMON, load_margin=-1.0)
    b = hold.reward_terms(**_COMMON, load_margin=0.7)
    assert {k for k in a if a[k] != b[k]} == {"margin"}


def test_margin_is_off_by_default():
    assert hold.DEFAULT_WEIGHTS["margin"] == 0.0


@pytest.mark.parametrize("env_id", ["grasp_env/GraspPyramid-v0", "grasp_env/GraspCylinder-v0"])
def test_env_rewards_the_load_margin_it_reports(env_id):
    env = gym.make(env_id, margin_weight=2.0)
    _, _ = env.reset(seed=3)
    rng = np.random.default_rng(3)
    seen = []
    for _ in range(30):
        level = -0.9 if len(seen) < 8 else 0.6  # relaxed (little grip), then a squeeze
        a = np.clip(level + 0.3 * rng.standard_normal(16), -1, 1).astype(np.float32)
        _, r, term, trunc, info = env.step(a)
        want = 2.0 * min(max(info["load_margin"] / MARGIN_SCALE, -1.0), 1.0)
        assert info["reward_margin"] == want
        assert r == pytest.approx(sum(info["reward_" + t] for t in hold.REWARD_TERMS), abs=1e-12)
        seen.append(want)
        if term or trunc:
            break
    env.close()
    assert len(set(seen)) > 2  # the term moves with the grasp (not a constant)
    default = gym.make(env_id)
    default.reset(seed=3)
    assert default.step(np.full(16, 0.6, np.float32))[4]["reward_margin"] == 0.0
    default.close()
