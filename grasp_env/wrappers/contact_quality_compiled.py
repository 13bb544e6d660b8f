"""Compiled (numba) twin of ``ContactQuality.measure_stages``: one step's quality in one call.

Why: the four stages of the reference (the contact read, the residual, the cached mechanics,
the load margin) each cross into compiled code and back, and each crossing boxes arrays
(about 1 us per array returned) and runs Python between the kernels; on the Shadow hand's
grasp that was about a third of what the wrapper added to the step. :func:`measure_pass` runs
the same kernels in the same order without leaving compiled code:
``envs.features.hand_contact_rows`` and ``contact_fields``, ``envs.contact_summary.
contact_metrics``, the mechanics cache test of ``GraspMechanics.evaluate`` (the same key:
touching hand geoms and contact count, then ``grasp_mechanics.within``),
``mechanics.assess_compiled.assess_pass`` and ``mechanics.applied_compiled.applied_margins``.
So every figure is the reference's bit for bit (``tests/test_contact_quality_compiled.py``).
Whatever it cannot decide it reports as a status and ``ContactQuality`` asks the reference
for that part (an empty contact set's mechanics, a kernel answer near a cut, a fallback).
Import lazily (it imports numba): ``ContactQuality`` does.
"""

from __future__ import annotations

import numba
import numpy as np

from grasp_env.envs.contact_summary import contact_metrics
from grasp_env.envs.features import contact_array, contact_fields, hand_contact_rows
from grasp_env.envs.grasp_mechanics import within
from grasp_env.mechanics.applied_compiled import OK as APPLIED_OK
from grasp_env.mechanics.applied_compiled import applied_margins
from grasp_env.mechanics.assess import MIN_CONTACTS_FOR_CLOSURE
from grasp_env.mechanics.assess_compiled import (
    ASSESS_OK,
    EPA_POSITIVE,
    EPA_UNCERTAIN,
    assess_pass,
)
from grasp_env.mechanics.contacts_compiled import POINT, SOFT
from grasp_env.mechanics.grip_compiled import GRIP_FEASIBLE
from grasp_env.wrappers.model_cone import pyramid_axes

__all__ = ["CACHE_SHORT", "EVALUATED", "HIT", "MARGIN_UNSURE", "NEEDS_REFERENCE", "REUSED",
           "VIEWS_STALE", "measure_pass", "numpy_sum"]

#: ``measure_pass``'s mechanics status: the cache answered (the last figures stand) ...
HIT = 0
#: ... evaluated here (epsilon and the grip are the pass's) ...
EVALUATED = 1
#: ... a new contact set (the cache now holds it) whose figures the reference must give
#: (no contact, a kernel answer near ``closure.certified_epsilon``'s cuts or uncertified,
#: any fallback of ``assess_pass``) ...
NEEDS_REFERENCE = 2
#: ... or nothing done: the cache buffers hold fewer rows than this step's contacts.
CACHE_SHORT = 3
#: ... or, ``epsilon_every`` > 1, not asked between evaluations of a lasting grasp.
REUSED = 4
#: ... or nothing done: the kept contact views hold fewer rows than this step's contacts,
#: or MuJoCo's contact array is no longer where they point.
VIEWS_STALE = 5
#: Flag of the load margin: ``applied_margins`` doubted its input (the reference decides).
MARGIN_UNSURE = 1

_MIN_POINT = MIN_CONTACTS_FOR_CLOSURE["point"]
_MIN_SOFT = MIN_CONTACTS_FOR_CLOSURE["soft"]
_NO_TIPS = np.zeros(0, dtype=np.int64)

_I32, _I64, _F64 = numba.types.int32, numba.types.int64, numba.types.float64
_B = numba.types.boolean
_RO_I2, _RO_I1 = contact_array(_I32, 2), contact_array(_I32, 1)
_RO_F2, _RO_F1 = contact_array(_F64, 2), contact_array(_F64, 1)
_RO_L1, _RO_B1 = contact_array(_I64, 1), contact_array(_B, 1)
_I1, _L1, _F1, _F2 = _I32[::1], _I64[::1], _F64[::1], _F64[:, ::1]
_SIGNATURE = (
    # this step's contacts (its dim field, efc_force), the kept contact views (any layout:
    # see features.contact_array) and the scene
    _RO_I1, _RO_F1, _RO_I2, _RO_I1, _RO_I1, _RO_I1, _RO_F2, _RO_F2, _RO_F2, _RO_B1, _RO_L1, _B,
    _B,
    _F2, _F2, _F2, _I64, _F64, _F1, _F64, _L1,
    # epsilon_every's state, the cache (geoms, state, points, normals) and its tolerances
    _L1, _L1, _L1, _F2, _F2, _F64, _F64,
    # the edges, the load and the epsilon kernel's workspace
    _F1, _F1, _F1, _I32[:, ::1], _F2, _L1, _F1, _I1, _I32[:, ::1], _L1, _F2,
    _B[::1], _F1, _L1,
    # the statics of a hand without tendons (NoTendonStatics.kernel_inputs)
    _L1, _L1, _L1, _L1, _F2, _F2, _F1, _L1, _F1, _F1, _F1,
)


@numba.njit(_L1(_L1, _I64), cache=True, nogil=True)
def _sorted_unique(values, k):
    """The distinct values of ``values[:k]`` in increasing order (``ContactSet.signature``)."""
    out = np.empty(k, dtype=np.int64)
    n = 0
    for i in range(k):
        x = values[i]
        j = n
        while j > 0 and out[j - 1] > x:
            j -= 1
        if j > 0 and out[j - 1] == x:
            continue
        for t in range(n, j, -1):
            out[t] = out[t - 1]
        out[j] = x
        n += 1
    return out[:n]


@numba.njit(_F64(_F1, _I64, _I64), cache=True, nogil=True)
def _pairwise_sum(a, start, n):
    """numpy's float64 sum of ``a[start:start + n]`` bit for bit (its pairwise summation:
    below 8 terms in order, up to 128 in 8 running sums, above that halves at a multiple of
    8), so the least grip's total is the reference's ``normal.sum()`` without a numpy call."""
    if n < 8:
        res = 0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
        r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
        i = 8
        while i < n - n % 8:
            j = start + i
            r0 += a[j]
            r1 += a[j + 1]
            r2 += a[j + 2]
            r3 += a[j + 3]
            r4 += a[j + 4]
            r5 += a[j + 5]
            r6 += a[j + 6]
            r7 += a[j + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[start + i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return _pairwise_sum(a, start, half) + _pairwise_sum(a, start + half, n - half)


@numba.njit(_F64(_F1), cache=True, nogil=True)
def numpy_sum(a):
    """``float(a.sum())`` of a contiguous float64 array, bit for bit (numpy adds the pairwise
    sum to its identity 0.0)."""
    return 0.0 + _pairwise_sum(a, 0, a.shape[0])


@numba.njit(_SIGNATURE, cache=True, nogil=True)
def measure_pass(dim_now, efc_force, geom, exclude, efc_address, dim, frame, friction, pos,
                 obj_mask, hand_geom, pyramidal, own_pyramid, xipos, xmat, xpos, body, mass,
                 gravity, length, geom_body, reuse, cache_geoms, cache_state, cache_p, cache_n,
                 pos_tol, normal_tol, ca, sa, load, fi, ff, fmark, hk, hv, lists, table, resid,
                 isvert, out_f, out_i, chain_adr, chain_num, chain_jnt, chain_row, xaxis, xanchor,
                 qpos, qpos_ids, stiffness, spring_ref, tau):
    """One step of ``ContactQuality.measure_stages`` on the raw MuJoCo arrays.

    ``dim_now`` is this step's ``data.contact.dim`` (its length is the contact count) and
    ``efc_force`` this step's ``data.efc_force``; ``geom`` ... ``pos`` are ``data.contact``
    fields kept from an earlier step of the same MjData (MuJoCo's contact array stays in
    place, only its count changes): they are read up to this step's count, and only when
    they hold that many rows and ``dim`` starts where ``dim_now`` does (else
    :data:`VIEWS_STALE`: the caller reads the fields again). Why: each field read builds a
    numpy view, a few microseconds of a step.

    ``reuse`` = [``epsilon_every``, steps since the last evaluation, whether it had the
    contacts force closure needs (0/1)]: ``ContactQuality.grasp``'s reuse rule, kept here.
    ``own_pyramid``: epsilon and the least grip in each contact's own pyramid
    (``model_cone.pyramid_axes``, ``ContactQuality.own_pyramid``), else in the circle of
    ``ca``/``sa``.
    ``cache_state`` = [holds a set (0/1), contact count, distinct hand geoms]; with
    ``cache_geoms``, ``cache_p`` and ``cache_n`` (rows >= the contacts) it is the mechanics
    cache, updated here as ``GraspMechanics.evaluate`` updates its own. ``load`` is the
    weight's wrench (6,). Returns ``(mechanics status, contact count, residual, epsilon,
    grip feasible, the least grip's total normal force, load-margin flag, load margin)``:
    the status one of :data:`HIT`, :data:`EVALUATED`, :data:`NEEDS_REFERENCE`,
    :data:`CACHE_SHORT`, :data:`REUSED`, :data:`VIEWS_STALE`; epsilon and the grip only with
    EVALUATED (the total is :func:`numpy_sum` of the least grip's normal forces, the
    reference's ``normal.sum()``, and inf where the grip is infeasible); the flag 0 or
    :data:`MARGIN_UNSURE`.
    """
    ncon = dim_now.shape[0]
    if ncon > dim.shape[0] or (ncon > 0 and dim_now.ctypes.data != dim.ctypes.data):
        return VIEWS_STALE, 0, 0.0, 0.0, False, 0.0, 0, 0.0
    geom, exclude, efc_address = geom[:ncon], exclude[:ncon], efc_address[:ncon]
    dim, frame, friction, pos = dim_now, frame[:ncon], friction[:ncon], pos[:ncon]
    rows = hand_contact_rows(geom, exclude, efc_address, obj_mask, hand_geom)
    (positions, normals, mu, torsion, condim, forces, normal_forces, fingers,
     hand_geoms) = contact_fields(rows, geom, efc_address, dim, frame, friction, pos,
                                  efc_force, obj_mask, hand_geom, pyramidal)
    k = positions.shape[0]
    if k > cache_p.shape[0]:
        return CACHE_SHORT, k, 0.0, 0.0, False, 0.0, 0, 0.0
    residual, _, _, p_local, n_local = contact_metrics(
        positions, forces, normals, fingers, 1, xipos, xmat, xpos, body, mass, gravity, length,
        xpos, _NO_TIPS, 0.0, 0.0)
    weight = load[:3]
    flag, margin, _ = applied_margins(normals, mu, forces, weight)
    if flag != APPLIED_OK:
        flag = MARGIN_UNSURE
    soft = False
    for i in range(k):
        if condim[i] >= 4:
            soft = True
    if reuse[0] > 1:  # epsilon_every: the last figures stand within a lasting grasp
        grasping = k >= (_MIN_SOFT if soft else _MIN_POINT)
        reuse[1] += 1
        if reuse[1] < reuse[0] and grasping and reuse[2] == 1:
            return REUSED, k, residual, 0.0, False, 0.0, flag, margin
        reuse[1] = 0
        reuse[2] = 1 if grasping else 0
    # the mechanics cache (GraspMechanics.evaluate): same touching geoms and count, and
    # every contact within the tolerances of the cached set's
    key = _sorted_unique(hand_geoms, k)
    nkey = key.shape[0]
    same = cache_state[0] == 1 and cache_state[1] == k and cache_state[2] == nkey
    if same:
        for i in range(nkey):
            if cache_geoms[i] != key[i]:
                same = False
                break
    if same and within(p_local, cache_p[:k], pos_tol, n_local, cache_n[:k], normal_tol):
        return HIT, k, residual, 0.0, False, 0.0, flag, margin
    cache_state[0], cache_state[1], cache_state[2] = 1, k, nkey
    cache_geoms[:nkey] = key
    cache_p[:k] = p_local
    cache_n[:k] = n_local
    if k == 0:
        return NEEDS_REFERENCE, k, residual, 0.0, False, 0.0, flag, margin
    model = SOFT if soft else POINT
    need_eps = k >= (_MIN_SOFT if soft else _MIN_POINT)
    bodies = np.empty(k, dtype=np.int64)
    for i in range(k):
        bodies[i] = geom_body[hand_geoms[i]]
    if own_pyramid:
        axes = pyramid_axes(rows, geom, dim, frame, friction, obj_mask)
        status, _, eps_status, grip_status, _, normal, _, _, clears = assess_pass(
            positions, normals, xipos[body], mu, torsion, model, length, ca, sa, need_eps,
            load, fi, ff, fmark, hk, hv, lists, table, resid, isvert, out_f,
            out_i, bodies, chain_adr, chain_num, chain_jnt, chain_row, xaxis, xanchor, qpos,
            qpos_ids, stiffness, spring_ref, tau, axes)
    else:
        status, _, eps_status, grip_status, _, normal, _, _, clears = assess_pass(
            positions, normals, xipos[body], mu, torsion, model, length, ca, sa, need_eps,
            load, fi, ff, fmark, hk, hv, lists, table, resid, isvert, out_f,
            out_i, bodies, chain_adr, chain_num, chain_jnt, chain_row, xaxis, xanchor, qpos,
            qpos_ids, stiffness, spring_ref, tau)
    if status != ASSESS_OK or eps_status == EPA_UNCERTAIN \
            or (eps_status == EPA_POSITIVE and not clears):
        return NEEDS_REFERENCE, k, residual, 0.0, False, 0.0, flag, margin
    epsilon = out_f[0] if eps_status == EPA_POSITIVE else 0.0  # EPA_ZERO, or too few contacts
    feasible = grip_status == GRIP_FEASIBLE
    total = numpy_sum(normal) if feasible else np.inf
    return EVALUATED, k, residual, epsilon, feasible, total, flag, margin
