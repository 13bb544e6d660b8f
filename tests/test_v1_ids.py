"""The -v1 ids: the hold tasks again, same entry point and step limit, on ``V1_PHYSICS``; the
lift tasks have no -v1 (their fidelity on that physics fails: docs/v1_physics.md)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import grasp_env
from benchmarks import metric_validity
from benchmarks.contact_sanity import ContactSanity

V0_IDS = sorted(i for i in gym.registry if i.startswith("grasp_env/") and i.endswith("-v0"))


def test_the_hold_tasks_have_both_versions_and_the_lift_tasks_only_v0():
    v1 = sorted(i for i in gym.registry if i.startswith("grasp_env/") and i.endswith("-v1"))
    assert len(V0_IDS) == 4 and v1 == [i.replace("-v0", "-v1") for i in grasp_env.V1_TASKS]
    assert v1 == ["grasp_env/GraspCylinder-v1", "grasp_env/GraspPyramid-v1"]


@pytest.mark.parametrize("v0_id", grasp_env.V1_TASKS)
def test_v1_is_v0_on_the_v1_physics(v0_id):
    v0, v1 = gym.spec(v0_id), gym.spec(v0_id.replace("-v0", "-v1"))
    assert v1.entry_point == v0.entry_point and v1.max_episode_steps == v0.max_episode_steps
    assert v0.kwargs == {} and v1.kwargs == grasp_env.V1_PHYSICS
    a, b = gym.make(v0_id).unwrapped, gym.make(v1.id).unwrapped
    assert (b.model.opt.timestep, b.frame_skip) == (0.005, 8) != (a.model.opt.timestep,
                                                                   a.frame_skip)
    assert b.dt == pytest.approx(a.dt) and b.dt == pytest.approx(0.04)
    for name in ("iterations", "tolerance", "impratio", "cone", "solver", "integrator"):
        assert getattr(b.model.opt, name) == getattr(a.model.opt, name), name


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
