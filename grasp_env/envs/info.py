"""The engine's ``info`` contract: the keys every task's step reports, and what they mean.

Plain data (no MuJoCo import), imported by the tasks (each adds its own keys: the hold
tasks' ``STEP_INFO``, the lift tasks' ``STEP_INFO`` in ``grasp_env.tasks``), by ``train``
(what it logs) and by ``eval`` (what it tabulates).
"""

from __future__ import annotations

__all__ = ["ENGINE_RESET_INFO", "ENGINE_STEP_INFO", "METRIC_KEYS", "REWARD_PREFIX"]

#: Keys of ``info`` on every ``step`` of every task (the unstable-step path included).
ENGINE_STEP_INFO: dict[str, str] = {
    "epsilon": "Ferrari-Canny epsilon of the hand-object contacts (0 = no force closure)",
    "force_closure": "True if the contacts are force closure (epsilon > 0)",
    "wrench_residual": ("|net wrench of contact forces + gravity| / weight (0 balanced, "
                        "1 free fall)"),
    "contact_count": "number of active hand-object contacts",
    "fingers_in_contact": "distinct fingers (palm excluded) touching the object",
    "min_grip_force": "least total contact normal force (N) that carries the weight; inf if none",
    "grip_feasible": "True if the current contacts can carry the weight (min-grip LP feasible)",
    "tendon_tension": "sum of the applied tendon tensions, N",
    "tension_needed": "sum of the tendon tensions the statics need for the minimum grip, N",
    "load_margin": ("friction the applied normal forces make available along the weight, minus "
                    "what the weight and their own push need, in weights (-1 no contact, "
                    "< 0 cannot hold; not in the reward)"),
    "friction_margin": ("1 - sum |friction force| / sum mu x normal force of the applied "
                        "contact forces (1 unused, 0 at the cone boundary; not in the reward)"),
    "is_success": "the episode's success flag (see the env's Episode End section)",
    "sim_unstable": "True on the step where the physics blew up (the episode truncates)",
    "grip_force": ("crush measure: total hand-object contact normal force, N, averaged over "
                   "the last crush_window steps"),
    "crushed": "True if grip_force exceeded the object's crush limit (the episode terminates)",
}
#: Keys of ``info`` on ``reset`` beside ``object`` (see the env's Episode End section).
ENGINE_RESET_INFO: dict[str, str] = {
    "crush_limit": "the object's crush limit on grip_force, N (inf when objects never crush)",
}

#: Step-info keys the envs report as metrics (logged as ``metrics/<key>``).
#: ``tension_needed`` is the env's analytic minimum of ``tendon_tension`` (tendon statics for
#: the minimum grip); ``min_grip_force`` is the minimum total contact normal force.
METRIC_KEYS: tuple[str, ...] = (
    "epsilon",
    "wrench_residual",
    "tendon_tension",
    "tension_needed",
    "min_grip_force",
    "force_closure",
    "fingers_in_contact",
)
#: Step-info keys starting with this prefix are reward terms (logged as ``reward/<term>``).
REWARD_PREFIX = "reward_"
