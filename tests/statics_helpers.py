"""Test helpers of the tendon statics: MuJoCo's own contact forces on a body, and their ``J^T f``.

Why here: the tests check ``grasp_env.mechanics.statics`` against MuJoCo's contact solver
(``qfrc_constraint``); nothing in the package needs these.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env.mechanics.statics import body_id, contact_joint_torques


@dataclass(frozen=True)
class ContactTorques:
    """MuJoCo contacts acting on one body, in world frame (see `body_contact_forces`)."""

    contact_ids: np.ndarray  # (k,) indices into data.contact
    points: np.ndarray  # (k, 3) contact positions, m
    forces: np.ndarray  # (k, 3) force on the body, N
    torques: np.ndarray  # (k, 3) torsional/rolling torque on the body, N m (condim > 3)


def body_contact_forces(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int | str,
    other: int | str | None = None,
) -> ContactTorques:
    """World-frame forces that MuJoCo's active contacts exert *on* ``body``.

    For contact i, ``mj_contactForce`` gives ``f6`` in the contact frame, whose first row is
    the normal pointing from geom1 to geom2, and ``f6[0] >= 0`` pushes the geoms apart.  So
    the world force on geom2's body is ``frame.reshape(3, 3).T @ f6[:3]`` and the force on
    geom1's body is its negative (likewise the torque ``f6[3:]`` for condim 4/6).  Only
    contacts in the constraint solver (``efc_address >= 0``) count.  ``other`` restricts to
    contacts with one other body (e.g. the object); the world body is id 0.
    """
    bid = body_id(model, body, "body")
    oid = None if other is None else body_id(model, other, "other")
    if oid == bid:
        raise ValueError(f"other must differ from body, both are {bid}")
    ids, pts, frcs, trqs = [], [], [], []
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:
            continue
        b1 = int(model.geom_bodyid[con.geom1]) if con.geom1 >= 0 else -1
        b2 = int(model.geom_bodyid[con.geom2]) if con.geom2 >= 0 else -1
        if b2 == bid and (oid is None or b1 == oid):
            sign = 1.0
        elif b1 == bid and (oid is None or b2 == oid):
            sign = -1.0
        else:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        frame = np.asarray(con.frame).reshape(3, 3)
        ids.append(i)
        pts.append(np.array(con.pos))
        frcs.append(sign * frame.T @ f6[:3])
        trqs.append(sign * frame.T @ f6[3:])
    k = len(ids)
    return ContactTorques(
        contact_ids=np.asarray(ids, dtype=int),
        points=np.asarray(pts, dtype=float).reshape(k, 3),
        forces=np.asarray(frcs, dtype=float).reshape(k, 3),
        torques=np.asarray(trqs, dtype=float).reshape(k, 3),
    )


def body_contact_joint_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int | str,
    other: int | str | None = None,
) -> np.ndarray:
    """``sum_i J_p(p_i)^T f_i + J_r^T m_i`` over MuJoCo's contacts on ``body`` (N m).

    When ``other`` is static (e.g. the world), this equals MuJoCo's own ``qfrc_constraint``
    from those contacts; otherwise it is the share acting through ``body``'s joints.
    """
    contacts = body_contact_forces(model, data, body, other)
    tau = np.zeros(model.nv)
    for p, f, m in zip(contacts.points, contacts.forces, contacts.torques, strict=True):
        tau += contact_joint_torques(model, data, body, p, f, m)
    return tau
