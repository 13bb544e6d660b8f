"""The grasp environments against the Gymnasium/SB3 contracts and the documented spec."""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest
from helpers_env_checks import (
    assert_gymnasium_check_env_silent,
    assert_instability_truncates,
    assert_sb3_check_env_silent,
)

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.observation import observation_layout
from grasp_env.tasks.hold import REWARD_TERMS

#: every registered hold task (v0 and v1)
IDS = tuple(i for i in gym.registry if i.startswith("grasp_env/Grasp"))


def _closing_action(env: gym.Env) -> np.ndarray:
    """Flexors + thumb opposition at mid tension: the hand closes on the object."""
    a = -np.ones(env.action_space.shape, dtype=np.float32)
    a[[0, 2, 5, 8, 11]] = 0.0
    return a


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    assert_gymnasium_check_env_silent(env_id)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    assert_sb3_check_env_silent(env_id)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_actions_identical_trajectories(env_id):
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (25, 16)).astype(np.float32)
    runs = []
    for _ in range(2):
        env = gym.make(env_id)
        obs, info = env.reset(seed=123)
        traj = [obs]
        rews = []
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            traj.append(obs)
            rews.append(r)
            if term or trunc:
                break
        runs.append((np.array(traj), np.array(rews), info["object"]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]
    env = gym.make(env_id)
    _, other = env.reset(seed=124)
    assert other["object"] != runs[0][2]  # the seed does change the object


@pytest.mark.parametrize("env_id", IDS)
def test_obs_finite_in_space_fresh_memory_and_reward_is_sum_of_terms(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert set(info["object"]) == {"kind", "radius" if "Cyl" in env_id else "base", "height",
                                   "mass", "mu", "material"}
    prev = obs
    rng = np.random.default_rng(0)
    for k in range(40):
        a = _closing_action(env) if k % 3 else rng.uniform(-1, 1, 16).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        assert obs.dtype == np.float32 and np.all(np.isfinite(obs))
        assert env.observation_space.contains(obs)
        assert not np.shares_memory(obs, prev)
        terms = [info["reward_" + t] for t in REWARD_TERMS]
        assert all(np.isfinite(terms))
        assert r == pytest.approx(sum(terms), abs=1e-12)
        for key in ("epsilon", "force_closure", "wrench_residual", "contact_count",
                    "fingers_in_contact", "min_grip_force", "tendon_tension", "is_success",
                    "sim_unstable"):
            assert key in info
        prev = obs
        if term or trunc:
            break


def test_closing_hand_produces_mechanics_signal():
    env = gym.make(IDS[0])
    env.reset(seed=1)
    seen = []
    for _ in range(12):
        _, _, term, trunc, info = env.step(_closing_action(env))
        seen.append(info)
    last = seen[-1]
    assert last["fingers_in_contact"] >= 3 and last["contact_count"] >= 3
    assert last["force_closure"] and last["epsilon"] > 0
    assert last["grip_feasible"] and last["min_grip_force"] > 0
    assert last["wrench_residual"] < 0.2  # the hand carries the weight after release
    assert seen[0]["reward_approach"] < seen[-1]["reward_approach"] + 1e-9


def test_reward_weights_scale_terms_and_zero_weight_removes_term():
    a = gym.make(IDS[0])
    b = gym.make(IDS[0], hold_weight=0.0, closure_weight=3.0)
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(10):
        _, ra, _, _, ia = a.step(_closing_action(a))
        _, rb, _, _, ib = b.step(_closing_action(b))
    assert ib["reward_hold"] == 0.0
    assert ib["reward_closure"] == pytest.approx(3.0 * ia["reward_closure"])
    assert rb == pytest.approx(ra - ia["reward_hold"] + 2.0 * ia["reward_closure"])


def test_non_finite_action_raises_naming_indices_and_out_of_range_is_clipped():
    env = gym.make(IDS[0])
    env.reset(seed=0)
    a = np.zeros(16, dtype=np.float32)
    a[[2, 7]] = [np.nan, np.inf]
    with pytest.raises(ValueError, match=r"\[2, 7\]"):
        env.unwrapped.step(a)
    e1, e2 = gym.make(IDS[0]).unwrapped, gym.make(IDS[0]).unwrapped
    e1.reset(seed=0)
    e2.reset(seed=0)
    o1, *_ = e1.step(np.full(16, 5.0))
    o2, *_ = e2.step(np.ones(16))
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_allclose(e1.data.ctrl, -e1.agent_view.t_max)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mass_range": (-0.1, 0.2)}, "mass_range"),
        ({"mu_range": (0.0, 0.3)}, "mu_range"),
        ({"radius_range": (0.02, 0.2)}, "radius_range"),
        ({"radius_range": (0.001, 0.02)}, "radius_range"),
        ({"height_range": (0.05, 1.0)}, "height_range"),
        ({"materials": ("plastic", "wood")}, "materials"),
        ({"grip_weight": 1.0}, "grip_weight"),
        ({"hold_weight": float("nan")}, "hold_weight"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"camera": "nope"}, "camera"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"hand_length": -0.19}, "hand_length"),
        ({"object_condim": 6}, "object_condim"),
    ],
)
def test_bad_kwargs_raise_at_make_naming_the_argument(kwargs, name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own render_mode warning precedes ours
        with pytest.raises(ValueError, match=name):
            gym.make(IDS[0], **kwargs)


def test_bad_pyramid_kwargs():
    with pytest.raises(ValueError, match="base_range"):
        gym.make(IDS[1], base_range=(0.05, 0.5))
    with pytest.raises(ValueError, match="radius_range"):
        gym.make(IDS[1], radius_range=(0.02, 0.03))


def test_sim_blow_up_truncates_with_flag_and_finite_obs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to ./MUJOCO_LOG.TXT
    env = gym.make(IDS[0])
    assert_instability_truncates(env, _closing_action(env),
                                 ["reward_" + t for t in REWARD_TERMS])


def test_time_limit_and_success_info():
    env = gym.make(IDS[0])
    env.reset(seed=2)
    steps = 0
    while True:
        _, _, term, trunc, info = env.step(_closing_action(env))
        steps += 1
        if term or trunc:
            break
    assert steps == grasp_env.MAX_EPISODE_STEPS and trunc and not term
    assert isinstance(info["is_success"], bool)


def test_letting_go_drops_terminates_with_penalty():
    env = gym.make(IDS[0])
    env.reset(seed=0)
    for _ in range(40):
        _, _, term, trunc, info = env.step(-np.ones(16, dtype=np.float32))
        if term or trunc:
            break
    assert term and not info["is_success"] and info["reward_drop"] < 0


def test_vector_envs():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = gym.make_vec(IDS[0], num_envs=2, vectorization_mode="sync")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, sum(observation_layout().values()))
    obs, r, *_ = venv.step(np.zeros((2, 16), dtype=np.float32))
    assert np.all(np.isfinite(obs)) and r.shape == (2,)
    venv.close()
    sub = SubprocVecEnv([lambda: gym.make(IDS[0]), lambda: gym.make(IDS[1])],
                        start_method="fork")
    obs = sub.reset()
    obs, r, done, infos = sub.step(np.zeros((2, 16), dtype=np.float32))
    assert obs.shape[0] == 2 and np.all(np.isfinite(obs)) and "epsilon" in infos[0]
    sub.close()


def test_reset_info_object_and_randomisation_within_ranges():
    env = gym.make(IDS[1], base_range=(0.05, 0.06), height_range=(0.07, 0.08),
                   mass_range=(0.1, 0.12), materials=("rubber",))
    for seed in range(5):
        _, info = env.reset(seed=seed)
        o = info["object"]
        assert 0.05 <= o["base"] <= 0.06 and 0.07 <= o["height"] <= 0.08
        assert 0.1 <= o["mass"] <= 0.12 and o["material"] == "rubber" and 0.8 <= o["mu"] <= 1.0
        m = env.unwrapped.model
        assert m.body_mass[env.unwrapped.ids.object_body] == pytest.approx(o["mass"])


def test_rgb_array_render_shows_the_hand():
    import mujoco

    env = gym.make(IDS[0], render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # not blank
    u = env.unwrapped
    seg = mujoco.Renderer(u.model, height=120, width=160)
    seg.enable_segmentation_rendering()
    seg.update_scene(u.data, camera=u.camera)
    ids = seg.render()[..., 0]
    hand = np.isin(ids, np.flatnonzero(u.ids.geom_finger >= 0))
    assert hand.mean() > 0.02  # hand geoms cover a visible part of the frame
    seg.close()
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_reset_never_starts_in_contact_with_the_hand(env_id):
    from grasp_env.envs import features

    env = gym.make(env_id, yaw_jitter=0.5, position_jitter=0.005)
    u = env.unwrapped
    for seed in range(15):
        env.reset(seed=seed)
        view = u.agent_view
        cs = features.hand_object_contacts(view.model, view.data, view.object_geom_mask,
                                    view.ids.geom_finger)
        assert cs.count == 0, f"seed {seed}: object starts touching the hand"


def test_human_render_without_a_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(IDS[0], render_mode="human")
    with pytest.raises(RuntimeError, match="display"):
        env.reset(seed=0)


def test_public_views_and_probe_hooks():
    """The engine's views (step count, tensions, outcome, mechanics) and the hold task's
    probe hooks (a probe's own disturbance and crush limit) act on the episode."""
    env = gym.make("grasp_env/GraspCylinder-v0")
    u = env.unwrapped
    env.reset(seed=1)
    assert u.step_count == 0 and u.outcome is None and not u.tensions.any()
    assert u.hold_step == round((0.2 + 0.32) / u.dt) and not u.released

    class Push:
        def at(self, step: int) -> np.ndarray:
            return np.array([0.0, 0.0, 0.01 * step, 0.0, 0.0, 0.0])

    u.set_disturbance(Push())
    action = np.full(16, 0.3, np.float32)
    _, _, _, _, info = env.step(action)
    assert u.step_count == 1 and u.outcome is not None and u.mechanics.metrics is not None
    np.testing.assert_allclose(u.tensions, 0.65 * u.agent_view.t_max)
    assert info["disturbance_force"].tolist() == [0.0, 0.0, 0.01]
    assert u.data.xfrc_applied[u.ids.object_body, 2] == 0.01
    u.set_crush_limit(0.0)  # any grip crushes from now on
    crushed = False
    for _ in range(10):
        _, _, term, _, info = env.step(action)
        if info["crushed"]:
            crushed = term and not info["is_success"]
            break
    assert crushed and u.crush_limit == 0.0
