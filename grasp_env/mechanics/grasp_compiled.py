"""Compiled (numba) twin of the ``grasp.Grasp`` checks: unit normals, coefficients, torque scale.

The reference is ``grasp.unit_normals`` + ``grasp.torque_scale_for`` (and the Grasp
constructor's validation); ``grasp.checked_arrays`` calls this one on per-step input, bitwise
equal (rows scaled by a power of two before normalising, ``(x*x + y*y) + z*z`` sums as
``grasp.squared_norms`` adds them, true divisions). Why: validating a small grasp in numpy
costs ~40 us, here ~1 us. Import lazily (it imports numba): ``backend.compiled_twin("grasp")``.

It reports any doubt as a status instead of raising; the caller then runs the numpy route,
which raises the documented ``ValueError``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["FAILED", "OK", "checked_grasp"]

#: Statuses of the compiled twins: the result is valid / the numpy route must decide.
OK = 0
FAILED = 1


@njit(cache=True, nogil=True)
def checked_grasp(p, n, c, mu_s, mu_a, tor_s, tor_a, rho_in):
    """(status, unit normals (k, 3), mu (k,), torsion (k,), rho) of a grasp, checked on the way.

    ``mu_a``/``tor_a`` of length k give per-contact values, else the scalars ``mu_s``/``tor_s``
    apply to every contact (the returned arrays are new either way). ``rho_in`` > 0 is the
    torque scale; <= 0 means the default max_i |p_i - c| (1 if 0). FAILED on NaN/inf, a
    negative coefficient, a zero normal or an overflowing lever arm.
    """
    k = p.shape[0]
    un = np.empty((k, 3))
    mu = np.empty(k)
    tor = np.empty(k)
    if not (math.isfinite(c[0]) and math.isfinite(c[1]) and math.isfinite(c[2])):
        return FAILED, un, mu, tor, 0.0
    rho2 = 0.0
    for i in range(k):
        mu[i] = mu_a[i] if mu_a.shape[0] == k else mu_s
        tor[i] = tor_a[i] if tor_a.shape[0] == k else tor_s
        x, y, z = n[i, 0], n[i, 1], n[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)
                and math.isfinite(p[i, 0]) and math.isfinite(p[i, 1]) and math.isfinite(p[i, 2])
                and math.isfinite(mu[i]) and mu[i] >= 0.0
                and math.isfinite(tor[i]) and tor[i] >= 0.0):
            return FAILED, un, mu, tor, 0.0
        s = max(abs(x), abs(y), abs(z))
        if s == 0.0:
            return FAILED, un, mu, tor, 0.0
        e = -math.frexp(s)[1]  # exact power-of-two scaling (grasp.unit_normals)
        x, y, z = math.ldexp(x, e), math.ldexp(y, e), math.ldexp(z, e)
        nn = math.sqrt((x * x + y * y) + z * z)
        un[i, 0], un[i, 1], un[i, 2] = x / nn, y / nn, z / nn
        rx, ry, rz = p[i, 0] - c[0], p[i, 1] - c[1], p[i, 2] - c[2]
        q = (rx * rx + ry * ry) + rz * rz
        if not q <= rho2:  # also catches inf/nan lever arms
            rho2 = q
    if rho_in > 0.0:
        return OK, un, mu, tor, rho_in
    rho = math.sqrt(rho2)
    if not math.isfinite(rho):
        return FAILED, un, mu, tor, 0.0
    return OK, un, mu, tor, rho if rho > 0.0 else 1.0
