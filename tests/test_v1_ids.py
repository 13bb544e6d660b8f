"""The -v1 ids: every task again, same entry point and step limit, on cheaper physics (the
hold tasks on ``V1_PHYSICS``, the lift tasks on ``LIFT_V1_PHYSICS``); a -v1 id is its v0 id
made with those kwargs, step for step."""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import grasp_env
from agents.scripted_lift import ScriptedLiftAgent
from benchmarks import metric_validity
from benchmarks.contact_sanity import ContactSanity

V0_IDS = sorted(i for i in gym.registry if i.startswith("grasp_env/") and i.endswith("-v0"))
LIFT_V1_IDS = ("grasp_env/LiftCylinder-v1", "grasp_env/LiftPyramid-v1")


def test_every_task_has_both_versions():
    v1 = sorted(i for i in gym.registry if i.startswith("grasp_env/") and i.endswith("-v1"))
    assert len(V0_IDS) == 4 and sorted(grasp_env.V1_TASKS) == V0_IDS
    assert v1 == [i.replace("-v0", "-v1") for i in V0_IDS]
    assert v1 == ["grasp_env/GraspCylinder-v1", "grasp_env/GraspPyramid-v1", *LIFT_V1_IDS]


def test_the_hold_and_the_lift_tasks_take_their_own_v1_physics():
    assert grasp_env.V1_PHYSICS == {"timestep": 0.005, "frame_skip": 8}
    assert grasp_env.LIFT_V1_PHYSICS == {"timestep": 0.004, "frame_skip": 10}
    assert {v0_id: physics for v0_id, physics in grasp_env.V1_TASKS.items()} == {
        "grasp_env/GraspCylinder-v0": grasp_env.V1_PHYSICS,
        "grasp_env/GraspPyramid-v0": grasp_env.V1_PHYSICS,
        "grasp_env/LiftCylinder-v0": grasp_env.LIFT_V1_PHYSICS,
        "grasp_env/LiftPyramid-v0": grasp_env.LIFT_V1_PHYSICS,
    }


@pytest.mark.parametrize(("v0_id", "physics"), list(grasp_env.V1_TASKS.items()))
def test_v1_is_v0_on_the_v1_physics(v0_id, physics):
    v0, v1 = gym.spec(v0_id), gym.spec(v0_id.replace("-v0", "-v1"))
    assert v1.entry_point == v0.entry_point and v1.max_episode_steps == v0.max_episode_steps
    assert v0.kwargs == {} and v1.kwargs == physics
    a, b = gym.make(v0_id).unwrapped, gym.make(v1.id).unwrapped
    assert (b.model.opt.timestep, b.frame_skip) == (physics["timestep"], physics["frame_skip"])
    assert (b.model.opt.timestep, b.frame_skip) != (a.model.opt.timestep, a.frame_skip)
    assert b.dt == pytest.approx(a.dt) and b.dt == pytest.approx(0.04)
    for name in ("iterations", "tolerance", "impratio", "cone", "solver", "integrator"):
        assert getattr(b.model.opt, name) == getattr(a.model.opt, name), name


def _bits(value: object) -> object:
    """A value reduced to something ``==`` compares bit for bit (floats by their bytes)."""
    if isinstance(value, dict):
        return {k: _bits(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return tuple(_bits(v) for v in value)
    if isinstance(value, (float, np.floating, np.ndarray)):
        arr = np.asarray(value)
        return (arr.dtype.str, arr.shape, arr.tobytes())
    return value


def _same_episode(v0_id: str, physics: dict, policy: str, seed: int) -> int:
    """One full episode of the -v1 id and of its v0 id made with ``physics``, the same actions
    on both; every step's observation, reward, flags and info must be bitwise equal. Returns
    the episode's length."""
    registered = gym.make(v0_id.replace("-v0", "-v1"))
    by_kwargs = gym.make(v0_id, **physics)
    try:
        obs, info = registered.reset(seed=seed)
        obs_k, info_k = by_kwargs.reset(seed=seed)
        assert _bits(obs) == _bits(obs_k) and _bits(info) == _bits(info_k)
        agent = ScriptedLiftAgent(registered) if policy == "scripted" else None
        if agent is not None:
            agent.reset(obs, info)
        rng = np.random.default_rng(seed)
        steps = 0
        while True:
            action = (np.asarray(agent.predict(obs), dtype=np.float32) if agent is not None
                      else rng.uniform(-1.0, 1.0, registered.action_space.shape)
                      .astype(np.float32))
            got = registered.step(action)
            want = by_kwargs.step(action)
            steps += 1
            assert _bits(got) == _bits(want), f"{v0_id} {policy}: step {steps} differs"
            obs = got[0]
            if got[2] or got[3]:
                break
        d, e = registered.unwrapped.data, by_kwargs.unwrapped.data
        for name in ("qpos", "qvel", "act", "ctrl"):
            assert getattr(d, name).tobytes() == getattr(e, name).tobytes(), name
        return steps
    finally:
        registered.close()
        by_kwargs.close()


@pytest.mark.parametrize(("v0_id", "physics"), list(grasp_env.V1_TASKS.items()))
def test_v1_id_steps_bitwise_as_v0_made_with_its_physics(v0_id, physics):
    assert 0 < _same_episode(v0_id, physics, "random", seed=11) <= gym.spec(v0_id).max_episode_steps


def test_lift_cylinder_v1_is_v0_at_4ms_x_10_under_the_scripted_lift():
    """The case the from-scratch PPO runs rely on: ``LiftCylinder-v1`` is
    ``LiftCylinder-v0`` with ``timestep=0.004, frame_skip=10``, through contact and lift."""
    assert _same_episode("grasp_env/LiftCylinder-v0", {"timestep": 0.004, "frame_skip": 10},
                         "scripted", seed=3) > 0


@pytest.mark.parametrize("env_id", LIFT_V1_IDS)
def test_lift_v1_passes_gymnasium_and_sb3_check_env_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(gym.make(env_id).unwrapped, skip_render_check=True)
        check_env(gym.make(env_id), warn=True)
    assert [str(w.message) for w in caught] == []


def test_the_lift_scratch_config_runs_the_v1_ids_as_its_v0_keys_with_their_physics():
    """``ppo_lift_scratch.yml``: the -v1 keys are the v0 keys' settings without the physics,
    which the v0 keys pass as ``env_kwargs`` and the -v1 ids carry."""
    from train.hyperparams import load_hyperparams

    config = Path(__file__).resolve().parents[1] / "agents/hyperparams/ppo_lift_scratch.yml"
    for v0_id in ("grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"):
        v0 = load_hyperparams(config, v0_id)
        v1 = load_hyperparams(config, v0_id.replace("-v0", "-v1"))
        assert v0.pop("env_kwargs") == grasp_env.V1_TASKS[v0_id] == grasp_env.LIFT_V1_PHYSICS
        assert "env_kwargs" not in v1 and v1 == v0


def test_contact_sanity_reads_penetration_and_warnings():
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="plane" size="1 1 .1"/><body pos="0 0 0.095">'
        '<freejoint/><geom type="sphere" size="0.1"/></body></worldbody></mujoco>')
    data = mujoco.MjData(model)
    sanity = ContactSanity()
    data.warning.number[int(mujoco.mjtWarning.mjWARN_BADQACC)] = 3  # before the episode
    sanity.start(data)
    mujoco.mj_forward(model, data)
    sanity.observe(data)
    data.warning.number[int(mujoco.mjtWarning.mjWARN_BADQACC)] += 2
    got = sanity.result(data)
    assert got["depth_mm"] == pytest.approx(5.0, abs=1e-6)
    assert got["contacts"] == 1.0 and got["warnings"] == 2
    data.qpos[2] = 0.2  # clear of the plane: no contact, no penetration
    sanity.start(data)
    mujoco.mj_forward(model, data)
    sanity.observe(data)
    assert sanity.result(data) == {"depth_mm": 0.0, "contacts": 0.0, "warnings": 0}
    assert np.isnan(ContactSanity().result(data)["contacts"])


def test_paired_auc_difference_pairs_records_by_episode():
    rng = np.random.default_rng(0)
    success = rng.random(60) < 0.5
    noise = rng.normal(0.0, 1.0, 60)

    def records(separation: float) -> list[dict]:
        return [{"episode": i, "success": bool(s), "grasped": {"load_margin": n + separation * s}}
                for i, (s, n) in enumerate(zip(success, noise, strict=True))]

    same = metric_validity.paired_auc_difference(records(1.0), records(1.0), "grasped",
                                                 "load_margin", 200, rng)
    assert same == (0.0, 0.0, 0.0)
    d, lo, hi = metric_validity.paired_auc_difference(records(0.0), records(10.0), "grasped",
                                                      "load_margin", 200, rng)
    assert d == pytest.approx(1.0 - metric_validity.auc(noise, success)) and lo <= d <= hi
    assert lo > 0.0
    lines = metric_validity.comparison_table(records(0.0), records(10.0), 200, 0, ("grasped",))
    assert lines[-1].startswith("best analytic metric at grasped: baseline load_margin")
    with pytest.raises(ValueError, match="no episode"):
        metric_validity.paired_auc_difference(records(0.0), [], "grasped", "load_margin", 10,
                                              rng)
