"""The toolbox behind the ``train`` and ``eval`` command-line tools.

One place for what both CLIs need, so they cannot drift apart; each module has one job:

* :mod:`cli_toolbox.errors` - :class:`UsageError` and :func:`run_cli` (bad input -> one
  ``error:`` line and exit code 2; Ctrl-C / SIGTERM -> exit 130 / 143 without a traceback);
* :mod:`cli_toolbox.argparse_bridge` - dataclass -> argparse, ``KEY=VALUE`` options;
* :mod:`cli_toolbox.atomic` - atomic file writes (models, statistics, JSON/YAML);
* :mod:`cli_toolbox.seeds` - the seeding scheme (disjoint train / validation / eval blocks);
* :mod:`cli_toolbox.envs` - env-id checks, ``gym.make`` and vectorised envs for SB3;
* :mod:`cli_toolbox.checkpoints` - run-folder checkpoints: finding, loading, checking;
* :mod:`cli_toolbox.info_scalars` - step infos reduced to the floats that get logged;
* :mod:`cli_toolbox.provenance` - the repository root, package versions and git commit;
* :mod:`cli_toolbox.runtime` - process setup: torch threads, worker signals, MuJoCo warnings.

It depends on the env package only through ``grasp_env.envs.info`` (the step-info contract);
``grasp_env`` never imports it.
"""
