"""The SB3 run folder's model files and ``state.json``: what a checkpoint, the best model and
the final model of ``python -m train`` write."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from run_tools.atomic import save_model_pair_atomic
from train.run_folder import SessionState


class RunRecorder:
    """Owns the run folder's model files and ``state.json`` (the resume bookkeeping).

    Every save writes model and VecNormalize files as one atomic pair (both complete before
    either is renamed into place) and updates ``state.json`` last, so ``state.json`` always
    names a complete (model, statistics) pair, even after a kill.
    Only a checkpoint moves its resume point (``num_timesteps``, ``checkpoint``,
    ``vecnormalize``); a best-model save records ``best_mean_reward`` and
    ``best_timesteps`` beside it, so a run killed after one resumes from its checkpoint.
    """

    def __init__(self, run_dir: Path, state: dict[str, Any]) -> None:
        self.run_dir = Path(run_dir)
        self.state = state
        self.session_state = SessionState(self.run_dir, state)

    def write_state(self, model: Any) -> None:
        """Record the session's progress (the resume point stays the latest checkpoint)."""
        self.session_state.write(model.num_timesteps)

    def _save_pair(self, model: Any, model_path: Path, vecnorm_path: Path) -> Path | None:
        return save_model_pair_atomic(model, model_path, model.get_vec_normalize_env(),
                                      vecnorm_path)

    def save_checkpoint(self, model: Any) -> Path:
        n = int(model.num_timesteps)
        ckpt_dir = self.run_dir / "checkpoints"
        model_path = ckpt_dir / f"model_{n}_steps.zip"
        vecnorm = self._save_pair(model, model_path, ckpt_dir / f"vecnormalize_{n}_steps.pkl")
        self.session_state.write_checkpoint(n, {
            "checkpoint": str(model_path.relative_to(self.run_dir)),
            "vecnormalize": None if vecnorm is None else str(vecnorm.relative_to(self.run_dir)),
        })
        return model_path

    def save_best(self, model: Any, mean_reward: float) -> None:
        self._save_pair(model, self.run_dir / "best_model.zip",
                        self.run_dir / "best_vecnormalize.pkl")
        self.state["best_mean_reward"] = float(mean_reward)
        self.state["best_timesteps"] = int(model.num_timesteps)
        self.write_state(model)

    def save_interrupted(self, model: Any, signal_name: str) -> Path:
        """Checkpoint after SIGINT/SIGTERM, recording the signal in the training session's entry."""
        self.state["sessions"][-1]["interrupted"] = {"signal": signal_name,
                                                     "timesteps": int(model.num_timesteps)}
        return self.save_checkpoint(model)

    def save_final(self, model: Any, target_timesteps: int) -> None:
        self._save_pair(model, self.run_dir / "final_model.zip", self.run_dir / "vecnormalize.pkl")
        self.save_checkpoint(model)  # so a later --resume with more timesteps starts here
        self.state["target_timesteps"] = int(target_timesteps)
        self.state["finished"] = bool(model.num_timesteps >= target_timesteps)
        self.write_state(model)
