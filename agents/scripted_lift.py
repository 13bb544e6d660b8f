"""Privileged scripted reference agent for the lift tasks: reach, close, lift, hold.

* The wrist follows a pose chosen from the object's shape and pose (:meth:`ScriptedLiftAgent.
  grasp_pose`): the palm as in the hold tasks, yawed to face the object (a pyramid: its
  nearest face) and rolled parallel to that face, the hand's grasp-region centre on the
  object's axis, as low as the table allows (lowest finger :data:`TABLE_CLEARANCE` above it)
  or, on a vertical wall, at the object's centre. It moves to a pre-grasp pose
  :data:`PREGRASP_BACKOFF` behind that pose, then in at most :data:`APPROACH_SPEED`, closes,
  then rises by ``lift_height + LIFT_MARGIN`` at :data:`LIFT_SPEED`. The wrist commands come
  from MuJoCo's Jacobian of the palm-frame origin (``mj_jac`` on the palm body, wrist dofs
  only): a damped least-squares step toward the pose error, sent as target increments within
  the speed limits. No per-seed values: every number below is a constant of the agent.
* The fingers: open during the approach, then the hold tasks' scripted grip
  (:class:`agents.scripted.MechanicsGripAgent`: closing tensions until 3 fingers touch, then
  the minimum-grip LP for ``safety`` x the weight on the hand's contacts mapped through the
  contact Jacobians and tendon statics), with a lift profile (:data:`LIFT_PROFILES`).

Privileged: it reads MuJoCo state, the true object (pose, mass) and the wrist's ids
(``env.unwrapped.agent_view``, ``env.unwrapped.wrist``). Trivial agents for comparison are
here too: ``lift_frozen`` (wrist still, one constant tendon command) and ``lift_no_close``
(this agent's reach and lift with the fingers never closing).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from agents.policies import register_agent
from agents.scripted import MechanicsGripAgent
from grasp_env.envs import features
from grasp_env.envs.lift import WRIST_COMMANDS, LiftEnv
from grasp_env.envs.observation import observation_slice
from grasp_env.hand.model import PALM_HALF_THICK_HB
from grasp_env.hand.scene import GRASP_X_HL, GRASP_Y_HB, PALM_CLEARANCE
from grasp_env.mechanics import applied_margins

__all__ = ["FrozenWristAgent", "LIFT_PROFILES", "MarkovLiftAgent", "ScriptedLiftAgent"]

#: Lowest hand point below the palm-frame origin in a vertical-palm grip, as a fraction of
#: hand breadth (ring finger side, measured on the default hand: 0.29 HB), plus the clearance
#: kept between it and the table (m).
LOWEST_BELOW_PALM_HB = 0.30
TABLE_CLEARANCE = 0.006
#: Pre-grasp: this far (m) behind the grasp pose along the palm normal.
PREGRASP_BACKOFF = 0.09
#: Largest speed (m/s) of the final approach from the pre-grasp pose: slow enough that the
#: servo's lag does not push the object away on arrival.
APPROACH_SPEED = 0.15
#: Pose reached when the grasp-centre error is below this (m) and the angle below this (rad).
REACHED_POS = 0.004
REACHED_ANGLE = 0.05
#: Lift this far (m) above the task's lift height, at this speed (m/s).
LIFT_MARGIN = 0.05
LIFT_SPEED = 0.08
#: Env steps the fingers get to close and settle the grip before the lift starts.
CLOSE_STEPS = 15
#: Gains of the resolved-rate step: fraction of the pose error removed per env step, and the
#: damping of the least-squares inverse.
POSE_GAIN = 0.5
DAMPING = 1e-4
#: Steps after which the pre-grasp phase gives up waiting for its pose and moves on, and the
#: steps the approach may take beyond its travel time to settle.
PHASE_TIMEOUT = 40
SETTLE_STEPS = 5
#: Tendon profiles of the grip per object kind (see ``MechanicsGripAgent``).
LIFT_PROFILES: dict[str, dict[str, float]] = {
    "cylinder": {"safety": 2.0, "floor": 0.5, "closing_scale": 1.0, "cocontraction": 0.0},
    "pyramid": {"safety": 3.0, "floor": 0.5, "closing_scale": 0.5, "cocontraction": 0.0},
}


def _lift_env(env: gym.Env) -> LiftEnv:
    base = env.unwrapped
    if not isinstance(base, LiftEnv):
        raise ValueError(f"the lift agents need a grasp_env lift environment, got {base!r}")
    return base


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


def _rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world) rotating ``current`` onto ``target`` (3x3 rotations)."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, (target @ current.T).reshape(9))
    v = np.empty(3)
    mujoco.mju_quat2Vel(v, q, 1.0)
    return v


class ScriptedLiftAgent:
    """Reach, close with the mechanics grip, lift, hold (see the module docstring).

    Args:
        env: a lift environment (wrapped or not).
        close: False gives the trivial ``lift_no_close`` agent (the fingers stay open).
        grip: overrides of the tendon profile (``safety``, ``floor``, ``closing_scale``,
            ``cocontraction``); unset ones come from :data:`LIFT_PROFILES`.
    """

    def __init__(self, env: gym.Env, close: bool = True, **grip: float) -> None:
        self.env = _lift_env(env)
        self.close = bool(close)
        view = self.env.agent_view
        profile = {**LIFT_PROFILES[view.shape.kind], **grip}
        self.grip = MechanicsGripAgent(self.env, **profile)
        self.reset()

    def reset(self, obs: np.ndarray | None = None, info: dict | None = None) -> None:
        self.grip.reset()
        self.phase = "pregrasp"
        self.phase_steps = 0
        self.lift_z = 0.0

    # ------------------------------------------------------------------ the wrist
    def grasp_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Palm-frame origin (world) and palm rotation (3x3) of the grip, and the horizontal
        direction from the hand toward the object (the approach direction).

        The palm faces the object (a pyramid: its nearest face), rolled about the finger
        axis by the faces' tilt so it lies parallel to the face, :data:`PALM_CLEARANCE` off
        it; the grasp-region centre's distal coordinate on the object's axis; the height as
        low as the table allows for a tilted face (the widest part), else with the
        grasp-region centre at the object's centre.
        """
        e = self.env
        view = e.agent_view
        shape, m, d = view.object.shape, view.model, view.data
        pos, quat = features.object_pose(d, view.ids)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        obj_yaw = math.atan2(rot[1, 0], rot[0, 0])
        # a square pyramid repeats every quarter turn, a cylinder every angle: face the nearest
        period = shape.yaw_period
        yaw = 0.0 if math.isinf(period) else (obj_yaw + period / 2) % period - period / 2
        tilt = shape.side_face_tilt
        palm_quat = _quat_mul(_yaw_quat(yaw), _quat_mul(_roll_quat(tilt),
                                                        m.body_quat[view.ids.palm_body]))
        palm_rot = np.empty(9)
        mujoco.mju_quat2Mat(palm_rot, palm_quat)
        palm_rot = palm_rot.reshape(3, 3)
        hb, hl = e.params.hand_breadth, e.params.hand_length
        base_z = float(pos[2]) - 0.5 * shape.height
        lowest = base_z + TABLE_CLEARANCE + LOWEST_BELOW_PALM_HB * hb
        centre_above = -GRASP_Y_HB * hb  # the grasp-region centre above the palm origin
        origin_z = lowest if tilt != 0.0 else max(float(pos[2]) - centre_above, lowest)
        # the face nearest the hand, in the frame yawed like the palm (u distal, v toward
        # the object): through (v, z) = (-half_width, base), inward normal (cos t, sin t)
        offset = PALM_HALF_THICK_HB * hb + PALM_CLEARANCE
        v = -shape.half_width + (math.sin(tilt) * (base_z - origin_z) - offset) / math.cos(tilt)
        u_axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        v_axis = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        origin = pos + (-GRASP_X_HL * hl) * u_axis + v * v_axis
        origin[2] = origin_z
        return origin, palm_rot, v_axis

    def wrist_action(self, target: np.ndarray, palm_rot: np.ndarray,
                     speed: float = math.inf) -> tuple[np.ndarray, float, float]:
        """Wrist commands moving the palm-frame origin toward ``target`` with the palm at
        ``palm_rot``: a damped least-squares step through MuJoCo's Jacobian of the palm
        (wrist dofs), its translation at most ``speed`` (m/s), sent as target increments;
        also the position (m) and angle (rad) errors."""
        e = self.env
        view = e.agent_view
        m, d, ids = view.model, view.data, view.ids
        palm_pos, rot = features.palm_pose(d, ids)
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jacp, jacr, palm_pos, ids.palm_body)
        dof = e.wrist.dof
        jac = np.vstack([jacp[:, dof], jacr[:, dof]])
        err = np.r_[target - palm_pos, _rotation_error(palm_rot, rot)]
        step = POSE_GAIN * err
        move = float(np.linalg.norm(step[:3]))
        if move > speed * e.dt:
            step[:3] *= speed * e.dt / move
        dq = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING * np.eye(6), step)
        desired = d.qpos[e.wrist.qpos] + dq
        a = np.clip((desired - e.wrist_target) / e.wrist_step, -1.0, 1.0)
        return a, float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))

    # ------------------------------------------------------------------ the policy
    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        e = self.env
        target, palm_rot, toward = self.grasp_pose()
        tendons = -np.ones(len(e.agent_view.ids.actuators), dtype=np.float32)
        self.phase_steps += 1
        if self.phase == "pregrasp":
            goal = target - PREGRASP_BACKOFF * toward
            a, dp, da = self.wrist_action(goal, palm_rot)
            if (dp < REACHED_POS and da < REACHED_ANGLE) or self.phase_steps > PHASE_TIMEOUT:
                self._next("approach")
        elif self.phase == "approach":
            a, dp, da = self.wrist_action(target, palm_rot, APPROACH_SPEED)
            # the approach takes backoff / speed; past that (+ settling) a finger or the palm
            # has met the object before the pose: close from there
            due = PREGRASP_BACKOFF / (APPROACH_SPEED * e.dt) + SETTLE_STEPS
            if (dp < REACHED_POS and da < REACHED_ANGLE) or self.phase_steps > due:
                self._next("close")
                self.hold_target, self.hold_rot = target.copy(), palm_rot
        else:
            if self.phase == "close":
                goal = self.hold_target
                if self.phase_steps > CLOSE_STEPS:
                    self._next("lift")
                    self.lift_z = self.hold_target[2]
            else:
                top = self.hold_target[2] + e.config.lift_height + LIFT_MARGIN
                self.lift_z = min(self.lift_z + LIFT_SPEED * e.dt, top)
                goal = np.r_[self.hold_target[:2], self.lift_z]
            # once closing, the object moves with the hand: keep the pose it was grasped at
            a, _, _ = self.wrist_action(goal, self.hold_rot)
            if self.close:
                tendons = self.grip.predict(obs)
        return np.r_[a, tendons].astype(np.float32)

    def _next(self, phase: str) -> None:
        self.phase = phase
        self.phase_steps = 0


class MarkovLiftAgent(ScriptedLiftAgent):
    """The scripted lift with its phase read from the state on every step instead of kept
    in a clock: a teacher for imitation (DAgger asks it for labels on states its own plan
    never visited, docs/lift_baseline.md). Same reach, grip and lift geometry:

    * the hand at the grasp pose (within :data:`MARKOV_AT_POSE` m and
      :data:`REACHED_ANGLE`), the object touched within :data:`MARKOV_TOUCH_ALONG` m of it,
      or gripped (the grip's fingers in contact): **close** (hold the pose, grip) until
      the forces the hand applies carry :data:`MARKOV_LIFT_LOAD_MARGIN` weights to spare
      (``mechanics.load_margin``, the quality that predicts the lift: docs/metric_validity.md),
      then **lift** (rise at :data:`LIFT_SPEED` until ``lift_height + LIFT_MARGIN`` above the
      resting pose, the palm's orientation kept);
    * else, on the approach line (lateral error below :data:`MARKOV_ON_LINE` m, angle
      below :data:`MARKOV_ON_LINE_ANGLE`) and not past the pose: **approach**;
    * else **pregrasp**.

    Rules per object kind (:data:`MARKOV_RULES`; the cylinder's are the ones its shipped
    baseline was cloned from, so they stay as they were):

    * ``ramp_steps``: the tendons rise toward the grip's tensions by at most T_max /
      ramp_steps per step, starting from the tensions *in the observation* (the previous
      command), and the lift waits until they have arrived. This is the state-driven
      form of the clocked reference's fixed close: the observation says how far the
      closing has come. The grip's latch (never relax a gripping tendon) also reads the
      observed tensions, so the teacher keeps no memory at all. None: the grip agent's
      tensions at once, its own latch, lift on the load margin alone.
    * ``keep_lifted_grip``: an object off the table (more than :data:`MARKOV_LIFTED_RISE`)
      that the hand still touches counts as gripped even with fewer fingers on it; without
      this a finger slipping off mid-lift sent the teacher back to pregrasp, opening the
      hand.
    * ``close_near_pose``: on the approach line within :data:`MARKOV_TOUCH_ALONG` of the
      pose: close, the wrist still moving on to the pose while the fingers close. The
      clocked reference closes after a timeout wherever the hand is; without this rule a
      hand stopped 2.4 cm short by the wrist's range approached for the rest of the
      episode.
    * ``funnel_approach``: reach through one continuous field instead of two phases: the
      goal is the grasp pose backed off along the approach line by :data:`PREGRASP_BACKOFF`
      times the hand's (clipped, normalised) distance from that line, at a speed limit
      that grows from :data:`APPROACH_SPEED` as it does. The two-phase rule switches its
      goal 9 cm at a threshold, so a clone a few mm off the line gets labels from either
      side of the switch (it oscillated between them); the funnel's labels change
      smoothly with the pose.
    """

    def __init__(self, env: gym.Env, close: bool = True, **grip: float) -> None:
        super().__init__(env, close, **grip)
        self.rules = MARKOV_RULES[self.env.agent_view.shape.kind]
        self._tension_obs = observation_slice(self.env.obs_layout, "tendon_tension")

    def reset(self, obs: np.ndarray | None = None, info: dict | None = None) -> None:
        super().reset(obs, info)
        # the resting height (observed too: the observation's rise above the resting pose)
        self.rest_z = (float(info["object_pose"][2]) if info and "object_pose" in info
                       else None)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        e = self.env
        view = e.agent_view
        rules = self.rules
        if self.rest_z is None:
            self.rest_z = float(features.object_pose(view.data, view.ids)[0][2])
        target, palm_rot, toward = self.grasp_pose()
        palm_pos, rot = features.palm_pose(view.data, view.ids)
        tendons = -np.ones(len(view.ids.actuators), dtype=np.float32)
        offset = target - palm_pos
        distance = float(np.linalg.norm(offset))
        along = float(offset @ toward)  # > 0: the hand is behind the grasp pose
        lateral = float(np.linalg.norm(offset - along * toward))
        angle = float(np.linalg.norm(_rotation_error(palm_rot, rot)))
        cs = features.hand_object_contacts(view.model, view.data, view.object_geom_mask,
                                           view.ids.geom_finger)
        rise = float(features.object_pose(view.data, view.ids)[0][2]) - self.rest_z
        on_line = lateral < MARKOV_ON_LINE and angle < MARKOV_ON_LINE_ANGLE
        at_pose = distance < MARKOV_AT_POSE and angle < REACHED_ANGLE
        gripping = (cs.fingers_in_contact(view.ids.n_fingers) >= self.grip.min_fingers
                    or (rules["keep_lifted_grip"] and cs.count > 0
                        and rise > MARKOV_LIFTED_RISE))
        touching_near = cs.count > 0 and distance < MARKOV_TOUCH_ALONG
        near_pose = (rules["close_near_pose"] and on_line
                     and distance < MARKOV_TOUCH_ALONG)
        if gripping or at_pose or touching_near or near_pose:
            arrived = True
            if self.close:
                tendons, arrived = self._grip_command(obs, gripping)
            weight = view.object.mass * view.model.opt.gravity
            margin = (applied_margins(cs.as_grasp(features.object_com(view.data, view.ids)),
                                      cs.forces, np.r_[weight, np.zeros(3)],
                                      backend="reference")[0]
                      if cs.count else -1.0)
            top = e.config.lift_height + LIFT_MARGIN
            # once the object is off the table the grip has closed: keep rising while the
            # tensions follow the grip's changing targets
            closed = arrived or rise > MARKOV_LIFTED_RISE
            if gripping and margin >= MARKOV_LIFT_LOAD_MARGIN and closed and rise < top:
                self.phase = "lift"
                # the resolved-rate step removes POSE_GAIN of the error: this error moves the
                # hand up at LIFT_SPEED
                goal = palm_pos + np.array([0.0, 0.0, LIFT_SPEED * e.dt / POSE_GAIN])
            else:
                self.phase = "close" if rise < top else "lift"
                # gripping: the object moves with the hand, so hold the hand where it is
                goal = palm_pos if gripping else target
            a, _, _ = self.wrist_action(goal, rot)
        elif rules["funnel_approach"]:
            # back off along the approach line in proportion to how far the hand is off it:
            # a continuous field (the hand's pose -> command), where the two-phase rule below
            # switches its goal 9 cm along the line at a threshold
            off_line = max((lateral - FUNNEL_FREE_POS) / (MARKOV_ON_LINE - FUNNEL_FREE_POS),
                           (angle - FUNNEL_FREE_ANGLE) / (MARKOV_ON_LINE_ANGLE - FUNNEL_FREE_ANGLE))
            w = min(max(off_line, 0.0), 1.0)
            self.phase = "approach" if w < 1.0 else "pregrasp"
            speed = APPROACH_SPEED / (1.0 - w) if w < 1.0 else math.inf
            a, _, _ = self.wrist_action(target - w * PREGRASP_BACKOFF * toward, palm_rot, speed)
        elif on_line and along > -MARKOV_AT_POSE:
            self.phase = "approach"
            a, _, _ = self.wrist_action(target, palm_rot, APPROACH_SPEED)
        else:
            self.phase = "pregrasp"
            a, _, _ = self.wrist_action(target - PREGRASP_BACKOFF * toward, palm_rot)
        return np.r_[a, tendons].astype(np.float32)

    def _grip_command(self, obs: np.ndarray, gripping: bool) -> tuple[np.ndarray, bool]:
        """Tendon commands of the grip and whether the tensions have arrived at the grip's
        (always, without a ramp)."""
        steps = self.rules["ramp_steps"]
        if steps is None:
            return self.grip.predict(obs), True
        t_max = self.grip.t_max
        previous = np.asarray(obs[self._tension_obs], dtype=float) * t_max
        wanted = self.grip.tensions()
        if gripping:
            wanted = np.maximum(wanted, previous)
        if self.grip.fragile:
            wanted = self.grip.under_crush_cap(wanted)
        rate = t_max / steps
        gap = wanted - previous
        t = np.clip(previous + np.clip(gap, -rate, rate), 0.0, t_max)
        arrived = bool(np.all(np.abs(gap) <= rate * (1.0 + 1e-6)))
        return (2.0 * t / t_max - 1.0).astype(np.float32), arrived


#: The Markov teacher's thresholds: at the grasp pose within this (m); on the approach line
#: within this lateral error (m); lift once the applied forces carry this many weights to
#: spare (``load_margin``).
MARKOV_AT_POSE = 0.006
MARKOV_ON_LINE = 0.015
MARKOV_ON_LINE_ANGLE = 0.15
#: A touch closes the hand once it is within this distance (m) of the grasp pose (a finger
#: or the palm meets the object before the pose is reached; the closing fingers then push
#: it off the approach line, and aborting there knocked pyramids over: 12 -> 14 of 20).
MARKOV_TOUCH_ALONG = 0.03
MARKOV_LIFT_LOAD_MARGIN = 1.0
#: The funnel approach: no back-off within this lateral error (m) and angle (rad) of the
#: approach line, the full :data:`PREGRASP_BACKOFF` at :data:`MARKOV_ON_LINE` /
#: :data:`MARKOV_ON_LINE_ANGLE`, linear between.
FUNNEL_FREE_POS = 0.003
FUNNEL_FREE_ANGLE = 0.05
#: An object this far (m) above its resting pose is off the table (the env's lift-off is
#: higher; this only tells the teacher that the grip, not the table, carries it).
MARKOV_LIFTED_RISE = 0.005
#: Rules per object kind (see :class:`MarkovLiftAgent`). The pyramid's, from exploratory
#: 24-episode probes on the demonstration seeds 2e11 + i (docs/lift_baseline.md): cylinder rules
#: 11 / 24; a 15-step ramp 18 / 24; keeping the lifted grip as well: no ramp 20 / 24, 15 steps
#: 20 / 24, 10 steps 22 / 24; all rules with the funnel: 191 / 200 demonstration episodes
#: (eval.collect), 93.0 % of 200 held-out ones.
MARKOV_RULES: dict[str, dict[str, Any]] = {
    "cylinder": {"ramp_steps": None, "keep_lifted_grip": False, "close_near_pose": False,
                 "funnel_approach": False},
    "pyramid": {"ramp_steps": 10, "keep_lifted_grip": True, "close_near_pose": True,
                "funnel_approach": True},
}


def _roll_quat(angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the world x axis (the mounted palm's finger axis)."""
    return np.array([math.cos(0.5 * angle), math.sin(0.5 * angle), 0.0, 0.0])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mulQuat(q, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return q


class FrozenWristAgent:
    """Wrist still (commands 0) and every tendon at one constant command ``tendon``."""

    def __init__(self, env: gym.Env, tendon: float = 0.0) -> None:
        _lift_env(env)  # the first commands are the wrist's only in the lift tasks
        if not -1.0 <= tendon <= 1.0:
            raise ValueError(f"tendon must be in [-1, 1], got {tendon!r}")
        self.action = np.zeros(env.action_space.shape, dtype=np.float32)
        self.action[WRIST_COMMANDS:] = tendon

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self.action.copy()


def make_scripted_lift(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                       **kwargs: Any) -> ScriptedLiftAgent:
    return ScriptedLiftAgent(env, **kwargs)


def make_no_close(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                  **kwargs: Any) -> ScriptedLiftAgent:
    return ScriptedLiftAgent(env, close=False)


def make_frozen(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                tendon: float = 0.0, **kwargs: Any) -> FrozenWristAgent:
    return FrozenWristAgent(env, tendon=tendon)


register_agent("scripted_lift", make_scripted_lift,
               description="privileged lift: Jacobian reach, mechanics grip, lift, hold")
def make_markov_lift(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                     **kwargs: Any) -> MarkovLiftAgent:
    return MarkovLiftAgent(env, **kwargs)


register_agent("scripted_lift_markov", make_markov_lift,
               description="the scripted lift with its phase read from the state each step "
                           "(a teacher for DAgger)")
register_agent("lift_no_close", make_no_close,
               description="the scripted lift's reach and lift, fingers never closing")
register_agent("lift_frozen", make_frozen,
               description="wrist still, every tendon at one constant command (default 0)")
