"""Argument checks for the env constructors: each error names the argument and the value.

A real number is an ``int``/``float`` (numpy's included); bools, strings and complex numbers
are rejected rather than converted, so ``hold_weight="2.5"`` or ``settle_time=True`` fail at
``make`` instead of running a different task than the caller meant.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

__all__ = ["boolean", "real", "integer", "real_pair", "choice", "unknown_argument"]


def real(value: object, name: str, low: float = -math.inf, high: float = math.inf,
         low_open: bool = False, why: str = "") -> float:
    """A finite real in ``[low, high]`` (``(low, high]`` with ``low_open``), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r} "
                         f"({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if (v <= low) if low_open else (v < low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low:g}{why}, "
                         f"got {value!r}")
    if v > high:
        raise ValueError(f"{name} must be <= {high:g}{why}, got {value!r}")
    return v


def integer(value: object, name: str, low: int, high: int, why: str = "") -> int:
    """An integer (not a bool, not a float) in ``[low, high]``, else ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    v = int(value)
    if not low <= v <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}]{why}, got {value!r}")
    return v


def real_pair(value: object, name: str, low: float, high: float = math.inf,
              why: str = "", low_open: bool = True) -> tuple[float, float]:
    """A ``(lo, hi)`` pair of reals with ``low < lo <= hi <= high`` (``low <= lo`` with
    ``low_open=False``), else ValueError."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair of numbers, got {value!r}")
    lo = real(value[0], f"{name}[0]", low=low, high=high, low_open=low_open, why=why)
    hi = real(value[1], f"{name}[1]", low=low, high=high, low_open=low_open, why=why)
    if lo > hi:
        raise ValueError(f"{name} must have low <= high, got {value!r}")
    return lo, hi


def boolean(value: object, name: str) -> bool:
    """``value`` if it is a bool (numpy bools included), else a ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be a bool (True or False), got {value!r}")


def choice(value: object, name: str, options: Iterable[object]) -> object:
    """``value`` if it is one of ``options`` (compared by equality, type included)."""
    opts = tuple(options)
    if not any(type(value) is type(o) and value == o for o in opts):
        raise ValueError(f"{name} must be one of {', '.join(map(repr, opts))}, got {value!r}")
    return value


def unknown_argument(name: str, valid: Iterable[str],
                     synonyms: Mapping[str, str] | None = None) -> ValueError:
    """The error for an unknown keyword: every valid name and the nearest one.

    ``synonyms`` maps a name that means something here under another name (another task's
    argument) to the name to use; otherwise the nearest valid spelling is suggested.
    """
    names = sorted(valid)
    hint = (synonyms or {}).get(name)
    if hint is None:
        close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
        hint = close[0] if close else None
    did_you_mean = f"; did you mean {hint!r}?" if hint else ""
    return ValueError(f"unknown argument {name!r}{did_you_mean} Valid arguments: "
                      f"{', '.join(names)}")
