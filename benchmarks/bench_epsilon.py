"""Benchmark: plain scipy ConvexHull epsilon vs the certified fast kernel, on the same wrenches.

Usage: python -m benchmarks.bench_epsilon [--n 360] [--seed 0] [--repeats 5]

Draws ``--n`` random grasps spread over the groups k = 3..8 contacts x m = 4, 8 cone edges
(contacts on spheres, cylinders and boxes, inward normals, mu in [0.1, 1]; see
``benchmarks/grasp_samplers.py``), builds their primitive wrenches with
``grasp_env.mechanics.primitive_wrenches`` and, per group, prints the median / p90 time of

* ``qhull``: ``ConvexHull(W)`` and the smallest facet offset (the plain reference),
* ``fast``: ``hull_epsilon.epsilon_fast(W)``,
* ``fc``: ``hull_epsilon.is_force_closure_fast(W)``,

the ratio of medians (also over the force-closure grasps alone, where the kernel cannot stop
early), the largest |fast - qhull| over certified answers, the fraction certified
and the force-closure agreement (grasps with a reference epsilon within 1e-12 of 0 are left out
of that: their sign is rounding).  Each time is the median of ``--repeats`` back-to-back calls
on one grasp.

A second table times the public API end to end, from positions/normals/mu/center (what a user
or the env pays, validation and wrench construction included): ``ferrari_canny`` and
``is_force_closure`` (method "auto") against the plain route, ``primitive_wrenches`` then
``ConvexHull`` of its output, on fresh grasps of the same groups, with the largest
|ferrari_canny - qhull| and the force-closure disagreements (``--no-e2e`` skips it).  Its
"numpy pw" columns time the same public functions with ``backend="reference"`` (the numpy
wrench builder; same hull route), answers checked identical, so both builders are measured in
one run.

Finally it measures the first call in a fresh process with an empty numba cache
(compile) and with the cache that compile left (load), in subprocesses.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks import grasp_samplers
from grasp_env.mechanics import Grasp, ferrari_canny, is_force_closure, primitive_wrenches
from grasp_env.mechanics.hull_epsilon import epsilon_fast, is_force_closure_fast

COLD_SNIPPET = """
import time
t0 = time.perf_counter()
import numpy as np
from grasp_env.mechanics.hull_epsilon import epsilon_fast
w = np.random.default_rng(0).normal(size=(40, 6))
t1 = time.perf_counter()
eps, ok = epsilon_fast(w)
t2 = time.perf_counter()
print(f"{t1 - t0:.4f} {t2 - t1:.4f} {ok}")
"""


def grasp_args(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray, float]:
    shape = rng.integers(3)
    sampler = (grasp_samplers.sphere_grasp, grasp_samplers.cylinder_grasp,
               grasp_samplers.box_grasp)[shape]
    pos, nrm = sampler(rng, k)
    return pos, nrm, float(rng.uniform(0.1, 1.0))


def grasp_wrenches(rng: np.random.Generator, k: int, m: int) -> np.ndarray:
    pos, nrm, mu = grasp_args(rng, k)
    return primitive_wrenches(pos, nrm, mu, np.zeros(3), num_edges=m)


def timed(fn, w, repeats: int) -> tuple[float, object]:
    ts = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn(w)
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def end_to_end(rng: np.random.Generator, groups, per: int, repeats: int) -> None:
    """Public ferrari_canny / is_force_closure vs primitive_wrenches + ConvexHull, per group."""
    print("\nend to end from positions/normals/mu/center (ms); ratio = plain median / API median;")
    print("'numpy pw' = the same API with the wrenches built by numpy primitive_wrenches")
    print(
        f"{'k':>2} {'m':>2} | {'pw+qhull':>8} | {'ferrari_canny':>13} {'ratio':>5} "
        f"{'numpy pw':>8} {'ratio':>5} | {'is_force_closure':>16} {'ratio':>5} {'numpy pw':>8} "
        f"{'ratio':>5} | {'max|diff|':>9} {'fc bad':>6} {'changed':>7}"
    )
    c = np.zeros(3)
    all_t = [[] for _ in range(5)]
    worst, n_bad, n_changed = 0.0, 0, 0
    for k, m in groups:
        ts = [[] for _ in range(5)]
        bad, diff, changed = 0, 0.0, 0
        for _ in range(per):
            pos, nrm, mu = grasp_args(rng, k)

            def plain(_, pos=pos, nrm=nrm, mu=mu, m=m):
                w = primitive_wrenches(pos, nrm, mu, c, num_edges=m)
                return grasp_samplers.qhull_epsilon(w)

            def api_eps(_, pos=pos, nrm=nrm, mu=mu, m=m):
                return ferrari_canny(pos, nrm, mu, c, num_edges=m, method="auto")

            def api_fc(_, pos=pos, nrm=nrm, mu=mu, m=m):
                return is_force_closure(pos, nrm, mu, c, num_edges=m, method="auto")

            def numpy_eps(_, pos=pos, nrm=nrm, mu=mu, m=m):
                g = Grasp(pos, nrm, mu, c)
                return ferrari_canny(g, num_edges=m, method="auto", backend="reference")

            def numpy_fc(_, pos=pos, nrm=nrm, mu=mu, m=m):
                g = Grasp(pos, nrm, mu, c)
                return is_force_closure(g, num_edges=m, method="auto", backend="reference")

            t_q, ref = timed(plain, None, repeats)
            t_e, eps = timed(api_eps, None, repeats)
            t_c, fc = timed(api_fc, None, repeats)
            t_e0, eps0 = timed(numpy_eps, None, repeats)
            t_c0, fc0 = timed(numpy_fc, None, repeats)
            for lst, t in zip(ts, (t_q, t_e, t_e0, t_c, t_c0), strict=True):
                lst.append(t)
            diff = max(diff, abs(eps - ref))
            changed += (eps != eps0) + (fc != fc0)
            if abs(ref) > 1e-12 and fc != (ref > 0.0):
                bad += 1
        q, e, e0, f, f0 = (float(np.median(x)) * 1e3 for x in ts)
        print(
            f"{k:>2} {m:>2} | {q:>8.3f} | {e:>13.4f} {q / e:>5.0f} {e0:>8.4f} {q / e0:>5.0f} | "
            f"{f:>16.4f} {q / f:>5.0f} {f0:>8.4f} {q / f0:>5.0f} | {diff:>9.1e} {bad:>6} "
            f"{changed:>7}"
        )
        worst = max(worst, diff)
        for acc, x in zip(all_t, ts, strict=True):
            acc += x
        n_bad += bad
        n_changed += changed
    q, e, e0, f, f0 = (float(np.median(x)) * 1e3 for x in all_t)
    print(
        f"all    plain {q:.3f} ms, ferrari_canny {e:.4f} ms (x{q / e:.0f}; numpy pw {e0:.4f} ms, "
        f"x{q / e0:.0f}), is_force_closure {f:.4f} ms (x{q / f:.0f}; numpy pw {f0:.4f} ms, "
        f"x{q / f0:.0f}); max|diff| {worst:.1e}; fc disagreements {n_bad}; answers changed by "
        f"the builder {n_changed}"
    )


def cold_start() -> list[tuple[float, float, float]]:
    """(imports, first call, whole process) seconds: empty numba cache, then the warm cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        res = []
        for _ in range(2):
            t = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-c", COLD_SNIPPET], env=env, capture_output=True, text=True,
                check=True,
            )
            wall = time.perf_counter() - t
            imports, first, ok = out.stdout.split()
            if ok != "True":
                raise RuntimeError("cold-start call was not certified")
            res.append((float(imports), float(first), wall))
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=360, help="number of random grasps (all groups)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5, help="timed calls per grasp and method")
    ap.add_argument("--no-cold", action="store_true", help="skip the subprocess cold start")
    ap.add_argument("--no-e2e", action="store_true", help="skip the end-to-end API table")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    groups = [(k, m) for k in range(3, 9) for m in (4, 8)]
    per = max(1, args.n // len(groups))
    print(f"{per * len(groups)} grasps ({per} per group), seed {args.seed}, "
          "wrenches from primitive_wrenches")
    # warm up (compile or load the kernel) outside the timings
    w0 = grasp_wrenches(rng, 5, 8)
    epsilon_fast(w0)
    is_force_closure_fast(w0)
    hdr = (
        f"{'k':>2} {'m':>2} {'FC':>5} | {'qhull med':>9} {'p90':>7} | {'fast med':>8} {'p90':>7} "
        f"{'ratio':>5} | {'FC only: qhull':>14} {'fast':>7} {'ratio':>5} | {'fc med':>7} "
        f"{'ratio':>5} | {'max|diff|':>9} {'cert':>5} {'fc ok':>6}"
    )
    print("times in ms; ratio = qhull median / kernel median on the same grasps")
    print(hdr)
    all_q, all_f, all_c, worst = [], [], [], 0.0
    n_cert = n_tot = fc_bad = fc_cmp = 0
    for k, m in groups:
        tq, tf, tc, diffs, is_fc = [], [], [], [], []
        cert = 0
        good = bad = 0
        for _ in range(per):
            w = grasp_wrenches(rng, k, m)
            t_q, ref = timed(grasp_samplers.qhull_epsilon, w, args.repeats)
            t_f, (eps, ok) = timed(epsilon_fast, w, args.repeats)
            t_c, (fc, fc_ok) = timed(is_force_closure_fast, w, args.repeats)
            tq.append(t_q)
            tf.append(t_f)
            tc.append(t_c)
            is_fc.append(ref > 0.0)
            if ok:
                cert += 1
                diffs.append(abs(eps - ref))
            if fc_ok and abs(ref) > 1e-12:
                if fc == (ref > 0):
                    good += 1
                else:
                    bad += 1
        tq, tf, tc = (np.array(x) * 1e3 for x in (tq, tf, tc))
        sel = np.array(is_fc)
        md = max(diffs) if diffs else float("nan")
        worst = max(worst, md) if diffs else worst
        if sel.any():
            fq, ff = np.median(tq[sel]), np.median(tf[sel])
            fc_cols = f"{fq:>14.3f} {ff:>7.4f} {fq / ff:>5.0f}"
        else:
            fc_cols = f"{'-':>14} {'-':>7} {'-':>5}"
        print(
            f"{k:>2} {m:>2} {int(sel.sum()):>2}/{per:<2} | {np.median(tq):>9.3f} "
            f"{np.percentile(tq, 90):>7.3f} | {np.median(tf):>8.4f} {np.percentile(tf, 90):>7.4f} "
            f"{np.median(tq) / np.median(tf):>5.0f} | {fc_cols} | {np.median(tc):>7.4f} "
            f"{np.median(tq) / np.median(tc):>5.0f} | {md:>9.1e} {cert / per:>5.0%} "
            f"{good:>3}/{good + bad:<3}"
        )
        all_q += list(tq)
        all_f += list(tf)
        all_c += list(tc)
        n_cert += cert
        n_tot += per
        fc_bad += bad
        fc_cmp += good + bad
    q, f, c = np.median(all_q), np.median(all_f), np.median(all_c)
    print(
        f"all    qhull {q:.3f} ms, fast {f:.4f} ms (x{q / f:.0f}), fc {c:.4f} ms (x{q / c:.0f}); "
        f"max|diff| {worst:.1e}; certified {n_cert}/{n_tot}; fc disagreements {fc_bad}/{fc_cmp}"
    )
    if not args.no_e2e:
        end_to_end(rng, groups, per, args.repeats)
    if not args.no_cold:
        for label, (imp, first, wall) in zip(("empty", "warm"), cold_start(), strict=True):
            print(
                f"fresh process, {label} numba cache: first call {first:.2f} s (imports of numpy "
                f"and grasp_env.mechanics before it {imp:.2f} s, whole process {wall:.2f} s)"
            )


if __name__ == "__main__":
    main()
