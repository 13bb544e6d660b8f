"""grasp_env: a MuJoCo tendon-driven hand as Gymnasium grasping environments.

Importing the package only registers the environments (the env modules, MuJoCo and numba
load on ``gymnasium.make``; when they do, ``numba_cache`` and ``mujoco_log`` configure them):

* ``grasp_env/GraspCylinder-v0``: hold an upright cylinder against gravity;
* ``grasp_env/GraspPyramid-v0``: hold an apex-down square pyramid;
* ``grasp_env/LiftCylinder-v0``, ``grasp_env/LiftPyramid-v0``: lift one off a table.

All run at 25 Hz (frame_skip 20 x 2 ms): the hold tasks for 40 steps (1.6 s; the support is
released at 0.2 s), the lift tasks for 125 (5 s). See ``docs/environments.md``, ``docs/lift.md``
and the env classes' docstrings.
"""

from __future__ import annotations

import gymnasium

from grasp_env.post_import_hooks import run_after_import

#: Logger that receives MuJoCo's warnings once MuJoCo loads (``grasp_env.mujoco_log``); defined
#: before the hooks below, which may run at once when MuJoCo is already imported.
MUJOCO_LOGGER = "grasp_env.mujoco"

# numba: kernels cached outside the package, one compile at a time across processes;
# MuJoCo: warnings to logging, no MUJOCO_LOG.TXT. Applied when each is first imported.
run_after_import("numba", "grasp_env.numba_cache")
run_after_import("mujoco", "grasp_env.mujoco_log")

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 40
LIFT_EPISODE_STEPS = 125

#: Every registered id: (entry point, step limit). A task is a module in ``grasp_env.tasks``
#: with a thin env class (``grasp_env.envs.grasp``, ``grasp_env.envs.lift``) and one row
#: here; a variant of a task (other physics, other rules) is a row with ``kwargs``.
_ENVS: dict[str, tuple[str, int]] = {
    "grasp_env/GraspCylinder-v0": ("grasp_env.envs.grasp:GraspCylinderEnv", MAX_EPISODE_STEPS),
    "grasp_env/GraspPyramid-v0": ("grasp_env.envs.grasp:GraspPyramidEnv", MAX_EPISODE_STEPS),
    # lift tasks: grasp an object from a table with the hand on an actuated wrist
    "grasp_env/LiftCylinder-v0": ("grasp_env.envs.lift:LiftCylinderEnv", LIFT_EPISODE_STEPS),
    "grasp_env/LiftPyramid-v0": ("grasp_env.envs.lift:LiftPyramidEnv", LIFT_EPISODE_STEPS),
}

#: Applied by ``gymnasium.make`` outside its TimeLimit: tells the env the step limit the caller
#: chose, for the ``time`` observation (``grasp_env.envs.horizon``).
_HORIZON = gymnasium.envs.registration.WrapperSpec(
    name="SyncTimeHorizon", entry_point="grasp_env.envs.horizon:SyncTimeHorizon", kwargs={})

for _id, (_entry, _steps) in _ENVS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_steps,
                           additional_wrappers=(_HORIZON,))
