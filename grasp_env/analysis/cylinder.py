"""The seed's cylinder example (section 3.1): contact forces and tendon tension vs load.

The seed writes horizontal/vertical force balance with friction at its limit (F = mu N) and
moments about finger joints with a tendon term T d, a friction-lever term mu N r and a spring
term k x l / 2, but gives no dimensions and mixes signs. This module solves a consistent
version of the same model (docs/seed_examples.md, "Cylinder example"):

* Planar, x horizontal, z up; a cylinder of radius R (axis along y) centred at the origin,
  weight W along -z. A finger on the right and the thumb on the left, mirror images, each a
  two-link digit: medial link touching at polar angle psi_m, distal link at psi_d (seed
  numbering: link 1 finger distal, 2 finger medial, 3 thumb distal, 4 thumb medial).
* Links are cylinders of radius r tangent to the object: a link's axis is the tangent line of
  the circle of radius R + r, so the joint between medial and distal link is where their axes
  meet, and the proximal (medial) joint sits ``medial_lever`` behind the medial contact along
  the medial axis (so the medial link is (R + r) tan((psi_d - psi_m) / 2) + medial_lever long).
* Contact force on the object: f_i = N_i n_i + mu N_i t_i (friction at its limit, directed to
  hold the weight, as the seed assumes), n_i the inward normal, t_i the tangent with t_z > 0.
* One tendon per digit with moment arm d at the medial joint and ``distal_arm_ratio`` d at
  the distal one (the seed's tau = T d with tau_1 = alpha tau, tau_2 = beta tau); each joint
  carries a spring torque k x l / 2 (the seed's term) resisting flexion.
* Unknowns (per digit, by symmetry): N_distal, N_medial, T. Equations: vertical object
  balance, moments about the distal joint (distal link) and about the medial joint (both
  links). Horizontal balance and the object's moment hold by symmetry; they are checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from grasp_env.mechanics import min_grip_forces, wrench_residual


@dataclass(frozen=True)
class CylinderParams:
    """Geometry, friction, springs (SI). Defaults: a 3 cm cylinder, mu = 0.25, 100 g."""

    radius: float = 0.03  # R, m
    weight: float = 0.98  # W, N
    mu: float = 0.25
    link_radius: float = 0.008  # r, m
    medial_lever: float = 0.010  # medial joint to the medial contact, along the link, m
    psi_medial_deg: float = -60.0  # polar angle of the medial contact (right side)
    psi_distal_deg: float = 60.0  # polar angle of the distal contact
    tendon_arm: float = 0.010  # d, m: the tendon's moment arm at the medial joint
    distal_arm_ratio: float = 1.0  # the arm at the distal joint is this times d
    spring_k: float = 400.0  # k, N/m
    spring_x: float = 0.004  # x, compression, m
    spring_l: float = 0.012  # l, m

    @property
    def spring_torque(self) -> float:
        """The seed's k x l / 2 (N m), at each joint."""
        return self.spring_k * self.spring_x * self.spring_l / 2.0


def _u(psi: float) -> np.ndarray:
    return np.array([math.cos(psi), math.sin(psi)])


def _tangent(psi: float) -> np.ndarray:
    return np.array([-math.sin(psi), math.cos(psi)])  # CCW: upward on the right side


def _moment(r: np.ndarray, f: np.ndarray) -> float:
    """Planar moment r x f with x right, z up: positive = counter-clockwise (flexion of the
    right-hand finger)."""
    return float(r[0] * f[1] - r[1] * f[0])


@dataclass(frozen=True)
class CylinderSolution:
    params: CylinderParams
    normal_forces: np.ndarray  # (4,) N1 (finger distal), N2 (finger medial), N3, N4 (thumb)
    tension_finger: float  # T_f, N
    tension_thumb: float  # T_t, N
    contact_points: np.ndarray  # (4, 2) x, z
    contact_forces: np.ndarray  # (4, 2) on the object
    joints: dict  # name -> (2,) position
    residual: np.ndarray  # (6,) object wrench residual (3-D, via wrench_residual)
    joint_residuals: np.ndarray  # (2,) finger moment balances after solving, N m
    terms_distal: dict  # signed moment terms about the distal joint, N m
    physical: bool  # all N >= 0 and T >= 0


def _finger_geometry(p: CylinderParams):
    psi_m, psi_d = math.radians(p.psi_medial_deg), math.radians(p.psi_distal_deg)
    rr = p.radius + p.link_radius
    half = (psi_d - psi_m) / 2.0
    distal_joint = rr / math.cos(half) * _u((psi_m + psi_d) / 2.0)
    medial_joint = rr * _u(psi_m) - p.medial_lever * _tangent(psi_m)
    return psi_m, psi_d, distal_joint, medial_joint


def solve_cylinder(p: CylinderParams) -> CylinderSolution:
    """Solve the three equations of the symmetric grasp for (N_distal, N_medial, T)."""
    psi_m, psi_d, jd, jm = _finger_geometry(p)
    c_d, c_m = p.radius * _u(psi_d), p.radius * _u(psi_m)
    # unit contact force per N (on the object): inward normal + mu * upward tangent
    g_d = -_u(psi_d) + p.mu * _tangent(psi_d)
    g_m = -_u(psi_m) + p.mu * _tangent(psi_m)
    s = p.spring_torque
    # Unknowns x = [N_d, N_m, T]. Forces on the links are -N g. Flexion (toward the object) is
    # counter-clockwise for the right-hand finger.
    a = np.array([
        [2.0 * g_d[1], 2.0 * g_m[1], 0.0],  # vertical: sum of lifts = W
        [_moment(c_d - jd, -g_d), 0.0, p.distal_arm_ratio * p.tendon_arm],  # distal joint
        [_moment(c_d - jm, -g_d), _moment(c_m - jm, -g_m), p.tendon_arm],  # medial joint
    ])
    b = np.array([p.weight, s, s])  # springs resist flexion: T d + contact moments = s
    n_d, n_m, t = np.linalg.solve(a, b)
    # 3-D contacts for the residual check (y = 0), thumb mirrored in x.
    mirror = np.array([-1.0, 1.0])
    pts2 = np.array([c_d, c_m, c_d * mirror, c_m * mirror])
    f2 = np.array([n_d * g_d, n_m * g_m, n_d * g_d * mirror, n_m * g_m * mirror])
    pts3 = np.c_[pts2[:, 0], np.zeros(4), pts2[:, 1]]
    f3 = np.c_[f2[:, 0], np.zeros(4), f2[:, 1]]
    res = wrench_residual(pts3, f3, np.zeros(3), [0, 0, -p.weight, 0, 0, 0])
    jr = np.array([
        t * p.distal_arm_ratio * p.tendon_arm + _moment(c_d - jd, -f2[0]) - s,
        t * p.tendon_arm + _moment(c_d - jm, -f2[0]) + _moment(c_m - jm, -f2[1]) - s,
    ])
    # signed decomposition of the distal-joint balance: T d + N a-term + mu N r-term - spring
    axis_d = _tangent(psi_d)  # distal link axis direction from the distal joint
    lever = float(np.dot(c_d - jd, axis_d))  # a_1 along the link
    terms = {
        "T d_distal": t * p.distal_arm_ratio * p.tendon_arm,
        f"normal N1 (lever a1 = {lever:.4f} m)": _moment(c_d - jd, n_d * _u(psi_d)),
        f"friction mu N1 (lever r = {p.link_radius:.4f} m)": _moment(
            c_d - jd, -n_d * p.mu * _tangent(psi_d)),
        "spring -k x l/2": -s,
    }
    return CylinderSolution(
        params=p,
        normal_forces=np.array([n_d, n_m, n_d, n_m]),
        tension_finger=float(t),
        tension_thumb=float(t),
        contact_points=pts2,
        contact_forces=f2,
        joints={"finger distal": jd, "finger medial": jm, "thumb distal": jd * mirror,
                "thumb medial": jm * mirror},
        residual=res,
        joint_residuals=jr,
        terms_distal=terms,
        physical=bool(n_d >= 0 and n_m >= 0 and t >= 0),
    )


def min_normal_force(p: CylinderParams, num_edges: int = 8) -> float:
    """The LP minimum total normal force at the same four contacts (friction not at limit)."""
    sol = solve_cylinder(p)
    pts = np.c_[sol.contact_points[:, 0], np.zeros(4), sol.contact_points[:, 1]]
    nrm = -pts / np.linalg.norm(pts, axis=1)[:, None]
    r = min_grip_forces(pts, nrm, p.mu, np.zeros(3), [0, 0, -p.weight, 0, 0, 0], num_edges)
    return r.total_normal_force


def sweep(weights=(0.49, 0.98, 1.96, 4.9, 9.8), radii=(0.02, 0.03, 0.04),
          mus=(0.2, 0.25, 0.4), base: CylinderParams | None = None) -> list[dict]:
    """Table rows: W, R, mu, N1..N2, T, T/W, LP minimum total normal force, physical."""
    base = base or CylinderParams()
    rows = []
    for r in radii:
        for mu in mus:
            for w in weights:
                q = replace(base, radius=r, mu=mu, weight=w)
                s = solve_cylinder(q)
                rows.append(dict(W=w, R=r, mu=mu, N1=s.normal_forces[0],
                                 N2=s.normal_forces[1], T=s.tension_finger,
                                 T_over_W=s.tension_finger / w,
                                 total_N=float(2 * (s.normal_forces[0] + s.normal_forces[1])),
                                 lp_total_N=min_normal_force(q), physical=s.physical))
    return rows


@dataclass(frozen=True)
class Linearity:
    """q(W) = slope W + intercept, fitted from the extreme loads (the model is affine in W)."""

    slope: float
    intercept: float  # 0 iff q is proportional to W
    max_fit_error: float  # of the affine fit over all checked loads
    proportional: bool


def linearity(base: CylinderParams, weights=(0.49, 0.98, 1.96, 4.9, 9.8)) -> dict[str, Linearity]:
    """Affine fits of T, N1 (distal) and N2 (medial) against W: is each proportional to W?"""
    sols = [solve_cylinder(replace(base, weight=w)) for w in weights]
    ws = np.asarray(weights, dtype=float)
    series = {
        "T": np.array([s.tension_finger for s in sols]),
        "N1": np.array([s.normal_forces[0] for s in sols]),
        "N2": np.array([s.normal_forces[1] for s in sols]),
    }
    out = {}
    for name, q in series.items():
        slope = (q[-1] - q[0]) / (ws[-1] - ws[0])
        intercept = q[0] - slope * ws[0]
        err = float(np.max(np.abs(slope * ws + intercept - q)))
        prop = abs(intercept) <= 1e-9 * max(1.0, float(np.max(np.abs(q))))
        out[name] = Linearity(float(slope), float(intercept), err, bool(prop))
    return out
