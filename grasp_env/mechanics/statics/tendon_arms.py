"""The tendon Jacobian (moment arms) of a MuJoCo model: ``J_t = d ten_length / dq``."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["tendon_moment_arms"]


def tendon_moment_arms(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense tendon Jacobian ``J_t[i, j] = d ten_length_i / d q_j``, shape (ntendon, nv).

    Units m/rad for hinges (dimensionless for slides).  The seed's moment arm is ``-J_t``
    (a pulling tension T gives ``tau = -J_t^T T``).  Reads ``data.ten_J`` (filled by
    ``mj_tendon``/``mj_forward``), which is sparse (CSR with ``model.ten_J_rownnz/rowadr/
    colind``) since MuJoCo 3.6 and dense before.
    """
    nt, nv = model.ntendon, model.nv
    dense = np.zeros((nt, nv))
    if nt == 0:
        return dense
    tj = np.asarray(data.ten_J, dtype=float).ravel()
    if hasattr(model, "ten_J_rownnz"):
        mujoco.mju_sparse2dense(
            dense,
            tj,
            np.asarray(model.ten_J_rownnz, dtype=np.int32),
            np.asarray(model.ten_J_rowadr, dtype=np.int32),
            np.asarray(model.ten_J_colind, dtype=np.int32),
        )
    else:  # pragma: no cover - MuJoCo < 3.6 stores it dense
        dense[:] = tj.reshape(nt, nv)
    return dense
