"""Reward terms of the lift tasks: the hold tasks' terms (``envs.rewards``) plus reach and lift.

The grasp terms are the hold tasks' formulas, called as they are: ``approach`` (fingertips
to the object), ``contact``, ``closure`` (epsilon), ``force_closure``, ``effort``, ``drop``,
and ``equilibrium`` / ``hold``, which the hold tasks switch on at release and the lift
tasks at lift-off (``equilibrium``) and at the lift height (``hold``). Added: ``reach``
(the grasp-region centre to the object, dense from far away) and ``lift`` (progress of the
rise toward the lift height).
"""

from __future__ import annotations

import numpy as np

from grasp_env.envs import rewards as R

__all__ = ["DEFAULT_WEIGHTS", "DEFINITIONS", "LIFT_TERMS", "REACH_SCALE", "lift_reward_terms"]

#: Distance (m) from the hand's grasp-region centre to the object's centre at which
#: ``reach`` is at its floor of -1.
REACH_SCALE = 0.2

_TERMS: dict[str, tuple[float, str]] = {
    "reach": (0.5, f"-min(|grasp-region centre - object centre| / {REACH_SCALE:g} m, 1)"),
    "approach": (R.DEFAULT_WEIGHTS["approach"], R.DEFINITIONS["approach"]),
    "contact": (R.DEFAULT_WEIGHTS["contact"], R.DEFINITIONS["contact"]),
    "closure": (R.DEFAULT_WEIGHTS["closure"], R.DEFINITIONS["closure"]),
    "force_closure": (R.DEFAULT_WEIGHTS["force_closure"], R.DEFINITIONS["force_closure"]),
    "lift": (2.0, "min(max(rise, 0) / lift_height, 1): rise of the object above its resting "
                  "pose"),
    "hold": (R.DEFAULT_WEIGHTS["hold"], "1 while the object is at least lift_height above its "
                                        "resting pose (and not dropped)"),
    "equilibrium": (R.DEFAULT_WEIGHTS["equilibrium"],
                    f"after lift-off: -min(wrench residual, {R.RESIDUAL_CAP:g}); 0 before"),
    "effort": (R.DEFAULT_WEIGHTS["effort"], R.DEFINITIONS["effort"]),
    "drop": (R.DEFAULT_WEIGHTS["drop"], "-1 on the step the object is dropped after lift-off "
                                        "or crushed (terminates)"),
}

LIFT_TERMS: tuple[str, ...] = tuple(_TERMS)
DEFAULT_WEIGHTS: dict[str, float] = {k: v[0] for k, v in _TERMS.items()}
DEFINITIONS: dict[str, str] = {k: v[1] for k, v in _TERMS.items()}


def lift_reward_terms(*, reach_distance: float, rise: float, lift_height: float,
                      lifted: bool, at_height: bool, tip_gaps: np.ndarray,
                      fingers_in_contact: int, n_fingers: int, epsilon: float,
                      force_closure: bool, residual: float, failed: bool,
                      applied_tension: float, tension_needed: float,
                      max_tension: float, load_margin: float) -> dict[str, float]:
    """The unscaled terms of one step (definitions in :data:`DEFINITIONS`).

    ``lifted``: the object has lifted off (rise >= lift_off_height) this episode;
    ``at_height``: rise >= lift_height now; ``failed``: dropped or crushed on this step.
    """
    grasp = R.reward_terms(
        tip_gaps=tip_gaps, fingers_in_contact=fingers_in_contact, n_fingers=n_fingers,
        epsilon=epsilon, force_closure=force_closure, residual=residual, released=lifted,
        held_now=at_height, dropped=failed, applied_tension=applied_tension,
        tension_needed=tension_needed, max_tension=max_tension, load_margin=load_margin)
    return {
        "reach": -min(reach_distance / REACH_SCALE, 1.0),
        "approach": grasp["approach"],
        "contact": grasp["contact"],
        "closure": grasp["closure"],
        "force_closure": grasp["force_closure"],
        "lift": min(max(rise, 0.0) / lift_height, 1.0),
        "hold": grasp["hold"],
        "equilibrium": grasp["equilibrium"],
        "effort": grasp["effort"],
        "drop": grasp["drop"],
    }
