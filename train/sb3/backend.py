"""The SB3 backend of ``python -m train``: PPO (stable-baselines3) in a self-describing run folder.

Run folder layout::

    config.yaml          resolved TrainConfig + hyperparameters + env kwargs (+ seed)
    command.txt          exact command line of every session (first run, then each resume)
    versions.json        package versions and git commit of the first session
    seed.txt             the run seed
    state.json           timesteps, latest checkpoint, best reward, wall-clock per session
    final_model.zip      + vecnormalize.pkl           (end of the latest session)
    best_model.zip       + best_vecnormalize.pkl      (best validation mean reward)
    checkpoints/model_<N>_steps.zip + vecnormalize_<N>_steps.pkl
    logs/session_<k>/    progress.csv, TensorBoard events, evaluations.npz
    logs/mujoco_warnings.log   MuJoCo's warnings of every process (if any)
    start_states.pkl     with the start_states hyperparameter: the bank of reference states
    start_states.jsonl   ... and each training worker's curriculum frontier per rollout
    monitor/             per-worker Monitor CSVs (episode return/length/time)
    .lock                pid and host of the training writing the folder (one at a time)

Ctrl-C / SIGTERM save a checkpoint of the moment and exit with 130 / 143 (see
docs/training.md). Model files are SB3 zips holding pickles: load only files you trust.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from run_tools.argparse_bridge import parse_key_values
from run_tools.checkpoints import check_spaces, load_ppo
from run_tools.envs import ensure_env_registered, make_env
from run_tools.errors import CheckpointError, UsageError
from run_tools.provenance import collect_versions
from run_tools.runtime import (
    InterruptFlag,
    check_device,
    route_mujoco_warnings,
    set_torch_threads,
)
from run_tools.seeds import (
    check_n_envs,
    check_seed,
    set_global_seed,
    train_env_seed,
    validation_seed,
)
from train.backend import Backend, RunPlan
from train.hyperparams import load_hyperparams, resolve_hyperparams
from train.run_folder import (
    MUJOCO_LOG,
    checkpoint_timesteps,
    command_line,
    merge_resumed_config,
    new_run_dir,
    read_resume_state,
    read_saved_config,
    remove_new_run,
    session_record,
    write_start_files,
)
from train.sb3.config import RUN_IDENTITY_FIELDS, TrainConfig

DESCRIPTION = (
    "Train PPO (stable-baselines3) on a Gymnasium env with a Box action space. "
    "Writes a run folder with config, command, versions, checkpoints, logs and models. "
    "Checkpoints are pickles: load only trusted files. First argument --backend rllib: "
    "PPO on Ray RLlib instead (python -m train --backend rllib --help)."
)


@dataclasses.dataclass
class Sb3Learner:
    """The PPO model of a session and the envs it trains and validates on."""

    model: Any
    venv: Any
    eval_env: Any


class Sb3Backend(Backend):
    """PPO from stable-baselines3 on SubprocVecEnv/DummyVecEnv workers."""

    name = "sb3"
    config_class = TrainConfig
    description = DESCRIPTION
    written_folders = ("checkpoints", "logs", "monitor")

    def plan(self, cfg: TrainConfig, given: set[str]) -> RunPlan:
        cfg.validate()
        check_device(cfg.device)
        if cfg.resume is not None:
            run_dir, cfg, raw, state = _prepare_resume(cfg, given)
            ensure_env_registered(cfg.env)
        else:
            run_dir, raw, state = _prepare_new_run(cfg)
        hp = resolve_hyperparams(raw)
        # the worker count is checked here, before anything is written
        check_n_envs(cfg.n_envs or hp.n_envs or 1)
        return RunPlan.settle(run_dir, cfg, raw, hp, state, "the hyperparameters")

    def start(self, plan: RunPlan) -> Sb3Learner:
        import warnings

        # The validation env is deliberately a single-process DummyVecEnv while training
        # uses SubprocVecEnv; SB3 warns about the type difference, which is harmless here.
        warnings.filterwarnings("ignore",
                                message="Training and eval env are not of the same type")
        cfg, hp = plan.cfg, plan.hp
        # On resume, load (and so validate) the checkpoint before any worker starts.
        model = stats = None
        if plan.resuming:
            model, stats = _load_resume_point(plan.run_dir, plan.state, hp, cfg.device,
                                              plan.start)
        make_env(cfg.env, plan.env_kwargs).close()  # bad env kwargs fail here
        route_mujoco_warnings(plan.run_dir / MUJOCO_LOG)
        bank = None
        if hp.start_states is not None:
            from train.sb3.curriculum import prepare_bank

            bank = prepare_bank(plan.run_dir, cfg.env, plan.env_kwargs, hp.start_states,
                                cfg.seed, cfg.verbose)
        set_torch_threads(cfg.torch_threads)
        set_global_seed(cfg.seed + plan.session)
        venv, eval_env, model = _build(cfg, hp, plan.run_dir, plan.state, plan.session,
                                       _n_envs(plan), plan.env_kwargs, model, stats, bank)
        if bank is not None and plan.resuming:
            from train.sb3.curriculum import restore_frontiers

            frontiers = restore_frontiers(venv, plan.run_dir, plan.start)
            if cfg.verbose:
                print(f"start_states: frontiers {frontiers or 'from the start'} "
                      f"(resumed at {plan.start} timesteps)", flush=True)
        return Sb3Learner(model, venv, eval_env)

    def write_run_files(self, plan: RunPlan, learner: Sb3Learner, argv: list[str]) -> None:
        cfg, hp = plan.cfg, plan.hp
        cmd = command_line(argv)
        config = {
            "train_config": cfg.to_dict(),
            "resolved": {"env_id": cfg.env, "n_envs": _n_envs(plan), "timesteps": plan.target,
                         "seed": cfg.seed, "env_kwargs": plan.env_kwargs,
                         "normalize": hp.normalize,
                         "train_env_seed": train_env_seed(cfg.seed, 0),
                         "validation_seed": validation_seed(cfg.seed),
                         "start_states": _start_states_record(hp.start_states)},
            "hyperparameters": plan.raw,
        }
        versions = collect_versions()
        write_start_files(plan.run_dir, cmd, config, cfg.seed, versions, plan.resuming)
        plan.state["sessions"].append(session_record(plan.session, cmd, plan.start, versions))

    def learn(self, plan: RunPlan, learner: Sb3Learner) -> InterruptFlag | None:
        return _learn(plan.cfg, learner.model, learner.venv, learner.eval_env, plan.run_dir,
                      plan.state, plan.session, plan.target, plan.start, plan.resuming,
                      plan.hp.start_states is not None)

    def close(self, learner: Sb3Learner) -> None:
        _close_quietly(learner.venv)
        _close_quietly(learner.eval_env)

    def undo_failed_start(self, plan: RunPlan, created: bool) -> None:
        if plan.resuming:  # the monitor files of this training session
            for path in (plan.run_dir / "monitor").glob(f"session_{plan.session:03d}_*"):
                path.unlink(missing_ok=True)
        else:
            remove_new_run(plan.run_dir, created)


def _n_envs(plan: RunPlan) -> int:
    return plan.cfg.n_envs or plan.hp.n_envs or 1


def _start_states_record(start_states: Any) -> dict[str, Any] | None:
    """What config.yaml says of the curriculum (None: none; the training envs are plain)."""
    if start_states is None:
        return None
    from train.sb3.curriculum import BANK_FILE

    return {"bank": BANK_FILE, "episodes": start_states.episodes, "every": start_states.every,
            "schedule": start_states.wrapper_kwargs(), "wraps": "training envs only"}


def _prepare_new_run(cfg: TrainConfig) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    ensure_env_registered(cfg.env)
    check_seed(cfg.seed)
    overrides = parse_key_values(cfg.hp, "--hp")
    raw = load_hyperparams(cfg.hyperparams, cfg.env, overrides)
    if cfg.init_policy is not None:
        from run_tools.checkpoints import resolve_checkpoint

        resolve_checkpoint(cfg.init_policy, "auto", arg="--init-policy")
        if cfg.bc_weight > 0:
            demonstrations_of(cfg.init_policy)
    run_dir = new_run_dir(cfg.run_dir, cfg.env, cfg.seed)
    state: dict[str, Any] = {"num_timesteps": 0, "checkpoint": None, "vecnormalize": None,
                             "best_mean_reward": None, "sessions": [], "wall_clock_s": 0.0}
    return run_dir, raw, state


def _prepare_resume(
    cfg: TrainConfig, given: set[str]
) -> tuple[Path, TrainConfig, dict[str, Any], dict[str, Any]]:
    arg = Path(cfg.resume)
    run_dir = arg.parent.parent if arg.is_file() and arg.parent.name == "checkpoints" else arg
    saved = read_saved_config(run_dir)
    merged, raw = merge_resumed_config(TrainConfig, saved, cfg, given, RUN_IDENTITY_FIELDS,
                                       run_dir)
    state = read_resume_state(run_dir)
    if arg.is_file():  # an explicit checkpoint inside the run folder
        steps = checkpoint_timesteps(arg)
        if steps is None or not arg.name.startswith("model_") or arg.suffix != ".zip":
            raise UsageError(f"--resume: {arg} is not a checkpoints/model_<N>_steps.zip file")
        state["checkpoint"] = str(arg.relative_to(run_dir))
        vn = arg.with_name(arg.name.replace("model_", "vecnormalize_").replace(".zip", ".pkl"))
        state["vecnormalize"] = str(vn.relative_to(run_dir)) if vn.is_file() else None
        state["num_timesteps"] = steps
    return run_dir, merged, raw, state


def _load_resume_point(run_dir: Path, state: dict[str, Any], hp: Any, device: str,
                       start: int) -> tuple[Any, Any]:
    """The checkpointed model and VecNormalize statistics that a resume continues from."""
    from run_tools.checkpoints import load_vecnormalize

    ckpt = run_dir / state["checkpoint"]
    custom = {"learning_rate": hp.ppo_kwargs.get("learning_rate", 3e-4),
              "clip_range": hp.ppo_kwargs.get("clip_range", 0.2)}
    model = load_ppo(ckpt, device=device, custom_objects=custom)
    if int(model.num_timesteps) != start:
        raise CheckpointError(f"{ckpt} holds {model.num_timesteps} timesteps, "
                              f"state.json says {start}")
    stats = None
    if hp.normalize is not None:
        if not state.get("vecnormalize"):
            raise CheckpointError(f"--resume: {run_dir} uses normalize but its state.json "
                                  "names no VecNormalize statistics")
        stats = load_vecnormalize(run_dir / state["vecnormalize"])
    return model, stats


def _build(cfg: TrainConfig, hp: Any, run_dir: Path, state: dict[str, Any], session: int,
           n_envs: int, env_kwargs: dict[str, Any], model: Any, stats: Any,
           bank: Path | None = None) -> tuple[Any, Any, Any]:
    """Training env (normalised as configured; with ``bank``, each worker in the
    reset-state curriculum), validation env (always plain) and the PPO model; on failure
    both envs are closed again."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from run_tools.envs import make_vec_env

    mujoco_log = run_dir / MUJOCO_LOG
    monitor_prefix = f"session_{session:03d}"
    if bank is not None:
        from train.sb3.curriculum import make_curriculum_vec_env

        venv = make_curriculum_vec_env(cfg.env, n_envs, env_kwargs, bank, hp.start_states,
                                       cfg.vec_env, run_dir / "monitor", monitor_prefix,
                                       mujoco_log)
    else:
        venv = make_vec_env(cfg.env, n_envs, env_kwargs, cfg.vec_env,
                            monitor_dir=run_dir / "monitor", monitor_prefix=monitor_prefix,
                            mujoco_log=mujoco_log)
    eval_env = None
    try:
        if hp.normalize is not None:
            if stats is not None:
                check_spaces(stats.observation_space, stats.action_space, venv,
                             run_dir / state["vecnormalize"], cfg.env)
                stats.set_venv(venv)
                stats.training = True
                stats.norm_reward = bool(hp.normalize.get("norm_reward", True))
                venv = stats
            else:
                venv = VecNormalize(venv, **hp.normalize)
        if cfg.eval_freq > 0:
            eval_env = make_vec_env(cfg.env, 1, env_kwargs, "dummy", mujoco_log=mujoco_log)
            if hp.normalize is not None:
                norm_kwargs = {k: v for k, v in hp.normalize.items() if k != "norm_reward"}
                eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                        **norm_kwargs)
        if model is not None:
            check_spaces(model.observation_space, model.action_space, venv,
                         run_dir / state["checkpoint"], cfg.env)
            model.set_env(venv)
            model.verbose = cfg.verbose
        else:
            try:
                model = PPO(env=venv, verbose=cfg.verbose, device=cfg.device, **hp.ppo_kwargs)
            except (ValueError, TypeError, RuntimeError, AssertionError) as exc:
                msg = " ".join(str(exc).split())[:300]
                raise UsageError(f"PPO rejected the hyperparameters of {cfg.env!r} "
                                 f"({type(exc).__name__}: {msg})") from None
            if cfg.init_policy is not None:
                start_from_policy(model, venv, cfg.init_policy, cfg.env, cfg.device)
    except BaseException:
        _close_quietly(eval_env)
        _close_quietly(venv)
        raise
    return venv, eval_env, model


def demonstrations_of(init_policy: str) -> Path:
    """The labelled transitions a behaviour-cloning run folder was fitted to."""
    from train.bc import TRAINING_DATA

    folder = Path(init_policy)
    folder = folder if folder.is_dir() else folder.parent
    path = folder / TRAINING_DATA
    if not path.is_file():
        raise UsageError(f"--bc-weight: {path} not found (--init-policy must be a python -m "
                         "train.bc run folder)")
    return path


def start_from_policy(model: Any, venv: Any, path: str, env_id: str, device: str) -> None:
    """Copy a saved policy's weights but its log std (which stays the run's
    ``log_std_init``), and its VecNormalize observation statistics, which then stay fixed
    (``run_tools.normalization``), into a new PPO model: the start of a run from behaviour
    cloning. The spaces and every network tensor's name and shape must match
    (UsageError / CheckpointError naming the file)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from run_tools.checkpoints import load_vecnormalize, resolve_checkpoint
    from run_tools.normalization import FrozenRunningMeanStd

    files = resolve_checkpoint(path, "auto", arg="--init-policy")
    source = load_ppo(files.model, device=device)
    check_spaces(source.observation_space, source.action_space, venv, files.model, env_id)
    theirs, ours = source.policy.state_dict(), model.policy.state_dict()
    if {k: tuple(v.shape) for k, v in theirs.items()} != {
            k: tuple(v.shape) for k, v in ours.items()}:
        diff = sorted(set(theirs) ^ set(ours)) or [
            k for k in ours if tuple(ours[k].shape) != tuple(theirs[k].shape)]
        raise UsageError(f"--init-policy {files.model}: its policy network does not match the "
                         f"hyperparameters' policy_kwargs (differs in {', '.join(diff[:4])})")
    # the exploration noise is this run's choice (log_std_init), not the clone's: behaviour
    # cloning fits only the mean action
    theirs = {k: v for k, v in theirs.items() if k != "log_std"}
    model.policy.load_state_dict(theirs, strict=False)
    if isinstance(venv, VecNormalize):
        if files.vecnormalize is None:
            raise CheckpointError(f"--init-policy {files.model}: no VecNormalize statistics "
                                  "beside it, but this run normalises observations")
        stats = load_vecnormalize(files.vecnormalize)
        venv.obs_rms = FrozenRunningMeanStd.of(stats.obs_rms)


def _learn(cfg: TrainConfig, model: Any, venv: Any, eval_env: Any, run_dir: Path,
           state: dict[str, Any], session: int, target: int, start: int,
           resuming: bool, curriculum: bool = False) -> InterruptFlag | None:
    """Train up to ``target`` timesteps; return the interrupt (after saving) if one came."""
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure

    from train.sb3.callbacks import (
        AtomicCheckpointCallback,
        BCRegularizer,
        FreezeActorCallback,
        InfoMetricsCallback,
        SaveBestCallback,
        SeededEvalCallback,
        StopOnInterrupt,
    )
    from train.sb3.recorder import RunRecorder

    venv.seed(train_env_seed(cfg.seed, session))
    formats = ["csv", "tensorboard"] + (["stdout"] if cfg.verbose else [])
    log_dir = run_dir / "logs" / f"session_{session:03d}"
    model.set_logger(configure(str(log_dir), formats))
    recorder = RunRecorder(run_dir, state)
    interrupt = InterruptFlag()
    callbacks: list[Any] = [
        StopOnInterrupt(interrupt),
        AtomicCheckpointCallback(recorder, cfg.checkpoint_freq, verbose=cfg.verbose),
        InfoMetricsCallback(),
    ]
    if curriculum:
        from train.sb3.curriculum import FRONTIER_LOG, CurriculumLogCallback

        callbacks.append(CurriculumLogCallback(run_dir / FRONTIER_LOG))
    if cfg.freeze_actor_steps > 0:
        callbacks.append(FreezeActorCallback(cfg.freeze_actor_steps))
    if cfg.bc_weight > 0:
        callbacks.append(BCRegularizer(demonstrations_of(cfg.init_policy), cfg.bc_weight,
                                       cfg.bc_batches, target,
                                       not_before=cfg.freeze_actor_steps))
    if eval_env is not None:
        eval_cb = SeededEvalCallback(
            eval_env,
            validation_seed=validation_seed(cfg.seed),
            eval_every=cfg.eval_freq,
            callback_on_new_best=SaveBestCallback(recorder),
            n_eval_episodes=cfg.eval_episodes,
            log_path=str(log_dir),
            best_model_save_path=None,
            deterministic=True,
            verbose=cfg.verbose,
        )
        if state.get("best_mean_reward") is not None:
            eval_cb.best_mean_reward = float(state["best_mean_reward"])
        callbacks.append(eval_cb)
    recorder.write_state(model)  # the session is on record before the first step
    with interrupt:
        model.learn(
            total_timesteps=target - start,
            callback=CallbackList(callbacks),
            reset_num_timesteps=not resuming,
            progress_bar=cfg.progress_bar,
        )
        if interrupt.signum is not None:
            recorder.save_interrupted(model, interrupt.name)
            return interrupt
        recorder.save_final(model, target)
    return None


def _close_quietly(env: Any) -> None:
    """Close a VecEnv without masking the real error (after Ctrl-C the workers may be gone)."""
    if env is None:
        return
    try:
        env.close()
    except (EOFError, BrokenPipeError, ConnectionResetError, OSError):
        pass
