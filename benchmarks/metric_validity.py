"""Do the analytic metrics in ``info`` predict success? ROC AUC with bootstrap intervals.

For each hold env id (the lift ids: below), ``--episodes`` seeded episodes from a fixed mix
of policies that spans good and bad grasps (episode i, seed ``--seed * 10**6 + i``, policy by
``i % 10``):

* 0-3 ``constant``: every tendon at one level a ~ U(-1, 1) plus per-tendon noise N(0, 0.3),
  clipped, the same every step (a = -1 relaxed, +1 full tension);
* 4-6 ``scripted``: the privileged mechanics agent with perturbed parameters, safety
  U(1, 3), closing_scale U(0, 1.5), cocontraction U(0, 0.5);
* 7 ``random``: uniform actions;  8 ``max_squeeze``: every tendon at T_max;
* 9 ``constant_jitter``: a constant as above plus fresh N(0, 0.3) noise every step.

Each analytic quantity is read from ``info`` at two moments: **pre-release** (the last step
before the support goes, step ``settle_time / dt``; every episode) and **hold start** (the
step whose pose becomes the hold pose, the end of the load-transfer window; only episodes not
dropped by then, for which the outcome is still open). The label is the episode's final
``is_success``. AUC = P(metric of a success > metric of a failure), ties counted half
(Mann-Whitney with average ranks), each metric oriented *a priori* (lower is better for
``min_grip_force``, ``wrench_residual``, ``tension_needed``), so AUC < 0.5 means it ranks the
wrong way. 95 % intervals: percentile bootstrap over episodes (``--boot`` resamples).
Calibration: success rate per decile of each metric (equal-count groups), one PNG per env.

**Per step** (hold envs): every info metric is also recorded on every step from the first to
the hold start, and the report gives its AUC per step over the episodes not dropped by then
(which moment, if any, a reading separates the outcomes from). Plus one benchmark-only
diagnostic that is not an info key, ``lp_utilisation`` (at the two moments): the least
friction utilisation s with which friction, the applied normal forces held fixed, balances the
weight *and its moment* (an LP, scipy HiGHS, ~1-2 ms: |t_i| <= s mu_i f_n,i on an inscribed
8-gon; inf when no friction balances it); lower is better.

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity --episodes 320
    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity --episodes 320 --version v1 \
        --out outputs/metric_validity_v1 --img outputs/metric_validity_v1   # the -v1 ids

**Lift ids** (``LiftCylinder`` / ``LiftPyramid``, any version): the mix cycles through
``lift_policy_mix`` (slot ``i % len(mix)``): 10 slots of the scripted reach-close-lift with
its grip varied (``LIFT_POLICY_BY_SLOT``), then 10 of the shipped learned lift policy
(``LIFT_BASELINES``, BC + DAgger + PPO, loaded by eval's loader): 4 deterministic and 2 each
with fresh N(0, s) noise on its tendon commands, s in ``LEARNED_NOISE``; each
``--policy-run PATH`` (an SB3 run folder or zip) adds 10 more slots the same way. The
metrics are read at **lift_start**, the step before the wrist starts to lift, defined for
every policy from the wrist's height (``lift_start_step``: the first step 5 mm above its
lowest point so far, traced back over the climb to the last step it rose slower than
1 cm/s), at ``wrist_up`` (the last step before that 5 mm mark), at ``lift_off`` (the first
step with ``info["lifted"]``) and, for the scripted slots only, at ``grasped`` (the last
step of the scripted agent's close phase, the moment used before, kept to compare). The
lift report adds per-slot AUCs and which slots ``load_margin`` misorders.

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity \
        --envs grasp_env/LiftCylinder-v1 grasp_env/LiftPyramid-v1 --episodes 400 \
        --out outputs/metric_validity_lift_v1

``--appended-run PATH`` (repeatable) adds a learned policy without touching the mix's own
episodes: its 10 slots (as the baseline's) play in episodes appended after ``--episodes``,
as many per slot as a mix slot gets (400 episodes of the 20-slot mix: 200 per run), cached
apart and keyed by the model's SHA-256; the report then adds AUC intervals per slot family
(scripted, each learned policy, the runs together) at lift_start and wrist_up, with one
exploratory combined quality (``COMBINED``), and what the hand does at its lift start per
family (``lift_start_table``: squeeze, fingers on the object, rise). Its calibration plot is
``metric_validity_<id>_appended.png``:

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity \
        --envs grasp_env/LiftCylinder-v1 --episodes 400 --out outputs/metric_validity_lift_v1 \
        --appended-run runs/lift_scratch/curriculum_s0/best_model.zip

``--kwargs`` passes ``gym.make`` keyword arguments to every id (another physics on the same
task: ``--kwargs '{"timestep": 0.004, "frame_skip": 10}'``; use another ``--out``), and
``--baseline`` compares every AUC with another run's cached records, paired by episode:

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity --envs grasp_env/LiftCylinder-v0 \
        --episodes 200 --out outputs/mv_v0                                 # then
    MUJOCO_GL=egl .venv/bin/python -m benchmarks.metric_validity --envs grasp_env/LiftCylinder-v0 \
        --episodes 200 --out outputs/mv_4ms --kwargs '{"timestep": 0.004, "frame_skip": 10}' \
        --baseline outputs/mv_v0

Episode records are cached as JSON under ``--out`` per env (reused when the configuration
matches, the lift mix and ``--policy-run`` paths included; ``--fresh`` reruns). Runtime: ~1-2
min per hold env, ~1 s per lift episode on one free core (4 ms x 10; v0 about twice that).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import time
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from scipy.optimize import linprog
from scipy.stats import rankdata

import grasp_env  # noqa: F401  (registers the envs)
from agents.scripted import MechanicsGripAgent
from grasp_env.envs import features
from grasp_env.hand.wrist import WRIST_JOINTS
from grasp_env.mechanics import grasp_matrix
from grasp_env.mechanics.contacts import edge_trig
from grasp_env.mechanics.statics import TendonStatics
from grasp_env.tasks.lift import WRIST_COMMANDS

ENV_IDS = ("grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0")
#: metric -> (how it is read from one step's info, +1 higher is better / -1 lower is better)
METRICS: dict[str, int] = {
    "epsilon": +1,
    "force_closure": +1,
    "grip_feasible": +1,
    "min_grip_force": -1,
    "wrench_residual": -1,
    "tension_needed": -1,
    "tension_ratio": +1,  # tendon_tension / tension_needed (the README's "tension/min")
    "load_margin": +1,
    "friction_margin": +1,
    # not analytic qualities, for comparison: how hard it squeezes, how many fingers touch
    "tendon_tension": +1,
    "fingers_in_contact": +1,
    # the benchmark's own LP (not in info; hold envs, the two moments only): lp_utilisation
    "lp_utilisation": -1,
}
#: The analytic grasp metrics among :data:`METRICS` (not the squeeze, the finger count or the
#: benchmark's own LP): the report names the best of them at each moment, the figure a
#: cheaper physics must keep (the ``-v1`` ids: docs/v1_physics.md).
ANALYTIC = ("epsilon", "force_closure", "grip_feasible", "min_grip_force", "wrench_residual",
            "tension_needed", "tension_ratio", "load_margin", "friction_margin")
#: The per-step sweep reads these (info keys, and tension_ratio computed from two of them).
STEP_METRICS = tuple(k for k in METRICS if k != "lp_utilisation")
MOMENTS = ("pre_release", "hold_start")
CALIBRATED = ("epsilon", "min_grip_force", "tension_ratio", "wrench_residual", "load_margin",
              "friction_margin")
POLICY_BY_SLOT = ("constant",) * 4 + ("scripted",) * 3 + ("random", "max_squeeze",
                                                         "constant_jitter")
VERSION = 5  # of the record format, the policy mix and the LP: a change invalidates the cache


# --------------------------------------------------------------------------- episodes
def _read(info: dict, env: gym.Env, statics: TendonStatics) -> dict[str, float]:
    """The metrics of one step's info, plus two diagnostics that are not info keys:

    ``push``: net push of the applied normal forces along gravity, in weights (< 0: they
    push the object up, against gravity - the wedge effect); ``tension_posture``: the tendon
    statics with zero contact forces (the tension the springs alone ask for in this posture,
    what ``tension_needed`` falls back to when the grip is infeasible).
    """
    out = {k: float(info[k]) for k in METRICS if k in info}
    out["tension_ratio"] = _tension_ratio(info)
    v = env.unwrapped.agent_view
    cs = features.hand_object_contacts(v.model, v.data, v.object_geom_mask, v.ids.geom_finger)
    g = v.model.opt.gravity
    fn = np.einsum("ij,ij->i", cs.forces, cs.normals)
    out["push"] = float(fn @ (cs.normals @ g)) / (v.object.mass * float(g @ g))
    out["tension_posture"] = float(statics.tensions(
        v.data, v.model.geom_bodyid[cs.hand_geoms], cs.positions, np.zeros((cs.count, 3))).sum())
    out["lp_utilisation"] = lp_utilisation(cs.positions, cs.normals, cs.mu, cs.normal_forces,
                                           features.object_com(v.data, v.ids), v.object.mass * g)
    return out


def _tension_ratio(info: dict) -> float:
    """tendon_tension / tension_needed (the README's "tension/min")."""
    return info["tendon_tension"] / max(info["tension_needed"], 1e-9)


LP_SIDES = 8
"""Sides of the polygon inscribed in each friction circle (``edge_trig``'s edge angles)."""
LP_MOMENT_ARM = 0.05
"""Torque scale of the LP's moment rows (m): moments in N x (5 cm) keep the rows comparable."""


def lp_utilisation(positions: np.ndarray, normals: np.ndarray, mu: np.ndarray,
                   normal_forces: np.ndarray, com: np.ndarray, weight: np.ndarray) -> float:
    """Least s such that friction t_i (tangent plane, inside s x the inscribed
    :data:`LP_SIDES`-gon of contact i's cone at its applied normal force) balances the applied
    normal forces plus the weight, forces and moments about the com; inf when no s does (or no
    contact). The tangent frames and wrench columns are the mechanics package's
    (``grasp_matrix``, point model: per contact the columns n, t1, t2), the polygon's side
    normals its cone-edge angles (``edge_trig``)."""
    k = positions.shape[0]
    if k == 0:
        return math.inf
    fn = np.maximum(normal_forces, 0.0)
    columns = grasp_matrix(positions, normals, center=com,
                           torque_scale=LP_MOMENT_ARM).reshape(6, k, 3)
    a_eq = np.zeros((6, 2 * k + 1))
    a_eq[:, :-1] = columns[:, :, 1:].reshape(6, 2 * k)  # the friction components t1, t2
    b_eq = -(columns[:, :, 0] @ fn + np.concatenate([weight, np.zeros(3)]))
    cos_side, sin_side = edge_trig(LP_SIDES)
    a_ub = np.zeros((k * LP_SIDES, 2 * k + 1))
    for i in range(k):
        rows = slice(i * LP_SIDES, (i + 1) * LP_SIDES)
        a_ub[rows, 2 * i] = cos_side
        a_ub[rows, 2 * i + 1] = sin_side
        a_ub[rows, -1] = -mu[i] * fn[i] * np.cos(np.pi / LP_SIDES)
    cost = np.zeros(2 * k + 1)
    cost[-1] = 1.0
    res = linprog(cost, A_ub=a_ub, b_ub=np.zeros(k * LP_SIDES), A_eq=a_eq, b_eq=b_eq,
                  bounds=[(None, None)] * (2 * k) + [(0.0, None)], method="highs")
    return float(res.x[-1]) if res.status == 0 else math.inf


def _policy(env: gym.Env, slot: str, rng: np.random.Generator):
    """(description, action function) of one episode's policy."""
    shape = env.action_space.shape
    if slot in ("constant", "constant_jitter"):
        level = float(rng.uniform(-1.0, 1.0))
        base = np.clip(level + rng.normal(0.0, 0.3, shape), -1.0, 1.0)
        if slot == "constant":
            return {"level": level}, lambda obs: base.astype(np.float32)
        step_rng = np.random.default_rng(rng.integers(2**63))
        return {"level": level}, lambda obs: np.clip(
            base + step_rng.normal(0.0, 0.3, shape), -1.0, 1.0).astype(np.float32)
    if slot == "scripted":
        params = {"safety": float(rng.uniform(1.0, 3.0)),
                  "closing_scale": float(rng.uniform(0.0, 1.5)),
                  "cocontraction": float(rng.uniform(0.0, 0.5))}
        agent = MechanicsGripAgent(env, **params)
        agent.reset()
        return params, agent.predict
    if slot == "random":
        env.action_space.seed(int(rng.integers(2**31)))
        return {}, lambda obs: env.action_space.sample()
    if slot == "max_squeeze":
        return {}, lambda obs: np.ones(shape, dtype=np.float32)
    raise ValueError(f"unknown policy slot {slot!r}")


def run_episodes(env_id: str, episodes: int, seed: int,
                 kwargs: dict | None = None) -> list[dict]:
    """One record per episode: policy, outcome, metrics at both moments (``kwargs``: of
    ``gym.make``)."""
    env = gym.make(env_id, **(kwargs or {}))
    base = env.unwrapped
    settle = int(round(base.config.settle_time / base.dt))
    hold = settle + int(round(base.config.hold_delay / base.dt))  # the hold pose's step
    statics = TendonStatics(base.model, base.ids.tendons, base.ids.hand_dof)
    records = []
    for i in range(episodes):
        rng = np.random.default_rng([seed, i])
        slot = POLICY_BY_SLOT[i % len(POLICY_BY_SLOT)]
        obs, _ = env.reset(seed=seed * 10**6 + i)
        params, act = _policy(env, slot, rng)
        rec: dict = {"episode": i, "policy": slot, "params": params,
                     "mass": float(base.obj.mass), "mu": float(base.obj.mu)}
        step = 0
        while True:
            obs, _, terminated, truncated, info = env.step(act(obs))
            step += 1
            if step <= hold and not terminated:
                row = {k: float(info[k]) for k in STEP_METRICS if k in info}
                row["tension_ratio"] = _tension_ratio(info)
                rec.setdefault("per_step", {})[str(step)] = row
            if step == settle:
                rec["pre_release"] = _read(info, env, statics)
            if step == hold and not terminated:
                rec["hold_start"] = _read(info, env, statics)
            if terminated or truncated:
                break
        rec.update(success=bool(info["is_success"]), steps=step, dropped=bool(terminated))
        records.append(rec)
    env.close()
    return records


# --------------------------------------------------------------------------- lift episodes
#: The lift envs' scripted slots: the scripted reach-close-lift (a trivial reach never grasps,
#: so it would only add failures no metric is needed for), with its grip varied so that both
#: good and bad grasps reach the table and the air (slot ``i % len(mix)`` < 10):
#: 0-5 ``grip_perturbed`` (safety U(1, 3), closing_scale U(0.2, 1.5), cocontraction
#: U(0, 0.4), floor U(0.1, 1)), 6-7 ``grip_jitter`` (the default grip plus fresh N(0, 0.3)
#: tendon noise every step once closing starts), 8 ``grip_weak`` (closing_scale U(0, 0.3),
#: safety U(1, 1.5), floor 0), 9 ``scripted`` (the reference as shipped).
LIFT_ENV_IDS = ("grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0")
LIFT_POLICY_BY_SLOT = ("grip_perturbed",) * 6 + ("grip_jitter",) * 2 + ("grip_weak",
                                                                        "scripted")
#: The shipped learned lift policy of each task (BC + DAgger start, then PPO; trained on the
#: v0 physics, 2 ms x 20), loaded with its VecNormalize statistics by eval's loader.
LIFT_BASELINES = {"LiftCylinder": Path("agents/baselines/LiftCylinder-v0"),
                  "LiftPyramid": Path("agents/baselines/LiftPyramid-v0")}
#: Std of the fresh N(0, s) noise added to a learned policy's *tendon* commands every step
#: (its wrist commands are left alone, so it still reaches and lifts): on the 4 ms x 10
#: physics 0.05 / 0.1 / 0.2 take the shipped baselines from ~60-75 % down to ~0-40 %.
LEARNED_NOISE = (0.05, 0.1, 0.2)
#: ``lift_start``: the info of the step before the wrist starts to lift, for every policy
#: (:func:`lift_start_step`, from the wrist's height; the moment the verdict is read at);
#: ``wrist_up``: the last step before the wrist is :data:`LIFT_START_RISE` above its lowest
#: point (:func:`wrist_rise_step`: a few steps later, where a policy that closes while it
#: rises has its grip); ``lift_off``: the first step with ``info["lifted"]`` (rise >=
#: lift_off_height), only episodes that get there; ``grasped``: the scripted agent's own
#: moment (the last step of its close phase), scripted slots only, kept to compare.
LIFT_MOMENTS = ("lift_start", "wrist_up", "lift_off", "grasped")
#: The wrist has started to lift once it is this far (m) above its lowest height so far ...
LIFT_START_RISE = 0.005
#: ... and the lift started at the last step before that at which it rose slower than this
#: (m/s; the scripted lift rises at 0.08 m/s, its grip holds the wrist within ~0.1 mm/step).
LIFT_START_SPEED = 0.01
#: The wrist joint whose position is its height (``WRIST_JOINTS``: the x, y, z slides first).
WRIST_Z = WRIST_JOINTS.index("wrist_z")


class LearnedSlot(NamedTuple):
    """A learned policy's slot in the lift mix: which policy drives, and the std of the fresh
    N(0, noise) on its tendon commands (0: deterministic). The mix and the records name a
    slot by :attr:`name` (``ppo``, ``run1_noise_0.1``), which :meth:`parse` reads back. A
    NamedTuple, so that it still equals the (policy, noise) pair it was before."""

    policy: str
    noise: float = 0.0

    @property
    def name(self) -> str:
        """The slot's name in the mix and in the records' ``policy``."""
        return self.policy if self.noise == 0 else f"{self.policy}_noise_{self.noise:g}"

    @classmethod
    def parse(cls, slot: str) -> LearnedSlot | None:
        """The learned slot named ``slot``; None for a scripted slot."""
        policy, _, noise = slot.partition("_noise_")
        if policy != "ppo" and not (policy.startswith("run") and policy[3:].isdigit()):
            return None
        return cls(policy, float(noise or 0.0))


def learned_slots(name: str) -> tuple[str, ...]:
    """A learned policy's 10 slots: 4 deterministic, 2 per :data:`LEARNED_NOISE` level."""
    slots = (LearnedSlot(name),) * 4 + tuple(LearnedSlot(name, s) for s in LEARNED_NOISE
                                             for _ in (0, 1))
    return tuple(slot.name for slot in slots)


def lift_policy_mix(policy_runs: int = 0) -> tuple[str, ...]:
    """The lift mix by slot: the 10 scripted slots, the shipped baseline's 10 (``ppo``), then
    10 per ``--policy-run`` (``run0``, ``run1``, ...)."""
    mix = LIFT_POLICY_BY_SLOT + learned_slots("ppo")
    for k in range(policy_runs):
        mix += learned_slots(f"run{k}")
    return mix


def learned_of(slot: str) -> LearnedSlot | None:
    """The learned policy and tendon noise std of a learned slot; None for a scripted slot."""
    return LearnedSlot.parse(slot)


def wrist_rise_step(height: np.ndarray, rise: float = LIFT_START_RISE) -> int | None:
    """Index of the last step before the wrist height ``height[t]`` (m, after step t) is
    ``rise`` above its lowest height so far; None when it never gets that far up (no lift is
    attempted)."""
    height = np.asarray(height, float)
    above = height - np.minimum.accumulate(height) >= rise
    return int(np.argmax(above)) - 1 if above.any() else None


def lift_start_step(height: np.ndarray, dt: float, rise: float = LIFT_START_RISE,
                    speed: float = LIFT_START_SPEED) -> int | None:
    """Index of the step before the wrist starts to lift: from :func:`wrist_rise_step`, traced
    back over the climb (steps rising faster than ``speed`` m/s, ``dt`` s each) to the last
    step before it. None when the wrist never rises ``rise`` above its lowest point."""
    height = np.asarray(height, float)
    s = wrist_rise_step(height, rise)
    if s is None:
        return None
    while s >= 1 and height[s] - height[s - 1] > speed * dt:
        s -= 1
    return s


def _read_lift(info: dict) -> dict[str, float]:
    out = {k: float(info[k]) for k in METRICS if k in info}
    out["tension_ratio"] = _tension_ratio(info)
    out["object_rise"] = float(info["object_rise"])
    return out


def learned_paths(env_id: str, policy_runs: tuple[Path, ...] = ()) -> dict[str, Path]:
    """The learned policies of the mix by name: ``ppo`` the task's :data:`LIFT_BASELINES`,
    ``run<k>`` the k-th ``--policy-run``."""
    task = env_id.split("/")[-1].split("-")[0]
    return {"ppo": LIFT_BASELINES[task]} | {f"run{k}": Path(p) for k, p in enumerate(policy_runs)}


def learned_mismatch(env_id: str, kwargs: dict, path: Path) -> str | None:
    """How the env a learned policy was trained on differs from ``env_id`` with ``kwargs``
    (eval's check; None: the same, or unknown). The shipped baselines were trained on v0."""
    from eval.training_env import env_mismatch, trained_env

    run_dir = path if path.is_dir() else path.parent
    return env_mismatch(trained_env(run_dir), env_id, kwargs)


def load_learned(env: gym.Env, env_id: str, policy_runs: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The learned policies of the mix by name, loaded with their VecNormalize statistics
    through eval's loader (``make_agent("ppo")``)."""
    from agents.policies import make_agent

    return {name: make_agent("ppo", env, checkpoint=path)
            for name, path in learned_paths(env_id, policy_runs).items()}


def run_lift_episodes(env_id: str, episodes: int, seed: int, kwargs: dict | None = None,
                      policy_runs: tuple[Path, ...] = (), start: int = 0,
                      progress: bool = False, mix: tuple[str, ...] | None = None) -> list[dict]:
    """One record per lift episode ``start`` .. ``start + episodes - 1``: policy, outcome,
    metrics at the lift moments (``kwargs``: of ``gym.make``; ``policy_runs``: SB3 run
    folders or zips, ``run<k>`` the k-th; ``mix``: the slots, episode i plays
    ``mix[i % len(mix)]``, by default :func:`lift_policy_mix` with every run in it;
    ``progress``: print a line every 50 episodes)."""
    from agents.scripted_lift import ScriptedLiftAgent

    env = gym.make(env_id, **(kwargs or {}))
    base = env.unwrapped
    mix = mix or lift_policy_mix(len(policy_runs))
    learned = load_learned(env, env_id, policy_runs)
    records = []
    for i in range(start, start + episodes):
        rng = np.random.default_rng([seed, i])
        slot = mix[i % len(mix)]
        grip: dict[str, float] = {}
        if slot == "grip_perturbed":
            grip = {"safety": float(rng.uniform(1.0, 3.0)),
                    "closing_scale": float(rng.uniform(0.2, 1.5)),
                    "cocontraction": float(rng.uniform(0.0, 0.4)),
                    "floor": float(rng.uniform(0.1, 1.0))}
        elif slot == "grip_weak":
            grip = {"closing_scale": float(rng.uniform(0.0, 0.3)),
                    "safety": float(rng.uniform(1.0, 1.5)), "floor": 0.0}
        obs, info = env.reset(seed=seed * 10**6 + i)
        policy = learned_of(slot)
        if policy is None:
            agent = ScriptedLiftAgent(env, **grip)
            agent.reset(obs, info)
            params: dict = grip
        else:
            agent = learned[policy.policy]
            params = {"tendon_noise": policy.noise}
        noise = np.random.default_rng(rng.integers(2**63))
        rec: dict = {"episode": i, "policy": slot, "params": params,
                     "mass": float(info["object"]["mass"]), "mu": float(info["object"]["mu"])}
        last = None
        readings, height = [], []
        while True:
            action = np.array(agent.predict(obs, deterministic=True), dtype=np.float32)
            if policy is None and agent.phase == "lift" and "grasped" not in rec \
                    and last is not None:
                rec["grasped"] = _read_lift(last)
                rec["grasped_step"] = len(readings) - 1
            if slot == "grip_jitter" and agent.phase in ("close", "lift"):
                action[6:] = np.clip(action[6:] + noise.normal(0.0, 0.3, action[6:].shape),
                                     -1.0, 1.0)
            if policy is not None and policy.noise > 0:
                action[WRIST_COMMANDS:] = np.clip(
                    action[WRIST_COMMANDS:]
                    + noise.normal(0.0, policy.noise, action[WRIST_COMMANDS:].shape), -1.0, 1.0)
            obs, _, terminated, truncated, info = env.step(action)
            last = info
            readings.append(_read_lift(info))
            height.append(float(base.agent_view.data.qpos[base.wrist.qpos[WRIST_Z]]))
            if info["lifted"] and "lift_off" not in rec:
                rec["lift_off"] = readings[-1]
            if terminated or truncated:
                break
        steps = {"lift_start": lift_start_step(np.array(height), base.dt),
                 "wrist_up": wrist_rise_step(np.array(height))}
        for moment, step in steps.items():
            if step is not None:
                rec[moment] = readings[step]
                rec[f"{moment}_step"] = step
        rec.update(success=bool(info["is_success"]), dropped=bool(info["dropped"]),
                   lifted=bool(info["lifted"]))
        records.append(rec)
        if progress and (i + 1 - start) % 50 == 0:
            print(f"  {env_id}: {i + 1 - start}/{episodes} episodes", flush=True)
    env.close()
    return records


# --------------------------------------------------------------------------- statistics
def auc(score: np.ndarray, label: np.ndarray) -> float:
    """ROC AUC of ``score`` for ``label`` (ties half); NaN without both classes."""
    label = np.asarray(label, bool)
    n1, n0 = int(label.sum()), int((~label).sum())
    if n1 == 0 or n0 == 0:
        return math.nan
    ranks = rankdata(score)
    return float((ranks[label].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def bootstrap_auc(score: np.ndarray, label: np.ndarray, boot: int,
                  rng: np.random.Generator) -> tuple[float, float]:
    """Percentile 95 % interval of the AUC over episode resamples."""
    n = score.size
    values = [auc(score[idx], label[idx]) for idx in rng.integers(0, n, (boot, n))]
    values = np.array(values)
    values = values[np.isfinite(values)]
    if values.size == 0:  # one class only: no AUC, so no interval
        return math.nan, math.nan
    return float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))


def paired_auc_difference(base: list[dict], other: list[dict], moment: str, metric: str,
                          boot: int, rng: np.random.Generator) -> tuple[float, float, float]:
    """AUC(other) - AUC(base) of one metric at one moment, with a 95 % bootstrap interval that
    resamples the *episodes* (the same seeds and policies on both: records pair up by
    ``episode``), each side scored on the resampled episodes that reach the moment. Pairing
    cancels the episode mix's share of the variance, which two separate intervals double."""
    by_episode = {r["episode"]: r for r in other}
    pairs = [(r, by_episode[r["episode"]]) for r in base if r["episode"] in by_episode]
    if not pairs:
        raise ValueError("no episode is in both record lists")

    def difference(chosen: list[tuple[dict, dict]]) -> float:
        aucs = [auc(*column([pair[side] for pair in chosen], moment, metric))
                for side in (0, 1)]
        return aucs[1] - aucs[0]

    values = np.array([difference([pairs[i] for i in idx])
                       for idx in rng.integers(0, len(pairs), (boot, len(pairs)))])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return difference(pairs), math.nan, math.nan
    return (difference(pairs), float(np.percentile(values, 2.5)),
            float(np.percentile(values, 97.5)))


def comparison_table(base: list[dict], other: list[dict], boot: int, seed: int,
                     moments: tuple[str, ...]) -> list[str]:
    """Markdown rows: per moment and :data:`ANALYTIC` metric, AUC on ``base`` and ``other`` and
    the paired difference, then each side's best analytic metric."""
    rng = np.random.default_rng(seed)
    lines = ["| moment | metric | AUC baseline | AUC this | this - baseline [95% paired] |",
             "|---|---|---|---|---|"]
    best: dict[tuple[str, int], tuple[float, str]] = {}
    for moment in moments:
        for metric in ANALYTIC:
            a, b = (auc(*column(records, moment, metric)) for records in (base, other))
            if not (np.isfinite(a) or np.isfinite(b)):
                continue
            d, lo, hi = paired_auc_difference(base, other, moment, metric, boot, rng)
            lines.append(f"| {moment} | {metric} | {a:.3f} | {b:.3f} | {d:+.3f} "
                         f"[{lo:+.3f}, {hi:+.3f}] |")
            for side, value in enumerate((a, b)):
                if np.isfinite(value) and value > best.get((moment, side), (-1.0, ""))[0]:
                    best[moment, side] = (value, metric)
    lines.append("")
    for moment in moments:
        if (moment, 0) in best and (moment, 1) in best:
            (a, ma), (b, mb) = best[moment, 0], best[moment, 1]
            lines.append(f"best analytic metric at {moment}: baseline {ma} {a:.3f}, this "
                         f"{mb} {b:.3f}, difference {b - a:+.3f}")
    return lines


def is_lift(env_id: str) -> bool:
    """A lift task's id, of any version (``grasp_env/Lift...-vN``)."""
    return env_id.split("/")[-1].startswith("Lift")


def moments_of(env_id: str) -> tuple[str, ...]:
    return LIFT_MOMENTS if is_lift(env_id) else MOMENTS


def column(records: list[dict], moment: str, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(oriented score, success) over the episodes that have ``moment``."""
    rows = [r for r in records if moment in r and metric in r[moment]]
    score = np.array([r[moment][metric] for r in rows], float) * METRICS[metric]
    return score, np.array([r["success"] for r in rows], bool)


def auc_table(records: list[dict], boot: int, seed: int,
              moments: tuple[str, ...] = MOMENTS) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for moment in moments:
        for metric in METRICS:
            score, label = column(records, moment, metric)
            if label.size == 0:
                continue
            lo, hi = bootstrap_auc(score, label, boot, rng)
            rows.append({"moment": moment, "metric": metric, "n": int(label.size),
                         "success": float(label.mean()), "auc": auc(score, label),
                         "lo": lo, "hi": hi})
    return rows


def per_step_table(records: list[dict]) -> list[str]:
    """Markdown rows: per step, the episodes not dropped by then, their success rate and each
    info metric's AUC (point estimates; -inf/inf/nan rank as the worst)."""
    steps = sorted({int(k) for r in records for k in r.get("per_step", {})})
    lines = ["| step | n | success | " + " | ".join(STEP_METRICS) + " |",
             "|---" * (3 + len(STEP_METRICS)) + "|"]
    for step in steps:
        rows = [r for r in records if str(step) in r.get("per_step", {})]
        label = np.array([r["success"] for r in rows], bool)
        cells = []
        for metric in STEP_METRICS:
            score = np.array([r["per_step"][str(step)].get(metric, np.nan) for r in rows])
            score = np.nan_to_num(score * METRICS[metric], nan=-np.inf)
            cells.append(f"{auc(score, label):.3f}")
        lines.append(f"| {step} | {len(rows)} | {label.mean():.0%} | " + " | ".join(cells) + " |")
    return lines


def deciles(score: np.ndarray, label: np.ndarray, groups: int = 10) -> np.ndarray:
    """Success rate in equal-count groups of ascending ``score`` (ties broken by order)."""
    order = np.argsort(score, kind="stable")
    return np.array([label[part].mean() for part in np.array_split(order, groups)])


def calibration_plot(env_id: str, records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    moments = moments_of(env_id)
    fig, axes = plt.subplots(len(moments), len(CALIBRATED),
                             figsize=(2.3 * len(CALIBRATED), 2.6 * len(moments)),
                             sharex=True, sharey=True)
    for row, moment in zip(axes, moments, strict=True):
        for ax, metric in zip(row, CALIBRATED, strict=True):
            score, label = column(records, moment, metric)
            ax.bar(np.arange(1, 11), deciles(score, label), color="tab:blue", alpha=0.75)
            ax.axhline(label.mean(), color="k", lw=0.8, ls="--")
            arrow = "" if METRICS[metric] > 0 else " (low=best)"
            ax.set_title(f"{metric}{arrow}\nAUC {auc(score, label):.2f}", fontsize=8)
            ax.set_xticks([1, 5, 10])
            ax.tick_params(labelsize=7)
        row[0].set_ylabel(f"{moment.replace('_', ' ')}\nsuccess rate (n={label.size})",
                          fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("decile (1 worst)", fontsize=7)
    fig.suptitle(f"{env_id}: success rate by metric decile (dashed: overall)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


# --------------------------------------------------------------------------- diagnostics
def diagnostics(records: list[dict]) -> list[str]:
    """Numbers behind the findings: the ratio's two denominators, the wedge push."""
    lines = []
    pre = [r for r in records if "pre_release" in r]
    feas = np.array([r["pre_release"]["grip_feasible"] > 0 for r in pre])
    y = np.array([r["success"] for r in pre])
    need = np.array([r["pre_release"]["tension_needed"] for r in pre])
    ratio = np.array([r["pre_release"]["tension_ratio"] for r in pre])
    applied = np.array([r["pre_release"]["tendon_tension"] for r in pre])
    lines.append(f"pre-release grip feasible in {feas.mean():.0%} of episodes; success "
                 f"{y[feas].mean():.0%} feasible vs {y[~feas].mean():.0%} infeasible")
    lines.append(f"tension_needed median {np.median(need[feas]):.0f} N feasible vs "
                 f"{np.median(need[~feas]):.0f} N infeasible (posture only); ratio median "
                 f"{np.median(ratio[feas]):.2f} vs {np.median(ratio[~feas]):.2f}")
    lines.append(f"AUC tension_ratio: all {auc(ratio, y):.3f}, feasible only "
                 f"{auc(ratio[feas], y[feas]):.3f}; AUC tendon_tension feasible only "
                 f"{auc(applied[feas], y[feas]):.3f}")
    posture = np.array([r["pre_release"]["tension_posture"] for r in pre])
    share = posture[feas] / np.maximum(need[feas], 1e-9)
    lines.append(f"feasible grips: the posture alone (springs, zero contact force) asks for "
                 f"{np.median(share):.0%} of tension_needed (median); AUC (higher better) of "
                 f"tension_posture {auc(posture, y):.3f}, of tension_needed "
                 f"{auc(need, y):.3f}, of the contact part tension_needed - posture "
                 f"{auc(need - posture, y):.3f}")
    for slot in ("constant", "scripted"):
        s = np.array([r["policy"] == slot for r in pre])
        lines.append(f"  {slot}: n={s.sum()} success {y[s].mean():.0%}; AUC tension_ratio "
                     f"{auc(ratio[s], y[s]):.3f}, tendon_tension {auc(applied[s], y[s]):.3f}, "
                     f"tension_needed (lower better) {auc(-need[s], y[s]):.3f}")
    keys = ("epsilon", "load_margin", "friction_margin", "tendon_tension")
    for slot in dict.fromkeys(POLICY_BY_SLOT):
        part = [r for r in pre if r["policy"] == slot]
        ys = np.array([r["success"] for r in part])
        lines.append(f"  pre-release AUC within {slot} (n={len(part)}, success {ys.mean():.0%}): "
                     + ", ".join(f"{k} {auc(np.array([r['pre_release'][k] for r in part]), ys):.3f}"
                                 for k in keys))
    part = [r for r in pre if r["policy"] != "random"]
    ys = np.array([r["success"] for r in part])
    rand = [r for r in pre if r["policy"] == "random"]
    lines.append("  pre-release AUC without the random policy: " + ", ".join(
        f"{k} {auc(np.array([r['pre_release'][k] for r in part]), ys):.3f}" for k in keys))
    lines.append("  pre-release medians, random episodes / successes: " + ", ".join(
        f"{k} {np.median([r['pre_release'][k] for r in rand]):.2f} / "
        f"{np.median([r['pre_release'][k] for r in pre if r['success']]):.2f}" for k in keys))
    for moment in MOMENTS:
        rows = [r for r in records if moment in r]
        u = np.array([r[moment]["lp_utilisation"] for r in rows])
        held = np.array([r["success"] for r in rows], bool)
        lines.append(f"  {moment} lp_utilisation (n={len(rows)}): median {np.median(u[held]):.2f} "
                     f"held / {np.median(u[~held]):.2f} not; share <= 1 (the applied forces "
                     f"could carry the weight and its moment) {np.mean(u[held] <= 1):.0%} held "
                     f"/ {np.mean(u[~held] <= 1):.0%} not")
    const = [r for r in records if r["policy"] == "constant"]
    level = np.array([r["params"]["level"] for r in const])
    for lo, hi in zip(np.linspace(-1, 1, 5)[:-1], np.linspace(-1, 1, 5)[1:], strict=True):
        part = [r for r, a in zip(const, level, strict=True) if lo <= a < hi]
        if not part:
            continue
        push = np.median([r["pre_release"]["push"] for r in part])
        lm = np.median([r["pre_release"]["load_margin"] for r in part])
        tn = np.median([r["pre_release"]["tension_needed"] for r in part])
        tp = np.median([r["pre_release"]["tension_posture"] for r in part])
        ta = np.median([r["pre_release"]["tendon_tension"] for r in part])
        lines.append(f"  constant level [{lo:+.1f}, {hi:+.1f}): n={len(part)} success "
                     f"{np.mean([r['success'] for r in part]):.0%}, dropped before the hold "
                     f"{np.mean(['hold_start' not in r for r in part]):.0%}, "
                     f"pre-release normal push along gravity {push:+.2f} weights, "
                     f"load_margin {lm:+.2f}; tension applied {ta:.0f} N, needed {tn:.0f} N, "
                     f"posture alone {tp:.0f} N")
    return lines


def lift_diagnostics(records: list[dict]) -> list[str]:
    """Numbers behind the lift findings: where the lift-start moment falls, each slot's AUCs
    at it, the scripted / learned halves apart, and which slots ``load_margin`` misorders."""
    lines = []
    scripted = [r for r in records if "grasped_step" in r and "lift_start_step" in r]
    if scripted:
        lag = np.array([r["lift_start_step"] - r["grasped_step"] for r in scripted])
        lines.append(f"scripted slots: lift_start is {np.median(lag):+.0f} steps from the "
                     f"close phase's last step (median; range {lag.min():+d} .. {lag.max():+d}, "
                     f"n={lag.size})")
    keys = ("epsilon", "min_grip_force", "load_margin", "friction_margin", "tension_ratio",
            "tendon_tension")
    for slot in dict.fromkeys(r["policy"] for r in records):
        part = [r for r in records if r["policy"] == slot]
        at = [r for r in part if "lift_start" in r]
        y = np.array([r["success"] for r in at], bool)
        cells = ", ".join(f"{k} {auc(*column(at, 'lift_start', k)):.3f}" for k in keys)
        rise = np.median([r["lift_start"]["object_rise"] for r in at]) if at else math.nan
        touch = np.mean([r["lift_start"]["fingers_in_contact"] > 0 for r in at]) if at else 0
        lines.append(f"  {slot}: n={len(part)}, success {np.mean([r['success'] for r in part]):.0%}"
                     f", lift_start in {len(at)} (success {y.mean() if at else math.nan:.0%}; "
                     f"object rise there median {1000 * rise:.1f} mm, a finger on it in "
                     f"{touch:.0%}); AUC at lift_start: {cells}")
    halves = {"scripted slots": [r for r in records if learned_of(r["policy"]) is None],
              "learned slots": [r for r in records if learned_of(r["policy"]) is not None]}
    for label, part in halves.items():
        for moment in ("lift_start", "wrist_up"):
            if part:
                lines.append(f"  {label} alone (n={len(part)}): AUC at {moment} " + ", ".join(
                    f"{k} {auc(*column(part, moment, k)):.3f}" for k in ANALYTIC))
    at = [r for r in records if "lift_start" in r]
    y = np.array([r["success"] for r in at], bool)
    if y.any() and (~y).any():
        margin = np.array([r["lift_start"]["load_margin"] for r in at])
        high, low = np.median(margin[y]), np.median(margin[~y])
        slot = np.array([r["policy"] for r in at])
        cells = ", ".join(f"{s} {np.sum((slot == s) & ~y & (margin > high))} / "
                          f"{np.sum((slot == s) & y & (margin < low))}"
                          for s in dict.fromkeys(slot))
        lines.append(f"  load_margin at lift_start: median {high:.2f} successes / {low:.2f} "
                     f"failures; failures above the successes' median / successes below the "
                     f"failures' median, by slot: {cells}")
        score = margin * METRICS["load_margin"]
        lines.append("  load_margin AUC at lift_start without one slot: " + ", ".join(
            f"{s} {auc(score[slot != s], y[slot != s]):.3f}" for s in dict.fromkeys(slot)))
    return lines


#: An exploratory combined gate quality, fixed before its AUC was first computed (the lift
#: -v1 mix with a policy trained on v1 from scratch): ``load_margin`` where at least two
#: fingers (the thumb counts as one) touch the object, else -1, the margin of no contact force.
#: A reading with one finger on the object is a push, not a grip, whatever its margin. Not in
#: ``info``: the report labels its row as exploratory.
COMBINED = "load_margin_two_fingers"
#: The moments of the per-family tables: where the verdict is read, and a few steps later.
FAMILY_MOMENTS = ("lift_start", "wrist_up")


def combined_column(records: list[dict], moment: str) -> tuple[np.ndarray, np.ndarray]:
    """(:data:`COMBINED` score, success) over the episodes that have ``moment``."""
    rows = [r for r in records if moment in r]
    score = np.array([r[moment]["load_margin"] if r[moment]["fingers_in_contact"] >= 2
                      else -1.0 for r in rows], float)
    return score, np.array([r["success"] for r in rows], bool)


def slot_families(records: list[dict]) -> dict[str, list[dict]]:
    """The records by family: all, the scripted slots, each learned policy's slots (``ppo``,
    ``run<k>``), and every ``run<k>`` together when there are several."""
    families = {"all": records,
                "scripted": [r for r in records if learned_of(r["policy"]) is None]}
    for r in records:
        policy = learned_of(r["policy"])
        if policy is not None:
            families.setdefault(policy.policy, []).append(r)
    runs = [name for name in families if name.startswith("run")]
    if len(runs) > 1:
        families["+".join(runs)] = [r for name in runs for r in families[name]]
    return {name: part for name, part in families.items() if part}


def family_table(records: list[dict], boot: int, seed: int) -> list[str]:
    """Markdown: AUC [95 % CI] of every :data:`ANALYTIC` metric (and the two non-analytic
    ones, and the exploratory :data:`COMBINED`) at the :data:`FAMILY_MOMENTS`, per family of
    :func:`slot_families`."""
    rng = np.random.default_rng(seed)
    families = slot_families(records)
    header, cells = ["metric"], {}
    for family, part in families.items():
        for moment in FAMILY_MOMENTS:
            label = column(part, moment, "load_margin")[1]
            header.append(f"{family} {moment} (n={label.size}, success {label.mean():.0%})")
            metrics = [m for m in METRICS if m in ANALYTIC or m in ("tendon_tension",
                                                                  "fingers_in_contact")]
            for metric in metrics + [COMBINED]:
                score, label = (combined_column(part, moment) if metric == COMBINED
                                else column(part, moment, metric))
                lo, hi = bootstrap_auc(score, label, boot, rng)
                cells.setdefault(metric, []).append(f"{auc(score, label):.3f} [{lo:.3f}, "
                                                    f"{hi:.3f}]")
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for metric, row in cells.items():
        label = f"*{metric}* (exploratory, not in info)" if metric == COMBINED else metric
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    return lines


def lift_start_table(records: list[dict]) -> list[str]:
    """Markdown: what the hand is doing at its lift start, per family of :func:`slot_families`
    (not ``all`` nor the runs together) and per learned policy's deterministic slot, over the
    episodes with a lift start: medians of the step, of the steps on to wrist_up, of the tendon
    tension at lift_start / wrist_up and of the object's rise; the shares with a finger and
    with two or more on the object (at lift_start, and two or more at wrist_up); the share
    with ``load_margin`` <= 0 at lift_start, and the success rate there and above 0."""
    groups = {name: part for name, part in slot_families(records).items()
              if name != "all" and "+" not in name}
    for slot in dict.fromkeys(r["policy"] for r in records):
        policy = learned_of(slot)
        if policy is not None and policy.noise == 0:
            groups[f"{slot}, deterministic"] = [r for r in records if r["policy"] == slot]
    lines = ["| family | lift start / episodes | lift start (step, median) | steps on to "
             "wrist_up (median, range) | tendon tension at lift_start / wrist_up (median) | "
             "a finger on the object | two or more (lift_start / wrist_up) | object rise "
             "(median) | load_margin <= 0: share, success there / above 0 |",
             "|---" * 9 + "|"]

    def share(values: Any) -> str:
        return f"{np.mean(values):.0%}" if len(values) else "-"

    for name, part in groups.items():
        at = [r for r in part if "lift_start" in r]
        if not at:
            lines.append(f"| {name} | 0 / {len(part)} |" + " - |" * 7)
            continue
        up = [r for r in at if "wrist_up" in r]
        lag = np.array([r["wrist_up_step"] - r["lift_start_step"] for r in up], int)
        lag_cell = (f"{np.median(lag):.0f} ({lag.min()} .. {lag.max()})" if lag.size
                    else "-")
        tension_up = (f"{np.median([r['wrist_up']['tendon_tension'] for r in up]):.0f}"
                      if up else "-")
        fingers = np.array([r["lift_start"]["fingers_in_contact"] for r in at])
        margin = np.array([r["lift_start"]["load_margin"] for r in at])
        success = np.array([r["success"] for r in at], bool)
        low = margin <= 0
        lines.append(
            f"| {name} | {len(at)} / {len(part)} | "
            f"{np.median([r['lift_start_step'] for r in at]):.0f} | {lag_cell} | "
            f"{np.median([r['lift_start']['tendon_tension'] for r in at]):.0f} / "
            f"{tension_up} N | {share(fingers > 0)} | {share(fingers >= 2)} / "
            f"{share([r['wrist_up']['fingers_in_contact'] >= 2 for r in up])} | "
            f"{1000 * np.median([r['lift_start']['object_rise'] for r in at]):.1f} mm | "
            f"{share(low)}, {share(success[low])} / {share(success[~low])} |")
    return lines


def best_analytic(rows: list[dict], name: str) -> list[str]:
    """Per moment, the :data:`ANALYTIC` metric with the highest AUC (one line each)."""
    lines = []
    for moment in dict.fromkeys(r["moment"] for r in rows):
        best = max((r for r in rows if r["moment"] == moment and r["metric"] in ANALYTIC),
                   key=lambda r: r["auc"], default=None)
        if best is not None:
            lines.append(f"best analytic metric, {name}, {moment}: {best['metric']} AUC "
                         f"{best['auc']:.3f} [{best['lo']:.3f}, {best['hi']:.3f}] "
                         f"(n={best['n']})")
    return lines


# --------------------------------------------------------------------------- main
def records_cache(path: Path, config: dict, fresh: bool, run: Any) -> list[dict]:
    """The records cached at ``path`` under ``config``; else ``run()``'s, written there."""
    if path.exists() and not fresh:
        cached = json.loads(path.read_text())
        if cached.get("config") == config:
            return cached["records"]
    records = run()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"config": config, "records": records}))
    return records


def cached_records(env_id: str, args: argparse.Namespace) -> list[dict]:
    path = args.out / (env_id.split("/")[-1] + ".json")
    config = {"version": VERSION, "episodes": args.episodes, "seed": args.seed}
    if args.kwargs:
        config["kwargs"] = args.kwargs
    if is_lift(env_id):
        config["mix"] = list(lift_policy_mix(len(args.policy_run)))
        config["policy_runs"] = [str(p) for p in args.policy_run]

    def run() -> list[dict]:
        t0 = time.perf_counter()
        if is_lift(env_id):
            records = run_lift_episodes(env_id, args.episodes, args.seed, args.kwargs,
                                        tuple(args.policy_run), progress=True)
        else:
            records = run_episodes(env_id, args.episodes, args.seed, args.kwargs)
        print(f"{env_id} {args.kwargs or ''}: {args.episodes} episodes in "
              f"{time.perf_counter() - t0:.0f} s")
        return records

    return records_cache(path, config, args.fresh, run)


def model_sha256(path: Path) -> str:
    """SHA-256 of the model zip a run folder or zip resolves to (eval's loader's choice), so
    that a run folder whose best model has moved on is not served from the cache."""
    from run_tools.checkpoints import resolve_checkpoint

    return hashlib.sha256(resolve_checkpoint(path).model.read_bytes()).hexdigest()


def appended_names(args: argparse.Namespace) -> list[str]:
    """The learned-policy names of the ``--appended-run`` paths: ``run<k>``, numbered on from
    the ``--policy-run`` ones."""
    return [f"run{len(args.policy_run) + k}" for k in range(len(args.appended_run))]


def appended_episodes(args: argparse.Namespace) -> int:
    """Episodes per ``--appended-run``: its 10 slots get as many episodes each as a slot of
    the mix gets from ``--episodes``."""
    mix = lift_policy_mix(len(args.policy_run))
    return args.episodes * len(learned_slots("run")) // len(mix)


def appended_records(env_id: str, args: argparse.Namespace) -> list[dict]:
    """The episodes of every ``--appended-run``, played after the mix's own episodes (which
    stay as they are, their cache too): the k-th run's :func:`learned_slots` in episodes
    ``--episodes + k * n`` .. ``+ n - 1`` (n = :func:`appended_episodes`; seeds continue the
    mix's, slot ``i % 10``). Cached per run under ``--out``, keyed by its model's SHA-256."""
    every_run = tuple(args.policy_run) + tuple(args.appended_run)
    per_run = appended_episodes(args)
    records = []
    for k, (name, path) in enumerate(zip(appended_names(args), args.appended_run, strict=True)):
        start, mix = args.episodes + k * per_run, learned_slots(name)
        config = {"version": VERSION, "start": start, "episodes": per_run, "seed": args.seed,
                  "mix": list(mix), "path": str(path), "sha256": model_sha256(path)}
        if args.kwargs:
            config["kwargs"] = args.kwargs

        def run(start: int = start, mix: tuple[str, ...] = mix) -> list[dict]:
            t0 = time.perf_counter()
            part = run_lift_episodes(env_id, per_run, args.seed, args.kwargs, every_run,
                                     start=start, progress=True, mix=mix)
            print(f"{env_id} {args.kwargs or ''}: {per_run} appended episodes of {mix[0]} in "
                  f"{time.perf_counter() - t0:.0f} s")
            return part

        cache = args.out / f"{env_id.split('/')[-1]}.{name}.json"
        records += records_cache(cache, config, args.fresh, run)
    return records


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=320)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--boot", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=Path("outputs/metric_validity"))
    parser.add_argument("--img", type=Path, default=Path("docs/img"))
    parser.add_argument("--envs", nargs="+", default=None,
                        help="env ids (default: the registered tasks of --version)")
    parser.add_argument("--version", choices=("v0", "v1"), default="v0",
                        help="the default envs' version (v1: the same tasks on the cheaper "
                             "physics, docs/v1_physics.md)")
    parser.add_argument("--kwargs", type=json.loads, default={},
                        help="gym.make keyword arguments for every id, as JSON (other physics)")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another run's --out: compare each env's AUCs with its records "
                             "there, paired by episode (the same --episodes and --seed)")
    parser.add_argument("--policy-run", type=Path, action="append", default=[],
                        help="an SB3 run folder or zip whose policy joins the lift mix (10 "
                             "slots, as the shipped baseline's; repeatable; recorded by path)")
    parser.add_argument("--appended-run", type=Path, action="append", default=[],
                        help="an SB3 run folder or zip whose 10 slots are played in episodes "
                             "appended after the mix's --episodes, which stay as they are "
                             "(as many per slot as the mix's slots get; repeatable; recorded "
                             "by path and model SHA-256; lift ids only)")
    parser.add_argument("--fresh", action="store_true", help="ignore cached episodes")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # the learned policies' forward passes: one core is plenty
    if args.envs is None:
        # the registered ids of that version
        args.envs = [i for i in (e.replace("-v0", f"-{args.version}")
                                 for e in ENV_IDS + LIFT_ENV_IDS) if i in gym.registry]
    if args.episodes < 20 or args.boot < 100:
        parser.error(f"need --episodes >= 20 and --boot >= 100, got {args.episodes}, "
                     f"{args.boot}")
    report = []
    every_run = tuple(args.policy_run) + tuple(args.appended_run)
    for env_id in args.envs:
        records = cached_records(env_id, args)
        name = env_id.split("/")[-1]
        slots = POLICY_BY_SLOT
        if is_lift(env_id):
            records = records + appended_records(env_id, args)
            slots = lift_policy_mix(len(args.policy_run)) + tuple(
                s for run in appended_names(args) for s in learned_slots(run))
        mix = {s: sum(r["policy"] == s for r in records) for s in dict.fromkeys(slots)}
        rate = {s: np.mean([r["success"] for r in records if r["policy"] == s]) for s in mix}
        report.append(f"## {env_id} {args.kwargs or ''}: {len(records)} episodes, success "
                      f"{np.mean([r['success'] for r in records]):.1%}")
        report.append("policies (episodes, success): " + ", ".join(
            f"{s} {mix[s]} / {rate[s]:.0%}" for s in mix))
        if is_lift(env_id):
            for policy, path in learned_paths(env_id, every_run).items():
                problem = learned_mismatch(env_id, args.kwargs, path)
                appended = ""
                if policy in appended_names(args):
                    per_run = appended_episodes(args)
                    first = args.episodes + appended_names(args).index(policy) * per_run
                    appended = (f", appended episodes {first} .. {first + per_run - 1}, model "
                                f"sha256 {model_sha256(path)[:16]}")
                report.append(f"learned policy {policy}: {path}{appended}"
                              + (f" ({problem})" if problem else ""))
        report.append("")
        report.append("| moment | metric | n | success | AUC [95% CI] |")
        report.append("|---|---|---|---|---|")
        rows = auc_table(records, args.boot, args.seed, moments_of(env_id))
        for row in rows:
            report.append(f"| {row['moment']} | {row['metric']} | {row['n']} | "
                          f"{row['success']:.0%} | {row['auc']:.3f} "
                          f"[{row['lo']:.3f}, {row['hi']:.3f}] |")
        report.append("")
        report += best_analytic(rows, name)
        report.append("")
        if not is_lift(env_id):
            report += ["    " + line for line in diagnostics(records)]
            report.append("")
            report.append("AUC per step (episodes not dropped by that step):")
            report.append("")
            report += per_step_table(records)
            report.append("")
        else:
            report += ["    " + line for line in lift_diagnostics(records)]
            report.append("")
            report.append("AUC [95% CI] per slot family (the last row: an exploratory combined "
                          f"quality, {COMBINED}, fixed before its AUC was seen):")
            report.append("")
            report += family_table(records, args.boot, args.seed)
            report.append("")
            report.append("At the lift start, per family (the episodes with a lift start):")
            report.append("")
            report += lift_start_table(records)
            report.append("")
        if args.baseline is not None:
            cached = json.loads((args.baseline / f"{name}.json").read_text())
            if (cached["config"]["episodes"], cached["config"]["seed"]) != (args.episodes,
                                                                             args.seed):
                parser.error(f"--baseline {args.baseline}: {name} has {cached['config']}, not "
                             f"--episodes {args.episodes} --seed {args.seed}")
            report.append(f"against the baseline records in {args.baseline} (paired by "
                          f"episode, {cached['config']}):")
            report.append("")
            report += comparison_table(cached["records"], records, args.boot, args.seed,
                                       moments_of(env_id))
            report.append("")
        appended = "_appended" if is_lift(env_id) and args.appended_run else ""
        img = args.img / f"metric_validity_{name}{appended}.png"
        calibration_plot(env_id, records, img)
        report.append(f"calibration plot: {img}")
        report.append("")
    text = "\n".join(report)
    print(text)
    (args.out / "table.md").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
