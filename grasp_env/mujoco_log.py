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
import sys

import mujoco

from grasp_env import MUJOCO_LOGGER

__all__ = ["LOGGER", "install", "log_warning"]

LOGGER = logging.getLogger(MUJOCO_LOGGER)


def log_warning(message: str) -> None:
    """MuJoCo warning callback: one WARNING record per message.

    It never raises: an exception cannot cross MuJoCo's C frames (the process aborts), and a
    handler can fail to emit (a log file whose folder was removed). Then the message and why
    it could not be logged go to stderr instead, so the warning is not lost.
    """
    try:
        LOGGER.warning("MuJoCo warning: %s", message)
    except Exception as exc:  # noqa: BLE001 - anything a handler raises must stay here
        try:
            sys.stderr.write(f"MuJoCo warning: {message} (not logged: "
                             f"{type(exc).__name__}: {exc})\n")
        except Exception:  # noqa: BLE001 - no stderr either: nothing left to tell
            pass


def install() -> None:
    """Install :func:`log_warning` unless a warning callback is already set (done on import)."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(log_warning)


install()
