"""The ``start_states`` hyperparameter in the SB3 backend: a reset-state curriculum on the
training envs only (docs/curriculum.md).

* :func:`prepare_bank`: the run folder's bank of reference states (``start_states.pkl``),
  recorded once on the training env's id and kwargs and reused (checked) on resume;
* :func:`make_curriculum_vec_env`: the training workers, each
  ``Monitor(StartStateCurriculum(gym.make(...)))`` (the validation env stays plain);
* :class:`CurriculumLogCallback`: the workers' curriculum statistics in the SB3 logger
  (``curriculum/*``) after every rollout, and each worker's frontier in
  ``start_states.jsonl``, from which a resumed run restores them
  (:func:`restore_frontiers`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.callbacks import BaseCallback

from run_tools.envs import make_vec_env
from run_tools.errors import UsageError
from train.hyperparams import StartStates

__all__ = ["BANK_FILE", "FRONTIER_LOG", "CurriculumLogCallback", "WrapInCurriculum",
           "make_curriculum_vec_env", "prepare_bank", "restore_frontiers"]

#: The run folder's bank of reference states, and the log of the workers' frontiers.
BANK_FILE = "start_states.pkl"
FRONTIER_LOG = "start_states.jsonl"


def prepare_bank(run_dir: Path, env_id: str, env_kwargs: dict[str, Any],
                 start_states: StartStates, seed: int, verbose: int = 1) -> Path:
    """The run's bank file: loaded and checked against the env if it is there (a resume),
    else recorded (scripted reference episodes of ``seed``'s reference-state block)."""
    from agents.reference_states import load_bank, record_bank, save_bank

    path = run_dir / BANK_FILE
    if path.is_file():
        bank = load_bank(path, env_id, env_kwargs)
        if bank.every != start_states.every or len(bank.trajectories) != start_states.episodes:
            raise UsageError(f"{path} holds {len(bank.trajectories)} trajectories of every "
                             f"{bank.every}th step; start_states asks for "
                             f"{start_states.episodes} of every {start_states.every}th")
        return path
    if verbose:
        print(f"start_states: recording {start_states.episodes} scripted reference "
              f"episodes on {env_id} into {path}", flush=True)
    bank = record_bank(env_id, env_kwargs, start_states.episodes, start_states.every, seed)
    save_bank(bank, path)
    if verbose:
        print(f"start_states: {bank.header()['states']} states of {len(bank.trajectories)} "
              f"episodes ({bank.tried} tried), {path.stat().st_size / 1e6:.1f} MB", flush=True)
    return path


class WrapInCurriculum:
    """The ``wrap`` hook of ``run_tools.envs.make_vec_env`` for a training worker: the
    curriculum between the env and its Monitor (the Monitor then records the curriculum's
    episodes as they ran). Picklable: each worker loads the bank from its file."""

    def __init__(self, bank_file: str, schedule: dict[str, Any], env_id: str,
                 env_kwargs: dict[str, Any] | None) -> None:
        self.bank_file = bank_file
        self.schedule = dict(schedule)
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})

    def __call__(self, env: gym.Env) -> gym.Env:
        from agents.reference_states import load_bank
        from grasp_env.wrappers.start_states import StartStateCurriculum

        bank = load_bank(self.bank_file, self.env_id, self.env_kwargs)
        return StartStateCurriculum(env, bank.trajectories, **self.schedule)


def make_curriculum_vec_env(env_id: str, n_envs: int, env_kwargs: dict[str, Any],
                            bank_file: Path, start_states: StartStates, vec_env: str,
                            monitor_dir: Path, monitor_prefix: str,
                            mujoco_log: Path | None) -> Any:
    """``run_tools.envs.make_vec_env`` with every worker in the curriculum
    (:class:`WrapInCurriculum`); a bad bank fails on the first env, built in this process."""
    wrap = WrapInCurriculum(str(bank_file), start_states.wrapper_kwargs(), env_id, env_kwargs)
    return make_vec_env(env_id, n_envs, env_kwargs, vec_env, monitor_dir=monitor_dir,
                        monitor_prefix=monitor_prefix, mujoco_log=mujoco_log, wrap=wrap)


def restore_frontiers(venv: Any, run_dir: Path, timesteps: int) -> list[int] | None:
    """Put each worker's frontier where the run's log had it at the last rollout that
    ended at or before ``timesteps`` (the checkpoint resumed from); None if the log has no
    such rollout or another worker count."""
    path = run_dir / FRONTIER_LOG
    if not path.is_file():
        return None
    frontiers = None
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:  # a line cut by a kill
            continue
        if record.get("timesteps", math.inf) <= timesteps:
            frontiers = record.get("frontiers")
    if not isinstance(frontiers, list) or len(frontiers) != venv.num_envs:
        return None
    for rank, frontier in enumerate(frontiers):
        venv.env_method("set_frontier", int(frontier), indices=[rank])
    return [int(f) for f in frontiers]


class CurriculumLogCallback(BaseCallback):
    """After every rollout: ``curriculum/frontier`` (mean over the workers),
    ``curriculum/frontier_min`` and ``_max``, ``curriculum/success_rate`` (mean of the
    workers' success at their frontier, those with a record), ``curriculum/state_starts``
    and ``curriculum/moves`` (sums over the workers, this training session); and one line
    of the workers' frontiers in ``log_file``."""

    def __init__(self, log_file: Path) -> None:
        super().__init__(0)
        self.log_file = Path(log_file)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        stats = self.training_env.env_method("stats")
        frontiers = [s["frontier"] for s in stats]
        rates = [s["success_rate"] for s in stats if not math.isnan(s["success_rate"])]
        record = self.logger.record
        record("curriculum/frontier", sum(frontiers) / len(frontiers))
        record("curriculum/frontier_min", min(frontiers))
        record("curriculum/frontier_max", max(frontiers))
        if rates:
            record("curriculum/success_rate", sum(rates) / len(rates))
        record("curriculum/state_starts", sum(s["state_starts"] for s in stats))
        record("curriculum/moves", sum(s["moves"] for s in stats))
        line = json.dumps({"timesteps": int(self.num_timesteps),
                           "frontiers": [int(f) for f in frontiers]})
        with self.log_file.open("a") as handle:
            handle.write(line + "\n")
