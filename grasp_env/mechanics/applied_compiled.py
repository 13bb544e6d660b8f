"""Compiled (numba) twin of ``applied``: both applied-force margins in one pass over k contacts.

Why: the env grades the applied forces on every step; the numpy reference costs ~40 us in
array overhead for ~10 contacts, the loop below ~1 us. Same formulas, term for term, but the
sums run in loop order rather than numpy's pairwise order, so the two agree to ~1e-15
relative, not bitwise (``tests/test_mechanics_applied.py`` holds them to 1e-12). Imported
lazily by ``applied`` through ``backend.compiled_twin("applied")`` (it imports numba).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["BAD_INPUT", "OK", "applied_margins"]

#: Kernel statuses: the margins are valid / an input is non-finite or the load force is zero
#: (the caller then runs the numpy reference, which raises the documented ValueError).
OK = 0
BAD_INPUT = 1


@numba.njit(cache=True)
def applied_margins(normals: np.ndarray, mu: np.ndarray, forces: np.ndarray,
                    load_force: np.ndarray) -> tuple[int, float, float]:
    """(status, load_margin, friction_margin) of ``forces`` (k, 3) on contacts with unit
    ``normals`` and ``mu``, carrying ``load_force`` (3,)."""
    size = math.sqrt(load_force[0] * load_force[0] + load_force[1] * load_force[1]
                     + load_force[2] * load_force[2])
    if not (size > 0.0 and math.isfinite(size)):
        return BAD_INPUT, 0.0, 0.0
    u0, u1, u2 = load_force[0] / size, load_force[1] / size, load_force[2] / size
    push = capacity = available = used = 0.0
    for i in range(normals.shape[0]):
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        f0, f1, f2 = forces[i, 0], forces[i, 1], forces[i, 2]
        fn = f0 * n0 + f1 * n1 + f2 * n2
        along = n0 * u0 + n1 * u1 + n2 * u2
        push += fn * along
        pos = max(fn, 0.0)
        capacity += mu[i] * pos * math.sqrt(max(1.0 - along * along, 0.0))
        available += mu[i] * pos
        t0, t1, t2 = f0 - fn * n0, f1 - fn * n1, f2 - fn * n2
        used += math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    load = (capacity - abs(size + push)) / size
    spare = 1.0 - used / available if available > 0.0 else 0.0
    if not (math.isfinite(load) and math.isfinite(spare)):
        return BAD_INPUT, 0.0, 0.0
    return OK, load, spare
