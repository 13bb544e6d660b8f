"""RLlib PPO hyperparameters: the ``rllib`` section of the same YAML file, keyed by env id.

``agents/hyperparams/ppo.yml`` holds one top-level ``rllib:`` mapping beside the SB3 entries
(rl-zoo3 and ``python -m train`` look up env ids and never read it). Each entry uses RLlib's
own names (``lr``, ``lambda``, ``clip_param``, ...), is read with ``yaml.safe_load`` and is
checked like the SB3 keys: a whitelist with types, the same value ranges (taken from
:mod:`train.hyperparams`, so each bound is defined once), schedules as ``lin_<number>``.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

from run_tools.errors import UsageError
from run_tools.seeds import check_n_envs
from train.hyperparams import check_range, parse_schedule, read_hyperparams_file

#: The top-level key of the YAML file that holds the RLlib entries.
RLLIB_SECTION = "rllib"

_INT = (int,)
_NUM = (float, int)
#: key -> accepted YAML types.
_KEYS: dict[str, tuple[type, ...]] = {
    "n_timesteps": _NUM,
    "num_env_runners": _INT,
    "envs_per_runner": _INT,
    "train_batch_size": _INT,
    "minibatch_size": _INT,
    "num_epochs": _INT,
    "lr": (float, int, str),
    "gamma": _NUM,
    "lambda": _NUM,
    "clip_param": _NUM,
    "vf_clip_param": _NUM,
    "vf_loss_coeff": _NUM,
    "entropy_coeff": _NUM,
    "grad_clip": (float, int, type(None)),
    "use_kl_loss": (bool,),
    "kl_coeff": _NUM,
    "kl_target": _NUM,
    "fcnet_hiddens": (list,),
    "fcnet_activation": (str,),
    "vf_share_layers": (bool,),
    "log_std_init": _NUM,
    "ortho_init": (bool,),
    "normalize_obs": (bool,),
    "clip_obs": _NUM,
    "normalize_reward": (bool,),
    "clip_reward": _NUM,
    "env_kwargs": (dict,),
}
#: RLlib key -> the SB3 key whose range (train.hyperparams.check_range) it shares.
_SAME_RANGE_AS = {"lr": "learning_rate", "gamma": "gamma", "lambda": "gae_lambda",
                  "clip_param": "clip_range", "vf_clip_param": "clip_range_vf",
                  "vf_loss_coeff": "vf_coef", "entropy_coeff": "ent_coef",
                  "grad_clip": "max_grad_norm", "kl_target": "target_kl"}
#: RLlib's names of the activations that python -m train's SB3 path also accepts.
_ACTIVATIONS = ("tanh", "relu", "elu", "silu", "linear")
_POSITIVE_INTS = ("train_batch_size", "minibatch_size", "num_epochs", "envs_per_runner")


@dataclasses.dataclass
class RllibHyperparams:
    """One validated ``rllib`` entry, split by where RLlib takes it."""

    raw: dict[str, Any]  # YAML-serialisable, as written to config.yaml
    training: dict[str, Any]  # PPOConfig.training(...) keyword arguments (lr still symbolic)
    fcnet_hiddens: list[int]
    fcnet_activation: str
    vf_share_layers: bool
    log_std_init: float
    ortho_init: bool
    normalize_obs: bool
    clip_obs: float | None
    normalize_reward: bool
    clip_reward: float
    num_env_runners: int | None
    envs_per_runner: int | None
    n_timesteps: int | None
    env_kwargs: dict[str, Any]

    def lr_schedule(self, total_timesteps: int) -> float | list[list[float]]:
        """``lr`` for RLlib: a constant, or ``lin_<x>`` as RLlib's piecewise-linear schedule
        from x at step 0 to 0 at ``total_timesteps`` (SB3's linear decay, on env steps)."""
        lr = self.raw.get("lr", 5e-5)
        value = parse_schedule(lr, "lr")
        if isinstance(value, float):
            return value
        return [[0, value.initial], [int(total_timesteps), 0.0]]


def load_rllib_hyperparams(path: str | Path, env_id: str,
                           overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``rllib`` entry for ``env_id`` (without a ``module:`` prefix) plus overrides."""
    path, data = read_hyperparams_file(path)
    section = data.get(RLLIB_SECTION) if isinstance(data, dict) else None
    if not isinstance(section, dict):
        raise UsageError(f"--hyperparams: {path} has no '{RLLIB_SECTION}:' mapping of env ids "
                         "(the RLlib backend's hyperparameters)")
    bare = env_id.rpartition(":")[2]
    if bare not in section:
        raise UsageError(f"--hyperparams: {path} has no {RLLIB_SECTION}.{bare!r} entry "
                         f"(entries: {', '.join(map(str, section))})")
    entry = section[bare]
    if not isinstance(entry, dict):
        raise UsageError(f"--hyperparams: {RLLIB_SECTION}.{bare!r} in {path} must be a mapping")
    entry = copy.deepcopy(entry)
    entry.update(overrides or {})
    return entry


def _count(raw: dict[str, Any], key: str, minimum: int) -> int | None:
    value = raw.get(key)
    if value is None:
        return None
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise UsageError(f"rllib hyperparameter {key} must be an integer >= {minimum}, "
                         f"got {value!r}")
    return value


def resolve_rllib_hyperparams(raw: dict[str, Any]) -> RllibHyperparams:
    """Validate one ``rllib`` entry; every error names the key and the bad value."""
    for key, value in raw.items():
        if key == "start_states":
            raise UsageError("rllib hyperparameter start_states: the reset-state curriculum "
                             "runs on the SB3 backend only (python -m train without "
                             "--backend rllib; docs/curriculum.md)")
        if key not in _KEYS:
            raise UsageError(f"unknown rllib hyperparameter {key!r} "
                             f"(allowed: {', '.join(sorted(_KEYS))})")
        types = _KEYS[key]
        if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
            raise UsageError(f"rllib hyperparameter {key} has the wrong type: {value!r}")
        if key in _SAME_RANGE_AS:
            checked = parse_schedule(value, key) if key == "lr" else value
            try:
                check_range(_SAME_RANGE_AS[key], checked)
            except UsageError as exc:
                raise UsageError(f"rllib hyperparameter {key}: {exc}") from None
    for key in _POSITIVE_INTS:
        _count(raw, key, 1)
    n_runners = _count(raw, "num_env_runners", 0)
    hiddens = raw.get("fcnet_hiddens", [256, 256])
    if not hiddens or not all(isinstance(n, int) and not isinstance(n, bool) and n > 0
                              for n in hiddens):
        raise UsageError(f"rllib hyperparameter fcnet_hiddens must be a non-empty list of "
                         f"positive ints, got {hiddens!r}")
    activation = raw.get("fcnet_activation", "tanh")
    if activation not in _ACTIVATIONS:
        raise UsageError(f"rllib hyperparameter fcnet_activation: unknown {activation!r} "
                         f"(allowed: {', '.join(_ACTIVATIONS)})")
    clip_obs, clip_reward = raw.get("clip_obs", 10.0), raw.get("clip_reward", 10.0)
    for key, value in (("clip_obs", clip_obs), ("clip_reward", clip_reward)):
        if not value > 0:
            raise UsageError(f"rllib hyperparameter {key} must be > 0, got {value!r}")
    batch, minibatch = raw.get("train_batch_size"), raw.get("minibatch_size")
    if batch is not None and minibatch is not None and minibatch > batch:
        raise UsageError(f"rllib hyperparameter minibatch_size {minibatch} exceeds "
                         f"train_batch_size {batch}")
    training_names = {"train_batch_size": "train_batch_size_per_learner",
                      "minibatch_size": "minibatch_size", "num_epochs": "num_epochs",
                      "gamma": "gamma", "lambda": "lambda_", "clip_param": "clip_param",
                      "vf_clip_param": "vf_clip_param", "vf_loss_coeff": "vf_loss_coeff",
                      "entropy_coeff": "entropy_coeff", "grad_clip": "grad_clip",
                      "use_kl_loss": "use_kl_loss", "kl_coeff": "kl_coeff",
                      "kl_target": "kl_target"}
    training = {name: raw[key] for key, name in training_names.items() if key in raw}
    n_total = raw.get("n_timesteps")
    env_kwargs = raw.get("env_kwargs") or {}
    hp = RllibHyperparams(
        raw=copy.deepcopy(raw),
        training=training,
        fcnet_hiddens=list(hiddens),
        fcnet_activation=activation,
        vf_share_layers=bool(raw.get("vf_share_layers", False)),
        log_std_init=float(raw.get("log_std_init", 0.0)),
        ortho_init=bool(raw.get("ortho_init", False)),
        normalize_obs=bool(raw.get("normalize_obs", True)),
        clip_obs=float(clip_obs),
        normalize_reward=bool(raw.get("normalize_reward", False)),
        clip_reward=float(clip_reward),
        num_env_runners=n_runners,
        envs_per_runner=_count(raw, "envs_per_runner", 1),
        n_timesteps=None if n_total is None else _count({"n_timesteps": n_total},
                                                        "n_timesteps", 1),
        env_kwargs=dict(env_kwargs),
    )
    if hp.num_env_runners is not None and hp.envs_per_runner is not None:
        check_n_envs(max(hp.num_env_runners, 1) * hp.envs_per_runner,
                     arg="rllib num_env_runners x envs_per_runner")
    return hp
