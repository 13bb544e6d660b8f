"""The object's wrench residual as one number: how far the contacts are from carrying the load.

:func:`~grasp_env.mechanics.grip.wrench_residual` is the seed's equilibrium vector
``[sum F_i + F_ext, sum (p_i - c) x F_i + M_ext]``; :func:`relative_residual` folds it into
``sqrt(|F|^2 + (|M| / L)^2) / W``: 0 when the contact forces balance the load exactly, 1 for
an unsupported object (free fall). ``L`` (m) turns torques into forces (the envs use the
object's largest half-dimension, so a torque ``W L`` counts like a force ``W``).

The envs evaluate it on every step inside one compiled pass over the contacts
(``residual_compiled.relative_residual``, the twin of :func:`relative_residual`, tested equal
to 1e-12: the sums run in loop order, not numpy's).
"""

from __future__ import annotations

import numpy as np

from grasp_env.mechanics.grip import wrench_residual

__all__ = ["relative_residual", "residual_norm"]


def residual_norm(wrench: np.ndarray, weight: float, length: float) -> float:
    """``sqrt(|F|^2 + (|M| / length)^2) / weight`` of a (6,) wrench ``[F, M]``."""
    if not (weight > 0.0 and length > 0.0):
        raise ValueError(f"weight and length must be > 0, got weight={weight}, length={length}")
    w = np.asarray(wrench, dtype=float)
    force, torque = w[:3], w[3:]
    return float(np.sqrt(force @ force + (torque @ torque) / (length * length))) / weight


def relative_residual(positions: object, forces: object, center: object, load_force: object,
                      weight: float, length: float) -> float:
    """:func:`residual_norm` of the contact ``forces`` (k, 3) at ``positions`` plus
    ``load_force`` (3,) acting at ``center`` (the com: the load adds no torque about it)."""
    load = np.zeros(6)
    load[:3] = load_force
    return residual_norm(wrench_residual(positions, forces, center, load), weight, length)
