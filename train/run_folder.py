"""The run-folder steps every training backend shares: where a new run goes, the checks of
a new or resumed folder, and the files and session records written at its start.

Both backends write the same layout (docs/training.md): ``config.yaml``, ``command.txt``,
``versions.json``, ``seed.txt``, ``state.json`` with one record per training session,
``checkpoints/`` and ``logs/session_<k>/``.
"""

from __future__ import annotations

import datetime
import json
import re
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from run_tools.atomic import atomic_write_text
from run_tools.checkpoints import read_state
from run_tools.errors import CheckpointError, UsageError
from run_tools.run_lock import LOCK_FILE, ensure_unlocked, holds_run_files

#: MuJoCo's warnings of every process of a run (instead of MUJOCO_LOG.TXT in the cwd).
MUJOCO_LOG = Path("logs") / "mujoco_warnings.log"
CONFIG_FILE = "config.yaml"
COMMAND_FILE = "command.txt"
STATE_FILE = "state.json"


def check_run_flags(env: str | None, resume: object, run_dir: object,
                    timesteps: int | None) -> None:
    """The run-folder flags every backend shares: an env or a run to resume, no --run-dir
    with --resume, a positive step target (UsageError naming the flag)."""
    if env is None and resume is None:
        raise UsageError("--env is required (or --resume RUN_DIR)")
    if resume is not None and run_dir is not None:
        raise UsageError("--run-dir cannot be combined with --resume (the run folder is "
                         "the resumed one)")
    if timesteps is not None and timesteps <= 0:
        raise UsageError(f"--timesteps must be positive, got {timesteps}")


def default_run_dir(env_id: str, seed: int) -> Path:
    """``runs/<env>_s<seed>_<UTC time>``: where a run goes without ``--run-dir``."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", env_id.rpartition(":")[2])
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{slug}_s{seed}_{stamp}"


def command_line(argv: list[str], backend_args: tuple[str, ...] = ()) -> str:
    """The command that reproduces this invocation, as recorded in command.txt."""
    return shlex.join([Path(sys.executable).name, "-m", "train", *backend_args, *argv])


def new_run_dir(run_dir: str | None, env_id: str, seed: int) -> Path:
    """The folder of a new run: ``--run-dir`` (absent or empty) or the default one."""
    folder = Path(run_dir) if run_dir else default_run_dir(env_id, seed)
    if folder.exists() and holds_run_files(folder):
        ensure_unlocked(folder, "--run-dir")
        raise UsageError(f"--run-dir {folder} exists and is not empty "
                         f"(use --resume {folder} to continue it)")
    return folder


def read_saved_config(run_dir: Path) -> dict[str, Any]:
    """A resumed run's config.yaml (UsageError when there is none or it is not YAML)."""
    ensure_unlocked(run_dir, "--resume")
    path = run_dir / CONFIG_FILE
    if not path.is_file():
        raise UsageError(f"--resume: {path} not found (not a run folder)")
    try:
        saved = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise UsageError(f"--resume: {path} is not a valid run config ({exc})") from None
    if not isinstance(saved, dict):
        raise UsageError(f"--resume: {path} is not a valid run config (not a mapping)")
    return saved


def merge_resumed_config(config_class: type, saved: dict[str, Any], cfg: Any, given: set[str],
                         identity_fields: tuple[str, ...], run_dir: Path
                         ) -> tuple[Any, dict[str, Any]]:
    """The resumed run's saved arguments with those given now that may change, and its
    saved hyperparameters; a changed identity field (what the run is) is a UsageError
    naming the flag and config.yaml."""
    path = run_dir / CONFIG_FILE
    try:
        saved_cfg = config_class(**saved["train_config"])
        raw = saved["hyperparameters"]
    except (KeyError, TypeError) as exc:
        raise UsageError(f"--resume: {path} is not a valid run config ({exc})") from None
    for name in identity_fields:
        if name in given and getattr(cfg, name) != getattr(saved_cfg, name):
            raise UsageError(f"--{name.replace('_', '-')} {getattr(cfg, name)!r} conflicts "
                             f"with the resumed run's {getattr(saved_cfg, name)!r} ({path})")
    merged = config_class(**{
        **saved_cfg.to_dict(),
        **{k: getattr(cfg, k) for k in given if k not in identity_fields},
        "resume": str(run_dir),
        "run_dir": str(run_dir),
    })
    return merged, raw


#: A checkpoint's name, which holds its timestep count: SB3's ``model_<N>_steps.zip``,
#: RLlib's ``algo_<N>_steps`` folder.
CHECKPOINT_NAME = re.compile(r"(?:model|algo)_(\d+)_steps(?:\.zip)?")


def checkpoint_timesteps(checkpoint: str | Path) -> int | None:
    """The timestep count in a checkpoint's file name; None for a name of another form."""
    match = CHECKPOINT_NAME.fullmatch(Path(checkpoint).name)
    return None if match is None else int(match.group(1))


def read_resume_state(run_dir: Path) -> dict[str, Any]:
    """The resumed run's state.json, which must name a checkpoint.

    Its ``num_timesteps`` is the checkpoint's count. A folder written before state.json kept
    them equal may hold a count recorded after the checkpoint (a best-model save or a
    progress record of a session that was killed later): the checkpoint's name is then
    trusted, with a warning, since it is what the run continues from."""
    state = read_state(run_dir)
    if state is None or not state.get("checkpoint"):
        raise CheckpointError(f"--resume: {run_dir / STATE_FILE} names no checkpoint yet "
                              "(the run stopped before its first checkpoint; remove the "
                              "folder to start it again)")
    steps = checkpoint_timesteps(state["checkpoint"])
    if steps is not None and steps != state.get("num_timesteps"):
        print(f"warning: {run_dir / STATE_FILE} records {state.get('num_timesteps')} "
              f"timesteps but its checkpoint {state['checkpoint']} holds {steps}; resuming "
              "from the checkpoint", file=sys.stderr)
        state["num_timesteps"] = steps
    return state


def check_target(target: int | None, start: int, resuming: bool, run_dir: Path,
                 where: str) -> int:
    """The run's timestep target: given, above the steps a resumed run has done."""
    if target is None:
        raise UsageError(f"--timesteps is required (no n_timesteps in {where})")
    if resuming and target <= start:
        raise UsageError(f"--timesteps {target} is not above the run's {start} timesteps "
                         f"({run_dir}); pass a larger --timesteps to continue")
    return int(target)


def write_start_files(run_dir: Path, cmd: str, config: dict[str, Any], seed: int,
                      versions: dict[str, Any], resuming: bool) -> None:
    """command.txt (appended to on resume); for a new run also config.yaml, seed.txt and
    versions.json."""
    if resuming:
        with open(run_dir / COMMAND_FILE, "a") as fh:
            fh.write(cmd + "\n")
        return
    atomic_write_text(run_dir / COMMAND_FILE, cmd + "\n")
    atomic_write_text(run_dir / CONFIG_FILE, yaml.safe_dump(config, sort_keys=False))
    atomic_write_text(run_dir / "seed.txt", f"{seed}\n")
    atomic_write_text(run_dir / "versions.json", json.dumps(versions, indent=2) + "\n")


def session_record(session: int, cmd: str, start: int, versions: dict[str, Any],
                   **extra: Any) -> dict[str, Any]:
    """The state.json entry of a training session, before its first step."""
    return {"session": session,
            "started_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "command": cmd, "start_timesteps": start, "end_timesteps": start,
            "wall_clock_s": 0.0, **extra, "versions": versions}


def remove_new_run(run_dir: Path, created: bool) -> None:
    """After a failed start of a new run: remove the folder, or empty it again when it
    existed empty before (its lock file stays for the lock to remove)."""
    if created:
        shutil.rmtree(run_dir, ignore_errors=True)
        return
    for path in run_dir.iterdir():
        if path.name != LOCK_FILE:
            shutil.rmtree(path) if path.is_dir() else path.unlink()


class SessionState:
    """``state.json`` during one training session, written atomically (a reader sees the old
    file or the new one).

    Its ``num_timesteps`` and the checkpoint keys (``checkpoint`` and the files saved with
    it) describe the latest complete checkpoint - what ``--resume`` continues from, after a
    kill at any moment - and change only in :meth:`write_checkpoint`, called once the
    checkpoint's files are written. Every write also records the session's progress
    (``end_timesteps``, which may be ahead of the checkpoint), its wall-clock and the run's,
    and the other keys of the state (best-model bookkeeping, ``finished``)."""

    def __init__(self, run_dir: Path, state: dict[str, Any]) -> None:
        self.run_dir, self.state = Path(run_dir), state
        self.started = time.monotonic()
        self.wall_clock_before = float(state.get("wall_clock_s", 0.0))

    def write(self, steps: int) -> None:
        """Record the session's progress at ``steps``; the resume point stays as it is."""
        elapsed = time.monotonic() - self.started
        self.state["sessions"][-1].update(wall_clock_s=round(elapsed, 3),
                                          end_timesteps=int(steps))
        self.state["wall_clock_s"] = round(self.wall_clock_before + elapsed, 3)
        atomic_write_text(self.run_dir / STATE_FILE, json.dumps(self.state, indent=2))

    def write_checkpoint(self, steps: int, files: dict[str, str | None]) -> None:
        """Make the complete checkpoint of ``steps`` (``files``: state key -> path relative
        to the run folder, already written) the run's resume point."""
        self.state.update(files)
        self.state["num_timesteps"] = int(steps)
        self.write(steps)
