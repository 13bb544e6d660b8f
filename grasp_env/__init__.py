"""grasp_env: a MuJoCo tendon-driven hand as Gymnasium grasping environments.

Importing the package only registers the environments (the env modules, MuJoCo and numba
load on ``gymnasium.make``; when they do, ``numba_cache`` and ``mujoco_log`` configure them):

* ``grasp_env/GraspCylinder-v0``: hold an upright cylinder against gravity;
* ``grasp_env/GraspPyramid-v0``: hold an apex-down square pyramid.

Both run at 25 Hz (frame_skip 20 x 2 ms) for 40 steps (1.6 s; the support is released at
0.2 s). See ``docs/environments.md`` and the env classes' docstrings.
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

_ENVS = {
    "grasp_env/GraspCylinder-v0": "grasp_env.envs.grasp:GraspCylinderEnv",
    "grasp_env/GraspPyramid-v0": "grasp_env.envs.grasp:GraspPyramidEnv",
}

#: Applied by ``gymnasium.make`` outside its TimeLimit: tells the env the step limit the caller
#: chose, for the ``time`` observation (``grasp_env.envs.horizon``).
_HORIZON = gymnasium.envs.registration.WrapperSpec(
    name="SyncTimeHorizon", entry_point="grasp_env.envs.horizon:SyncTimeHorizon", kwargs={})

for _id, _entry in _ENVS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=MAX_EPISODE_STEPS,
                           additional_wrappers=(_HORIZON,))

# Lift tasks (issue 11): grasp an object from a table with the hand on an actuated wrist.
LIFT_EPISODE_STEPS = 125
_LIFT_ENVS = {
    "grasp_env/LiftCylinder-v0": "grasp_env.envs.lift:LiftCylinderEnv",
    "grasp_env/LiftPyramid-v0": "grasp_env.envs.lift:LiftPyramidEnv",
}
for _id, _entry in _LIFT_ENVS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=LIFT_EPISODE_STEPS,
                           additional_wrappers=(_HORIZON,))
