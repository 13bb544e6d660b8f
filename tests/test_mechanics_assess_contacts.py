"""``mechanics.assess_contacts`` (one compiled pass) gives ``assess`` of the same Grasp bit for
bit: every field of the GraspQuality, on live env states (random and squeezing actions, point
and soft contacts, both shapes), and on the cases it hands to ``assess`` (no contacts, other
dtypes, values the checks reject, the qhull route when the fast hull kernel is off)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.envs import features
from grasp_env.mechanics import Grasp, assess, closure
from grasp_env.mechanics.assess import assess_contacts

ENV_IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0")


def _inputs(u):
    """The env's contact arrays, com, load, torque scale, statics and bodies at this state."""
    d, ids = u.data, u.ids
    cs = features.hand_object_contacts(u.model, d, ids.object_geom_mask, ids.geom_finger)
    load = np.zeros(6)
    load[:3] = u.obj.mass * u.model.opt.gravity
    statics = u.mechanics.statics
    bodies = u.model.geom_bodyid[cs.hand_geoms].astype(np.int64)
    return cs, d.xipos[ids.object_body], load, float(u.obj.shape.half_extent), statics, bodies


def _assert_same(a, b, where):
    assert a.epsilon == b.epsilon, where
    assert a.force_closure == b.force_closure, where
    ga, gb = a.grip, b.grip
    assert (ga.feasible, ga.total_normal_force, ga.status, ga.message) == (
        gb.feasible, gb.total_normal_force, gb.status, gb.message), where
    for x, y in ((ga.forces, gb.forces), (ga.normal_forces, gb.normal_forces),
                 (ga.edge_weights, gb.edge_weights), (a.tensions, b.tensions)):
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), where
    assert a.wrench_residual is None and b.wrench_residual is None


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("condim", [3, 4])
def test_assess_contacts_is_assess_on_live_states(env_id, condim):
    env = gym.make(env_id, object_condim=condim)
    u = env.unwrapped
    checked = positive = feasible = 0
    for seed in range(3):
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for step in range(40):
            a = (rng.uniform(-1, 1, 16) if seed != 1 else np.full(16, 0.3)).astype(np.float32)
            _, _, term, trunc, info = env.step(a)
            if info["sim_unstable"]:
                continue
            cs, com, load, rho, statics, bodies = _inputs(u)
            want = assess(Grasp(cs.positions, cs.normals, cs.mu, com, model=cs.contact_model,
                                torsion=cs.torsion, torque_scale=rho), load, statics=statics,
                          data=u.data, bodies=bodies)
            got = assess_contacts(cs.positions, cs.normals, cs.mu, cs.torsion, com, load,
                                  model=cs.contact_model, torque_scale=rho, statics=statics,
                                  data=u.data, bodies=bodies)
            _assert_same(got, want, (seed, step, cs.count))
            checked += cs.count > 0
            positive += got.epsilon > 0.0
            feasible += got.grip_feasible
            if term or trunc:
                break
    env.close()
    assert checked >= 40 and positive >= 5 and feasible >= 5


@pytest.fixture(scope="module")
def held():
    """A cylinder state with several contacts and a positive epsilon."""
    env = gym.make("grasp_env/GraspCylinder-v0")
    u = env.unwrapped
    env.reset(seed=1)
    for _ in range(15):
        env.step(np.full(16, 0.3, np.float32))
    cs, com, load, rho, statics, bodies = _inputs(u)
    assert cs.count >= 3
    yield u, cs, com, load, rho, statics, bodies
    env.close()


def _both(held, **change):
    u, cs, com, load, rho, statics, bodies = held
    args = dict(positions=cs.positions, normals=cs.normals, mu=cs.mu, torsion=cs.torsion,
                center=com, load=load, model=cs.contact_model, torque_scale=rho,
                bodies=bodies)
    args.update(change)
    got = assess_contacts(args["positions"], args["normals"], args["mu"], args["torsion"],
                          args["center"], args["load"], model=args["model"],
                          torque_scale=args["torque_scale"], statics=statics, data=u.data,
                          bodies=args["bodies"])
    grasp = Grasp(args["positions"], args["normals"], args["mu"], args["center"],
                  model=args["model"], torsion=args["torsion"],
                  torque_scale=args["torque_scale"])
    want = assess(grasp, args["load"], statics=statics, data=u.data, bodies=args["bodies"])
    return got, want


def test_assess_contacts_falls_back_to_assess(held, monkeypatch):
    u, cs, com, load, rho, statics, bodies = held
    got, want = _both(held)
    assert got.epsilon > 0.0
    _assert_same(got, want, "plain")
    k = cs.count
    for change in ({"torque_scale": np.float64(rho)},  # not a float: Python route
                   {"positions": np.asfortranarray(cs.positions)},
                   {"bodies": bodies.astype(np.int32)},
                   {"mu": np.full(k, 0.7)},
                   {"model": "soft", "torsion": np.full(k, 0.003)}):
        got, want = _both(held, **change)
        _assert_same(got, want, change)
    empty3, empty = np.zeros((0, 3)), np.zeros(0)
    got, want = _both(held, positions=empty3, normals=empty3, mu=empty, torsion=empty,
                      bodies=np.zeros(0, np.int64))
    _assert_same(got, want, "no contacts")
    assert got.tensions.shape == (statics.tendon_ids.size,)
    monkeypatch.setattr(closure, "hull_kernel", None)  # qhull route on both sides
    got, want = _both(held)
    _assert_same(got, want, "qhull")


def test_assess_contacts_raises_what_grasp_raises(held):
    u, cs, com, load, rho, statics, bodies = held
    bad = cs.normals.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="normals"):
        assess_contacts(cs.positions, bad, cs.mu, cs.torsion, com, load, model="point",
                        torque_scale=rho, statics=statics, data=u.data, bodies=bodies)
    with pytest.raises(ValueError, match="mu"):
        assess_contacts(cs.positions, cs.normals, -cs.mu, cs.torsion, com, load,
                        model="point", torque_scale=rho, statics=statics, data=u.data,
                        bodies=bodies)
    with pytest.raises(ValueError, match="model"):
        assess_contacts(cs.positions, cs.normals, cs.mu, cs.torsion, com, load, model="hard",
                        torque_scale=rho, statics=statics, data=u.data, bodies=bodies)
    with pytest.raises(ValueError, match="data"):
        assess_contacts(cs.positions, cs.normals, cs.mu, cs.torsion, com, load, model="point",
                        torque_scale=rho, statics=statics, data=None, bodies=bodies)
