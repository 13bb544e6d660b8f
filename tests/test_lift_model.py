"""The wrist (``hand.wrist``) and the table scene (``hand.scene.build_table_scene``): joints,
limits, servo tracking at the speed limits, gravity compensation, the table's collisions, and
a random-control smoke test that fails on any MuJoCo warning."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from helpers_mujoco import assert_no_mujoco_warnings, step_random_controls

from grasp_env import constants
from grasp_env.hand import build_hand
from grasp_env.hand.model import REST_KEY
from grasp_env.hand.scene import build_table_scene
from grasp_env.hand.wrist import (
    MAX_ANGULAR_SPEED,
    MAX_LINEAR_SPEED,
    WRIST_ACTUATORS,
    WRIST_JOINTS,
    WristLimits,
    add_wrist,
)
from grasp_env.shapes import CylinderSpec, PyramidSpec

OBJECTS = [CylinderSpec(radius=0.03, height=0.10), PyramidSpec(base=0.06, height=0.08)]


def _scene(obj=OBJECTS[0], params=None):
    model = build_table_scene(params, obj).compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(REST_KEY).id)
    mujoco.mj_forward(model, data)
    return model, data


def test_wrist_joints_come_first_with_their_servos():
    model, _ = _scene()
    assert [model.joint(i).name for i in range(6)] == list(WRIST_JOINTS)
    types = [int(model.jnt_type[i]) for i in range(6)]
    assert types == [int(mujoco.mjtJoint.mjJNT_SLIDE)] * 3 + [int(mujoco.mjtJoint.mjJNT_HINGE)] * 3
    np.testing.assert_array_equal(model.jnt_range[:6], WristLimits().ranges())
    for name, joint in zip(WRIST_ACTUATORS, WRIST_JOINTS, strict=True):
        act = model.actuator(name)
        assert model.actuator_trnid[act.id, 0] == model.joint(joint).id
        np.testing.assert_array_equal(model.actuator_ctrlrange[act.id],
                                      model.jnt_range[model.joint(joint).id])
    assert model.body_gravcomp[model.body(constants.PALM_BODY).id] == 1.0


def test_slides_move_along_world_axes_and_hinges_turn_as_documented():
    model, data = _scene()
    palm = model.body(constants.PALM_BODY).id
    x0 = data.xpos[palm].copy()
    r0 = data.xmat[palm].reshape(3, 3).copy()
    for i in range(3):
        data.qpos[:6] = 0.0
        data.qpos[i] = 0.05
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.xpos[palm] - x0, 0.05 * np.eye(3)[i], atol=1e-12)
    # yaw about the world vertical, pitch about the palm normal, roll about the finger axis
    for i, axis in ((3, np.array([0.0, 0.0, 1.0])), (4, r0[:, 2]), (5, r0[:, 0])):
        data.qpos[:6] = 0.0
        data.qpos[i] = 0.3
        mujoco.mj_kinematics(model, data)
        r = data.xmat[palm].reshape(3, 3)
        np.testing.assert_allclose(r @ r0.T @ axis, axis, atol=1e-12)  # the axis is fixed
        np.testing.assert_allclose(np.arccos((np.trace(r @ r0.T) - 1) / 2), 0.3, atol=1e-9)
        np.testing.assert_allclose(data.xpos[palm], x0, atol=1e-12)


@pytest.mark.parametrize("joint, speed, lag", [(0, MAX_LINEAR_SPEED, 0.008),
                                               (2, MAX_LINEAR_SPEED, 0.008),
                                               (3, MAX_ANGULAR_SPEED, 0.08)])
def test_servo_follows_a_target_ramped_at_the_speed_limit(joint, speed, lag):
    model, data = _scene()
    dt = model.opt.timestep
    act = model.actuator(WRIST_ACTUATORS[joint]).id
    end = 0.08 if joint < 3 else 0.5
    errors = []
    for k in range(400):
        data.ctrl[act] = min(end, (k + 1) * dt * speed)
        mujoco.mj_step(model, data)
        errors.append(data.ctrl[act] - data.qpos[joint])
    assert max(errors) < lag                  # lag while ramping (kv / kp x speed)
    assert abs(errors[-1]) < 0.02 * lag       # settles on the target
    assert np.abs(data.qpos[:6][np.arange(6) != joint]).max() < 1e-3  # the others stay
    assert_no_mujoco_warnings(data)


def test_the_hand_weight_is_compensated():
    model, data = _scene()
    for _ in range(500):
        mujoco.mj_step(model, data)
    # with the servos at zero the hand hangs where it was mounted: gravity does not pull it
    assert np.abs(data.qpos[:6]).max() < 1e-4
    assert np.abs(data.actuator_force[[model.actuator(a).id for a in WRIST_ACTUATORS]]).max() < 1e-2


@pytest.mark.parametrize("obj", OBJECTS, ids=["cylinder", "pyramid"])
def test_object_rests_flat_on_the_table(obj):
    model, data = _scene(obj)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    body = model.body(constants.OBJECT_BODY).id
    assert abs(data.xpos[body][2] - 0.5 * obj.shape.height) < 1e-3  # sits on z = 0
    assert data.xquat[body][0] > np.cos(0.5 * 0.01)  # upright within 0.01 rad
    table = model.geom(constants.TABLE_GEOM).id
    pairs = {tuple(sorted(g)) for g in data.contact.geom[:data.ncon]}
    assert (table, model.geom(constants.OBJECT_GEOM).id) in pairs or (
        model.geom(constants.OBJECT_GEOM).id, table) in pairs
    assert data.ncon >= 3  # a face on the table, not a point
    assert_no_mujoco_warnings(data)


def test_the_hand_cannot_pass_through_the_table():
    model, data = _scene()
    z = model.actuator(WRIST_ACTUATORS[2]).id
    data.ctrl[z] = model.jnt_range[2, 0]  # as low as the range allows: below the table
    for _ in range(1500):
        mujoco.mj_step(model, data)
    hand = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0
            and model.geom_bodyid[g] != model.body(constants.OBJECT_BODY).id
            and model.geom_contype[g] != 0]
    lowest = min(data.geom_xpos[g][2] - model.geom_rbound[g] for g in hand)
    assert lowest < 0.0  # bounding spheres reach below the plane (a sanity check) ...
    table = model.geom(constants.TABLE_GEOM).id
    touching = [c for c in data.contact[:data.ncon] if table in c.geom]
    assert touching and min(c.dist for c in touching) > -0.005  # ... the geoms do not
    assert_no_mujoco_warnings(data)


@pytest.mark.parametrize("obj", OBJECTS, ids=["cylinder", "pyramid"])
def test_smoke_random_controls_raise_no_mujoco_warning(hand_params, obj):
    """3 s of random wrist targets and tendon tensions, re-drawn every 50 ms."""
    model, data = _scene(obj, hand_params)
    step_random_controls(model, data, seconds=3.0, seed=7)
    assert_no_mujoco_warnings(data)
    slack = np.array([0.01] * 3 + [0.05] * 3)  # limits are soft constraints
    assert np.all(data.qpos[:6] >= model.jnt_range[:6, 0] - slack)
    assert np.all(data.qpos[:6] <= model.jnt_range[:6, 1] + slack)


def test_add_wrist_rejects_bad_input():
    spec = build_hand()
    add_wrist(spec)
    with pytest.raises(ValueError, match="twice"):
        add_wrist(spec)
    with pytest.raises(ValueError, match="x range"):
        WristLimits(x=(0.1, 0.2))
    with pytest.raises(ValueError, match="roll range"):
        WristLimits(roll=(-1.0, float("nan")))
    with pytest.raises(ValueError, match="obj must be a SceneObject"):
        build_table_scene(obj="cylinder")
