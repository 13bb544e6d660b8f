"""``mechanics.statics.TendonStatics`` on the real hand scene: compiled and reference
backends agree, contact torques equal MuJoCo's ``mj_applyFT``, and a model the compiled route
cannot take says why. (The env's own mechanics step is tested in test_env_grasp_mechanics.py.)"""

from __future__ import annotations

import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.mechanics.statics import TendonStatics


def test_compiled_contact_torques_equal_mj_apply_ft(closed_hand):
    import mujoco

    v, cs = closed_hand(2)
    m, d = v.model, v.data
    bodies = m.geom_bodyid[cs.hand_geoms]
    rng = np.random.default_rng(0)
    f = rng.normal(size=(cs.count, 3))
    ref = np.zeros(m.nv)
    for b, p, fi in zip(bodies, cs.positions, f, strict=True):
        mujoco.mj_applyFT(m, d, fi, np.zeros(3), p, int(b), ref)
    statics = TendonStatics(m, v.ids.tendons, v.ids.hand_dof)
    for backend in ("compiled", "reference"):
        mine = statics.contact_torques(d, bodies, cs.positions, f, backend=backend)
        np.testing.assert_allclose(mine, ref[v.ids.hand_dof], atol=1e-12)


@pytest.mark.parametrize("seed", [0, 3])
def test_tendon_statics_backends_agree(seed, closed_hand):
    """TendonStatics: the compiled hinge-chain statics equals the mj_jac reference, with and
    without the T_max bound (BVLS), on the hand's own contacts."""
    from grasp_env.mechanics import Grasp, min_grip_forces

    v, cs = closed_hand(seed)
    m, d, ids = v.model, v.data, v.ids
    statics = TendonStatics(m, ids.tendons, ids.hand_dof)
    assert statics.compiled_unsupported is None
    np.testing.assert_array_equal(statics.qpos_ids, ids.hand_qpos)
    com = d.xipos[ids.object_body]
    grip = min_grip_forces(Grasp(cs.positions, cs.normals, cs.mu, com),
                           np.r_[v.object.mass * m.opt.gravity, 0, 0, 0])
    assert grip.feasible
    bodies = m.geom_bodyid[cs.hand_geoms]
    both = ("compiled", "reference")
    got, ref = (statics.contact_torques(d, bodies, cs.positions, grip.forces, backend=b)
                for b in both)
    np.testing.assert_allclose(got, ref, atol=1e-12)
    got, ref = (statics.spring_torques(d, backend=b) for b in both)
    np.testing.assert_allclose(got, ref, atol=1e-12)
    for t_max in (None, v.t_max):
        got, ref = (statics.tensions(d, bodies, cs.positions, grip.forces, max_tension=t_max,
                                     backend=b) for b in both)
        np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-7)
        assert np.all(got >= 0) and (t_max is None or np.all(got <= t_max))
    with pytest.raises(ValueError, match="backend"):
        statics.tensions(d, bodies, cs.positions, grip.forces, backend="numba")


def test_tendon_statics_says_why_the_compiled_route_is_unavailable():
    import mujoco

    xml = """<mujoco><worldbody><body><joint name="b" type="ball"/><geom size=".1"/>
      <site name="s0" pos="0 0 .1"/></body><site name="s1" pos="0 .1 0"/></worldbody>
      <tendon><spatial name="t"><site site="s0"/><site site="s1"/></spatial></tendon></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    statics = TendonStatics(m, [0], [0, 1, 2])
    assert "not a fixed tendon" in statics.compiled_unsupported
    with pytest.raises(ValueError, match="not a fixed tendon"):
        statics.tensions(d, np.array([1]), np.zeros((1, 3)), np.zeros((1, 3)))
    t = statics.tensions(d, np.array([1]), np.array([[0, 0, 0.1]]), np.array([[0, 0.0, 0]]),
                         backend="reference")
    assert t.shape == (1,) and t[0] >= 0
