"""DH forward kinematics (seed section 2.1) and its agreement with the MuJoCo model."""

import math

import mujoco
import numpy as np
import pytest

from grasp_env import constants
from grasp_env.hand import (
    DH_SYMBOLIC,
    DOF,
    FINGERS,
    JOINTS,
    HandParams,
    build_hand,
    dh_matrix,
    dh_table,
    forward_kinematics,
)


def test_dh_matrix_is_the_seed_formula():
    a, alpha, d, q = 0.05, 0.7, 0.01, -0.4
    m = dh_matrix(a, alpha, d, q)
    c, s, ca, sa = math.cos(q), math.sin(q), math.cos(alpha), math.sin(alpha)
    want = np.array(
        [[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]]
    )
    np.testing.assert_allclose(m, want, atol=1e-15)


def test_dh_tables_use_the_seed_link_lengths(hand_params):
    lengths = hand_params.link_lengths()
    for finger in FINGERS:
        t = dh_table(hand_params, finger)
        assert t.joints == constants.JOINT_NAMES[finger]
        assert len(t.a) == len(DH_SYMBOLIC[finger]) == DOF[finger]
        nonzero = [a for a in t.a if a != 0.0]
        if finger in ("index", "middle"):
            # the metacarpal is fixed in the palm: base translation has its length
            assert np.linalg.norm(t.base[:3, 3]) == pytest.approx(lengths[finger][0], abs=1e-12)
            assert nonzero == pytest.approx(lengths[finger][1:], abs=1e-15)
        else:
            assert nonzero == pytest.approx(lengths[finger], abs=1e-15)
        # base is a proper rigid transform
        r = t.base[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_fk_straight_finger_tip_is_sum_of_lengths(hand_params):
    tip = forward_kinematics(hand_params, "middle", np.zeros(4)).tip
    assert tip == pytest.approx([sum(hand_params.link_lengths()["middle"]), 0.0, 0.0], abs=1e-12)


def test_flexion_moves_fingertips_palmar(hand_params):
    for finger in ("index", "middle", "ring"):
        q = np.zeros(DOF[finger])
        q[[JOINTS[finger].index(s) for s in JOINTS[finger] if s.name.endswith("mcp_flex")]] = 0.5
        assert forward_kinematics(hand_params, finger, q).tip[2] > 0.01  # +z is palmar


def test_fk_frames_shape_and_chain(hand_params):
    for finger in FINGERS:
        q = np.full(DOF[finger], 0.1)
        res = forward_kinematics(hand_params, finger, q)
        assert res.frames.shape == (DOF[finger] + 1, 4, 4)
        np.testing.assert_array_equal(res.tip, res.frames[-1, :3, 3])


def test_fk_rejects_bad_q():
    p = HandParams()
    with pytest.raises(ValueError, match="q"):
        forward_kinematics(p, "index", np.zeros(3))
    with pytest.raises(ValueError, match="q"):
        forward_kinematics(p, "index", [0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="finger"):
        forward_kinematics(p, "pinky", np.zeros(4))


def _random_in_range(rng, finger):
    return np.array([rng.uniform(s.lower, s.upper) for s in JOINTS[finger]])


def test_mujoco_fingertips_equal_dh_fk(hand_params):
    """The DH model and the simulated model are the same hand (100 random poses)."""
    model = build_hand(hand_params).compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1234)
    qadr = {
        f: [model.jnt_qposadr[model.joint(j).id] for j in constants.JOINT_NAMES[f]] for f in FINGERS
    }
    worst = 0.0
    for _ in range(100):
        qs = {f: _random_in_range(rng, f) for f in FINGERS}
        for f in FINGERS:
            data.qpos[qadr[f]] = qs[f]
        mujoco.mj_kinematics(model, data)
        for f in FINGERS:
            fk = forward_kinematics(hand_params, f, qs[f])
            worst = max(worst, np.abs(data.site(constants.FINGERTIP_SITES[f]).xpos - fk.tip).max())
            # every DH joint frame origin is the MuJoCo joint anchor of the next joint
            for i, j in enumerate(constants.JOINT_NAMES[f]):
                anchor = data.xanchor[model.joint(j).id]
                assert np.abs(anchor - fk.frames[i, :3, 3]).max() < 1e-9
                axis = data.xaxis[model.joint(j).id]
                assert np.abs(axis - fk.frames[i, :3, 2]).max() < 1e-9
    assert worst < 1e-9


def test_scene_mount_preserves_palm_frame_kinematics():
    """In the scene the hand is rotated/lifted; palm-frame site positions still equal FK."""
    from grasp_env.hand import build_scene
    from grasp_env.hand.scene import reset_scene

    params = HandParams()
    model = build_scene(params).compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    rng = np.random.default_rng(5)
    for f in FINGERS:
        q = _random_in_range(rng, f)
        for j, v in zip(constants.JOINT_NAMES[f], q, strict=True):
            data.joint(j).qpos[0] = v
    mujoco.mj_kinematics(model, data)
    rot = data.body(constants.PALM_BODY).xmat.reshape(3, 3)
    origin = data.body(constants.PALM_BODY).xpos
    for f in FINGERS:
        q = np.array([data.joint(j).qpos[0] for j in constants.JOINT_NAMES[f]])
        in_palm = rot.T @ (data.site(constants.FINGERTIP_SITES[f]).xpos - origin)
        np.testing.assert_allclose(in_palm, forward_kinematics(params, f, q).tip, atol=1e-12)
