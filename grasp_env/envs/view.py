"""What an agent may read of a grasp env beyond its observation: a read-only view.

Privileged reference agents (``agents/scripted.py``) read MuJoCo state and the true object;
they get it here, as public names, instead of reaching into the env's attributes. The arrays
are read-only; ``model`` and ``data`` are MuJoCo's own objects and must not be written to.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env.envs.features import SceneIds
from grasp_env.shapes import ObjectShape, SceneObject

__all__ = ["AgentView"]


@dataclass(frozen=True)
class AgentView:
    """Attributes:
        model, data: the env's MuJoCo model and data (read them, never write them).
        ids: the scene's ids (bodies, geoms, actuators, ...), :class:`~features.SceneIds`.
        shape: the task's shape (its reference size; the episode's is ``object.shape``).
        t_max: (16,) read-only T_max of each tendon motor, N (``ALL_ACTUATORS`` order).
        object: the episode's object (shape, true mass, mu), None before the first reset.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    ids: SceneIds
    shape: ObjectShape
    t_max: np.ndarray
    object: SceneObject | None

    @property
    def object_geom_mask(self) -> np.ndarray:
        """(ngeom,) read-only bool: True for the object's geoms."""
        return self.ids.object_geom_mask
