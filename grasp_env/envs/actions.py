"""Action checks and the tendon command map, shared by the grasp and lift tasks.

An action is a real array of the action space's shape, finite; entries outside [-1, 1] are
clipped. A tendon command ``a`` maps affinely to the cable tension ``(a + 1) / 2 * T_max``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_action_array", "checked_action", "command_to_tension", "non_finite_error"]


def as_action_array(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as float64 of ``shape`` (not yet checked for NaN/inf, not clipped);
    complex raises TypeError, a wrong shape ValueError."""
    if np.iscomplexobj(action):
        raise TypeError("action must be real; got a complex array (its imaginary part "
                        "would be dropped)")
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return a


def non_finite_error(a: np.ndarray) -> ValueError:
    """The error for an action with NaN/inf entries, naming their indices."""
    return ValueError(f"action has non-finite entries at indices "
                      f"{np.flatnonzero(~np.isfinite(a)).tolist()}")


def checked_action(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as float64 of ``shape``, clipped to [-1, 1]; complex raises TypeError,
    a wrong shape or a NaN/inf entry ValueError (naming the indices)."""
    a = as_action_array(action, shape)
    if not np.isfinite(a).all():
        raise non_finite_error(a)
    return np.clip(a, -1.0, 1.0)


def command_to_tension(command: np.ndarray, t_max: np.ndarray) -> np.ndarray:
    """Tendon commands in [-1, 1] -> tensions in [0, T_max] (N)."""
    return 0.5 * (command + 1.0) * t_max
