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


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("env_id", ["grasp_env/GraspPyramid-v0", "grasp_env/LiftCylinder-v0"])
def test_profiled_steps_equal_plain_steps_and_restore_the_env(env_id):
    """The profiler times the env's own step: its wrapping and one-substep-at-a-time
    physics change nothing the step returns, every part is seen, and nothing stays patched."""
    import mujoco

    from benchmarks import profile_step as PS
    from grasp_env.envs import features as F

    real_step, real_contacts = mujoco.mj_step, F.hand_object_contacts
    env, ref = P.make_env(env_id), P.make_env(env_id)
    env.reset(seed=3)
    ref.reset(seed=3)
    prof = PS.StepProfile()
    rng = np.random.default_rng(3)
    for _ in range(6):
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        got, want = PS.profiled_step(env, a, prof), ref.step(a)
        assert all(_same(g, w) for g, w in zip(got, want, strict=True))
    assert mujoco.mj_step is real_step and F.hand_object_contacts is real_contacts
    assert "_tensions" not in vars(env) and "command" not in vars(env.scene)
    assert len(prof.total) == 6 and len(prof.ncon) == 6 * env.frame_skip
    for part in ("act", "cmd", "phys", "cont", "summ", "mech", "rew", "info", "obs"):
        assert min(prof.parts[part]) > 0.0, part
    assert (min(prof.parts["table"]) > 0.0) == P.is_lift(env)
    # the parts and the glue add up to the step
    assert np.allclose(np.sum([prof.parts[k] for k in PS.COLUMNS], axis=0), prof.total)


def test_profile_covers_every_registered_id_and_policy():
    from benchmarks import profile_step as PS

    assert PS.ENV_IDS == P.registered_env_ids()
    for env_id in ("grasp_env/GraspPyramid-v0", "grasp_env/LiftPyramid-v0"):
        for policy in PS.POLICIES:
            out = PS.profile(env_id, policy, 1, "v1" if "Grasp" in env_id else "v0")
            assert out["steps"] >= 1 and out["part_phys"] > 0.0 and out["over"] >= 1.0


def test_scripted_agent_matches_the_task():
    from agents.scripted import MechanicsGripAgent
    from agents.scripted_lift import ScriptedLiftAgent

    assert type(P.scripted_agent(P.make_env("grasp_env/GraspCylinder-v0"))) is MechanicsGripAgent
    assert type(P.scripted_agent(P.make_env("grasp_env/LiftCylinder-v0"))) is ScriptedLiftAgent
    assert P.episode_limit("grasp_env/LiftCylinder-v0") == 125
    assert P.episode_limit("grasp_env/GraspCylinder-v0") == 40


def _script(*args: str) -> str:
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root), "MUJOCO_GL": "egl"}
    out = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True,
                         timeout=600, cwd=root)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_bench_env_runs_hold_and_lift_ids_to_their_step_limits():
    out = _script("benchmarks/bench_env.py", "--episodes", "1", "--repeats", "1", "--envs",
                  "grasp_env/LiftPyramid-v0", "grasp_env/GraspPyramid-v0", "--wrappers", "none")
    rows = [line.split() for line in out.splitlines() if line.startswith(("Lift", "Grasp"))]
    assert [(r[0], r[1]) for r in rows] == [("LiftPyramid-v0", "scripted"),
                                            ("LiftPyramid-v0", "random"),
                                            ("GraspPyramid-v0", "scripted"),
                                            ("GraspPyramid-v0", "random")]
    assert int(rows[0][3]) == 125  # the scripted lift runs its whole episode
    assert all(float(r[6]) >= 1.0 for r in rows)  # env.step costs at least its physics


def test_profile_step_script_prints_every_part():
    out = _script("benchmarks/profile_step.py", "--episodes", "1", "--envs",
                  "grasp_env/LiftCylinder-v0", "--policies", "random")
    header = next(line for line in out.splitlines() if line.startswith("| env | policy | act"))
    assert "| table |" in header and "| glue |" in header
    assert any(line.startswith("| LiftCylinder-v0 | random |") for line in out.splitlines())
