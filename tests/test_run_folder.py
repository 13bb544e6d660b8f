"""``state.json``'s resume point (``train.run_folder``): only a checkpoint moves it, and a
resume trusts the checkpoint's own count."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from train.run_folder import (
    STATE_FILE,
    SessionState,
    checkpoint_timesteps,
    read_resume_state,
)


def new_state() -> dict:
    return {"num_timesteps": 0, "checkpoint": None, "vecnormalize": None,
            "best_mean_reward": None, "sessions": [{"session": 0, "start_timesteps": 0,
                                                    "end_timesteps": 0}],
            "wall_clock_s": 0.0}


def written(run_dir: Path) -> dict:
    return json.loads((run_dir / STATE_FILE).read_text())


def test_only_a_checkpoint_moves_the_resume_point(tmp_path: Path) -> None:
    state = new_state()
    session = SessionState(tmp_path, state)
    session.write_checkpoint(64, {"checkpoint": "checkpoints/model_64_steps.zip",
                                  "vecnormalize": "checkpoints/vecnormalize_64_steps.pkl"})
    on_disk = written(tmp_path)
    assert on_disk["num_timesteps"] == 64
    assert on_disk["checkpoint"] == "checkpoints/model_64_steps.zip"
    assert on_disk["vecnormalize"] == "checkpoints/vecnormalize_64_steps.pkl"
    state["best_timesteps"] = 96  # what a best-model save records
    session.write(96)
    on_disk = written(tmp_path)
    assert on_disk["num_timesteps"] == 64 and on_disk["best_timesteps"] == 96
    assert on_disk["checkpoint"] == "checkpoints/model_64_steps.zip"
    assert on_disk["sessions"][-1]["end_timesteps"] == 96
    assert on_disk["wall_clock_s"] >= 0.0
    assert read_resume_state(tmp_path)["num_timesteps"] == 64


@pytest.mark.parametrize(("name", "steps"), [
    ("checkpoints/model_9216_steps.zip", 9216), ("checkpoints/algo_400_steps", 400),
    ("best_model.zip", None), ("checkpoints/model_x_steps.zip", None)])
def test_checkpoint_names_give_their_timesteps(name: str, steps: int | None) -> None:
    assert checkpoint_timesteps(name) == steps


def test_a_resume_trusts_the_checkpoint_over_a_later_count(tmp_path: Path, capsys) -> None:
    """A folder whose state.json recorded a best-model save's count after its checkpoint
    resumes from the checkpoint's count, with a warning naming both."""
    state = {**new_state(), "num_timesteps": 352,
             "checkpoint": "checkpoints/model_320_steps.zip", "best_timesteps": 352}
    (tmp_path / STATE_FILE).write_text(json.dumps(state))
    assert read_resume_state(tmp_path)["num_timesteps"] == 320
    err = capsys.readouterr().err
    assert "records 352 timesteps but its checkpoint checkpoints/model_320_steps.zip " \
        "holds 320" in err
    state["num_timesteps"] = 320
    (tmp_path / STATE_FILE).write_text(json.dumps(state))
    assert read_resume_state(tmp_path)["num_timesteps"] == 320
    assert capsys.readouterr().err == ""
