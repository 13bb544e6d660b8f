"""The step's contact quantities the reward and the mechanics cache need, in one compiled pass.

:func:`contact_summary` reads the hand-object contacts (``features.hand_object_contacts``) and
the object's pose once and returns the wrench residual (``mechanics.residual``: hand forces +
gravity about the com), the distinct fingers in contact, each fingertip's gap to the object's
bounding cylinder and the contact points and normals in the object frame (the mechanics
cache key). ``contact_metrics`` is its compiled kernel; ``tests/test_env_kernels.py`` checks
it against the numpy references on real env states.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numba
import numpy as np

from grasp_env.envs.features import ContactSet, SceneIds
from grasp_env.mechanics.residual_compiled import relative_residual

__all__ = ["ContactMetrics", "contact_metrics", "contact_summary"]


class ContactMetrics(NamedTuple):
    """Per-step contact quantities (see :func:`contact_summary`)."""

    residual: float
    fingers_in_contact: int
    tip_gaps: np.ndarray
    p_local: np.ndarray
    n_local: np.ndarray


def contact_summary(data: mujoco.MjData, ids: SceneIds, contacts: ContactSet, mass: float,
                    gravity: np.ndarray, length: float, half_width: float,
                    half_height: float) -> ContactMetrics:
    """The wrench residual (torques / ``length``), distinct fingers in contact, each
    fingertip's gap (m) to the object's bounding cylinder (``half_width`` x ``half_height``)
    and the contact points (about the com) and normals in the object frame."""
    cs, d = contacts, data
    return ContactMetrics(*contact_metrics(
        cs.positions, cs.forces, cs.normals, cs.fingers, ids.n_fingers, d.xipos, d.xmat, d.xpos,
        ids.object_body, mass, gravity, length, d.site_xpos, ids.tip_sites, half_width,
        half_height))


@numba.njit(cache=True)
def contact_metrics(positions, forces, normals, fingers, n_fingers, xipos, xmat, xpos, body,
                    mass, gravity, length, site_xpos, tip_sites, half_width, half_height):
    """Compiled :func:`contact_summary`.

    Returns (residual, fingers_in_contact, approach_gap (n_tips,), p_loc (k, 3),
    n_loc (k, 3)): ``mechanics.residual.relative_residual`` of the hand forces + gravity about
    the object ``body``'s com (``xipos``); the number of distinct fingers (< n_fingers); each
    fingertip's (``site_xpos[tip_sites]``) distance (m) to the object's bounding cylinder
    (axis = the body's z axis through its ``xpos``); contact points/normals in the object
    frame (for the cache).
    """
    com = xipos[body]
    rot = xmat[body].reshape(3, 3)
    body_pos = xpos[body]
    k = positions.shape[0]
    residual = relative_residual(positions, forces, com, mass, gravity, length)
    p_loc = np.empty((k, 3))
    n_loc = np.empty((k, 3))
    seen = np.zeros(n_fingers + 1, dtype=np.bool_)
    count = 0
    for i in range(k):
        rx = positions[i, 0] - com[0]
        ry = positions[i, 1] - com[1]
        rz = positions[i, 2] - com[2]
        for q in range(3):
            p_loc[i, q] = rx * rot[0, q] + ry * rot[1, q] + rz * rot[2, q]
            n_loc[i, q] = (normals[i, 0] * rot[0, q] + normals[i, 1] * rot[1, q]
                           + normals[i, 2] * rot[2, q])
        f = fingers[i]
        if 0 <= f < n_fingers and not seen[f]:
            seen[f] = True
            count += 1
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
