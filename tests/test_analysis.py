"""The seed's worked examples: pyramid (2.5-2.6) and cylinder (3.1), and the report CLI."""

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from grasp_env.analysis import (
    CylinderParams,
    analyse_pyramid,
    linearity,
    pyramid_grasp,
    seed_force_vectors,
    solve_cylinder,
    sweep,
)
from grasp_env.analysis.pyramid import two_face_min_normal_force
from grasp_env.mechanics import min_grip_forces, wrench_residual


@pytest.fixture(scope="module")
def pyr():
    return analyse_pyramid()


def test_pyramid_seed_numbers(pyr):
    assert pyr.normal_force_required == pytest.approx(3.92)
    assert pyr.normal_force_per_face == pytest.approx(1.96)
    assert pyr.f1 == pytest.approx(1.96 / math.cos(math.radians(20)))
    assert pyr.f1 == pytest.approx(2.0858, abs=1e-4)  # the seed rounds to 2.087
    assert pyr.friction_angle_deg == pytest.approx(math.degrees(math.atan(0.25)))


def test_seed_forces_do_not_balance(pyr):
    f = seed_force_vectors()
    assert f[0] == pytest.approx([1.96114, 0, 0.71380], abs=1e-5)
    # horizontal: 2.087 cos20 - (0.3922 cos25 + 0.5295 cos30 + 0.5687), vertical: lifts - W
    fx = 2.087 * math.cos(math.radians(20)) - (
        0.3922 * math.cos(math.radians(25)) + 0.5295 * math.cos(math.radians(30)) + 0.5687)
    fz = (2.087 * math.sin(math.radians(20)) + 0.3922 * math.sin(math.radians(25))
          + 0.5295 * math.sin(math.radians(30)) - 0.98)
    assert pyr.seed_residual[0] == pytest.approx(fx)
    assert pyr.seed_residual[2] == pytest.approx(fz)
    assert abs(fx) > 0.5 and abs(fz) > 0.1
    assert np.linalg.norm(pyr.seed_residual[3:]) > 0.01
    assert pyr.seed_net_torque == pytest.approx(0.0272)
    # F1..F3 lean more than atan(mu) from the (horizontal) normal: outside the cones
    assert list(pyr.seed_cone_angles_deg > pyr.friction_angle_deg) == [True, True, True, False]


def test_pyramid_balancing_set(pyr):
    assert pyr.lp_total_normal_force == pytest.approx(3.92, rel=1e-9)
    assert np.abs(pyr.lp_residual).max() < 1e-12
    g = pyramid_grasp()
    assert np.abs(wrench_residual(g.positions, pyr.lp_forces, g.center, g.external_wrench)
                  ).max() < 1e-12
    used = pyr.lp_normal_forces > 1e-9
    assert np.all(pyr.lp_cone_angles_deg[used] <= pyr.friction_angle_deg + 1e-9)
    assert pyr.force_closure and pyr.epsilon > 0


@pytest.mark.parametrize("tilt", [-10.0, 0.0, 12.0, 26.57])
def test_pyramid_tilt_matches_the_vertical_balance_bound(tilt):
    g = pyramid_grasp(tilt)
    r = min_grip_forces(g.positions, g.normals, 0.25, g.center, g.external_wrench)
    expect = 0.98 / (math.sin(math.radians(tilt)) + 0.25 * math.cos(math.radians(tilt)))
    assert r.total_normal_force == pytest.approx(expect, rel=1e-9)
    assert two_face_min_normal_force(0.98, 0.25, tilt) == pytest.approx(expect)


def test_apex_up_beyond_the_friction_angle_cannot_be_held():
    g = pyramid_grasp(-20.0)
    assert not min_grip_forces(g.positions, g.normals, 0.25, g.center, g.external_wrench).feasible
    assert two_face_min_normal_force(0.98, 0.25, -20.0) == math.inf


def test_cylinder_solution_is_in_equilibrium():
    s = solve_cylinder(CylinderParams())
    assert s.physical
    assert np.abs(s.residual).max() < 1e-12
    assert np.abs(s.joint_residuals).max() < 1e-12
    assert sum(s.terms_distal.values()) == pytest.approx(0.0, abs=1e-12)
    # friction at its limit: each contact force is at atan(mu) from its normal
    for pt, f in zip(s.contact_points, s.contact_forces, strict=True):
        n = -pt / np.linalg.norm(pt)
        ang = math.degrees(math.acos(np.dot(f, n) / np.linalg.norm(f)))
        assert ang == pytest.approx(math.degrees(math.atan(0.25)))


def test_cylinder_tension_is_affine_not_proportional_with_springs():
    p = CylinderParams()
    lin = linearity(p)
    assert not lin["T"].proportional
    assert lin["T"].intercept == pytest.approx(p.spring_torque / p.tendon_arm)
    assert lin["T"].max_fit_error < 1e-12
    assert lin["N1"].proportional and lin["N2"].proportional  # equal arms, equal springs
    off = linearity(replace(p, spring_k=0.0))
    assert all(v.proportional for v in off.values())
    uneq = linearity(replace(p, distal_arm_ratio=0.8))
    assert not uneq["N1"].proportional


def test_cylinder_doubling_weight():
    p = CylinderParams()
    t1 = solve_cylinder(p).tension_finger
    t2 = solve_cylinder(replace(p, weight=2 * p.weight)).tension_finger
    s = p.spring_torque / p.tendon_arm
    assert t2 - s == pytest.approx(2 * (t1 - s))
    assert t2 != pytest.approx(2 * t1)


def test_cylinder_sweep_rows_and_lp_lower_bound():
    rows = sweep(weights=(0.98, 4.9), radii=(0.02, 0.04), mus=(0.25, 0.4))
    assert len(rows) == 8
    for r in rows:
        assert r["physical"]
        # the LP minimum can only need less normal force than limit friction everywhere
        assert r["lp_total_N"] <= r["total_N"] + 1e-9


def test_report_cli_prints_the_numbers(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "grasp_env.analysis", "--plot", str(tmp_path)],
        capture_output=True, text=True, check=True, timeout=120,
    ).stdout
    for s in ("3.9200 N", "2.0858 N", "NOT in equilibrium", "net 0.0272 N m",
              "NOT proportional", "mu / sqrt(mu^2 + 2) = 0.333333"):
        assert s in out
    assert (tmp_path / "cylinder_tension.png").stat().st_size > 10_000
    assert (tmp_path / "pyramid_tilt.png").stat().st_size > 5_000


def test_docs_quote_the_report_verbatim():
    from pathlib import Path

    from grasp_env.analysis import full_report

    docs = Path(__file__).resolve().parents[1] / "docs"
    report = full_report().splitlines()
    blocks = [block for page in ("mechanics.md", "seed_examples.md")
              for block in (docs / page).read_text().split("```")[1::2]]  # fenced code blocks
    assert len(blocks) >= 5
    for block in blocks:
        for line in block.strip("\n").splitlines():
            assert line in report, f"docs line not in the report: {line!r}"
