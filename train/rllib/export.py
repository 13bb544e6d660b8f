"""Turn a live RLlib PPO algorithm into an exported policy file (``run_tools.exported_policy``).

Only the layout this backend builds is exported: the default PPO module with an MLP actor
encoder, a linear pi head and a free (state-independent) log std, observations through a
MeanStdFilter. Before the file is written, the rebuilt policy is run beside RLlib's own
module on a batch of observations and must give the same means bit for bit; anything else
is refused, so a file that loads is a file that acts like the trained policy.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from run_tools.exported_policy import FORMAT, ExportedPolicy, save_policy

_ENCODER = re.compile(r"encoder\.(?:actor_encoder|encoder)\.net\.mlp\.(\d+)\.(weight|bias)")
_PI_HEAD = re.compile(r"pi\.net\.mlp\.(\d+)\.(weight|bias)")


def _layers(state: dict[str, Any], pattern: re.Pattern[str]) -> list[dict[str, Any]]:
    found: dict[int, dict[str, Any]] = {}
    for key, value in state.items():
        m = pattern.fullmatch(key)
        if m:
            found.setdefault(int(m.group(1)), {})[m.group(2)] = value.detach().cpu().clone()
    return [found[i] for i in sorted(found)]


def _obs_filter(algo: Any) -> tuple[np.ndarray, np.ndarray, float | None] | None:
    """Mean, std and clip of the algorithm's merged MeanStdFilter (RLlib merges the runners'
    statistics into the driver's pipeline and broadcasts them back every iteration); None
    when the run does not normalise observations."""
    from ray.rllib.connectors.env_to_module import MeanStdFilter

    pipeline = algo.env_to_module_connector  # set only when there is no local runner
    if pipeline is None:
        pipeline = algo.env_runner._env_to_module
    filters = [c for c in pipeline.connectors if isinstance(c, MeanStdFilter)]
    if not filters:
        return None
    (flt,) = filters
    if flt._filters is None:
        flt._init_new_filters()
    (agent_filter,) = flt._filters.values()
    rs = agent_filter.running_stats
    return np.array(rs.mean), np.array(rs.std), agent_filter.clip or None


def _filter_epsilon() -> float:
    """The epsilon of RLlib's MeanStdFilter: (x - mean) / (std + SMALL_NUMBER)."""
    from ray.rllib.utils.filter import SMALL_NUMBER

    return float(SMALL_NUMBER)


def policy_payload(algo: Any, activation: str, meta: dict[str, Any]) -> dict[str, Any]:
    """The exported-policy dict of ``algo``'s current default module and filter."""
    import torch

    module = algo.get_module()
    state = module.state_dict()
    encoder, head = _layers(state, _ENCODER), _layers(state, _PI_HEAD)
    if not encoder or len(head) != 1 or "pi.log_std" not in state:
        raise ValueError("only the default PPO module with an MLP encoder, a linear pi head "
                         f"and free_log_std can be exported (module keys: {sorted(state)})")
    clip = float(state["pi.log_std_clip_param_const"].reshape(-1)[0]) \
        if "pi.log_std_clip_param_const" in state else None
    log_std = state["pi.log_std"].detach().cpu().clone()
    if clip is not None:
        log_std = torch.clamp(log_std, -clip, clip)
    obs_filter = _obs_filter(algo)
    space = module.action_space
    payload = {
        "format": FORMAT,
        "layers": encoder + head,
        "activation": activation,
        "log_std": log_std,
        "obs_mean": None if obs_filter is None else torch.from_numpy(obs_filter[0]),
        "obs_std": None if obs_filter is None else torch.from_numpy(obs_filter[1]),
        "obs_eps": None if obs_filter is None else _filter_epsilon(),
        "obs_clip": None if obs_filter is None or obs_filter[2] is None
        else float(obs_filter[2]),
        "action_low": torch.from_numpy(np.array(space.low)),
        "action_high": torch.from_numpy(np.array(space.high)),
        "meta": dict(meta),
    }
    _check_against_module(payload, module)
    return payload


def _check_against_module(payload: dict[str, Any], module: Any) -> None:
    """RLlib's forward_inference and the rebuilt net must agree exactly on filtered obs."""
    import torch
    from ray.rllib.core.columns import Columns

    policy = ExportedPolicy(payload)
    rng = np.random.default_rng(0)
    raw = rng.standard_normal((64, policy.observation_size))
    if policy.obs_mean is not None:
        raw = policy.obs_mean + raw * policy.obs_std
    raw = raw.astype(module.observation_space.dtype)
    ours = policy.action_mean(raw)
    obs = torch.as_tensor(policy.normalize_obs(raw), dtype=torch.float32)
    with torch.no_grad():
        out = module.forward_inference({Columns.OBS: obs})[Columns.ACTION_DIST_INPUTS]
    theirs = out[:, : policy.action_size].numpy()
    if not np.array_equal(ours, theirs):
        raise RuntimeError("the exported policy differs from RLlib's module (max |diff| "
                           f"{np.abs(ours - theirs).max():.3g}); not written")


def export_policy(algo: Any, path: Path, activation: str, meta: dict[str, Any]) -> Path:
    """Write ``algo``'s policy to ``path`` (atomically) and return it."""
    return save_policy(path, policy_payload(algo, activation, meta))
