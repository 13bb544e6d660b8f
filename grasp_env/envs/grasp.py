"""The hold tasks as Gymnasium envs: hold a cylinder or a pyramid against gravity.

:class:`GraspEnv` is the engine (``envs.engine.TaskEnv``) running the hold task
(``tasks.hold.HoldTask``); the registered envs fix the shape. The class docstrings are the
specification, rendered by ``tasks.hold_doc``; ``tests/test_env_spec.py`` checks them
against the spaces.
"""

from __future__ import annotations

from typing import Any

from grasp_env.envs.disturbance import PulseSchedule
from grasp_env.envs.engine import TaskEnv
from grasp_env.shapes import Cylinder, Pyramid
from grasp_env.tasks.hold import HoldTask
from grasp_env.tasks.hold_doc import render_doc

__all__ = ["GraspEnv", "GraspCylinderEnv", "GraspPyramidEnv"]


class GraspEnv(TaskEnv):
    """Hold task on any :class:`~grasp_env.shapes.ObjectShape`; the registered tasks are
    :class:`GraspCylinderEnv` and :class:`GraspPyramidEnv` (their docstrings are the spec)."""

    task_type = HoldTask
    task: HoldTask

    @property
    def released(self) -> bool:
        """True once the support is gone and gravity acts."""
        return self.task.released

    @property
    def hold_step(self) -> int:
        """The env step at which the hold pose is taken (release + ``hold_delay``)."""
        return self.task.tracker.hold_step

    @property
    def disturbance(self) -> PulseSchedule:
        """This episode's disturbance pulses (``at(step)``: the wrench during env step
        ``step``; none without ``disturbance_pulses``)."""
        return self.task.pulses

    def set_disturbance(self, schedule: Any) -> None:
        """Replace this episode's pulses by ``schedule`` (anything with ``at(step) ->``
        (6,) world wrench, N and N m): a probe's own disturbance."""
        self.task.pulses = schedule


class GraspCylinderEnv(GraspEnv):
    __doc__ = render_doc(Cylinder(), "GraspCylinder-v0")
    default_shape = Cylinder(radius=0.03, height=0.10)


class GraspPyramidEnv(GraspEnv):
    __doc__ = render_doc(Pyramid(apex_up=False), "GraspPyramid-v0")
    default_shape = Pyramid(base=0.06, height=0.08, apex_up=False)
