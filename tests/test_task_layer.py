"""A task is one module on the engine: a toy third task, defined here alone, runs as an env.

"Touch": the hand's object floats (weightless) at the grasp-region centre; the reward is the
fingers touching it / 4, success is two fingers or more on the step. It sets only what the
hold and lift tasks set: its reward table, where the object starts, its outcome; the engine
gives it the step loop, the observation, the mechanics info and the checks of its arguments.
"""

from __future__ import annotations

from typing import NamedTuple

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import grasp_env  # noqa: F401
from grasp_env.envs import features
from grasp_env.envs.engine import TaskEnv
from grasp_env.envs.placement import start_pose
from grasp_env.hand.scene import release_support
from grasp_env.shapes import Cylinder, SceneObject
from grasp_env.tasks.base import StepReadings, Task


class TouchOutcome(NamedTuple):
    dropped: bool
    success: bool


class TouchTask(Task):
    """Touch the floating object with at least two fingers."""

    terms = {"touch": (1.0, "fingers touching the object / 4")}

    def load_object(self, obj: SceneObject) -> None:
        super().load_object(obj)
        self.scene.model.body_gravcomp[self.scene.ids.object_body] = 1.0  # it floats

    def place(self, obj: SceneObject, rng: np.random.Generator) -> None:
        scene = self.scene
        d, ids = scene.data, scene.ids
        palm_pos, palm_rot = features.palm_pose(d, ids)
        pos, quat = start_pose(self.config.hand, obj.shape, palm_pos, palm_rot, rng, 0.0, 0.0)
        scene.set_object_pose(pos, quat)
        release_support(scene.model, d)  # the support column is parked
        import mujoco

        mujoco.mj_forward(scene.model, d)

    def outcome(self, step: int) -> TouchOutcome:
        s = self.scene
        cs = features.hand_object_contacts(s.model, s.data, s.ids.object_geom_mask,
                                           s.ids.geom_finger)
        return TouchOutcome(False, cs.fingers_in_contact(s.ids.n_fingers) >= 2)

    def crushed(self, outcome: TouchOutcome) -> TouchOutcome:
        return TouchOutcome(outcome.dropped, False)

    def reward_terms(self, readings: StepReadings, outcome: TouchOutcome) -> dict[str, float]:
        return {"touch": readings.contacts.fingers_in_contact / readings.n_fingers}

    def unstable(self) -> TouchOutcome:
        return TouchOutcome(False, False)


class TouchEnv(TaskEnv):
    task_type = TouchTask
    default_shape = Cylinder(radius=0.03, height=0.10)


ENV_ID = "grasp_env_test/Touch-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=TouchEnv, max_episode_steps=20)


def test_the_toy_task_passes_gymnasium_and_sb3_checks():
    env = gym.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(TouchEnv(), warn=True)


def test_the_toy_task_rewards_touching_fingers_and_succeeds_on_two():
    env = gym.make(ENV_ID, touch_weight=2.0)
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (104,) and "crush_limit" in info
    relaxed, squeeze = -np.ones(16, np.float32), np.ones(16, np.float32)
    infos = [env.step(relaxed if k < 3 else squeeze)[4] for k in range(15)]
    for i in infos:
        assert i["reward_touch"] == 2.0 * i["fingers_in_contact"] / 4
        assert i["is_success"] == (i["fingers_in_contact"] >= 2)
    assert not infos[2]["is_success"] and infos[-1]["is_success"]
    assert {"epsilon", "wrench_residual", "tension_needed"} <= set(infos[-1])


def test_the_toy_task_checks_its_arguments():
    with pytest.raises(ValueError, match="touch_weight"):
        gym.make(ENV_ID, touch_weight="1")
    with pytest.raises(ValueError, match="settle_time"):
        gym.make(ENV_ID, settle_time=0.1)  # a hold-task argument: not this task's


@pytest.mark.parametrize("env_id", [*(i for i in gym.registry if i.startswith("grasp_env/")),
                                    ENV_ID])
def test_every_task_reports_the_info_keys_it_declares(env_id):
    """A task's declared info contract (``step_info_doc``, ``reset_info_doc``) is what its
    env reports, on every task, the toy included."""
    env = gym.make(env_id)
    task = env.unwrapped.task
    _, info = env.reset(seed=0)
    assert set(info) == {"object", "is_success", "sim_unstable", *task.reset_info_doc}
    info = env.step(env.action_space.sample())[4]
    assert set(info) == {*task.step_info_doc, *("reward_" + t for t in task.terms)}
