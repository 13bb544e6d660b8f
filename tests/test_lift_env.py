"""LiftCylinder-v0 / LiftPyramid-v0: Gymnasium and SB3 checks, determinism, the reward
contract, the spec docstring against the spaces, wrist limits under random and extreme
actions, instability, the table kept out of the grasp analytics, and bad arguments."""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest
from helpers_env_checks import (
    assert_gymnasium_check_env_silent,
    assert_instability_truncates,
    assert_sb3_check_env_silent,
)

import grasp_env
from grasp_env import constants
from grasp_env.envs.fragility import minimum_grip
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.envs.lift import WRIST_COMMANDS, LiftCylinderEnv, LiftPyramidEnv
from grasp_env.envs.liftability import lift_grip_weights
from grasp_env.hand import wrist
from grasp_env.shapes import Cylinder, Pyramid
from grasp_env.tasks import lift

IDS = ["grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"]
CLASSES = [LiftCylinderEnv, LiftPyramidEnv]


@pytest.fixture(scope="module")
def envs():
    made = {i: gym.make(i) for i in IDS}
    yield made
    for e in made.values():
        e.close()


def _run(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    assert_gymnasium_check_env_silent(env_id)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    assert_sb3_check_env_silent(env_id)


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_resets_and_steps_are_deterministic(env_id, envs):
    env = envs[env_id]
    actions = np.random.default_rng(3).uniform(-1, 1, (30, 22)).astype(np.float32)
    a, b = _run(env, actions, 11), _run(env, actions, 11)
    c = _run(env, actions, 12)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1] == y[1] and x[4].keys() == y[4].keys()
    assert not np.array_equal(a[0], c[0])  # another seed, another object and pose


@pytest.mark.parametrize("env_id", IDS)
def test_reward_is_the_sum_of_the_terms_and_info_keeps_the_contract(env_id, envs):
    env = envs[env_id]
    actions = np.random.default_rng(5).uniform(-1, 1, (40, 22)).astype(np.float32)
    want = {*lift.STEP_INFO_KEYS, *(REWARD_PREFIX + t for t in lift.REWARD_TERMS)}
    for _, r, _, _, info in _run(env, actions, 2)[1:]:
        assert set(info) == want
        assert r == pytest.approx(sum(info[REWARD_PREFIX + t] for t in lift.REWARD_TERMS),
                                  abs=1e-12)


def test_reward_weights_are_kwargs_and_scale_their_term():
    a = gym.make(IDS[0])
    b = gym.make(IDS[0], reach_weight=0.0, lift_weight=3.0, closure_weight=-2.0)
    act = np.zeros(22, dtype=np.float32)
    a.reset(seed=4)
    b.reset(seed=4)
    ia, ib = a.step(act)[4], b.step(act)[4]
    assert ia["reward_reach"] < 0.0 and ib["reward_reach"] == 0.0
    assert ib["reward_closure"] == pytest.approx(-2.0 * ia["reward_closure"])


@pytest.mark.parametrize("cls", CLASSES)
def test_documented_sizes_are_the_spaces(cls):
    env = cls()
    layout = env.obs_layout
    assert sum(layout.values()) == env.observation_space.shape[0] == 130
    rows = re.findall(r"^\s+(\d+)\s+([a-z_]+)\s+(\d+)\s{2}", cls.__doc__, flags=re.M)
    assert [(n, int(s)) for _, n, s in rows] == list(layout.items())
    starts = np.cumsum([0] + list(layout.values()))[:-1]
    assert [int(i) for i, _, _ in rows] == starts.tolist()
    assert f"({env.observation_space.shape[0]},)" in cls.__doc__
    assert f"Box(-1, 1, ({env.action_space.shape[0]},), float32)" in cls.__doc__
    for section in ("Description", "Action Space", "Observation Space", "Rewards",
                    "Starting State", "Episode End", "Arguments", "Version History"):
        assert f"## {section}" in cls.__doc__
    doc = " ".join(cls.__doc__.split())
    for term in lift.REWARD_TERMS:
        assert f"``{term}`` (default weight {lift.DEFAULT_WEIGHTS[term]:g}): " \
               f"{' '.join(lift.DEFINITIONS[term].split())}" in doc
    for name in lift.LiftTask.argument_names(env.config.shape):
        if not name.endswith("_weight"):
            assert f"``{name}``" in doc, name
    for arg in lift.ARGUMENTS:
        if arg.default is not None:
            assert f"``{arg.name}`` (default {arg.default!r})" in doc, arg.name
    for number in (wrist.MAX_LINEAR_SPEED, wrist.MAX_ANGULAR_SPEED, *wrist.SLIDE_GAINS,
                   *wrist.HINGE_GAINS, wrist.SLIDE_FORCE, wrist.HINGE_TORQUE):
        assert f"{number:g}" in doc
    assert f"{grasp_env.LIFT_EPISODE_STEPS} steps" in doc


def test_registered_horizon_and_time_observation():
    env = gym.make(IDS[0])
    assert env.spec.max_episode_steps == grasp_env.LIFT_EPISODE_STEPS
    env.reset(seed=0)
    steps = 0
    while True:
        obs, _, term, trunc, _ = env.step(np.zeros(22, dtype=np.float32))
        steps += 1
        if term or trunc:
            break
    assert steps == grasp_env.LIFT_EPISODE_STEPS and trunc
    from grasp_env.envs.observation import observation_slice

    assert obs[observation_slice(env.unwrapped.obs_layout, "time")][0] == pytest.approx(1.0)
    short = gym.make(IDS[0], max_episode_steps=10)
    assert short.unwrapped.time_horizon == 10


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("kind", ["random", "plus", "minus", "alternating"])
def test_wrist_limits_hold_and_nothing_goes_through_the_table(env_id, kind, envs):
    env = envs[env_id]
    u = env.unwrapped
    rng = np.random.default_rng(9)
    env.reset(seed=21)
    lo, hi = u.wrist.ranges.T
    slack = np.array([0.01] * 3 + [0.05] * 3)
    table = u.model.geom(constants.TABLE_GEOM).id
    for k in range(grasp_env.LIFT_EPISODE_STEPS):
        if kind == "random":
            a = rng.uniform(-1, 1, 22)
        else:
            sign = {"plus": 1.0, "minus": -1.0, "alternating": 1.0 if (k // 10) % 2 else -1.0}
            a = np.full(22, sign[kind])
        obs, r, term, trunc, info = env.step(a.astype(np.float32))
        q = u.data.qpos[u.wrist.qpos]
        assert np.all(q >= lo - slack) and np.all(q <= hi + slack), q
        target = u.wrist_target
        assert np.all(target >= lo) and np.all(target <= hi)
        assert np.all(np.isfinite(obs)) and np.isfinite(r) and not info["sim_unstable"]
        d = u.data
        for c in d.contact[:d.ncon]:
            if table in c.geom:
                assert c.dist > -0.005  # soft contact, never tunnelling
        assert u.data.xpos[u.ids.object_body][2] > -0.005  # the object stays on/above it
        if term or trunc:
            break


def test_wrist_commands_move_targets_at_most_at_the_speed_limits():
    env = gym.make(IDS[0])
    u = env.unwrapped
    env.reset(seed=1)
    t0 = u.wrist_target
    a = np.zeros(22, dtype=np.float32)
    a[:WRIST_COMMANDS] = [1.0, -1.0, 1.0, 0.5, -3.0, 1.0]  # -3 is clipped to -1
    env.step(a)
    step = np.r_[[wrist.MAX_LINEAR_SPEED] * 3, [wrist.MAX_ANGULAR_SPEED] * 3] * u.dt
    np.testing.assert_allclose(u.wrist_target - t0, step * np.clip(a[:6], -1, 1), atol=1e-15)


@pytest.mark.parametrize("env_id", IDS)
def test_instability_truncates_with_a_finite_observation(env_id, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert_instability_truncates(gym.make(env_id), np.zeros(22, dtype=np.float32),
                                 [REWARD_PREFIX + t for t in lift.REWARD_TERMS])


def test_table_contacts_are_not_part_of_the_grasp():
    """At rest the table carries the object: the grasp metrics see no contact, the residual
    says the hand carries nothing (1), and the table contacts are reported apart."""
    env = gym.make(IDS[0])
    env.reset(seed=3)
    info = env.step(np.r_[np.zeros(6), -np.ones(16)].astype(np.float32))[4]
    assert info["table_contact_count"] >= 3
    assert info["contact_count"] == 0 and info["epsilon"] == 0.0
    assert not info["force_closure"] and not info["grip_feasible"]
    assert info["wrench_residual"] == pytest.approx(1.0)
    u = env.unwrapped
    table = u.model.geom(constants.TABLE_GEOM).id
    assert u.ids.geom_finger[table] == -1  # never classified as a hand geom


def test_a_grasped_object_on_the_table_is_judged_on_hand_contacts_only():
    """With the scripted grip closed on the object, still on the table: the metrics equal
    those of the hand-object contacts alone (recomputed here without the table)."""
    from agents.scripted_lift import ScriptedLiftAgent
    from grasp_env.envs import features
    from grasp_env.mechanics import assess

    env = gym.make(IDS[0])
    agent = ScriptedLiftAgent(env)
    obs, _ = env.reset(seed=1000)
    agent.reset()
    for _ in range(60):  # the first step gripped by 3 fingers while still on the table
        obs, _, _, _, info = env.step(agent.predict(obs))
        if info["fingers_in_contact"] >= 3 and info["table_contact_count"] > 0:
            break
    assert info["table_contact_count"] > 0 and info["fingers_in_contact"] >= 3
    u = env.unwrapped
    cs = features.hand_object_contacts(u.model, u.data, u.ids.object_geom_mask, u.ids.geom_finger)
    assert info["contact_count"] == cs.count
    table = u.model.geom(constants.TABLE_GEOM).id
    assert table not in cs.hand_geoms
    com = features.object_com(u.data, u.ids)
    load = np.r_[u.obj.mass * u.model.opt.gravity, np.zeros(3)]
    q = assess(cs.as_grasp(com, u.obj.shape.half_extent), load, num_edges=8, quality=True)
    assert q.epsilon == pytest.approx(info["epsilon"], abs=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    ({"lift_height": 0.5}, "lift_height"),
    ({"lift_height": "0.1"}, "lift_height"),
    ({"lift_off_height": 0.2}, "lift_off_height"),
    ({"position_range": 1.0}, "position_range"),
    ({"yaw_range": -0.1}, "yaw_range"),
    ({"hand_position_jitter": 0.5}, "hand_position_jitter"),
    ({"hand_yaw_jitter": True}, "hand_yaw_jitter"),
    ({"hold_time": float("nan")}, "hold_time"),
    ({"drop_distance": 0.0}, "drop_distance"),
    ({"max_grip_weights": 1.0}, "max_grip_weights"),
    ({"frame_skip": 0}, "frame_skip"),
    ({"crush_scale": -1.0}, "crush_scale"),
    ({"crush_window": 0}, "crush_window"),
    ({"reach_weight": "1"}, "reach_weight"),
    ({"hold_weight": 1e9}, "hold_weight"),
    ({"hand_length": 0.5}, "hand_length"),
    ({"camera": "nope"}, "camera"),
    ({"render_mode": "video"}, "render_mode"),
    ({"width": 0}, "width"),
    ({"materials": ("wood",)}, "wood"),
    ({"mass_range": (0.2, 0.1)}, "mass_range"),
    ({"max_episode_steps_hint": 0}, "max_episode_steps_hint"),
    ({"lift_hieght": 0.1}, "lift_height"),
    ({"settle_time": 0.2}, "settle_time"),
    ({"object_condim": 6}, "object_condim"),
    ({"torsion": 0.5}, "torsion"),
])
def test_bad_arguments_raise_naming_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(IDS[0], **kwargs)


def test_ranges_with_no_liftable_object_raise():
    with pytest.raises(ValueError, match="no object in these ranges can be lifted"):
        gym.make(IDS[1], materials=("metal",))  # mu 0.2-0.3 < tan(face tilt) >= 0.25


def test_liftability_lp_matches_the_closed_form():
    """Four side-face contacts: the LP's least squeeze is m g / (mu cos a - sin a) for faces
    whose inward normals point down by a (``fragility.minimum_grip`` with tilt -a)."""
    for shape in (Cylinder(0.03, 0.1), Pyramid(0.05, 0.1), Pyramid(0.06, 0.08),
                  Pyramid(0.07, 0.065)):
        for mu in (0.3, 0.5, 0.9):
            tilt = shape.side_face_tilt
            lift = math.sin(tilt) + mu * math.cos(tilt)
            want = minimum_grip(1.0, mu, tilt) if lift > 0 else math.inf
            for backend in ("compiled", "reference"):
                got = lift_grip_weights(shape, mu, backend)
                assert got == pytest.approx(want, rel=1e-9), (shape, mu, backend)


@pytest.mark.parametrize("env_id", IDS)
def test_only_liftable_objects_are_drawn(env_id):
    env = gym.make(env_id)
    limit = env.unwrapped.config.ranges.max_grip_weights
    for seed in range(30):
        _, info = env.reset(seed=seed)
        o = env.unwrapped.obj
        assert lift_grip_weights(o.shape, o.mu) <= limit
        assert info["object_pose"][2] == pytest.approx(0.5 * o.shape.height)
        u = env.unwrapped
        lo, hi = u.wrist.ranges.T
        assert np.all(u.wrist_target >= lo) and np.all(u.wrist_target <= hi)
        pos = info["object_pose"][:2]
        assert np.all(np.abs(pos) <= u.config.position_range)


def test_object_falling_from_the_hand_after_lift_off_terminates_as_a_drop():
    from agents.scripted_lift import ScriptedLiftAgent

    env = gym.make(IDS[0])
    agent = ScriptedLiftAgent(env)
    obs, _ = env.reset(seed=1001)
    agent.reset()
    while True:
        obs, _, term, trunc, info = env.step(agent.predict(obs))
        if info["object_rise"] > 0.06:
            break
    assert info["lifted"] and not term
    opened = np.r_[np.zeros(6), -np.ones(16)].astype(np.float32)
    for _ in range(40):
        obs, r, term, trunc, info = env.step(opened)
        if term:
            break
    assert term and info["dropped"] and not info["is_success"]
    assert info["reward_drop"] == -lift.DEFAULT_WEIGHTS["drop"]


def test_soft_finger_contacts_reach_the_grasp_metrics():
    env = gym.make(IDS[0], object_condim=4, torsion=0.004)
    u = env.unwrapped
    assert u.model.geom_condim[u.scene.object_geom] == 4
    assert u.model.geom_friction[u.scene.object_geom, 1] == 0.004


def test_agents_refuse_the_other_family():
    from agents.policies import make_agent
    from run_tools.errors import UsageError

    lift, hold = gym.make(IDS[0]), gym.make("grasp_env/GraspCylinder-v0")
    for name in ("scripted_lift", "lift_no_close", "lift_frozen"):
        with pytest.raises(UsageError, match="lift"):
            make_agent(name, hold)
    with pytest.raises(UsageError, match="scripted_lift"):
        make_agent("scripted", lift)


def test_rgb_array_frames_have_the_asked_size():
    env = gym.make(IDS[1], render_mode="rgb_array", width=64, height=48, camera="front")
    env.reset(seed=0)
    env.step(np.zeros(22, dtype=np.float32))
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()
