"""Argument checks shared by the mechanics modules: a clean array or a ValueError naming it.

Why one module: every public mechanics function validates its inputs with the same rules and
messages (shape, finiteness, sign), so callers can rely on the error naming the bad argument.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np


def as_vector(value: object, name: str, size: int | None = None) -> np.ndarray:
    """A finite 1-D float array, optionally of a given length, else ValueError naming it."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "1-D"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


def _finite(x: object, name: str, want: str, fits: Callable[[tuple], bool]) -> np.ndarray:
    """x as a finite float64 array whose shape ``fits``, else ValueError naming ``name``."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric {want} array") from exc
    if not fits(a.shape):
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} contains NaN or inf")
    return a


def as_vectors(x: object, name: str, dim: int = 3) -> np.ndarray:
    """(k, dim) finite float64 array, or ValueError naming ``name``."""
    return _finite(x, name, f"(k, {dim})", lambda s: len(s) == 2 and s[1] == dim)


_F64 = np.dtype(np.float64)


def as_point(x: object, name: str, dim: int = 3) -> np.ndarray:
    """(dim,) finite float64 array, or ValueError naming ``name``.

    A float64 (dim,) array whose entries have a finite sum is accepted at once (every entry is
    then finite): ~0.3 us instead of ~1.5 us, for the per-step callers.
    """
    if (type(x) is np.ndarray and x.dtype == _F64 and x.shape == (dim,)
            and math.isfinite(sum(x.tolist()))):
        return x
    return _finite(x, name, f"({dim},)", lambda s: s == (dim,))


def as_per_contact(x: object, k: int, name: str) -> np.ndarray:
    """A scalar or (k,) array of finite values >= 0 broadcast to (k,), or ValueError."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or a (k,) array") from exc
    if a.ndim == 0:
        a = np.full(k, float(a))
    elif a.shape != (k,):
        raise ValueError(f"{name} must be a scalar or have shape ({k},), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} contains NaN or inf")
    if (a < 0.0).any():
        raise ValueError(f"{name} must be >= 0, got {a}")
    return a


def check_num_edges(num_edges: object) -> int:
    """An integer >= 3 (a cone needs at least a triangle), or ValueError."""
    if isinstance(num_edges, bool) or not isinstance(num_edges, (int, np.integer)):
        raise ValueError(f"num_edges must be an integer >= 3, got {num_edges!r}")
    if num_edges < 3:
        raise ValueError(f"num_edges must be >= 3, got {num_edges}")
    return int(num_edges)


def as_distinct_ids(ids: object, upper: int, name: str) -> np.ndarray:
    """A non-empty 1-D int array of distinct ids in [0, upper), or ValueError naming ``name``."""
    arr = np.asarray(ids)
    if arr.ndim != 1 or arr.size == 0 or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name} must be a non-empty 1-D sequence of ints, got {ids!r}")
    if np.any(arr < 0) or np.any(arr >= upper):
        raise ValueError(f"{name} entries must lie in [0, {upper}), got {arr}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must not repeat ids, got {arr}")
    return arr.astype(int)


__all__ = ["as_distinct_ids", "as_per_contact", "as_point", "as_vector", "as_vectors",
           "check_num_edges"]
