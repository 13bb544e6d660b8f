"""Text report (and optional PNG plots) of the seed's worked examples, recomputed.

Every number printed here is computed by grasp_env.mechanics / grasp_env.analysis at run time;
the docs quote this output.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from grasp_env.analysis.cylinder import (
    CylinderParams,
    linearity,
    min_normal_force,
    solve_cylinder,
    sweep,
)
from grasp_env.analysis.pyramid import (
    MU,
    SEED_FORCES,
    SEED_TORQUE_CCW,
    SEED_TORQUE_CW,
    THETA_DEG,
    WEIGHT,
    analyse_pyramid,
    pyramid_grasp,
)
from grasp_env.mechanics import (
    ferrari_canny,
    ferrari_canny_planar,
    is_force_closure,
    min_grip_forces,
)


def _v(x: np.ndarray, fmt: str = "{:+.4f}") -> str:
    return "[" + ", ".join(fmt.format(float(a)) for a in np.ravel(x)) + "]"


#: Residuals below this are floating-point round-off; their digits depend on the host CPU's
#: code paths (the same release prints -3.5e-18 on one machine and -1.4e-17 on another), so
#: the report states the bound instead of the digits.
ROUND_OFF = 1e-12


def _bound(x: float) -> str:
    """A non-negative error printed, or "< 1e-12" when it is round-off."""
    return f"< {ROUND_OFF:.0e}" if abs(x) < ROUND_OFF else f"{x:.0e}"


def _residual(x: np.ndarray | float) -> str:
    """A residual vector (or sum) printed, or "0 (every |entry| < 1e-12, round-off)" when
    every entry is below :data:`ROUND_OFF`."""
    a = np.ravel(np.asarray(x, dtype=float))
    if np.all(np.abs(a) < ROUND_OFF):
        return f"0 (every |entry| < {ROUND_OFF:.0e}, round-off)"
    return _v(a, "{:+.1e}")


def pyramid_section() -> str:
    r = analyse_pyramid()
    g = pyramid_grasp()
    lines = [
        "== Pyramid example (seed sections 2.5-2.6) ==",
        f"data: mu = {MU}, W = {WEIGHT} N, theta = {THETA_DEG} deg, seed F = {SEED_FORCES} N",
        f"required total normal force N >= W / mu = {r.normal_force_required:.4f} N; "
        f"per face {r.normal_force_per_face:.4f} N",
        f"F1 = 1.96 / cos 20 deg = {r.f1:.4f} N (seed: {r.f1_seed} N)",
        f"friction-cone half-angle atan(mu) = {r.friction_angle_deg:.3f} deg",
        "",
        "reconstruction (vertical gripped faces, the only tilt for which the seed's 1.96 N per "
        "face holds):",
    ]
    for i in range(4):
        lines.append(f"  contact {i + 1}: p = {_v(g.positions[i])} m, n = {_v(g.normals[i])}")
    lines += [
        "",
        "seed force set (F_i at theta_i above the horizontal):",
    ]
    for i in range(4):
        inside = r.seed_cone_angles_deg[i] <= r.friction_angle_deg + 1e-9
        lines.append(f"  F{i + 1} = {_v(r.seed_forces[i])} N, angle to normal "
                     f"{r.seed_cone_angles_deg[i]:.1f} deg "
                     f"({'inside' if inside else 'OUTSIDE'} the friction cone)")
    res = r.seed_residual
    lines += [
        f"  residual [sum F + F_ext | sum (p - c) x F] = {_v(res)} (N | N m)",
        f"  -> |force residual| = {np.linalg.norm(res[:3]):.4f} N, "
        f"|moment residual| = {np.linalg.norm(res[3:]):.4f} N m: NOT in equilibrium",
        f"  seed's own torques: clockwise {SEED_TORQUE_CW} N m vs counter-clockwise "
        f"{SEED_TORQUE_CCW} N m -> net {r.seed_net_torque:.4f} N m: NOT balanced",
        "  any tilt of the RHS face: F2..F4 span 0..30 deg = "
        f"{max(THETA_DEG[1:]) - min(THETA_DEG[1:]):.0f} deg > 2 atan(mu) = "
        f"{2 * r.friction_angle_deg:.2f} deg, so one of them is always outside its cone",
        "",
        "balancing set from min_grip_forces (m = 8 edges):",
    ]
    for i in range(4):
        ang = r.lp_cone_angles_deg[i]
        ang_s = "  -  " if math.isnan(ang) else f"{ang:.2f} deg"
        lines.append(f"  F{i + 1} = {_v(r.lp_forces[i])} N, normal "
                     f"{r.lp_normal_forces[i]:.4f} N, angle to normal {ang_s}")
    lines += [
        f"  total normal force {r.lp_total_normal_force:.4f} N (= W / mu)",
        f"  residual = {_residual(r.lp_residual)}",
        f"  force closure: {r.force_closure}; Ferrari-Canny epsilon (m = 8): {r.epsilon:.4f}",
        "",
        "face tilt (inward normals tilted up; < 0 apex up) vs minimum total normal force:",
        "  tilt deg | W/(sin t + mu cos t) | LP (m = 8)",
    ]
    for tilt, bound, lp in r.tilt_table:
        lines.append(f"  {tilt:+8.2f} | {bound:20.4f} | {lp:10.4f}")
    return "\n".join(lines)


def _seed_equation_checks(p: CylinderParams) -> list[str]:
    """Evaluate the seed's cylinder equations as printed, with the solved magnitudes."""
    s = solve_cylinder(p)
    n = s.normal_forces
    # the seed's phi_i: angle between the normal's line of action and the horizontal
    phis = np.radians([abs(p.psi_distal_deg), abs(p.psi_medial_deg)] * 2)
    mu = p.mu
    horiz = float(np.sum(n * (np.cos(phis) + mu * np.sin(phis))))
    vert = float(np.sum(n * (np.sin(phis) + mu * np.cos(phis))) + p.weight)
    phi = math.radians(30.0)
    dot = math.cos(phi) * mu * math.sin(phi) + math.sin(phi) * mu * math.cos(phi)
    n1_a1 = abs(next(v for k, v in s.terms_distal.items() if k.startswith("normal")))
    joint1 = (s.tension_finger * p.tendon_arm + n1_a1 + mu * n[0] * p.link_radius
              + p.spring_torque)
    return [
        "seed's equations as printed, evaluated with these magnitudes (all N_i > 0):",
        f"  horizontal sum N_i (cos phi_i + mu sin phi_i) = {horiz:.4f} N (seed: = 0)",
        f"  vertical sum N_i (sin phi_i + mu cos phi_i) + W = {vert:.4f} N (seed: = 0)",
        "  -> with unsigned angles every term is >= 0: no positive solution exists; directions",
        "     need signs (left/right, up/down).",
        f"  the seed's friction direction (mu sin phi, mu cos phi) is not perpendicular to the "
        f"normal (cos phi, sin phi): dot = 2 mu sin phi cos phi = {dot:.4f} at phi = 30 deg, "
        f"mu = {mu}",
        "  vertical equation's N4 term reads N4 (cos phi4 + mu cos phi4): should be "
        "N4 (sin phi4 + mu cos phi4)",
        "  N5, N6 appear although only links 1-4 are defined",
        f"  moment about joint 1 as printed: T d + N1 a1 + mu N1 r + ... + k x l/2 = "
        f"{joint1:.4f} N m + N2 terms > 0 (seed: = 0): the tendon must oppose the contact "
        "moments",
        "  moment about joint 4 has no tendon term T_t, so only the spring could balance the "
        "contact: the thumb tendon defined beside it never enters",
        "  the symbol list gives mu = 1, the text 0.2-0.4 (and 0.25 in section 2.5)",
    ]


def cylinder_section() -> str:
    p = CylinderParams()
    s = solve_cylinder(p)
    lines = [
        "== Cylinder example (seed section 3.1), consistent-sign reconstruction ==",
        f"defaults: R = {p.radius} m, W = {p.weight} N, mu = {p.mu}, link radius r = "
        f"{p.link_radius} m, contacts at psi_medial = {p.psi_medial_deg} deg, psi_distal = "
        f"{p.psi_distal_deg} deg, tendon arm d = {p.tendon_arm} m (distal x "
        f"{p.distal_arm_ratio}), spring k x l / 2 = {p.spring_torque:.4f} N m per joint",
    ]
    for name, j in s.joints.items():
        lines.append(f"  joint '{name}' at (x, z) = {_v(j)} m")
    lines += [
        f"solution: N1 = N3 (distal) = {s.normal_forces[0]:.4f} N, N2 = N4 (medial) = "
        f"{s.normal_forces[1]:.4f} N, T_f = T_t = {s.tension_finger:.4f} N "
        f"(physical: {s.physical})",
        f"  object wrench residual = {_residual(s.residual)}; joint moment residuals = "
        f"{_residual(s.joint_residuals)} N m",
        "  signed terms of the distal-joint balance (N m):",
    ]
    for k, v in s.terms_distal.items():
        lines.append(f"    {k:38s} {v:+.5f}")
    lines.append(f"    {'sum':38s} {_residual(sum(s.terms_distal.values()))}")
    lines.append(f"  LP minimum total normal force at the same contacts: "
                 f"{min_normal_force(p):.4f} N (limit friction everywhere needs "
                 f"{2 * (s.normal_forces[0] + s.normal_forces[1]):.4f} N)")
    lines += ["", *_seed_equation_checks(p), ""]
    lines += ["tension vs weight, radius, mu (finger = thumb by symmetry):",
              "      W N |    R m |   mu |    N1 N |    N2 N |     T N |   T/W | LP sum N"]
    for row in sweep():
        lines.append(
            f"  {row['W']:7.2f} | {row['R']:6.3f} | {row['mu']:4.2f} | {row['N1']:7.4f} | "
            f"{row['N2']:7.4f} | {row['T']:7.4f} | {row['T_over_W']:5.3f} | "
            f"{row['lp_total_N']:8.4f}" + ("" if row["physical"] else "  (unphysical)"))
    lines += ["", "linearity in W (affine fit over W = 0.49..9.8 N; proportional iff "
              "intercept = 0):"]
    for label, q in (("with springs", p), ("springs off (k = 0)", replace(p, spring_k=0.0)),
                     ("unequal arms (distal 0.8 d)", replace(p, distal_arm_ratio=0.8))):
        lin = linearity(q)
        # "+ 0.0" turns a round-off -0.0000 into +0.0000; the fit error is round-off here
        parts = [f"{k}: {v.slope:.4f} W {round(v.intercept, 4) + 0.0:+.4f} (fit err "
                 f"{_bound(v.max_fit_error)}, "
                 f"{'proportional' if v.proportional else 'NOT proportional'})"
                 for k, v in lin.items()]
        lines.append(f"  {label}:")
        lines += [f"    {x}" for x in parts]
    lines += [
        "  -> the seed's 'tension scales proportionally with weight' holds only without spring",
        "     preload: T = slope W + (k x l / 2) / d. Link forces are proportional only when the",
        "     spring torques are in the ratio of the tendon arms (here: equal arms and springs).",
    ]
    return "\n".join(lines)


def closed_forms_section() -> str:
    o = np.zeros(3)
    lines = ["== Closed forms (computed) =="]
    for mu in (0.25, 0.5, 1.0):
        p = np.array([[1.0, 0.0], [-1.0, 0.0]])
        lines.append(f"planar antipodal disk, mu = {mu}: eps = "
                     f"{ferrari_canny_planar(p, -p, mu, [0, 0]):.6f}, mu / sqrt(mu^2 + 2) = "
                     f"{mu / math.sqrt(mu * mu + 2):.6f}")
    p2 = np.array([[0.03, 0, 0], [-0.03, 0, 0]])
    lines.append(f"two 3-D point contacts (mu = 1): force closure "
                 f"{is_force_closure(p2, -p2, 1.0, o)}, eps {ferrari_canny(p2, -p2, 1.0, o)}; "
                 f"soft, torsion 0.005 m: force closure "
                 f"{is_force_closure(p2, -p2, 0.5, o, model='soft', torsion=0.005)}, eps "
                 f"{ferrari_canny(p2, -p2, 0.5, o, model='soft', torsion=0.005):.4f} (mu = 0.5)")
    a = 2 * np.pi * np.arange(3) / 3
    p3 = 0.04 * np.c_[np.cos(a), np.sin(a), np.zeros(3)]
    for mu in (0.25, 0.5):
        lines.append(f"three contacts at 120 deg on the equator, mu = {mu}: force closure "
                     f"{is_force_closure(p3, -p3, mu, o)}, eps (m = 8) "
                     f"{ferrari_canny(p3, -p3, mu, o):.4f} <= mu")
    p6 = 0.05 * np.vstack([np.eye(3), -np.eye(3)])
    lines.append(f"six frictionless contacts at cube face centres: force closure "
                 f"{is_force_closure(p6, -p6, 0.0, o, model='frictionless')}")
    for m in (4, 8):
        r = min_grip_forces(p2, -p2, 0.25, o, [0, 0, -0.98, 0, 0, 0], num_edges=m)
        phi = math.pi / m  # load direction half-way between two edges
        ext = [0, -0.98 * math.sin(math.pi / 2 - phi), -0.98 * math.cos(math.pi / 2 - phi),
               0, 0, 0]
        r2 = min_grip_forces(p2, -p2, 0.25, o, ext, num_edges=m)
        lines.append(f"vertical hold, W = 0.98 N, mu = 0.25, m = {m}: edge on the load "
                     f"{r.total_normal_force:.4f} N (W/mu = 3.9200); load between edges "
                     f"{r2.total_normal_force:.4f} N (W/(mu cos(pi/m)) = "
                     f"{0.98 / (0.25 * math.cos(math.pi / m)):.4f})")
    return "\n".join(lines)


def full_report() -> str:
    return "\n\n".join([closed_forms_section(), pyramid_section(), cylinder_section()]) + "\n"


def write_plots(outdir: str | Path) -> list[Path]:
    """PNG plots: cylinder tension vs weight (and T/W), pyramid normal force vs face tilt."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)

    def save(fig: Any, name: str) -> Path:
        """Lay out, write (110 dpi) and close one figure: its path under ``out``."""
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return path

    paths = []
    ws = np.linspace(0.1, 10.0, 40)
    base = CylinderParams()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for radius, style in ((0.02, "-"), (0.03, "--"), (0.04, ":")):
        for mu, color in ((0.2, "C0"), (0.25, "C1"), (0.4, "C2")):
            q = replace(base, radius=radius, mu=mu)
            t = [solve_cylinder(replace(q, weight=w)).tension_finger for w in ws]
            axes[0].plot(ws, t, style, color=color, label=f"R={radius}, mu={mu}")
            axes[1].plot(ws, np.array(t) / ws, style, color=color)
    t0 = [solve_cylinder(replace(base, weight=w, spring_k=0.0)).tension_finger for w in ws]
    axes[1].plot(ws, np.array(t0) / ws, "k-", lw=2, label="R=0.03, mu=0.25, k=0")
    n = np.array([solve_cylinder(replace(base, weight=w)).normal_forces[:2] for w in ws])
    axes[2].plot(ws, n[:, 0], label="N1 = N3 (distal)")
    axes[2].plot(ws, n[:, 1], label="N2 = N4 (medial)")
    axes[0].set(xlabel="object weight W (N)", ylabel="tendon tension T (N)",
                title="T vs W (affine: spring preload)")
    axes[1].set(xlabel="object weight W (N)", ylabel="T / W",
                title="T / W: constant only without springs")
    axes[2].set(xlabel="object weight W (N)", ylabel="normal force (N)",
                title="link forces (R=0.03, mu=0.25)")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    paths.append(save(fig, "cylinder_tension.png"))

    tilts = np.linspace(-13.5, 35.0, 60)
    lp = []
    for t in tilts:
        g = pyramid_grasp(float(t))
        lp.append(min_grip_forces(g.positions, g.normals, MU, g.center, g.external_wrench)
                  .total_normal_force)
    bound = WEIGHT / (np.sin(np.radians(tilts)) + MU * np.cos(np.radians(tilts)))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(tilts, lp, "o", ms=3, label="min_grip_forces (m = 8)")
    ax.plot(tilts, bound, "-", label="W / (sin t + mu cos t)")
    ax.axvline(-math.degrees(math.atan(MU)), color="k", ls=":", label="-atan(mu)")
    ax.set(xlabel="face tilt t (deg; < 0 apex up)", ylabel="total normal force (N)",
           yscale="log", title="pyramid: grip force vs face tilt (mu = 0.25, W = 0.98 N)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(save(fig, "pyramid_tilt.png"))
    return paths
