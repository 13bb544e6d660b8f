"""One RLlib training result as the SB3 path's scalars (progress.csv / TensorBoard names).

Same names where the quantity is the same (``time/total_timesteps``, ``rollout/ep_rew_mean``
and ``ep_len_mean`` - raw returns, over the episodes that ended in the iteration -,
``rollout/success_rate``, ``reward/<term>`` and
``metrics/<key>`` as step means over the iteration's samples, ``train/learning_rate``);
RLlib's own learner statistics keep RLlib's names under ``train/``.
"""

from __future__ import annotations

import math
from typing import Any

#: learners/default_policy/<RLlib key> -> logged name.
_LEARNER_KEYS = {"policy_loss": "train/policy_loss", "vf_loss": "train/value_loss",
                 "entropy": "train/entropy", "mean_kl_loss": "train/approx_kl",
                 "vf_explained_var": "train/explained_variance",
                 "default_optimizer_learning_rate": "train/learning_rate",
                 "total_loss": "train/loss"}


def _finite(value: Any) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def iteration_scalars(result: dict[str, Any], algo: Any, elapsed_s: float) -> dict[str, float]:
    """The scalars to log for one ``algo.train()`` result (missing/NaN values left out)."""
    runners = result.get("env_runners", {})
    learner = result.get("learners", {}).get("default_policy", {})
    out: dict[str, float | None] = {
        "time/total_timesteps": result.get("num_env_steps_sampled_lifetime"),
        "time/iterations": result.get("training_iteration"),
        "time/time_elapsed": elapsed_s,
        "time/fps": runners.get("num_env_steps_sampled") / result["time_this_iter_s"]
        if runners.get("num_env_steps_sampled") and result.get("time_this_iter_s") else None,
        "time/sample_s": result.get("timers", {}).get("env_runner_sampling_timer"),
        "time/learn_s": result.get("timers", {}).get("learner_update_timer"),
    }
    for key, name in _LEARNER_KEYS.items():
        out[name] = learner.get(key)
    if not algo.config.use_kl_loss:  # RLlib reports a KL of 0 when it does not compute it
        out.pop("train/approx_kl")
    sums, counts = runners.get("info_sums", {}), runners.get("info_counts", {})
    if sums.get("episodes"):  # raw returns (RLlib's own would be of normalised rewards)
        out["rollout/ep_rew_mean"] = sums["raw_return"] / sums["episodes"]
        out["rollout/ep_len_mean"] = sums["raw_length"] / sums["episodes"]
        out["rollout/episodes"] = sums["episodes"]
    if sums.get("episodes_with_success"):
        out["rollout/success_rate"] = sums["successes"] / sums["episodes_with_success"]
    for name, total in sums.items():
        if name.startswith(("reward/", "metrics/")) and counts.get(name):
            out[name] = total / counts[name]
    log_std = algo.get_module().pi.log_std.detach()
    out["train/std"] = float(log_std.exp().mean())
    return {k: x for k, v in out.items() if (x := _finite(v)) is not None}
