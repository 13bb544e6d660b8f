"""Exported policies: one self-contained file that ``python -m eval`` runs without Ray.

The format is shared: ``train.rllib.export`` writes it, ``eval.exported_agent`` reads it.

``python -m train --backend rllib`` writes ``*_policy.pt`` files: plain tensors, numbers and
strings saved with ``torch.save`` and read back with ``torch.load(weights_only=True)`` (no
pickled code, unlike SB3 zips), holding

* the actor MLP (``layers``: weight/bias pairs, ``activation`` between them, none after the
  last, which outputs the Gaussian's mean) and its state-independent ``log_std``;
* the observation filter: ``obs_mean``, ``obs_std`` (RLlib's MeanStdFilter statistics, in
  their own dtypes), ``obs_eps`` and ``obs_clip``: ``clip((obs - mean) / (std + eps))``;
  all four None for a run without observation normalisation;
* the action bounds: the mean in [-1, 1] is mapped to ``low + (a + 1) (high - low) / 2``
  and clipped to the bounds (RLlib's ``normalize_actions``);
* ``meta``: env id, timesteps, source checkpoint, versions.

:class:`ExportedPolicy` evaluates exactly that, in the same order and dtypes as RLlib's
env runner (tests/test_rllib.py checks it against RLlib's own module bit for bit).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from run_tools.atomic import atomic_write
from run_tools.errors import CheckpointError

#: Written into every file; a reader refuses any other value.
FORMAT = "grasp_env.exported_policy/1"
_ACTIVATIONS = ("tanh", "relu", "elu", "silu", "linear")
_REQUIRED = ("format", "layers", "activation", "log_std", "obs_mean", "obs_std", "obs_eps",
             "obs_clip", "action_low", "action_high", "meta")


def save_policy(path: Path, payload: dict[str, Any]) -> Path:
    """Write a policy file atomically (``payload`` as :func:`load_policy_file` returns it)."""
    import torch

    missing = [k for k in _REQUIRED if k not in payload]
    if missing or payload.get("format") != FORMAT:
        raise ValueError(f"policy payload lacks {missing} or has format "
                         f"{payload.get('format')!r} (expected {FORMAT!r})")
    return atomic_write(path, lambda fh: torch.save(payload, fh))


def load_policy_file(path: str | Path) -> dict[str, Any]:
    """Read and check a policy file; any problem is a one-line CheckpointError naming it."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"--checkpoint: {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for bad files; name the file
        msg = " ".join(str(exc).split())[:300]
        raise CheckpointError(f"cannot load policy file {path}: {type(exc).__name__}: "
                              f"{msg}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{path} is not an exported policy (format {found!r}, "
                              f"expected {FORMAT!r})")
    missing = [k for k in _REQUIRED if k not in payload]
    if missing:
        raise CheckpointError(f"{path} lacks {', '.join(missing)}")
    if payload["activation"] not in _ACTIVATIONS:
        raise CheckpointError(f"{path}: unknown activation {payload['activation']!r}")
    layers = payload["layers"]
    if not layers or any(set(layer) != {"weight", "bias"} for layer in layers):
        raise CheckpointError(f"{path}: layers must be non-empty weight/bias pairs")
    for prev, nxt in zip(layers, layers[1:], strict=False):
        if prev["weight"].shape[0] != nxt["weight"].shape[1]:
            raise CheckpointError(f"{path}: layer shapes do not chain "
                                  f"({tuple(prev['weight'].shape)} -> "
                                  f"{tuple(nxt['weight'].shape)})")
    n_obs, n_act = layers[0]["weight"].shape[1], layers[-1]["weight"].shape[0]
    shapes = {"log_std": n_act, "action_low": n_act, "action_high": n_act}
    if payload["obs_mean"] is not None or payload["obs_std"] is not None:
        shapes.update(obs_mean=n_obs, obs_std=n_obs)
    for key, size in shapes.items():
        if tuple(payload[key].shape) != (size,):
            raise CheckpointError(f"{path}: {key} has shape {tuple(payload[key].shape)}, "
                                  f"expected ({size},)")
    return payload


class ExportedPolicy:
    """An exported policy as an :class:`agents.policies.Agent` (one observation at a time)."""

    def __init__(self, payload: dict[str, Any], path: Path | None = None,
                 seed: int = 0) -> None:
        import torch

        self.path = path
        self.meta: dict[str, Any] = dict(payload["meta"])
        modules: list[torch.nn.Module] = []
        for i, layer in enumerate(payload["layers"]):
            weight = layer["weight"]
            linear = torch.nn.Linear(weight.shape[1], weight.shape[0])
            with torch.no_grad():
                linear.weight.copy_(weight)
                linear.bias.copy_(layer["bias"])
            modules.append(linear)
            if i < len(payload["layers"]) - 1 and payload["activation"] != "linear":
                modules.append(_activation(payload["activation"]))
        self.net = torch.nn.Sequential(*modules).eval()
        self.log_std = payload["log_std"].detach().clone()
        self.observation_size = int(payload["layers"][0]["weight"].shape[1])
        normalized = payload["obs_mean"] is not None
        self.obs_mean = payload["obs_mean"].numpy() if normalized else None
        self.obs_std = payload["obs_std"].numpy() if normalized else None
        self.obs_eps = float(payload["obs_eps"]) if normalized else 0.0
        self.obs_clip = None if payload["obs_clip"] is None else float(payload["obs_clip"])
        self.action_low = payload["action_low"].numpy()
        self.action_high = payload["action_high"].numpy()
        self._generator = torch.Generator().manual_seed(int(seed))

    @property
    def action_size(self) -> int:
        return int(self.action_low.shape[0])

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """RLlib's MeanStdFilter without the update, in its operation order and dtypes."""
        x = np.asarray(obs)
        if self.obs_mean is None:
            return x
        dtype = x.dtype
        x = (x - self.obs_mean) / (self.obs_std + self.obs_eps)
        if self.obs_clip:
            x = np.clip(x, -self.obs_clip, self.obs_clip)
        return x.astype(dtype)

    def action_mean(self, obs: np.ndarray) -> np.ndarray:
        """The Gaussian's mean for a batch of raw observations (before the bounds)."""
        import torch

        x = torch.as_tensor(self.normalize_obs(obs), dtype=torch.float32)
        with torch.no_grad():
            return self.net(x).numpy()

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        import torch

        mean = self.action_mean(np.asarray(obs)[None])[0]
        if deterministic:
            action = mean
        else:
            noise = torch.randn(mean.shape, generator=self._generator)
            action = (torch.as_tensor(mean) + torch.exp(self.log_std) * noise).numpy()
        low, high = self.action_low, self.action_high
        return np.clip(low + (action + 1.0) * (high - low) / 2.0, low, high)


def _activation(name: str) -> Any:
    import torch

    return {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU,
            "silu": torch.nn.SiLU}[name]()


def load_exported_policy(path: str | Path, env: Any = None, seed: int = 0) -> ExportedPolicy:
    """Load a policy file and check that it fits ``env``'s spaces (when given)."""
    path = Path(path)
    policy = ExportedPolicy(load_policy_file(path), path, seed=seed)
    if env is not None:
        obs_shape = getattr(env.observation_space, "shape", None)
        act_space = env.action_space
        if obs_shape != (policy.observation_size,) or getattr(act_space, "shape", None) != (
                policy.action_size,):
            raise CheckpointError(
                f"{path} expects observation ({policy.observation_size},) and action "
                f"({policy.action_size},) but the env has {obs_shape} and "
                f"{getattr(act_space, 'shape', None)}")
        if not (np.allclose(act_space.low, policy.action_low)
                and np.allclose(act_space.high, policy.action_high)):
            raise CheckpointError(f"{path} expects action bounds different from the env's")
    return policy
