"""hull_epsilon: certified expanding-polytope epsilon vs plain qhull, edge cases, fresh process."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull

from benchmarks import grasp_samplers
from grasp_env.mechanics.hull_epsilon import (
    epsilon_fast,
    epsilon_fast_stats,
    is_force_closure_fast,
    warmup,
)

EXACT = 1e-12  # the bar: absolute, on wrenches of norm ~1


def _check_against_qhull(w: np.ndarray, name: str = "") -> tuple[float, float]:
    ref = grasp_samplers.qhull_epsilon(w)
    eps, ok = epsilon_fast(w)
    assert ok, f"{name}: not certified ({epsilon_fast_stats(w)})"
    assert abs(eps - ref) <= EXACT, f"{name}: fast {eps!r} vs qhull {ref!r}"
    fc, fc_ok = is_force_closure_fast(w)
    if abs(ref) > 1e-11:  # nearer 0 the reference's sign is rounding
        assert fc_ok, name
        assert fc == (ref > 0.0), name
    return eps, ref


@pytest.mark.parametrize("seed", range(4))
def test_random_grasps_match_qhull(seed):
    rng = np.random.default_rng(1000 + seed)
    n_pos = n_zero = 0
    for _ in range(60):
        k = int(rng.integers(3, 9))
        m = int(rng.choice([4, 8]))
        eps, _ = _check_against_qhull(grasp_samplers.random_grasp(rng, k, m), f"k={k} m={m}")
        n_pos += eps > 0
        n_zero += eps == 0
    # both kinds of grasp must be exercised for the comparison to mean anything
    assert n_pos >= 10 and n_zero >= 5


def test_generic_random_points_match_qhull():
    rng = np.random.default_rng(7)
    for n in (7, 8, 12, 30, 80):
        for shift in (0.0, 0.3, 2.0):  # origin deep inside, near the boundary, outside
            w = rng.normal(size=(n, 6)) + shift * rng.normal(size=6)
            _check_against_qhull(w, f"n={n} shift={shift}")


def test_lattice_point_sets_match_qhull():
    """Integer points: exact ties and coplanarities everywhere (plus flat and outside sets)."""
    rng = np.random.default_rng(21)
    for _ in range(60):
        n = int(rng.integers(8, 50))
        w = rng.integers(-2, 3, size=(n, 6)).astype(float)
        ref = grasp_samplers.qhull_epsilon(w)
        eps, ok = epsilon_fast(w)
        assert ok
        assert abs(eps - ref) <= EXACT


@pytest.mark.parametrize("name", sorted(grasp_samplers.symmetric_cases()))
def test_symmetric_and_degenerate_sets_match_qhull(name):
    _check_against_qhull(grasp_samplers.symmetric_cases()[name], name)


@settings(max_examples=150, deadline=None)
@given(
    arrays(np.float64, st.tuples(st.integers(0, 40), st.just(6)),
           elements=st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0, 0.25, -2.0])),
    st.integers(0, 5),
)
def test_degenerate_small_sets_never_wrong(w, n_dup):
    """Coarse values make ties, duplicates and flat sets common: certified means correct."""
    w = np.vstack([w, w[:n_dup]]) if len(w) else w
    eps, ok = epsilon_fast(w)
    if ok:
        assert abs(eps - grasp_samplers.qhull_epsilon(w)) <= EXACT
    fc, fc_ok = is_force_closure_fast(w)
    if fc_ok and ok:
        scale = float(np.linalg.norm(w, axis=1).max(initial=0.0))
        assert fc == (eps > 1e-12 * scale)


def test_symmetric_values_are_nontrivial():
    cases = grasp_samplers.symmetric_cases()
    assert epsilon_fast(cases["equator k=3 m=8 mu=0.5"])[0] > 0.1
    for name in ("antipodal pair (rank 5)", "bottom only m=4", "bottom only m=8",
                 "equator k=6 mu=0"):
        assert epsilon_fast(cases[name]) == (0.0, True), name
        assert is_force_closure_fast(cases[name]) == (False, True), name


def test_hypercube_and_cross_polytope_closed_forms():
    # cross-polytope {+-e_i}: facets x.(+-1,...)/sqrt(6) = 1/sqrt(6); 64 facets tie
    cross = np.vstack([np.eye(6), -np.eye(6)])
    eps, ok = epsilon_fast(cross)
    assert ok and abs(eps - 1 / np.sqrt(6)) <= EXACT
    # hypercube [-1, 1]^6: 12 tied facets at distance 1, 64 vertices, 6-point coplanar facets
    cube = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    eps, ok = epsilon_fast(cube)
    assert ok and abs(eps - 1.0) <= EXACT
    # shifted so the origin sits on a facet: not strictly inside
    assert epsilon_fast(cube + np.array([1.0, 0, 0, 0, 0, 0])) == (0.0, True)
    assert is_force_closure_fast(cube + np.array([1.0, 0, 0, 0, 0, 0])) == (False, True)
    # and beyond it
    assert epsilon_fast(cube + 3.0) == (0.0, True)


def _closure_grasp(rng: np.random.Generator, k: int) -> np.ndarray:
    """Wrenches of the first random k-contact, 8-edge grasp that qhull finds force closure."""
    w = grasp_samplers.random_grasp(rng, k, 8)
    while grasp_samplers.qhull_epsilon(w) == 0.0:
        w = grasp_samplers.random_grasp(rng, k, 8)
    return w


def test_interior_and_duplicate_points_do_not_change_epsilon():
    rng = np.random.default_rng(3)
    w = _closure_grasp(rng, 5)
    eps, _ = _check_against_qhull(w)
    extra = np.vstack([w, w[:10], 0.01 * w[10:20], np.zeros((3, 6))])
    eps2, ok = epsilon_fast(extra)
    assert ok and abs(eps2 - eps) <= EXACT


def test_rank_deficient_sets_are_not_force_closure():
    rng = np.random.default_rng(5)
    # two point contacts: wrench rank 5
    e = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    w2 = grasp_samplers.wrenches(0.04 * e, -e, 0.8, np.zeros(3), 8)
    assert np.linalg.matrix_rank(w2) == 5
    assert epsilon_fast(w2) == (0.0, True)
    assert is_force_closure_fast(w2) == (False, True)
    # a 5-D subspace through the origin, and a 5-flat that misses it
    basis = rng.normal(size=(5, 6))
    flat = rng.normal(size=(40, 5)) @ basis
    assert epsilon_fast(flat) == (0.0, True)
    assert epsilon_fast(flat + rng.normal(size=6)) == (0.0, True)
    # all points in a 3-D subspace (frictionless contacts at cube face centres: forces only)
    octa = np.vstack([np.eye(3), -np.eye(3)])
    w3 = np.hstack([-octa, np.zeros((6, 3))])
    assert epsilon_fast(np.vstack([w3, w3 * 0.5])) == (0.0, True)


def test_tiny_inputs():
    for n in range(7):
        w = np.random.default_rng(n).normal(size=(n, 6))
        assert epsilon_fast(w) == (0.0, True)
        assert is_force_closure_fast(w) == (False, True)
    # the smallest full-dimensional case: a simplex with the origin inside
    simplex = np.vstack([np.eye(6), -np.ones((1, 6)) / 6.0])
    eps, ok = epsilon_fast(simplex)
    ref = float(np.min(-ConvexHull(simplex).equations[:, -1]))
    assert ok and abs(eps - ref) <= EXACT and eps > 0


def test_scale_invariance():
    rng = np.random.default_rng(11)
    w = _closure_grasp(rng, 6)
    eps, _ = epsilon_fast(w)
    for s in (1e-3, 1e3):
        e2, ok = epsilon_fast(s * w)
        assert ok and abs(e2 - s * eps) <= 1e-12 * s


def test_extreme_magnitudes_are_exact_or_left_to_qhull():
    cross = np.vstack([np.eye(6), -np.eye(6)])
    for s in (1e-100, 1e100):
        eps, ok = epsilon_fast(s * cross)
        assert ok and abs(eps - s / np.sqrt(6)) <= 1e-12 * s
    for s in (1e-170, 1e160):  # squared norms would under/overflow: not certified, not wrong
        assert epsilon_fast(s * cross)[1] is False
    assert epsilon_fast(np.zeros((10, 6))) == (0.0, True)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_names_wrenches(bad):
    for n in (3, 40):
        w = np.random.default_rng(0).normal(size=(n, 6))
        w[n // 2, 3] = bad
        with pytest.raises(ValueError, match="wrenches"):
            epsilon_fast(w)
        with pytest.raises(ValueError, match="wrenches"):
            is_force_closure_fast(w)


@pytest.mark.parametrize("shape", [(10,), (10, 5), (10, 7), (2, 10, 6)])
def test_wrong_shape_names_wrenches(shape):
    with pytest.raises(ValueError, match="wrenches"):
        epsilon_fast(np.zeros(shape))


def test_accepts_lists_and_non_contiguous_arrays():
    rng = np.random.default_rng(2)
    w = grasp_samplers.random_grasp(rng, 5, 8)
    big = np.zeros((w.shape[0], 12))
    big[:, ::2] = w
    view = big[:, ::2]
    assert not view.flags.c_contiguous
    assert epsilon_fast(view) == epsilon_fast(w)
    assert epsilon_fast(w.tolist()) == epsilon_fast(w)


def test_workspace_grows_for_large_inputs():
    # many points in general position: more facets than the first workspace holds
    rng = np.random.default_rng(4)
    w = rng.normal(size=(400, 6))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    st = epsilon_fast_stats(w)
    eps, ok = epsilon_fast(w)
    assert ok
    assert st.facets > 256 * 4
    assert abs(eps - grasp_samplers.qhull_epsilon(w)) <= EXACT


def test_stats_bracket_the_answer():
    rng = np.random.default_rng(8)
    w = _closure_grasp(rng, 8)
    st = epsilon_fast_stats(w)
    assert st.lower <= st.epsilon <= st.upper
    assert st.upper - st.lower <= 1e-13 * np.linalg.norm(w, axis=1).max()
    assert st.iterations >= 1


def test_threads_get_their_own_workspace():
    import threading

    rng = np.random.default_rng(9)
    sets = [grasp_samplers.random_grasp(rng, int(rng.integers(3, 9)), 8) for _ in range(40)]
    expected = [epsilon_fast(w) for w in sets]
    mismatches = []

    def work():
        for _ in range(3):
            for w, exp in zip(sets, expected, strict=True):
                if epsilon_fast(w) != exp:
                    mismatches.append(1)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not mismatches


def test_warmup_returns_seconds():
    assert 0.0 <= warmup() < 600.0


def test_works_in_a_fresh_process():
    """The kernel loads (or compiles) from the package's cache in a new interpreter. (Empty,
    read-only and shared-by-workers caches are tests/test_cold_start.py's subject.)"""
    code = textwrap.dedent(
        """
        import numpy as np
        from grasp_env.mechanics.hull_epsilon import epsilon_fast, is_force_closure_fast
        w = np.vstack([np.eye(6), -np.eye(6)])
        eps, ok = epsilon_fast(w)
        print(repr(eps), ok, is_force_closure_fast(w))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    eps_s, ok_s, fc_s = out.stdout.split(maxsplit=2)
    assert abs(float(eps_s) - 1 / np.sqrt(6)) <= EXACT
    assert ok_s == "True" and fc_s.strip() == "(True, True)"
