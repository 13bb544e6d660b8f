"""The tasks the engine (``grasp_env.envs.engine.TaskEnv``) runs: one module per task.

``base`` is what a task is to the engine; ``hold`` (hold an object against gravity) and
``lift`` (lift an object off a table) are the registered ones, each with its outcome
(``hold_outcome``, ``lift_outcome``) and its docstring spec (``hold_doc``, ``lift_doc``);
``rewards`` holds the grasp reward terms they share.
"""
