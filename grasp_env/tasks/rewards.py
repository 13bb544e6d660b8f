"""The grasp reward terms every task builds on: their formulas, constants and scaling.

A task's reward is a table of terms (name -> default weight, one-line definition) and a
function of the step's readings (``tasks.base.StepReadings``); the terms below are the
hand-object grasp the hold and lift tasks share: ``approach`` (fingertips to the object),
``contact``, ``closure`` (epsilon), ``force_closure``, ``equilibrium`` and ``hold`` (on once
the task says the object's weight is on the hand, and while it is held), ``effort`` and
``drop``. The engine multiplies every term by its weight (kwarg ``<term>_weight``), reports
it in ``info`` as ``reward_<term>`` and returns their sum, in the task's term order.

A :class:`RewardGate` makes some of a task's terms count only on the steps where the grasp
carries the object, by one of two readings of the step's contacts: the applied forces'
``load_margin`` (the analytic quality that best predicts a lift, docs/metric_validity.md) or
Isaac Lab Dexsuite's contact heuristic (the thumb and another finger each pressing on the
object). The reward ablation of the lift tasks compares them (docs/rewards.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["APPROACH_SCALE", "EPSILON_SCALE", "GATE_KINDS", "GRASP_TERMS", "MARGIN_SCALE",
           "RESIDUAL_CAP", "RewardGate", "closure_term", "contact_gate", "equilibrium_term",
           "finger_normal_forces", "force_closure_term", "grasp_terms", "load_margin_gate",
           "margin_term", "scale_terms", "success_term", "term_table"]

#: Fingertip distance (m) beyond which ``approach`` is at its floor of -1.
APPROACH_SCALE = 0.05
#: Ferrari-Canny epsilon at which ``closure`` saturates at 1.
EPSILON_SCALE = 0.05
#: Wrench residual at which ``equilibrium`` saturates at -RESIDUAL_CAP.
RESIDUAL_CAP = 2.0
#: Load margin (spare friction along the weight, in weights) at which ``margin`` saturates at 1.
MARGIN_SCALE = 1.0

#: The shared terms: name -> (default weight, one-line definition used in the docs).
GRASP_TERMS: dict[str, tuple[float, str]] = {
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
}


def term_table(terms: Mapping[str, tuple[float, str]]
               ) -> tuple[tuple[str, ...], dict[str, float], dict[str, str]]:
    """(names in order, default weights, definitions) of a task's term table."""
    return (tuple(terms), {k: v[0] for k, v in terms.items()},
            {k: v[1] for k, v in terms.items()})


def grasp_terms(*, tip_gaps: np.ndarray, fingers_in_contact: int, n_fingers: int,
                epsilon: float, force_closure: bool, residual: float, loaded: bool,
                held_now: bool, failed: bool, applied_tension: float, tension_needed: float,
                max_tension: float) -> dict[str, float]:
    """The unscaled shared terms of one step (definitions in :data:`GRASP_TERMS`).

    ``tip_gaps``: each fingertip's distance (m) to the object's bounding cylinder;
    ``loaded``: the weight is on the hand (hold tasks: released; lift tasks: lifted off);
    ``held_now``: the object is held on this step; ``failed``: dropped or crushed now;
    ``max_tension``: sum of the tendons' T_max (N).
    """
    dist = float(np.minimum(tip_gaps, APPROACH_SCALE).sum()) / (APPROACH_SCALE * tip_gaps.size)
    excess = max(applied_tension - tension_needed, 0.0) / max_tension
    return {
        "approach": -dist,
        "contact": int(fingers_in_contact) / n_fingers,
        "closure": closure_term(epsilon),
        "force_closure": force_closure_term(force_closure),
        "equilibrium": equilibrium_term(residual) if loaded else 0.0,
        "hold": 1.0 if (loaded and held_now and not failed) else 0.0,
        "effort": -min(excess, 1.0),
        "drop": -1.0 if failed else 0.0,
    }


def closure_term(epsilon: float) -> float:
    """``min(epsilon / EPSILON_SCALE, 1)``: the Ferrari-Canny epsilon, saturating at 1."""
    return min(epsilon / EPSILON_SCALE, 1.0)


def force_closure_term(force_closure: bool) -> float:
    """1 if the contacts are force closure, else 0."""
    return 1.0 if force_closure else 0.0


def equilibrium_term(residual: float) -> float:
    """``-min(residual, RESIDUAL_CAP)``: the wrench residual, capped (the tasks apply it only
    once the weight is on the hand)."""
    return -min(residual, RESIDUAL_CAP)


def margin_term(load_margin: float) -> float:
    """``clip(load_margin / MARGIN_SCALE, -1, 1)``; a non-finite margin counts as no grip."""
    margin = load_margin / MARGIN_SCALE if math.isfinite(load_margin) else -1.0
    return min(max(margin, -1.0), 1.0)


def scale_terms(terms: Mapping[str, float], weights: Mapping[str, float],
                names: tuple[str, ...]) -> dict[str, float]:
    """``{term: weight * value}`` over ``names`` (a missing key is a KeyError)."""
    return {k: weights[k] * float(terms[k]) for k in names}


def success_term(success: bool, last_step: bool) -> float:
    """1 on the episode's last step (its time horizon) if it succeeded, else 0: the sparse
    reward, paid once per successful episode."""
    return 1.0 if (success and last_step) else 0.0


#: What a :class:`RewardGate` reads: ``none`` (always open), ``load_margin`` (the applied
#: forces' spare friction along the weight), ``contacts`` (per-finger pressing forces).
GATE_KINDS: tuple[str, ...] = ("none", "load_margin", "contacts")


def load_margin_gate(load_margin: float, threshold: float) -> bool:
    """True when the applied forces' ``load_margin`` (weights) is at least ``threshold``; a
    non-finite margin never opens it."""
    return math.isfinite(load_margin) and load_margin >= threshold


def finger_normal_forces(fingers: np.ndarray, normal_forces: np.ndarray,
                         n_fingers: int) -> np.ndarray:
    """(n_fingers,) sum of the contacts' normal forces (N) per finger index; contacts of the
    palm (index ``n_fingers``) or of no finger (-1) are left out."""
    own = (fingers >= 0) & (fingers < n_fingers)
    return np.bincount(fingers[own], weights=normal_forces[own], minlength=n_fingers)


def contact_gate(finger_forces: np.ndarray, thumb: int, threshold: float) -> bool:
    """Isaac Lab Dexsuite's grasp heuristic: the thumb (index ``thumb``) and at least one
    other finger each press on the object with more than ``threshold`` N (summed over the
    finger's contacts)."""
    pressing = finger_forces > threshold
    return bool(pressing[thumb]) and int(pressing.sum()) >= 2


@dataclass(frozen=True)
class RewardGate:
    """When a task's gated terms count: on every step (``kind="none"``), on the steps whose
    ``load_margin`` is at least ``margin`` weights, or on those where the thumb and another
    finger each press with more than ``force`` N (``kind="contacts"``). The task zeroes its
    gated terms on the other steps."""

    kind: str = "none"
    margin: float = 0.0
    force: float = 1.0

    @property
    def reads_contacts(self) -> bool:
        """True when :meth:`is_open` needs the per-finger forces."""
        return self.kind == "contacts"

    def is_open(self, load_margin: float, finger_forces: np.ndarray | None,
                thumb: int = 0) -> bool:
        """Whether the gated terms count on a step with this ``load_margin`` and these
        per-finger normal forces (:func:`finger_normal_forces`; only ``contacts`` reads
        them)."""
        if self.kind == "none":
            return True
        if self.kind == "load_margin":
            return load_margin_gate(load_margin, self.margin)
        if finger_forces is None:
            raise ValueError("the contacts gate needs the per-finger normal forces")
        return contact_gate(finger_forces, thumb, self.force)
