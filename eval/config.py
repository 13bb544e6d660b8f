"""The ``python -m eval`` arguments as a typed dataclass (each field's help is its ``--help``)."""

from __future__ import annotations

import dataclasses
from dataclasses import field
from pathlib import Path

from run_tools.argparse_bridge import field_help
from run_tools.errors import UsageError


@dataclasses.dataclass
class EvalConfig:
    """Arguments of one evaluation."""

    env: str = field(metadata=field_help(
        "Gymnasium env id, e.g. grasp_env/GraspCylinder-v0.", metavar="ID"))
    out: str = field(metadata=field_help(
        "Output folder for results.json, results.md, plots/ and videos/.", metavar="DIR"))
    agent: str = field(default="ppo", metadata=field_help(
        "Agent: ppo (needs --checkpoint), random, or a registered scripted agent.",
        metavar="NAME"))
    checkpoint: str | None = field(default=None, metadata=field_help(
        "PPO run folder or model .zip (its VecNormalize .pkl is found beside it), or an "
        "RLlib run folder / exported *_policy.pt (run without Ray). SB3 checkpoints are "
        "pickles: load only trusted files.", metavar="RUN_DIR_OR_ZIP"))
    model: str = field(default="auto", metadata=field_help(
        "Which model of a run folder: best (best validation reward), final, latest "
        "checkpoint, or auto (best if present, else final).",
        choices=("auto", "best", "final", "latest")))
    episodes: int = field(default=100, metadata=field_help("Number of evaluation episodes."))
    seed: int = field(default=0, metadata=field_help(
        "Evaluation seed in [0, 100000): episode i is reset with seed "
        "2e10 + seed*1e6 + i, disjoint from all training/validation seeds."))
    deterministic: bool = field(default=True, metadata=field_help(
        "Deterministic actions (the policy mean) for PPO."))
    video: int = field(default=0, metadata=field_help(
        "Render the first K episodes headless (MUJOCO_GL=egl) to videos/ (MP4, else GIF).",
        metavar="K"))
    plots: bool = field(default=False, metadata=field_help(
        "Write PNG plots: learning curves (for a run folder), success by size/weight, "
        "tension vs weight."))
    env_kwargs: list[str] = field(default_factory=list, metadata=field_help(
        "Keyword argument for gym.make, KEY=VALUE with a YAML value (repeatable).",
        metavar="KEY=VALUE"))
    torch_threads: int = field(default=1, metadata=field_help(
        "Torch intra-op threads for PPO inference (1 is fastest for small MLPs)."))
    label: str | None = field(default=None, metadata=field_help(
        "Agent label for tables and plot titles (default: the agent name).", metavar="TEXT"))
    allow_env_mismatch: bool = field(default=False, metadata=field_help(
        "Evaluate a checkpoint on an env (or env kwargs) other than the one it was trained "
        "on; without this flag that is refused. The mismatch is recorded in results.json."))

    def validate(self) -> None:
        """Cheap checks before any env or agent is built; errors name the flag."""
        out = Path(self.out)
        if out.exists() and not out.is_dir():
            raise UsageError(f"--out {out} exists and is not a folder")
        if self.episodes <= 0:
            raise UsageError(f"--episodes must be positive, got {self.episodes}")
        if self.video < 0:
            raise UsageError(f"--video must be >= 0, got {self.video}")
        if self.video > self.episodes:
            raise UsageError(f"--video {self.video} exceeds --episodes {self.episodes}")
