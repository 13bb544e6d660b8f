"""An exported policy (``run_tools.exported_policy``) as an agent of ``python -m eval``:
which file a ``--checkpoint`` names, and what is recorded about where it came from."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from run_tools.checkpoints import CheckpointFiles, read_state
from run_tools.errors import CheckpointError
from run_tools.exported_policy import ExportedPolicy, load_exported_policy


def rllib_policy_file(checkpoint: str | Path | None, which: str = "auto") -> Path | None:
    """The exported policy that ``--checkpoint`` names, or None when it is not an RLlib one.

    A ``*.pt`` file is taken as it is; a run folder written by ``--backend rllib`` (its
    config.yaml says ``backend: rllib``) gives ``final_policy.pt`` for ``final`` and
    ``auto``, the policy of the newest checkpoint for ``latest`` (state.json), and has no
    ``best`` (this backend does not validate during training).
    """
    import yaml

    if checkpoint is None:
        return None
    path = Path(checkpoint)
    if path.is_file() and path.suffix == ".pt":
        return path
    config = path / "config.yaml"
    if not (path.is_dir() and config.is_file()):
        return None
    try:
        backend = (yaml.safe_load(config.read_text()) or {}).get("backend")
    except (yaml.YAMLError, AttributeError):
        return None
    if backend != "rllib":
        return None
    if which == "best":
        raise CheckpointError(f"--model best: {path} is an RLlib run, which keeps no best "
                              "model; use final or latest")
    if which == "latest":
        state = read_state(path) or {}
        if not state.get("policy"):
            raise CheckpointError(f"--checkpoint: {path} has no state.json naming a policy")
        return path / state["policy"]
    final = path / "final_policy.pt"
    if not final.is_file():
        raise CheckpointError(f"--checkpoint: {path} has no final_policy.pt (the run has not "
                              "finished a session); use --model latest")
    return final


class ExportedPolicyAgent:
    """An exported policy with what ``python -m eval`` records about where it came from."""

    def __init__(self, policy: ExportedPolicy, run_dir: Path | None) -> None:
        self.policy = policy
        self.files = CheckpointFiles(policy.path, None, run_dir)
        self.timesteps = int(policy.meta.get("timesteps", 0))

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self.policy.predict(obs, deterministic=deterministic)


def load_exported_agent(path: Path, env: Any, seed: int = 0) -> ExportedPolicyAgent:
    """The agent for an exported policy file; its run folder is the file's or its parent's
    (``checkpoints/policy_<N>_steps.pt``) when that holds a config.yaml."""
    policy = load_exported_policy(path, env, seed=seed)
    run_dir = next((d for d in (path.parent, path.parent.parent)
                    if (d / "config.yaml").is_file()), None)
    return ExportedPolicyAgent(policy, run_dir)
