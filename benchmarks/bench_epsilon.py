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

Recorded grasps (``--recorded FILE``, instead of the random ones): the contact sets of real
grasps, as the envs and the ``GraspQuality`` wrapper see them, profiled per source and cone
edges (:func:`profile_recorded`): the kernel's statuses (certified positive or zero, or the
qhull fallback), its iterations and facets, its time, the fallback's qhull time, and the qhull
reference on every set for the agreement. ``--record FILE`` first records them
(:func:`record_grasps`): every step with the contacts force closure needs of
``--record-rounds`` rounds of the scripted close-and-hold on ``HandManipulateBlock-v1`` (the
overhead benchmark's grasp, ``benchmarks.bench_grasp_quality``; needs the ``foreign`` extra)
and of the scripted lift on ``grasp_env/LiftCylinder-v0`` (``agents.scripted_lift``), read
through the wrapper's contact read.

    python -m benchmarks.bench_epsilon --record benchmarks/results/grasp_sets_2026-12-24.npz \
        --recorded benchmarks/results/grasp_sets_2026-12-24.npz

``--grip`` (with ``--recorded``) times the compiled least-grip LP (``grip_compiled.min_grip``,
what the envs and the wrapper call on every grasp step) on the recorded grasps instead, under
a 1 N weight along -z (the recordings' world frame), per source and cone edges
(:func:`compare_grip`): CPU time per call and a digest of all its outputs. ``--grip-against
COMMIT`` runs the same timing on that commit's ``grasp_env`` (a temporary git worktree, its
own numba cache) in alternate fresh processes, ``--rounds`` each, so the before / after
figures come from one run, and says whether both commits' outputs are the same bit for bit:

    python -m benchmarks.bench_epsilon --recorded benchmarks/results/grasp_sets_2026-12-24.npz \
        --grip --grip-against HEAD~1 --rounds 5
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks import grasp_samplers
from grasp_env.mechanics import (
    Grasp,
    epsilon_from_wrenches,
    ferrari_canny,
    is_force_closure,
    primitive_wrenches,
)
from grasp_env.mechanics.assess import MIN_CONTACTS_FOR_CLOSURE
from grasp_env.mechanics.hull_epsilon import (
    epsilon_fast,
    epsilon_fast_stats,
    is_force_closure_fast,
)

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


#: The contact fields of a recorded grasp (per contact) and of its set (per grasp).
CONTACT_FIELDS = ("positions", "normals", "mu", "torsion")
SET_FIELDS = ("center", "torque_scale", "soft")
#: Steps per round of each recorded source, and the scripted lift's env.
RECORD_STEPS = {"shadow close and hold": 25, "LiftCylinder-v0 scripted lift": 125}
LIFT_ID = "grasp_env/LiftCylinder-v0"


def _grasp_rows(wrapper, data) -> dict[str, object] | None:
    """This step's hand-object contacts as the wrapper reads them (None below the contacts
    force closure needs): the fields of :data:`CONTACT_FIELDS` and :data:`SET_FIELDS`."""
    quality = wrapper.contact_quality
    contacts = quality.contacts(data)
    if contacts.count < MIN_CONTACTS_FOR_CLOSURE[contacts.contact_model]:
        return None
    return {"positions": contacts.positions.copy(), "normals": contacts.normals.copy(),
            "mu": contacts.mu.copy(), "torsion": contacts.torsion.copy(),
            "center": data.xipos[wrapper.object_body].copy(),
            "torque_scale": quality.torque_scale, "soft": contacts.contact_model == "soft"}


def _record_source(wrapper, rounds: int, steps: int, act, start=None
                   ) -> list[dict[str, object]]:
    """The grasps of ``rounds`` seeded rounds of ``steps`` steps of ``act(obs)`` on the
    wrapped env (``start(obs, info)``, if given, starts each round)."""
    found = []
    for r in range(rounds):
        obs, info = wrapper.reset(seed=r)
        if start is not None:
            start(obs, info)
        for _ in range(steps):
            obs, _, terminated, truncated, info = wrapper.step(act(obs))
            rows = _grasp_rows(wrapper, wrapper.unwrapped.data)
            if rows is not None:
                found.append(rows)
            if terminated or truncated:
                break
    return found


def record_grasps(rounds: int) -> dict[str, list[dict[str, object]]]:
    """The recorded grasps of each source of :data:`RECORD_STEPS` (see the module docstring).

    Both sources are read through ``GraspQuality``'s contact read (on our env it equals the
    env's own, tested), so each grasp is exactly what the mechanics get."""
    import gymnasium as gym

    import grasp_env  # noqa: F401  (registers the ids)
    from agents.scripted_lift import ScriptedLiftAgent
    from benchmarks.bench_grasp_quality import shadow_close_action
    from benchmarks.bench_training import GR_ID
    from benchmarks.robotics_joint_fix import load_gymnasium_robotics
    from grasp_env.wrappers import GraspQuality

    found = {}
    if load_gymnasium_robotics():
        shadow = GraspQuality(gym.make(GR_ID), "object")
        close = shadow_close_action(shadow.unwrapped.model)
        found["shadow close and hold"] = _record_source(
            shadow, rounds, RECORD_STEPS["shadow close and hold"], lambda obs: close)
        shadow.close()
    else:
        print(f"{GR_ID} needs gymnasium-robotics: its grasps are not recorded", file=sys.stderr)
    lift = GraspQuality(gym.make(LIFT_ID), "object")
    agent = ScriptedLiftAgent(lift)
    found["LiftCylinder-v0 scripted lift"] = _record_source(
        lift, rounds, RECORD_STEPS["LiftCylinder-v0 scripted lift"], agent.predict, agent.reset)
    lift.close()
    return found


def save_grasps(found: dict[str, list[dict[str, object]]], path: Path) -> None:
    """Write :func:`record_grasps`' grasps to ``path`` (npz: per source, the contacts of all
    its grasps stacked, each grasp's first contact, and the per-grasp fields)."""
    arrays = {}
    for i, (source, grasps) in enumerate(found.items()):
        arrays[f"source{i}"] = np.array(source)
        for name in CONTACT_FIELDS:
            arrays[f"source{i}/{name}"] = np.concatenate([g[name] for g in grasps])
        arrays[f"source{i}/first"] = np.cumsum([0] + [len(g["mu"]) for g in grasps])
        for name in SET_FIELDS:
            arrays[f"source{i}/{name}"] = np.array([g[name] for g in grasps])
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)


def load_grasps(path: Path) -> dict[str, list[Grasp]]:
    """The recorded grasps of ``path`` (:func:`save_grasps`) as ``mechanics.Grasp``s, per
    source, in step order."""
    with np.load(path) as stored:
        z = {key: stored[key] for key in stored.files}
    found = {}
    i = 0
    while f"source{i}" in z:
        first, per = z[f"source{i}/first"], {name: z[f"source{i}/{name}"]
                                             for name in CONTACT_FIELDS + SET_FIELDS}
        grasps = []
        for j in range(len(first) - 1):
            rows = slice(first[j], first[j + 1])
            grasps.append(Grasp(
                per["positions"][rows], per["normals"][rows], per["mu"][rows],
                per["center"][j], model="soft" if per["soft"][j] else "point",
                torsion=per["torsion"][rows], torque_scale=float(per["torque_scale"][j])))
        found[str(z[f"source{i}"])] = grasps
        i += 1
    return found


def cpu_timed(fn: Callable[[np.ndarray], object], w: np.ndarray, repeats: int) -> float:
    """Median thread CPU time (s) of ``repeats`` calls ``fn(w)`` (on a shared machine the
    wall clock of a sub-millisecond call mostly measures who else ran)."""
    ts = []
    for _ in range(repeats):
        t = time.thread_time()
        fn(w)
        ts.append(time.thread_time() - t)
    return float(np.median(ts))


def profile_recorded(grasps: dict[str, list[Grasp]], edges: tuple[int, ...] = (8, 4),
                     repeats: int = 5) -> list[dict[str, object]]:
    """Per source and cone edges: the kernel's statuses, iterations, facets and CPU time on
    each recorded grasp's wrenches, the qhull reference's time and epsilon on each
    (``epsilon_from_wrenches(method="qhull")``: what a fallback costs), and the largest
    |kernel - qhull| over the certified answers. The reference, not the plain oracle of the
    random table: plain qhull fails (QH6271-style precision errors) on a few of these sets,
    which the reference's retries get through."""
    rows = []
    for source, found in grasps.items():
        for m in edges:
            stats, t_fast, t_qhull, diff = [], [], [], 0.0
            for grasp in found:
                w = primitive_wrenches(grasp, num_edges=m)
                stats.append((w.shape[0], epsilon_fast_stats(w)))
                t_fast.append(cpu_timed(epsilon_fast, w, repeats))
                start = time.thread_time()
                ref = epsilon_from_wrenches(w, method="qhull")
                t_qhull.append(time.thread_time() - start)
                eps, ok = epsilon_fast(w)
                if ok:
                    diff = max(diff, abs(eps - ref))
            status = np.array([s.status for _, s in stats])
            fallback = status == 2  # ST_UNCERTAIN: qhull answers
            rows.append({
                "source": source, "edges": m, "grasps": len(found),
                "wrenches": float(np.median([n for n, _ in stats])),
                "positive": int(np.sum(status == 0)), "zero": int(np.sum(status == 1)),
                "fallback": int(np.sum(fallback)),
                "iterations": (float(np.median([s.iterations for _, s in stats])),
                               max(s.iterations for _, s in stats)),
                "facets": (float(np.median([s.facets for _, s in stats])),
                           max(s.facets for _, s in stats)),
                "kernel us": (float(np.median(t_fast)) * 1e6,
                              float(np.percentile(t_fast, 90)) * 1e6),
                "qhull ms": float(np.median(t_qhull)) * 1e3,
                "fallback qhull ms": (float(np.median(np.array(t_qhull)[fallback])) * 1e3
                                      if fallback.any() else None),
                "max diff": diff})
    return rows


def profile_report(rows: list[dict[str, object]]) -> str:
    """The :func:`profile_recorded` table (markdown)."""
    lines = ["| source | edges | grasps | wrenches (median) | certified > 0 / = 0 / qhull "
             "fallback | iterations (median, max) | facets (median, max) | kernel CPU us "
             "(median, p90) | qhull CPU ms (median; on the fallbacks) | max abs(kernel - qhull) "
             "|", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fb = "" if r["fallback qhull ms"] is None else f"; {r['fallback qhull ms']:.1f}"
        lines.append(
            f"| {r['source']} | {r['edges']} | {r['grasps']} | {r['wrenches']:g} | "
            f"{r['positive']} / {r['zero']} / {r['fallback']} | {r['iterations'][0]:g}, "
            f"{r['iterations'][1]} | {r['facets'][0]:g}, {r['facets'][1]} | "
            f"{r['kernel us'][0]:.0f}, {r['kernel us'][1]:.0f} | {r['qhull ms']:.1f}{fb} | "
            f"{r['max diff']:.1e} |")
    return "\n".join(lines)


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


#: The least-grip timing's load: a 1 N weight along -z (N, N m).
GRIP_LOAD = (0.0, 0.0, -1.0, 0.0, 0.0, 0.0)

GRIP_SNIPPET = """
import hashlib, json, sys, time
import numpy as np
from grasp_env.mechanics import grip_compiled
from grasp_env.mechanics.contacts import edge_trig

with np.load(sys.argv[1]) as stored:
    z = {key: stored[key] for key in stored.files}
load, passes, out = z["load"], int(sys.argv[2]), {}
for key in sorted(z["sets"]):
    first, m = z[key + "/first"], int(z[key + "/edges"])
    ca, sa = edge_trig(m)
    calls = [(z[key + "/positions"][a:b], z[key + "/normals"][a:b], z[key + "/center"][j],
              z[key + "/mu"][a:b], load, ca, sa)
             for j, (a, b) in enumerate(zip(first[:-1], first[1:]))]
    digest = hashlib.sha256()
    for args in calls:  # compiles or loads the kernel on the first
        for part in grip_compiled.min_grip(*args):
            digest.update(np.ascontiguousarray(part).tobytes())
    times = []
    for _ in range(passes):
        start = time.thread_time()
        for args in calls:
            grip_compiled.min_grip(*args)
        times.append((time.thread_time() - start) / len(calls))
    out[str(key)] = [float(np.median(times)), digest.hexdigest()]
print(json.dumps(out))
"""


def write_grip_inputs(grasps: dict[str, list[Grasp]], edges: tuple[int, ...], path: Path) -> None:
    """The least-grip kernel's inputs of every recorded grasp, per source and cone edges, as
    plain arrays (npz) that any commit's ``grip_compiled.min_grip`` takes."""
    arrays: dict[str, np.ndarray] = {"load": np.array(GRIP_LOAD)}
    keys = []
    for source, found in grasps.items():
        for m in edges:
            key = f"{source}|{m}"
            keys.append(key)
            for name in ("positions", "normals", "mu"):
                arrays[f"{key}/{name}"] = np.concatenate([getattr(g, name) for g in found])
            arrays[f"{key}/center"] = np.array([g.center for g in found])
            arrays[f"{key}/first"] = np.cumsum([0] + [g.count for g in found])
            arrays[f"{key}/edges"] = np.array(m)
    arrays["sets"] = np.array(keys)
    np.savez(path, **arrays)


def time_grip(inputs: Path, root: Path, passes: int, cache_dir: str | None = None
              ) -> dict[str, tuple[float, str]]:
    """{source|edges: (CPU s per call, output digest)} of ``min_grip`` on ``inputs``, in a
    fresh process that imports ``grasp_env`` from ``root``."""
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", GRIP_SNIPPET, str(inputs), str(passes)],
                         env=env, cwd=root, capture_output=True, text=True, check=True)
    return {key: (t, digest) for key, (t, digest) in json.loads(out.stdout).items()}


def compare_grip(grasps: dict[str, list[Grasp]], against: str | None, rounds: int,
                 passes: int, edges: tuple[int, ...] = (8, 4)) -> list[dict[str, object]]:
    """Per source and cone edges: median over ``rounds`` fresh processes of ``min_grip``'s CPU
    time per call on this checkout and, where ``against`` names a commit, on that commit
    (run first in every round), with whether their outputs agree bit for bit."""
    here = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        inputs = Path(tmp) / "grip_inputs.npz"
        write_grip_inputs(grasps, edges, inputs)
        roots = {"this tree": (here, None)}
        if against is not None:
            other = Path(tmp) / "other"
            subprocess.run(["git", "-C", str(here), "worktree", "add", "-q", "--detach",
                            str(other), against], check=True)
            roots = {against: (other, str(Path(tmp) / "numba")), **roots}
        try:
            found: dict[str, list[dict[str, tuple[float, str]]]] = {label: [] for label in roots}
            for _ in range(rounds):
                for label, (root, cache) in roots.items():
                    found[label].append(time_grip(inputs, root, passes, cache))
        finally:
            if against is not None:
                subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force",
                                str(other)], check=True)
    rows = []
    for key in found["this tree"][0]:
        source, m = key.rsplit("|", 1)
        row: dict[str, object] = {"source": source, "edges": int(m),
                                  "grasps": len(grasps[source])}
        for label, runs in found.items():
            row[label] = float(np.median([run[key][0] for run in runs])) * 1e6
            row[f"{label} digest"] = {run[key][1] for run in runs}
        rows.append(row)
    return rows


def grip_report(rows: list[dict[str, object]], labels: list[str]) -> str:
    """The :func:`compare_grip` table (markdown): us per call per commit, the ratio of the
    first to the last, and whether the outputs are the same bit for bit."""
    head = " | ".join(f"{label}: CPU us per call" for label in labels)
    lines = [f"| source | edges | grasps | {head} |"
             + (" before / after | outputs bitwise equal |" if len(labels) > 1 else ""),
             "|---|---|---|" + "---|" * len(labels) + ("---|---|" if len(labels) > 1 else "")]
    for r in rows:
        cells = " | ".join(f"{r[label]:.2f}" for label in labels)
        line = f"| {r['source']} | {r['edges']} | {r['grasps']} | {cells} |"
        if len(labels) > 1:
            digests = [r[f"{label} digest"] for label in labels]
            same = all(len(d) == 1 for d in digests) and len(set.union(*digests)) == 1
            line += f" {r[labels[0]] / r[labels[-1]]:.2f} | {'yes' if same else 'NO'} |"
        lines.append(line)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=360, help="number of random grasps (all groups)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5, help="timed calls per grasp and method")
    ap.add_argument("--no-cold", action="store_true", help="skip the subprocess cold start")
    ap.add_argument("--no-e2e", action="store_true", help="skip the end-to-end API table")
    ap.add_argument("--record", type=Path, default=None,
                    help="record the scripted grasps' contact sets to this npz first")
    ap.add_argument("--record-rounds", type=int, default=8, help="seeded rounds per source")
    ap.add_argument("--recorded", type=Path, default=None,
                    help="profile the kernel on these recorded grasps instead")
    ap.add_argument("--grip", action="store_true",
                    help="with --recorded: time the least-grip LP on them instead")
    ap.add_argument("--grip-against", default=None, metavar="COMMIT",
                    help="with --grip: that commit's least-grip LP beside this tree's")
    ap.add_argument("--rounds", type=int, default=5, help="--grip: fresh processes per commit")
    args = ap.parse_args()
    if args.record is not None:
        found = record_grasps(args.record_rounds)
        save_grasps(found, args.record)
        print(f"{args.record}: " + ", ".join(f"{len(g)} grasps of {s}" for s, g in found.items()))
    if args.recorded is not None:
        grasps = load_grasps(args.recorded)
        if args.grip:
            labels = ([args.grip_against] if args.grip_against else []) + ["this tree"]
            print(f"min_grip on the recorded grasps of {args.recorded} under {GRIP_LOAD}: "
                  f"median over {args.rounds} processes of the median over {args.repeats} "
                  "passes of every grasp")
            rows = compare_grip(grasps, args.grip_against, args.rounds, args.repeats)
            print(grip_report(rows, labels))
            return
        epsilon_fast(primitive_wrenches(next(iter(grasps.values()))[0]))  # compile or load
        print(f"the kernel on the recorded grasps of {args.recorded}, {args.repeats} calls each:")
        print(profile_report(profile_recorded(grasps, repeats=args.repeats)))
        return
    if args.record is not None:
        return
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
