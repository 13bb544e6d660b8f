"""Compiled (numba) twins of the numpy mechanics: the ``backend="compiled"`` side of the switch.

Import lazily (it imports numba); ``grasp_env.mechanics.backend`` documents the switch. Each
function here has a numpy reference and a test that keeps the pair equal:

=============================  ==============================================  ==============
kernel                         numpy reference                                 equality
=============================  ==============================================  ==============
``checked_grasp``              ``grasp.Grasp`` validation (``unit_normals``,   bitwise
                               ``torque_scale_for``)
``primitive_wrenches``         ``contacts.primitive_wrenches``                 bitwise
``min_grip``                   ``grip.min_grip_forces`` (HiGHS)                objective 1e-6
``hinge_contact_torques``      ``statics.contacts_joint_torques`` (mj_jac)     1e-12
``assess_pass``                ``assess.assess`` (compiled backend): the       bitwise
                               kernels above + the EPA search in one call
=============================  ==============================================  ==============

Bitwise: the arithmetic is numpy's, operation for operation (rows scaled by a power of two
before normalising, ``(x*x + y*y) + z*z`` sums as ``grasp.squared_norms`` adds them, true
divisions, the same tangent-basis rule, the edge trig values computed by numpy). Why compiled:
validating and building a small grasp in numpy costs ~40 us, the HiGHS LP ~1.5 ms, the mj_jac
statics ~300 us; the env evaluates them every step. ``cache=True`` everywhere.

Functions that validate report any doubt as a status instead of raising; the caller then runs
the numpy route, which raises the documented ``ValueError``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from grasp_env.mechanics._fast_epa import ST_POSITIVE as EPA_POSITIVE
from grasp_env.mechanics._fast_epa import ST_UNCERTAIN as EPA_UNCERTAIN
from grasp_env.mechanics._fast_epa import ST_ZERO as EPA_ZERO
from grasp_env.mechanics._fast_epa import epa_kernel

OK = 0
FAILED = 1
FRICTIONLESS, POINT, SOFT = 0, 1, 2
MODEL_CODES = {"frictionless": FRICTIONLESS, "point": POINT, "soft": SOFT}

GRIP_FEASIBLE, GRIP_INFEASIBLE, GRIP_OVERFLOW = 0, 2, 3  # 2: scipy's "infeasible" code
LP_TOL = 1e-9
"""Simplex pivot and reduced-cost tolerance."""
LP_MAX_ITER = 500
"""Pivots per simplex phase (Dantzig for the first half, then Bland's rule)."""


# --------------------------------------------------------------------------- grasp checks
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


# --------------------------------------------------------------------------- cones
@njit(cache=True, nogil=True, inline="always")
def tangent_frame(nx, ny, nz):
    """(t1, t2) of a unit normal: t1 = least-aligned world axis (first of ties) minus its
    normal part, normalised; t2 = n x t1 (``contacts.tangent_basis``)."""
    ax, ay, az = abs(nx), abs(ny), abs(nz)
    a = 0
    amin = ax
    if ay < amin:
        a, amin = 1, ay
    if az < amin:
        a = 2
    na = nx if a == 0 else (ny if a == 1 else nz)
    t1x, t1y, t1z = -na * nx, -na * ny, -na * nz
    if a == 0:
        t1x = t1x + 1.0
    elif a == 1:
        t1y = t1y + 1.0
    else:
        t1z = t1z + 1.0
    tt = math.sqrt((t1x * t1x + t1y * t1y) + t1z * t1z)
    t1x, t1y, t1z = t1x / tt, t1y / tt, t1z / tt
    return t1x, t1y, t1z, ny * t1z - nz * t1y, nz * t1x - nx * t1z, nx * t1y - ny * t1x


@njit(cache=True, nogil=True, inline="always")
def _put_wrench(w, row, fx, fy, fz, rx, ry, rz, tx, ty, tz, rho):
    """w[row] = [f, ((p - c) x f + t) / rho]."""
    w[row, 0], w[row, 1], w[row, 2] = fx, fy, fz
    w[row, 3] = ((ry * fz - rz * fy) + tx) / rho
    w[row, 4] = ((rz * fx - rx * fz) + ty) / rho
    w[row, 5] = ((rx * fy - ry * fx) + tz) / rho


@njit(cache=True, nogil=True, inline="always")
def _put_force_wrench(w, row, fx, fy, fz, rx, ry, rz, rho):
    """w[row] = [f, (p - c) x f / rho] (no pure moment: one rounding fewer than _put_wrench)."""
    w[row, 0], w[row, 1], w[row, 2] = fx, fy, fz
    w[row, 3] = (ry * fz - rz * fy) / rho
    w[row, 4] = (rz * fx - rx * fz) / rho
    w[row, 5] = (rx * fy - ry * fx) / rho


@njit(cache=True, nogil=True)
def primitive_wrenches(p, un, c, mu, tor, ca, sa, model, rho):
    """(status, wrenches (N, 6)) of a validated grasp (unit normals ``un``, rho > 0).

    ``model``: FRICTIONLESS, POINT or SOFT; ``ca``/``sa``: cos/sin of the edge angles.
    FAILED when a wrench overflows float64.
    """
    k = p.shape[0]
    m = ca.shape[0]
    per = 1 if model == FRICTIONLESS else (m if model == POINT else m + 2)
    w = np.empty((k * per, 6))
    for i in range(k):
        nx, ny, nz = un[i, 0], un[i, 1], un[i, 2]
        rx, ry, rz = p[i, 0] - c[0], p[i, 1] - c[1], p[i, 2] - c[2]
        row = i * per
        if model == FRICTIONLESS:
            _put_force_wrench(w, row, nx, ny, nz, rx, ry, rz, rho)
            continue
        t1x, t1y, t1z, t2x, t2y, t2z = tangent_frame(nx, ny, nz)
        for j in range(m):
            cj, sj = ca[j], sa[j]
            _put_force_wrench(w, row + j, nx + mu[i] * (cj * t1x + sj * t2x),
                              ny + mu[i] * (cj * t1y + sj * t2y),
                              nz + mu[i] * (cj * t1z + sj * t2z), rx, ry, rz, rho)
        if model == SOFT:
            g = tor[i]
            _put_wrench(w, row + m, nx, ny, nz, rx, ry, rz, g * nx, g * ny, g * nz, rho)
            _put_wrench(w, row + m + 1, nx, ny, nz, rx, ry, rz, -(g * nx), -(g * ny), -(g * nz),
                        rho)
    for i in range(k * per):
        for j in range(3, 6):
            if not math.isfinite(w[i, j]):
                return FAILED, w
    return OK, w


# --------------------------------------------------------------------------- grip LP
@njit(cache=True, nogil=True)
def _pivot(t, basis, r, c):
    t[r] /= t[r, c]
    for i in range(t.shape[0]):
        if i != r and t[i, c] != 0.0:
            t[i] -= t[i, c] * t[r]
    basis[r] = c


@njit(cache=True, nogil=True, inline="always")
def _entering(t, ncols, bland):
    """Column with a negative reduced cost: the most negative (Dantzig) or the first (Bland)."""
    m = t.shape[0] - 1
    c = -1
    best = -LP_TOL
    for j in range(ncols):
        if t[m, j] < best:
            c = j
            if bland:
                break
            best = t[m, j]
    return c


@njit(cache=True, nogil=True, inline="always")
def _leaving(t, basis, c):
    """Row of the ratio test (ties within 1e-12 -> lowest basic column), -1 if unbounded."""
    m = t.shape[0] - 1
    rhs = t.shape[1] - 1
    r = -1
    best = np.inf
    for i in range(m):
        if t[i, c] > LP_TOL:
            ratio = t[i, rhs] / t[i, c]
            if ratio < best - 1e-12 or (abs(ratio - best) <= 1e-12 and r >= 0
                                        and basis[i] < basis[r]):
                best = ratio
                r = i
    return r


@njit(cache=True, nogil=True)
def _simplex(t, basis, ncols):
    """Minimise the last-row objective of tableau ``t`` over columns < ncols.

    Dantzig pivoting for the first half of LP_MAX_ITER, then Bland's rule, which cannot
    cycle on degenerate vertices. False when it does not converge.
    """
    for it in range(LP_MAX_ITER):
        c = _entering(t, ncols, it >= LP_MAX_ITER // 2)
        if c < 0:
            return True
        r = _leaving(t, basis, c)
        if r < 0:
            return False  # unbounded (cannot happen: objective >= 0)
        _pivot(t, basis, r, c)
    return False


@njit(cache=True, nogil=True)
def _solve(a, b):
    """min 1.x s.t. a x = b, x >= 0, for a (m, n): two-phase dense simplex; (feasible, x)."""
    m, n = a.shape
    t = np.zeros((m + 1, n + m + 1))
    basis = np.empty(m, dtype=np.int64)
    for i in range(m):
        s = 1.0 if b[i] >= 0 else -1.0
        t[i, :n] = s * a[i]
        t[i, n + i] = 1.0
        t[i, -1] = s * b[i]
        basis[i] = n + i
    # phase 1: minimise the sum of artificials (objective row = -sum of constraint rows)
    for i in range(m):
        t[m] -= t[i]
    for i in range(m):
        t[m, n + i] = 0.0
    if not _simplex(t, basis, n + m):
        return False, np.zeros(n)
    scale = 1.0
    for i in range(m):
        scale = max(scale, abs(b[i]))
    if -t[m, -1] > 1e-9 * scale:
        return False, np.zeros(n)
    # drive artificials out of the basis where possible
    for i in range(m):
        if basis[i] >= n:
            for j in range(n):
                if abs(t[i, j]) > 1e-9:
                    _pivot(t, basis, i, j)
                    break
    # phase 2: objective sum(x) in the current basis; artificials (cost 0) never re-enter
    t[m] = 0.0
    t[m, :n] = 1.0
    for i in range(m):
        if basis[i] < n:
            t[m] -= t[i]
    if not _simplex(t, basis, n):
        return False, np.zeros(n)
    x = np.zeros(n)
    for i in range(m):
        if basis[i] < n:
            x[basis[i]] = t[i, -1]
    return True, x


@njit(cache=True, nogil=True)
def min_grip(p, un, c, mu, ext, ca, sa):
    """(status, edge weights (k, m), normal forces (k,), forces (k, 3)) of the min-grip LP.

    status: GRIP_FEASIBLE, GRIP_INFEASIBLE (no balancing forces, or no convergence) or
    GRIP_OVERFLOW (a wrench overflows float64: the caller raises).

    minimise sum(l) s.t. sum_ij l_ij [e_ij; (p_i - c) x e_ij] = -ext, l >= 0, with the
    point-contact cone edges e_ij of :func:`primitive_wrenches`. The torque rows are divided by
    the largest lever arm (1 if 0), which leaves the optimum unchanged but balances the
    tableau. k >= 1.
    """
    k = p.shape[0]
    m = ca.shape[0]
    rho2 = 0.0
    for i in range(k):
        rx, ry, rz = p[i, 0] - c[0], p[i, 1] - c[1], p[i, 2] - c[2]
        rho2 = max(rho2, (rx * rx + ry * ry) + rz * rz)
    rho = math.sqrt(rho2) if rho2 > 0.0 else 1.0
    status, w = primitive_wrenches(p, un, c, mu, mu, ca, sa, POINT, rho)
    if status != OK:
        return GRIP_OVERFLOW, np.zeros((k, m)), np.zeros(k), np.zeros((k, 3))
    b = np.empty(6)
    for q in range(3):
        b[q] = -ext[q]
        b[q + 3] = -ext[q + 3] / rho
    ok, lam = _solve(np.ascontiguousarray(w.T), b)
    normal = np.zeros(k)
    forces = np.zeros((k, 3))
    if ok:
        for i in range(k):
            for j in range(m):
                x = lam[i * m + j]
                normal[i] += x
                for q in range(3):
                    forces[i, q] += x * w[i * m + j, q]
    return GRIP_FEASIBLE if ok else GRIP_INFEASIBLE, lam.reshape(k, m), normal, forces


# --------------------------------------------------------------------------- statics
@njit(cache=True, nogil=True)
def hinge_contact_torques(bodies, points, forces, chain_adr, chain_num, chain_jnt, chain_row,
                          xaxis, xanchor, out):
    """out[row] = sum_i a_j . ((p_i - x_j) x f_i) over the hinges j on each body's chain.

    ``J_p(p)^T f`` of a hinge-only chain: hinge j with world axis a_j (``data.xaxis``) through
    x_j (``data.xanchor``) feels the moment of f about its axis.
    """
    out[:] = 0.0
    for i in range(bodies.shape[0]):
        b = bodies[i]
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        fx, fy, fz = forces[i, 0], forces[i, 1], forces[i, 2]
        for s in range(chain_adr[b], chain_adr[b] + chain_num[b]):
            j = chain_jnt[s]
            rx, ry, rz = px - xanchor[j, 0], py - xanchor[j, 1], pz - xanchor[j, 2]
            mx = ry * fz - rz * fy
            my = rz * fx - rx * fz
            mz = rx * fy - ry * fx
            out[chain_row[s]] += xaxis[j, 0] * mx + xaxis[j, 1] * my + xaxis[j, 2] * mz


# --------------------------------------------------------------------------- one assessment
ASSESS_OK, ASSESS_FALLBACK = 0, 1
"""``assess_pass`` status: done, or a case for the Python route (which raises or retries)."""
EPS_SKIPPED = -1
"""``assess_pass``'s epsilon status when epsilon was not asked for (too few contacts)."""


@njit(cache=True, nogil=True)
def assess_pass(p, n, c, mu_a, tor_a, model, rho_in, ca, sa, need_eps, ext,
                fi, ff, fmark, hk, hv, lists, tkey, tval, tstamp, resid, isvert, out_f, out_i,
                bodies, chain_adr, chain_num, chain_jnt, chain_row, xaxis, xanchor, qpos,
                qpos_ids, stiffness, spring_ref, tau):
    """The compiled steps of ``assess.assess`` on raw contact arrays, in one call.

    The same kernels in the same order as the Python route (``checked_grasp`` for the Grasp,
    ``primitive_wrenches`` + the EPA search of ``_fast_epa`` for epsilon, ``min_grip``,
    ``hinge_contact_torques`` minus the spring torques for the tendon statics' right-hand
    side); only the Python between them is gone. Returns ``(status, wrenches, eps status,
    grip status, edge weights, normal forces, grip forces, statics torques)``; ``status``
    ASSESS_FALLBACK when the grasp fails its checks, a wrench overflows or the EPA
    workspace is too small: the caller then takes the Python route, which raises the
    documented error or grows the workspace. k >= 1; the EPA workspace is ``fast_hull``'s.
    """
    k = p.shape[0]
    m = ca.shape[0]
    nw = bodies.shape[0]  # = k (typed placeholders below)
    w = np.empty((0, 6))
    lam = np.empty((0, m))
    normal = np.empty(0)
    forces = np.empty((0, 3))
    b = np.empty(0)
    status, un, mu, tor, rho = checked_grasp(p, n, c, 0.0, mu_a, 0.0, tor_a, rho_in)
    if status != OK or nw != k:
        return ASSESS_FALLBACK, w, EPS_SKIPPED, 0, lam, normal, forces, b
    eps_status = EPS_SKIPPED
    if need_eps:
        status, w = primitive_wrenches(p, un, c, mu, tor, ca, sa, model, rho)
        if status != OK or w.shape[0] > resid.shape[0]:
            return ASSESS_FALLBACK, w, EPS_SKIPPED, 0, lam, normal, forces, b
        if w.shape[0] >= 7:
            epa_kernel(w, 0, fi, ff, fmark, hk, hv, lists, tkey, tval, tstamp, resid, isvert,
                       out_f, out_i)
            eps_status = out_i[0]
            if eps_status != EPA_POSITIVE and eps_status != EPA_ZERO \
                    and eps_status != EPA_UNCERTAIN:
                return ASSESS_FALLBACK, w, EPS_SKIPPED, 0, lam, normal, forces, b
    grip_status, lam, normal, forces = min_grip(p, un, c, mu, ext, ca, sa)
    if grip_status == GRIP_OVERFLOW:
        return ASSESS_FALLBACK, w, eps_status, grip_status, lam, normal, forces, b
    applied = forces if grip_status == GRIP_FEASIBLE else np.zeros((k, 3))
    hinge_contact_torques(bodies, p, applied, chain_adr, chain_num, chain_jnt, chain_row,
                          xaxis, xanchor, tau)
    b = np.empty(tau.shape[0])
    for r in range(tau.shape[0]):
        b[r] = tau[r] - (-stiffness[r]) * (qpos[qpos_ids[r]] - spring_ref[r])
    return ASSESS_OK, w, eps_status, grip_status, lam, normal, forces, b
