"""Benchmarks, measurements and probes of grasp_env; not installed with the package.

Run each from the repository root as a module, e.g. ``python -m benchmarks.bench_env`` (the
root is then on ``sys.path``, so ``benchmarks``, ``agents``, ``eval`` and ``grasp_env`` import
from this checkout). Shared parts live here too: ``bench_setup`` (the envs, physics and agents
the speed benchmarks run) and ``grasp_samplers`` (random grasps and a plain-qhull oracle, also
used by the tests).
"""
