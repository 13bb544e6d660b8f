"""The SB3 backend's ``python -m train`` arguments (each field's help is its ``--help``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any

from run_tools.argparse_bridge import field_help
from run_tools.errors import UsageError
from run_tools.seeds import check_n_envs
from train.hyperparams import DEFAULT_HYPERPARAMS
from train.run_folder import check_run_flags


@dataclasses.dataclass
class TrainConfig:
    """Arguments of one PPO training run (or of resuming one)."""

    env: str | None = field(default=None, metadata=field_help(
        "Gymnasium env id, e.g. grasp_env/GraspCylinder-v0 (a 'module:' prefix is imported "
        "first). Required unless --resume is given.", metavar="ID"))
    timesteps: int | None = field(default=None, metadata=field_help(
        "Total environment steps of the run (a target: on --resume, training continues up "
        "to this many). Default: n_timesteps from the hyperparameter file.", metavar="N"))
    seed: int = field(default=0, metadata=field_help(
        "Run seed in [0, 100000): seeds torch/NumPy and the env workers (see docs/training.md "
        "for the seed blocks)."))
    n_envs: int | None = field(default=None, metadata=field_help(
        "Number of parallel envs. Default: n_envs from the hyperparameter file.", metavar="K"))
    run_dir: str | None = field(default=None, metadata=field_help(
        "Run folder to create. Default: runs/<env>_s<seed>_<UTC time>.", metavar="DIR"))
    resume: str | None = field(default=None, metadata=field_help(
        "Continue the run in this folder from its latest checkpoint (same folder, timestep "
        "count continues, VecNormalize statistics restored).", metavar="RUN_DIR"))
    eval_freq: int = field(default=10_000, metadata=field_help(
        "Evaluate on the fixed validation episodes whenever the run's total timesteps reach "
        "a multiple of this (also across --resume; 0: never, best_model.zip then is not "
        "written)."))
    eval_episodes: int = field(default=20, metadata=field_help(
        "Validation episodes per evaluation."))
    checkpoint_freq: int = field(default=50_000, metadata=field_help(
        "Write an atomic checkpoint (model + VecNormalize) every this many timesteps. "
        "Ctrl-C / SIGTERM also write one, then exit (code 130 / 143)."))
    hyperparams: str = field(default=DEFAULT_HYPERPARAMS, metadata=field_help(
        "YAML file of PPO hyperparameters keyed by env id (relative paths are tried "
        "against the working directory, then the repository).", metavar="FILE"))
    hp: list[str] = field(default_factory=list, metadata=field_help(
        "Override one hyperparameter, KEY=VALUE with a YAML value (repeatable), e.g. "
        "--hp n_steps=256 --hp learning_rate=lin_1e-4.", metavar="KEY=VALUE"))
    env_kwargs: list[str] = field(default_factory=list, metadata=field_help(
        "Keyword argument for gym.make, KEY=VALUE with a YAML value (repeatable).",
        metavar="KEY=VALUE"))
    vec_env: str = field(default="auto", metadata=field_help(
        "Vectorised env: subproc (one process per env), dummy (all in this process) or auto "
        "(subproc when n_envs > 1).", choices=("auto", "subproc", "dummy")))
    device: str = field(default="cpu", metadata=field_help(
        "Torch device. MLP policies are faster on the CPU than on a GPU."))
    torch_threads: int = field(default=1, metadata=field_help(
        "Torch intra-op threads. 1 is fastest for these small MLPs when env workers share "
        "the CPU cores (see docs/training.md)."))
    progress_bar: bool = field(default=True, metadata=field_help(
        "Show a progress bar (tqdm + rich)."))
    verbose: int = field(default=1, metadata=field_help(
        "SB3 verbosity: 0 quiet, 1 training tables and evaluation lines."))
    init_policy: str | None = field(default=None, metadata=field_help(
        "Start the policy (network weights and VecNormalize observation statistics) from "
        "this behaviour-cloning run folder or PPO model .zip (python -m train.bc writes "
        "one); the networks must match the hyperparameters' policy_kwargs. Pickles: load "
        "only trusted files.", metavar="RUN_DIR_OR_ZIP"))
    freeze_actor_steps: int = field(default=0, metadata=field_help(
        "Keep the actor (policy network, action head, log std) fixed in the updates of the "
        "rollouts that end within the run's first this many timesteps, so the value "
        "function learns the started policy's returns before the policy moves (a warm-up "
        "for --init-policy)."))
    bc_weight: float = field(default=0.0, metadata=field_help(
        "Keep the policy near the demonstrations while PPO improves it: after each PPO "
        "update, --bc-batches minibatches of a behaviour-cloning loss (mean squared error "
        "of the mean action to the demonstrated one) on the --init-policy run's "
        "training_data.npz, times this weight, which decays linearly to 0 at --timesteps "
        "(0: off)."))
    bc_batches: int = field(default=16, metadata=field_help(
        "Minibatches (of the PPO batch_size) of the --bc-weight loss after each update."))

    def validate(self) -> None:
        """Cheap checks before anything heavy is imported; raise ValueError naming the flag."""
        check_run_flags(self.env, self.resume, self.run_dir, self.timesteps)
        if self.n_envs is not None:
            check_n_envs(self.n_envs)
        if self.init_policy is not None and self.resume is not None:
            raise UsageError("--init-policy cannot be combined with --resume (a resumed run "
                             "continues from its own checkpoint)")
        if not (math.isfinite(self.bc_weight) and self.bc_weight >= 0):
            raise UsageError(f"--bc-weight must be >= 0 and finite, got {self.bc_weight!r}")
        if self.bc_weight > 0 and self.init_policy is None and self.resume is None:
            raise UsageError("--bc-weight needs --init-policy (a python -m train.bc run "
                             "folder with the demonstrations)")
        if self.bc_batches <= 0:
            raise UsageError(f"--bc-batches must be positive, got {self.bc_batches}")
        for name in ("eval_freq", "checkpoint_freq", "freeze_actor_steps"):
            if getattr(self, name) < 0:
                raise UsageError(f"--{name.replace('_', '-')} must be >= 0, "
                                 f"got {getattr(self, name)}")
        if self.torch_threads <= 0:
            raise UsageError(f"--torch-threads must be positive, got {self.torch_threads}")
        if self.eval_episodes <= 0:
            raise UsageError(f"--eval-episodes must be positive, got {self.eval_episodes}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: Fields that define what a run is; on --resume they come from the run's config.yaml and a
#: different value on the command line is an error rather than silently ignored.
RUN_IDENTITY_FIELDS = ("env", "seed", "n_envs", "hyperparams", "hp", "env_kwargs",
                       "freeze_actor_steps", "init_policy", "bc_weight", "bc_batches")
