"""The env's ``load_margin`` / ``friction_margin`` info: the mechanics functions on the step's
own contacts and weight, the documented no-contact values, and no effect on the reward."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.envs import features
from grasp_env.envs.grasp_mechanics import NO_CONTACT_FORCES
from grasp_env.mechanics import Grasp, friction_margin, load_margin
from grasp_env.tasks.hold import STEP_INFO


@pytest.mark.parametrize("env_id", ["grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"])
def test_info_margins_are_the_mechanics_of_the_step_contacts(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    v = env.unwrapped.agent_view
    a = np.full(16, -0.4, dtype=np.float32)
    seen = 0
    for _ in range(20):
        _, _, term, _, info = env.step(a)
        cs = features.hand_object_contacts(v.model, v.data, v.object_geom_mask, v.ids.geom_finger)
        g = cs.as_grasp(v.data.xipos[v.ids.object_body])
        load = np.r_[v.object.mass * v.model.opt.gravity, 0.0, 0.0, 0.0]
        # the env's compiled pass on the raw contact arrays vs the references on the Grasp
        assert info["load_margin"] == pytest.approx(load_margin(g, cs.forces, load),
                                                    rel=1e-12, abs=1e-12)
        assert info["friction_margin"] == pytest.approx(friction_margin(g, cs.forces),
                                                        rel=1e-12, abs=1e-12)
        seen += cs.count > 0
        if term:
            break
    assert seen >= 5  # the comparison ran on real contacts, not only on empty sets
    env.close()


def test_no_contact_values_are_what_the_functions_give():
    empty = Grasp(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3))
    load = [0, 0, -1.0, 0, 0, 0]
    assert NO_CONTACT_FORCES.load_margin == load_margin(empty, np.zeros((0, 3)), load)
    assert NO_CONTACT_FORCES.friction_margin == friction_margin(empty, np.zeros((0, 3)))
    env = gym.make("grasp_env/GraspCylinder-v0")
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(-np.ones(16, dtype=np.float32))  # open hand: no contact
    assert info["contact_count"] == 0
    assert info["load_margin"] == -1.0 and info["friction_margin"] == 0.0
    assert {"load_margin", "friction_margin"} <= set(STEP_INFO)
    env.close()
