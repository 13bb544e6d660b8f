"""The compiled hand: DoF layout, names, tendon transmissions, signs, springs, moment arms,
and a Menagerie-style smoke test (random tendon controls, no warnings, finite state)."""

import mujoco
import numpy as np
import pytest
from helpers_mujoco import assert_no_mujoco_warnings, step_random_controls

from grasp_env import constants
from grasp_env.hand import (
    DOF,
    FINGERS,
    JOINTS,
    REST_KEY,
    TENDONS,
    HandParams,
    build_hand,
    build_scene,
    joint_stiffness,
    moment_arms,
    rest_qpos,
    tendon_coefficients,
)
from grasp_env.hand.scene import reset_scene


@pytest.fixture(scope="module")
def hand():
    params = HandParams()
    model = build_hand(params).compile()
    return params, model


def _rest_data(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(REST_KEY).id)
    mujoco.mj_forward(model, data)
    return data


def test_dof_layout(hand):
    _, model = hand
    assert model.nq == model.nv == model.njnt == 19
    assert DOF == {"thumb": 5, "index": 4, "middle": 4, "ring": 6}
    for j in range(model.njnt):
        assert int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
        assert model.jnt_limited[j]
    names = tuple(model.joint(j).name for j in range(model.njnt))
    assert names == constants.ALL_JOINTS
    for finger in FINGERS:
        assert tuple(s.name for s in JOINTS[finger]) == constants.JOINT_NAMES[finger]
        assert all(n.startswith(f"{finger}_") for n in constants.JOINT_NAMES[finger])
    # the ring's palm-arch CMC has 2 DoF, the thumb's TM has 2 DoF
    assert sum("cmc" in n for n in constants.JOINT_NAMES["ring"]) == 2
    assert sum("cmc" in n for n in constants.JOINT_NAMES["thumb"]) == 2


def test_wrist_is_fixed(hand):
    _, model = hand
    palm = model.body(constants.PALM_BODY)
    assert palm.jntnum[0] == 0 and palm.parentid[0] == 0


@pytest.mark.parametrize("builder", ["hand", "scene"])
def test_everything_is_named_and_unique(builder):
    model = (build_hand() if builder == "hand" else build_scene()).compile()
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: model.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: model.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: model.nsite,
        mujoco.mjtObj.mjOBJ_TENDON: model.ntendon,
        mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: model.nsensor,
        mujoco.mjtObj.mjOBJ_CAMERA: model.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: model.nlight,
        mujoco.mjtObj.mjOBJ_KEY: model.nkey,
    }
    for kind, count in kinds.items():
        start = 1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0  # body 0 is "world"
        names = [mujoco.mj_id2name(model, kind, i) for i in range(start, count)]
        assert all(names), f"unnamed {kind}"
        assert len(set(names)) == len(names), f"duplicate {kind} names"


def test_constants_match_model(hand):
    _, model = hand
    assert tuple(model.tendon(i).name for i in range(model.ntendon)) == constants.ALL_TENDONS
    assert tuple(model.actuator(i).name for i in range(model.nu)) == constants.ALL_ACTUATORS
    assert model.nu == constants.NUM_ACTUATORS == len(TENDONS)
    for f in FINGERS:
        for b in constants.BODY_NAMES[f]:
            model.body(b)
        for g in constants.LINK_GEOMS[f]:
            model.geom(g)
        model.geom(constants.PAD_GEOMS[f])
        model.site(constants.FINGERTIP_SITES[f])
        model.site(constants.TOUCH_SITES[f])
        s = model.sensor(constants.TOUCH_SENSORS[f])
        assert int(s.type[0]) == int(mujoco.mjtSensor.mjSENS_TOUCH)
        assert model.sensor_objid[s.id] == model.site(constants.TOUCH_SITES[f]).id
    model.sensor(constants.PALM_TOUCH_SENSOR)
    model.geom(constants.PALM_GEOM)
    model.site(constants.PALM_SITE)


def test_every_actuator_is_a_pulling_tendon_motor(hand):
    _, model = hand
    for i in range(model.nu):
        assert int(model.actuator_trntype[i]) == int(mujoco.mjtTrn.mjTRN_TENDON)
        assert int(model.actuator_gaintype[i]) == int(mujoco.mjtGain.mjGAIN_FIXED)
        assert int(model.actuator_biastype[i]) == int(mujoco.mjtBias.mjBIAS_NONE)
        assert int(model.actuator_dyntype[i]) == int(mujoco.mjtDyn.mjDYN_NONE)
        assert model.actuator_ctrllimited[i]
        spec = TENDONS[i]
        assert model.actuator_trnid[i, 0] == model.tendon(spec.name).id
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], [-spec.t_max, 0.0])
        np.testing.assert_array_equal(model.actuator_gear[i], [1, 0, 0, 0, 0, 0])


def test_every_joint_is_moved_by_a_tendon_in_both_directions_or_spring(hand):
    """Each DoF is tendon-driven (one way at least); a spring or an antagonist returns it."""
    params, model = hand
    k = joint_stiffness(params)
    driven = {j for t in TENDONS for j, _, _ in t.moves}
    assert driven == set(constants.ALL_JOINTS)
    for j in constants.ALL_JOINTS:
        jid = model.joint(j).id
        assert model.jnt_stiffness[jid] == pytest.approx(k[j]) and k[j] > 0
        assert model.qpos_spring[model.jnt_qposadr[jid]] == pytest.approx(rest_qpos()[jid])
        assert model.dof_damping[model.jnt_dofadr[jid]] > 0
        assert model.dof_armature[model.jnt_dofadr[jid]] > 0


def _dense_tendon_jacobian(model, data):
    jac = np.zeros((model.ntendon, model.nv))
    mujoco.mju_sparse2dense(
        jac, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr, model.ten_J_colind
    )
    return jac


def test_tendon_moment_arms_equal_documented_d(hand_params):
    """MuJoCo's ten_J == the table's coefficients (-d per joint) exactly, in any pose."""
    model = build_hand(hand_params).compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(5):
        data.qpos[:] = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        mujoco.mj_forward(model, data)
        jac = _dense_tendon_jacobian(model, data)
        for t in TENDONS:
            row = jac[model.tendon(t.name).id]
            want = np.zeros(model.nv)
            for j, coef in tendon_coefficients(hand_params, t).items():
                want[model.jnt_dofadr[model.joint(j).id]] = coef
            np.testing.assert_allclose(row, want, rtol=0, atol=1e-12)
            # the torque a tension T produces is T * d (seed's tau = T d)
            tension = 10.0
            data.ctrl[:] = 0.0
            data.ctrl[model.actuator(f"act_{t.name}").id] = -tension
            mujoco.mj_fwdActuation(model, data)
            arms = moment_arms(hand_params, t)
            for j, dj in arms.items():
                dof = model.jnt_dofadr[model.joint(j).id]
                assert data.qfrc_actuator[dof] == pytest.approx(tension * dj, abs=1e-12)


def test_pulling_each_tendon_moves_its_joints_the_documented_way(hand):
    params, model = hand
    for t in TENDONS:
        data = _rest_data(model)
        q0 = data.qpos.copy()
        data.ctrl[model.actuator(f"act_{t.name}").id] = -0.5 * t.t_max
        for _ in range(250):
            mujoco.mj_step(model, data)
        for j, sign, _ in t.moves:
            adr = model.jnt_qposadr[model.joint(j).id]
            moved = data.qpos[adr] - q0[adr]
            assert sign * moved > np.radians(2.0), (t.name, j, moved)


def test_flexors_flex_all_their_joints(hand):
    params, model = hand
    for f in FINGERS:
        data = _rest_data(model)
        data.ctrl[model.actuator(f"act_{constants.FLEXOR_TENDONS[f]}").id] = -20.0
        for _ in range(250):
            mujoco.mj_step(model, data)
        flex = [j for j in constants.JOINT_NAMES[f] if j.endswith(("_flex", "_pip", "_dip", "_ip"))]
        flex = [j for j in flex if "cmc" not in j]
        for j in flex:
            assert data.joint(j).qpos[0] > np.radians(10.0), (f, j)


def test_zero_tension_springs_return_to_rest(hand):
    _, model = hand
    data = _rest_data(model)
    rng = np.random.default_rng(3)
    data.qpos[:] = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
    data.ctrl[:] = 0.0
    for _ in range(1000):  # 2 s
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qpos, rest_qpos(), atol=np.radians(0.5))
    assert np.abs(data.qvel).max() < 1e-2


@pytest.mark.parametrize("scene", [False, True])
def test_smoke_random_tendon_controls(hand_params, scene):
    """2 s of random tendon tensions, re-drawn every 50 ms: no warnings, finite state."""
    spec = build_scene(hand_params) if scene else build_hand(hand_params)
    model = spec.compile()
    data = mujoco.MjData(model)
    if scene:
        reset_scene(model, data)
    else:
        mujoco.mj_resetDataKeyframe(model, data, model.key(REST_KEY).id)
    step_random_controls(model, data, seconds=2.0, seed=11)
    assert_no_mujoco_warnings(data)
    assert np.all(np.isfinite(data.qacc))
    # joint limits are soft: allow a few degrees of overshoot at full tension
    q = data.qpos[: constants.NUM_JOINTS]
    slack = np.radians(5.0)
    assert np.all(q >= model.jnt_range[: constants.NUM_JOINTS, 0] - slack)
    assert np.all(q <= model.jnt_range[: constants.NUM_JOINTS, 1] + slack)


def test_build_hand_rejects_bad_input():
    with pytest.raises(ValueError, match="params"):
        build_hand("big hand")
    with pytest.raises(ValueError, match="pos"):
        build_hand(pos=(0.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="quat"):
        build_hand(quat=(0.0, 0.0, 0.0, 0.0))


def test_degree_flag_is_off():
    spec = build_hand()
    assert spec.compiler.degree is False or spec.compiler.degree == 0
    model = spec.compile()
    # ranges are radians: MCP flexion upper limit is 90 deg = pi/2
    assert model.jnt_range[model.joint("index_mcp_flex").id, 1] == pytest.approx(np.pi / 2)
