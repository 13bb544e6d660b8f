"""Compiled (numba) twin of ``residual.relative_residual``, for the per-step contact pass.

Same formula; the sums run in contact order rather than numpy's pairwise order, so the two
agree to ~1e-15 relative, not bitwise (``tests/test_mechanics_residual.py`` holds them to
1e-12). It is a numba function so that compiled callers (``envs.contact_summary``) call it
without leaving compiled code.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["relative_residual"]


@numba.njit(cache=True)
def relative_residual(positions: np.ndarray, forces: np.ndarray, center: np.ndarray,
                      mass: float, gravity: np.ndarray, length: float) -> float:
    """``sqrt(|F|^2 + (|M| / length)^2) / (mass |gravity|)`` of the contact ``forces`` (k, 3)
    at ``positions`` (k, 3) plus the weight ``mass * gravity`` at ``center`` (the com)."""
    fx, fy, fz = mass * gravity[0], mass * gravity[1], mass * gravity[2]
    mx = my = mz = 0.0
    for i in range(positions.shape[0]):
        rx = positions[i, 0] - center[0]
        ry = positions[i, 1] - center[1]
        rz = positions[i, 2] - center[2]
        f0, f1, f2 = forces[i, 0], forces[i, 1], forces[i, 2]
        fx += f0
        fy += f1
        fz += f2
        mx += ry * f2 - rz * f1
        my += rz * f0 - rx * f2
        mz += rx * f1 - ry * f0
    g = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    return math.sqrt(fx * fx + fy * fy + fz * fz
                     + (mx * mx + my * my + mz * mz) / (length * length)) / (mass * g)
