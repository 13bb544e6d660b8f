"""The speed benchmarks' env and physics choice (``benchmarks/physics_choice.py``) and the step
profile's mirror of ``GraspEnv.step`` (``benchmarks/profile_step.py`` raises on a mismatch)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from benchmarks import physics_choice as P


def test_every_registered_grasp_env_id_is_benchmarked():
    ids = P.registered_env_ids()
    assert {"grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"} <= set(ids)
    assert ids == tuple(sorted(i for i in gym.registry if i.startswith("grasp_env/")))


@pytest.mark.parametrize("physics", ["v1", "v1-soft"])
def test_v1_physics_is_5_ms_x_8_at_the_same_env_dt(physics):
    v0 = P.make_env("grasp_env/GraspPyramid-v0", "v0")
    env = P.make_env("grasp_env/GraspPyramid-v0", physics)
    assert env.model.opt.timestep == 0.005 and env.frame_skip == 8
    assert math.isclose(env.dt, v0.dt, rel_tol=1e-12)
    assert env.config.object_condim == (4 if physics == "v1-soft" else v0.config.object_condim)
    env.reset(seed=0)
    t0 = env.data.time
    env.step(np.zeros(16, np.float32))
    assert math.isclose(env.data.time - t0, 8 * 0.005, rel_tol=1e-9)
    wrapped = P.make_env("grasp_env/GraspPyramid-v0", physics, wrapped=True)
    assert wrapped.unwrapped.frame_skip == 8 and wrapped is not wrapped.unwrapped


def test_unknown_physics_is_named():
    with pytest.raises(ValueError, match="'v2'"):
        P.make_env("grasp_env/GraspPyramid-v0", "v2")


def test_profile_step_mirrors_env_step():
    from benchmarks import profile_step

    out = profile_step.profile("grasp_env/GraspPyramid-v0", "random", 1, "v1")
    assert out["steps"] >= 1 and out["phys"] > 0.0 and out["over"] >= 1.0
