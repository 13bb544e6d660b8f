"""Thin adapters of the env's old mechanics calls onto ``grasp_env.mechanics`` (temporary).

The wrench builder and the compiled minimum-grip LP that lived here are now
``grasp_env.mechanics.primitive_wrenches`` and ``min_grip_forces(..., backend="compiled")``;
these two functions keep the call signatures ``envs/grasp.py`` uses until it calls
``grasp_env.mechanics.assess`` (then this module is deleted).
"""

from __future__ import annotations

import numpy as np

from grasp_env.mechanics import Grasp, min_grip_forces
from grasp_env.mechanics import primitive_wrenches as _mechanics_wrenches

__all__ = ["min_total_normal_force", "primitive_wrenches"]


def primitive_wrenches(positions: np.ndarray, normals: np.ndarray, mu: np.ndarray,
                       center: np.ndarray, num_edges: int, torque_scale: float,
                       soft: bool = False, torsion: np.ndarray | None = None) -> np.ndarray:
    """``mechanics.primitive_wrenches`` of the point (or, with ``soft``, soft) grasp."""
    grasp = Grasp(positions, normals, mu, center, model="soft" if soft else "point",
                  torsion=0.0 if torsion is None else torsion, torque_scale=float(torque_scale))
    return _mechanics_wrenches(grasp, num_edges=num_edges)


def min_total_normal_force(positions: np.ndarray, normals: np.ndarray, mu: np.ndarray,
                           center: np.ndarray, external_wrench: np.ndarray, num_edges: int = 8
                           ) -> tuple[bool, np.ndarray, np.ndarray]:
    """(feasible, normal forces, forces) of ``min_grip_forces(..., backend="compiled")``."""
    grip = min_grip_forces(Grasp(positions, normals, mu, center), external_wrench, num_edges,
                           backend="compiled")
    return grip.feasible, grip.normal_forces, grip.forces
