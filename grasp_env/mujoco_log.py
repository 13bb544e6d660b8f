"""MuJoCo's warnings go to Python logging (logger ``grasp_env.mujoco``), not MUJOCO_LOG.TXT.

Why: MuJoCo's default warning handler appends to ``MUJOCO_LOG.TXT`` in the working directory
(every unstable simulation of a training run leaves one wherever it was started) and prints to
stdout. Installing a Python warning callback (``mujoco.set_mju_user_warning``) replaces both:
each warning becomes one WARNING record, which the user's logging configuration routes or
silences (``logging.getLogger("grasp_env.mujoco").setLevel(logging.ERROR)``). The callback is
process-wide, so it also receives warnings from other models in the process; a callback the
user installed first is left in place. MuJoCo still counts the warnings in ``mjData.warning``
(the envs' instability check reads those counters, not the handler).

Importing this module applies it; ``grasp_env/__init__.py`` imports it as soon as mujoco is
imported (``post_import_hooks``).
"""

from __future__ import annotations

import logging

import mujoco

from grasp_env import MUJOCO_LOGGER

__all__ = ["LOGGER", "install", "log_warning"]

LOGGER = logging.getLogger(MUJOCO_LOGGER)


def log_warning(message: str) -> None:
    """MuJoCo warning callback: one WARNING record per message."""
    LOGGER.warning("MuJoCo warning: %s", message)


def install() -> None:
    """Install :func:`log_warning` unless a warning callback is already set (done on import)."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(log_warning)


install()
