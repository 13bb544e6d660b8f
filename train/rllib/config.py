"""The ``python -m train --backend rllib`` arguments (each field's help is its ``--help``)."""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any

from run_tools.argparse_bridge import field_help
from run_tools.errors import UsageError
from run_tools.seeds import MAX_ENVS
from train.hyperparams import DEFAULT_HYPERPARAMS
from train.run_folder import check_run_flags


@dataclasses.dataclass
class RllibTrainConfig:
    """Arguments of one RLlib PPO run (or of resuming one)."""

    env: str | None = field(default=None, metadata=field_help(
        "Gymnasium env id, e.g. grasp_env/GraspPyramid-v0 ('module:' prefix imported first; "
        "each Ray worker imports the env's package itself). Required unless --resume.",
        metavar="ID"))
    timesteps: int | None = field(default=None, metadata=field_help(
        "Total env steps of the run (a target; on --resume training continues up to it). "
        "RLlib trains whole batches, so the run ends on the first batch at or past it. "
        "Default: n_timesteps of the rllib entry.", metavar="N"))
    seed: int = field(default=0, metadata=field_help(
        "Run seed in [0, 100000): torch/NumPy of the driver and runners, and env rank r of "
        "session k starts from seed*100000 + k*100 + r (docs/training.md)."))
    num_env_runners: int | None = field(default=None, metadata=field_help(
        "Ray actors that sample (one CPU each; 0 = sample in the driver). Default: "
        "num_env_runners of the rllib entry.", metavar="N"))
    envs_per_runner: int | None = field(default=None, metadata=field_help(
        "Envs stepped by each runner (a gymnasium sync vector env). Default: "
        "envs_per_runner of the rllib entry.", metavar="K"))
    address: str | None = field(default=None, metadata=field_help(
        "Ray cluster to join: 'auto' (the one started on this node by ray start), "
        "HOST:PORT of a head node, or ray://HOST:PORT (Ray Client). Default: start a local "
        "Ray instance with this machine's CPU count.", metavar="ADDR"))
    run_dir: str | None = field(default=None, metadata=field_help(
        "Run folder to create. Default: runs/<env>_s<seed>_<UTC time>.", metavar="DIR"))
    resume: str | None = field(default=None, metadata=field_help(
        "Continue the run in this folder from the checkpoint state.json names (timestep "
        "count, optimiser and observation-filter statistics continue).", metavar="RUN_DIR"))
    checkpoint_freq: int = field(default=50_000, metadata=field_help(
        "Write a checkpoint (RLlib checkpoint folder + exported policy) whenever the run's "
        "timesteps pass a multiple of this (0: only at the end). Ctrl-C / SIGTERM also "
        "write one after the current iteration, then exit (130 / 143)."))
    hyperparams: str = field(default=DEFAULT_HYPERPARAMS, metadata=field_help(
        "YAML file whose 'rllib:' section maps env ids to RLlib PPO hyperparameters.",
        metavar="FILE"))
    hp: list[str] = field(default_factory=list, metadata=field_help(
        "Override one rllib hyperparameter, KEY=VALUE with a YAML value (repeatable), e.g. "
        "--hp train_batch_size=512.", metavar="KEY=VALUE"))
    env_kwargs: list[str] = field(default_factory=list, metadata=field_help(
        "Keyword argument for gym.make, KEY=VALUE with a YAML value (repeatable).",
        metavar="KEY=VALUE"))
    torch_threads: int = field(default=1, metadata=field_help(
        "Torch intra-op threads of the driver, where the learner runs."))
    verbose: int = field(default=1, metadata=field_help(
        "0 quiet, 1 one line per training iteration."))

    def validate(self) -> None:
        """Cheap checks before Ray is imported; errors name the flag and the value."""
        check_run_flags(self.env, self.resume, self.run_dir, self.timesteps)
        if self.num_env_runners is not None and not 0 <= self.num_env_runners <= MAX_ENVS:
            raise UsageError(f"--num-env-runners must be in [0, {MAX_ENVS}], "
                             f"got {self.num_env_runners}")
        if self.envs_per_runner is not None and not 1 <= self.envs_per_runner <= MAX_ENVS:
            raise UsageError(f"--envs-per-runner must be in [1, {MAX_ENVS}], "
                             f"got {self.envs_per_runner}")
        if self.checkpoint_freq < 0:
            raise UsageError(f"--checkpoint-freq must be >= 0, got {self.checkpoint_freq}")
        if self.torch_threads <= 0:
            raise UsageError(f"--torch-threads must be positive, got {self.torch_threads}")
        if self.address is not None and not self.address.strip():
            raise UsageError("--address must not be empty (leave it out for a local Ray)")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: Fields that define what a run is; on --resume a different value is an error. The number
#: of runners and envs per runner may change (more machines for the rest of a run).
RUN_IDENTITY_FIELDS = ("env", "seed", "hyperparams", "hp", "env_kwargs")
