"""Conventions of grasp_env.envs.features on small hand-built scenes (no hand model needed)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_env.envs import features
from grasp_env.mechanics.grip import wrench_residual
from grasp_env.mechanics.residual import relative_residual


def _resting_scene(hand_type: str, obj_type: str, condim: int = 3, cone: str = "pyramidal"
                   ) -> tuple:
    """An object resting on a static 'hand' geom under gravity, settled."""
    hand = {
        "plane": '<geom name="hand" type="plane" size="1 1 0.1" friction="0.3 0.002 0.0001"/>',
        "box": '<geom name="hand" type="box" pos="0 0 -0.05" size="0.5 0.5 0.05" '
        'friction="0.3 0.002 0.0001"/>',
    }[hand_type]
    obj = {
        "box": '<geom name="obj" type="box" size="0.03 0.03 0.03" mass="0.2"',
        "sphere": '<geom name="obj" type="sphere" size="0.03" mass="0.2"',
    }[obj_type]
    xml = f"""<mujoco><option timestep="0.002" cone="{cone}"/><worldbody>{hand}
    <body name="o" pos="0.01 -0.02 0.05"><freejoint/>
    {obj} condim="{condim}" friction="0.5 0.01 0.001"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(600):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    obj_mask = np.zeros(m.ngeom, dtype=bool)
    obj_mask[m.geom("obj").id] = True
    geom_finger = -np.ones(m.ngeom, dtype=np.int64)
    geom_finger[m.geom("hand").id] = 2
    return m, d, obj_mask, geom_finger


@pytest.mark.parametrize("cone", ["pyramidal", "elliptic"])
@pytest.mark.parametrize(
    ("hand_type", "obj_type", "object_first"),
    [("plane", "box", False), ("box", "sphere", True)],
)
def test_normals_into_object_and_forces_balance_gravity(hand_type, obj_type, object_first,
                                                        cone):
    m, d, obj_mask, geom_finger = _resting_scene(hand_type, obj_type, cone=cone)
    con = d.contact
    assert bool(obj_mask[con.geom[0, 0]]) is object_first  # both orderings are exercised
    cs = features.hand_object_contacts(m, d, obj_mask, geom_finger)
    assert cs.count >= 1
    np.testing.assert_allclose(cs.normals, np.tile([0.0, 0.0, 1.0], (cs.count, 1)), atol=1e-9)
    body = m.body("o").id
    mass = float(m.body_mass[body])
    load = np.r_[mass * m.opt.gravity, 0.0, 0.0, 0.0]
    force = wrench_residual(cs.positions, cs.forces, d.xipos[body], load)[:3]
    np.testing.assert_allclose(force, 0.0, atol=1e-6 * mass * 9.81 + 1e-9)
    assert relative_residual(cs.positions, cs.forces, d.xipos[body], mass * m.opt.gravity,
                             mass * 9.81, 0.03) < 1e-5
    np.testing.assert_allclose(cs.normal_forces.sum(), mass * 9.81, rtol=1e-6)
    assert np.all(cs.normal_forces >= 0)
    np.testing.assert_allclose(np.einsum("ki,ki->k", cs.forces, cs.normals), cs.normal_forces,
                               atol=1e-9)
    # mixed friction = max of the two geoms; finger index propagated
    np.testing.assert_allclose(cs.mu, 0.5)
    assert np.all(cs.torsion == 0.0) and cs.contact_model == "point"
    assert np.all(cs.fingers == 2) and cs.fingers_in_contact(5) == 1
    assert cs.signature() == (m.geom("hand").id,)


@pytest.mark.parametrize("condim", [3, 4])
def test_elliptic_fast_path_equals_mj_contact_force(condim):
    m, d, obj_mask, geom_finger = _resting_scene("plane", "box", condim=condim,
                                                 cone="elliptic")
    d.xfrc_applied[m.body("o").id, :3] = [0.5, -0.3, 0.0]  # add friction forces
    for _ in range(5):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    cs = features.hand_object_contacts(m, d, obj_mask, geom_finger)
    f6 = np.zeros(6)
    ref = []
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        ref.append(d.contact.frame[i].reshape(3, 3).T @ f6[:3])
    np.testing.assert_allclose(cs.forces, np.array(ref), atol=1e-12)
    assert np.abs(cs.forces[:, :2]).max() > 1e-3  # tangential part exercised


def test_condim4_gives_soft_finger_with_torsion():
    m, d, obj_mask, geom_finger = _resting_scene("plane", "box", condim=4)
    cs = features.hand_object_contacts(m, d, obj_mask, geom_finger)
    assert cs.contact_model == "soft"
    np.testing.assert_allclose(cs.torsion, 0.01)  # contact.friction[2], max of both geoms


def test_palm_contacts_do_not_count_as_fingers_and_non_hand_geoms_are_ignored():
    m, d, obj_mask, geom_finger = _resting_scene("plane", "box")
    geom_finger[m.geom("hand").id] = 5  # palm index == n_fingers
    cs = features.hand_object_contacts(m, d, obj_mask, geom_finger)
    assert cs.count >= 1 and cs.fingers_in_contact(5) == 0
    geom_finger[m.geom("hand").id] = -1  # not part of the hand (e.g. the support)
    assert features.hand_object_contacts(m, d, obj_mask, geom_finger).count == 0


def test_free_fall_residual_is_one_and_bad_arguments_raise():
    empty = features.hand_object_contacts.__globals__["_empty_contacts"]()
    weight = 0.3 * np.array([0, 0, -9.81])
    assert relative_residual(empty.positions, empty.forces, np.zeros(3), weight, 0.3 * 9.81,
                             0.05) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="length"):
        relative_residual(empty.positions, empty.forces, np.zeros(3), weight, 1.0, 0.0)


def test_frames_poses_and_velocities():
    xml = """<mujoco><worldbody>
    <body name="palm" pos="0.1 0.2 0.3" euler="0 0 90"><geom size="0.01"/></body>
    <body name="o" pos="0.1 0.3 0.3"><freejoint/><geom size="0.01"/></body>
    </worldbody><option gravity="0 0 0"/></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[:] = [1.0, 0.0, 0.0, 0.0, 0.0, 2.0]
    mujoco.mj_forward(m, d)
    palm, obj = m.body("palm").id, m.body("o").id
    pos, q = features.body_pose_in_frame(d, obj, palm)
    # palm is rotated +90 deg about z: world +y is palm +x, world +x is palm -y
    np.testing.assert_allclose(pos, [0.1, 0.0, 0.0], atol=1e-12)
    assert features.quat_angle(q) == pytest.approx(np.pi / 2)
    lin, ang = features.body_velocity_in_frame(m, d, obj, palm)
    np.testing.assert_allclose(lin, [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(ang, [0.0, 0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(features.points_in_frame(d, palm, d.xpos[palm]), 0.0, atol=1e-12)


def test_instability_detected_from_warning_or_nan(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to ./MUJOCO_LOG.TXT
    xml = """<mujoco><worldbody><body><freejoint/><geom size="0.01"/></body></worldbody>
    </mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    before = features.warning_counts(d)
    mujoco.mj_step(m, d)
    assert not features.sim_is_unstable(d, before)
    d.qvel[0] = 1e12  # over MuJoCo's bad-qvel threshold: it warns and resets the state
    mujoco.mj_step(m, d)
    assert features.sim_is_unstable(d, before)
    d2 = mujoco.MjData(m)
    d2.qpos[0] = np.nan
    assert features.sim_is_unstable(d2, features.warning_counts(d2))


def test_instability_accepts_counts_as_any_integer_sequence():
    xml = """<mujoco><worldbody><body><freejoint/><geom size="0.01"/></body></worldbody>
    </mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    counts = features.warning_counts(d)
    for before in (counts, counts.astype(np.int32), counts.tolist()):
        assert not features.sim_is_unstable(d, before)
    moved = counts.copy()
    moved[1] += 1
    assert features.sim_is_unstable(d, moved.tolist())
