"""Compiled per-step kernels of the grasp envs (observation assembly, contact metrics).

Each is a numba twin of a readable numpy reference (``features`` functions; the
observation's is written out in the test), tested equal in ``tests/test_env_kernels.py``;
they exist because ~30 small numpy calls per step cost more than the mechanics they feed.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["action_tensions", "clipped_float32", "contact_array", "contact_metrics",
           "fill_lift_extra",
           "fill_observation", "instability", "lift_action", "pair_contact_count", "within"]


@numba.njit(cache=True)
def contact_metrics(positions, forces, normals, fingers, n_fingers, xipos, xmat, xpos, body,
                    mass, gravity, length, site_xpos, tip_sites, half_width, half_height):
    """Per-step contact quantities in one pass.

    Returns (residual, fingers_in_contact, approach_gap (n_tips,), p_loc (k, 3),
    n_loc (k, 3)): the equilibrium residual of ``features.equilibrium_residual`` for the
    hand forces + gravity about the object ``body``'s com (``xipos``); the number of distinct
    fingers (< n_fingers); each fingertip's (``site_xpos[tip_sites]``) distance (m) to the
    object's bounding cylinder (axis = the body's z axis through its ``xpos``); contact
    points/normals in the object frame (for the cache).
    """
    com = xipos[body]
    rot = xmat[body].reshape(3, 3)
    body_pos = xpos[body]
    k = positions.shape[0]
    fx, fy, fz = mass * gravity[0], mass * gravity[1], mass * gravity[2]
    mx = my = mz = 0.0
    p_loc = np.empty((k, 3))
    n_loc = np.empty((k, 3))
    seen = np.zeros(n_fingers + 1, dtype=np.bool_)
    count = 0
    for i in range(k):
        rx = positions[i, 0] - com[0]
        ry = positions[i, 1] - com[1]
        rz = positions[i, 2] - com[2]
        f0, f1, f2 = forces[i, 0], forces[i, 1], forces[i, 2]
        fx += f0
        fy += f1
        fz += f2
        mx += ry * f2 - rz * f1
        my += rz * f0 - rx * f2
        mz += rx * f1 - ry * f0
        for q in range(3):
            p_loc[i, q] = rx * rot[0, q] + ry * rot[1, q] + rz * rot[2, q]
            n_loc[i, q] = (normals[i, 0] * rot[0, q] + normals[i, 1] * rot[1, q]
                           + normals[i, 2] * rot[2, q])
        f = fingers[i]
        if 0 <= f < n_fingers and not seen[f]:
            seen[f] = True
            count += 1
    g = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    residual = math.sqrt(fx * fx + fy * fy + fz * fz
                         + (mx * mx + my * my + mz * mz) / (length * length)) / (mass * g)
    nt = tip_sites.shape[0]
    gap = np.empty(nt)
    ax, ay, az = rot[0, 2], rot[1, 2], rot[2, 2]
    for t in range(nt):
        s = tip_sites[t]
        dx = site_xpos[s, 0] - body_pos[0]
        dy = site_xpos[s, 1] - body_pos[1]
        dz = site_xpos[s, 2] - body_pos[2]
        along = dx * ax + dy * ay + dz * az
        ex, ey, ez = dx - along * ax, dy - along * ay, dz - along * az
        radial = math.sqrt(ex * ex + ey * ey + ez * ez)
        a = max(radial - half_width, 0.0)
        b = max(abs(along) - half_height, 0.0)
        gap[t] = math.sqrt(a * a + b * b)
    return residual, count, gap, p_loc, n_loc


@numba.njit(cache=True)
def _gather(buf, j, src, idx):
    """``buf[j:j + n] = src[idx]``; returns the index after the block."""
    for i in range(idx.shape[0]):
        buf[j + i] = src[idx[i]]
    return j + idx.shape[0]


@numba.njit(cache=True)
def _copy(buf, j, src):
    """``buf[j:j + n] = src``; returns the index after the block."""
    for i in range(src.shape[0]):
        buf[j + i] = src[i]
    return j + src.shape[0]


@numba.njit(cache=True)
def fill_observation(buf, qpos, qvel, hand_qpos, hand_dof, ten_length, tendons, tension_frac,
                     site_xpos, tip_sites, xpos, xmat, xquat, palm, obj, obj_dof,
                     sensordata, touch_adr, phase, time, dims):
    """Write the observation (layout of ``observation.observation_layout``) into ``buf``.

    Object velocities come from the free joint's qvel (linear: world frame at the body
    origin; angular: body frame), rotated into the palm frame.
    """
    j = _gather(buf, 0, qpos, hand_qpos)
    j = _gather(buf, j, qvel, hand_dof)
    j = _gather(buf, j, ten_length, tendons)
    j = _copy(buf, j, tension_frac)
    rp = xmat[palm].reshape(3, 3)
    pp = xpos[palm]
    for s in range(tip_sites.shape[0]):
        for q in range(3):
            buf[j] = ((site_xpos[tip_sites[s], 0] - pp[0]) * rp[0, q]
                      + (site_xpos[tip_sites[s], 1] - pp[1]) * rp[1, q]
                      + (site_xpos[tip_sites[s], 2] - pp[2]) * rp[2, q])
            j += 1
    for q in range(3):
        buf[j] = ((xpos[obj, 0] - pp[0]) * rp[0, q] + (xpos[obj, 1] - pp[1]) * rp[1, q]
                  + (xpos[obj, 2] - pp[2]) * rp[2, q])
        j += 1
    # q_rel = conj(q_palm) * q_obj, w >= 0
    aw, ax, ay, az = xquat[palm, 0], -xquat[palm, 1], -xquat[palm, 2], -xquat[palm, 3]
    bw, bx, by, bz = xquat[obj, 0], xquat[obj, 1], xquat[obj, 2], xquat[obj, 3]
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    s = -1.0 if w < 0.0 else 1.0
    buf[j] = s * w
    buf[j + 1] = s * x
    buf[j + 2] = s * y
    buf[j + 3] = s * z
    j += 4
    for q in range(3):  # linear velocity (world) -> palm axes
        buf[j] = (qvel[obj_dof] * rp[0, q] + qvel[obj_dof + 1] * rp[1, q]
                  + qvel[obj_dof + 2] * rp[2, q])
        j += 1
    ro = xmat[obj].reshape(3, 3)
    wx = ro[0, 0] * qvel[obj_dof + 3] + ro[0, 1] * qvel[obj_dof + 4] + ro[0, 2] * qvel[obj_dof + 5]
    wy = ro[1, 0] * qvel[obj_dof + 3] + ro[1, 1] * qvel[obj_dof + 4] + ro[1, 2] * qvel[obj_dof + 5]
    wz = ro[2, 0] * qvel[obj_dof + 3] + ro[2, 1] * qvel[obj_dof + 4] + ro[2, 2] * qvel[obj_dof + 5]
    for q in range(3):  # angular velocity: body -> world -> palm axes
        buf[j] = wx * rp[0, q] + wy * rp[1, q] + wz * rp[2, q]
        j += 1
    for i in range(touch_adr.shape[0]):
        buf[j] = sensordata[touch_adr[i]]
        j += 1
    buf[j] = phase
    buf[j + 1] = time
    buf[j + 2] = dims[0]
    buf[j + 3] = dims[1]
    return j + 4


@numba.njit(cache=True)
def _unit_clip(a):
    """``np.clip(a, -1, 1)`` of one finite command (-0.0 stays -0.0)."""
    if a < -1.0:
        return -1.0
    if a > 1.0:
        return 1.0
    return a


@numba.njit(cache=True)
def action_tensions(action, t_max):
    """(non-finite count, tensions): ``0.5 * (clip(action, -1, 1) + 1) * t_max`` element by
    element, as numpy evaluates it (the env's ``_tensions``); the count > 0 means the caller
    must raise (the tensions are then meaningless)."""
    n = action.shape[0]
    out = np.empty(n)
    bad = 0
    for i in range(n):
        a = action[i]
        if not math.isfinite(a):
            bad += 1
            continue
        out[i] = 0.5 * (_unit_clip(a) + 1.0) * t_max[i]
    return bad, out


@numba.njit(cache=True)
def lift_action(action, n_wrist, target, wrist_step, lo, hi, t_max):
    """(non-finite count, wrist target, tensions) of a lift action, element by element as
    numpy evaluates the reference (``envs.actions``): ``a = clip(action, -1, 1)``, target
    ``clip(target + a[:n_wrist] * wrist_step, lo, hi)``, tensions ``0.5 * (a[n_wrist:] + 1)
    * t_max``; the count > 0 means the caller must raise (the outputs are then meaningless)."""
    new_target = np.empty(n_wrist)
    tension = np.empty(action.shape[0] - n_wrist)
    bad = 0
    for i in range(action.shape[0]):
        a = action[i]
        if not math.isfinite(a):
            bad += 1
            continue
        a = _unit_clip(a)
        if i < n_wrist:
            x = target[i] + a * wrist_step[i]
            if x < lo[i]:  # np.clip = minimum(maximum(x, lo), hi)
                x = lo[i]
            if x > hi[i]:
                x = hi[i]
            new_target[i] = x
        else:
            tension[i - n_wrist] = 0.5 * (a + 1.0) * t_max[i - n_wrist]
    return bad, new_target, tension


def contact_array(dtype: numba.types.Type, ndim: int) -> numba.types.Array:
    """The argument type of a kernel over MuJoCo's contact fields: any layout, read-only.

    Why: ``data.contact`` fields are strided views, C-contiguous only when ``ncon == 1``, so
    a lazily typed kernel compiles a second variant mid-episode the first time a step has
    exactly one contact (which the warm-up cannot provoke on every id). Kernels taking
    contact fields declare their signature with this type: every layout and writability
    converts to it, so one compiled variant serves all."""
    return numba.types.Array(dtype, ndim, "A", readonly=True)


_I32, _I64, _F64, _BOOL = (numba.types.int32, numba.types.int64, numba.types.float64,
                           numba.types.boolean)


@numba.njit(_I64(contact_array(_I32, 2), contact_array(_I32, 1), contact_array(_I32, 1), _I64,
                 contact_array(_BOOL, 1)), cache=True)
def pair_contact_count(geom, exclude, efc_address, other, obj_mask):
    """Active contacts (not excluded, with constraint rows) between geom ``other`` and any
    geom in ``obj_mask`` (``features.geom_object_contacts``)."""
    n = 0
    for i in range(geom.shape[0]):
        if exclude[i] != 0 or efc_address[i] < 0:
            continue
        g1, g2 = geom[i, 0], geom[i, 1]
        if (g1 == other and obj_mask[g2]) or (g2 == other and obj_mask[g1]):
            n += 1
    return n


@numba.njit(cache=True)
def fill_lift_extra(buf, start, qpos, wrist_qpos, qvel, wrist_dof, target, xpos, xquat, body,
                    rise):
    """Write the lift observation's extra blocks (``lift_observation._EXTRA``) into ``buf``
    from index ``start``: wrist qpos, qvel and target, the object's frame origin and
    quaternion (w >= 0), its rise."""
    j = _gather(buf, start, qpos, wrist_qpos)
    j = _gather(buf, j, qvel, wrist_dof)
    j = _copy(buf, j, target)
    for q in range(3):
        buf[j] = xpos[body, q]
        j += 1
    s = 1.0 if xquat[body, 0] >= 0.0 else -1.0
    for q in range(4):
        buf[j] = s * xquat[body, q]
        j += 1
    buf[j] = rise
    return j + 1


@numba.njit(cache=True)
def instability(numbers, idx, before, qpos, qvel):
    """True if a warning count ``numbers[idx[i]]`` moved from ``before[i]`` or the state is
    not finite: a NaN/inf entry, or a sum of squares that overflows (``features.
    sim_is_unstable``'s test, where ``q @ q`` is not finite)."""
    for i in range(idx.shape[0]):
        if numbers[idx[i]] != before[i]:
            return True
    for q in (qpos, qvel):
        s = 0.0
        for i in range(q.shape[0]):
            s += q[i] * q[i]
        if not math.isfinite(s):
            return True
    return False


@numba.njit(cache=True)
def clipped_float32(buf, bound):
    """``np.clip(nan_to_num(buf), -bound, bound).astype(float32)`` (NaN -> 0, +-inf -> +-bound),
    a new array; the observation's last step."""
    out = np.empty(buf.shape[0], np.float32)
    for i in range(buf.shape[0]):
        x = buf[i]
        if x != x:
            x = 0.0
        elif x < -bound:
            x = -bound
        elif x > bound:
            x = bound
        out[i] = x
    return out


@numba.njit(cache=True)
def within(a, b, tol_a, c, d, tol_c):
    """``np.abs(a - b).max(initial=0.0) <= tol_a and np.abs(c - d).max(initial=0.0) <= tol_c``
    over same-shape 2-D arrays (False on NaN; empty arrays compare 0.0): the mechanics cache
    test in one pass."""
    if not (0.0 <= tol_a and 0.0 <= tol_c):  # the initial 0.0 of the max
        return False
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not abs(a[i, j] - b[i, j]) <= tol_a:
                return False
    for i in range(c.shape[0]):
        for j in range(c.shape[1]):
            if not abs(c[i, j] - d[i, j]) <= tol_c:
                return False
    return True
