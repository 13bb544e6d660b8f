"""The seed's pyramid example (sections 2.5-2.6), recomputed and checked for equilibrium.

The seed gives angles, friction, weight and forces but no dimensions or figure, so the grasp
is reconstructed (docs/seed_examples.md, "Pyramid example"):

* Frame: x horizontal towards the right-hand-side (RHS) face, z up, y along the faces; the
  object's centre of mass c at the origin; weight W along -z.
* The two gripped faces have inward normals tilted up by ``face_tilt`` (+x on the LHS face,
  mirrored on the RHS). The seed's own numbers (N >= W / mu, 1.96 N per face) hold only for
  vertical faces, so ``face_tilt = 0`` is the seed-consistent default; an apex-down pyramid
  has face_tilt > 0, an apex-up one face_tilt < 0.
* theta_i is the angle of the line of action of F_i above the horizontal, in the x-z plane
  (the seed's section 2.2 convention F_i (cos theta_i, sin theta_i)): the thumb F1 pushes +x,
  the fingers F2..F4 push -x. With vertical faces theta_i is also the angle from the normal.
* Contact points (m): thumb at the LHS face centre (-b, 0, 0); fingers on the RHS face at
  (b, 0.02, 0.02) (near the upper corner), (b, 0, -0.01) and (b, -0.02, -0.02) (near the
  lower corner); b = 0.04 m (0.0784 N m = 1.96 N x 0.04 m, the seed's clockwise torque, is one
  reading of where its numbers came from).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasp_env.mechanics import ferrari_canny, is_force_closure, min_grip_forces, wrench_residual

# The seed's data (section 2.5-2.6).
MU = 0.25
WEIGHT = 0.98  # N (100 g)
THETA_DEG = (20.0, 25.0, 30.0, 0.0)
SEED_FORCES = (2.087, 0.3922, 0.5295, 0.5687)  # N: F1 (thumb), F2..F4 (index, middle, ring)
SEED_TORQUE_CW = 0.0784  # N m
SEED_TORQUE_CCW = 0.0512  # N m
HALF_WIDTH = 0.04  # m, reconstruction
FINGER_OFFSETS = ((0.0, 0.0), (0.02, 0.02), (0.0, -0.01), (-0.02, -0.02))  # (y, z) per contact


@dataclass(frozen=True)
class PyramidGrasp:
    """Reconstructed contacts: positions (4, 3), inward normals (4, 3), centre, load."""

    positions: np.ndarray
    normals: np.ndarray
    center: np.ndarray
    external_wrench: np.ndarray
    face_tilt_deg: float


def pyramid_grasp(face_tilt_deg: float = 0.0, half_width: float = HALF_WIDTH,
                  weight: float = WEIGHT) -> PyramidGrasp:
    """Contacts of the reconstruction (thumb on the LHS face, three fingers on the RHS face)."""
    g = math.radians(face_tilt_deg)
    pos, nrm = [], []
    for i, (y, z) in enumerate(FINGER_OFFSETS):
        side = -1.0 if i == 0 else 1.0  # thumb on the LHS (x < 0)
        # a tilted face: the contact's x follows the face, which passes through (side*b, 0, 0)
        x = side * half_width + side * z * math.tan(g)
        pos.append([x, y, z])
        nrm.append([-side * math.cos(g), 0.0, math.sin(g)])
    ext = np.array([0.0, 0.0, -weight, 0.0, 0.0, 0.0])
    return PyramidGrasp(np.array(pos), np.array(nrm), np.zeros(3), ext, face_tilt_deg)


def seed_force_vectors(forces=SEED_FORCES, theta_deg=THETA_DEG) -> np.ndarray:
    """The seed's F_i as vectors: magnitude F_i at theta_i above the horizontal."""
    out = []
    for i, (f, th) in enumerate(zip(forces, theta_deg, strict=True)):
        t = math.radians(th)
        sx = 1.0 if i == 0 else -1.0
        out.append([sx * f * math.cos(t), 0.0, f * math.sin(t)])
    return np.array(out)


def cone_angles_deg(forces: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Angle between each force and its contact's inward normal (deg)."""
    n = normals / np.linalg.norm(normals, axis=1)[:, None]
    cosang = np.sum(forces * n, axis=1) / np.linalg.norm(forces, axis=1)
    return np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))


def two_face_min_normal_force(weight: float, mu: float, face_tilt_deg: float) -> float:
    """Lower bound on the total normal force from vertical balance alone.

    Per unit normal force a contact lifts at most sin(tilt) + mu cos(tilt); inf when <= 0
    (an apex-up face steeper than the friction angle cannot be held by squeezing).
    """
    g = math.radians(face_tilt_deg)
    lift = math.sin(g) + mu * math.cos(g)
    return weight / lift if lift > 0 else math.inf


@dataclass(frozen=True)
class PyramidReport:
    normal_force_required: float
    normal_force_per_face: float
    f1: float
    f1_seed: float
    friction_angle_deg: float
    seed_forces: np.ndarray
    seed_residual: np.ndarray
    seed_cone_angles_deg: np.ndarray
    seed_net_torque: float
    lp_forces: np.ndarray
    lp_normal_forces: np.ndarray
    lp_total_normal_force: float
    lp_residual: np.ndarray
    lp_cone_angles_deg: np.ndarray
    force_closure: bool
    epsilon: float
    tilt_table: list[tuple[float, float, float]]  # (tilt deg, lower bound, LP total)


def analyse_pyramid(num_edges: int = 8,
                    tilts_deg=(-20.0, -14.0, -10.0, 0.0, 10.0, 20.0, 26.57)) -> PyramidReport:
    """All numbers of the pyramid section of the report."""
    n_req = WEIGHT / MU
    g = pyramid_grasp()
    seed_f = seed_force_vectors()
    res_seed = wrench_residual(g.positions, seed_f, g.center, g.external_wrench)
    lp = min_grip_forces(g.positions, g.normals, MU, g.center, g.external_wrench, num_edges)
    res_lp = wrench_residual(g.positions, lp.forces, g.center, g.external_wrench)
    nz = np.linalg.norm(lp.forces, axis=1) > 1e-12
    lp_angles = np.full(4, np.nan)
    lp_angles[nz] = cone_angles_deg(lp.forces[nz], g.normals[nz])
    table = []
    for tilt in tilts_deg:
        gt = pyramid_grasp(tilt)
        r = min_grip_forces(gt.positions, gt.normals, MU, gt.center, gt.external_wrench,
                            num_edges)
        table.append((float(tilt), two_face_min_normal_force(WEIGHT, MU, tilt),
                      r.total_normal_force))
    return PyramidReport(
        normal_force_required=n_req,
        normal_force_per_face=n_req / 2,
        f1=(n_req / 2) / math.cos(math.radians(THETA_DEG[0])),
        f1_seed=SEED_FORCES[0],
        friction_angle_deg=math.degrees(math.atan(MU)),
        seed_forces=seed_f,
        seed_residual=res_seed,
        seed_cone_angles_deg=cone_angles_deg(seed_f, g.normals),
        seed_net_torque=SEED_TORQUE_CW - SEED_TORQUE_CCW,
        lp_forces=lp.forces,
        lp_normal_forces=lp.normal_forces,
        lp_total_normal_force=lp.total_normal_force,
        lp_residual=res_lp,
        lp_cone_angles_deg=lp_angles,
        force_closure=is_force_closure(g.positions, g.normals, MU, g.center, num_edges),
        epsilon=ferrari_canny(g.positions, g.normals, MU, g.center, num_edges),
        tilt_table=table,
    )
