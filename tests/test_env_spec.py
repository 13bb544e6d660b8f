"""The env docstrings (the specification) match the spaces and the definitions they are
rendered from, and every step's ``info`` honours the contract of ``grasp_env.envs.info``."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the ids)
from grasp_env.envs.grasp import GraspCylinderEnv, GraspPyramidEnv
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.tasks import hold, rewards

CLASSES = [GraspCylinderEnv, GraspPyramidEnv]


@pytest.mark.parametrize("cls", CLASSES)
def test_documented_observation_layout_matches_space(cls):
    env = cls()
    layout = env.obs_layout
    assert sum(layout.values()) == env.observation_space.shape[0]
    rows = re.findall(r"^\s+(\d+)\s+([a-z_]+)\s+(\d+)\s{2}", cls.__doc__, flags=re.M)
    assert [(n, int(s)) for _, n, s in rows] == list(layout.items())
    starts = np.cumsum([0] + list(layout.values()))[:-1]
    assert [int(i) for i, _, _ in rows] == starts.tolist()
    assert f"({env.observation_space.shape[0]},)" in cls.__doc__
    for section in ("Description", "Action Space", "Observation Space", "Rewards",
                    "Starting State", "Episode End", "Arguments", "Version History"):
        assert f"## {section}" in cls.__doc__


@pytest.mark.parametrize("cls", CLASSES)
def test_doc_numbers_come_from_the_definitions(cls):
    doc = " ".join(cls.__doc__.split())  # the text is wrapped: compare on one line
    for term in hold.REWARD_TERMS:
        assert f"``{term}`` (default weight {hold.DEFAULT_WEIGHTS[term]:g}): " \
               f"{' '.join(hold.DEFINITIONS[term].split())}" in doc
    for scale in (rewards.APPROACH_SCALE, rewards.EPSILON_SCALE, rewards.RESIDUAL_CAP):
        assert f"{scale:g}" in doc
    assert f"({hold.SETTLE_DAMPING[0]:g} N s/m, {hold.SETTLE_DAMPING[1]:g} N m s/rad" in doc
    shape = cls().config.shape
    for name in hold.HoldTask.argument_names(shape):
        if not name.endswith("_weight"):
            assert f"``{name}``" in doc, name
    for arg in hold.ARGUMENTS:
        if arg.default is not None:
            assert f"``{arg.name}`` (default {arg.default!r})" in doc, arg.name


@pytest.mark.parametrize("env_id", ["grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"])
def test_every_step_info_has_the_contract_keys_unstable_step_included(env_id, tmp_path,
                                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the blow-up to ./MUJOCO_LOG.TXT
    want = {*hold.STEP_INFO_KEYS, *(REWARD_PREFIX + t for t in hold.REWARD_TERMS)}
    env = gym.make(env_id)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(16, np.float32))
    assert set(info) == want
    env.unwrapped.data.qvel[:] = 1e12
    _, _, _, trunc, info = env.step(np.zeros(16, np.float32))
    assert trunc and info["sim_unstable"] and set(info) == want
    assert info["released"] is False  # 2 steps into the 5-step settle phase


@pytest.mark.parametrize("cls", CLASSES)
def test_observation_slices_tile_the_documented_layout(cls):
    from grasp_env.envs.observation import observation_slice

    layout = cls().obs_layout
    starts = np.cumsum([0] + list(layout.values()))
    for (name, size), start in zip(layout.items(), starts[:-1], strict=False):
        assert observation_slice(layout, name) == slice(int(start), int(start) + size)
    with pytest.raises(KeyError, match="tendon_tensions"):
        observation_slice(layout, "tendon_tensions")
