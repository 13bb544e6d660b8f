"""The env's fast paths equal the reference mechanics on the real hand scene."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.envs import features as F
from grasp_env.envs.fast_grip import min_total_normal_force, primitive_wrenches
from grasp_env.mechanics import primitive_wrenches as ref_wrenches
from grasp_env.mechanics.statics import (
    contacts_joint_torques,
    spring_torques,
    tendon_tensions_for_torques,
)


def _closed_hand(seed=0, steps=12):
    env = gym.make("grasp_env/GraspCylinder-v0")
    env.reset(seed=seed)
    a = -np.ones(16, dtype=np.float32)
    a[[0, 2, 5, 8, 11]] = 0.0
    for _ in range(steps):
        env.step(a)
    u = env.unwrapped
    cs = F.hand_object_contacts(u.model, u.data, u._obj_mask, u.ids.geom_finger)
    assert cs.count >= 3
    return u, cs


@pytest.mark.parametrize("seed", [0, 1])
def test_fixed_tendon_statics_equals_mechanics_statics(seed):
    u, cs = _closed_hand(seed)
    m, d, ids = u.model, u.data, u.ids
    com = d.xipos[ids.object_body]
    load = np.r_[u.obj.mass * m.opt.gravity, 0, 0, 0]
    ok, _, forces = min_total_normal_force(cs.positions, cs.normals, cs.mu, com, load)
    assert ok
    bodies = m.geom_bodyid[cs.hand_geoms]
    mine = u._statics.tensions(m, d, bodies, cs.positions, forces)
    tau = -contacts_joint_torques(m, d, bodies, cs.positions, -forces)
    ref = tendon_tensions_for_torques(m, d, tau[ids.hand_dof], tendon_ids=ids.tendons,
                                      dof_ids=ids.hand_dof)
    np.testing.assert_allclose(mine, ref.tensions, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(u._statics.spring_torques(d), spring_torques(m, d)[ids.hand_dof],
                               atol=1e-12)


@pytest.mark.parametrize("soft", [False, True])
def test_primitive_wrenches_equal_mechanics(soft):
    u, cs = _closed_hand()
    com = u.data.xipos[u.ids.object_body]
    tor = np.full(cs.count, 0.004)
    mine = primitive_wrenches(cs.positions, cs.normals, cs.mu, com, 8, 0.05, soft=soft,
                              torsion=tor)
    ref = ref_wrenches(cs.positions, cs.normals, cs.mu, com, 8, 0.05,
                       model="soft" if soft else "point", torsion=tor if soft else 0.0)
    np.testing.assert_allclose(mine, ref, atol=1e-12)


def test_env_epsilon_equals_mechanics_ferrari_canny_on_fresh_contacts():
    from grasp_env.mechanics import ferrari_canny

    u, cs = _closed_hand()
    u._cache_key = None  # force a refresh on the current contacts
    com = u.data.xipos[u.ids.object_body]
    rot = u.data.xmat[u.ids.object_body].reshape(3, 3)
    u._mechanics(cs, com, (cs.positions - com) @ rot, cs.normals @ rot)
    ref = ferrari_canny(cs.positions, cs.normals, cs.mu, com, num_edges=8,
                        torque_scale=u._length)
    assert u._epsilon == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert u._epsilon > 0


def test_compiled_contact_torques_equal_mj_apply_ft():
    import mujoco

    u, cs = _closed_hand(2)
    m, d = u.model, u.data
    bodies = m.geom_bodyid[cs.hand_geoms]
    rng = np.random.default_rng(0)
    f = rng.normal(size=(cs.count, 3))
    ref = np.zeros(m.nv)
    for b, p, fi in zip(bodies, cs.positions, f, strict=True):
        mujoco.mj_applyFT(m, d, fi, np.zeros(3), p, int(b), ref)
    mine = u._statics.contact_torques(d, bodies, cs.positions, f)
    np.testing.assert_allclose(mine, ref[u.ids.hand_dof], atol=1e-12)


def test_soft_finger_contacts_use_the_soft_model_with_contact_torsion():
    from grasp_env.mechanics import ferrari_canny

    env = gym.make("grasp_env/GraspCylinder-v0", object_condim=4, torsion=0.004)
    u = env.unwrapped
    env.reset(seed=0)
    a = -np.ones(16, dtype=np.float32)
    a[[0, 2, 5, 8, 11]] = 0.0
    for _ in range(12):
        env.step(a)
    cs = F.hand_object_contacts(u.model, u.data, u._obj_mask, u.ids.geom_finger)
    assert cs.contact_model == "soft" and np.allclose(cs.torsion, 0.004)
    com = u.data.xipos[u.ids.object_body]
    rot = u.data.xmat[u.ids.object_body].reshape(3, 3)
    u._cache_key = None
    u._mechanics(cs, com, (cs.positions - com) @ rot, cs.normals @ rot)
    ref = ferrari_canny(cs.positions, cs.normals, cs.mu, com, num_edges=8,
                        torque_scale=u._length, model="soft", torsion=cs.torsion)
    assert u._epsilon == pytest.approx(ref, rel=1e-9) and ref > 0


@pytest.mark.parametrize("seed", [0, 3])
def test_tendon_statics_backends_agree(seed):
    """TendonStatics: the compiled hinge-chain statics equals the mj_jac reference, with and
    without the T_max bound (BVLS), on the hand's own contacts."""
    from grasp_env.mechanics import Grasp, min_grip_forces
    from grasp_env.mechanics.statics import TendonStatics

    u, cs = _closed_hand(seed)
    m, d, ids = u.model, u.data, u.ids
    statics = TendonStatics(m, ids.tendons, ids.hand_dof)
    assert statics.compiled_unsupported is None
    np.testing.assert_array_equal(statics.qpos_ids, ids.hand_qpos)
    com = d.xipos[ids.object_body]
    grip = min_grip_forces(Grasp(cs.positions, cs.normals, cs.mu, com),
                           np.r_[u.obj.mass * m.opt.gravity, 0, 0, 0])
    assert grip.feasible
    bodies = m.geom_bodyid[cs.hand_geoms]
    both = ("compiled", "reference")
    got, ref = (statics.contact_torques(d, bodies, cs.positions, grip.forces, backend=b)
                for b in both)
    np.testing.assert_allclose(got, ref, atol=1e-12)
    got, ref = (statics.spring_torques(d, backend=b) for b in both)
    np.testing.assert_allclose(got, ref, atol=1e-12)
    for t_max in (None, _t_max(u)):
        got, ref = (statics.tensions(d, bodies, cs.positions, grip.forces, max_tension=t_max,
                                     backend=b) for b in both)
        np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-7)
        assert np.all(got >= 0) and (t_max is None or np.all(got <= t_max))
    with pytest.raises(ValueError, match="backend"):
        statics.tensions(d, bodies, cs.positions, grip.forces, backend="numba")


def _t_max(u):
    """Each tendon's T_max (N), from the actuator control ranges."""
    from grasp_env.envs import scene as S

    return S.tendon_max_tensions(u.model, u.ids.actuators)


def test_tendon_statics_says_why_the_compiled_route_is_unavailable():
    import mujoco

    from grasp_env.mechanics.statics import TendonStatics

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
