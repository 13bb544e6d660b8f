"""The env's mechanics ``info`` is ``mechanics.assess`` of that step's contacts, bit for bit,
on live states of seeded episodes (random and scripted actions, point and soft contacts):
point or soft model by condim, 8 edges, torque scale = the object's half extent, load =
weight, compiled backend (epsilon, force_closure, min_grip_force, grip_feasible,
tension_needed). The env caches its mechanics while the contacts stay put; the test turns the
cache off so that every step's ``info`` belongs to that step's contacts. (That the figures
are also those of the code before ``assess`` existed is tests/test_golden_episodes.py.)
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from agents.scripted import MechanicsGripAgent
from grasp_env.envs import features
from grasp_env.envs import grasp_mechanics as env_module
from grasp_env.mechanics import Grasp, assess
from grasp_env.mechanics.statics import TendonStatics

ENV_IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0")


def _contacts(env):
    v = env.unwrapped.agent_view
    return features.hand_object_contacts(v.model, v.data, v.object_geom_mask, v.ids.geom_finger)


def _env_quality(env, statics):
    """assess as the env reward will call it."""
    v = env.unwrapped.agent_view
    m, d, ids = v.model, v.data, v.ids
    cs = _contacts(env)
    grasp = Grasp(cs.positions, cs.normals, cs.mu, d.xipos[ids.object_body],
                  model=cs.contact_model, torsion=cs.torsion,
                  torque_scale=v.object.shape.half_extent)
    load = np.r_[v.object.mass * m.opt.gravity, 0.0, 0.0, 0.0]
    return assess(grasp, load, statics=statics, data=d, bodies=m.geom_bodyid[cs.hand_geoms])


def _check_info(info, q, where):
    assert info["epsilon"] == q.epsilon, where
    assert info["force_closure"] == q.force_closure, where
    assert info["grip_feasible"] == q.grip_feasible, where
    assert info["min_grip_force"] == q.grip_total, where
    assert info["tension_needed"] == float(q.tensions.sum()), where


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("policy", ["random", "scripted"])
def test_env_info_is_assess_of_the_contacts(env_id, policy, monkeypatch):
    # refresh mechanics every step: no contact set counts as unmoved
    monkeypatch.setattr(env_module, "within", lambda *args: False)
    env = gym.make(env_id)
    u = env.unwrapped
    statics = TendonStatics(u.model, u.ids.tendons, u.ids.hand_dof)
    steps = feasible = closure = 0
    for seed in range(5):
        obs, _ = env.reset(seed=7_000 + seed)
        agent = MechanicsGripAgent(env) if policy == "scripted" else None
        rng = np.random.default_rng(seed)
        done = False
        while not done:
            if agent is None:
                action = rng.uniform(-1, 1, 16).astype(np.float32)
            else:
                action = agent.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            if info["sim_unstable"]:
                continue
            q = _env_quality(env, statics)
            _check_info(info, q, (seed, steps))
            steps += 1
            feasible += q.grip_feasible
            closure += bool(q.force_closure)
    env.close()
    # the comparison covers grasps that hold, not only empty hands
    assert steps >= 50 and feasible >= 10 and closure >= 5


def test_env_info_is_assess_of_soft_contacts(monkeypatch):
    monkeypatch.setattr(env_module, "within", lambda *args: False)
    env = gym.make("grasp_env/GraspCylinder-v0", object_condim=4, torsion=0.004)
    u = env.unwrapped
    statics = TendonStatics(u.model, u.ids.tendons, u.ids.hand_dof)
    env.reset(seed=0)
    a = -np.ones(16, dtype=np.float32)
    a[[0, 2, 5, 8, 11]] = 0.0
    soft = 0
    for step in range(20):
        _, _, terminated, truncated, info = env.step(a)
        q = _env_quality(env, statics)
        _check_info(info, q, step)
        soft += _contacts(env).contact_model == "soft" and q.epsilon > 0
        if terminated or truncated:
            break
    env.close()
    assert soft >= 5


def test_assess_contract_details():
    p = np.array([[0.03, 0, 0], [-0.03, 0, 0]])
    two = Grasp(p, -p, 0.8, np.zeros(3))
    load = np.array([0, 0, -1.0, 0, 0, 0])
    q = assess(two, load)
    assert q.epsilon == 0.0 and q.force_closure is False  # 2 point contacts: rank 5
    assert q.grip_feasible and q.tensions is None and q.wrench_residual is None
    r = assess(two, load, applied_forces=q.grip_forces, quality=False)
    assert q.epsilon is not None and r.epsilon is None and r.force_closure is None
    np.testing.assert_allclose(r.wrench_residual, 0.0, atol=1e-9)
    heavy = assess(Grasp(p, -p, 0.0, np.zeros(3)), load)
    assert not heavy.grip_feasible and heavy.grip_total == np.inf
    np.testing.assert_array_equal(heavy.grip_forces, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="load"):
        assess(two, [0, 0, -1.0])
    with pytest.raises(ValueError, match="backend"):
        assess(two, load, backend="fast")
    with pytest.raises(ValueError, match="grasp"):
        assess(p, load)
    with pytest.raises(ValueError, match="data"):
        assess(two, load, statics=object())
