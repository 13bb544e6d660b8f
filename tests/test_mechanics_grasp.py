"""The Grasp value: validated once (errors name the field), frozen, same fields by either route."""

import numpy as np
import pytest

from grasp_env.mechanics import Grasp, ferrari_canny, is_force_closure, min_grip_forces
from grasp_env.mechanics.grasp import checked_fields, compiled_fields

P = np.array([[0.03, 0.0, 0.0], [-0.015, 0.026, 0.0], [-0.015, -0.026, 0.01]])
N = -P / np.linalg.norm(P, axis=1, keepdims=True)


def _fields(g: Grasp) -> tuple:
    return tuple(getattr(g, f) for f in Grasp.__slots__)


def _same(a: tuple, b: tuple) -> bool:
    return all(np.array_equal(x, y) and np.asarray(x).dtype == np.asarray(y).dtype
               for x, y in zip(a, b, strict=True))


def test_fields_are_validated_copies_and_read_only():
    p, n = P.copy(), 2.0 * N
    g = Grasp(p, n, 0.5, np.zeros(3), model="soft", torsion=0.002)
    p[0, 0] = 9.0
    assert g.positions[0, 0] == 0.03  # a copy, not a view
    np.testing.assert_allclose(np.linalg.norm(g.normals, axis=1), 1.0, rtol=1e-15)
    assert g.mu.shape == (3,) and g.torsion.shape == (3,) and g.count == 3
    assert g.torque_scale == pytest.approx(np.linalg.norm(P, axis=1).max(), rel=1e-15)
    with pytest.raises(ValueError):
        g.positions[0, 0] = 1.0
    with pytest.raises(AttributeError, match="frozen"):
        g.mu = np.zeros(3)
    assert g == Grasp(P, 2.0 * N, [0.5] * 3, np.zeros(3), model="soft", torsion=0.002)
    assert g != Grasp(P, N, 0.5, np.zeros(3))


@pytest.mark.parametrize("seed", range(6))
def test_compiled_validation_gives_the_numpy_fields_bitwise(seed):
    rng = np.random.default_rng(seed)
    for trial in range(100):
        k = int(rng.integers(1, 9))
        p = rng.normal(size=(k, 3)) * rng.uniform(0.01, 0.2)
        n = rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-200, 200)
        c = rng.normal(size=3) * 0.01
        mu = float(rng.uniform(0, 1)) if trial % 2 else rng.uniform(0, 1, k)
        tor = float(rng.uniform(0, 0.01)) if trial % 3 else rng.uniform(0, 0.01, k)
        scale = None if trial % 4 else float(rng.uniform(0.01, 1.0))
        args = (p, n, mu, c, "point", tor, scale)
        fast = compiled_fields(*args)
        assert fast is not None
        assert _same(fast, checked_fields(*args))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(positions=np.array([[np.nan, 0, 0]])), "positions"),
        (dict(normals=np.zeros((1, 3))), "normals"),
        (dict(center=np.array([0, 0, np.inf])), "center"),
        (dict(mu=-1.0), "mu"),
        (dict(mu=np.array([np.nan])), "mu"),
        (dict(torsion=-0.1), "torsion"),
        (dict(model="hard"), "model"),
        (dict(torque_scale=-1.0), "torque_scale"),
        (dict(torque_scale=True), "torque_scale"),
        (dict(positions=np.array([[1e308, 0, 0]]), center=np.array([-1e308, 0, 0])),
         "overflow"),
    ],
)
def test_bad_fields_raise_naming_the_field_on_the_fast_route_too(kwargs, name):
    args = dict(positions=np.array([[0.01, 0.0, 0.0]]), normals=np.array([[-1.0, 0.0, 0.0]]),
                mu=0.5, center=np.zeros(3))
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        Grasp(**args)


def test_functions_take_a_grasp_or_the_keyword_form_alike():
    g = Grasp(P, N, 0.6, np.zeros(3))
    assert ferrari_canny(g) == ferrari_canny(P, N, 0.6, np.zeros(3)) > 0
    assert is_force_closure(g, num_edges=4) == is_force_closure(P, N, 0.6, np.zeros(3), 4)
    load = np.array([0, 0, -1.0, 0, 0, 0])
    a, b = min_grip_forces(g, load), min_grip_forces(P, N, 0.6, np.zeros(3), load)
    assert a.total_normal_force == b.total_normal_force
    np.testing.assert_array_equal(a.forces, b.forces)
