"""The env's mechanics step (``envs.grasp_mechanics``) equals the reference mechanics on the
real hand scene, and its cache returns the same values until the contacts move."""

from __future__ import annotations

import math

import numpy as np
import pytest

import grasp_env  # noqa: F401
from grasp_env.envs.grasp_mechanics import CONE_EDGES, GraspMechanics
from grasp_env.mechanics import ferrari_canny, min_grip_forces
from grasp_env.mechanics.statics import contacts_joint_torques, tendon_tensions_for_torques


def _evaluate(v, cs):
    m, d, ids = v.model, v.data, v.ids
    mech = GraspMechanics(m, ids.tendons, ids.hand_dof, ids.hand_qpos)
    com = d.xipos[ids.object_body]
    rot = d.xmat[ids.object_body].reshape(3, 3)
    weight = v.object.mass * m.opt.gravity
    args = (d, cs, com, (cs.positions - com) @ rot, cs.normals @ rot, weight,
            v.object.shape.half_extent)
    return mech, args, mech.evaluate(*args)


@pytest.mark.parametrize(("condim", "model"), [(3, "point"), (4, "soft")])
def test_epsilon_equals_mechanics_ferrari_canny(condim, model, closed_hand):
    v, cs = closed_hand(object_condim=condim, torsion=0.004)
    assert cs.contact_model == model
    _, _, got = _evaluate(v, cs)
    com = v.data.xipos[v.ids.object_body]
    ref = ferrari_canny(cs.positions, cs.normals, cs.mu, com, num_edges=CONE_EDGES,
                        torque_scale=v.object.shape.half_extent, model=model,
                        torsion=cs.torsion if model == "soft" else 0.0)
    assert ref > 0 and got.epsilon == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert got.force_closure


@pytest.mark.parametrize("seed", [0, 1])
def test_min_grip_and_tension_needed_equal_mechanics(seed, closed_hand):
    v, cs = closed_hand(seed)
    m, d, ids = v.model, v.data, v.ids
    _, _, got = _evaluate(v, cs)
    com = d.xipos[ids.object_body]
    grip = min_grip_forces(cs.positions, cs.normals, cs.mu, com,
                           np.r_[v.object.mass * m.opt.gravity, 0, 0, 0])
    assert grip.feasible and got.grip_feasible
    assert got.min_grip_force == pytest.approx(float(grip.normal_forces.sum()), rel=1e-6)
    bodies = m.geom_bodyid[cs.hand_geoms]
    tau = -contacts_joint_torques(m, d, bodies, cs.positions, -grip.forces)
    ref = tendon_tensions_for_torques(m, d, tau[ids.hand_dof], tendon_ids=ids.tendons,
                                      dof_ids=ids.hand_dof)
    assert got.tension_needed == pytest.approx(float(ref.tensions.sum()), rel=1e-5, abs=1e-7)


def test_cache_reuses_until_a_contact_moves_and_reset_forgets(closed_hand):
    v, cs = closed_hand()
    mech, args, first = _evaluate(v, cs)
    assert mech.evaluate(*args) is first  # same contacts: the cached metrics
    p_local = args[3] + 2e-3  # every contact moved 2 mm in the object frame: recompute
    again = mech.evaluate(*args[:3], p_local, *args[4:])
    assert again is not first and again.epsilon == pytest.approx(first.epsilon)
    empty = mech.reset()
    assert empty.epsilon == 0.0 and math.isinf(empty.min_grip_force)
