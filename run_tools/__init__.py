"""Run tools: the run-folder and command-line plumbing that ``train`` and ``eval`` share.

One place for what both CLIs need, so they cannot drift apart; each module has one job:

* :mod:`run_tools.errors` - :class:`UsageError` and :func:`run_cli` (bad input -> one
  ``error:`` line and exit code 2; Ctrl-C / SIGTERM -> exit 130 / 143 without a traceback);
* :mod:`run_tools.argparse_bridge` - dataclass -> argparse, ``KEY=VALUE`` options;
* :mod:`run_tools.atomic` - atomic file writes (models, statistics, JSON/YAML);
* :mod:`run_tools.seeds` - the seeding scheme (disjoint train / validation / eval blocks);
* :mod:`run_tools.envs` - env-id checks, ``gym.make`` and vectorised envs for SB3;
* :mod:`run_tools.checkpoints` - run-folder checkpoints: finding, loading, checking;
* :mod:`run_tools.info_scalars` - step infos reduced to the floats that get logged;
* :mod:`run_tools.provenance` - the repository root, package versions and git commit;
* :mod:`run_tools.runtime` - process setup: torch threads, worker signals, MuJoCo warnings.

It depends on the env package only through ``grasp_env.envs.info`` (the step-info contract);
``grasp_env`` never imports it.
"""
