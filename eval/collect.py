"""``python -m eval.collect``: record episodes of any agent on any env id as a Minari dataset.

    python -m eval.collect --env grasp_env/LiftCylinder-v0 --agent scripted_lift \\
        --episodes 200 --dataset-id grasp_env/LiftCylinder-scripted-v0

The env is wrapped in ``minari.DataCollector(record_infos=True)``; episode ``i`` is reset with
seed ``--seed + i`` (stored per episode by Minari). The dataset gets its id, the agent as
algorithm name, ``--author``, and a code permalink naming this checkout's git commit. It lands
in ``$MINARI_DATASETS_PATH`` (default ``~/.minari/datasets``); load it with
``minari.load_dataset(id)`` and rebuild the env with ``dataset.recover_environment()``.

Infos: Minari stores one info record per observation, the reset's included, and needs the same
keys and types in each. The record is the env's step info (the keys of its first step, found
by one probe step on a separate env at start): every value as a numpy scalar or array; the
reset's record has no step behind it, so its values are NaN (floats), False (bools) and -1
(integers).
"""

from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import field
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")  # headless, before anything imports mujoco

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from run_tools.argparse_bridge import parse_dataclass, parse_key_values  # noqa: E402
from run_tools.errors import UsageError, run_cli  # noqa: E402
from run_tools.provenance import REPO_ROOT, collect_versions  # noqa: E402

__all__ = ["CollectConfig", "InfoRecord", "collect", "main"]

#: Where the code lives; the permalink is ``<CODE_URL>@<commit>``.
CODE_URL = "git+file://" + str(REPO_ROOT)
DESCRIPTION = __doc__.split("\n\n")[0]


def _help(text: str, **extra: Any) -> dict[str, Any]:
    return {"help": text, **extra}


@dataclasses.dataclass
class CollectConfig:
    """Arguments of one recording."""

    env: str = field(metadata=_help("Gymnasium env id, e.g. grasp_env/LiftCylinder-v0.",
                                    metavar="ID"))
    dataset_id: str = field(metadata=_help(
        "Minari dataset id, namespace/name-vN, e.g. grasp_env/LiftCylinder-scripted-v0.",
        metavar="ID"))
    agent: str = field(default="scripted_lift", metadata=_help(
        "Agent: random, ppo (needs --checkpoint) or a registered scripted agent.",
        metavar="NAME"))
    checkpoint: str | None = field(default=None, metadata=_help(
        "PPO run folder or model .zip (pickles: load only trusted files).", metavar="PATH"))
    episodes: int = field(default=10, metadata=_help("Number of episodes to record."))
    seed: int = field(default=0, metadata=_help("Episode i is reset with seed SEED + i."))
    author: str = field(default="grasp_env", metadata=_help("Dataset author.",
                                                            metavar="TEXT"))
    author_email: str = field(default="", metadata=_help(
        "Contact for the dataset (Minari asks for one; empty: none given).", metavar="TEXT"))
    env_kwargs: list[str] = field(default_factory=list, metadata=_help(
        "Keyword argument for gym.make, KEY=VALUE with a YAML value (repeatable).",
        metavar="KEY=VALUE"))

    def validate(self) -> None:
        if self.episodes <= 0:
            raise UsageError(f"--episodes must be positive, got {self.episodes}")
        if self.seed < 0:
            raise UsageError(f"--seed must be >= 0, got {self.seed}")
        name = self.dataset_id.rpartition("/")[2]
        if "-v" not in name or not name.rpartition("-v")[2].isdigit():
            raise UsageError(f"--dataset-id must end in -v<N> (Minari's form), got "
                             f"{self.dataset_id!r}")


def _missing(value: Any) -> Any:
    """The value a record has when there is no step behind it, of ``value``'s type."""
    v = np.asarray(value)
    if v.dtype == bool:
        return np.zeros(v.shape, dtype=bool) if v.shape else np.bool_(False)
    if np.issubdtype(v.dtype, np.integer):
        return np.full(v.shape, -1, dtype=np.int64) if v.shape else np.int64(-1)
    return np.full(v.shape, np.nan) if v.shape else np.float64(np.nan)


def _as_numpy(value: Any) -> Any:
    v = np.asarray(value)
    if v.dtype == bool:
        return v if v.shape else np.bool_(v)
    if np.issubdtype(v.dtype, np.integer):
        return v.astype(np.int64) if v.shape else np.int64(v)
    return v.astype(np.float64) if v.shape else np.float64(v)


class InfoRecord:
    """The fixed info record of one env: its step info's keys, numpy-typed (see module)."""

    def __init__(self, step_info: dict[str, Any]) -> None:
        self.keys = tuple(step_info)
        self.blank = {k: _missing(step_info[k]) for k in self.keys}

    def of_step(self, info: dict[str, Any]) -> dict[str, Any]:
        return {k: _as_numpy(info[k]) for k in self.keys}


def _probe_info(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    probe = gym.make(env_id, **env_kwargs)
    probe.reset(seed=0)
    info = probe.step(probe.action_space.sample())[4]
    probe.close()
    return info


def collect(cfg: CollectConfig) -> Any:
    """Record the episodes and write the dataset; returns the ``MinariDataset``."""
    from minari import DataCollector, StepDataCallback

    from agents.policies import make_agent
    from run_tools.envs import ensure_env_registered

    cfg.validate()
    env_id = ensure_env_registered(cfg.env)
    kwargs = parse_key_values(cfg.env_kwargs, "--env-kwargs")
    record = InfoRecord(_probe_info(env_id, kwargs))

    class _Record(StepDataCallback):
        def __call__(self, env: gym.Env, obs: Any, info: dict[str, Any], action: Any = None,
                     **rest: Any) -> Any:
            data = super().__call__(env, obs=obs, info=info, action=action, **rest)
            data["info"] = record.blank if action is None else record.of_step(info)
            return data

    env = DataCollector(gym.make(env_id, **kwargs), step_data_callback=_Record,
                        record_infos=True)
    agent = make_agent(cfg.agent, env, checkpoint=cfg.checkpoint, seed=cfg.seed)
    for i in range(cfg.episodes):
        obs, info = env.reset(seed=cfg.seed + i)
        if hasattr(agent, "reset"):
            agent.reset(obs, info)
        while True:
            obs, _, term, trunc, _ = env.step(agent.predict(obs))
            if term or trunc:
                break
    versions = collect_versions()
    commit = versions.get("git_commit") or "no-git"
    if versions.get("git_dirty"):
        commit += "+dirty"
    try:
        dataset = env.create_dataset(
            dataset_id=cfg.dataset_id, eval_env=env_id, algorithm_name=cfg.agent,
            author=cfg.author, author_email=cfg.author_email or None,
            code_permalink=f"{CODE_URL}@{commit}#eval/collect.py",
            description=f"{cfg.episodes} episodes of {cfg.agent} on {env_id}, seeds "
                        f"{cfg.seed}..{cfg.seed + cfg.episodes - 1}, env kwargs {kwargs}")
    except ValueError as exc:  # e.g. the id exists already
        raise UsageError(f"--dataset-id {cfg.dataset_id}: {exc}") from None
    finally:
        env.close()
    return dataset


def main(argv: list[str]) -> int:
    cfg, _ = parse_dataclass(CollectConfig, argv, prog="python -m eval.collect",
                             description=DESCRIPTION)
    dataset = collect(cfg)
    path = Path(os.environ.get("MINARI_DATASETS_PATH", Path.home() / ".minari" / "datasets"))
    print(f"{cfg.agent} on {cfg.env}: {dataset.total_episodes} episodes, "
          f"{dataset.total_steps} steps -> dataset {cfg.dataset_id} in {path}")
    return 0


def cli(argv: list[str] | None = None) -> int:
    return run_cli(main, argv)


if __name__ == "__main__":
    sys.exit(cli())
