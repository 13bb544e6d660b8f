"""Helpers shared by the ``train`` and ``eval`` command-line tools.

One place for everything both CLIs need, so they cannot drift apart: env-id checks, the
seeding scheme, vectorised env construction, atomic file writes, checkpoint resolution and
loading (with errors that name the file), package versions, and the dataclass -> argparse
bridge used by both CLIs.

Security: SB3 checkpoints (``*.zip``) and VecNormalize statistics (``*.pkl``) contain
pickles. Unpickling runs arbitrary code, so load only files you trust (your own runs or the
ones shipped in this repository).

Seeding scheme (all seeds are non-negative integers; the blocks never overlap):

* training worker ``rank`` of training session ``session`` (0 for the first run, 1 for the
  first resume, ...) is seeded once with ``seed * 100_000 + session * 100 + rank``; every later
  episode of that worker continues its RNG stream. Seeds are < 1e10.
* the validation env used by the EvalCallback during training is re-seeded before every
  evaluation with ``1e10 + seed * 100_000`` (a fixed validation set, so "best model" compares
  like with like);
* ``python -m eval`` resets episode ``i`` with ``2e10 + seed * 1_000_000 + i``: held out from
  both of the above by construction.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import importlib
import json
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import types
import typing
import zipfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO, Any

import gymnasium as gym
import numpy as np
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]

from grasp_env.envs.info import METRIC_KEYS, REWARD_PREFIX  # noqa: E402  (the env's contract)

MAX_SEED = 100_000  # exclusive; keeps the seed blocks below disjoint
MAX_ENVS = 100
MAX_SESSIONS = 1_000
MAX_EVAL_EPISODES = 1_000_000
VALIDATION_SEED_BASE = 10**10
EVAL_SEED_BASE = 2 * 10**10


class UsageError(ValueError):
    """Bad user input (argument, file, env id): the CLIs print it as one ``error:`` line.

    Any other exception is a bug and keeps its traceback.
    """


class CheckpointError(UsageError):
    """A checkpoint or VecNormalize file is missing, corrupt or does not fit the env."""


# --------------------------------------------------------------------------- seeds
def check_seed(seed: int, arg: str = "--seed") -> int:
    """Validate a user seed; the range keeps train/validation/eval seed blocks disjoint."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise UsageError(f"{arg} must be an integer, got {seed!r}")
    if not 0 <= int(seed) < MAX_SEED:
        raise UsageError(f"{arg} must be in [0, {MAX_SEED}), got {seed}")
    return int(seed)


def train_env_seed(seed: int, session: int = 0) -> int:
    """Seed of training worker 0 in a session; worker ``rank`` gets this plus ``rank``."""
    check_seed(seed)
    if not 0 <= session < MAX_SESSIONS:
        raise UsageError(f"session must be in [0, {MAX_SESSIONS}), got {session}")
    return seed * 100_000 + session * 100


def validation_seed(seed: int) -> int:
    """Seed of the training-time validation env (EvalCallback)."""
    return VALIDATION_SEED_BASE + check_seed(seed) * 100_000


def eval_episode_seeds(seed: int, n_episodes: int) -> list[int]:
    """Reset seeds of the held-out evaluation episodes of ``python -m eval``."""
    check_seed(seed)
    if not 1 <= n_episodes <= MAX_EVAL_EPISODES:
        raise UsageError(f"--episodes must be in [1, {MAX_EVAL_EPISODES}], got {n_episodes}")
    base = EVAL_SEED_BASE + seed * 1_000_000
    return [base + i for i in range(n_episodes)]


def set_global_seed(seed: int) -> None:
    """Seed Python, NumPy and torch (torch only if it is importable)."""
    import random

    random.seed(seed)
    np.random.seed(seed % 2**32)  # noqa: NPY002 - seeds legacy-RNG users (e.g. SB3 utils)
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is a train dependency
        return
    torch.manual_seed(seed)


def set_torch_threads(n: int) -> None:
    """Limit torch's intra-op threads (``--torch-threads``).

    One thread is the default of both CLIs: the policies are small MLPs that gain nothing from
    intra-op parallelism, while spare threads spin against the env workers for the same cores.
    Measured on the 2-core machine under load: 1024 PPO steps on Pendulum took 1.7 s with one
    thread and 16.4 s with two.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise UsageError(f"--torch-threads must be a positive integer, got {n!r}")
    import torch

    torch.set_num_threads(n)


# --------------------------------------------------------------------------- envs
def ensure_env_registered(env_id: str, arg: str = "--env") -> str:
    """Make sure ``env_id`` is registered and return the id to pass to ``gym.make``.

    Accepts ``"module:EnvId"`` (the module is imported first, as in ``gym.make``) and
    namespaced ids such as ``grasp_env/GraspCylinder-v0`` (the namespace is imported if it is
    an importable package, so ``import grasp_env`` registers its envs, also in subprocesses).
    """
    if not isinstance(env_id, str) or not env_id.strip():
        raise UsageError(f"{arg} must be a non-empty env id, got {env_id!r}")
    module_name, _, bare_id = env_id.rpartition(":")
    if module_name:
        try:
            importlib.import_module(module_name)
        except ImportError as exc:
            raise UsageError(
                f"{arg} {env_id!r}: cannot import module {module_name!r} ({exc})"
            ) from None
    if bare_id not in gym.registry and "/" in bare_id:
        namespace = bare_id.split("/", 1)[0]
        try:
            importlib.import_module(namespace)
        except ModuleNotFoundError as exc:
            if exc.name != namespace:  # the package exists but is broken
                raise UsageError(
                    f"{arg} {env_id!r}: importing {namespace!r} failed ({exc})"
                ) from None
        except ImportError as exc:
            raise UsageError(f"{arg} {env_id!r}: importing {namespace!r} failed ({exc})") from None
    if bare_id not in gym.registry:
        close = difflib.get_close_matches(bare_id, list(gym.registry), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UsageError(f"{arg}: unknown env id {bare_id!r}{hint}")
    return env_id


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> gym.Env:
    """``gym.make`` with the registration check and constructor errors tied to the env id."""
    ensure_env_registered(env_id)
    try:
        return gym.make(env_id, **(env_kwargs or {}))
    except (TypeError, ValueError) as exc:
        raise UsageError(
            f"--env {env_id!r}: gym.make failed with env kwargs {env_kwargs or {}}: {exc}"
        ) from None


class EnvFactory:
    """Picklable env constructor for ``SubprocVecEnv`` workers.

    A class rather than a closure: SB3 starts workers with ``forkserver``/``spawn``, so the
    factory is pickled, and it re-runs the registration (``import grasp_env``) in the worker.
    """

    def __init__(
        self,
        env_id: str,
        env_kwargs: dict[str, Any] | None = None,
        monitor_file: str | None = None,
    ) -> None:
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.monitor_file = monitor_file

    def __call__(self) -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        env = make_env(self.env_id, self.env_kwargs)
        return Monitor(env, filename=self.monitor_file)


def make_vec_env(
    env_id: str,
    n_envs: int,
    env_kwargs: dict[str, Any] | None = None,
    vec_env: str = "auto",
    monitor_dir: Path | None = None,
    monitor_prefix: str = "env",
) -> Any:
    """Build a Monitor-wrapped ``DummyVecEnv``/``SubprocVecEnv`` (not yet seeded or normalised).

    ``vec_env="auto"`` uses ``SubprocVecEnv`` when ``n_envs > 1``: on the 2-core target
    machine stepping the MuJoCo envs in parallel is where PPO spends its time.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or not 1 <= n_envs <= MAX_ENVS:
        raise UsageError(f"--n-envs must be an integer in [1, {MAX_ENVS}], got {n_envs!r}")
    if vec_env not in ("auto", "dummy", "subproc"):
        raise UsageError(f"--vec-env must be auto, dummy or subproc, got {vec_env!r}")
    ensure_env_registered(env_id)
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    fns = [
        EnvFactory(
            env_id,
            env_kwargs,
            None if monitor_dir is None else str(monitor_dir / f"{monitor_prefix}_{rank:02d}"),
        )
        for rank in range(n_envs)
    ]
    # Build one env in this process first: constructor errors then surface as a clear
    # ValueError here instead of an EOFError from a dead worker.
    fns[0]().close()
    use_subproc = vec_env == "subproc" or (vec_env == "auto" and n_envs > 1)
    return SubprocVecEnv(fns) if use_subproc else DummyVecEnv(fns)


def parse_key_values(items: Iterable[str], arg: str) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings; values are YAML scalars/collections (never evaluated)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{arg} expects KEY=VALUE, got {item!r}")
        try:
            out[key] = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError as exc:
            msg = str(exc).replace("\n", " ")
            raise UsageError(f"{arg} {item!r}: value is not valid YAML ({msg})") from None
    return out


def scalar_metric(value: Any) -> float | None:
    """Reduce an info value to one finite float, or None if it is not numeric/finite.

    Arrays are summed (e.g. per-tendon tensions -> total tension); bools become 0/1.
    """
    if value is None or isinstance(value, str | bytes | dict):
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    x = float(arr.sum()) if arr.ndim else float(arr)
    return x if np.isfinite(x) else None


def info_scalars(info: dict[str, Any]) -> dict[str, float]:
    """The reward terms and grasp metrics of one step info, as finite floats."""
    out: dict[str, float] = {}
    for key, value in info.items():
        if key.startswith(REWARD_PREFIX) or key in METRIC_KEYS:
            x = scalar_metric(value)
            if x is not None:
                out[key] = x
    return out


# --------------------------------------------------------------------------- files
def atomic_write(path: Path | str, write: Callable[[IO[bytes]], None]) -> Path:
    """Write a file via ``write(fileobj)`` so readers see the old file or the whole new one.

    The bytes go to a temporary file in the same directory (same filesystem), are flushed and
    fsynced, and only then ``os.replace``-d over the target. If ``write`` raises (or the
    process dies), the target is untouched and the temporary file is removed (or, after a
    kill, left as an ignorable ``.<name>.*.tmp``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:  # a BufferedWriter, which SB3's save() accepts
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:  # pragma: no cover - some filesystems refuse directory fsync
        pass
    return path


def atomic_write_text(path: Path | str, text: str) -> Path:
    """Atomic UTF-8 text write (see :func:`atomic_write`)."""
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def save_model_atomic(model: Any, path: Path | str) -> Path:
    """``model.save`` through :func:`atomic_write` (a killed run never truncates a model)."""
    return atomic_write(path, lambda fh: model.save(fh))


def save_vecnormalize_atomic(vec_normalize: Any, path: Path | str) -> Path:
    """Pickle VecNormalize statistics atomically (same content as ``VecNormalize.save``)."""
    return atomic_write(path, lambda fh: pickle.dump(vec_normalize, fh))


# --------------------------------------------------------------------------- checkpoints
@dataclasses.dataclass(frozen=True)
class CheckpointFiles:
    """A model zip, its matching VecNormalize statistics (if any) and its run folder."""

    model: Path
    vecnormalize: Path | None
    run_dir: Path | None


def _run_dir_of(model: Path) -> Path | None:
    for candidate in (model.parent, model.parent.parent):
        if (candidate / "config.yaml").is_file():
            return candidate
    return None


def _matching_vecnormalize(model: Path) -> Path | None:
    """The VecNormalize file saved together with ``model`` (naming used by ``train``)."""
    name = model.name
    if name == "final_model.zip":
        cand = model.with_name("vecnormalize.pkl")
    elif name == "best_model.zip":
        cand = model.with_name("best_vecnormalize.pkl")
    elif name.startswith("model_") and name.endswith("_steps.zip"):
        cand = model.with_name("vecnormalize_" + name[len("model_") : -len(".zip")] + ".pkl")
    else:
        cand = model.with_name(model.stem + "_vecnormalize.pkl")
        if not cand.is_file():
            cand = model.with_name("vecnormalize.pkl")
    return cand if cand.is_file() else None


def resolve_checkpoint(path: str | Path, which: str = "auto", arg: str = "--checkpoint") -> (
    CheckpointFiles
):
    """Find the model zip and matching VecNormalize file for a run folder or a zip path.

    For a run folder, ``which`` picks ``best`` (best validation reward), ``final``, ``latest``
    (newest checkpoint) or ``auto`` (best if present, else final).
    """
    if which not in ("auto", "best", "final", "latest"):
        raise UsageError(f"--model must be auto, best, final or latest, got {which!r}")
    p = Path(path)
    if not p.exists():
        raise CheckpointError(f"{arg}: {p} does not exist")
    if p.is_dir():
        names = {
            "best": ["best_model.zip"],
            "final": ["final_model.zip"],
            "auto": ["best_model.zip", "final_model.zip"],
        }
        if which == "latest":
            state = read_state(p)
            if state is None or not state.get("checkpoint"):
                raise CheckpointError(f"{arg}: {p} has no state.json naming a checkpoint")
            model = p / state["checkpoint"]
        else:
            found = [p / n for n in names[which] if (p / n).is_file()]
            if not found:
                raise CheckpointError(
                    f"{arg}: {p} contains none of {', '.join(names[which])}"
                )
            model = found[0]
    else:
        model = p
    if not model.is_file():
        raise CheckpointError(f"{arg}: {model} does not exist")
    if not zipfile.is_zipfile(model):
        raise CheckpointError(f"{arg}: {model} is not an SB3 checkpoint (not a zip file)")
    return CheckpointFiles(model, _matching_vecnormalize(model), _run_dir_of(model))


def load_ppo(
    model_path: Path,
    device: str = "cpu",
    custom_objects: dict[str, Any] | None = None,
) -> Any:
    """Load a PPO zip, turning any SB3/pickle/zip failure into a one-line CheckpointError.

    ``custom_objects`` defaults to constant schedules: evaluation never needs the pickled
    learning-rate/clip schedules, and skipping them avoids unpickling code references.
    """
    from stable_baselines3 import PPO

    if custom_objects is None:
        custom_objects = {"learning_rate": 0.0, "lr_schedule": _zero, "clip_range": _zero}
    try:
        with zipfile.ZipFile(model_path) as zf:
            bad = zf.testzip()
            if "data" not in zf.namelist() or bad is not None:
                raise CheckpointError(
                    f"{model_path}: not a complete SB3 checkpoint"
                    + (f" (corrupt member {bad})" if bad else " (no 'data' member)")
                )
        return PPO.load(model_path, device=device, custom_objects=custom_objects)
    except CheckpointError:
        raise
    except Exception as exc:  # SB3 raises many types for bad files; name the file instead
        msg = str(exc).replace("\n", " ")[:300]
        raise CheckpointError(
            f"cannot load checkpoint {model_path}: {type(exc).__name__}: {msg}"
        ) from None


def _zero(_progress: float) -> float:
    return 0.0


def load_vecnormalize(path: Path) -> Any:
    """Unpickle VecNormalize statistics (without a venv) for normalising observations."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(path, "rb") as fh:
            obj = pickle.load(fh)
    except Exception as exc:
        msg = str(exc).replace("\n", " ")[:300]
        raise CheckpointError(
            f"cannot load VecNormalize statistics {path}: {type(exc).__name__}: {msg}"
        ) from None
    if not isinstance(obj, VecNormalize):
        raise CheckpointError(f"{path} does not contain VecNormalize statistics")
    obj.training = False
    obj.norm_reward = False
    return obj


def check_spaces(
    expected_obs: gym.Space,
    expected_act: gym.Space,
    env: Any,
    source: Path | str,
    env_id: str,
) -> None:
    """Raise a CheckpointError naming ``source`` if its spaces do not fit ``env``."""
    for what, saved, actual in (
        ("observation", expected_obs, env.observation_space),
        ("action", expected_act, env.action_space),
    ):
        same_shape = getattr(saved, "shape", None) == getattr(actual, "shape", None)
        if type(saved) is not type(actual) or not same_shape:
            raise CheckpointError(
                f"{source} expects {what} space {_space_str(saved)} but env {env_id!r} has "
                f"{_space_str(actual)}"
            )
        if isinstance(saved, gym.spaces.Box) and not (
            np.allclose(saved.low, actual.low) and np.allclose(saved.high, actual.high)
        ):
            raise CheckpointError(
                f"{source} expects {what} bounds different from env {env_id!r} "
                f"(same shape {saved.shape}, different low/high)"
            )


def _space_str(space: gym.Space) -> str:
    shape = getattr(space, "shape", None)
    return f"{type(space).__name__}{tuple(shape) if shape is not None else ''}"


# --------------------------------------------------------------------------- run state
def read_state(run_dir: Path) -> dict[str, Any] | None:
    """The run's ``state.json`` (progress bookkeeping written by ``train``), if readable."""
    path = Path(run_dir) / "state.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path} is unreadable: {exc}") from None


def _git_commit(repo: Path) -> dict[str, Any]:
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": None}
    if sha.returncode != 0:
        return {"git_commit": None}
    return {"git_commit": sha.stdout.strip(), "git_dirty": bool(dirty.stdout.strip())}


def collect_versions() -> dict[str, Any]:
    """Versions of everything that changes results, plus the git commit of this checkout."""
    from importlib import metadata

    out: dict[str, Any] = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
    }
    for name, dist in (
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("torch", "torch"),
        ("stable_baselines3", "stable-baselines3"),
        ("gymnasium", "gymnasium"),
        ("mujoco", "mujoco"),
        ("grasp_env", "grasp-env"),
    ):
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = None
    out.update(_git_commit(REPO_ROOT))
    return out


# --------------------------------------------------------------------------- CLI plumbing
def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def dataclass_parser(cls: type, prog: str, description: str) -> argparse.ArgumentParser:
    """An argparse parser with one option per dataclass field (help from field metadata).

    Supported field types: ``int``, ``float``, ``str``, ``bool`` (``--x/--no-x``), their
    ``| None`` forms and ``list[str]`` (repeatable option). ``metadata["choices"]`` restricts
    values; a field without a default is a required option.
    """
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        allow_abbrev=False,  # so "given on the command line" detection is exact
    )
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        tp = hints[field.name]
        kwargs: dict[str, Any] = {"help": field.metadata.get("help", ""), "dest": field.name}
        if field.metadata.get("metavar"):
            kwargs["metavar"] = field.metadata["metavar"]
        if "choices" in field.metadata:
            kwargs["choices"] = field.metadata["choices"]
        args = typing.get_args(tp)
        origin = typing.get_origin(tp)
        if origin in (typing.Union, types.UnionType) and type(None) in args:
            tp = next(a for a in args if a is not type(None))
            origin = typing.get_origin(tp)
        if field.default is not dataclasses.MISSING:
            kwargs["default"] = field.default
        elif field.default_factory is not dataclasses.MISSING:
            kwargs["default"] = field.default_factory()
        else:
            kwargs["required"] = True
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif origin is list:
            kwargs["action"] = "append"
            kwargs["type"] = typing.get_args(tp)[0]
            kwargs["default"] = None  # argparse appends to a given default list
        elif tp in (int, float, str):
            kwargs["type"] = tp
        else:  # pragma: no cover - programming error
            raise TypeError(f"unsupported field type {tp} for {field.name}")
        parser.add_argument(_flag(field.name), **kwargs)
    return parser


def parse_dataclass(
    cls: type, argv: Sequence[str], prog: str, description: str
) -> tuple[Any, set[str]]:
    """Parse ``argv`` into ``cls``; also return the names of fields given on the command line."""
    parser = dataclass_parser(cls, prog, description)
    ns = parser.parse_args(list(argv))
    flags = {a.split("=", 1)[0] for a in argv if a.startswith("--")}
    given = {
        f.name
        for f in dataclasses.fields(cls)
        if _flag(f.name) in flags or "--no-" + f.name.replace("_", "-") in flags
    }
    values = vars(ns)
    for f in dataclasses.fields(cls):
        if values[f.name] is None and f.default_factory is not dataclasses.MISSING:
            values[f.name] = f.default_factory()
    return cls(**values), given


def run_cli(main: Callable[[list[str]], int], argv: Sequence[str] | None = None) -> int:
    """Run a CLI main; bad input (:class:`UsageError`, missing/unwritable paths) becomes one
    ``error: ...`` line on stderr and exit code 2; anything else is a bug and keeps its
    traceback."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        return main(args)
    except (UsageError, FileNotFoundError, NotADirectoryError, PermissionError) as exc:
        msg = " ".join(str(exc).split())
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
