"""``mechanics.residual``: the relative wrench residual, its definition and its compiled twin."""

from __future__ import annotations

import numpy as np
import pytest

from grasp_env.mechanics import residual_compiled
from grasp_env.mechanics.grip import wrench_residual
from grasp_env.mechanics.residual import relative_residual, residual_norm

GRAVITY = np.array([0.0, 0.0, -9.81])


def test_balanced_contacts_read_zero_and_no_contact_reads_one():
    mass, center = 0.2, np.zeros(3)
    weight = mass * 9.81
    up = np.array([[0.01, 0.0, 0.0], [-0.01, 0.0, 0.0]])
    forces = np.tile([0.0, 0.0, 0.5 * weight], (2, 1))
    assert relative_residual(up, forces, center, mass * GRAVITY, weight, 0.05) < 1e-15
    empty = np.zeros((0, 3))
    assert relative_residual(empty, empty, center, mass * GRAVITY, weight, 0.05) == 1.0


def test_torque_counts_over_the_length():
    """A pure couple of weight x L reads like a force of one weight."""
    mass, length = 0.3, 0.04
    weight = mass * 9.81
    p = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [length, 0.0, 0.0], [-length, 0.0, 0.0]])
    f = np.array([[0.0, 0.0, weight], [0.0, 0.0, 0.0], [0.0, 0.5 * weight, 0.0],
                  [0.0, -0.5 * weight, 0.0]])
    assert relative_residual(p, f, np.zeros(3), mass * GRAVITY, weight, length) == \
        pytest.approx(1.0, rel=1e-12)
    wrench = wrench_residual(p, f, np.zeros(3), np.r_[mass * GRAVITY, 0.0, 0.0, 0.0])
    assert residual_norm(wrench, weight, length) == pytest.approx(1.0, rel=1e-12)


def test_bad_weight_or_length_raise():
    with pytest.raises(ValueError, match="length"):
        residual_norm(np.zeros(6), 1.0, 0.0)
    with pytest.raises(ValueError, match="weight"):
        residual_norm(np.zeros(6), -1.0, 0.1)


def test_compiled_twin_equals_the_reference():
    rng = np.random.default_rng(0)
    for k in (0, 1, 2, 5, 12):
        for _ in range(20):
            p = rng.normal(0.0, 0.03, (k, 3))
            f = rng.normal(0.0, 2.0, (k, 3))
            c = rng.normal(0.0, 0.01, 3)
            mass, length = rng.uniform(0.05, 0.5), rng.uniform(0.02, 0.07)
            gravity = GRAVITY if rng.random() < 0.5 else rng.normal(0.0, 5.0, 3)
            weight = mass * float(np.linalg.norm(gravity))
            want = relative_residual(p, f, c, mass * gravity, weight, length)
            got = residual_compiled.relative_residual(p, f, c, mass, gravity, length)
            assert got == pytest.approx(want, rel=1e-12, abs=1e-15)
