"""The RLlib run folder's checkpoints, exported policies and ``state.json``.

A checkpoint folder is written under a temporary name and renamed (a directory is complete
under its final name or absent), its policy is exported beside it, and only then does
``state.json`` name both - so ``--resume`` and ``python -m eval --model latest`` never see
half a checkpoint.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

from train.run_folder import SessionState

BACKEND = "rllib"
FINAL_POLICY = "final_policy.pt"


class RllibRunRecorder:
    """Owns state.json and the checkpoint/policy files of an RLlib run; state.json is
    written last, so it always names a complete checkpoint folder and policy file. Only a
    checkpoint moves its resume point (``num_timesteps``, ``checkpoint``, ``policy``); the
    record of every iteration is the session's progress, so a run killed between
    checkpoints resumes from the latest one."""

    def __init__(self, run_dir: Path, state: dict[str, Any], activation: str,
                 env_id: str) -> None:
        self.run_dir, self.state = run_dir, state
        self.activation, self.env_id = activation, env_id
        self.session_state = SessionState(run_dir, state)

    def write_state(self, steps: int) -> None:
        """Record the session's progress (the resume point stays the latest checkpoint)."""
        self.session_state.write(steps)

    def _export(self, algo: Any, path: Path, steps: int, checkpoint: str | None) -> Path:
        from train.rllib.export import export_policy

        meta = {"env_id": self.env_id, "timesteps": int(steps), "backend": BACKEND,
                "checkpoint": checkpoint, "versions": self.state["sessions"][-1]["versions"]}
        return export_policy(algo, path, self.activation, meta)

    def save_checkpoint(self, algo: Any, steps: int) -> Path:
        ckpt_dir = self.run_dir / "checkpoints"
        ckpt_dir.mkdir(parents=True, exist_ok=True)
        final = ckpt_dir / f"algo_{steps}_steps"
        tmp = ckpt_dir / f".algo_{steps}_steps.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        algo.save_to_path(str(tmp.resolve()))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)  # a directory: complete under its final name, or absent
        rel = str(final.relative_to(self.run_dir))
        policy = self._export(algo, ckpt_dir / f"policy_{steps}_steps.pt", steps, rel)
        self.session_state.write_checkpoint(steps, {
            "checkpoint": rel, "policy": str(policy.relative_to(self.run_dir))})
        return final

    def save_final(self, algo: Any, steps: int, target: int) -> None:
        rel = self.save_checkpoint(algo, steps).relative_to(self.run_dir)
        self._export(algo, self.run_dir / FINAL_POLICY, steps, str(rel))
        self.state["target_timesteps"] = int(target)
        self.state["finished"] = bool(steps >= target)
        self.write_state(steps)
