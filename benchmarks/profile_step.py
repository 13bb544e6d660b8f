"""Where one env step's time goes: MuJoCo's stage timers and our overhead by part.

For every registered env id and three policies (uniform random actions, the scripted
``agents.scripted.MechanicsGripAgent``, max squeeze = every tendon at T_max) this runs seeded
episodes through :func:`profiled_step`, a copy of ``GraspEnv.step`` with a
``time.perf_counter_ns`` stamp between its parts. It calls the same functions in the same
order, and every step's observation, reward, flags and info are checked bitwise (``==``)
against a second env stepped with the real ``env.step`` on the same actions, so the profile
cannot drift from the step it describes (a mismatch raises).

Columns, per env step (frame_skip MuJoCo steps), means over all steps:

* MuJoCo's ``mjData.timer`` (us per env step): ``step`` (all of ``mj_step``), ``pos``
  (kinematics, inertia, collision, constraint assembly), of which ``broad``/``narrow``
  collision phases and ``make`` (constraint rows); ``vel``; ``act``; ``solve`` (constraint
  solver); ``adv`` (integrator);
* ``ncon`` (all contacts) and ``hand`` (hand-object contacts with constraint rows) per
  MuJoCo step, ``iter``: ``data.solver_niter[0]`` per MuJoCo step (mean and max);
* our parts (us per env step, wall clock): ``tens`` (action -> tensions -> ctrl),
  ``phys`` (``mj_step`` wall time, the part MuJoCo's ``step`` timer covers),
  ``unst`` (instability check), ``cont`` (contact extraction), ``summ`` (contact metrics),
  ``mech`` (mechanics: epsilon, LP, statics, with the cache), ``appl`` (applied-force
  margins), ``rew`` (outcome, crush + reward
  terms), ``info``, ``obs``; ``over`` = (sum of our parts + phys) / phys; ``recomp`` = the
  fraction of steps on which the mechanics cache missed.

    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --episodes 5
    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --episodes 5 --physics v1
    MUJOCO_GL=egl .venv/bin/python benchmarks/profile_step.py --warm   # our part alone

``--warm`` times ``env.step`` with ``mj_step`` stubbed out on a held grasp, with the mechanics
cached or recomputed, after 0/1/8/20 MuJoCo steps of another MjData (how much of our part's
in-place cost is the caches a real step leaves behind).

Physics runs one MuJoCo step at a time here (``mj_step(nstep=1)`` x frame_skip, bitwise
the same as ``nstep=frame_skip``) to read the contacts and solver iterations of every
substep; MuJoCo's own timers are unaffected by that.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")

import grasp_env  # noqa: E402
from agents.scripted import ConstantTensionAgent, MechanicsGripAgent  # noqa: E402
from benchmarks.physics_choice import add_physics_option, make_env, registered_env_ids  # noqa: E402
from grasp_env.envs import features as F  # noqa: E402
from grasp_env.envs import rewards as R  # noqa: E402
from grasp_env.envs.disturbance import NO_PULSES  # noqa: E402
from grasp_env.envs.grasp import _NO_PUSH  # noqa: E402
from grasp_env.envs.success import Outcome  # noqa: E402

ENV_IDS = registered_env_ids()
POLICIES = ("random", "scripted", "max_squeeze")
PARTS = ("tens", "phys", "unst", "cont", "summ", "mech", "appl", "rew", "info", "obs")
_T = mujoco.mjtTimer
TIMERS = {"step": _T.mjTIMER_STEP, "pos": _T.mjTIMER_POSITION, "broad": _T.mjTIMER_COL_BROAD,
          "narrow": _T.mjTIMER_COL_NARROW, "make": _T.mjTIMER_POS_MAKE,
          "vel": _T.mjTIMER_VELOCITY, "act": _T.mjTIMER_ACTUATION,
          "solve": _T.mjTIMER_CONSTRAINT, "adv": _T.mjTIMER_ADVANCE}
SEED_BASE = 20_000


def profiled_step(env, action, stats: dict[str, list]):
    """``GraspEnv.step`` of ``env`` (unwrapped) part by part, each part timed into ``stats``.

    Mirrors ``grasp_env.envs.grasp.GraspEnv.step``; equality with it is checked by the caller.
    """
    ns = time.perf_counter_ns
    t0 = ns()
    tension = env._tensions(action)
    m, d, ids, obj = env.model, env.data, env.ids, env.obj
    if not env._released and env._step >= env._settle_steps:
        env._release()
    env.scene.command(tension)
    env._tension = tension
    push = _NO_PUSH
    if env._pulses is not NO_PULSES:
        push = env._pulses.at(env._step + 1)
        env.scene.push_object(push)
    before = F.warning_counts(d)
    t1 = ns()
    ncon, niter = [], []
    for _ in range(env.frame_skip):
        mujoco.mj_step(m, d)
        ncon.append(d.ncon)
        niter.append(int(d.solver_niter[0]))
    t2 = ns()
    env._step += 1
    if F.sim_is_unstable(d, before):
        return env._unstable_step()
    t3 = ns()
    contacts = F.hand_object_contacts(m, d, ids.object_geom_mask, ids.geom_finger)
    t4 = ns()
    summary = F.contact_summary(d, ids, contacts, obj.mass, env._gravity, env._length,
                                env._half_width, 0.5 * obj.shape.height)
    t5 = ns()
    key_before = env._mechanics.metrics
    com = F.object_com(d, ids)
    grasp = env._mechanics.evaluate(d, contacts, com, summary.p_local, summary.n_local,
                                    env._weight_force, env._length)
    t6 = ns()
    forces = env._mechanics.applied(contacts, com, env._weight_force)
    t7 = ns()
    pos, quat = F.object_pose(d, ids)
    outcome = env._tracker.update(env._step, env._released, pos, quat)
    grip_force, crushed = env._crush.update(float(contacts.normal_forces.sum()))
    if crushed:
        env._tracker.fail()
        outcome = Outcome(held_now=False, dropped=outcome.dropped, success=False)
    failed = outcome.dropped or crushed
    applied = float(tension.sum())
    terms = R.reward_terms(
        tip_gaps=summary.tip_gaps, fingers_in_contact=summary.fingers_in_contact,
        n_fingers=ids.n_fingers, epsilon=grasp.epsilon, force_closure=grasp.force_closure,
        residual=summary.residual, released=env._released, held_now=outcome.held_now,
        dropped=failed, applied_tension=applied,
        tension_needed=grasp.tension_needed, max_tension=env._t_max_sum,
        load_margin=forces.load_margin,
        succeeded_at_end=outcome.success and env._step >= env._horizon)
    scaled = R.scale_terms(terms, env.weights)
    reward = float(sum(scaled.values()))
    t8 = ns()
    info = env._step_info(contacts.count, summary.residual, summary.fingers_in_contact,
                          grasp, forces, outcome, applied, scaled, push, grip_force, crushed)
    t9 = ns()
    obs = env._observation()
    t10 = ns()
    stamps = (t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10)
    for name, a, b in zip(PARTS, stamps[:-1], stamps[1:], strict=True):
        stats[name].append((b - a) * 1e-3)
    stats["ncon"].extend(ncon)
    stats["iter"].extend(niter)
    stats["hand"].append(contacts.count)
    stats["recomp"].append(float(env._mechanics.metrics is not key_before))
    return obs, reward, failed, False, info


def _policy(name: str, env):
    if name == "scripted":
        return MechanicsGripAgent(env)
    if name == "max_squeeze":
        return ConstantTensionAgent(env, fraction=1.0)
    return None


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.array_equal(np.asarray(a), np.asarray(b))


def profile(env_id: str, policy: str, episodes: int, physics: str = "v0") -> dict[str, float]:
    """Means per env step over ``episodes`` seeded episodes (see the module docstring)."""
    env = make_env(env_id, physics)
    ref = make_env(env_id, physics)  # stepped with the real env.step: the equality check
    stats: dict[str, list] = {k: [] for k in (*PARTS, "ncon", "iter", "hand", "recomp")}
    timers = {k: 0.0 for k in TIMERS}
    steps = 0
    for ep in range(episodes):
        seed = SEED_BASE + ep
        obs, info = env.reset(seed=seed)
        ref.reset(seed=seed)
        agent = _policy(policy, env)
        if hasattr(agent, "reset"):
            agent.reset(obs, info)
        rng = np.random.default_rng(seed)
        # timers accumulate per MjData (reset() clears them): read differences
        start = {k: env.data.timer[int(v)].duration for k, v in TIMERS.items()}
        for _ in range(grasp_env.MAX_EPISODE_STEPS):
            a = (rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
                 if agent is None else agent.predict(obs))
            got = profiled_step(env, a, stats)
            want = ref.step(a)
            if not all(_same(g, w) for g, w in zip(got, want, strict=True)):
                raise AssertionError(f"{env_id} {policy} seed {seed}: profiled_step differs "
                                     "from env.step (update it to mirror GraspEnv.step)")
            obs = got[0]
            steps += 1
            if got[2] or got[3]:
                break
        for k, v in TIMERS.items():
            timers[k] += env.data.timer[int(v)].duration - start[k]
    out = {k: 1e6 * v / steps for k, v in timers.items()}
    for k in PARTS:
        out[k] = float(np.mean(stats[k]))
    out["ncon"] = float(np.mean(stats["ncon"]))
    out["hand"] = float(np.mean(stats["hand"]))
    out["iter"] = float(np.mean(stats["iter"]))
    out["iter_max"] = float(np.max(stats["iter"]))
    out["recomp"] = float(np.mean(stats["recomp"]))
    ours = sum(out[k] for k in PARTS if k != "phys")
    out["over"] = (ours + out["phys"]) / out["phys"]
    out["steps"] = steps
    return out


def warm_overhead(env_id: str, pollute: int, recompute: bool, physics: str = "v0",
                  n: int = 300) -> float:
    """Median wall time (us) of ``env.step`` with MuJoCo's step stubbed out: our part alone,
    on a held grasp (12 steps at action 0.2, seed 1). ``pollute``: MuJoCo steps of a second
    MjData before each timed step (what a real step leaves in the caches; 0: warm caches);
    ``recompute``: the mechanics cache is cleared first (the random-action case)."""
    env = make_env(env_id, physics)
    env.reset(seed=1)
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
                env._mechanics.reset()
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
    parser.add_argument("--warm", action="store_true",
                        help="only env.step with mj_step stubbed (see warm_overhead)")
    add_physics_option(parser)
    args = parser.parse_args(argv)
    if args.warm:
        print("env.step with mj_step stubbed, median us (held grasp); pollute = MuJoCo steps "
              "of another MjData before each step")
        print("| env | mechanics | pollute 0 | 1 | 8 | 20 |")
        print("|---|---|---|---|---|---|")
        for env_id in ENV_IDS:
            for recompute in (False, True):
                cells = [warm_overhead(env_id, p, recompute, args.physics)
                         for p in (0, 1, 8, 20)]
                print(f"| {env_id.split('/')[-1]} | {'recomputed' if recompute else 'cached'} | "
                      + " | ".join(f"{c:.0f}" for c in cells) + " |")
        return 0
    for env_id in ENV_IDS:  # warm-up: numba kernels and caches, not timed
        profile(env_id, "scripted", 1, args.physics)
    rows = [(e, p, profile(e, p, args.episodes, args.physics))
            for e in ENV_IDS for p in POLICIES]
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
    print("env.step by part, us per env step (wall clock); over = (ours + phys) / phys")
    print("| env | policy | " + " | ".join(PARTS) + " | over | recomp |")
    print("|---" * (2 + len(PARTS) + 2) + "|")
    for e, p, r in rows:
        print(f"| {e.split('/')[-1]} | {p} | " + " | ".join(f"{r[c]:.0f}" for c in PARTS)
              + f" | {r['over']:.3f} | {r['recomp']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
