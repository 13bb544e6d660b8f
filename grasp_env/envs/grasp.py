"""Gymnasium grasp environments: hold a cylinder or a pyramid against gravity.

The env composes the pieces and holds only the task: validated arguments (``config``), the
compiled scene and its writes (``scene``), where the object starts (``placement``), MuJoCo
state read as features (``features``), the grasp mechanics (``grasp_mechanics``), the reward
formulas (``rewards``), the outcome (``success``), the observation (``observation``) and the
info contract (``info``). One step reads top to bottom in :meth:`GraspEnv.step`:
action -> tendon tensions -> MuJoCo -> contacts -> mechanics -> reward terms -> info.

The class docstrings are the specification, rendered from those modules' definitions by
``spec_doc``; ``tests/test_env_spec.py`` checks them against the spaces.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from grasp_env.envs import features as F
from grasp_env.envs import rewards as R
from grasp_env.envs.actions import as_action_array, non_finite_error
from grasp_env.envs.config import RENDER_MODES, TaskConfig
from grasp_env.envs.disturbance import NO_PULSES, draw_schedule
from grasp_env.envs.fragility import CrushMonitor, crush_limit
from grasp_env.envs.grasp_mechanics import (
    NO_CONTACT_FORCES,
    AppliedMetrics,
    GraspMechanics,
    GraspMetrics,
)
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.envs.kernels import action_tensions
from grasp_env.envs.observation import ObservationBuilder
from grasp_env.envs.placement import start_pose
from grasp_env.envs.rendering import RendersScene, SceneRenderer
from grasp_env.envs.scene import GraspScene
from grasp_env.envs.spec_doc import render_doc
from grasp_env.envs.success import HoldTracker, Outcome
from grasp_env.envs.view import AgentView
from grasp_env.shapes import Cylinder, ObjectShape, Pyramid, SceneObject

__all__ = ["GraspEnv", "GraspCylinderEnv", "GraspPyramidEnv"]


_NO_OUTCOME = Outcome(held_now=False, dropped=False, success=False)
_NO_PUSH = np.zeros(6)
_NO_PUSH.flags.writeable = False


class GraspEnv(RendersScene, gym.Env):
    """Grasp task on any :class:`~grasp_env.shapes.ObjectShape`; the registered tasks are
    :class:`GraspCylinderEnv` and :class:`GraspPyramidEnv` (their docstrings are the spec)."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 25}

    def __init__(self, shape: ObjectShape, **kwargs: Any) -> None:
        self.config = cfg = TaskConfig.from_kwargs(shape, kwargs)
        self.weights = dict(cfg.weights)
        self.params = cfg.hand
        self.frame_skip = cfg.frame_skip
        self.render_mode = cfg.render_mode
        self.camera, self.width, self.height = cfg.camera, cfg.width, cfg.height

        self.scene = GraspScene(cfg.hand, shape, cfg.object_condim, cfg.torsion)
        self.model, self.data, self.ids = self.scene.model, self.scene.data, self.scene.ids
        m, ids = self.model, self.ids
        self._t_max = self.scene.t_max
        self._t_max_sum = float(self._t_max.sum())
        m.opt.timestep = cfg.timestep
        self._gravity = m.opt.gravity.copy()
        self._mechanics = GraspMechanics(m, ids.tendons, ids.hand_dof, ids.hand_qpos)
        self.dt = float(m.opt.timestep) * self.frame_skip
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self.dt)))
        self._settle_steps = int(round(cfg.settle_time / self.dt))
        hold_steps = self._settle_steps + int(round(cfg.hold_delay / self.dt))
        self._tracker = HoldTracker(cfg.drop_distance, cfg.success_distance,
                                    cfg.success_angle, hold_steps, cfg.upright_angle)
        self._crush = CrushMonitor(cfg.fragility.window)
        self._pulses = NO_PULSES
        self._horizon = cfg.max_episode_steps_hint
        self._obs = ObservationBuilder(ids, cfg.observe_object)
        self._props = np.zeros(3)
        self.obs_layout = self._obs.layout
        self.observation_space = self._obs.space
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(ids.actuators),), np.float32)
        self._renderer = None if self.render_mode is None else SceneRenderer(
            m, self.render_mode, self.camera, self.width, self.height, self.scene.writer.mesh)
        self.obj: SceneObject | None = None
        self._obj_dims = np.zeros(2)
        self._step = 0
        self._released = False
        self._tension = np.zeros(len(ids.actuators))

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
        d, ids, cfg = self.data, self.ids, self.config
        obj = cfg.ranges.sample(self.np_random)
        self.obj = obj
        shape = obj.shape
        self._obj_dims = np.array([shape.size, shape.height])
        self.scene.load_object(obj)
        palm_pos, palm_rot = F.palm_pose(d, ids)
        pos, quat = start_pose(self.params, shape, palm_pos, palm_rot, self.np_random,
                               cfg.position_jitter, cfg.yaw_jitter)
        self.scene.place_object(shape, pos, quat)
        self._clear_initial_contacts(shape)
        start, start_quat = F.object_pose(d, ids)
        self._tracker.start(start, start_quat)
        self._step = 0
        self._released = self._settle_steps == 0
        if self._released:
            self._release()
        self._weight_force = obj.mass * self._gravity
        self._length = shape.half_extent
        self._half_width = shape.half_width
        self._grasp = self._mechanics.reset()
        self._tension = np.zeros(len(ids.actuators))
        # v1 options draw last, and only when on, so v0's random stream is untouched
        weight = obj.mass * float(np.linalg.norm(self._gravity))
        self._pulses = draw_schedule(cfg.disturbance, self.np_random,
                                     self._tracker.hold_step + 1, self._horizon, self.dt,
                                     weight, self._length)
        limit = crush_limit(cfg.fragility, obj.material, weight, obj.mu, shape.side_face_tilt)
        self._crush.start(limit)
        self._props = np.array([weight, obj.mu, limit if np.isfinite(limit) else 0.0])
        obs = self._observation()
        info = {"object": obj.info(), "sim_unstable": False, "is_success": False,
                "crush_limit": limit}
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _clear_initial_contacts(self, shape: ObjectShape, tries: int = 8) -> None:
        """Move the object out of any hand geom it was placed into (the largest objects can
        touch the resting thumb, ~1 % of resets): along the deepest contact's normal by its
        depth + 0.5 mm, until no hand contact is left (the support moves with it)."""
        m, d, ids = self.model, self.data, self.ids
        for _ in range(tries):
            if F.hand_object_contacts(m, d, ids.object_geom_mask, ids.geom_finger).count == 0:
                return
            deepest = F.deepest_hand_contact(d, ids)
            assert deepest is not None
            dist, normal = deepest  # the normal points into the object
            self.scene.shift_object(shape, (0.0005 - dist) * normal)

    def _release(self) -> None:
        self.scene.release()
        self._released = True
        pos, quat = F.object_pose(self.data, self.ids)
        self._tracker.set_hold_pose(pos, quat)

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.obj is None:
            raise RuntimeError("call reset() before step()")
        tension = self._tensions(action)
        m, d, ids, obj = self.model, self.data, self.ids, self.obj
        if not self._released and self._step >= self._settle_steps:
            self._release()
        self.scene.command(tension)
        self._tension = tension
        push = _NO_PUSH
        if self._pulses is not NO_PULSES:
            push = self._pulses.at(self._step + 1)
            self.scene.push_object(push)
        before = F.warning_counts(d)
        mujoco.mj_step(m, d, nstep=self.frame_skip)
        self._step += 1
        if F.sim_is_unstable(d, before):
            return self._unstable_step()

        contacts = F.hand_object_contacts(m, d, ids.object_geom_mask, ids.geom_finger)
        summary = F.contact_summary(d, ids, contacts, obj.mass, self._gravity, self._length,
                                    self._half_width, 0.5 * obj.shape.height)
        com = F.object_com(d, ids)
        grasp = self._mechanics.evaluate(d, contacts, com, summary.p_local, summary.n_local,
                                         self._weight_force, self._length)
        forces = self._mechanics.applied(contacts, com, self._weight_force)
        pos, quat = F.object_pose(d, ids)
        outcome = self._tracker.update(self._step, self._released, pos, quat)
        grip_force, crushed = self._crush.update(float(contacts.normal_forces.sum()))
        if crushed:
            self._tracker.fail()
            outcome = Outcome(held_now=False, dropped=outcome.dropped, success=False)
        failed = outcome.dropped or crushed
        applied = float(tension.sum())
        terms = R.reward_terms(
            tip_gaps=summary.tip_gaps, fingers_in_contact=summary.fingers_in_contact,
            n_fingers=ids.n_fingers, epsilon=grasp.epsilon, force_closure=grasp.force_closure,
            residual=summary.residual, released=self._released, held_now=outcome.held_now,
            dropped=failed, applied_tension=applied,
            tension_needed=grasp.tension_needed, max_tension=self._t_max_sum,
            load_margin=forces.load_margin,
            succeeded_at_end=outcome.success and self._step >= self._horizon)
        scaled = R.scale_terms(terms, self.weights)
        reward = float(sum(scaled.values()))
        info = self._step_info(contacts.count, summary.residual, summary.fingers_in_contact,
                               grasp, forces, outcome, applied, scaled, push, grip_force,
                               crushed)

        obs = self._observation()
        if self.render_mode == "human":
            self.render()
        return obs, reward, failed, False, info

    def _tensions(self, action: np.ndarray) -> np.ndarray:
        """Action in [-1, 1]^16 (clipped) -> tendon tensions in [0, T_max] (N)."""
        a = as_action_array(action, self.action_space.shape)
        # the compiled twin of envs.actions.command_to_tension(checked_action(...)) (tested equal)
        bad, tension = action_tensions(a, self._t_max)
        if bad:
            raise non_finite_error(a)
        return tension

    def _step_info(self, contact_count: int, residual: float, fingers_in_contact: int,
                   grasp: GraspMetrics, forces: AppliedMetrics, outcome: Outcome,
                   applied: float, scaled: dict[str, float], push: np.ndarray,
                   grip_force: float, crushed: bool,
                   sim_unstable: bool = False) -> dict[str, Any]:
        """The step's ``info`` (keys and meanings: ``envs.info.STEP_INFO``)."""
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
            "released": self._released,
            "sim_unstable": sim_unstable,
            "disturbance_force": push[:3].copy(),
            "disturbance_torque": push[3:].copy(),
            "grip_force": grip_force,
            "crushed": crushed,
        }
        for k, v in scaled.items():
            info[REWARD_PREFIX + k] = v
        return info

    def _unstable_step(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The physics blew up: a finite state, no grasp, every reward term 0, truncate."""
        self.scene.reset_to_finite_state()
        info = self._step_info(0, 0.0, 0, GraspMetrics(), NO_CONTACT_FORCES, _NO_OUTCOME,
                               float(self._tension.sum()), dict.fromkeys(R.REWARD_TERMS, 0.0),
                               _NO_PUSH, 0.0, False, sim_unstable=True)
        return self._observation(), 0.0, False, True, info

    def _observation(self) -> np.ndarray:
        return self._obs.build(self.data, self.ids, self._tension / self._t_max,
                               1.0 if self._released else 0.0, self._step / self._horizon,
                               self._obj_dims, self._props)


class GraspCylinderEnv(GraspEnv):
    __doc__ = render_doc(Cylinder(), "GraspCylinder-v0")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(Cylinder(radius=0.03, height=0.10), **kwargs)


class GraspPyramidEnv(GraspEnv):
    __doc__ = render_doc(Pyramid(apex_up=False), "GraspPyramid-v0")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(Pyramid(base=0.06, height=0.08, apex_up=False), **kwargs)
