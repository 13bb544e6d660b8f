"""PPO training (``python -m train --help``; docs/training.md).

:mod:`train.cli` picks a :class:`train.backend.Backend` - :mod:`train.sb3` (stable-baselines3,
the default) or :mod:`train.rllib` (Ray RLlib) - and :func:`train.backend.run_training` runs
it on a run folder whose shared steps live in :mod:`train.run_folder`. Beside them:
:mod:`train.hyperparams` (the YAML file), :mod:`train.bc` (behaviour cloning) and
:mod:`train.export` (shipping a run as a baseline).
"""
