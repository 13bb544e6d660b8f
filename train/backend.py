"""The one interface behind ``python -m train``: a :class:`Backend` plans, starts, trains,
checkpoints and closes a training session of a run folder; :func:`run_training` runs one.

What every backend shares lives in :func:`run_training`, once: nothing is written before the
plan is complete (arguments, hyperparameters, the folder and, on resume, the saved state),
every folder the run writes into is checked writable, the run folder is locked for this
process (:mod:`run_tools.run_lock`: one writer), a start that fails is undone, and an
interrupt (saved by the backend) becomes :class:`run_tools.errors.Interrupted`.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

from run_tools.argparse_bridge import parse_dataclass, parse_key_values
from run_tools.errors import Interrupted
from run_tools.run_lock import RunFolderLock
from run_tools.runtime import InterruptFlag
from run_tools.writable import check_writable
from train.run_folder import check_target


@dataclasses.dataclass
class RunPlan:
    """One training session of a run, settled before anything is written."""

    run_dir: Path
    cfg: Any  # the backend's arguments (on resume: the saved ones, merged with those given)
    raw: dict[str, Any]  # the hyperparameters as config.yaml records them
    hp: Any  # the same, resolved by the backend
    state: dict[str, Any]  # state.json's content, updated as training goes
    session: int
    start: int  # timesteps done before this training session
    target: int  # timesteps at the end of this training session
    env_kwargs: dict[str, Any]

    @property
    def resuming(self) -> bool:
        return self.cfg.resume is not None

    @classmethod
    def settle(cls, run_dir: Path, cfg: Any, raw: dict[str, Any], hp: Any,
               state: dict[str, Any], where: str) -> RunPlan:
        """The plan of a prepared run: the timestep target (``--timesteps``, else
        ``n_timesteps`` of the hyperparameters ``where`` names; above the steps done on
        resume) and the env kwargs (the hyperparameters', then ``--env-kwargs``)."""
        start = int(state["num_timesteps"]) if cfg.resume is not None else 0
        target = check_target(cfg.timesteps or hp.n_timesteps, start, cfg.resume is not None,
                              run_dir, where)
        env_kwargs = {**hp.env_kwargs, **parse_key_values(cfg.env_kwargs, "--env-kwargs")}
        return cls(run_dir=run_dir, cfg=cfg, raw=raw, hp=hp, state=state,
                   session=len(state["sessions"]), start=start, target=target,
                   env_kwargs=env_kwargs)


class Backend(ABC):
    """One training library behind ``python -m train --backend NAME``."""

    #: the ``--backend`` value
    name: ClassVar[str]
    #: the dataclass of its command-line arguments (one flag per field)
    config_class: ClassVar[type]
    description: ClassVar[str]
    #: what comes between ``python -m train`` and the arguments in a recorded command
    command_args: ClassVar[tuple[str, ...]] = ()
    #: the folders inside the run folder it writes into (checked writable before a start)
    written_folders: ClassVar[tuple[str, ...]] = ("checkpoints", "logs")

    @property
    def prog(self) -> str:
        return " ".join(("python -m train", *self.command_args))

    def parse(self, argv: list[str]) -> tuple[Any, set[str]]:
        """The arguments and the names of the fields given on the command line."""
        return parse_dataclass(self.config_class, argv, prog=self.prog,
                               description=self.description)

    @abstractmethod
    def plan(self, cfg: Any, given: set[str]) -> RunPlan:
        """Check everything that can be checked without writing a file."""

    @abstractmethod
    def start(self, plan: RunPlan) -> Any:
        """Load the resume point or build a new learner, with its envs; on failure, close
        what was opened and raise."""

    @abstractmethod
    def write_run_files(self, plan: RunPlan, learner: Any, argv: list[str]) -> None:
        """command.txt (and, for a new run, config.yaml, seed.txt, versions.json), and this
        session's record in ``plan.state``."""

    @abstractmethod
    def learn(self, plan: RunPlan, learner: Any) -> InterruptFlag | None:
        """Train up to ``plan.target``, checkpointing; save and return an interrupt."""

    @abstractmethod
    def close(self, learner: Any) -> None:
        """Release the learner's envs and workers (also after an error)."""

    @abstractmethod
    def undo_failed_start(self, plan: RunPlan, created: bool) -> None:
        """After :meth:`start` failed: leave the folder as it was before (``created``: this
        process created it)."""

    def resume_hint(self, plan: RunPlan) -> str:
        return (f"{self.prog} --resume {plan.run_dir} --timesteps {plan.target}")


def run_training(backend: Backend, cfg: Any, argv: list[str],
                 given: set[str] | None = None) -> Path:
    """Run (or resume) one training session with ``backend``; return the run folder.

    A start that fails removes a new run folder (a resumed one is left as it was), so a
    retry with the same ``--run-dir`` works. SIGINT/SIGTERM during training stop it at the
    next step, the backend saves a checkpoint, and :class:`Interrupted` is raised.
    """
    plan = backend.plan(cfg, given or set())
    run_dir = plan.run_dir
    check_writable(run_dir, backend.written_folders)
    created = not run_dir.exists()
    run_dir.mkdir(parents=True, exist_ok=True)
    with RunFolderLock(run_dir, "--resume" if plan.resuming else "--run-dir"):
        try:
            learner = backend.start(plan)
        except BaseException:
            backend.undo_failed_start(plan, created)
            raise
        try:
            backend.write_run_files(plan, learner, argv)
            interrupted = backend.learn(plan, learner)
        finally:
            backend.close(learner)
    state = plan.state
    if interrupted is not None:
        raise Interrupted(interrupted.signum, (
            f"{interrupted.name}: checkpoint {state['checkpoint']} saved at "
            f"{state['num_timesteps']} timesteps in {run_dir}; continue with "
            f"{backend.resume_hint(plan)}"))
    print(f"run folder: {run_dir} ({state['num_timesteps']} timesteps, "
          f"{state['wall_clock_s']:.1f} s total)")
    return run_dir
