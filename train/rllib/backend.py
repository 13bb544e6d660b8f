"""The RLlib backend of ``python -m train --backend rllib``: PPO on Ray RLlib.

RLlib's current API stack (RLModule, Learner, EnvRunner), on a local Ray instance sized to
this machine by default or on a running cluster (``--address``). Run folder layout, beside
the SB3 path's (same config/command/versions/seed/state files, same progress.csv columns
where the quantity is the same)::

    config.yaml          backend: rllib, resolved RllibTrainConfig + hyperparameters + seeds
    command.txt          exact command line of every session
    versions.json        package versions (ray included) and git commit of the first session
    seed.txt             the run seed
    state.json           timesteps, latest checkpoint and policy, wall-clock per session
    final_policy.pt      exported policy at the end of the latest session (python -m eval)
    checkpoints/algo_<N>_steps/       RLlib checkpoint (pickles: load only trusted files)
    checkpoints/policy_<N>_steps.pt   exported policy of that checkpoint
    logs/session_<k>/    progress.csv, TensorBoard events
    logs/mujoco_warnings.log   MuJoCo's warnings of every process on this node (if any)
    .lock                pid and host of the training writing the folder (one at a time)

Ctrl-C / SIGTERM finish the training iteration under way, save a checkpoint, shut Ray down
and exit with 130 / 143.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

from run_tools.argparse_bridge import parse_key_values
from run_tools.envs import ensure_env_registered, make_env
from run_tools.errors import CheckpointError, UsageError
from run_tools.provenance import collect_versions
from run_tools.runtime import InterruptFlag, route_mujoco_warnings, set_torch_threads
from run_tools.seeds import check_n_envs, check_seed, set_global_seed, train_env_seed
from train.backend import Backend, RunPlan
from train.rllib.config import RUN_IDENTITY_FIELDS, RllibTrainConfig
from train.rllib.hyperparams import (
    RllibHyperparams,
    load_rllib_hyperparams,
    resolve_rllib_hyperparams,
)
from train.rllib.recorder import BACKEND, RllibRunRecorder
from train.run_folder import (
    MUJOCO_LOG,
    command_line,
    merge_resumed_config,
    new_run_dir,
    read_resume_state,
    read_saved_config,
    remove_new_run,
    session_record,
    write_start_files,
)

DESCRIPTION = (
    "Train PPO on Ray RLlib (current API stack) on a local Ray instance or a cluster "
    "(--address). Writes the same run folder as the SB3 path, with RLlib checkpoints and "
    "exported policies that python -m eval runs without Ray."
)


def _versions() -> dict[str, Any]:
    from importlib import metadata

    versions = collect_versions()
    versions["ray"] = metadata.version("ray")
    return versions


@dataclasses.dataclass
class RllibLearner:
    """The RLlib algorithm of a session and the Ray cluster it runs on."""

    algo: Any
    cluster: dict[str, Any]


class RllibBackend(Backend):
    """PPO on RLlib's current API stack, on a local Ray instance or a cluster."""

    name = BACKEND
    config_class = RllibTrainConfig
    description = DESCRIPTION
    command_args = ("--backend", BACKEND)

    def plan(self, cfg: RllibTrainConfig, given: set[str]) -> RunPlan:
        cfg.validate()
        require_rllib()
        if cfg.resume is not None:
            run_dir, cfg, raw, state = _prepare_resume(cfg, given)
            ensure_env_registered(cfg.env)
        else:
            run_dir, raw, state = _prepare_new_run(cfg)
        hp = resolve_rllib_hyperparams(raw)
        num_env_runners, envs_per_runner = runner_counts(cfg, hp)
        check_n_envs(max(num_env_runners, 1) * envs_per_runner,
                     arg="--num-env-runners x --envs-per-runner")
        return RunPlan.settle(run_dir, cfg, raw, hp, state, "the rllib entry")

    def start(self, plan: RunPlan) -> RllibLearner:
        """Check the cluster and one env before Ray starts, then build (or restore) the
        algorithm; on failure Ray is shut down again."""
        cfg, hp, run_dir = plan.cfg, plan.hp, plan.run_dir
        num_env_runners, envs_per_runner = runner_counts(cfg, hp)
        base_seed = train_env_seed(cfg.seed, plan.session)
        make_env(cfg.env, plan.env_kwargs).close()  # bad env kwargs fail here, before Ray

        from train.rllib.cluster import check_placeable, free_cpus, local_cpus, probe, start_ray

        if cfg.address is None:
            check_placeable(num_env_runners, local_cpus())  # before Ray starts
        else:
            probe(cfg.address)  # an unreachable head fails in seconds, before Ray starts
        import ray

        try:
            cluster = start_ray(cfg.address)
            check_placeable(num_env_runners, cluster["cpus"], free_cpus())
            mujoco_log = run_dir / MUJOCO_LOG
            route_mujoco_warnings(mujoco_log)
            set_torch_threads(cfg.torch_threads)
            set_global_seed(base_seed)
            config = build_ppo_config(cfg, hp, plan.env_kwargs, base_seed, num_env_runners,
                                      envs_per_runner, plan.target, mujoco_log)
            try:
                algo = config.build_algo()
            except Exception as exc:
                msg = " ".join(str(exc).split())[:400]
                raise UsageError(f"RLlib rejected the configuration of {cfg.env!r} "
                                 f"({type(exc).__name__}: {msg})") from None
            if plan.resuming:
                checkpoint = run_dir / plan.state["checkpoint"]
                algo.restore_from_path(str(checkpoint.resolve()))
                if lifetime_steps(algo) != plan.start:
                    raise CheckpointError(f"{checkpoint} holds {lifetime_steps(algo)} "
                                          f"timesteps, state.json says {plan.start}")
            else:
                init_module(algo, hp.log_std_init, hp.ortho_init)
        except BaseException:
            ray.shutdown()
            raise
        return RllibLearner(algo, cluster)

    def write_run_files(self, plan: RunPlan, learner: RllibLearner, argv: list[str]) -> None:
        cfg, hp = plan.cfg, plan.hp
        num_env_runners, envs_per_runner = runner_counts(cfg, hp)
        cmd = command_line(argv, self.command_args)
        versions = _versions()
        config = {
            "backend": BACKEND,
            "train_config": cfg.to_dict(),
            "resolved": {"env_id": cfg.env, "num_env_runners": num_env_runners,
                         "envs_per_runner": envs_per_runner, "timesteps": plan.target,
                         "seed": cfg.seed, "env_kwargs": plan.env_kwargs,
                         "normalize_obs": hp.normalize_obs, "clip_obs": hp.clip_obs,
                         "normalize_reward": hp.normalize_reward,
                         "clip_reward": hp.clip_reward,
                         "train_env_seed": train_env_seed(cfg.seed, 0)},
            "hyperparameters": plan.raw,
        }
        write_start_files(plan.run_dir, cmd, config, cfg.seed, versions, plan.resuming)
        plan.state["sessions"].append(session_record(
            plan.session, cmd, plan.start, versions, num_env_runners=num_env_runners,
            envs_per_runner=envs_per_runner, ray=learner.cluster))

    def learn(self, plan: RunPlan, learner: RllibLearner) -> InterruptFlag | None:
        return _learn(plan.cfg, learner.algo, plan.hp, plan.run_dir, plan.state,
                      plan.session, plan.target)

    def close(self, learner: RllibLearner) -> None:
        import ray

        try:
            learner.algo.stop()
        finally:
            ray.shutdown()

    def undo_failed_start(self, plan: RunPlan, created: bool) -> None:
        if not plan.resuming:
            remove_new_run(plan.run_dir, created)


def runner_counts(cfg: RllibTrainConfig, hp: RllibHyperparams) -> tuple[int, int]:
    """Env runners and envs per runner: the flags, else the rllib entry, else 1 and 1."""
    num_env_runners = cfg.num_env_runners if cfg.num_env_runners is not None \
        else (hp.num_env_runners if hp.num_env_runners is not None else 1)
    return num_env_runners, cfg.envs_per_runner or hp.envs_per_runner or 1


def _prepare_new_run(cfg: RllibTrainConfig) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    ensure_env_registered(cfg.env)
    check_seed(cfg.seed)
    raw = load_rllib_hyperparams(cfg.hyperparams, cfg.env, parse_key_values(cfg.hp, "--hp"))
    run_dir = new_run_dir(cfg.run_dir, cfg.env, cfg.seed)
    state: dict[str, Any] = {"backend": BACKEND, "num_timesteps": 0, "checkpoint": None,
                             "policy": None, "sessions": [], "wall_clock_s": 0.0}
    return run_dir, raw, state


def _prepare_resume(cfg: RllibTrainConfig, given: set[str]
                    ) -> tuple[Path, RllibTrainConfig, dict[str, Any], dict[str, Any]]:
    run_dir = Path(cfg.resume)
    saved = read_saved_config(run_dir)
    if saved.get("backend") != BACKEND:
        raise UsageError(f"--resume: {run_dir} is not an RLlib run (backend "
                         f"{saved.get('backend', 'sb3')!r}); resume it with python -m "
                         "train --resume")
    merged, raw = merge_resumed_config(RllibTrainConfig, saved, cfg, given,
                                       RUN_IDENTITY_FIELDS, run_dir)
    state = read_resume_state(run_dir)
    if not (run_dir / state["checkpoint"]).is_dir():
        raise CheckpointError(f"--resume: checkpoint {run_dir / state['checkpoint']} "
                              "named by state.json is missing")
    return run_dir, merged, raw, state


# --------------------------------------------------------------------------- RLlib config
def build_ppo_config(cfg: RllibTrainConfig, hp: RllibHyperparams, env_kwargs: dict[str, Any],
                     base_seed: int, num_env_runners: int, envs_per_runner: int,
                     target: int, mujoco_log: Path | None) -> Any:
    """The PPOConfig of a run: env creator, runners, filter, module, training, seed."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.tune.registry import register_env

    from train.rllib.envs import EnvCreator, info_metrics_callback

    config = (
        PPOConfig()
        .training(lr=hp.lr_schedule(target), **hp.training)
        .rl_module(model_config=DefaultModelConfig(
            fcnet_hiddens=hp.fcnet_hiddens, fcnet_activation=hp.fcnet_activation,
            vf_share_layers=hp.vf_share_layers, free_log_std=True))
        .callbacks(info_metrics_callback())
        .debugging(seed=base_seed, log_level="ERROR")
    )
    creator = EnvCreator(cfg.env, env_kwargs, base_seed, envs_per_runner,
                         None if mujoco_log is None else str(mujoco_log.resolve()),
                         reward_gamma=float(config.gamma) if hp.normalize_reward else None,
                         clip_reward=hp.clip_reward)
    # RLlib takes an env class or a name registered with Ray (stored in the cluster, so
    # every worker finds the creator); the name is this run's, not a gymnasium id.
    ray_env_name = f"grasp_env.train.rllib:{cfg.env}"
    register_env(ray_env_name, creator)
    clip_obs = hp.clip_obs
    env_to_module = None
    if hp.normalize_obs:
        def env_to_module(env: Any = None, spaces: Any = None, device: Any = None) -> Any:
            from ray.rllib.connectors.env_to_module import MeanStdFilter

            return MeanStdFilter(clip_by_value=clip_obs)
    config.environment(env=ray_env_name).env_runners(
        num_env_runners=num_env_runners, num_envs_per_env_runner=envs_per_runner,
        num_cpus_per_env_runner=1, env_to_module_connector=env_to_module)
    return config


#: SB3's orthogonal-init gains (ActorCriticPolicy, ortho_init=True): hidden layers sqrt(2),
#: the action mean 0.01 (a new policy commands ~0, half tension), the value output 1.
ORTHO_GAINS = {"pi.": 0.01, "vf.": 1.0, "": 2 ** 0.5}


def init_module(algo: Any, log_std_init: float, ortho_init: bool) -> None:
    """Start a new run's module as SB3 starts its policy: the free log std at
    ``log_std_init``, and with ``ortho_init`` orthogonal weights (ORTHO_GAINS) and zero
    biases; then push the weights to every env runner."""
    def init(learner: Any) -> None:
        import torch

        module = learner.module["default_policy"]
        with torch.no_grad():
            module.pi.log_std.fill_(log_std_init)
            if not ortho_init:
                return
            for name, layer in module.named_modules():
                if isinstance(layer, torch.nn.Linear):
                    gain = next(g for prefix, g in ORTHO_GAINS.items()
                                if name.startswith(prefix))
                    torch.nn.init.orthogonal_(layer.weight, gain=gain)
                    layer.bias.zero_()

    algo.learner_group.foreach_learner(init)
    state = algo.learner_group.get_state(components="learner/rl_module",
                                         inference_only=True)["learner"]
    algo.env_runner_group.sync_env_runner_states(config=algo.config, rl_module_state=state)
    if algo.env_runner is not None:  # the driver's runner (exports read its module)
        algo.env_runner.set_state(state)


def lifetime_steps(algo: Any) -> int:
    from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME

    return int(algo.metrics.peek((ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME),
                                 default=0))


# --------------------------------------------------------------------------- the run
def require_rllib() -> None:
    """Name the missing extra instead of failing with an ImportError traceback."""
    import importlib.util

    if importlib.util.find_spec("ray") is None or importlib.util.find_spec("ray.rllib") is None:
        raise UsageError("--backend rllib needs the distributed extra (ray[rllib] 2.60, which "
                         "pins gymnasium 1.2.2): make a separate venv with pip install -e "
                         "'.[train,distributed]' (make test builds .venv-ray)")


def _learn(cfg: RllibTrainConfig, algo: Any, hp: RllibHyperparams, run_dir: Path,
           state: dict[str, Any], session: int, target: int) -> InterruptFlag | None:
    """Iterate ``algo.train()`` up to ``target`` env steps; checkpoint; log every iteration."""
    from stable_baselines3.common.logger import configure

    from train.rllib.scalars import iteration_scalars

    formats = ["csv", "tensorboard"] + (["stdout"] if cfg.verbose else [])
    logger = configure(str(run_dir / "logs" / f"session_{session:03d}"), formats)
    recorder = RllibRunRecorder(run_dir, state, hp.fcnet_activation, cfg.env)
    steps = lifetime_steps(algo)
    recorder.write_state(steps)  # the session is on record before the first iteration
    freq = cfg.checkpoint_freq
    next_ckpt = (steps // freq + 1) * freq if freq else None
    t0 = time.monotonic()
    interrupt = InterruptFlag()
    try:
        with interrupt:
            while steps < target and interrupt.signum is None:
                result = algo.train()
                steps = int(result["num_env_steps_sampled_lifetime"])
                for key, value in iteration_scalars(result, algo, time.monotonic() - t0
                                                    ).items():
                    logger.record(key, value)
                logger.dump(steps)
                if next_ckpt is not None and steps >= next_ckpt and steps < target:
                    recorder.save_checkpoint(algo, steps)
                    next_ckpt = (steps // freq + 1) * freq
                else:
                    recorder.write_state(steps)
            if interrupt.signum is not None:
                state["sessions"][-1]["interrupted"] = {"signal": interrupt.name,
                                                        "timesteps": steps}
                recorder.save_checkpoint(algo, steps)
                return interrupt
            recorder.save_final(algo, steps, target)
    finally:
        logger.close()
    return None
