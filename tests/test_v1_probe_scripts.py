"""The v1 probe scripts (trivial_policies, com_offset_probe) run end to end (tiny budgets)
and probe what they say."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from benchmarks import com_offset_probe, trivial_policies

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}


def _run(*args: str) -> str:
    out = subprocess.run([sys.executable, *args], env=ENV, capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_the_com_offset_moves_the_com_and_nothing_else():
    kwargs = dict(trivial_policies.V1_CANDIDATE_KWARGS["cylinder"])
    plain = trivial_policies.ENVS["cylinder"](**kwargs)
    moved = trivial_policies.ENVS["cylinder"](**kwargs)
    offset = np.array([0.012, 0.0, 0.0])
    com_offset_probe.offset_com(moved, offset)
    for seed in (3, 4):  # the hook holds over resets, on every new object
        plain.reset(seed=seed)
        moved.reset(seed=seed)
        b = moved.ids.object_body
        np.testing.assert_allclose(moved.data.xpos[b], plain.data.xpos[b], atol=1e-12)
        com = moved.data.xmat[b].reshape(3, 3).T @ (moved.data.xipos[b] - moved.data.xpos[b])
        np.testing.assert_allclose(com, offset, atol=1e-12)
        assert moved.model.body_mass[b] == plain.model.body_mass[b]
        for _ in range(3):  # and the scene still steps (a stale BVH box or frame would not)
            moved.step(np.zeros(16, np.float32))


def test_trivial_policies_prints_every_row_apex_up_too():
    out = _run("-m", "benchmarks.trivial_policies", "--env", "pyramid", "--apex-up", "--kwargs",
               '{"materials": ["rubber"]}', "--episodes", "1", "--scripted-episodes", "1",
               "--search", "1", "--search-episodes", "1", "--refine", "0")
    assert "## pyramid (apex up):" in out and "'materials': ['rubber']" in out
    for name in ("constant -1.0", "constant +1.0 (max squeeze)", "random",
                 "best per-tendon constant", "scripted"):
        assert name in out, out


def test_com_offset_probe_prints_its_cross_table():
    out = _run("-m", "benchmarks.com_offset_probe", "--episodes", "1", "--search-episodes", "1",
               "--search", "1", "--directions", "x+", "y-")
    assert "found \\ eval" in out and out.count("search ") == 2, out
