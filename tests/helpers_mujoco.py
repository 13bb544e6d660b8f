"""MuJoCo checks shared by the hand and lift model tests: random-control smoke runs and the
warning check that fails them."""

from __future__ import annotations

import mujoco
import numpy as np


def step_random_controls(model: mujoco.MjModel, data: mujoco.MjData, seconds: float,
                         seed: int, redraw_every: int = 25) -> None:
    """Step ``data`` for ``seconds`` of simulated time with controls drawn uniformly within
    every actuator's ctrlrange, redrawn every ``redraw_every`` steps (``seed`` fixes them)."""
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    for step in range(int(seconds / model.opt.timestep)):
        if step % redraw_every == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)


def assert_no_mujoco_warnings(data: mujoco.MjData) -> None:
    """No MuJoCo warning was raised (named in the failure) and the state is finite."""
    for i in range(len(data.warning)):
        assert data.warning[i].number == 0, mujoco.mjtWarning(i).name
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
