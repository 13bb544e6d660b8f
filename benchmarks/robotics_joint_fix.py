"""Gymnasium-Robotics 1.4.2 on MuJoCo 4: its joint-type comparisons, fixed in one process.

Why: gymnasium-robotics 1.4.2's ``utils.mujoco_utils`` (``get/set_joint_qpos/qvel``) tests
``model.jnt_type[i] == mujoco.mjtJoint.mjJNT_FREE`` and ``... in (mujoco.mjtJoint.mjJNT_HINGE,
...)``. On MuJoCo >= 3.12 the numpy int never equals those enum members, so every Shadow-hand
env fails on reset. The fix gives that one module a ``mujoco`` whose ``mjtJoint`` members are
plain ints (:class:`IntJointMujoco`); everything else is MuJoCo's own. Nothing is forked or
installed, nothing in ``grasp_env`` is patched, and Adroit runs with or without it.

The one home of the fix, for the benchmarks (:func:`load_gymnasium_robotics`, for the whole
process and its workers) and the tests (:func:`joint_types_fixed`, undone on exit: the
``robotics`` fixture of ``tests/test_wrappers.py``).
"""

from __future__ import annotations

import types
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import gymnasium as gym
import mujoco

__all__ = ["IntJointMujoco", "joint_types_fixed", "load_gymnasium_robotics"]


class IntJointMujoco(types.ModuleType):
    """``mujoco`` as Gymnasium-Robotics' ``mujoco_utils`` needs it on MuJoCo >= 3.12:
    ``mjtJoint.<name>`` is an int, so ``model.jnt_type[i] == ...`` and ``in (...)`` work;
    every other attribute is ``mujoco``'s."""

    def __init__(self) -> None:
        super().__init__("mujoco")
        self.mjtJoint = types.SimpleNamespace(
            **{n: int(getattr(mujoco.mjtJoint, n)) for n in dir(mujoco.mjtJoint)
               if n.startswith("mjJNT_")})

    def __getattr__(self, name: str) -> Any:
        return getattr(mujoco, name)


@contextmanager
def joint_types_fixed() -> Iterator[None]:
    """Gymnasium-Robotics' ``mujoco_utils`` with the fix inside the block, as it was after
    (an ImportError if Gymnasium-Robotics is not installed)."""
    from gymnasium_robotics.utils import mujoco_utils

    original = mujoco_utils.mujoco
    mujoco_utils.mujoco = IntJointMujoco()
    try:
        yield
    finally:
        mujoco_utils.mujoco = original


def load_gymnasium_robotics() -> bool:
    """Import and register Gymnasium-Robotics with the fix for the rest of the process;
    False if it is not importable."""
    try:
        import gymnasium_robotics
        from gymnasium_robotics.utils import mujoco_utils
    except ImportError:
        return False
    if not isinstance(mujoco_utils.mujoco, IntJointMujoco):
        mujoco_utils.mujoco = IntJointMujoco()
    gym.register_envs(gymnasium_robotics)
    return True
