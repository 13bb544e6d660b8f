"""Compiled (numba) twin of ``statics.contacts_joint_torques`` on a hinge-only chain.

The reference goes through ``mj_jac`` (~300 us); this sums the contact moments about each
hinge axis directly (~20 us), equal to ~1e-12. Import lazily (it imports numba):
``backend.compiled_twin("statics")``.
"""

from __future__ import annotations

from numba import njit

__all__ = ["hinge_contact_torques"]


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
