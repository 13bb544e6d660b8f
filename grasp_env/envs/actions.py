"""Action checks and the command maps of every task, each beside its compiled twin.

An action is an array (or a nested sequence) of real numbers of the action space's shape,
finite; entries outside [-1, 1] are clipped. Strings, bools and complex numbers are not
actions: numpy would parse ``"0.5"`` and cast ``True`` silently. A tendon command ``a`` maps
affinely to the cable tension ``(a + 1) / 2 * T_max`` (:func:`command_to_tension`); a wrist
command moves its servo target by at most one step of its speed limit, within the joint
range. The step runs the compiled twins (:func:`action_tensions`,
:func:`wrist_action_tensions`), equal to these references bit for bit
(``tests/test_env_kernels.py``).
"""

from __future__ import annotations

import math
from numbers import Real

import numba
import numpy as np

__all__ = ["action_tensions", "as_action_array", "checked_action", "command_to_tension",
           "converted_action", "non_finite_error", "wrist_action_tensions"]


def as_action_array(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as float64 of ``shape`` (not yet checked for NaN/inf, not clipped).

    A float array of ``shape`` is the fast path (one dtype-kind check); anything else goes
    through :func:`converted_action`, which raises naming what the action is.
    """
    if isinstance(action, np.ndarray) and action.dtype.kind == "f" and action.shape == shape:
        return action.astype(np.float64, copy=False)
    return converted_action(action, shape)


def converted_action(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` (a sequence or array of real numbers: float, int, or objects that are) as
    float64 of ``shape``. Strings, bools, complex numbers and other objects raise TypeError
    (numpy would parse ``"0.5"`` and cast ``True``); a ragged nesting or a wrong shape raises
    ValueError."""
    try:
        raw = np.asarray(action)
    except ValueError:  # numpy: "inhomogeneous shape"
        raise ValueError(f"action must be an array of shape {shape} of real numbers, got a "
                         f"ragged nested {type(action).__name__}") from None
    kind = raw.dtype.kind
    if kind == "c":
        raise TypeError("action must be real; got a complex array (its imaginary part "
                        "would be dropped)")
    if kind == "O":
        bad = [x for x in raw.flat if isinstance(x, bool) or not isinstance(x, Real)]
        if bad:
            what = (f"{action!r} ({type(action).__name__})" if raw.ndim == 0 else
                    f"{type(action).__name__} of dtype object with the entry {bad[0]!r} "
                    f"({type(bad[0]).__name__})")
            raise TypeError(f"action must be an array of real numbers, got {what}")
    elif kind not in "fiu":
        entries = {"U": " (strings)", "S": " (bytes)", "b": " (bools)"}.get(kind, "")
        raise TypeError(f"action must be an array of real numbers, got "
                        f"{type(action).__name__} of dtype {raw.dtype}{entries}")
    if raw.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {raw.shape}")
    return raw.astype(np.float64)


def non_finite_error(a: np.ndarray) -> ValueError:
    """The error for an action with NaN/inf entries, naming their indices."""
    return ValueError(f"action has non-finite entries at indices "
                      f"{np.flatnonzero(~np.isfinite(a)).tolist()}")


def checked_action(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as float64 of ``shape``, clipped to [-1, 1]; entries that are not real
    numbers raise TypeError, a wrong shape or a NaN/inf entry ValueError (naming the
    indices)."""
    a = as_action_array(action, shape)
    if not np.isfinite(a).all():
        raise non_finite_error(a)
    return np.clip(a, -1.0, 1.0)


def command_to_tension(command: np.ndarray, t_max: np.ndarray) -> np.ndarray:
    """Tendon commands in [-1, 1] -> tensions in [0, T_max] (N)."""
    return 0.5 * (command + 1.0) * t_max


@numba.njit(cache=True)
def _unit_clip(a):
    """``np.clip(a, -1, 1)`` of one finite command (-0.0 stays -0.0)."""
    if a < -1.0:
        return -1.0
    if a > 1.0:
        return 1.0
    return a


@numba.njit(cache=True)
def action_tensions(action, t_max):
    """(non-finite count, tensions): ``command_to_tension(checked_action(action), t_max)``
    element by element, as numpy evaluates it; the count > 0 means the caller must raise (the
    tensions are then meaningless)."""
    n = action.shape[0]
    out = np.empty(n)
    bad = 0
    for i in range(n):
        a = action[i]
        if not math.isfinite(a):
            bad += 1
            continue
        out[i] = 0.5 * (_unit_clip(a) + 1.0) * t_max[i]
    return bad, out


@numba.njit(cache=True)
def wrist_action_tensions(action, n_wrist, target, wrist_step, lo, hi, t_max):
    """(non-finite count, wrist target, tensions) of a wrist + tendon action, element by
    element as numpy evaluates the reference: ``a = checked_action(action)``, target
    ``clip(target + a[:n_wrist] * wrist_step, lo, hi)``, tensions
    ``command_to_tension(a[n_wrist:], t_max)``; the count > 0 means the caller must raise (the
    outputs are then meaningless)."""
    new_target = np.empty(n_wrist)
    tension = np.empty(action.shape[0] - n_wrist)
    bad = 0
    for i in range(action.shape[0]):
        a = action[i]
        if not math.isfinite(a):
            bad += 1
            continue
        a = _unit_clip(a)
        if i < n_wrist:
            x = target[i] + a * wrist_step[i]
            if x < lo[i]:  # np.clip = minimum(maximum(x, lo), hi)
                x = lo[i]
            if x > hi[i]:
                x = hi[i]
            new_target[i] = x
        else:
            tension[i - n_wrist] = 0.5 * (a + 1.0) * t_max[i - n_wrist]
    return bad, new_target, tension
