"""Whether numpy's 3-vector products with a 3x3 matrix equal a plain loop, bit for bit.

Why: a compiled twin of an env's numpy arithmetic can only replace it in a v0 id if it is
tested equal to the last bit (the golden replays). numpy hands ``R @ x`` and ``x @ R`` to
BLAS, whose kernels (summation order, FMA) depend on the build and the CPU; this prints, for
``--trials`` random draws, the share where each differs from ``sum_k R[i, k] x[k]`` /
``sum_k x[k] R[k, j]`` evaluated left to right in a numba loop (docs/performance.md, "env.step
over physics")::

    .venv/bin/python -m benchmarks.matvec_bits --trials 200000
"""

from __future__ import annotations

import argparse
import sys

import numba
import numpy as np


@numba.njit(cache=True)
def looped_products(r, x):
    """(R @ x, x @ R) of a 3x3 R and a 3-vector x as plain loops, left to right."""
    mv = np.empty(3)
    vm = np.empty(3)
    for i in range(3):
        mv[i] = r[i, 0] * x[0] + r[i, 1] * x[1] + r[i, 2] * x[2]
        vm[i] = x[0] * r[0, i] + x[1] * r[1, i] + x[2] * r[2, i]
    return mv, vm


def mismatch_shares(trials: int, seed: int = 0) -> tuple[float, float]:
    """(share of draws where ``R @ x`` differs from the loop, the same for ``x @ R``)."""
    rng = np.random.default_rng(seed)
    bad_mv = bad_vm = 0
    for _ in range(trials):
        x, r = rng.normal(size=3), rng.normal(size=(3, 3))
        mv, vm = looped_products(r, x)
        bad_mv += not np.array_equal(r @ x, mv)
        bad_vm += not np.array_equal(x @ r, vm)
    return bad_mv / trials, bad_vm / trials


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200_000)
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error(f"--trials must be >= 1, got {args.trials}")
    mv, vm = mismatch_shares(args.trials)
    print(f"{args.trials} random draws: R @ x differs from the loop in {100 * mv:.1f} %, "
          f"x @ R in {100 * vm:.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
