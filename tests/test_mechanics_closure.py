"""Force closure and Ferrari-Canny epsilon: closed forms, invariances, robustness."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasp_env.mechanics import (
    epsilon_from_wrenches,
    ferrari_canny,
    ferrari_canny_linf,
    ferrari_canny_planar,
    is_force_closure,
    primitive_wrenches,
)
from grasp_env.mechanics.closure import rank

O = np.zeros(3)


def equator(k=3, radius=0.04):
    a = 2 * np.pi * np.arange(k) / k
    p = radius * np.c_[np.cos(a), np.sin(a), np.zeros(k)]
    return p, -p


# ----------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("mu", [0.05, 0.25, 0.5, 1.0, 3.0])
@pytest.mark.parametrize("radius", [0.01, 1.0])
def test_planar_antipodal_disk_epsilon(mu, radius):
    p = np.array([[radius, 0.0], [-radius, 0.0]])
    eps = ferrari_canny_planar(p, -p, mu, [0.0, 0.0])
    assert eps == pytest.approx(mu / np.sqrt(mu**2 + 2), rel=1e-12)


def test_planar_antipodal_is_rotation_and_translation_invariant():
    th = 0.7
    u = np.array([np.cos(th), np.sin(th)])
    c = np.array([0.3, -2.0])
    p = np.vstack([c + 0.05 * u, c - 0.05 * u])
    eps = ferrari_canny_planar(p, [-u, u], 0.4, c)
    assert eps == pytest.approx(0.4 / np.sqrt(0.16 + 2), rel=1e-12)


def test_planar_frictionless_antipodal_is_not_closure():
    p = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert ferrari_canny_planar(p, -p, 0.0, [0, 0]) == 0.0
    assert ferrari_canny_planar(p, -p, 0.9, [0, 0], model="frictionless") == 0.0


@given(
    p=st.lists(st.floats(-1, 1), min_size=6, max_size=6),
    n=st.lists(st.floats(-1, 1), min_size=6, max_size=6),
    mu=st.floats(0, 5),
    m=st.integers(3, 12),
)
@settings(max_examples=60, deadline=None)
def test_two_point_contacts_are_never_force_closure(p, n, mu, m):
    n = np.reshape(n, (2, 3))
    assume(np.all(np.abs(n).max(axis=1) > 1e-6))
    p = np.reshape(p, (2, 3))
    w = primitive_wrenches(p, n, mu, O, num_edges=m)
    assert rank(w) <= 5
    assert ferrari_canny(p, n, mu, O, num_edges=m) == 0.0
    assert ferrari_canny(p, n, mu, O, num_edges=m, method="qhull") == 0.0
    assert not is_force_closure(p, n, mu, O, num_edges=m)
    assert not is_force_closure(p, n, mu, O, num_edges=m, method="lp")


@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("torsion", [0.002, 0.02])
def test_two_soft_contacts_with_torsion_are_force_closure(mu, torsion):
    p = np.array([[0.03, 0, 0], [-0.03, 0, 0]])
    args = (p, -p, mu, O)
    assert not is_force_closure(*args, model="point")
    if mu > 0:
        assert is_force_closure(*args, model="soft", torsion=torsion)
        assert is_force_closure(*args, model="soft", torsion=torsion, method="lp")
        eps = ferrari_canny(*args, model="soft", torsion=torsion, method="qhull")
        assert eps > 0
        assert ferrari_canny(*args, model="soft", torsion=torsion) == pytest.approx(eps, abs=1e-12)
    else:  # frictionless soft contacts cannot resist tangential forces
        assert not is_force_closure(*args, model="soft", torsion=torsion)
    assert not is_force_closure(*args, model="soft", torsion=0.0)


@given(mu=st.floats(0.05, 2.0), m=st.sampled_from([4, 5, 6, 8]), radius=st.floats(0.005, 1.0),
       rot=st.integers(0, 2**31 - 1))
@settings(max_examples=25, deadline=None)
def test_three_contacts_on_a_sphere_equator(mu, m, radius, rot):
    p, n = equator(3, radius)
    r = Rotation.random(random_state=rot).as_matrix()
    p, n = p @ r.T, n @ r.T
    assert is_force_closure(p, n, mu, O, num_edges=m)
    assert is_force_closure(p, n, mu, O, num_edges=m, method="lp")
    eps = ferrari_canny(p, n, mu, O, num_edges=m, method="qhull")
    assert 0 < eps <= mu + 1e-12  # every primitive torque has norm <= mu (normals through O)


def test_sphere_equator_without_friction_is_not_closure():
    p, n = equator(3)
    assert not is_force_closure(p, n, 0.0, O)
    assert ferrari_canny(p, n, 0.0, O) == 0.0


def test_six_frictionless_contacts_at_cube_face_centres_are_not_closure():
    p = 0.05 * np.vstack([np.eye(3), -np.eye(3)])
    for mu in (0.0, 0.5):  # mu is ignored by the frictionless model
        assert not is_force_closure(p, -p, mu, O, model="frictionless")
        assert not is_force_closure(p, -p, mu, O, model="frictionless", method="lp")
        assert ferrari_canny(p, -p, mu, O, model="frictionless") == 0.0
    assert rank(primitive_wrenches(p, -p, 0, O, model="frictionless")) == 3
    # with friction the same six contacts are force closure
    assert is_force_closure(p, -p, 0.3, O)


# ----------------------------------------------------------------------------- invariances
def grasp_from(seed, k):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(k, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    n = -u + 0.3 * rng.normal(size=(k, 3))
    return 0.04 * u, n


@given(seed=st.integers(0, 10_000), k=st.integers(3, 5), mu1=st.floats(0, 1.5),
       mu2=st.floats(0, 1.5), m=st.sampled_from([4, 6, 8]))
@settings(max_examples=30, deadline=None)
def test_epsilon_is_non_decreasing_in_mu(seed, k, mu1, mu2, m):
    p, n = grasp_from(seed, k)
    lo, hi = sorted((mu1, mu2))
    e_lo = ferrari_canny(p, n, lo, O, num_edges=m, method="qhull")
    e_hi = ferrari_canny(p, n, hi, O, num_edges=m, method="qhull")
    assert e_lo <= e_hi + 1e-12


@given(seed=st.integers(0, 10_000), shift=st.lists(st.floats(-5, 5), min_size=3, max_size=3))
@settings(max_examples=20, deadline=None)
def test_epsilon_is_exactly_translation_invariant(seed, shift):
    p, n = grasp_from(seed, 4)
    e0 = ferrari_canny(p, n, 0.5, O, method="qhull")
    e1 = ferrari_canny(p + shift, n, 0.5, np.asarray(shift), method="qhull")
    assert e1 == pytest.approx(e0, abs=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_epsilon_under_rotation_is_within_the_edge_rotation_bounds(seed):
    # An m-gon at any rotation lies between the exact cones of radius mu cos(pi/m) and mu,
    # so eps_m(rotated) is bracketed by the (inscribed, 32-edge) epsilons of those cones.
    p, n = equator(3)
    rng = np.random.default_rng(seed)
    p, n = p + 0.005 * rng.normal(size=p.shape), n / 0.04 + 0.15 * rng.normal(size=n.shape)
    mu, m, fine = 0.5, 6, 32
    lower = ferrari_canny(p, n, mu * np.cos(np.pi / m), O, num_edges=fine)
    upper = ferrari_canny(p, n, mu / np.cos(np.pi / fine), O, num_edges=fine)
    assert 0 < lower < upper
    for rs in range(4):
        r = Rotation.random(random_state=100 * seed + rs).as_matrix()
        eps = ferrari_canny(p @ r.T, n @ r.T, mu, O, num_edges=m, method="qhull")
        assert lower - 1e-12 <= eps <= upper + 1e-12


def test_epsilon_scales_with_torque_scale_as_documented():
    p, n = equator(4, radius=0.05)
    e_default = ferrari_canny(p, n, 0.5, O)
    assert e_default == pytest.approx(ferrari_canny(p, n, 0.5, O, torque_scale=0.05), abs=1e-14)
    # larger rho shrinks torques: epsilon can only drop to the force-only limit
    assert ferrari_canny(p, n, 0.5, O, torque_scale=5.0) <= e_default + 1e-12


# ----------------------------------------------------------------------------- methods agree
@pytest.mark.parametrize("seed", range(8))
def test_auto_fast_and_qhull_agree(seed):
    p, n = grasp_from(seed, 3 + seed % 4)
    w = primitive_wrenches(p, n, 0.6, O, num_edges=8)
    ref = epsilon_from_wrenches(w, method="qhull")
    assert epsilon_from_wrenches(w, method="auto") == pytest.approx(ref, abs=1e-12)
    assert epsilon_from_wrenches(w, method="fast") == pytest.approx(ref, abs=1e-12)
    fc = [is_force_closure(p, n, 0.6, O, method=mth) for mth in ("auto", "lp", "hull")]
    assert fc == [ref > 0] * 3


def test_linf_epsilon_is_bracketed_by_l1():
    # {sum f_n <= 1} is inside {each f_n <= 1}, which is inside k times the first.
    p, n = equator(3)
    e1 = ferrari_canny(p, n, 0.5, O, num_edges=4)
    einf = ferrari_canny_linf(p, n, 0.5, O, num_edges=4)
    assert e1 < einf <= 3 * e1 + 1e-12
    p2 = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert ferrari_canny_linf(p2, -p2, 0.5, O, num_edges=4) == 0.0


# ----------------------------------------------------------------------------- robustness
vec = st.lists(st.floats(-1, 1), min_size=3, max_size=3)


@st.composite
def grasps(draw):
    k = draw(st.integers(0, 5))
    base = draw(st.lists(vec, min_size=k, max_size=k))
    dup = draw(st.booleans())
    if dup and k > 1:
        base[-1] = base[0]  # duplicate contact
    flat = draw(st.booleans())
    p = np.array(base, dtype=float).reshape(k, 3)
    if flat:
        p[:, 2] = 0.0  # coplanar contacts
    raw_n = draw(st.lists(vec, min_size=k, max_size=k))
    n = np.array(raw_n, dtype=float).reshape(k, 3) * draw(st.sampled_from([1e-3, 1.0, 1e3]))
    if flat and draw(st.booleans()):
        n[:, 2] = 0.0  # planar grasp: wrench set is flat
    assume(k == 0 or np.all(np.abs(n).max(axis=1) > 0))
    mu = draw(st.one_of(st.just(0.0), st.floats(0, 2)))
    m = draw(st.integers(3, 8))
    model = draw(st.sampled_from(["point", "frictionless", "soft"]))
    torsion = draw(st.sampled_from([0.0, 0.01]))
    return p, n, mu, m, model, torsion


@given(grasps())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
def test_any_grasp_gets_a_defined_answer(g):
    p, n, mu, m, model, torsion = g
    kw = dict(num_edges=m, model=model, torsion=torsion)
    eps_q = ferrari_canny(p, n, mu, O, method="qhull", **kw)
    eps_a = ferrari_canny(p, n, mu, O, **kw)
    assert isinstance(eps_q, float) and eps_q >= 0.0
    assert eps_a == pytest.approx(eps_q, abs=1e-9)
    fc = is_force_closure(p, n, mu, O, **kw)
    fc_lp = is_force_closure(p, n, mu, O, method="lp", **kw)
    assert isinstance(fc, bool)
    if len(p) < 3 and model != "soft":
        assert not fc and eps_q == 0.0
    if eps_q > 1e-6:
        assert fc and fc_lp
    if eps_q == 0.0:
        assert not is_force_closure(p, n, mu, O, method="hull", **kw)


def test_degenerate_sets_never_leak_qhull_errors():
    rng = np.random.default_rng(5)
    cases = [
        np.zeros((0, 6)),
        np.zeros((10, 6)),
        np.ones((20, 6)),
        rng.normal(size=(6, 6)),  # too few points
        np.c_[rng.normal(size=(30, 5)), np.zeros(30)],  # flat through 0
        np.c_[rng.normal(size=(30, 5)), np.ones(30)],  # flat, off the origin (rank 6)
        np.repeat(rng.normal(size=(7, 6)), 3, axis=0),  # duplicates
        np.vstack([np.eye(6), -np.eye(6)]) * [1, 1, 1, 1, 1, 1e-14],  # nearly flat
    ]
    for w in cases:
        for method in ("qhull", "auto", "fast"):
            assert epsilon_from_wrenches(w, method=method) == 0.0 or w is cases[-1]
    cross = np.vstack([np.eye(6), -np.eye(6)])
    assert epsilon_from_wrenches(cross, method="qhull") == pytest.approx(1 / np.sqrt(6))


@pytest.mark.parametrize(
    ("w", "name"),
    [(np.full((8, 6), np.nan), "wrenches"), (np.ones((8, 5)), "wrenches"),
     (np.ones(6), "wrenches"), (np.array([[np.inf] * 6] * 8), "wrenches")],
)
def test_bad_wrenches_raise(w, name):
    with pytest.raises(ValueError, match=name):
        epsilon_from_wrenches(w)


def test_bad_method_and_arguments_raise():
    p, n = equator(3)
    with pytest.raises(ValueError, match="method"):
        ferrari_canny(p, n, 0.5, O, method="exact")
    with pytest.raises(ValueError, match="method"):
        is_force_closure(p, n, 0.5, O, method="qhull")
    with pytest.raises(ValueError, match="normals"):
        is_force_closure(p, np.zeros_like(n), 0.5, O)
    with pytest.raises(ValueError, match="mu"):
        ferrari_canny(p, n, [0.1, 0.2], O)
    with pytest.raises(ValueError, match="positions"):
        ferrari_canny(p[:, :2], n, 0.5, O)


def test_per_contact_mu():
    p, n = equator(3)
    e_same = ferrari_canny(p, n, [0.4, 0.4, 0.4], O)
    assert e_same == pytest.approx(ferrari_canny(p, n, 0.4, O), abs=1e-14)
    assert not is_force_closure(p, n, [0.4, 0.4, 0.0], O) or ferrari_canny(
        p, n, [0.4, 0.4, 0.0], O) > 0
    assert ferrari_canny(p, n, [0.4, 0.4, 0.1], O) <= e_same + 1e-12


def test_without_the_compiled_kernel_auto_falls_back(monkeypatch):
    from grasp_env.mechanics import closure

    monkeypatch.setattr(closure, "hull_kernel", None)
    p, n = equator(3)
    ref = ferrari_canny(p, n, 0.5, O, method="qhull")
    assert ferrari_canny(p, n, 0.5, O) == ref
    assert ferrari_canny(p, n, 0.5, O, method="fast") == ref
    assert is_force_closure(p, n, 0.5, O)
    assert not is_force_closure(p[:2], n[:2], 0.5, O)


# ----------------------------------------------------------------------------- auto: rank rule
# method="auto" trusts a certified kernel epsilon without the SVD only when it exceeds
# RANK_SAFETY * RANK_TOL * |W|_F (then sigma_min >= eps already proves rank 6); a smaller one
# goes through the SVD, and rank < 6 there gives 0.0 exactly as the qhull reference does.
def heavy_flat_cross(s, k, seed=0):
    """+-e_i squashed to half-width s along e_5, plus k copies of +e_0, randomly rotated.

    The copies leave the hull alone (epsilon = 1 / sqrt(5 + s^-2), ~s) but raise sigma_max to
    ~sqrt(k + 2) while sigma_min stays sqrt(2) s, so a set whose epsilon the kernel can still
    certify (s >~ 1e-9) is rank 5 under the relative tolerance RANK_TOL.
    """
    w = np.vstack([np.eye(6), -np.eye(6)])
    w[:, 5] *= s
    w = np.vstack([w, np.repeat(w[:1], k, axis=0)])
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(6, 6)))
    return w @ q.T


def cross_epsilon(s):
    return 1.0 / np.sqrt(5.0 + s**-2)


def skip_threshold(w):
    from grasp_env.mechanics.closure import RANK_SAFETY, RANK_TOL

    return RANK_SAFETY * RANK_TOL * np.linalg.norm(w)


@pytest.fixture
def rank_calls(monkeypatch):
    """Counts closure.rank calls (the SVD) and makes the public wrappers see a given set."""
    from grasp_env.mechanics import closure

    calls = []
    real = closure.rank

    def counting_rank(w):
        calls.append(w.shape)
        return real(w)

    monkeypatch.setattr(closure, "rank", counting_rank)

    def feed(w):  # ferrari_canny / is_force_closure get w as their primitive wrenches
        monkeypatch.setattr(closure, "primitive_wrenches", lambda *a, **kw: w)

    return calls, feed


def grasp_stub():
    p, n = equator(3)
    return p, n, 0.5, O


@pytest.mark.parametrize("s", [1e-9, 2e-9, 5e-9])
def test_auto_zeroes_a_certified_tiny_epsilon_of_a_rank_deficient_set(s, rank_calls):
    from grasp_env.mechanics.closure import ORIGIN_TOL, RANK_TOL
    from grasp_env.mechanics.hull_epsilon import epsilon_fast

    calls, feed = rank_calls
    w = heavy_flat_cross(s, 10_000)
    eps_k, certified = epsilon_fast(w)
    # preconditions: the kernel certifies a tiny positive epsilon that survives the origin cut
    # and lies below the skip threshold, while the SVD calls the set rank 5
    assert certified and eps_k == pytest.approx(cross_epsilon(s), rel=1e-6)
    assert ORIGIN_TOL * np.linalg.norm(w, axis=1).max() < eps_k <= skip_threshold(w)
    sv = np.linalg.svd(w, compute_uv=False)
    assert sv[-1] <= RANK_TOL * sv[0] and rank(w) == 5
    assert epsilon_from_wrenches(w, method="qhull") == 0.0
    calls.clear()
    assert epsilon_from_wrenches(w, method="auto") == 0.0
    assert calls  # the SVD was consulted
    assert epsilon_from_wrenches(w, method="fast") == 0.0
    feed(w)
    assert ferrari_canny(*grasp_stub()) == 0.0
    assert ferrari_canny(*grasp_stub(), method="qhull") == 0.0
    assert [is_force_closure(*grasp_stub(), method=m) for m in ("auto", "hull", "lp")] == [
        False] * 3


@pytest.mark.parametrize("factor", [0.6, 0.99, 1.01, 3.0])
def test_auto_skips_the_svd_exactly_above_the_threshold(factor, rank_calls):
    from grasp_env.mechanics.hull_epsilon import epsilon_fast

    calls, feed = rank_calls
    k = 1000
    thr = skip_threshold(heavy_flat_cross(0.0, k))  # |W|_F hardly depends on s
    s = factor * thr
    w = heavy_flat_cross(s, k)
    assert rank(w) == 6  # eps > thr / 2 implies sigma_min / sigma_max > RANK_TOL
    fast_path = cross_epsilon(s) > skip_threshold(w)
    assert fast_path == (factor > 1)
    assert epsilon_fast(w)[1]  # certified: the SVD is run by the rank rule, not a fallback
    ref = epsilon_from_wrenches(w, method="qhull")
    assert ref == pytest.approx(cross_epsilon(s), rel=1e-6)
    for method in ("auto", "fast"):
        calls.clear()
        eps = epsilon_from_wrenches(w, method=method)
        assert bool(calls) != fast_path  # SVD skipped iff above the threshold
        assert abs(eps - ref) <= 1e-12 and abs(eps - cross_epsilon(s)) <= 1e-6 * eps
    feed(w)
    calls.clear()
    eps = ferrari_canny(*grasp_stub())
    assert bool(calls) != fast_path
    assert abs(eps - ref) <= 1e-12
    assert [is_force_closure(*grasp_stub(), method=m) for m in ("auto", "hull", "lp")] == [
        True] * 3


@pytest.mark.parametrize("s", [1e-11, 1e-10, 3e-10, 1e-9, 1e-8])
@pytest.mark.parametrize("k", [0, 1000, 10_000])
def test_auto_matches_qhull_on_nearly_flat_sets(s, k):
    w = heavy_flat_cross(s, k, seed=k + 1)
    ref = epsilon_from_wrenches(w, method="qhull")
    for method in ("auto", "fast"):
        eps = epsilon_from_wrenches(w, method=method)
        if ref == 0.0:
            assert eps == 0.0
        else:
            assert abs(eps - ref) <= 1e-12
    if rank(w) < 6:
        assert ref == 0.0
