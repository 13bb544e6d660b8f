"""Qualities of the applied contact forces (load_margin, friction_margin) against closed forms."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasp_env.mechanics import Grasp, friction_margin, load_margin, min_grip_forces

O = np.zeros(3)
PINCH = np.array([[0.03, 0, 0], [-0.03, 0, 0]])  # normals -p: along -x and +x


def weight(w):
    return np.array([0.0, 0.0, -w, 0.0, 0.0, 0.0])


def pinch(mu):
    return Grasp(PINCH, -PINCH, mu, O)


@given(mu=st.floats(0.05, 2.0), fn=st.floats(0.01, 100.0), w=st.floats(0.01, 100.0))
@settings(max_examples=60, deadline=None)
def test_pinch_load_margin_is_two_mu_fn_over_w_minus_one(mu, fn, w):
    # horizontal normals: all friction can point up, the squeeze pushes nothing along gravity
    forces = np.array([[-fn, 0, 0], [fn, 0, 0]])
    assert load_margin(pinch(mu), forces, weight(w)) == pytest.approx(2 * mu * fn / w - 1,
                                                                      rel=1e-12, abs=1e-12)


def test_load_margin_is_zero_at_the_minimum_grip():
    # the LP's least normal force for the weight leaves exactly no friction to spare
    w, mu = 0.98, 0.3
    g = pinch(mu)
    grip = min_grip_forces(g, weight(w))
    assert load_margin(g, grip.forces, weight(w)) == pytest.approx(0.0, abs=1e-9)


@given(tilt=st.floats(0.0, 1.2), mu=st.floats(0.05, 1.5), fn=st.floats(0.01, 50.0),
       w=st.floats(0.1, 20.0))
@settings(max_examples=60, deadline=None)
def test_wedge_load_margin_counts_the_upward_push(tilt, mu, fn, w):
    # Two faces whose inward normals point up by `tilt` (an apex-down wedge): each normal
    # force pushes up by fn sin(tilt), friction along gravity is at most mu fn cos(tilt).
    n = np.array([[-math.cos(tilt), 0, math.sin(tilt)], [math.cos(tilt), 0, math.sin(tilt)]])
    g = Grasp(PINCH, n, mu, O)
    forces = fn * n
    want = (2 * mu * fn * math.cos(tilt) - abs(w - 2 * fn * math.sin(tilt))) / w
    assert load_margin(g, forces, weight(w)) == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_squeezing_a_wedge_harder_lowers_its_margin_once_it_pushes_out():
    # mu < tan(tilt): past the squeeze that balances the weight, more squeeze pops it out
    tilt, mu, w = 0.5, 0.3, 1.0
    n = np.array([[-math.cos(tilt), 0, math.sin(tilt)], [math.cos(tilt), 0, math.sin(tilt)]])
    g = Grasp(PINCH, n, mu, O)
    margins = [load_margin(g, fn * n, weight(w)) for fn in (0.5, 1.0, 2.0, 4.0)]
    balance = w / (2 * math.sin(tilt))  # fn whose normal forces alone carry the weight
    assert 1.0 < balance < 2.0
    assert margins[2] > margins[3]


def test_no_contact_force_is_minus_one_and_pulling_contacts_give_no_friction():
    g = pinch(0.5)
    assert load_margin(g, np.zeros((2, 3)), weight(2.0)) == -1.0
    pulling = np.array([[5.0, 0, 0], [-5.0, 0, 0]])  # along -n: adhesion, no Coulomb friction
    assert load_margin(g, pulling, weight(2.0)) == -1.0
    assert friction_margin(g, pulling) == 0.0
    empty = Grasp(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, O)
    assert load_margin(empty, np.zeros((0, 3)), weight(1.0)) == -1.0
    assert friction_margin(empty, np.zeros((0, 3))) == 0.0


@given(mu=st.floats(0.05, 2.0), fn=st.floats(0.01, 100.0), share=st.floats(0.0, 1.5),
       angle=st.floats(0, 2 * np.pi))
@settings(max_examples=60, deadline=None)
def test_friction_margin_is_one_minus_the_used_share_of_the_cone(mu, fn, share, angle):
    # both contacts carry tangential force share * mu * fn in some tangent direction
    t = share * mu * fn * np.array([0.0, math.cos(angle), math.sin(angle)])
    forces = np.array([[-fn, 0, 0], [fn, 0, 0]]) + t
    assert friction_margin(pinch(mu), forces) == pytest.approx(1 - share, rel=1e-9, abs=1e-9)


def test_friction_margin_weights_contacts_by_their_friction():
    # contact 1 at its cone boundary with 3x the normal force of the unloaded contact 2
    mu = 0.4
    forces = np.array([[-3.0, 0, 3.0 * mu], [1.0, 0, 0]])
    assert friction_margin(pinch(mu), forces) == pytest.approx(1 - 3 * mu / (4 * mu))
    # frictionless contacts have no friction to spare
    assert friction_margin(pinch(0.0), forces) == 0.0


def test_bad_input_is_named():
    g = pinch(0.5)
    with pytest.raises(ValueError, match="grasp must be a Grasp"):
        load_margin(PINCH, np.zeros((2, 3)), weight(1.0))
    with pytest.raises(ValueError, match="forces must have one row per contact"):
        friction_margin(g, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="forces"):
        friction_margin(g, [[np.nan, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match="nonzero force part"):
        load_margin(g, np.zeros((2, 3)), [0, 0, 0, 1.0, 0, 0])
    with pytest.raises(ValueError, match="load"):
        load_margin(g, np.zeros((2, 3)), [0, 0, -1.0])


def test_assess_reports_both_for_applied_forces():
    from grasp_env.mechanics import assess

    g, load = pinch(0.5), weight(1.0)
    forces = np.array([[-2.0, 0, 0.25], [2.0, 0, 0.75]])
    q = assess(g, load, applied_forces=forces, quality=False)
    assert q.load_margin == load_margin(g, forces, load) == pytest.approx(1.0)
    assert q.friction_margin == friction_margin(g, forces) == pytest.approx(0.5)
    bare = assess(g, load, quality=False)
    assert bare.load_margin is None and bare.friction_margin is None
    moment_only = assess(g, [0, 0, 0, 0.1, 0, 0], applied_forces=forces, quality=False)
    assert moment_only.load_margin is None and moment_only.friction_margin == pytest.approx(0.5)


@given(k=st.integers(0, 12), seed=st.integers(0, 2**32 - 1))
@settings(max_examples=100, deadline=None)
def test_compiled_twin_equals_the_references(k, seed):
    from grasp_env.mechanics import applied_margins

    rng = np.random.default_rng(seed)
    g = Grasp(rng.normal(size=(k, 3)) * 0.03, rng.normal(size=(k, 3)), rng.uniform(0, 1.5, k),
              O)
    forces = rng.normal(size=(k, 3)) * rng.uniform(0.1, 20) + 3 * g.normals  # some pulling
    load = np.r_[rng.normal(size=3) * rng.uniform(0.1, 5), rng.normal(size=3)]
    ref = applied_margins(g, forces, load, backend="reference")
    assert ref == (load_margin(g, forces, load), friction_margin(g, forces))
    np.testing.assert_allclose(applied_margins(g, forces, load), ref, rtol=1e-12, atol=1e-12)


def test_compiled_route_raises_the_reference_errors():
    from grasp_env.mechanics import applied_margins

    g = pinch(0.5)
    with pytest.raises(ValueError, match="nonzero force part"):
        applied_margins(g, np.zeros((2, 3)), np.zeros(6))
    with pytest.raises(ValueError, match="forces"):
        applied_margins(g, np.array([[np.inf, 0, 0], [0, 0, 0]]), weight(1.0))
    with pytest.raises(ValueError, match="backend"):
        applied_margins(g, np.zeros((2, 3)), weight(1.0), backend="fast")
    with pytest.raises(ValueError, match="grasp must be a Grasp"):
        applied_margins(PINCH, np.zeros((2, 3)), weight(1.0))
