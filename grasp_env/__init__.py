"""grasp_env: a MuJoCo tendon-driven hand as Gymnasium grasping environments.

Importing the package only registers the environments (the env modules, MuJoCo and numba
load on ``gymnasium.make``; when they do, ``numba_cache`` and ``mujoco_log`` configure them):

* ``grasp_env/GraspCylinder-v0``: hold an upright cylinder against gravity;
* ``grasp_env/GraspPyramid-v0``: hold an apex-down square pyramid;
* ``grasp_env/LiftCylinder-v0``, ``grasp_env/LiftPyramid-v0``: lift one off a table;
* all four again as ``-v1``: v0's rules on cheaper physics (:data:`V1_TASKS`: the hold
  tasks on :data:`V1_PHYSICS`, the lift tasks on :data:`LIFT_V1_PHYSICS`).

All run at 25 Hz (v0: frame_skip 20 x 2 ms; v1: 8 x 5 ms on the hold tasks, 10 x 4 ms on the
lift tasks): the hold tasks for 40 steps (1.6 s; the support is released at 0.2 s), the lift
tasks for 125 (5 s). See ``docs/environments.md``, ``docs/lift.md``, ``docs/v1_physics.md`` and
the env classes' docstrings.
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

#: The hold tasks' ``-v1`` physics: 5 ms x 8 MuJoCo steps per 40 ms env step instead of
#: 2 ms x 20, every other solver option v0's (about half the physics cost per env step,
#: scripted success within 3 points of v0: docs/v1_physics.md). Written here, not in
#: ``envs.config``, so that registering the ids does not import MuJoCo.
V1_PHYSICS: dict[str, float | int] = {"timestep": 0.005, "frame_skip": 8}
#: The lift tasks' ``-v1`` physics: 4 ms x 10, every other solver option v0's. Not
#: :data:`V1_PHYSICS`: on 5 ms x 8 the scripted reference lifts 25.5 points fewer cylinders.
#: 4 ms x 10, the best point measured, misses the fidelity bar too: its scripted reference
#: lifts 5.0 [2.0, 8.0] points MORE cylinders than v0 (400 paired seeds) and drops 1.7x as
#: many pyramids, so Lift v1 results are not comparable with Lift v0 results
#: (docs/v1_physics.md, "Lift tasks").
LIFT_V1_PHYSICS: dict[str, float | int] = {"timestep": 0.004, "frame_skip": 10}

#: Every registered id: (entry point, step limit, kwargs). A task is a module in
#: ``grasp_env.tasks`` with a thin env class (``grasp_env.envs.grasp``, ``grasp_env.envs.lift``)
#: and rows here; a variant of a task (other physics, other rules) is a row with ``kwargs``.
_ENVS: dict[str, tuple[str, int, dict[str, float | int]]] = {
    "grasp_env/GraspCylinder-v0": ("grasp_env.envs.grasp:GraspCylinderEnv", MAX_EPISODE_STEPS, {}),
    "grasp_env/GraspPyramid-v0": ("grasp_env.envs.grasp:GraspPyramidEnv", MAX_EPISODE_STEPS, {}),
    # lift tasks: grasp an object from a table with the hand on an actuated wrist
    "grasp_env/LiftCylinder-v0": ("grasp_env.envs.lift:LiftCylinderEnv", LIFT_EPISODE_STEPS, {}),
    "grasp_env/LiftPyramid-v0": ("grasp_env.envs.lift:LiftPyramidEnv", LIFT_EPISODE_STEPS, {}),
}
#: v1: v0's rules on cheaper physics. Each task that has a -v1 (its v0 id) -> the ``kwargs``
#: its -v1 id registers; the one source of "which id has a -v1, on which physics".
V1_TASKS: dict[str, dict[str, float | int]] = {
    "grasp_env/GraspCylinder-v0": V1_PHYSICS,
    "grasp_env/GraspPyramid-v0": V1_PHYSICS,
    "grasp_env/LiftCylinder-v0": LIFT_V1_PHYSICS,
    "grasp_env/LiftPyramid-v0": LIFT_V1_PHYSICS,
}
_ENVS.update({env_id.replace("-v0", "-v1"): (_ENVS[env_id][0], _ENVS[env_id][1],
                                             dict(physics))
              for env_id, physics in V1_TASKS.items()})

#: Applied by ``gymnasium.make`` outside its TimeLimit: tells the env the step limit the caller
#: chose, for the ``time`` observation (``grasp_env.envs.horizon``).
_HORIZON = gymnasium.envs.registration.WrapperSpec(
    name="SyncTimeHorizon", entry_point="grasp_env.envs.horizon:SyncTimeHorizon", kwargs={})

for _id, (_entry, _steps, _kwargs) in _ENVS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_steps,
                           kwargs=dict(_kwargs), additional_wrappers=(_HORIZON,))
