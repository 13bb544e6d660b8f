"""Force closure and Ferrari-Canny grasp quality from primitive contact wrenches.

* ``epsilon_from_wrenches(W)``: Q1 epsilon of a wrench set, the distance from the origin to
  the boundary of conv(W) (0.0 unless the origin is strictly inside). The reference is scipy's
  qhull; a compiled kernel (``grasp_env.mechanics.hull_epsilon.epsilon_fast``, when importable)
  is tried first under ``method="auto"``/``"fast"`` and qhull is the fallback for whatever it
  cannot certify.
* ``ferrari_canny``: Q1 (L1, sum of normal forces <= 1) of a grasp; ``ferrari_canny_linf``:
  the L-infinity variant (each normal force <= 1); ``ferrari_canny_planar``: 2-D grasps.
* ``is_force_closure``: rank 6 AND origin strictly inside conv(W).

Degeneracy is decided before qhull is called: fewer than dim + 1 wrenches, linear rank < dim
(relative singular-value tolerance RANK_TOL) or affine rank < dim give epsilon 0 / not force
closure; a QhullError on a full-dimensional set (a precision failure) is retried in the input
order and with option Q12, and only one left after that is read as a flat set (0.0). An epsilon
<= ORIGIN_TOL times the largest wrench norm means the origin is on the boundary: 0.0.
On the fast path the kernel runs first (it reports flat and rank-deficient sets as 0.0
itself) and the SVD rank test is only computed when the kernel's certified depth is too
small to imply rank 6 (``_rank_is_full``), so every answer is the one "rank test first" gives.
Every function takes a :class:`~grasp_env.mechanics.grasp.Grasp` (or the keyword form that
builds one) and ``backend`` (see ``grasp_env.mechanics.backend``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from grasp_env.mechanics import hull_epsilon
from grasp_env.mechanics.backend import check_backend
from grasp_env.mechanics.checks import as_per_contact, as_point, as_vectors
from grasp_env.mechanics.contacts import primitive_wrenches
from grasp_env.mechanics.grasp import (
    Grasp,
    check_model,
    grasp_call,
    torque_scale_for,
    unit_normals,
)

RANK_TOL = 1e-10
"""Singular values <= RANK_TOL * largest count as zero (rank test)."""
ORIGIN_TOL = 1e-12
"""Epsilon <= ORIGIN_TOL * max_i |w_i| means the origin is on the boundary: reported 0.0.
(The fast kernel certifies force closure with the same relative margin.)"""
RANK_SAFETY = 2.0
"""Factor over RANK_TOL by which a certified depth must exceed |W|_F to skip the SVD."""
LP_TOL = 1e-9
"""LP force-closure test: the smallest weight t of a convex combination equal to 0 must exceed
this (weights sum to 1)."""
METHODS = ("auto", "qhull", "fast")

hull_kernel = hull_epsilon
"""The certified kernel's module, tried first under ``method="auto"``/``"fast"``; None: the
qhull/LP reference only (what the tests set to compare the routes; ``assess_contacts`` then
takes the Python route too)."""


def _call_kernel(name: str, w: np.ndarray) -> tuple | None:
    """Run ``hull_epsilon.<name>`` on w; None when the kernel is absent or fails (qhull/LP then).

    A failure (not merely an uncertified answer) is reported as a RuntimeWarning, since it
    means a broken install (no numba) or kernel rather than a hard input.
    """
    if hull_kernel is None:
        return None
    try:
        return getattr(hull_kernel, name)(np.ascontiguousarray(w))
    except Exception as exc:  # any kernel failure falls back to the reference
        warnings.warn(f"hull_epsilon.{name} failed ({exc!r}); using the reference", RuntimeWarning,
                      stacklevel=3)
        return None


def _check_method(method: object, allowed: tuple[str, ...]) -> str:
    if method not in allowed:
        raise ValueError(f"method must be one of {allowed}, got {method!r}")
    return str(method)


def rank(w: np.ndarray) -> int:
    """Numerical rank of the rows of w (relative tolerance RANK_TOL)."""
    if w.shape[0] == 0:
        return 0
    s = np.linalg.svd(w, compute_uv=False)
    if s[0] == 0.0:
        return 0
    return int(np.sum(s > RANK_TOL * s[0]))


def _full_dimensional(w: np.ndarray) -> bool:
    """True when the points span R^d linearly and affinely (qhull will not see a flat set)."""
    d = w.shape[1]
    if w.shape[0] < d + 1 or rank(w) < d:
        return False
    return rank(w[1:] - w[0]) == d


def _clip(eps: float, w: np.ndarray) -> float:
    if not eps > 0.0:
        return 0.0
    scale = math.sqrt(float(np.einsum("ij,ij->i", w, w).max()))
    return float(eps) if eps > ORIGIN_TOL * scale else 0.0


def _qhull_epsilon(w: np.ndarray) -> float:
    """Min facet offset of conv(w) if the origin is strictly inside, else 0.0.

    The set is full-dimensional when qhull is called, so a QhullError then is a precision
    failure (e.g. QH6347 "wide merge" on components ~1e-230 beside ones ~1), not flatness:
    qhull is retried on the same points in their input order (qhull's result depends on the
    order), then with its wide-merge option Q12; only if all fail is the set read as flat.
    """
    u, first = np.unique(w, axis=0, return_index=True)
    if not _full_dimensional(u):
        return 0.0
    hull = None
    for pts, opts in ((u, None), (w[np.sort(first)], None), (u, "Qx Q12")):
        try:
            hull = ConvexHull(pts, qhull_options=opts)
            break
        except QhullError:
            continue
    if hull is None:
        return 0.0
    # equations: [a, b] with |a| = 1 and a.x + b <= 0 inside; origin's distance is -b.
    return _clip(float(np.min(-hull.equations[:, -1])), w)


def epsilon_from_wrenches(wrenches: object, method: str = "auto") -> float:
    """Q1 epsilon of a wrench set (N, d): distance from 0 to the boundary of its hull.

    0.0 when the origin is not strictly inside (flat, rank-deficient or too few wrenches).
    ``method``: "qhull" is the reference; "auto"/"fast" try the compiled kernel (6-D only)
    and fall back to qhull when it is missing or cannot certify its answer.
    """
    method = _check_method(method, METHODS)
    shape = np.shape(wrenches)
    d = shape[1] if len(shape) == 2 and shape[1] in (3, 6) else 6
    return _epsilon(as_vectors(wrenches, "wrenches", d), method)


def _rank_is_full(depth: float, w: np.ndarray) -> bool:
    """True when an origin-centred ball of radius ``depth`` in conv(w) proves rank(w) == 6.

    For any unit v, max_i |v.w_i| >= depth (the ball lies in the hull), so the smallest
    singular value of w is >= depth while the largest is <= |w|_F: depth > RANK_SAFETY *
    RANK_TOL * |w|_F passes the rank test with room for the SVD's rounding. Lets the fast path
    skip the SVD without changing any answer; small depths still get the SVD.
    """
    flat = w.reshape(-1)
    return depth > RANK_SAFETY * RANK_TOL * math.sqrt(float(np.dot(flat, flat)))


def _epsilon(w: np.ndarray, method: str) -> float:
    """epsilon_from_wrenches for a validated (N, d) array.

    Same answers as "rank test, then kernel, then qhull": the kernel runs first and the SVD is
    only computed when its certified epsilon is too small to imply rank 6 (or it fails).
    """
    d = w.shape[1]
    if w.shape[0] < d + 1:
        return 0.0
    if method != "qhull" and d == 6:
        out = _call_kernel("epsilon_fast", w)
        if out is not None and out[1]:
            return certified_epsilon(out[0], w)
    return uncertified_epsilon(w)


def certified_epsilon(eps: float, w: np.ndarray) -> float:
    """The answer for the fast kernel's certified ``eps`` on the 6-D set ``w`` (0.0 when the
    kernel proved the origin is not strictly inside): the ORIGIN_TOL cut, then the rank test
    where ``eps`` is too small to imply rank 6 (see ``_rank_is_full``)."""
    if not eps > 0.0:
        return 0.0  # rank < 6 or not: 0.0 either way
    sq = np.einsum("ij,ij->i", w, w)
    if not eps > ORIGIN_TOL * math.sqrt(float(sq.max())):
        return 0.0  # = _clip(eps, w)
    if eps > RANK_SAFETY * RANK_TOL * math.sqrt(float(sq.sum())) or rank(w) == w.shape[1]:
        return float(eps)
    return 0.0


def uncertified_epsilon(w: np.ndarray) -> float:
    """The reference answer (rank test, then qhull) for a set the kernel could not certify."""
    if rank(w) < w.shape[1]:
        return 0.0
    return _qhull_epsilon(w)


@grasp_call("positions", "normals", "mu", "center", "num_edges", "torque_scale", "model",
            "torsion", "method", num_edges=8, torque_scale=None, model="point", torsion=0.0,
            method="auto")
def ferrari_canny(grasp: Grasp, num_edges: int = 8, method: str = "auto",
                  backend: str = "compiled") -> float:
    """Ferrari-Canny Q1 (L1) epsilon of a grasp; 0.0 when it is not force closure.

    The radius of the largest origin-centred ball in the hull of the primitive wrenches
    (unit total normal force), torques divided by the grasp's torque scale. Rank < 6 gives
    0.0 before any hull is built. ``method`` picks the hull route: "qhull" (the reference),
    "fast"/"auto" (the certified kernel, qhull where it cannot certify); ``backend`` the wrench
    builder (bitwise the same wrenches either way).
    """
    method = _check_method(method, METHODS)
    check_backend(backend)
    return _epsilon(primitive_wrenches(grasp, num_edges=num_edges, backend=backend), method)


def _lp_force_closure(w: np.ndarray) -> bool:
    """Origin strictly inside conv(w), given rank 6: max t s.t. w^T l = 0, sum l = 1, l >= t."""
    n, d = w.shape
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.zeros((d + 1, n + 1))
    a_eq[:d, :n] = w.T
    a_eq[d, :n] = 1.0
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])  # t - l_i <= 0
    bounds = [(0.0, None)] * n + [(None, 1.0)]
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n), A_eq=a_eq, b_eq=b_eq, bounds=bounds,
                  method="highs")
    return bool(res.status == 0 and -res.fun > LP_TOL)


@grasp_call("positions", "normals", "mu", "center", "num_edges", "model", "torsion", "method",
            num_edges=8, model="point", torsion=0.0, method="auto")
def is_force_closure(grasp: Grasp, num_edges: int = 8, method: str = "auto",
                     backend: str = "compiled") -> bool:
    """Force closure: the primitive wrenches have rank 6 and the origin strictly inside.

    ``method``: "lp" (HiGHS: a strictly positive convex combination equal to 0 exists,
    smallest weight > LP_TOL), "hull" (qhull epsilon > 0 after the ORIGIN_TOL cut), "auto"
    (the compiled kernel's certified answer, same relative margin, else "lp"); ``backend``
    the wrench builder. Independent of the torque scale.
    """
    method = _check_method(method, ("auto", "lp", "hull"))
    check_backend(backend)
    w = primitive_wrenches(grasp, num_edges=num_edges, backend=backend)
    if w.shape[0] < 7:
        return False
    if method == "auto":
        out = _call_kernel("force_closure_depth", w)
        if out is not None and out[1]:
            if not out[0]:
                return False  # rank < 6 or not: False either way
            return _rank_is_full(out[2], w) or rank(w) == 6
    if rank(w) < 6:
        return False
    if method == "hull":
        return _qhull_epsilon(w) > 0.0
    return _lp_force_closure(w)


@grasp_call("positions", "normals", "mu", "center", "num_edges", "torque_scale", "model",
            "torsion", "max_points", num_edges=8, torque_scale=None, model="point", torsion=0.0,
            max_points=200_000)
def ferrari_canny_linf(grasp: Grasp, num_edges: int = 8, max_points: int = 200_000) -> float:
    """L-infinity epsilon (each contact's normal force <= 1): exact, slow (analysis only).

    The wrench set is the Minkowski sum of the per-contact pyramids conv({0} U edges_i),
    built contact by contact and pruned to hull vertices whenever full-dimensional. Raises
    ValueError if an intermediate set exceeds ``max_points`` (too many contacts/edges).
    """
    w = primitive_wrenches(grasp, num_edges=num_edges)
    if w.shape[0] < 7 or rank(w) < 6:
        return 0.0
    per = w.reshape(grasp.count, -1, 6)
    pts = np.zeros((1, 6))
    for block in per:
        local = np.vstack([np.zeros((1, 6)), np.unique(block, axis=0)])
        pts = (pts[:, None, :] + local[None, :, :]).reshape(-1, 6)
        pts = np.unique(np.round(pts, 15), axis=0)
        if pts.shape[0] > max_points:
            raise ValueError(
                f"max_points: the Minkowski sum has {pts.shape[0]} points; use fewer contacts "
                "or edges"
            )
        if _full_dimensional(pts):
            try:
                pts = pts[ConvexHull(pts).vertices]
            except QhullError:
                pass
    return _qhull_epsilon(pts)


# --------------------------------------------------------------------------- planar
def planar_primitive_wrenches(
    positions: object,
    normals: object,
    mu: object,
    center: object,
    torque_scale: float | None = None,
    model: str = "point",
) -> np.ndarray:
    """(N, 3) planar wrenches [fx, fy, tau_z / rho] of 2-D contacts (edges n +/- mu t).

    t = n rotated by +90 deg; "frictionless" gives n only. Same conventions as 3-D.
    """
    p = as_vectors(positions, "positions", 2)
    n = unit_normals(normals, 2)
    if n.shape[0] != p.shape[0]:
        raise ValueError("positions and normals must have the same number of rows")
    c = as_point(center, "center", 2)
    model = check_model(model)
    if model == "soft":
        raise ValueError("model 'soft' has no planar meaning (torsion is out of the plane)")
    k = p.shape[0]
    p3 = np.hstack([p, np.zeros((k, 1))])
    rho = torque_scale_for(p3, np.r_[c, 0.0], torque_scale)
    if model == "frictionless":
        f = n[:, None, :]
    else:
        mu_arr = as_per_contact(mu, k, "mu")
        t = np.stack([-n[:, 1], n[:, 0]], axis=1)
        f = np.stack([n + mu_arr[:, None] * t, n - mu_arr[:, None] * t], axis=1)
    r = p - c
    tau = r[:, None, 0] * f[..., 1] - r[:, None, 1] * f[..., 0]
    return np.concatenate([f, tau[..., None] / rho], axis=2).reshape(-1, 3)


def ferrari_canny_planar(positions: object, normals: object, mu: object, center: object,
                         torque_scale: float | None = None, model: str = "point") -> float:
    """Planar Q1 epsilon (3-D hull of [fx, fy, tau_z / rho]); exact cones (2 edges each).

    Antipodal disk grasp: mu / sqrt(mu^2 + 2) (derived in docs/mechanics.md).
    """
    w = planar_primitive_wrenches(positions, normals, mu, center, torque_scale, model)
    return epsilon_from_wrenches(w, method="qhull")


__all__ = [
    "LP_TOL",
    "ORIGIN_TOL",
    "RANK_SAFETY",
    "RANK_TOL",
    "certified_epsilon",
    "hull_kernel",
    "epsilon_from_wrenches",
    "ferrari_canny",
    "ferrari_canny_linf",
    "ferrari_canny_planar",
    "is_force_closure",
    "planar_primitive_wrenches",
    "rank",
    "uncertified_epsilon",
]
