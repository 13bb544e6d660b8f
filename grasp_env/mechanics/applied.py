"""Qualities of the contact forces a hand actually applies, not of the forces it could apply.

Why: epsilon, force closure and the minimum grip describe what the contacts *could* resist
with ideal, freely chosen forces. Whether a real (simulated) grasp holds depends on the forces
the hand applies now: how much friction those normal forces make available against the load,
and how much of it is already used. Both figures here are closed forms, O(k), cheap enough
for every env step (docs/metric_validity.md measures how well they predict success).

Conventions as in :class:`~grasp_env.mechanics.Grasp`: unit normals point into the object,
``forces`` (k, 3) are the forces the hand applies ON the object (N), ``load`` (6,) is the
external wrench on the object ([F (N), M (N m)], e.g. ``[m g, 0, 0, 0]``); the normal force
of contact i is ``f_n,i = f_i . n_i`` and a contact that pulls (``f_n,i < 0``) offers no
friction. Only the load's force part is used (the moment balance is not modelled here).

:func:`load_margin` and :func:`friction_margin` are the numpy references;
:func:`applied_margins` gives both, through the compiled twin
(``applied_compiled.applied_margins``, equal to 1e-12) or the references.
"""

from __future__ import annotations

import math

import numpy as np

from grasp_env.mechanics.backend import check_backend, compiled_twin
from grasp_env.mechanics.checks import as_point, as_vectors
from grasp_env.mechanics.grasp import Grasp

__all__ = ["applied_margins", "friction_margin", "load_margin"]


def _load_force(load: object) -> tuple[np.ndarray, float]:
    """(F_load (3,), |F_load|) of a (6,) load; ValueError unless the force is nonzero."""
    w = as_point(load, "load", 6)
    size = math.sqrt(float(w[:3] @ w[:3]))
    if not size > 0.0 or not math.isfinite(size):
        raise ValueError(f"load must have a finite nonzero force part, got {w[:3].tolist()}")
    return w[:3], size


def _normal_parts(grasp: Grasp, forces: object) -> tuple[np.ndarray, np.ndarray]:
    """(f_n (k,), f (k, 3)) of ``forces`` on ``grasp``; ValueError naming a bad argument."""
    if not isinstance(grasp, Grasp):
        raise ValueError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    f = as_vectors(forces, "forces")
    if f.shape[0] != grasp.count:
        raise ValueError(f"forces must have one row per contact ({grasp.count}), "
                         f"got {f.shape[0]}")
    return np.einsum("ij,ij->i", f, grasp.normals), f


def load_margin(grasp: Grasp, forces: object, load: object) -> float:
    """Spare friction along the load with the applied normal forces, in units of the load.

    With L = |F_load| and u = F_load / L, the friction must supply ``-(L + N . u)`` along u,
    N = sum f_n,i n_i being the net push of the applied normal forces (a wedge squeezed with
    up-pointing normals pushes against gravity: N . u < 0). Contact i's Coulomb cone allows
    at most ``mu_i f_n,i sqrt(1 - (n_i . u)^2)`` of friction along u (friction lies in the
    tangent plane). The margin is

        (sum_i mu_i max(f_n,i, 0) sqrt(1 - (n_i . u)^2) - |L + N . u|) / L

    -1 with no contact force, 0 when the friction along u is just enough, > 0 the multiple
    of the load to spare. A necessary condition for holding (>= 0), not a sufficient one:
    moments and the directions across u are ignored. ``load`` must have a nonzero force.
    """
    fn, _ = _normal_parts(grasp, forces)
    force, size = _load_force(load)
    u = force / size
    along = grasp.normals @ u  # n_i . u
    push = fn @ along  # N . u
    capacity = grasp.mu * np.maximum(fn, 0.0) * np.sqrt(np.maximum(1.0 - along * along, 0.0))
    return float((capacity.sum() - abs(size + push)) / size)


def friction_margin(grasp: Grasp, forces: object) -> float:
    """Share of the applied forces' friction still unused: 1 - sum |f_t,i| / sum mu_i f_n,i.

    f_t,i = f_i - f_n,i n_i is the tangential (friction) part. 1: no friction used; 0: every
    contact at its cone boundary on average (sliding); < 0: outside the cones (soft contact
    constraints can overshoot slightly). Force-weighted, so a lightly loaded contact that
    slides counts little. 0.0 when no friction is available (no contact, frictionless or
    pulling contacts): nothing to spare.
    """
    fn, f = _normal_parts(grasp, forces)
    available = float(grasp.mu @ np.maximum(fn, 0.0))
    if not available > 0.0:
        return 0.0
    tangential = f - fn[:, None] * grasp.normals
    used = float(np.sqrt(np.einsum("ij,ij->i", tangential, tangential)).sum())
    return 1.0 - used / available


def applied_margins(grasp: Grasp, forces: object, load: object,
                    backend: str = "compiled") -> tuple[float, float]:
    """(:func:`load_margin`, :func:`friction_margin`) in one call; ``backend`` "compiled"
    (one compiled pass, the env's per-step route) or "reference" (the two functions)."""
    if check_backend(backend) == "compiled" and isinstance(grasp, Grasp):
        f, w = forces, load
        if (type(f) is np.ndarray and f.dtype == np.float64 and f.shape == (grasp.count, 3)
                and type(w) is np.ndarray and w.dtype == np.float64 and w.shape == (6,)):
            twin = compiled_twin("applied")
            if twin is not None:
                status, load_m, spare = twin.applied_margins(
                    grasp.normals, grasp.mu, np.ascontiguousarray(f), np.ascontiguousarray(w[:3]))
                if status == twin.OK:
                    return load_m, spare
    # the reference: also what raises the documented errors the kernel only flags
    return load_margin(grasp, forces, load), friction_margin(grasp, forces)
