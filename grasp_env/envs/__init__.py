"""The engine every task runs on (``engine.TaskEnv``) and the one-job modules it is composed of;
the registered envs (``grasp.GraspCylinderEnv``, ``grasp.GraspPyramidEnv``,
``lift.LiftCylinderEnv``, ``lift.LiftPyramidEnv``) are thin subclasses naming their task
(``grasp_env.tasks``). docs/layout.md."""
