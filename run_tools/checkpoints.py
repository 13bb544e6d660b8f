"""Run folders: find a checkpoint and its VecNormalize statistics, load, check; state.json.

Security: SB3 checkpoints (``*.zip``) and VecNormalize statistics (``*.pkl``) contain
pickles. Unpickling runs arbitrary code, so load only files you trust (your own runs or the
ones shipped in this repository).
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from run_tools.errors import CheckpointError, UsageError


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


def expected_vecnormalize(model: Path) -> Path:
    """Where ``train`` saves the VecNormalize statistics of ``model`` (they may be absent)."""
    name = model.name
    if name == "final_model.zip":
        return model.with_name("vecnormalize.pkl")
    if name == "best_model.zip":
        return model.with_name("best_vecnormalize.pkl")
    if name.startswith("model_") and name.endswith("_steps.zip"):
        return model.with_name("vecnormalize_" + name[len("model_") : -len(".zip")] + ".pkl")
    return model.with_name(model.stem + "_vecnormalize.pkl")


def _matching_vecnormalize(model: Path) -> Path | None:
    """The VecNormalize file saved together with ``model`` (naming used by ``train``; a
    model of another name may also have a plain ``vecnormalize.pkl`` beside it)."""
    cand = expected_vecnormalize(model)
    if not cand.is_file() and cand.name == model.stem + "_vecnormalize.pkl":
        cand = model.with_name("vecnormalize.pkl")
    return cand if cand.is_file() else None


def recorded_normalization(run_dir: Path | None) -> bool | None:
    """Whether a run folder's config.yaml says its env was wrapped in VecNormalize (so every
    model of it has statistics saved beside it); None when it does not say."""
    if run_dir is None:
        return None
    import yaml

    try:
        config = yaml.safe_load((Path(run_dir) / "config.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return None
    resolved = config.get("resolved") if isinstance(config, dict) else None
    if not isinstance(resolved, dict) or "normalize" not in resolved:
        return None
    return bool(resolved["normalize"])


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
    vecnormalize, run_dir = _matching_vecnormalize(model), _run_dir_of(model)
    if vecnormalize is None and recorded_normalization(run_dir):
        raise CheckpointError(
            f"{arg}: {expected_vecnormalize(model)} not found, but {run_dir / 'config.yaml'} "
            "says the run normalised its observations (VecNormalize); the policy would see "
            "raw observations without it"
        )
    return CheckpointFiles(model, vecnormalize, run_dir)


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


#: Modules that pickled statistics files may name under an earlier package name (the
#: shipped lift baselines' files hold ``cli_toolbox.normalization.FrozenRunningMeanStd``).
RENAMED_MODULES = {"cli_toolbox.normalization": "run_tools.normalization"}


class RenamingUnpickler(pickle.Unpickler):
    """An unpickler that finds classes of :data:`RENAMED_MODULES` under their new module."""

    def find_class(self, module: str, name: str) -> Any:
        return super().find_class(RENAMED_MODULES.get(module, module), name)


def load_vecnormalize(path: Path) -> Any:
    """Unpickle VecNormalize statistics (without a venv) for normalising observations."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(path, "rb") as fh:
            obj = RenamingUnpickler(fh).load()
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


def read_state(run_dir: Path) -> dict[str, Any] | None:
    """The run's ``state.json`` (progress bookkeeping written by ``train``), if readable."""
    path = Path(run_dir) / "state.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path} is unreadable: {exc}") from None
