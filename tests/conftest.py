"""Shared fixtures. MUJOCO_GL must be set before mujoco is first imported (headless renders)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

#: Hand sizes used across the hand tests: default male, small (about 5th pct female), large.
HAND_SIZES = [(0.190, 0.085), (0.165, 0.072), (0.215, 0.100)]


@pytest.fixture(params=HAND_SIZES, ids=lambda s: f"HL{s[0]}-HB{s[1]}")
def hand_params(request):
    from grasp_env.hand import HandParams

    return HandParams(hand_length=request.param[0], hand_breadth=request.param[1])


@pytest.fixture
def closed_hand():
    """``make(seed=0, steps=12, **env_kwargs) -> (agent_view, ContactSet)``: a cylinder env after
    ``steps`` steps of a closing command (flexors half, the rest relaxed), with >= 3 contacts."""
    import gymnasium as gym
    import numpy as np

    import grasp_env  # noqa: F401
    from grasp_env.envs import features as F

    made = []

    def make(seed=0, steps=12, **kwargs):
        env = gym.make("grasp_env/GraspCylinder-v0", **kwargs)
        made.append(env)
        env.reset(seed=seed)
        a = -np.ones(16, dtype=np.float32)
        a[[0, 2, 5, 8, 11]] = 0.0
        for _ in range(steps):
            env.step(a)
        v = env.unwrapped.agent_view
        cs = F.hand_object_contacts(v.model, v.data, v.object_geom_mask, v.ids.geom_finger)
        assert cs.count >= 3
        return v, cs

    yield make
    for env in made:
        env.close()
