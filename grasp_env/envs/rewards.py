"""Reward terms of the grasp tasks: names, default weights, formulas, scaling (no physics).

Each term's formula is :func:`reward_terms`, written next to the constants it uses and the
one-line definitions the docstring spec is rendered from. The env multiplies every term by
its weight (constructor kwarg ``<term>_weight``), reports it in ``info`` as
``reward_<term>`` and returns their sum as the step reward.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

__all__ = ["APPROACH_SCALE", "DEFAULT_WEIGHTS", "DEFINITIONS", "EPSILON_SCALE",
           "MARGIN_SCALE", "REWARD_TERMS", "RESIDUAL_CAP", "reward_terms", "scale_terms"]

#: Fingertip distance (m) beyond which ``approach`` is at its floor of -1.
APPROACH_SCALE = 0.05
#: Ferrari-Canny epsilon at which ``closure`` saturates at 1.
EPSILON_SCALE = 0.05
#: Wrench residual at which ``equilibrium`` saturates at -RESIDUAL_CAP.
RESIDUAL_CAP = 2.0
#: Load margin (spare friction along the weight, in weights) at which ``margin`` saturates at 1.
MARGIN_SCALE = 1.0

#: Term name -> (default weight, one-line definition used in the docs).
_TERMS: dict[str, tuple[float, str]] = {
    "approach": (0.5, f"-mean_f min(d_f / {APPROACH_SCALE:g} m, 1): fingertip-to-object-"
                      "surface distance d_f (to the object's bounding cylinder)"),
    "contact": (0.5, "fingers touching the object / 4 (palm not counted)"),
    "closure": (1.0, f"min(epsilon / {EPSILON_SCALE:g}, 1): Ferrari-Canny epsilon of the "
                     "contacts"),
    "force_closure": (0.5, "1 if the contacts are force closure, else 0"),
    "equilibrium": (1.0, f"after release: -min(wrench residual, {RESIDUAL_CAP:g}); 0 before"),
    "hold": (2.0, "after release: 1 while held (within the success tolerance of the hold pose)"),
    "effort": (0.5, "-min(max(sum T - T_needed, 0) / sum T_max, 1): excess tendon tension"),
    "drop": (10.0, "-1 on the step the object leaves the grasp region (terminates)"),
    "success": (0.0, "1 on the episode's last step (the time horizon) if it succeeded, else 0: "
                     "the sparse reward (off by default; issue 12's reward ablation)"),
    "margin": (0.0, f"clip(load_margin / {MARGIN_SCALE:g}, -1, 1): spare friction of the applied "
                    "contact forces along the weight, in weights (-1 without contact force; "
                    "off by default; issue 12's reward redesign arm)"),
}

REWARD_TERMS: tuple[str, ...] = tuple(_TERMS)
DEFAULT_WEIGHTS: dict[str, float] = {k: v[0] for k, v in _TERMS.items()}
DEFINITIONS: dict[str, str] = {k: v[1] for k, v in _TERMS.items()}


def reward_terms(*, tip_gaps: np.ndarray, fingers_in_contact: int, n_fingers: int,
                 epsilon: float, force_closure: bool, residual: float, released: bool,
                 held_now: bool, dropped: bool, applied_tension: float,
                 tension_needed: float, max_tension: float, load_margin: float,
                 succeeded_at_end: bool = False) -> dict[str, float]:
    """The unscaled terms of one step (definitions in :data:`DEFINITIONS`).

    ``tip_gaps``: each fingertip's distance (m) to the object's bounding cylinder;
    ``held_now``: within the success tolerance of the hold pose on this step;
    ``max_tension``: sum of the tendons' T_max (N); ``load_margin``: the applied forces'
    spare friction along the weight (``mechanics.applied.load_margin``, in weights; a
    non-finite value counts as no grip, -1); ``succeeded_at_end``: this is the episode's last
    step and the episode succeeded.
    """
    dist = float(np.minimum(tip_gaps, APPROACH_SCALE).sum()) / (APPROACH_SCALE * tip_gaps.size)
    excess = max(applied_tension - tension_needed, 0.0) / max_tension
    margin = load_margin / MARGIN_SCALE if math.isfinite(load_margin) else -1.0
    return {
        "approach": -dist,
        "contact": int(fingers_in_contact) / n_fingers,
        "closure": min(epsilon / EPSILON_SCALE, 1.0),
        "force_closure": 1.0 if force_closure else 0.0,
        "equilibrium": -min(residual, RESIDUAL_CAP) if released else 0.0,
        "hold": 1.0 if (released and held_now and not dropped) else 0.0,
        "effort": -min(excess, 1.0),
        "drop": -1.0 if dropped else 0.0,
        "success": 1.0 if succeeded_at_end else 0.0,
        "margin": min(max(margin, -1.0), 1.0),
    }


def scale_terms(terms: Mapping[str, float], weights: Mapping[str, float],
                names: tuple[str, ...] = REWARD_TERMS) -> dict[str, float]:
    """``{term: weight * value}`` over ``names`` (a missing key is a KeyError)."""
    return {k: weights[k] * float(terms[k]) for k in names}
