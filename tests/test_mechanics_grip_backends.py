"""min_grip_forces: the compiled simplex and the HiGHS reference solve the same LP.

Objective (total normal force) equal to 1e-6 relative; the forces of both balance the load and
lie in the linearised cones. Where the optimum is not unique the two may pick different optimal
vertices: then only the objective and the constraints are compared (see the symmetric case).
Random grasps and the recorded grasps of the Shadow-hand close-and-hold and the LiftCylinder-v0
scripted lift (``benchmarks/results/grasp_sets_2026-12-24.npz``).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from benchmarks.bench_epsilon import GRIP_LOAD, load_grasps, time_grip, write_grip_inputs
from grasp_env.mechanics import Grasp, grip_compiled, min_grip_forces
from grasp_env.mechanics.contacts import cone_edges, edge_trig

RECORDED = Path(__file__).resolve().parents[1] / "benchmarks/results/grasp_sets_2026-12-24.npz"
#: Loads on the recorded grasps (world frame, N and N m): a 1 N weight, and a heavier load
#: with a side force and a torque about the centre.
RECORDED_LOADS = (np.array([0, 0, -1.0, 0, 0, 0]),
                  np.array([0.3, -0.2, -2.0, 0.01, 0.02, -0.005]))
RECORDED_STRIDE = 2


def _in_cones(g: Grasp, forces: np.ndarray) -> bool:
    fn = np.einsum("ij,ij->i", forces, g.normals)
    ft = forces - fn[:, None] * g.normals
    return bool(np.all(fn >= -1e-9) and np.all(np.linalg.norm(ft, axis=1)
                                                 <= g.mu * fn + 1e-7))


def _balances(g: Grasp, forces: np.ndarray, w: np.ndarray, atol: float) -> None:
    net = np.r_[forces.sum(0), np.cross(g.positions - g.center, forces).sum(0)]
    np.testing.assert_allclose(net, -w, atol=atol)


def _compiled_agrees_with_highs(g: Grasp, w: np.ndarray, num_edges: int = 8) -> bool:
    """Assert that the compiled LP's answer for load ``w`` on ``g`` is HiGHS's: the same
    feasibility and objective (1e-6 relative), forces that balance the load inside the cones
    and agree with the edge weights; whether it is feasible."""
    ref = min_grip_forces(g, w, num_edges=num_edges)
    got = min_grip_forces(g, w, num_edges=num_edges, backend="compiled")
    assert got.feasible == ref.feasible
    if not got.feasible:
        assert got.total_normal_force == np.inf and np.isnan(got.forces).all()
        return False
    assert got.total_normal_force == pytest.approx(ref.total_normal_force, rel=1e-6, abs=1e-9)
    _balances(g, got.forces, w, 1e-7)
    assert _in_cones(g, got.forces) and np.all(got.edge_weights >= 0)
    np.testing.assert_allclose(got.normal_forces, got.edge_weights.sum(1), atol=1e-12)
    edges = cone_edges(g.normals, g.mu, num_edges)
    np.testing.assert_allclose(np.einsum("km,kmd->kd", got.edge_weights, edges),
                               got.forces, atol=1e-12)
    return True


@pytest.mark.parametrize("seed", range(4))
def test_compiled_equals_highs_on_random_grasps(seed):
    rng = np.random.default_rng(seed)
    feasible = 0
    for _ in range(40):
        k = int(rng.integers(1, 14))
        ang = rng.uniform(0, 2 * np.pi, k)
        p = np.c_[0.03 * np.cos(ang), 0.03 * np.sin(ang), rng.uniform(-0.04, 0.04, k)]
        n = -np.c_[np.cos(ang), np.sin(ang), rng.normal(0, 0.3, k)]
        g = Grasp(p, n, rng.uniform(0.1, 1.0, k), rng.normal(0, 0.005, 3))
        w = np.r_[rng.normal(0, 1, 3), rng.normal(0, 0.02, 3)]
        feasible += _compiled_agrees_with_highs(g, w)
    assert feasible >= 20  # the comparison is not vacuous


@pytest.mark.parametrize("num_edges", [8, 4])
def test_compiled_equals_highs_on_recorded_grasps(num_edges):
    """Every other recorded grasp (437 of 873 sets; HiGHS takes ~2 ms a solve) under both
    loads: the compiled LP agrees with HiGHS as on the random grasps."""
    grasps = [g for found in load_grasps(RECORDED).values() for g in found[::RECORDED_STRIDE]]
    feasible = sum(_compiled_agrees_with_highs(g, w, num_edges)
                   for g in grasps for w in RECORDED_LOADS)
    assert feasible >= 0.9 * 2 * len(grasps)  # held grasps: nearly all carry the loads


def test_non_unique_optimum_same_total_possibly_other_forces():
    """A ring of 12 equal contacts under a vertical load: every split with the same total is
    optimal. Both backends find W / mu; their per-contact forces need not agree."""
    k = 12
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
    p = np.c_[0.03 * np.cos(ang), 0.03 * np.sin(ang), np.zeros(k)]
    g = Grasp(p, -p, np.full(k, 0.3), np.zeros(3))
    w = np.array([0, 0, -3.0, 0, 0, 0])
    for backend in ("compiled", "reference"):
        r = min_grip_forces(g, w, backend=backend)
        assert r.feasible and r.total_normal_force == pytest.approx(10.0)  # N >= W / mu
        _balances(g, r.forces, w, 1e-9)
        assert _in_cones(g, r.forces)


def test_empty_overflowing_and_bad_backend():
    w = np.array([0, 0, -3.0, 0, 0, 0])
    empty = Grasp(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3))
    for backend in ("compiled", "reference"):
        r = min_grip_forces(empty, w, backend=backend)
        assert not r.feasible and r.normal_forces.size == 0
        assert min_grip_forces(empty, np.zeros(6), backend=backend).feasible
    huge = Grasp(np.array([[1e308, 1e308, 0.0]]), np.array([[0.0, 0.0, 1.0]]), 0.5,
                 np.array([-1e308, 0.0, 0.0]), torque_scale=1.0)
    for backend in ("compiled", "reference"):
        with pytest.raises(ValueError, match="overflow"):
            min_grip_forces(huge, w, backend=backend)
    with pytest.raises(ValueError, match="backend"):
        min_grip_forces(empty, w, backend="simplex")


def test_grip_benchmark_times_the_recorded_grasps_as_given(tmp_path):
    """``bench_epsilon --grip``'s fresh process gets the recorded grasps exactly: its digest
    of min_grip's outputs is the one of the same calls made here on the Grasps."""
    few = {source: found[:3] for source, found in load_grasps(RECORDED).items()}
    inputs = tmp_path / "grip_inputs.npz"
    write_grip_inputs(few, (8,), inputs)
    timed = time_grip(inputs, Path(__file__).resolve().parents[1], passes=1)
    assert sorted(timed) == sorted(f"{source}|8" for source in few)
    ca, sa = edge_trig(8)
    for source, found in few.items():
        digest = hashlib.sha256()
        for g in found:
            for part in grip_compiled.min_grip(g.positions, g.normals, g.center, g.mu,
                                               np.array(GRIP_LOAD), ca, sa):
                digest.update(np.ascontiguousarray(part).tobytes())
        seconds, got = timed[f"{source}|8"]
        assert got == digest.hexdigest() and seconds > 0.0
