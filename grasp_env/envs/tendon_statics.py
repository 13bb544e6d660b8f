"""Thin adapter of the env's old statics calls onto ``grasp_env.mechanics.statics`` (temporary).

The fixed-tendon statics that lived here is now ``grasp_env.mechanics.statics.TendonStatics``
(``backend="compiled"``); this class keeps the call signatures ``envs/grasp.py`` uses until it
calls ``grasp_env.mechanics.assess`` (then this module is deleted).
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasp_env.mechanics.statics import TendonStatics

__all__ = ["FixedTendonStatics"]


class FixedTendonStatics:
    """``TendonStatics`` of the hand tendons and dofs, with the env's old call signatures."""

    def __init__(self, model: mujoco.MjModel, tendons: np.ndarray, hand_dof: np.ndarray,
                 hand_qpos: np.ndarray) -> None:
        self.statics = TendonStatics(model, tendons, hand_dof)
        if not np.array_equal(self.statics.qpos_ids, hand_qpos):
            raise ValueError(f"hand_qpos {hand_qpos} are not the qpos of hand_dof {hand_dof}")
        if self.statics.compiled_unsupported is not None:
            raise ValueError(self.statics.compiled_unsupported)

    def spring_torques(self, data: mujoco.MjData) -> np.ndarray:
        return self.statics.spring_torques(data)

    def contact_torques(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                        forces: np.ndarray) -> np.ndarray:
        return self.statics.contact_torques(data, bodies, points, forces)

    def tensions(self, model: mujoco.MjModel, data: mujoco.MjData, bodies: np.ndarray,
                 points: np.ndarray, forces_on_object: np.ndarray) -> np.ndarray:
        return self.statics.tensions(data, bodies, points, forces_on_object)
