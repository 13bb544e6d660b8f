"""The lift envs' ``info`` contract: the hold tasks' keys that apply, plus the lift's own.

Plain data (no MuJoCo import). ``released`` and the disturbance keys of the hold tasks do
not exist here (no support, no pulses).
"""

from __future__ import annotations

from grasp_env.envs.info import RESET_INFO, STEP_INFO

__all__ = ["LIFT_RESET_INFO", "LIFT_STEP_INFO", "LIFT_STEP_INFO_KEYS"]

_HOLD_ONLY = ("released", "disturbance_force", "disturbance_torque")

#: Keys of ``info`` on every lift ``step`` (the unstable-step path included).
LIFT_STEP_INFO: dict[str, str] = {
    **{k: v for k, v in STEP_INFO.items() if k not in _HOLD_ONLY},
    "wrench_residual": ("|net wrench of the HAND's contact forces + gravity| / weight: before "
                        "lift-off, 1 - what the hand alone would carry (the table's support is "
                        "not counted)"),
    "object_rise": "object centre's height above its resting pose, m",
    "lifted": "True once the object has lifted off (rise >= lift_off_height)",
    "dropped": "True on the step the object is dropped after lift-off (the episode terminates)",
    "table_contact_count": "object-table contacts (never part of the grasp metrics)",
}
#: Keys of ``info`` on ``reset`` beside ``object``.
LIFT_RESET_INFO: dict[str, str] = {
    **RESET_INFO,
    "object_pose": "(7,) the object's resting pose on the table: position m, quaternion",
}
LIFT_STEP_INFO_KEYS: tuple[str, ...] = tuple(LIFT_STEP_INFO)
