"""Where one env step's time goes: MuJoCo's stage timers and our overhead by part.

For every registered env id (hold and lift) and three policies (uniform random actions, the
id's scripted agent - ``MechanicsGripAgent`` on the hold ids, ``ScriptedLiftAgent`` on the
lift ids - and max squeeze = every tendon at T_max, the wrist still) this runs seeded episodes
through the env's own ``env.step``. While a step runs, the functions it calls are wrapped by
timers (:data:`PARTS`: module functions of ``envs.features`` and the reward modules, and the
methods of the env's scene, mechanics, trackers and observation builder), so the profile
describes exactly the step users run, with no copy of it to drift; a part's time excludes
the wrapped parts it calls (each wrapped call is billed to its own part: the lift task's
table count, called from its info hook, reads as ``table``, not ``info``), and ``glue`` is
the step's time outside every part (the step's own lines, dict and dataclass building).

Columns, per env step (frame_skip MuJoCo steps), means over all steps:

* MuJoCo's ``mjData.timer`` (us per env step): ``step`` (all of ``mj_step``), ``pos``
  (kinematics, inertia, collision, constraint assembly), of which ``broad``/``narrow``
  collision phases and ``make`` (constraint rows); ``vel``; ``act``; ``solve`` (constraint
  solver); ``adv`` (integrator);
* ``ncon`` (all contacts) and ``hand`` (hand-object contacts with constraint rows) per
  MuJoCo step, ``iter``: ``data.solver_niter[0]`` per MuJoCo step (mean and max);
* our parts (us per env step, wall clock): ``act`` (action checks -> tensions, wrist target),
  ``cmd`` (tensions and wrist target -> ctrl/mocap, disturbance push), ``phys`` (``mj_step``
  wall time, the part MuJoCo's ``step`` timer covers), ``unst`` (instability check),
  ``cont`` (hand-object contact extraction), ``summ`` (contact metrics), ``mech`` (mechanics:
  epsilon, LP, statics, with the cache), ``appl`` (applied-force margins), ``outc`` (object
  com, the task's outcome), ``rew`` (reward terms and their scaling),
  ``table`` (lift: table-object contacts), ``info``, ``obs``, ``glue``; ``over`` = (the whole
  ``env.step``) / ``phys``; ``recomp`` = the fraction of steps on which the mechanics cache
  missed. The timers themselves add ~0.3 us per wrapped call (~15 per step) to ``over``.

    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --episodes 5
    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --episodes 5 --physics v1
    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --warm   # our part alone

``--phases`` profiles the lift ids under the scripted lift alone, per phase of the episode
(:data:`PHASES`: reach, grasp on the table, lifting, held at height; read from each step's
``info``): median and p90 per env step of the physics, the contact read, the contact pass
(residual and cache key), the mechanics (with its cache), the observation and the rest; on
the steps the mechanics recomputed, epsilon, the grip LP and the tendon statics timed alone on
the same contacts (:func:`mechanics_alone`); contacts per step; the cache's hit rate over the
steps with contacts. ``--kwargs`` (JSON) is passed to ``gymnasium.make`` (another physics,
or the mechanics shortcuts of ``envs.grasp_mechanics.MechanicsShortcuts``):

    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --phases --episodes 10 \
        --kwargs '{"timestep": 0.004, "frame_skip": 10}'

``--warm`` times ``env.step`` with ``mj_step`` stubbed out after 12 steps of tendon command
0.2 (hold ids: a held grasp; lift ids: the wrist still, so the hand is still away from the
object), with the mechanics cached or recomputed, after 0/1/8/20 MuJoCo steps of another
MjData (how much of our part's in-place cost is the caches a real step leaves behind).

Physics runs one MuJoCo step at a time here (``mj_step(nstep=1)`` x frame_skip, bitwise
the same as ``nstep=frame_skip``; ``tests/test_bench_physics_choice.py`` checks the profiled
episodes equal unprofiled ones) to read the contacts and solver iterations of every
substep; MuJoCo's own timers are unaffected by that.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym

import grasp_env  # noqa: F401
from agents.scripted import ConstantTensionAgent
from agents.scripted_lift import FrozenWristAgent
from benchmarks.bench_setup import (
    add_physics_option,
    episode_limit,
    is_lift,
    make_env,
    registered_env_ids,
    scripted_agent,
)
from grasp_env.envs import engine, features
from grasp_env.mechanics import ferrari_canny, min_grip_forces
from grasp_env.mechanics.assess import MIN_CONTACTS_FOR_CLOSURE

ENV_IDS = registered_env_ids()
POLICIES = ("random", "scripted", "max_squeeze")
#: part -> what it wraps: (owner, attribute) pairs; an owner string names an attribute path
#: of the env ("scene" = env.scene), a module object is patched as it is.
PARTS: dict[str, tuple[tuple[Any, str], ...]] = {
    "act": (("task", "tensions"),),
    "cmd": (("scene", "command"), ("task", "before_physics")),
    "phys": ((mujoco, "mj_step"),),
    "unst": ((features, "warning_counts"), (features, "sim_is_unstable")),
    "cont": ((features, "hand_object_contacts"),),
    "summ": ((engine, "contact_summary"),),
    "mech": (("mechanics", "evaluate"),),
    "appl": (("mechanics", "applied"),),
    "outc": ((features, "object_com"), ("task", "outcome"), ("task", "crushed")),
    "rew": (("task", "reward_terms"), (engine, "scale_terms")),
    "table": ((features, "geom_object_contacts"),),
    "info": (("", "_step_info"), ("task", "add_step_info")),
    "obs": (("", "_observation"),),
}
COLUMNS = (*PARTS, "glue")
_T = mujoco.mjtTimer
TIMERS = {"step": _T.mjTIMER_STEP, "pos": _T.mjTIMER_POSITION, "broad": _T.mjTIMER_COL_BROAD,
          "narrow": _T.mjTIMER_COL_NARROW, "make": _T.mjTIMER_POS_MAKE,
          "vel": _T.mjTIMER_VELOCITY, "act": _T.mjTIMER_ACTUATION,
          "solve": _T.mjTIMER_CONSTRAINT, "adv": _T.mjTIMER_ADVANCE}
SEED_BASE = 20_000
_UNSET = object()


class StepProfile:
    """Per-step part times (us) and contact / solver counts, filled by :func:`timed_parts`."""

    def __init__(self) -> None:
        self.parts: dict[str, list[float]] = {k: [] for k in COLUMNS}
        self.total: list[float] = []
        self.ncon: list[int] = []
        self.niter: list[int] = []
        self.hand: list[int] = []
        self.recomp: list[float] = []
        self._now: dict[str, float] = {}
        self._stack: list[str] = []

    def begin(self) -> None:
        self._now = dict.fromkeys(PARTS, 0.0)

    def end(self, total_us: float) -> None:
        inside = sum(self._now.values())
        for k, v in self._now.items():
            self.parts[k].append(v)
        self.parts["glue"].append(total_us - inside)
        self.total.append(total_us)

    def wrap(self, part: str, fn):
        def timed(*args, **kwargs):
            self._stack.append(part)
            t0 = time.perf_counter_ns()
            try:
                return fn(*args, **kwargs)
            finally:
                us = (time.perf_counter_ns() - t0) * 1e-3
                self._stack.pop()
                self._now[part] += us
                if self._stack:  # nested in another part: billed here, not to the outer one
                    self._now[self._stack[-1]] -= us
        return timed


def _owner(env, owner):
    if not isinstance(owner, str):
        return owner
    obj = env
    for name in filter(None, owner.split(".")):
        obj = getattr(obj, name)
    return obj


def _substeps(prof: StepProfile, real_step):
    """``mj_step`` one MuJoCo step at a time, recording contacts and solver iterations."""
    def step(m, d, nstep=1):
        for _ in range(nstep):
            real_step(m, d)
            prof.ncon.append(d.ncon)
            prof.niter.append(int(d.solver_niter[0]))
    return step


@contextmanager
def timed_parts(env, prof: StepProfile) -> Iterator[None]:
    """While inside: every function of :data:`PARTS` reached from ``env`` (unwrapped) is
    timed into ``prof``; everything is restored on exit."""
    saved = []
    try:
        for part, targets in PARTS.items():
            for owner, name in targets:
                obj = _owner(env, owner)
                if not hasattr(obj, name):
                    continue  # e.g. the hold env has no lift-only function
                is_instance = not isinstance(obj, type(sys)) and name not in vars(obj)
                saved.append((obj, name, _UNSET if is_instance else getattr(obj, name)))
                fn = getattr(obj, name)
                if obj is mujoco:
                    fn = _substeps(prof, fn)
                setattr(obj, name, prof.wrap(part, fn))
        yield
    finally:
        for obj, name, old in reversed(saved):
            if old is _UNSET:
                delattr(obj, name)  # the instance attribute hid the class's method
            else:
                setattr(obj, name, old)


def profiled_step(env, action, prof: StepProfile):
    """One ``env.step`` of ``env`` (unwrapped) with its parts timed into ``prof``."""
    mech = env.mechanics
    before = mech.metrics
    with timed_parts(env, prof):
        prof.begin()
        t0 = time.perf_counter_ns()
        out = env.step(action)
        prof.end((time.perf_counter_ns() - t0) * 1e-3)
    prof.hand.append(int(out[4]["contact_count"]))
    prof.recomp.append(float(mech.metrics is not before))
    return out


def _policy(name: str, env):
    if name == "scripted":
        return scripted_agent(env)
    if name == "max_squeeze":  # lift ids: the wrist still, every tendon at T_max
        return (FrozenWristAgent(env, tendon=1.0) if is_lift(env)
                else ConstantTensionAgent(env, fraction=1.0))
    return None


def profile(env_id: str, policy: str, episodes: int, physics: str = "v0") -> dict[str, float]:
    """Means per env step over ``episodes`` seeded episodes (see the module docstring)."""
    env = make_env(env_id, physics)
    prof = StepProfile()
    timers = {k: 0.0 for k in TIMERS}
    steps = 0
    for ep in range(episodes):
        seed = SEED_BASE + ep
        obs, info = env.reset(seed=seed)
        agent = _policy(policy, env)
        if hasattr(agent, "reset"):
            agent.reset(obs, info)
        rng = np.random.default_rng(seed)
        # timers accumulate per MjData (reset() clears them): read differences
        start = {k: env.data.timer[int(v)].duration for k, v in TIMERS.items()}
        for _ in range(episode_limit(env_id)):
            a = (rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
                 if agent is None else agent.predict(obs))
            obs, _, term, trunc, _ = profiled_step(env, a, prof)
            steps += 1
            if term or trunc:
                break
        for k, v in TIMERS.items():
            timers[k] += env.data.timer[int(v)].duration - start[k]
    out = {k: 1e6 * v / steps for k, v in timers.items()}
    for k in COLUMNS:
        out["part_" + k] = float(np.mean(prof.parts[k]))
    out["ncon"] = float(np.mean(prof.ncon))
    out["hand"] = float(np.mean(prof.hand))
    out["iter"] = float(np.mean(prof.niter))
    out["iter_max"] = float(np.max(prof.niter))
    out["recomp"] = float(np.mean(prof.recomp))
    out["over"] = float(np.mean(prof.total)) / out["part_phys"]
    out["steps"] = steps
    return out


#: Phases of a scripted lift, told from each step's ``info`` (:func:`lift_phase`).
PHASES = ("reach", "grasp on table", "lifting", "held at height")
#: Columns of the ``--phases`` table: parts of :data:`PARTS` and the step's rest.
PHASE_COLUMNS = ("phys", "cont", "summ", "mech", "obs", "rest", "step")
#: Timed alone on the same contacts on every recomputed step that can be force closure.
ALONE = ("epsilon", "grip LP", "statics")
#: MuJoCo's stage timers per env step in the ``--phases`` table (of ``phys``: collision and
#: constraint assembly, the constraint solver), then solver iterations per MuJoCo step.
PHASE_TIMERS = ("pos", "solve")


def lift_phase(info: dict[str, Any], lift_height: float) -> str:
    """The :data:`PHASES` entry of a lift step: reach (no hand-object contact, not lifted),
    grasp on table (contact, not lifted off), lifting (lifted off, below ``lift_height``),
    held at height."""
    if not info["lifted"]:
        return PHASES[0] if info["contact_count"] == 0 else PHASES[1]
    return PHASES[3] if info["object_rise"] >= lift_height else PHASES[2]


def mechanics_alone(env, contacts: features.ContactSet) -> dict[str, float]:
    """CPU time (us) of epsilon (``mechanics.ferrari_canny``), the grip LP
    (``mechanics.min_grip_forces``) and the tendon statics (``TendonStatics.tensions``), each
    alone, compiled, on ``contacts`` with the env's cone edges and the object's weight: how
    the mechanics' one compiled pass divides."""
    mech = env.mechanics
    com = features.object_com(env.data, env.ids)
    grasp = contacts.as_grasp(com, env.obj.shape.half_extent)
    load = np.zeros(6)
    load[:3] = env.obj.mass * env.model.opt.gravity
    bodies = env.model.geom_bodyid.astype(np.int64)[contacts.hand_geoms]
    clock = [time.thread_time_ns()]
    ferrari_canny(grasp, num_edges=mech.num_edges)
    clock.append(time.thread_time_ns())
    grip = min_grip_forces(grasp, load, num_edges=mech.num_edges, backend="compiled")
    clock.append(time.thread_time_ns())
    forces = grip.forces if grip.feasible else np.zeros((contacts.count, 3))
    mech.statics.tensions(env.data, bodies, grasp.positions, forces)
    clock.append(time.thread_time_ns())
    return {name: (b - a) * 1e-3 for name, a, b in zip(ALONE, clock[:-1], clock[1:], strict=True)}


def make_profiled_env(env_id: str, physics: str, kwargs: dict[str, Any]):
    """The unwrapped env of ``env_id``: ``make_env`` with ``physics``, or with ``kwargs``
    given to ``gymnasium.make`` (then ``physics`` must be v0: the kwargs name the physics)."""
    if not kwargs:
        return make_env(env_id, physics)
    if physics != "v0":
        raise ValueError("give --physics or physics in --kwargs, not both")
    return gym.make(env_id, **kwargs).unwrapped


def profile_phases(env_id: str, episodes: int, kwargs: dict[str, Any] | None = None
                   ) -> dict[str, dict[str, list[float]]]:
    """Per phase (:data:`PHASES`) of ``episodes`` scripted lifts (seeds ``SEED_BASE`` + i):
    each step's :data:`PHASE_COLUMNS` (us, wall clock), ``contacts`` (hand-object),
    ``hit`` (1: the mechanics cache answered a step with contacts, 0: it recomputed), and
    :data:`ALONE` on the recomputed steps that can be force closure."""
    env = make_profiled_env(env_id, "v0", kwargs or {})
    lift_height = env.config.lift_height
    found = {ph: {k: [] for k in (*PHASE_COLUMNS, *PHASE_TIMERS, "iter", *ALONE, "contacts",
                                  "hit")} for ph in PHASES}
    for ep in range(episodes):
        obs, info = env.reset(seed=SEED_BASE + ep)
        agent = scripted_agent(env)
        agent.reset(obs, info)
        for _ in range(episode_limit(env_id)):
            prof = StepProfile()
            before = {k: env.data.timer[int(TIMERS[k])].duration for k in PHASE_TIMERS}
            obs, _, term, trunc, info = profiled_step(env, agent.predict(obs), prof)
            row = found[lift_phase(info, lift_height)]
            for k in PHASE_TIMERS:
                row[k].append(1e6 * (env.data.timer[int(TIMERS[k])].duration - before[k]))
            row["iter"].append(float(np.mean(prof.niter)))
            parts = {k: v[0] for k, v in prof.parts.items()}
            named = sum(parts[k] for k in PHASE_COLUMNS[:5])
            for k in PHASE_COLUMNS[:5]:
                row[k].append(parts[k])
            row["rest"].append(prof.total[0] - named)
            row["step"].append(prof.total[0])
            count = int(info["contact_count"])
            row["contacts"].append(count)
            if count:
                row["hit"].append(1.0 - prof.recomp[0])
                contacts = features.hand_object_contacts(env.model, env.data,
                                                         env.ids.object_geom_mask,
                                                         env.ids.geom_finger)
                if prof.recomp[0] and count >= MIN_CONTACTS_FOR_CLOSURE[
                        contacts.contact_model]:
                    for k, v in mechanics_alone(env, contacts).items():
                        row[k].append(v)
            if term or trunc:
                break
    env.close()
    return found


def phases_report(env_id: str, found: dict[str, dict[str, list[float]]]) -> str:
    """The ``--phases`` table of one env: median / p90 (us) per column and phase."""
    def cell(values: list[float]) -> str:
        if not values:
            return "-"
        return f"{np.median(values):.0f} / {np.percentile(values, 90):.0f}"
    lines = [f"{env_id}: us per env step, median / p90 (wall clock; epsilon, grip LP and "
             "statics: CPU time alone on the recomputed steps)",
             "| phase | steps | " + " | ".join(PHASE_COLUMNS) + " | "
             + " | ".join("mj " + k for k in PHASE_TIMERS) + " | solver iter | "
             + " | ".join(ALONE) + " | contacts (median/max) | cache hits |",
             "|---" * (3 + len(PHASE_COLUMNS) + len(PHASE_TIMERS) + len(ALONE) + 2) + "|"]
    for ph in PHASES:
        row = found[ph]
        n = len(row["step"])
        if not n:
            continue
        contacts = row["contacts"]
        hits = row["hit"]
        lines.append(f"| {ph} | {n} | "
                     + " | ".join(cell(row[k]) for k in (*PHASE_COLUMNS, *PHASE_TIMERS))
                     + f" | {np.median(row['iter']):.1f} / {np.percentile(row['iter'], 90):.1f}"
                     + " | " + " | ".join(cell(row[k]) + f" (n={len(row[k])})" for k in ALONE)
                     + f" | {np.median(contacts):g}/{max(contacts)} | "
                     + (f"{np.mean(hits) * 100:.0f} % of {len(hits)}" if hits else "-") + " |")
    return "\n".join(lines)


def warm_overhead(env_id: str, pollute: int, recompute: bool, physics: str = "v0",
                  n: int = 300) -> float:
    """Median wall time (us) of ``env.step`` with MuJoCo's step stubbed out: our part alone,
    after 12 steps at tendon command 0.2 (seed 1; the lift's wrist commands 0). ``pollute``:
    MuJoCo steps of a second MjData before each timed step (what a real step leaves in the
    caches; 0: warm caches); ``recompute``: the mechanics cache is cleared first (the
    random-action case)."""
    env = make_env(env_id, physics)
    env.reset(seed=1)
    if is_lift(env):
        action = FrozenWristAgent(env, tendon=0.2).predict(None)
    else:
        action = np.full(env.action_space.shape, 0.2, np.float32)
    for _ in range(12):
        env.step(action)
    env.set_time_horizon(10**9)  # the stubbed steps never end the episode
    other = mujoco.MjData(env.model)
    mujoco.mj_forward(env.model, other)
    real = mujoco.mj_step
    times = []
    try:
        for _ in range(n):
            if pollute:
                real(env.model, other, nstep=pollute)
            if recompute:
                env.mechanics.reset()
            mujoco.mj_step = lambda m, d, nstep=1: None
            t0 = time.perf_counter_ns()
            env.step(action)
            times.append(time.perf_counter_ns() - t0)
            mujoco.mj_step = real
    finally:
        mujoco.mj_step = real
    return float(np.median(times)) * 1e-3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5, help="per env and policy")
    parser.add_argument("--envs", nargs="+", default=None,
                        help="env ids (default: every registered grasp_env/ id)")
    parser.add_argument("--policies", nargs="+", choices=POLICIES, default=list(POLICIES))
    parser.add_argument("--warm", action="store_true",
                        help="only env.step with mj_step stubbed (see warm_overhead)")
    parser.add_argument("--phases", action="store_true",
                        help="lift ids only, scripted lift: per-phase median / p90 of the "
                        "step's parts (see profile_phases)")
    parser.add_argument("--kwargs", type=json.loads, default={},
                        help="JSON object of gymnasium.make kwargs (--phases)")
    add_physics_option(parser)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    env_ids = ENV_IDS if args.envs is None else tuple(args.envs)
    unknown = [e for e in env_ids if e not in ENV_IDS]
    if unknown:
        parser.error(f"--envs: not registered grasp_env ids: {unknown}")
    if args.phases:
        lift_ids = [e for e in env_ids if "Lift" in e] if args.envs is None else env_ids
        print(f"scripted lift per phase, {args.episodes} episodes per env (seeds "
              f"{SEED_BASE}...), gymnasium.make kwargs {args.kwargs}")
        for env_id in lift_ids:
            profile_phases(env_id, 1, args.kwargs)  # warm-up: numba kernels, not timed
            print()
            print(phases_report(env_id, profile_phases(env_id, args.episodes, args.kwargs)))
        return 0
    if args.warm:
        print("env.step with mj_step stubbed, median us (hold ids: a held grasp; lift ids: "
              "the hand away from the object); pollute = MuJoCo steps of another MjData "
              "before each step")
        print("| env | mechanics | pollute 0 | 1 | 8 | 20 |")
        print("|---|---|---|---|---|---|")
        for env_id in env_ids:
            for recompute in (False, True):
                cells = [warm_overhead(env_id, p, recompute, args.physics)
                         for p in (0, 1, 8, 20)]
                print(f"| {env_id.split('/')[-1]} | {'recomputed' if recompute else 'cached'} | "
                      + " | ".join(f"{c:.0f}" for c in cells) + " |")
        return 0
    for env_id in env_ids:  # warm-up: numba kernels and caches, not timed
        profile(env_id, "scripted", 1, args.physics)
    rows = [(e, p, profile(e, p, args.episodes, args.physics))
            for e in env_ids for p in args.policies]
    mj_cols = list(TIMERS)
    print("MuJoCo timers, us per env step (frame_skip MuJoCo steps); contacts and solver "
          "iterations per MuJoCo step")
    print("| env | policy | steps | " + " | ".join(mj_cols)
          + " | ncon | hand | iter (mean/max) |")
    print("|---" * (3 + len(mj_cols) + 3) + "|")
    for e, p, r in rows:
        print(f"| {e.split('/')[-1]} | {p} | {r['steps']} | "
              + " | ".join(f"{r[c]:.0f}" for c in mj_cols)
              + f" | {r['ncon']:.1f} | {r['hand']:.1f} | {r['iter']:.2f}/{r['iter_max']:.0f} |")
    print()
    print("env.step by part, us per env step (wall clock); over = env.step / phys")
    print("| env | policy | " + " | ".join(COLUMNS) + " | over | recomp |")
    print("|---" * (2 + len(COLUMNS) + 2) + "|")
    for e, p, r in rows:
        print(f"| {e.split('/')[-1]} | {p} | "
              + " | ".join(f"{r['part_' + c]:.0f}" for c in COLUMNS)
              + f" | {r['over']:.3f} | {r['recomp']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
