"""Step infos reduced to finite floats: what train logs and eval averages."""

from __future__ import annotations

from typing import Any

import numpy as np

from grasp_env.envs.info import METRIC_KEYS, REWARD_PREFIX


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
