"""Contact sanity of recorded episodes: how deep contacts sink, how many there are, and what
MuJoCo warned about - the checks a cheaper physics (a longer timestep) must pass beside v0.

Read after every env step (the state the agent sees; substeps in between are not sampled):

* ``depth_mm``: the deepest penetration of any active contact (``-min(contact.dist)``, mm;
  0 when nothing penetrates), its maximum over the episode;
* ``contacts``: ``data.ncon``, its mean over the episode's steps;
* ``warnings``: MuJoCo warnings of every kind (``mjtWarning``: bad qacc, contact or
  constraint buffer full, ...) fired during the episode.

Used by ``benchmarks.physics_probes`` (hold tasks) and ``benchmarks.lift_reference_agents``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["ContactSanity", "sanity_summary", "SANITY_HEADER"]


class ContactSanity:
    """One episode's contact sanity readings (``start`` after reset, ``observe`` after each
    step, ``result`` at the end)."""

    def __init__(self) -> None:
        self._warnings0 = np.zeros(int(mujoco.mjtWarning.mjNWARNING), np.int64)
        self._depth = 0.0
        self._contacts: list[int] = []

    def start(self, data: mujoco.MjData) -> None:
        """Begin an episode: the warning counters so far are not this episode's."""
        self._warnings0 = data.warning.number.astype(np.int64).copy()
        self._depth = 0.0
        self._contacts = []

    def observe(self, data: mujoco.MjData) -> None:
        """Read the state after one env step."""
        n = int(data.ncon)
        self._contacts.append(n)
        if n:
            self._depth = max(self._depth, -float(np.min(data.contact.dist[:n])))

    def result(self, data: mujoco.MjData) -> dict[str, float]:
        """``depth_mm``, ``contacts`` and ``warnings`` of the episode."""
        fired = data.warning.number.astype(np.int64) - self._warnings0
        return {"depth_mm": 1e3 * max(self._depth, 0.0),
                "contacts": float(np.mean(self._contacts)) if self._contacts else math.nan,
                "warnings": int(fired.sum())}


#: Markdown header of :func:`sanity_summary` rows (after the caller's own columns).
SANITY_HEADER = ("depth mm median | depth mm p95 | depth mm max | contacts mean | "
                 "MuJoCo warnings")


def sanity_summary(depth_mm: list[float], contacts: list[float], warnings: list[int]) -> str:
    """One markdown row tail over episodes: median, 95th percentile and maximum of the
    per-episode deepest penetration, the mean contact count, the warnings summed."""
    if not depth_mm:
        return "nan | nan | nan | nan | 0"
    d = np.asarray(depth_mm)
    return (f"{np.median(d):.2f} | {np.percentile(d, 95):.2f} | {d.max():.2f} | "
            f"{np.nanmean(contacts):.1f} | {int(sum(warnings))}")
