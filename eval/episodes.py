"""Run seeded evaluation episodes and keep one plain record per episode."""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from agents.policies import Agent
from grasp_env.envs.info import REWARD_PREFIX
from run_tools.info_scalars import info_scalars, scalar_metric


@dataclasses.dataclass
class EpisodeRecord:
    """What one evaluation episode produced (JSON-friendly)."""

    episode: int
    seed: int
    length: int
    episode_return: float
    terminated: bool
    truncated: bool
    success: bool | None  # last reported info["is_success"]; None if never reported
    object: dict[str, Any]  # scalar/str object parameters from the reset info
    metrics: dict[str, float]  # step means of the grasp metrics (only those reported)
    reward_terms: dict[str, float]  # episode sums of info["reward_<term>"]
    sim_unstable: bool = False

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def gravity_of(env: gym.Env) -> float | None:
    """|g| (m/s^2) of a MuJoCo env's model (``env.unwrapped.model.opt.gravity``), the value
    its physics uses; None for an env without one (then no weight is derived)."""
    model = getattr(env.unwrapped, "model", None)
    gravity = getattr(getattr(model, "opt", None), "gravity", None)
    if gravity is None:
        return None
    g = float(np.linalg.norm(np.asarray(gravity, dtype=float)))
    return g if np.isfinite(g) else None


def object_params(info: dict[str, Any], gravity: float | None = None) -> dict[str, Any]:
    """Object parameters from a reset info: ``info["object"]`` (a dict) and ``object_<x>`` keys.

    Adds ``weight`` (N) = mass * ``gravity`` when the env gives a mass but no weight and the
    gravity is known (see :func:`gravity_of`).
    """
    out: dict[str, Any] = {}
    obj = info.get("object")
    if isinstance(obj, dict):
        items = list(obj.items())
    else:
        items = []
    items += [(k[len("object_"):], v) for k, v in info.items() if k.startswith("object_")]
    for key, value in items:
        if isinstance(value, str | bool):
            out[key] = value
        elif isinstance(value, np.generic):
            out[key] = value.item()
        else:
            x = scalar_metric(value) if np.ndim(value) == 0 else None
            if x is not None:
                out[key] = x
    if "weight" not in out and gravity is not None and isinstance(out.get("mass"), float | int):
        out["weight"] = float(out["mass"]) * gravity
    return out


def tension_minimum(scalars: dict[str, float]) -> float | None:
    """The analytic minimum that ``tendon_tension`` is compared with in ``tension_over_min``:
    ``tension_needed`` (same quantity, from tendon statics) when the env reports it, else
    ``min_grip_force`` (the minimum total contact force; only a proxy)."""
    if "tension_needed" in scalars:
        return scalars["tension_needed"]
    return scalars.get("min_grip_force")


def run_episode(
    env: gym.Env,
    agent: Agent,
    seed: int,
    episode: int = 0,
    deterministic: bool = True,
    frames: list[np.ndarray] | None = None,
) -> EpisodeRecord:
    """Play one episode from ``env.reset(seed=seed)``; append rendered frames if asked."""
    obs, info = env.reset(seed=seed)
    reset_hook = getattr(agent, "reset", None)
    if callable(reset_hook):
        reset_hook(obs, info)
    obj = object_params(info, gravity_of(env))
    if frames is not None:
        frames.append(env.render())
    sums: dict[str, float] = defaultdict(float)
    counts: dict[str, int] = defaultdict(int)
    ratio_sum, ratio_n = 0.0, 0
    total, length = 0.0, 0
    success: bool | None = None
    unstable = False
    terminated = truncated = False
    while not (terminated or truncated):
        action = agent.predict(obs, deterministic=deterministic)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        length += 1
        if "is_success" in info and info["is_success"] is not None:
            success = bool(info["is_success"])
        unstable = unstable or bool(info.get("sim_unstable", False))
        scalars = info_scalars(info)
        for key, value in scalars.items():
            sums[key] += value
            counts[key] += 1
        tension, minimum = scalars.get("tendon_tension"), tension_minimum(scalars)
        if tension is not None and minimum is not None and minimum > 0:
            ratio_sum += tension / minimum
            ratio_n += 1
        if frames is not None:
            frames.append(env.render())
    metrics = {k: sums[k] / counts[k] for k in sums if not k.startswith(REWARD_PREFIX)}
    if ratio_n:
        metrics["tension_over_min"] = ratio_sum / ratio_n
    terms = {k[len(REWARD_PREFIX):]: sums[k] for k in sums if k.startswith(REWARD_PREFIX)}
    return EpisodeRecord(episode, int(seed), length, total, bool(terminated), bool(truncated),
                         success, obj, metrics, terms, unstable)


def run_episodes(
    env: gym.Env,
    agent: Agent,
    seeds: Sequence[int],
    deterministic: bool = True,
    video_episodes: int = 0,
    progress: bool = False,
) -> tuple[list[EpisodeRecord], list[list[np.ndarray]]]:
    """Play one episode per seed; the first ``video_episodes`` also return their frames."""
    records: list[EpisodeRecord] = []
    videos: list[list[np.ndarray]] = []
    for i, seed in enumerate(seeds):
        frames: list[np.ndarray] | None = [] if i < video_episodes else None
        records.append(run_episode(env, agent, seed, i, deterministic, frames))
        if frames is not None:
            videos.append(frames)
        if progress and (i + 1) % max(1, len(seeds) // 10) == 0:
            print(f"  {i + 1}/{len(seeds)} episodes", flush=True)
    return records, videos
