"""Contact models: cone edges, tangent frames, grasp matrix, primitive wrenches, validation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasp_env.mechanics.contacts import (
    friction_cone_edges,
    grasp_matrix,
    primitive_wrenches,
    tangent_basis,
)

unit3 = st.tuples(*[st.floats(-1, 1) for _ in range(3)]).filter(
    lambda v: np.linalg.norm(v) > 1e-3
)


@given(unit3, st.floats(0, 2), st.integers(3, 16))
@settings(max_examples=60, deadline=None)
def test_edges_have_unit_normal_component_and_lie_on_the_cone(n, mu, m):
    e = friction_cone_edges(n, mu, num_edges=m)
    nu = np.asarray(n) / np.linalg.norm(n)
    assert e.shape == (m, 3)
    np.testing.assert_allclose(e @ nu, 1.0, atol=1e-12)
    tang = e - np.outer(e @ nu, nu)
    np.testing.assert_allclose(np.linalg.norm(tang, axis=1), mu, atol=1e-12)


def test_edge_angles_follow_the_documented_basis():
    # n = +z: least aligned axis is x (first of the tie x, y), so t1 = x, t2 = z x x = y.
    e = friction_cone_edges([0, 0, 2.0], 0.5, num_edges=4)
    np.testing.assert_allclose(e, [[0.5, 0, 1], [0, 0.5, 1], [-0.5, 0, 1], [0, -0.5, 1]],
                               atol=1e-15)


@given(st.lists(unit3, min_size=1, max_size=6))
@settings(max_examples=40, deadline=None)
def test_tangent_basis_is_right_handed_orthonormal(ns):
    t1, t2 = tangent_basis(np.array(ns))
    n = np.array(ns) / np.linalg.norm(ns, axis=1)[:, None]
    for a, b, c in zip(t1, t2, n, strict=True):
        frame = np.stack([a, b, c])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(np.stack([c, a, b])) == pytest.approx(1.0)


def test_primitive_wrench_layout_and_default_torque_scale():
    p = np.array([[0.02, 0, 0], [-0.01, 0, 0]])
    n = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    w = primitive_wrenches(p, n, 0.3, [0, 0, 0], num_edges=6)
    assert w.shape == (12, 6)
    edges0 = friction_cone_edges(n[0], 0.3, 6)
    np.testing.assert_allclose(w[:6, :3], edges0)
    np.testing.assert_allclose(w[:6, 3:], np.cross(p[0], edges0) / 0.02)  # rho = max |p - c|
    w2 = primitive_wrenches(p, n, 0.3, [0, 0, 0], num_edges=6, torque_scale=0.5)
    np.testing.assert_allclose(w2[6:, 3:], np.cross(p[1], w2[6:, :3]) / 0.5)


def test_per_contact_mu_and_models():
    p = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    n = -p
    w = primitive_wrenches(p, n, [0.0, 0.5], np.zeros(3), num_edges=4)
    np.testing.assert_allclose(w[:4, :3], np.tile(n[0], (4, 1)))  # mu = 0: all edges = n
    assert np.allclose(np.linalg.norm(w[4:, :3], axis=1), np.sqrt(1.25))
    wf = primitive_wrenches(p, n, None, np.zeros(3), model="frictionless")
    np.testing.assert_allclose(wf[:, :3], n)
    ws = primitive_wrenches(p, n, 0.5, np.zeros(3), num_edges=4, model="soft", torsion=0.01)
    assert ws.shape == (12, 6)
    np.testing.assert_allclose(ws[4], np.r_[n[0], 0.01 * n[0]])  # rho = 1
    np.testing.assert_allclose(ws[5], np.r_[n[0], -0.01 * n[0]])


def test_non_unit_normals_are_normalised():
    p = np.array([[1.0, 2, 3]])
    a = primitive_wrenches(p, [[0, 0, 1e-310]], 0.4, np.zeros(3))
    b = primitive_wrenches(p, [[0, 0, 7.0]], 0.4, np.zeros(3))
    c = primitive_wrenches(p, [[0, 0, 1e300]], 0.4, np.zeros(3))
    np.testing.assert_allclose(a, b)
    np.testing.assert_allclose(c, b)


def test_grasp_matrix_maps_local_forces_to_wrench():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(3, 3))
    n = rng.normal(size=(3, 3))
    c = rng.normal(size=3)
    g = grasp_matrix(p, n, c)
    assert g.shape == (6, 9)
    t1, t2 = tangent_basis(n)
    nu = n / np.linalg.norm(n, axis=1)[:, None]
    local = rng.normal(size=(3, 3))
    f = local[:, :1] * nu + local[:, 1:2] * t1 + local[:, 2:] * t2
    expect = np.r_[f.sum(0), np.cross(p - c, f).sum(0)]
    np.testing.assert_allclose(g @ local.ravel(), expect, atol=1e-12)
    assert grasp_matrix(p, n, c, model="frictionless").shape == (6, 3)
    gs = grasp_matrix(p, n, c, model="soft")
    assert gs.shape == (6, 12)
    np.testing.assert_allclose(gs[:, 3], np.r_[0, 0, 0, nu[0]])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(positions=[[np.nan, 0, 0]]), "positions"),
        (dict(positions=[[1, 0]]), "positions"),
        (dict(normals=[[0, 0, 0]]), "normals"),
        (dict(normals=[[np.inf, 0, 0]]), "normals"),
        (dict(normals=[[1, 0, 0], [0, 1, 0]]), "rows"),
        (dict(center=[0, 0]), "center"),
        (dict(center=[0, 0, np.nan]), "center"),
        (dict(mu=-0.1), "mu"),
        (dict(mu=[0.1, 0.2]), "mu"),
        (dict(mu=np.nan), "mu"),
        (dict(num_edges=2), "num_edges"),
        (dict(num_edges=4.0), "num_edges"),
        (dict(torque_scale=0.0), "torque_scale"),
        (dict(torque_scale=np.inf), "torque_scale"),
        (dict(model="hard"), "model"),
        (dict(model="soft", torsion=-1.0), "torsion"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(kwargs, name):
    args = dict(positions=[[1.0, 0, 0]], normals=[[-1.0, 0, 0]], mu=0.5, center=[0, 0, 0])
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        primitive_wrenches(**args)


def test_zero_contacts_give_an_empty_set():
    w = primitive_wrenches(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3))
    assert w.shape == (0, 6)
    assert grasp_matrix(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3)).shape == (6, 0)


def test_overflowing_geometry_is_a_value_error():
    with pytest.raises(ValueError, match="overflow"):
        primitive_wrenches([[1e308, 1e308, 0]], [[0, 0, 1.0]], 0.5, [-1e308, 0, 0])


@given(
    arg=st.sampled_from(["positions", "normals", "center", "mu"]),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
    k=st.integers(1, 4),
    idx=st.integers(0, 11),
)
@settings(max_examples=60, deadline=None)
def test_non_finite_input_names_the_argument_everywhere(arg, bad, k, idx):
    from grasp_env.mechanics import ferrari_canny, is_force_closure, min_grip_forces

    rng = np.random.default_rng(idx)
    args = dict(positions=rng.normal(size=(k, 3)), normals=rng.normal(size=(k, 3)),
                mu=np.full(k, 0.5), center=np.zeros(3))
    a = np.array(args[arg], dtype=float)
    a.flat[idx % a.size] = bad
    args[arg] = a
    for fn in (primitive_wrenches, ferrari_canny, is_force_closure):
        with pytest.raises(ValueError, match=arg):
            fn(**args)
    with pytest.raises(ValueError, match=arg):
        min_grip_forces(**args, external_wrench=np.zeros(6))


# --------------------------------------------------------------------------- compiled builder
def _random_grasp(rng: np.random.Generator, k: int):
    p = rng.normal(size=(k, 3)) * rng.uniform(0.01, 0.2)
    n = rng.normal(size=(k, 3)) * rng.uniform(0.1, 3.0)  # non-unit normals on purpose
    if rng.random() < 0.3:  # axis-aligned normals: ties in the tangent-basis rule
        n = np.zeros((k, 3))
        n[np.arange(k), rng.integers(0, 3, size=k)] = rng.choice([-1.0, 1.0], size=k)
    c = rng.normal(size=3) * 0.01
    return p, n, c


@pytest.mark.parametrize("model", ["point", "soft", "frictionless"])
def test_compiled_builder_is_bitwise_equal_to_the_numpy_reference(model):
    from grasp_env.mechanics import Grasp

    rng = np.random.default_rng(7)
    for trial in range(300):
        k = int(rng.integers(1, 9))
        p, n, c = _random_grasp(rng, k)
        mu = float(rng.uniform(0.0, 1.0)) if trial % 2 else rng.uniform(0.0, 1.0, size=k)
        torsion = float(rng.uniform(0, 0.01)) if trial % 3 else rng.uniform(0, 0.01, size=k)
        m = int(rng.choice([3, 4, 6, 8]))
        scale = None if trial % 4 else float(rng.uniform(0.01, 1.0))
        g = Grasp(p, n, mu, c, model=model, torsion=torsion, torque_scale=scale)
        ref = primitive_wrenches(g, num_edges=m, backend="reference")
        got = primitive_wrenches(g, num_edges=m, backend="compiled")
        assert got.shape == ref.shape
        assert np.array_equal(got, ref), (trial, np.max(np.abs(got - ref)))
        # the keyword form builds the same Grasp, hence the same wrenches
        old = primitive_wrenches(p, n, mu, c, m, scale, model, torsion)
        assert np.array_equal(old, ref)


def test_compiled_builder_overflow_takes_the_numpy_route_and_its_error():
    from grasp_env.mechanics import Grasp

    g = Grasp(np.array([[1e308, 1e308, 0.0]]), np.array([[0.0, 0.0, 1.0]]), 0.5,
              np.array([-1e308, 0.0, 0.0]), torque_scale=1.0)
    for backend in ("compiled", "reference"):
        with pytest.raises(ValueError, match="overflow"):
            primitive_wrenches(g, backend=backend)
    with pytest.raises(ValueError, match="backend"):
        primitive_wrenches(g, backend="numba")
