"""Gymnasium lift environments: reach an object resting on a table, grasp it, lift it, hold it.

Composed like the hold tasks (``envs.grasp``) from one-job modules: validated arguments
(``lift_config``), the compiled table scene and its writes (``lift_scene``: the hand on its
wrist, ``hand.wrist``), MuJoCo reads (``features``), the grasp mechanics on the
hand-object contacts only (``grasp_mechanics``: table contacts are not hand contacts, so
the table's support never enters epsilon, the grip LP, the statics or the wrench residual),
the reward terms (``lift_rewards`` on top of ``rewards``), the outcome (``lift_success``),
the observation (``lift_observation``) and the info contract (``lift_info``). One step reads
top to bottom in :meth:`LiftEnv.step`.

The class docstrings are the specification, rendered by ``lift_spec_doc`` from those
modules' definitions; ``tests/test_lift_env.py`` checks them against the spaces.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from grasp_env.envs import features as F
from grasp_env.envs import lift_rewards as LR
from grasp_env.envs import rewards as R
from grasp_env.envs.actions import as_action_array, non_finite_error
from grasp_env.envs.config import RENDER_MODES
from grasp_env.envs.fragility import CrushMonitor, crush_limit
from grasp_env.envs.grasp_mechanics import (
    NO_CONTACT_FORCES,
    AppliedMetrics,
    GraspMechanics,
    GraspMetrics,
)
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.envs.kernels import lift_action
from grasp_env.envs.lift_config import LiftConfig
from grasp_env.envs.lift_observation import LiftObservationBuilder
from grasp_env.envs.lift_scene import LiftScene, WristIds
from grasp_env.envs.lift_spec_doc import render_lift_doc
from grasp_env.envs.lift_success import LiftOutcome, LiftTracker
from grasp_env.envs.liftability import GRAVITY
from grasp_env.envs.rendering import RendersScene, SceneRenderer
from grasp_env.envs.view import AgentView
from grasp_env.hand.scene import grasp_centre_palm
from grasp_env.hand.wrist import MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, WRIST_JOINTS
from grasp_env.shapes import Cylinder, ObjectShape, Pyramid, SceneObject

__all__ = ["LiftCylinderEnv", "LiftEnv", "LiftPyramidEnv", "WRIST_COMMANDS"]

#: Number of wrist commands at the front of the action.
WRIST_COMMANDS = len(WRIST_JOINTS)

_NO_LIFT = LiftOutcome(rise=0.0, lifted=False, at_height=False, dropped=False, success=False)


class LiftEnv(RendersScene, gym.Env):
    """Lift task on any :class:`~grasp_env.shapes.ObjectShape`; the registered tasks are
    :class:`LiftCylinderEnv` and :class:`LiftPyramidEnv` (their docstrings are the spec)."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 25}

    def __init__(self, shape: ObjectShape, **kwargs: Any) -> None:
        self.config = cfg = LiftConfig.from_kwargs(shape, kwargs)
        self.weights = dict(cfg.weights)
        self.params = cfg.hand
        self.frame_skip = cfg.frame_skip
        self.render_mode = cfg.render_mode
        self.scene = LiftScene(cfg.hand, shape, cfg.object_condim, cfg.torsion)
        self.model, self.data, self.ids = self.scene.model, self.scene.data, self.scene.ids
        m, ids = self.model, self.ids
        self._t_max = self.scene.t_max
        self._t_max_sum = float(self._t_max.sum())
        self._gravity = m.opt.gravity.copy()
        if not np.allclose(self._gravity, [0.0, 0.0, -GRAVITY]):
            raise ValueError(f"the table scene's gravity must be (0, 0, -{GRAVITY}), got "
                             f"{self._gravity}")
        self._mechanics = GraspMechanics(m, ids.tendons, ids.hand_dof, ids.hand_qpos)
        self.dt = float(m.opt.timestep) * self.frame_skip
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self.dt)))
        self._tracker = LiftTracker(cfg.lift_height, cfg.lift_off_height, cfg.drop_distance,
                                    int(round(cfg.hold_time / self.dt)))
        self._crush = CrushMonitor(cfg.fragility.window)
        self._horizon = cfg.max_episode_steps_hint
        w = self.scene.wrist
        self._obs = LiftObservationBuilder(ids, w.qpos, w.dof)
        self.obs_layout = self._obs.layout
        self.observation_space = self._obs.space
        self.action_space = gym.spaces.Box(
            -1.0, 1.0, (WRIST_COMMANDS + len(ids.actuators),), np.float32)
        #: largest change of each wrist target per env step (m, rad): the speed limits x dt
        speeds = np.r_[np.full(3, MAX_LINEAR_SPEED), np.full(3, MAX_ANGULAR_SPEED)]
        self.wrist_step = speeds * self.dt
        self.wrist_step.flags.writeable = False
        self._wrist_lo = np.ascontiguousarray(w.ranges[:, 0])
        self._wrist_hi = np.ascontiguousarray(w.ranges[:, 1])
        self._renderer = None if self.render_mode is None else SceneRenderer(
            m, self.render_mode, cfg.camera, cfg.width, cfg.height, self.scene.writer.mesh)
        self.obj: SceneObject | None = None
        self._obj_dims = np.zeros(2)
        self._step = 0
        self._tension = np.zeros(len(ids.actuators))
        self._target = np.zeros(WRIST_COMMANDS)
        self._outcome = _NO_LIFT

    # ------------------------------------------------------------------ public views
    @property
    def object_ranges(self) -> dict[str, object]:
        """The resolved sampling ranges (defaults scaled to this hand), by argument name."""
        return self.config.ranges.describe()

    @property
    def agent_view(self) -> AgentView:
        """What privileged agents may read: MuJoCo state, ids, T_max, the true object."""
        return AgentView(self.model, self.data, self.ids, self.config.shape, self._t_max,
                         self.obj)

    @property
    def wrist(self) -> WristIds:
        """The wrist's ids and joint ranges (read-only)."""
        return self.scene.wrist

    @property
    def wrist_target(self) -> np.ndarray:
        """The wrist servo targets now (m, rad; a copy)."""
        return self._target.copy()

    @property
    def crush_limit(self) -> float:
        """This episode's crush limit on ``info["grip_force"]``, N (inf: objects never crush)."""
        return self._crush.limit

    @property
    def time_horizon(self) -> int:
        """Steps the ``time`` observation counts to 1 over (the episode's step limit)."""
        return self._horizon

    def set_time_horizon(self, steps: int) -> None:
        """Set the ``time`` observation's horizon (``gymnasium.make`` does it from the
        TimeLimit, see ``envs.horizon``)."""
        from grasp_env.envs.arguments import integer

        self._horizon = integer(steps, "max_episode_steps", 1, 10**9)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        cfg, rng = self.config, self.np_random
        obj = cfg.ranges.sample(rng)
        self.obj = obj
        shape = obj.shape
        self._obj_dims = np.array([shape.size, shape.height])
        self.scene.load_object(obj)
        xy = rng.uniform(-cfg.position_range, cfg.position_range, 2)
        yaw = float(rng.uniform(-cfg.yaw_range, cfg.yaw_range))
        start = np.zeros(WRIST_COMMANDS)
        start[:3] = rng.uniform(-cfg.hand_position_jitter, cfg.hand_position_jitter, 3)
        start[3] = rng.uniform(-cfg.hand_yaw_jitter, cfg.hand_yaw_jitter)
        self.scene.place(shape, xy, yaw, start)
        self._target = start
        pos, quat = F.object_pose(self.data, self.ids)
        self._tracker.start(pos)
        self._outcome = _NO_LIFT
        self._step = 0
        self._weight_force = obj.mass * self._gravity
        self._length = shape.half_extent
        self._grasp_centre = grasp_centre_palm(self.params, shape)
        self._grasp = self._mechanics.reset()
        self._tension = np.zeros(len(self.ids.actuators))
        weight = obj.mass * GRAVITY
        limit = crush_limit(cfg.fragility, obj.material, weight, obj.mu, shape.side_face_tilt)
        self._crush.start(limit)
        info = {"object": obj.info(), "object_pose": np.r_[pos, quat], "sim_unstable": False,
                "is_success": False, "crush_limit": limit}
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.obj is None:
            raise RuntimeError("call reset() before step()")
        self._target, tension = self._commands(action)
        m, d, ids, obj = self.model, self.data, self.ids, self.obj
        self._tension = tension
        self.scene.command(tension, self._target)
        before = F.warning_counts(d)
        mujoco.mj_step(m, d, nstep=self.frame_skip)
        self._step += 1
        if F.sim_is_unstable(d, before):
            return self._unstable_step()

        contacts = F.hand_object_contacts(m, d, ids.object_geom_mask, ids.geom_finger)
        shape = obj.shape
        summary = F.contact_summary(d, ids, contacts, obj.mass, self._gravity, self._length,
                                    shape.half_width, 0.5 * shape.height)
        com = F.object_com(d, ids)
        grasp = self._mechanics.evaluate(d, contacts, com, summary.p_local, summary.n_local,
                                         self._weight_force, self._length)
        forces = self._mechanics.applied(contacts, com, self._weight_force)
        pos, _ = F.object_pose(d, ids)
        palm_pos, palm_rot = F.palm_pose(d, ids)
        outcome = self._tracker.update(pos, (pos - palm_pos) @ palm_rot)
        grip_force, crushed = self._crush.update(float(contacts.normal_forces.sum()))
        if crushed:
            self._tracker.fail()
            outcome = LiftOutcome(outcome.rise, outcome.lifted, False, outcome.dropped, False)
        self._outcome = outcome
        failed = outcome.dropped or crushed
        gap = palm_pos + palm_rot @ self._grasp_centre - pos
        applied = float(tension.sum())
        terms = LR.lift_reward_terms(
            reach_distance=float(np.sqrt(gap @ gap)), rise=outcome.rise,
            lift_height=self.config.lift_height, lifted=outcome.lifted,
            at_height=outcome.at_height, tip_gaps=summary.tip_gaps,
            fingers_in_contact=summary.fingers_in_contact, n_fingers=ids.n_fingers,
            epsilon=grasp.epsilon, force_closure=grasp.force_closure,
            residual=summary.residual, failed=failed, applied_tension=applied,
            tension_needed=grasp.tension_needed, max_tension=self._t_max_sum,
            load_margin=forces.load_margin)
        scaled = R.scale_terms(terms, self.weights, LR.LIFT_TERMS)
        reward = float(sum(scaled.values()))
        table = F.geom_object_contacts(d, self.scene.wrist.table_geom, ids.object_geom_mask)
        info = self._step_info(contacts.count, summary.residual, summary.fingers_in_contact,
                               grasp, forces, outcome, applied, scaled, grip_force, crushed,
                               table)
        obs = self._observation()
        if self.render_mode == "human":
            self.render()
        return obs, reward, failed, False, info

    def _commands(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Action in [-1, 1]^(6 + 16) (clipped) -> the new wrist target (moved by at most
        ``wrist_step``, within the joint ranges) and tendon tensions in [0, T_max] (N)."""
        a = as_action_array(action, self.action_space.shape)
        # the compiled twin of the envs.actions reference (tested equal):
        # a = checked_action(a); clip(target + a[:6] * wrist_step, lo, hi),
        # command_to_tension(a[6:], T_max)
        bad, target, tension = lift_action(a, WRIST_COMMANDS, self._target, self.wrist_step,
                                           self._wrist_lo, self._wrist_hi, self._t_max)
        if bad:
            raise non_finite_error(a)
        return target, tension

    def _step_info(self, contact_count: int, residual: float, fingers_in_contact: int,
                   grasp: GraspMetrics, forces: AppliedMetrics, outcome: LiftOutcome,
                   applied: float, scaled: dict[str, float], grip_force: float,
                   crushed: bool, table_contacts: int,
                   sim_unstable: bool = False) -> dict[str, Any]:
        """The step's ``info`` (keys and meanings: ``envs.lift_info.LIFT_STEP_INFO``)."""
        info: dict[str, Any] = {
            "epsilon": grasp.epsilon,
            "force_closure": grasp.force_closure,
            "wrench_residual": residual,
            "contact_count": contact_count,
            "fingers_in_contact": int(fingers_in_contact),
            "min_grip_force": grasp.min_grip_force,
            "grip_feasible": grasp.grip_feasible,
            "tendon_tension": applied,
            "tension_needed": grasp.tension_needed,
            "load_margin": forces.load_margin,
            "friction_margin": forces.friction_margin,
            "is_success": outcome.success,
            "sim_unstable": sim_unstable,
            "grip_force": grip_force,
            "crushed": crushed,
            "object_rise": outcome.rise,
            "lifted": outcome.lifted,
            "dropped": outcome.dropped,
            "table_contact_count": table_contacts,
        }
        for k, v in scaled.items():
            info[REWARD_PREFIX + k] = v
        return info

    def _unstable_step(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The physics blew up: a finite state, no grasp, every reward term 0, truncate."""
        self.scene.reset_to_finite_state()
        self._outcome = _NO_LIFT
        info = self._step_info(0, 0.0, 0, GraspMetrics(), NO_CONTACT_FORCES, _NO_LIFT,
                               float(self._tension.sum()), dict.fromkeys(LR.LIFT_TERMS, 0.0),
                               0.0, False, 0, sim_unstable=True)
        return self._observation(), 0.0, False, True, info

    def _observation(self) -> np.ndarray:
        o = self._outcome
        return self._obs.build(self.data, self.ids, self._tension / self._t_max,
                               1.0 if o.lifted else 0.0, self._step / self._horizon,
                               self._obj_dims, self._target, o.rise)


class LiftCylinderEnv(LiftEnv):
    __doc__ = render_lift_doc(Cylinder(), "LiftCylinder-v0")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(Cylinder(radius=0.03, height=0.10), **kwargs)


class LiftPyramidEnv(LiftEnv):
    __doc__ = render_lift_doc(Pyramid(apex_up=True), "LiftPyramid-v0")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(Pyramid(base=0.06, height=0.08, apex_up=True), **kwargs)
