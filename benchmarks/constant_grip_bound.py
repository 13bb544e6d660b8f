"""How many objects can one fixed grip force hold under a crush limit proportional to G_min?

A design tool for the candidate v1 hold rules, no simulation: objects are drawn as the env draws
them (material uniform from ``--materials``, mu uniform in the material's range, mass uniform -
or log-uniform with ``--log-mass`` - in ``--mass``), each with its analytic minimum grip ``G_min
= m g / mu`` (``envs.fragility.minimum_grip``, cylinder wall) and crush limit ``crush_scale x
CRUSH_MULTIPLES[material] x G_min`` (``envs.fragility.crush_limit``). A fixed grip force G holds
an object when ``need x G_min <= G <= limit``, ``need`` the least multiple of G_min that
survives the task's pulses (measured: a constant command holds cylinders down to ~1.7 G_min
under two pulses of <= 1 weight). The script prints, per setting, the largest share of objects
any single G holds - an upper bound for a constant command's success when crushing and slipping
are its only failures (tilt, pulses and geometry only lower it).

    python -m benchmarks.constant_grip_bound
    python -m benchmarks.constant_grip_bound --mass 0.02 0.6 --log-mass --crush-scale 0.5

Because the window ``[need, multiple] x G_min`` has a fixed ratio, the share is about
``log(multiple / need) / log(spread of G_min)``: getting a fixed grip under 20 % needs a
G_min spread of (multiple / need)^5 (docs/hold_v1_rules.md).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from grasp_env.envs.fragility import CRUSH_MULTIPLES, FragilitySpec, crush_limit
from grasp_env.envs.objects import MATERIALS

G = 9.81


def best_fixed_grip(mass: tuple[float, float], materials: tuple[str, ...], crush_scale: float,
                    need: float, log_mass: bool, n: int, rng: np.random.Generator
                    ) -> tuple[float, float]:
    """(largest share of objects one grip force holds, that force in N)."""
    spec = FragilitySpec(scale=crush_scale)
    which = rng.integers(0, len(materials), n)
    mu = np.array([rng.uniform(*MATERIALS[materials[i]].mu) for i in which])
    if log_mass:
        m = np.exp(rng.uniform(math.log(mass[0]), math.log(mass[1]), n))
    else:
        m = rng.uniform(mass[0], mass[1], n)
    g_min = m * G / mu
    limit = np.array([crush_limit(spec, materials[i], w * G, u, 0.0)
                      for i, w, u in zip(which, m, mu, strict=True)])
    grips = np.geomspace(0.1, 500.0, 600)
    share = [float(((f >= need * g_min) & (f <= limit)).mean()) for f in grips]
    i = int(np.argmax(share))
    return share[i], float(grips[i])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mass", type=float, nargs=2, action="append",
                    help="(low, high) kg; repeatable (default: four ranges)")
    ap.add_argument("--materials", nargs="+", default=sorted(CRUSH_MULTIPLES),
                    choices=sorted(CRUSH_MULTIPLES))
    ap.add_argument("--crush-scale", type=float, nargs="+", default=[1.0, 0.6, 0.5])
    ap.add_argument("--need", type=float, default=1.7, help="least grip / G_min that holds")
    ap.add_argument("--log-mass", action="store_true", help="log-uniform masses")
    ap.add_argument("--objects", type=int, default=20000)
    args = ap.parse_args(argv)
    masses = args.mass or [(0.15, 0.45), (0.15, 0.6), (0.05, 0.45), (0.02, 0.6)]
    print(f"multiples {CRUSH_MULTIPLES}, need {args.need:g} x G_min, "
          f"{'log-uniform' if args.log_mass else 'uniform'} mass, {args.objects} objects")
    for mass in masses:
        for scale in args.crush_scale:
            share, grip = best_fixed_grip(tuple(mass), tuple(args.materials), scale,
                                          args.need, args.log_mass, args.objects,
                                          np.random.default_rng(0))
            print(f"mass {mass[0]:g}-{mass[1]:g} kg, crush_scale {scale:g}: one grip of "
                  f"{grip:5.1f} N holds {share:5.1%} of the objects")


if __name__ == "__main__":
    main()
