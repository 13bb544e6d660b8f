"""A run killed at any moment resumes: ``state.json`` always describes the latest complete
checkpoint, however many best-model saves and progress records came after it.

The module defines ``RisingReward-v0``: Pendulum-v1 whose reward is the number of resets the
env instance has done, so every validation of a run is a new best (a best-model save)
whatever the policy does. Subprocesses reach it as ``test_resume_after_kill:RisingReward-v0``
with ``tests/`` on PYTHONPATH.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
from test_train_cli import FAKE_HYPERPARAMS, TINY, run_module, sigkill_training_once

RISING_ENV = "test_resume_after_kill:RisingReward-v0"


class RisingReward(gym.Wrapper):
    """Pendulum-v1 (20-step episodes) rewarding each step with the instance's reset count."""

    def __init__(self) -> None:
        super().__init__(gym.make("Pendulum-v1", max_episode_steps=20))
        self.resets = 0

    def reset(self, *, seed=None, options=None):
        self.resets += 1
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, float(self.resets), terminated, truncated, info


if "RisingReward-v0" not in gym.registry:
    gym.register("RisingReward-v0", entry_point=RisingReward)


def rising_hyperparams(folder: Path) -> Path:
    """The test hyperparameters of ``FakeGrasp-v0`` (VecNormalize included) for this env."""
    path = folder / "ppo_rising.yml"
    path.write_text(FAKE_HYPERPARAMS.replace("FakeGrasp-v0", "RisingReward-v0"))
    return path


def read_state(run: Path) -> dict | None:
    try:
        return json.loads((run / "state.json").read_text())
    except (OSError, ValueError):
        return None


def checkpoint_steps(state: dict) -> int:
    """N of the ``checkpoints/model_<N>_steps.zip`` that state.json names."""
    return int(Path(state["checkpoint"]).name.split("_")[1])


def test_a_run_killed_after_a_best_model_save_resumes_from_its_checkpoint(
        tmp_path: Path) -> None:
    """SIGKILL (no signal handler runs) just after a best-model save that came after the
    latest checkpoint: state.json still describes that checkpoint, and --resume continues
    from its timestep count with the best validation reward restored."""
    run = tmp_path / "run"

    def best_saved_after_checkpoint() -> bool:
        state = read_state(run)
        return bool(state and state.get("checkpoint")
                    and state.get("best_timesteps", 0) > checkpoint_steps(state))

    # a checkpoint every 320 steps, a validation (and so a best-model save) every 32
    sigkill_training_once(
        best_saved_after_checkpoint, 120, "no best-model save after a checkpoint",
        "--env", RISING_ENV, "--timesteps", "1000000",
        "--hyperparams", str(rising_hyperparams(tmp_path)), "--n-envs", "1",
        "--checkpoint-freq", "320", "--eval-freq", "32", "--eval-episodes", "2",
        "--run-dir", str(run), *TINY)
    state = read_state(run)
    start = state["num_timesteps"]
    assert start == checkpoint_steps(state) and start % 320 == 0
    assert (run / state["checkpoint"]).is_file() and (run / state["vecnormalize"]).is_file()
    assert state["best_timesteps"] > start and (run / "best_model.zip").is_file()
    # the killed session's progress is on record, ahead of its checkpoint
    assert state["sessions"][0]["end_timesteps"] >= state["best_timesteps"]

    resumed = run_module("train", "--resume", str(run), "--timesteps", str(start + 64),
                         *TINY[-3:])
    assert resumed.returncode == 0, resumed.stderr
    after = read_state(run)
    assert after["num_timesteps"] == start + 64 and after["finished"] is True
    assert after["checkpoint"] == f"checkpoints/model_{start + 64}_steps.zip"
    assert [s["start_timesteps"] for s in after["sessions"]] == [0, start]
    # the resumed validation env starts its rewards from zero again: no new best, and the
    # best of before the kill is kept
    assert after["best_timesteps"] == state["best_timesteps"]
    assert after["best_mean_reward"] == state["best_mean_reward"]
