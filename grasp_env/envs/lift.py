"""The lift tasks as Gymnasium envs: reach an object on a table, grasp it, lift it, hold it.

:class:`LiftEnv` is the engine (``envs.engine.TaskEnv``) running the lift task
(``tasks.lift.LiftTask``); the registered envs fix the shape. The class docstrings are the
specification, rendered by ``tasks.lift_doc``; ``tests/test_lift_env.py`` checks them
against the spaces.
"""

from __future__ import annotations

import numpy as np

from grasp_env.envs.engine import TaskEnv
from grasp_env.shapes import Cylinder, Pyramid
from grasp_env.tasks.lift import WRIST_COMMANDS, LiftTask, WristIds
from grasp_env.tasks.lift_doc import render_lift_doc

__all__ = ["LiftCylinderEnv", "LiftEnv", "LiftPyramidEnv", "WRIST_COMMANDS"]


class LiftEnv(TaskEnv):
    """Lift task on any :class:`~grasp_env.shapes.ObjectShape`; the registered tasks are
    :class:`LiftCylinderEnv` and :class:`LiftPyramidEnv` (their docstrings are the spec)."""

    task_type = LiftTask
    task: LiftTask

    @property
    def wrist(self) -> WristIds:
        """The wrist's ids and joint ranges (read-only)."""
        return self.task.wrist

    @property
    def wrist_step(self) -> np.ndarray:
        """Largest change of each wrist target per env step (m, rad; read-only)."""
        return self.task.wrist_step

    @property
    def wrist_target(self) -> np.ndarray:
        """The wrist servo targets now (m, rad; a copy)."""
        return self.task.target.copy()


class LiftCylinderEnv(LiftEnv):
    __doc__ = render_lift_doc(Cylinder(), "LiftCylinder-v0")
    default_shape = Cylinder(radius=0.03, height=0.10)


class LiftPyramidEnv(LiftEnv):
    __doc__ = render_lift_doc(Pyramid(apex_up=True), "LiftPyramid-v0")
    default_shape = Pyramid(base=0.06, height=0.08, apex_up=True)
