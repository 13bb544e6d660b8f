"""Tendon statics on MuJoCo models: J^T f, tendon Jacobians, NNLS tensions, the seed's case.

The fixture is a planar 3-link tendon finger built here with MjSpec (no dependency on the
hand): hinge joints about y, fixed tendons i = 0..2 spanning joints 0..i with coefficients
-d (so a pulling tendon flexes the joints towards positive angles), one gear-1 motor per
tendon, joint springs, and a spatial tendon routed over sites whose moment arms vary with
the configuration.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from statics_helpers import body_contact_forces, body_contact_joint_torques

from grasp_env.mechanics.statics import (
    contact_joint_torques,
    contacts_joint_torques,
    gravity_torques,
    joint_spring_torques,
    seed_joint_split,
    seed_tendon_torque,
    spring_torques,
    static_holding_torques,
    tendon_moment_arms,
    tendon_spring_forces,
    tendon_tensions_for_torques,
)

LINKS = (0.045, 0.030, 0.022)  # m
ARMS = (0.010, 0.008, 0.006)  # m, tendon moment arms at each joint
STIFF = (0.30, 0.20, 0.10)  # N m / rad
SPRINGREF = (0.10, -0.05, 0.20)  # rad
HINGE = mujoco.mjtJoint.mjJNT_HINGE


def _finger_spec(wall: bool = False, spatial: bool = True) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.gravity = [0.0, 0.0, -9.81]
    parent = spec.worldbody
    pos = [0.0, 0.0, 0.2]
    for i, length in enumerate(LINKS):
        body = parent.add_body(name=f"link{i}", pos=pos)
        body.add_joint(name=f"j{i}", type=HINGE, axis=[0, 1, 0],
                       stiffness=[STIFF[i], 0, 0], springref=SPRINGREF[i], damping=[0.01, 0, 0])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, length, 0, 0],
                      size=[0.006, 0, 0], mass=0.02 + 0.01 * i)
        body.add_site(name=f"s{i}a", pos=[0.3 * length, 0, 0.009])
        body.add_site(name=f"s{i}b", pos=[0.8 * length, 0, 0.007])
        parent, pos = body, [length, 0.0, 0.0]
    parent.add_geom(name="tip", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[LINKS[-1], 0, 0],
                    size=[0.008, 0, 0], mass=0.005)
    spec.worldbody.add_site(name="base", pos=[-0.01, 0, 0.21])
    for t in range(3):
        tendon = spec.add_tendon(name=f"t{t}")
        for j in range(t + 1):
            tendon.wrap_joint(f"j{j}", -ARMS[j])
        act = spec.add_actuator(name=f"m{t}", trntype=mujoco.mjtTrn.mjTRN_TENDON, target=f"t{t}")
        act.set_to_motor()
    if spatial:
        sp = spec.add_tendon(name="spatial")
        for name in ("base", "s0a", "s0b", "s1a", "s1b", "s2a"):
            sp.wrap_site(name)
    if wall:
        spec.worldbody.add_geom(name="wall", type=mujoco.mjtGeom.mjGEOM_BOX,
                                pos=[0.09, 0, 0.14], size=[0.02, 0.03, 0.02])
    return spec


@pytest.fixture(scope="module")
def finger():
    model = _finger_spec().compile()
    data = mujoco.MjData(model)
    data.qpos[:] = [0.4, 0.7, 0.5]
    mujoco.mj_forward(model, data)
    return model, data


# ------------------------------------------------------------------ J^T f vs MuJoCo
def test_contact_torques_match_mj_applyFT(finger):
    model, data = finger
    rng = np.random.default_rng(0)
    for body in ("link0", "link1", "link2"):
        bid = model.body(body).id
        point = data.xpos[bid] + rng.normal(scale=0.01, size=3)
        force = rng.normal(size=3)
        torque = rng.normal(size=3) * 0.01
        expected = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, force, np.zeros(3), point, bid, expected)
        np.testing.assert_allclose(contact_joint_torques(model, data, body, point, force),
                                   expected, atol=1e-14)
        expected_ft = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, force, torque, point, bid, expected_ft)
        np.testing.assert_allclose(
            contact_joint_torques(model, data, bid, point, force, torque), expected_ft,
            atol=1e-14)


def test_contact_torque_closed_form_single_link(finger):
    """A vertical force at the tip of link 0 about a hinge along y: tau = -(p - a)_x f_z."""
    model, data = finger
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    body = spec.worldbody.add_body(name="bar")
    body.add_joint(name="h", type=HINGE, axis=[0, 1, 0])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.1, 0, 0],
                  size=[0.01, 0, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    tau = contact_joint_torques(m, d, "bar", [0.1, 0, 0], [0, 0, 2.0])
    # rotation about +y of r = (0.1, 0, 0) by dq moves the point by dq * (y x r) = -0.1 z
    np.testing.assert_allclose(tau, [-0.2], atol=1e-15)


def test_contacts_list_sums(finger):
    model, data = finger
    pts = np.array([data.xpos[1], data.xpos[3] + [0.01, 0, 0]])
    frc = np.array([[0, 0, 1.0], [0.5, 0, -1.0]])
    total = contacts_joint_torques(model, data, ["link0", "link2"], pts, frc)
    single = (contact_joint_torques(model, data, "link0", pts[0], frc[0])
              + contact_joint_torques(model, data, "link2", pts[1], frc[1]))
    np.testing.assert_allclose(total, single, atol=1e-15)


def test_body_contact_forces_sign_on_resting_box():
    """A box resting on the floor: floor contacts push it up with its weight."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    box = spec.worldbody.add_body(name="box", pos=[0, 0, 0.05])
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.04, 0.05], mass=0.3)
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    contacts = body_contact_forces(model, data, "box", other=0)
    assert contacts.forces.shape[0] >= 3
    weight = 0.3 * 9.81
    np.testing.assert_allclose(contacts.forces.sum(axis=0), [0, 0, weight], atol=1e-3 * weight)
    # the floor (world, geom1) feels the opposite force
    world_side = body_contact_forces(model, data, 0, other="box")
    np.testing.assert_allclose(world_side.forces, -contacts.forces, atol=1e-15)
    # the free joint's first three dofs are world-frame translation: tau = sum of forces
    tau = body_contact_joint_torques(model, data, "box", other=0)
    np.testing.assert_allclose(tau, data.qfrc_constraint, atol=1e-10)


@pytest.mark.parametrize("condim", [3, 4])
def test_body_contact_joint_torques_equal_qfrc_constraint(condim):
    """Finger tip pressed into a fixed wall by its tendons: our J^T f == MuJoCo's."""
    spec = _finger_spec(wall=True, spatial=False)
    spec.geom("tip").condim = condim
    spec.geom("wall").condim = condim
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = [0.5, 0.4, 0.3]
    data.ctrl[:] = [-2.0, -1.0, -0.5]  # pulling tensions
    for _ in range(3000):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    contacts = body_contact_forces(model, data, "link2", other=0)
    assert contacts.forces.shape[0] >= 1, "fixture should touch the wall"
    assert np.linalg.norm(contacts.forces.sum(axis=0)) > 0.1  # N, a real press
    assert np.all(np.abs(data.qpos - [0.5, 0.4, 0.3]) < 2.0)
    assert np.all(data.efc_type[: data.nefc] != mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT)
    tau = body_contact_joint_torques(model, data, "link2", other=0)
    np.testing.assert_allclose(tau, data.qfrc_constraint, atol=1e-9)
    # the wall pushes the tip back (up / away): the force has a positive normal part
    frame = np.asarray(data.contact[contacts.contact_ids[0]].frame).reshape(3, 3)
    normal_into_tip = frame[0] if data.contact[contacts.contact_ids[0]].geom2 == \
        model.geom("tip").id else -frame[0]
    assert contacts.forces[0] @ normal_into_tip > 0


def test_body_contact_forces_no_contacts(finger):
    model, data = finger
    c = body_contact_forces(model, data, "link2")
    assert c.forces.shape == (0, 3) and c.points.shape == (0, 3)
    np.testing.assert_array_equal(body_contact_joint_torques(model, data, "link2"),
                                  np.zeros(model.nv))


# ------------------------------------------------------------------ tendon Jacobians
def _tendon_jacobian_by_differences(model: mujoco.MjModel, qpos: np.ndarray,
                                    h: float = 1e-6) -> np.ndarray:
    """d ten_length / d qvel at ``qpos`` by central differences of step ``h``, each step taken
    with ``mj_integratePos`` (a plain ``qpos + h`` on hinges and slides, on the manifold for
    free and ball joints): the reference the analytic tendon Jacobian is checked against."""
    scratch = mujoco.MjData(model)
    fd = np.zeros((model.ntendon, model.nv))
    for j in range(model.nv):
        lengths = []
        for sign in (1.0, -1.0):
            scratch.qpos[:] = qpos
            dq = np.zeros(model.nv)
            dq[j] = sign * h
            mujoco.mj_integratePos(model, scratch.qpos, dq, 1.0)
            mujoco.mj_kinematics(model, scratch)
            mujoco.mj_comPos(model, scratch)
            mujoco.mj_tendon(model, scratch)
            lengths.append(scratch.ten_length.copy())
        fd[:, j] = (lengths[0] - lengths[1]) / (2 * h)
    return fd


def test_fixed_tendon_jacobian_is_coefficients(finger):
    model, data = finger
    jac = tendon_moment_arms(model, data)
    assert jac.shape == (model.ntendon, model.nv)
    expected = np.zeros((3, 3))
    for t in range(3):
        expected[t, : t + 1] = -np.asarray(ARMS[: t + 1])
    np.testing.assert_array_equal(jac[:3], expected)


@pytest.mark.parametrize("qpos", [[0.4, 0.7, 0.5], [0.0, 0.0, 0.0], [1.1, -0.3, 0.9]])
def test_tendon_jacobian_matches_finite_differences(qpos):
    model = _finger_spec().compile()
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    jac = tendon_moment_arms(model, data)
    assert np.abs(jac[3]).max() > 1e-3  # the spatial tendon really depends on q
    np.testing.assert_allclose(jac, _tendon_jacobian_by_differences(model, qpos), atol=1e-8)


def test_actuator_sign_convention(finger):
    """ctrl = -T on gear-1 tendon motors gives qfrc_actuator = -J^T T (pulling = negative)."""
    model, _ = finger
    data = mujoco.MjData(model)
    data.qpos[:] = [0.4, 0.7, 0.5]
    tensions = np.array([3.0, 1.5, 0.7])
    data.ctrl[:] = -tensions
    mujoco.mj_forward(model, data)
    jac = tendon_moment_arms(model, data)[:3]
    np.testing.assert_allclose(data.qfrc_actuator, -jac.T @ tensions, atol=1e-14)
    assert np.all(data.qfrc_actuator > 0)  # pulling flexes every joint (positive q)


# ------------------------------------------------------------------ springs
def test_spring_torques_match_mujoco(finger):
    model, data = finger
    expected = -np.asarray(STIFF) * (data.qpos - np.asarray(SPRINGREF))
    np.testing.assert_allclose(joint_spring_torques(model, data.qpos), expected, atol=1e-15)
    np.testing.assert_allclose(spring_torques(model, data), data.qfrc_spring, atol=1e-14)


def test_tendon_and_ball_springs_match_mujoco():
    spec = _finger_spec()
    spec.tendon("t1").stiffness = [40.0, 0, 0]
    spec.tendon("t1").springlength = [-0.012, -0.004]
    spec.tendon("spatial").stiffness = [15.0, 0, 0]
    spec.tendon("spatial").springlength = [0.05, 0.05]
    ball = spec.body("link2").add_body(name="ballbody", pos=[0.02, 0, 0])
    ball.add_joint(name="ball", type=mujoco.mjtJoint.mjJNT_BALL, stiffness=[0.05, 0, 0])
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.004, 0, 0], mass=0.001)
    model = spec.compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        data.qpos[:3] = rng.uniform(-0.5, 1.2, size=3)
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        mujoco.mj_forward(model, data)
        forces = tendon_spring_forces(model, data)
        assert np.count_nonzero(forces) >= 1
        np.testing.assert_allclose(spring_torques(model, data), data.qfrc_spring, atol=1e-13)


def test_nonlinear_springs_rejected(finger):
    model, data = finger
    m2 = _finger_spec().compile()
    m2.jnt_stiffnesspoly[0] = [0.1, 0.0]
    with pytest.raises(ValueError, match="jnt_stiffnesspoly"):
        spring_torques(m2, data)
    with pytest.raises(ValueError, match="qpos"):
        joint_spring_torques(model, np.zeros(2))


# ------------------------------------------------------------------ tensions for torques
def test_nnls_reproduces_feasible_torques(finger):
    model, data = finger
    jac = tendon_moment_arms(model, data)[:3]
    true_t = np.array([2.0, 0.5, 1.25])
    tau_s = spring_torques(model, data)
    tau_req = -jac.T @ true_t + tau_s
    res = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=[0, 1, 2])
    assert res.feasible
    assert np.all(res.tensions >= 0)
    np.testing.assert_allclose(res.tensions, true_t, rtol=1e-10)
    assert res.residual_norm < 1e-12
    # the same without springs: the tendons alone must give tau_req
    res2 = tendon_tensions_for_torques(model, data, -jac.T @ true_t, tendon_ids=[0, 1, 2],
                                       include_springs=False)
    np.testing.assert_allclose(res2.tensions, true_t, rtol=1e-10)
    np.testing.assert_array_equal(res2.spring_torques, np.zeros(3))


def test_tensions_hold_the_finger_against_a_tip_force(finger):
    """End to end, gravity on: NNLS tensions fed to the motors give qacc = 0 in MuJoCo."""
    model, _ = finger
    data = mujoco.MjData(model)
    data.qpos[:] = [0.4, 0.7, 0.5]
    mujoco.mj_forward(model, data)
    tip = data.geom_xpos[model.geom("tip").id].copy()
    f_ext = np.array([0.0, 0.0, 5.0])  # an object pushing the flexed tip up, N
    tau_req = static_holding_torques(model, data, ["link2"], tip[None], f_ext[None])
    res = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=[0, 1, 2])
    assert res.feasible and np.all(res.tensions > 0)
    data.ctrl[:] = res.actuator_forces
    mujoco.mj_applyFT(model, data, f_ext, np.zeros(3), tip, model.body("link2").id,
                      data.qfrc_applied)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator, res.tendon_torques, atol=1e-14)
    np.testing.assert_allclose(data.qacc, 0.0, atol=1e-8)
    # without the tip force the same tensions would accelerate the finger
    data.qfrc_applied[:] = 0.0
    mujoco.mj_forward(model, data)
    assert np.abs(data.qacc).max() > 1.0


def test_gravity_torques_match_qfrc_bias(finger):
    model, _ = finger
    data = mujoco.MjData(model)
    data.qpos[:] = [0.2, 1.0, -0.3]
    data.qvel[:] = [3.0, -2.0, 1.0]  # ignored by gravity_torques
    mujoco.mj_forward(model, data)
    tau_g = gravity_torques(model, data)
    ref = mujoco.MjData(model)
    ref.qpos[:] = data.qpos
    mujoco.mj_forward(model, ref)
    np.testing.assert_allclose(tau_g, -ref.qfrc_bias, atol=1e-14)
    np.testing.assert_allclose(static_holding_torques(model, data), ref.qfrc_bias, atol=1e-14)


@pytest.mark.parametrize("actuated", [False, True])
def test_gravity_torques_with_gravcomp(actuated):
    spec = _finger_spec()
    spec.body("link1").gravcomp = 0.6
    if actuated:
        spec.joint("j0").actgravcomp = True
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = [0.2, 1.0, -0.3]
    mujoco.mj_forward(model, data)
    passive = np.array([not actuated, True, True])
    expected = -data.qfrc_bias + np.where(passive, data.qfrc_gravcomp, 0.0)
    assert np.abs(data.qfrc_gravcomp).max() > 1e-4
    np.testing.assert_allclose(gravity_torques(model, data), expected, atol=1e-14)
    np.testing.assert_allclose(gravity_torques(model, data, include_gravcomp=False),
                               -data.qfrc_bias, atol=1e-14)


def test_pushing_torque_is_infeasible(finger):
    model, data = finger
    # extension at every joint would need the tendons to push
    tau_req = np.array([-0.01, -0.01, -0.01])
    res = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=[0, 1, 2],
                                      include_springs=False)
    assert not res.feasible
    assert res.residual_norm > 1e-3
    np.testing.assert_array_equal(res.tensions, np.zeros(3))
    np.testing.assert_allclose(res.residual, -tau_req, atol=1e-15)


def test_max_tension_bounds(finger):
    model, data = finger
    jac = tendon_moment_arms(model, data)[:3]
    true_t = np.array([2.0, 0.5, 1.25])
    tau_req = -jac.T @ true_t
    ok = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=[0, 1, 2],
                                     include_springs=False, max_tension=5.0)
    assert ok.feasible
    np.testing.assert_allclose(ok.tensions, true_t, rtol=1e-8)
    capped = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=[0, 1, 2],
                                         include_springs=False, max_tension=[1.0, 5.0, 5.0])
    assert not capped.feasible
    assert np.all(capped.tensions <= [1.0, 5.0, 5.0]) and np.all(capped.tensions >= 0)
    assert capped.residual_norm > 1e-4


def test_dof_subset(finger):
    model, data = finger
    jac = tendon_moment_arms(model, data)
    tau_full = -jac[[0, 1]].T @ np.array([1.0, 2.0])
    res = tendon_tensions_for_torques(model, data, tau_full[:2], tendon_ids=[0, 1],
                                      dof_ids=[0, 1], include_springs=False)
    assert res.feasible
    np.testing.assert_allclose(res.tensions, [1.0, 2.0], rtol=1e-10)
    assert res.residual.shape == (2,)


# ------------------------------------------------------------------ the seed's special case
def _two_joint_one_tendon(alpha: float, beta: float, d: float) -> tuple:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    parent = spec.worldbody
    for i in range(2):
        body = parent.add_body(name=f"p{i}", pos=[0.04 * i, 0, 0])
        body.add_joint(name=f"q{i}", type=HINGE, axis=[0, 1, 0])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.04, 0, 0],
                      size=[0.005, 0, 0])
        parent = body
    tendon = spec.add_tendon(name="cable")
    tendon.wrap_joint("q0", -alpha * d)
    tendon.wrap_joint("q1", -beta * d)
    act = spec.add_actuator(name="pull", trntype=mujoco.mjtTrn.mjTRN_TENDON, target="cable")
    act.set_to_motor()
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = [0.3, 0.6]
    mujoco.mj_forward(model, data)
    return model, data


def test_seed_special_case_equivalence():
    alpha, beta, d, tension = 0.6, 0.4, 0.012, 7.5
    model, data = _two_joint_one_tendon(alpha, beta, d)
    tau = seed_tendon_torque(tension, d)
    assert tau == pytest.approx(tension * d)
    tau1, tau2 = seed_joint_split(tau, alpha, beta)
    # forward: the general -J^T T equals the seed's split, and so does MuJoCo's actuator
    jac = tendon_moment_arms(model, data)
    np.testing.assert_allclose(-jac.T @ [tension], [tau1, tau2], rtol=1e-14)
    data.ctrl[0] = -tension
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator, [tau1, tau2], rtol=1e-14)
    # inverse: the NNLS recovers T = tau / d from the seed's torques
    res = tendon_tensions_for_torques(model, data, [tau1, tau2])
    assert res.feasible
    assert res.tensions[0] == pytest.approx(tension, rel=1e-12)
    # a torque off the (alpha, beta) ray cannot be made by one tendon
    off = tendon_tensions_for_torques(model, data, [tau1, -tau2])
    assert not off.feasible and off.residual_norm > 1e-3


def test_seed_functions_validate():
    np.testing.assert_allclose(seed_tendon_torque([1.0, 2.0], 0.01), [0.01, 0.02])
    with pytest.raises(ValueError, match="tension"):
        seed_tendon_torque(-1.0, 0.01)
    with pytest.raises(ValueError, match="d must"):
        seed_tendon_torque(1.0, np.nan)
    with pytest.raises(ValueError, match="alpha"):
        seed_joint_split(1.0, np.inf, 0.5)


# ------------------------------------------------------------------ bad input
def test_bad_inputs_name_the_argument(finger):
    model, data = finger
    with pytest.raises(ValueError, match="body_id_or_name"):
        contact_joint_torques(model, data, "no_such_body", [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="body_id_or_name"):
        contact_joint_torques(model, data, 99, [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="point"):
        contact_joint_torques(model, data, 1, [0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="force"):
        contact_joint_torques(model, data, 1, [0, 0, 0], [0, np.nan, 1])
    with pytest.raises(ValueError, match="forces"):
        contacts_joint_torques(model, data, [1], np.zeros((1, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="tau_required"):
        tendon_tensions_for_torques(model, data, [0.0, 0.0])
    with pytest.raises(ValueError, match="tau_required"):
        tendon_tensions_for_torques(model, data, [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="tendon_ids"):
        tendon_tensions_for_torques(model, data, np.zeros(3), tendon_ids=[7])
    with pytest.raises(ValueError, match="tendon_ids"):
        tendon_tensions_for_torques(model, data, np.zeros(3), tendon_ids=[0, 0])
    with pytest.raises(ValueError, match="dof_ids"):
        tendon_tensions_for_torques(model, data, np.zeros(1), dof_ids=[-1])
    with pytest.raises(ValueError, match="max_tension"):
        tendon_tensions_for_torques(model, data, np.zeros(3), max_tension=-1.0)
    with pytest.raises(ValueError, match="other"):
        body_contact_forces(model, data, "link1", other="link1")
    with pytest.raises(ValueError, match="points and forces"):
        static_holding_torques(model, data, ["link1"])
    with pytest.raises(ValueError, match="bodies"):
        static_holding_torques(model, data, points=np.zeros((1, 3)), forces=np.zeros((1, 3)))


# ------------------------------------------------------------------ the project's hand
def _hand_model() -> mujoco.MjModel:
    """The project's hand, compiled (tests only: the mechanics never import the hand)."""
    from grasp_env.hand import HandParams, build_hand

    return build_hand(HandParams()).compile()


def test_statics_on_the_hand_model():
    model = _hand_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    lo, hi = model.jnt_range.T
    limited = model.jnt_limited.astype(bool)
    q = np.where(limited, lo + rng.uniform(0.2, 0.8, model.njnt) * (hi - lo), 0.0)
    for j in range(model.njnt):
        if int(model.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                      int(mujoco.mjtJoint.mjJNT_SLIDE)):
            data.qpos[model.jnt_qposadr[j]] = q[j]
    mujoco.mj_forward(model, data)
    assert model.ntendon > 0
    jac = tendon_moment_arms(model, data)
    np.testing.assert_allclose(jac, _tendon_jacobian_by_differences(model, data.qpos),
                               atol=1e-8)
    np.testing.assert_allclose(spring_torques(model, data), data.qfrc_spring, atol=1e-10)
    # tensions reproduce a torque the tendons can make, and the actuators agree
    tendon_acts = [a for a in range(model.nu)
                   if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON)]
    assert tendon_acts
    tids = np.array([model.actuator_trnid[a, 0] for a in tendon_acts])
    true_t = rng.uniform(0.5, 3.0, size=tids.size)
    tau_req = -jac[tids].T @ true_t + spring_torques(model, data)
    res = tendon_tensions_for_torques(model, data, tau_req, tendon_ids=tids)
    assert res.feasible and np.all(res.tensions >= 0)
    np.testing.assert_allclose(res.tendon_torques, -jac[tids].T @ true_t, atol=1e-9)
    # J^T f on a fingertip body against mj_applyFT
    leaf = [b for b in range(1, model.nbody) if b not in set(model.body_parentid[1:])]
    for b in leaf[:3]:
        point = data.xpos[b] + [0.003, -0.002, 0.001]
        expected = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, np.array([0.3, -1.0, 0.5]), np.zeros(3), point, b,
                          expected)
        np.testing.assert_allclose(
            contact_joint_torques(model, data, b, point, [0.3, -1.0, 0.5]), expected,
            atol=1e-13)


def test_contact_torques_on_the_hand_scene():
    """Hand closing on the scene's object: our sum of J^T f over every body's contacts equals
    MuJoCo's contact-row generalised force J_efc^T f_efc (elliptic cones in the scene)."""
    from grasp_env.hand.scene import build_scene

    model = build_scene().compile()
    data = mujoco.MjData(model)
    for a in range(model.nu):
        if "flexor" in model.actuator(a).name:
            data.ctrl[a] = 0.3 * model.actuator_ctrlrange[a, 0]  # pull
    for _ in range(600):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    assert data.ncon >= 2, "the closing hand should touch the object"
    ours = sum(body_contact_joint_torques(model, data, b) for b in range(model.nbody))
    nefc = data.nefc
    jac = np.zeros((nefc, model.nv))
    if mujoco.mj_isSparse(model):
        mujoco.mju_sparse2dense(jac, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr,
                                data.efc_J_colind)
    else:
        jac[:] = np.asarray(data.efc_J).reshape(nefc, model.nv)
    contact_types = [int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS),
                     int(mujoco.mjtConstraint.mjCNSTR_CONTACT_PYRAMIDAL),
                     int(mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC)]
    rows = np.isin(data.efc_type[:nefc], contact_types)
    reference = jac[rows].T @ data.efc_force[:nefc][rows]
    assert np.abs(reference).max() > 1e-3
    np.testing.assert_allclose(ours, reference, atol=1e-12)


def test_tensions_recovered_from_a_settled_hand_grasp():
    """Close the scene's hand with known flexor tensions, let it settle on the object, then
    recover the tensions from the joint-space balance with NNLS over all 16 tendons."""
    from grasp_env.hand.scene import build_scene

    model = build_scene().compile()
    data = mujoco.MjData(model)
    assert all(int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON)
               for a in range(model.nu))
    for a in range(model.nu):
        if "flexor" in model.actuator(a).name:
            data.ctrl[a] = 0.3 * model.actuator_ctrlrange[a, 0]  # pull
    applied = -model.actuator_gear[:, 0] * data.ctrl  # tendon tensions, N (motor gain 1)
    assert applied.max() > 1.0
    for _ in range(2500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(-data.actuator_force, applied, atol=1e-12)
    obj = model.body("object").id
    hand_dofs = np.array([i for i in range(model.nv) if model.dof_bodyid[i] != obj])
    tids = model.actuator_trnid[:, 0]
    # quasi-static: contacts, limits and gravity only (the hand is nearly at rest)
    assert np.abs(data.qvel[hand_dofs]).max() < 0.05
    tau_static = -data.qfrc_constraint - gravity_torques(model, data)
    res = tendon_tensions_for_torques(model, data, tau_static[hand_dofs], tendon_ids=tids,
                                      dof_ids=hand_dofs)
    assert np.all(res.tensions >= 0)
    np.testing.assert_allclose(res.tensions, applied, atol=0.05)  # N, of ~12 N applied
    # exact: add the residual motion M qdd + c - (damping + gravcomp) and the match is exact
    m_qacc = np.zeros(model.nv)
    mujoco.mj_mulM(model, data, m_qacc, data.qacc)
    tau_exact = (m_qacc + data.qfrc_bias - data.qfrc_passive + data.qfrc_spring
                 - data.qfrc_constraint)
    exact = tendon_tensions_for_torques(model, data, tau_exact[hand_dofs], tendon_ids=tids,
                                        dof_ids=hand_dofs)
    assert exact.feasible
    np.testing.assert_allclose(exact.tensions, applied, atol=1e-8)
