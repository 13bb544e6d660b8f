"""Rendering of a grasp scene: offscreen frames (``rgb_array``) or a passive viewer (``human``)."""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np

__all__ = ["RendersScene", "SceneRenderer", "HEADLESS_HINT"]

#: What to do without a display; gymnasium's ``check_env`` renders every declared mode, so
#: headless it needs ``skip_render_check=True`` (rgb_array is tested separately).
HEADLESS_HINT = ("use render_mode='rgb_array' headless (gymnasium's check_env: pass "
                 "skip_render_check=True)")


class SceneRenderer:
    """Renders ``model``/``data`` from a named camera; ``mesh`` is re-uploaded every frame
    (the object's mesh is rescaled in place every reset)."""

    def __init__(self, model: mujoco.MjModel, mode: str, camera: str, width: int,
                 height: int, mesh: int | None = None) -> None:
        self.model, self.mode, self.camera = model, mode, camera
        self.width, self.height, self.mesh = width, height, mesh
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None

    def render(self, data: mujoco.MjData) -> np.ndarray | None:
        if self.mode == "rgb_array":
            return self._frame(data)
        self._show(data)
        return None

    def _frame(self, data: mujoco.MjData) -> np.ndarray:
        if self._renderer is None:
            vis = self.model.vis.global_  # the offscreen buffer must hold the frame asked for
            vis.offwidth = max(int(vis.offwidth), self.width)
            vis.offheight = max(int(vis.offheight), self.height)
            self._renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
        if self.mesh is not None:
            self._renderer._mjr_context  # noqa: B018 - make sure the context exists
            mujoco.mjr_uploadMesh(self.model, self._renderer._mjr_context, self.mesh)
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()

    def _show(self, data: mujoco.MjData) -> None:
        if self._viewer is None:
            if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
                raise RuntimeError("render_mode='human' needs a display (DISPLAY is unset); "
                                   + HEADLESS_HINT)
            from mujoco import viewer as mj_viewer

            self._viewer = mj_viewer.launch_passive(self.model, data)
            self._viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self._viewer.cam.fixedcamid = self.model.camera(self.camera).id
        self._viewer.sync()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


class RendersScene:
    """``render()`` and ``close()`` of an env that holds ``_renderer`` (a :class:`SceneRenderer`,
    or None without a render mode) and ``data``; put it before ``gymnasium.Env`` in the bases."""

    _renderer: SceneRenderer | None
    data: mujoco.MjData

    def render(self) -> np.ndarray | None:
        if self._renderer is None:
            import gymnasium as gym

            gym.logger.warn("render() called without a render_mode; pass render_mode="
                            "'rgb_array' or 'human' to gymnasium.make")
            return None
        return self._renderer.render(self.data)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
