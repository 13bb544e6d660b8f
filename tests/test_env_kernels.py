"""Compiled per-step kernels equal their numpy references on real env states."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.envs import features
from grasp_env.envs.contact_summary import contact_summary
from grasp_env.envs.observation import OBS_CLIP
from grasp_env.mechanics.residual import relative_residual


def _observation_reference(u, released: bool, steps: int) -> np.ndarray:
    """Readable numpy twin of the env's compiled observation assembly."""
    v = u.agent_view
    d, ids = v.data, v.ids
    palm = ids.palm_body
    layout = u.obs_layout
    starts = np.cumsum([0, *layout.values()])
    sl = {name: slice(int(starts[i]), int(starts[i + 1])) for i, name in enumerate(layout)}
    buf = np.zeros(int(starts[-1]))
    buf[sl["joint_pos"]] = d.qpos[ids.hand_qpos]
    buf[sl["joint_vel"]] = d.qvel[ids.hand_dof]
    buf[sl["tendon_length"]] = d.ten_length[ids.tendons]
    buf[sl["tendon_tension"]] = -d.ctrl[ids.actuators] / v.t_max
    buf[sl["fingertip_pos"]] = features.points_in_frame(d, palm, d.site_xpos[ids.tip_sites]).ravel()
    opos, oquat = features.body_pose_in_frame(d, ids.object_body, palm)
    buf[sl["object_pos"]] = opos
    buf[sl["object_quat"]] = oquat
    q = d.qvel[ids.object_dof:ids.object_dof + 6]
    buf[sl["object_linvel"]] = features.vectors_in_frame(d, palm, q[:3])  # free joint: world linear
    buf[sl["object_angvel"]] = features.vectors_in_frame(
        d, palm, d.xmat[ids.object_body].reshape(3, 3) @ q[3:])
    buf[sl["touch"]] = d.sensordata[ids.touch_all]
    buf[sl["phase"]] = 1.0 if released else 0.0
    buf[sl["time"]] = steps / u.time_horizon
    shape = v.object.shape
    buf[sl["object_dims"]] = (shape.size, shape.height)
    if not math.isfinite(float(buf @ buf)):
        np.nan_to_num(buf, copy=False, nan=0.0)
    return np.clip(buf, -OBS_CLIP, OBS_CLIP).astype(np.float32)


@pytest.mark.parametrize("env_id", ["grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"])
def test_kernels_match_numpy_references(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    checked = 0
    for k in range(30):
        a = rng.uniform(-1, 1, 16).astype(np.float32) if k % 4 == 0 else np.zeros(16, np.float32)
        obs, _, term, trunc, info = env.step(a)
        v = u.agent_view
        np.testing.assert_allclose(obs, _observation_reference(u, info["released"], k + 1),
                                   rtol=1e-6, atol=1e-6)
        d, ids, obj = v.data, v.ids, v.object
        gravity = v.model.opt.gravity
        length, half_width = obj.shape.half_extent, obj.shape.half_width
        cs = features.hand_object_contacts(v.model, d, v.object_geom_mask, ids.geom_finger)
        com = d.xipos[ids.object_body]
        rot = d.xmat[ids.object_body].reshape(3, 3)
        res, fingers, gap, p_loc, n_loc = contact_summary(
            d, ids, cs, obj.mass, gravity, length, half_width, 0.5 * obj.shape.height)
        weight = obj.mass * float(np.linalg.norm(gravity))
        assert res == pytest.approx(relative_residual(cs.positions, cs.forces, com,
                                                      obj.mass * gravity, weight, length),
                                    rel=1e-12)
        assert fingers == cs.fingers_in_contact(ids.n_fingers)
        np.testing.assert_allclose(p_loc, (cs.positions - com) @ rot, atol=1e-15)
        np.testing.assert_allclose(n_loc, cs.normals @ rot, atol=1e-15)
        tips = d.site_xpos[ids.tip_sites] - d.xpos[ids.object_body]
        along = tips @ rot[:, 2]
        radial = np.linalg.norm(tips - along[:, None] * rot[:, 2], axis=1)
        ref_gap = np.hypot(np.maximum(radial - half_width, 0.0),
                           np.maximum(np.abs(along) - 0.5 * obj.shape.height, 0.0))
        np.testing.assert_allclose(gap, ref_gap, atol=1e-12)
        checked += cs.count > 0
        if term or trunc:
            break
    assert checked > 3


def test_action_tensions_is_numpy_bit_for_bit():
    """The compiled twin of ``envs.actions`` (the reference the lift tasks use)."""
    from grasp_env.envs.actions import action_tensions, checked_action, command_to_tension

    rng = np.random.default_rng(3)
    t_max = rng.uniform(5.0, 60.0, 16)
    cases = [rng.uniform(-1.5, 1.5, 16), np.array([-0.0, 0.0, -1.0, 1.0, -2.0, 2.0, 1e-300,
                                                   -1e-300, 0.5, -0.5, 1e300, -1e300,
                                                   np.nextafter(1.0, 2.0), -0.999, 0.3, 0.7])]
    cases.append(rng.uniform(-1, 1, 16).astype(np.float32).astype(np.float64))
    for a in cases:
        bad, got = action_tensions(a, t_max)
        want = command_to_tension(checked_action(a, (16,)), t_max)
        assert bad == 0 and got.dtype == want.dtype
        assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
    a = cases[0].copy()
    a[[2, 9]] = [np.nan, -np.inf]
    assert action_tensions(a, t_max)[0] == 2


def test_clipped_float32_is_the_numpy_clip_and_cast():
    from grasp_env.envs.observation import clipped_float32

    rng = np.random.default_rng(4)
    buf = np.concatenate([rng.normal(0, 1e3, 40), rng.normal(0, 1e7, 20),
                          [np.nan, np.inf, -np.inf, 1e6, -1e6, -0.0, 1e300, 3.4e38, 1e-46]])
    ref = buf.copy()
    np.nan_to_num(ref, copy=False, nan=0.0)
    want = np.clip(ref, -OBS_CLIP, OBS_CLIP).astype(np.float32)
    got = clipped_float32(buf, OBS_CLIP)
    assert got.dtype == np.float32 and np.array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    finite = rng.normal(0, 1.0, 30)
    assert np.array_equal(clipped_float32(finite, OBS_CLIP),
                          np.clip(finite, -OBS_CLIP, OBS_CLIP).astype(np.float32))


def test_within_is_the_max_abs_difference_test():
    from grasp_env.envs.grasp_mechanics import within

    rng = np.random.default_rng(5)

    def ref(a, b, ta, c, d, tc):
        return bool(np.abs(a - b).max(initial=0.0) <= ta and np.abs(c - d).max(initial=0.0) <= tc)

    for _ in range(200):
        k = int(rng.integers(0, 6))
        a, c = rng.normal(size=(k, 3)), rng.normal(size=(k, 3))
        b = a + rng.uniform(-2e-3, 2e-3, (k, 3))
        d = c + rng.uniform(-0.03, 0.03, (k, 3))
        if k and rng.random() < 0.1:
            b[rng.integers(k), rng.integers(3)] = np.nan
        for ta, tc in ((1e-3, 0.02), (-1.0, 0.02), (1e-3, -1.0), (0.0, 0.0), (np.inf, np.inf)):
            assert within(a, b, ta, c, d, tc) == ref(a, b, ta, c, d, tc)


def test_wrist_action_tensions_is_numpy_bit_for_bit():
    """The lift step's compiled command map against its ``envs.actions`` reference."""
    from grasp_env.envs.actions import checked_action, command_to_tension, wrist_action_tensions

    rng = np.random.default_rng(6)
    n_wrist, n = 6, 22
    t_max = rng.uniform(5.0, 60.0, n - n_wrist)
    lo, hi = -rng.uniform(0.05, 1.0, n_wrist), rng.uniform(0.05, 1.0, n_wrist)
    step = rng.uniform(1e-3, 0.05, n_wrist)
    edge = np.array([-0.0, 0.0, -1.0, 1.0, -2.0, 2.0, 1e-300, -1e-300, 0.5, -0.5, 1e300,
                     -1e300, np.nextafter(1.0, 2.0), -0.999, 0.3, 0.7, 1.0, -1.0, 0.1, 0.2,
                     -0.3, 0.9])
    for k in range(60):
        a = edge if k == 0 else rng.uniform(-1.5, 1.5, n)
        if k % 3 == 1:
            a = a.astype(np.float32).astype(np.float64)
        target = rng.uniform(lo - 0.01, hi + 0.01)  # near and past the joint limits
        if k == 2:
            target = hi.copy()
        bad, got_target, got_tension = wrist_action_tensions(a, n_wrist, target, step, lo, hi,
                                                             t_max)
        c = checked_action(a, (n,))
        want_target = np.clip(target + c[:n_wrist] * step, lo, hi)
        want_tension = command_to_tension(c[n_wrist:], t_max)
        assert bad == 0
        for got, want in ((got_target, want_target), (got_tension, want_tension)):
            assert got.dtype == want.dtype and np.array_equal(got, want)
            assert np.array_equal(np.signbit(got), np.signbit(want))
    a = rng.uniform(-1, 1, n)
    a[[1, 15]] = [np.inf, np.nan]
    assert wrist_action_tensions(a, n_wrist, np.zeros(n_wrist), step, lo, hi, t_max)[0] == 2


def _lift_observation_reference(u) -> np.ndarray:
    """The lift observation as numpy assembled it before it was compiled: the hold
    builder's vector, then the extras clipped and cast on their own."""
    from grasp_env.envs.observation import ObservationBuilder

    d, ids, v = u.data, u.ids, u.agent_view
    o = u.outcome
    lifted, rise = (False, 0.0) if o is None else (o.lifted, o.rise)
    dims = np.array([v.object.shape.size, v.object.shape.height])
    hold = ObservationBuilder(ids).build(d, ids, u.tensions / v.t_max,
                                         1.0 if lifted else 0.0, u.step_count / u.time_horizon,
                                         dims)
    w = u.wrist
    quat = d.xquat[ids.object_body]
    e = np.r_[d.qpos[w.qpos], d.qvel[w.dof], u.wrist_target, d.xpos[ids.object_body],
              quat if quat[0] >= 0.0 else -quat, rise]
    if not np.all(np.isfinite(e)):
        np.nan_to_num(e, copy=False, nan=0.0)
    return np.concatenate([hold, np.clip(e, -OBS_CLIP, OBS_CLIP).astype(np.float32)])


def _table_contacts_reference(d, table: int, mask: np.ndarray) -> int:
    n = d.ncon
    if n == 0:
        return 0
    con = d.contact
    g = con.geom[:n]
    active = (con.exclude[:n] == 0) & (con.efc_address[:n] >= 0)
    pair = ((g[:, 0] == table) & mask[g[:, 1]]) | ((g[:, 1] == table) & mask[g[:, 0]])
    return int(np.count_nonzero(pair & active))


@pytest.mark.parametrize("env_id", ["grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"])
def test_lift_observation_and_table_contacts_match_numpy(env_id):
    from agents.scripted_lift import ScriptedLiftAgent

    env = gym.make(env_id)
    u = env.unwrapped
    obs, info = env.reset(seed=2)
    agent = ScriptedLiftAgent(env)
    agent.reset(obs, info)
    assert np.array_equal(obs, _lift_observation_reference(u))
    tables = set()
    for _ in range(125):
        obs, _, term, trunc, info = env.step(agent.predict(obs))
        assert np.array_equal(obs, _lift_observation_reference(u))
        want = _table_contacts_reference(u.data, u.wrist.table_geom,
                                         u.ids.object_geom_mask)
        assert info["table_contact_count"] == want
        tables.add(want)
        if term or trunc:
            break
    assert u.outcome.lifted and 0 in tables and max(tables) > 0  # on the table, then lifted
    u.data.qvel[0] = np.nan  # a non-finite state reads 0, as on the hold tasks
    assert np.isfinite(u.observe()).all()


def test_instability_is_the_warning_and_finite_test():
    from grasp_env.envs.features import INSTABILITY_WARNINGS, instability

    rng = np.random.default_rng(7)
    numbers = rng.integers(0, 5, 8).astype(np.int32)
    before = numbers[INSTABILITY_WARNINGS].astype(np.int64)

    def ref(num, qpos, qvel):
        if (num[INSTABILITY_WARNINGS].astype(np.int64) != before).any():
            return True
        with np.errstate(over="ignore", invalid="ignore"):
            return not (math.isfinite(float(qpos @ qpos)) and math.isfinite(float(qvel @ qvel)))

    qpos, qvel = rng.normal(size=30), rng.normal(size=28)
    cases = [(numbers, qpos, qvel)]
    for i, bad in ((3, np.nan), (0, np.inf), (5, -np.inf), (7, 1e200), (2, -1e160)):
        for which in (0, 1):
            q = [qpos.copy(), qvel.copy()]
            q[which][i] = bad
            cases.append((numbers, *q))
    for k in range(len(numbers)):
        moved = numbers.copy()
        moved[k] += 1  # only the instability warnings count
        cases.append((moved, qpos, qvel))
    for num, qp, qv in cases:
        assert instability(num, INSTABILITY_WARNINGS, before, qp, qv) == ref(num, qp, qv)
    assert sum(instability(n, INSTABILITY_WARNINGS, before, p, v) for n, p, v in cases) == 10 + 4
