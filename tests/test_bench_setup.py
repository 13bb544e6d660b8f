"""The speed benchmarks' env and physics choice (``benchmarks/bench_setup.py``) and the step
profile's mirror of ``GraspEnv.step`` (``benchmarks/profile_step.py`` raises on a mismatch)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from benchmarks import bench_setup


def test_every_registered_grasp_env_id_is_benchmarked():
    ids = bench_setup.registered_env_ids()
    assert {"grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"} <= set(ids)
    assert ids == tuple(sorted(i for i in gym.registry if i.startswith("grasp_env/")))


@pytest.mark.parametrize("physics", ["v1", "v1-soft"])
def test_v1_physics_is_5_ms_x_8_at_the_same_env_dt(physics):
    v0 = bench_setup.make_env("grasp_env/GraspPyramid-v0", "v0")
    env = bench_setup.make_env("grasp_env/GraspPyramid-v0", physics)
    assert env.model.opt.timestep == 0.005 and env.frame_skip == 8
    assert math.isclose(env.dt, v0.dt, rel_tol=1e-12)
    assert env.config.object_condim == (4 if physics == "v1-soft" else v0.config.object_condim)
    env.reset(seed=0)
    t0 = env.data.time
    env.step(np.zeros(16, np.float32))
    assert math.isclose(env.data.time - t0, 8 * 0.005, rel_tol=1e-9)
    wrapped = bench_setup.make_env("grasp_env/GraspPyramid-v0", physics, wrapped=True)
    assert wrapped.unwrapped.frame_skip == 8 and wrapped is not wrapped.unwrapped


def test_unknown_physics_is_named():
    with pytest.raises(ValueError, match="'v2'"):
        bench_setup.make_env("grasp_env/GraspPyramid-v0", "v2")


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("env_id", ["grasp_env/GraspPyramid-v0", "grasp_env/LiftCylinder-v0"])
def test_profiled_steps_equal_plain_steps_and_restore_the_env(env_id):
    """The profiler times the env's own step: its wrapping and one-substep-at-a-time
    physics change nothing the step returns, every part is seen, and nothing stays patched."""
    import mujoco

    from benchmarks import profile_step
    from grasp_env.envs import features

    real_step, real_contacts = mujoco.mj_step, features.hand_object_contacts
    env, ref = bench_setup.make_env(env_id), bench_setup.make_env(env_id)
    env.reset(seed=3)
    ref.reset(seed=3)
    prof = profile_step.StepProfile()
    rng = np.random.default_rng(3)
    for _ in range(6):
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        got, want = profile_step.profiled_step(env, a, prof), ref.step(a)
        assert all(_same(g, w) for g, w in zip(got, want, strict=True))
    assert mujoco.mj_step is real_step and features.hand_object_contacts is real_contacts
    assert "_tensions" not in vars(env) and "command" not in vars(env.scene)
    assert len(prof.total) == 6 and len(prof.ncon) == 6 * env.frame_skip
    for part in ("act", "cmd", "phys", "cont", "summ", "mech", "rew", "info", "obs"):
        assert min(prof.parts[part]) > 0.0, part
    assert (min(prof.parts["table"]) > 0.0) == bench_setup.is_lift(env)
    # the parts and the glue add up to the step
    assert np.allclose(np.sum([prof.parts[k] for k in profile_step.COLUMNS], axis=0), prof.total)


def test_profile_covers_every_registered_id_and_policy():
    from benchmarks import profile_step

    assert profile_step.ENV_IDS == bench_setup.registered_env_ids()
    for env_id in ("grasp_env/GraspPyramid-v0", "grasp_env/LiftPyramid-v0"):
        for policy in profile_step.POLICIES:
            out = profile_step.profile(env_id, policy, 1, "v1" if "Grasp" in env_id else "v0")
            assert out["steps"] >= 1 and out["part_phys"] > 0.0 and out["over"] >= 1.0


def test_scripted_agent_matches_the_task():
    from agents.scripted import MechanicsGripAgent
    from agents.scripted_lift import ScriptedLiftAgent

    hold = bench_setup.make_env("grasp_env/GraspCylinder-v0")
    lift = bench_setup.make_env("grasp_env/LiftCylinder-v0")
    assert type(bench_setup.scripted_agent(hold)) is MechanicsGripAgent
    assert type(bench_setup.scripted_agent(lift)) is ScriptedLiftAgent
    assert bench_setup.episode_limit("grasp_env/LiftCylinder-v0") == 125
    assert bench_setup.episode_limit("grasp_env/GraspCylinder-v0") == 40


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
    out = _script("-m", "benchmarks.bench_env", "--episodes", "1", "--repeats", "1", "--envs",
                  "grasp_env/LiftPyramid-v0", "grasp_env/GraspPyramid-v0", "--wrappers", "none")
    rows = [line.split() for line in out.splitlines() if line.startswith(("Lift", "Grasp"))]
    assert [(r[0], r[1]) for r in rows] == [("LiftPyramid-v0", "scripted"),
                                            ("LiftPyramid-v0", "random"),
                                            ("GraspPyramid-v0", "scripted"),
                                            ("GraspPyramid-v0", "random")]
    assert int(rows[0][3]) == 125  # the scripted lift runs its whole episode
    # env.step / physics is a ratio of two separately timed loops: a positive finite number
    # (its size is the benchmark's result, noisy on a shared machine, never a test bound)
    assert all(0.0 < float(r[6]) < float("inf") for r in rows)


def test_profile_step_script_prints_every_part():
    out = _script("-m", "benchmarks.profile_step", "--episodes", "1", "--envs",
                  "grasp_env/LiftCylinder-v0", "--policies", "random")
    header = next(line for line in out.splitlines() if line.startswith("| env | policy | act"))
    assert "| table |" in header and "| glue |" in header
    assert any(line.startswith("| LiftCylinder-v0 | random |") for line in out.splitlines())


def test_bench_env_summary_takes_medians_per_commit_and_reproduces_the_readme():
    from pathlib import Path

    from benchmarks import bench_env_summary

    log = """== aaa round 1
env policy wrappers steps env.step ms physics ms ratio(mean) ratio(med) reset ms
GraspPyramid-v0 random none 55 1.000 0.800 1.250 1.200 0.99
GraspPyramid-v0 random make 55 9.000 0.800 9.000 9.000 0.99
== bbb round 1
GraspPyramid-v0 random none 55 0.900 0.800 1.120 1.100 0.99
== aaa round 2
GraspPyramid-v0 random none 55 3.000 0.800 1.450 1.400 0.99
== bbb round 2
GraspPyramid-v0 random none 55 0.950 0.850 1.130 1.120 0.99
""".splitlines()
    commits, rows = bench_env_summary.parse(log)
    assert commits == ["aaa", "bbb"]
    assert bench_env_summary.table(commits, rows).splitlines()[2] == (
        "| GraspPyramid-v0 | random | 2.000 / 0.925 | 0.800 / 0.825 | 1.350 | 1.125 | 1.300 "
        "| 1.110 |")  # medians of the unwrapped rows only
    with pytest.raises(ValueError, match="two commits"):
        bench_env_summary.table(["aaa"], rows)
    root = Path(__file__).resolve().parents[1]
    with open(root / "benchmarks/results/bench_env_vs_commit_2026-12-24.log") as f:
        logged_rows = bench_env_summary.table(*bench_env_summary.parse(f)).splitlines()[2:]
    performance_doc = (root / "docs" / "performance.md").read_text()
    assert len(logged_rows) == 8 and all(row in performance_doc for row in logged_rows)


def test_matvec_bits_loops_are_the_products_and_the_script_runs():
    from benchmarks import matvec_bits

    rng = np.random.default_rng(0)
    for _ in range(20):
        r, x = rng.normal(size=(3, 3)), rng.normal(size=3)
        mv, vm = matvec_bits.looped_products(r, x)
        np.testing.assert_allclose(mv, r @ x, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(vm, x @ r, rtol=1e-14, atol=1e-14)
    out = _script("-m", "benchmarks.matvec_bits", "--trials", "50")
    assert out.startswith("50 random draws: R @ x differs from the loop in ")


def test_profile_step_warm_covers_the_lift_ids():
    out = _script("-m", "benchmarks.profile_step", "--warm", "--envs", "grasp_env/LiftCylinder-v0")
    rows = [line for line in out.splitlines() if line.startswith("| LiftCylinder-v0 |")]
    assert [r.split("|")[2].strip() for r in rows] == ["cached", "recomputed"]
