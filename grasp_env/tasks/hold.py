"""The hold task: grasp an object held out in front of the palm and hold it against gravity.

The hand is fixed with its palm vertical; the object starts supported inside the grasp region,
weightless and damped (the settle phase); after ``settle_time`` the support is released and
the hand must hold the object by friction. Everything the task adds to the engine is here,
once: its arguments (:data:`HOLD_ARGUMENTS`, validated into :class:`HoldConfig`), its scene
writes (the support column, the settle damper, the release, the disturbance pulses), its
observation block (``object_props``), its reward table (:data:`TERMS`, formulas in
:func:`reward_terms`), its outcome (``tasks.hold_outcome``) and its info keys
(:data:`STEP_INFO`). The docstring spec is rendered by ``tasks.hold_doc``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from grasp_env import MAX_EPISODE_STEPS, constants
from grasp_env.envs import arguments, config, features
from grasp_env.envs.config import Argument, EngineConfig
from grasp_env.envs.disturbance import LOW_FRACTION, NO_PULSES, DisturbanceSpec, draw_schedule
from grasp_env.envs.info import ENGINE_RESET_INFO, ENGINE_STEP_INFO
from grasp_env.envs.placement import start_pose
from grasp_env.envs.scene import HandScene
from grasp_env.hand.scene import release_support
from grasp_env.shapes import ObjectShape, SceneObject
from grasp_env.tasks.base import StepReadings, Task
from grasp_env.tasks.hold_outcome import HoldTracker, Outcome
from grasp_env.tasks.rewards import (
    GRASP_TERMS,
    MARGIN_SCALE,
    grasp_terms,
    margin_term,
    success_term,
    term_table,
)

__all__ = ["ARGUMENTS", "DEFAULT_WEIGHTS", "DEFINITIONS", "HOLD_ARGUMENTS", "HoldConfig",
           "HoldTask", "OBJECT_PROPS", "RESET_INFO", "REWARD_TERMS", "SETTLE_DAMPING",
           "STEP_INFO", "STEP_INFO_KEYS", "TERMS", "reward_terms"]

#: Settle phase: the object is weightless and held by a viscous "hand-over" damper on its
#: free joint (N s/m for translation, N m s/rad for rotation), so closing fingers can
#: centre it but not knock it away. Both are removed at release.
SETTLE_DAMPING = (200.0, 2.0)

#: The hold task's own arguments (the engine's: ``envs.config``).
HOLD_ARGUMENTS: tuple[Argument, ...] = (
    Argument("settle_time", 0.2, "s before the support is released"),
    Argument("position_jitter", 0.003,
             f"+- m per axis at reset, <= {config.MAX_JITTER_HL:g} HL"),
    Argument("yaw_jitter", 0.2, "+- rad about the vertical at reset, <= pi"),
    Argument("success_distance", 0.01, "m from the hold pose"),
    Argument("success_angle", 0.25, "rad of axis tilt from the hold pose"),
    Argument("hold_delay", 0.32, "s after release before the hold pose is taken"),
    Argument("drop_distance", 0.05, "m from the start: the object left the grasp region"),
    Argument("upright_angle", None,
             "rad of axis tilt from the pose at reset allowed on every hold step (v1: 0.35)",
             "None: no bound (v0)"),
    Argument("disturbance_pulses", 0,
             f"wrench pulses on the object per episode during the hold, 0-{config.MAX_PULSES} "
             "(0 = none, v0; see Disturbances)"),
    Argument("disturbance_force", 1.0,
             f"largest pulse force, in object weights (each pulse U({LOW_FRACTION:g}, 1) x it)"),
    Argument("disturbance_torque", 0.5,
             f"largest pulse torque, in weight x L (each pulse U({LOW_FRACTION:g}, 1) x it)"),
    Argument("disturbance_duration", (0.08, 0.24), "(low, high) pulse duration, s"),
)
_OBSERVE_OBJECT = Argument(
    "observe_object", False, "True: append the object's weight, friction and crush limit to "
    "the observation (``object_props``, v1)")
#: Every argument but the size range and the reward weights, in documented order.
ARGUMENTS: tuple[Argument, ...] = config.engine_arguments(
    HOLD_ARGUMENTS, MAX_EPISODE_STEPS, after_crush=(_OBSERVE_OBJECT,))

#: Reward terms: name -> (default weight, one-line definition), in summation order.
TERMS: dict[str, tuple[float, str]] = {
    **GRASP_TERMS,
    "success": (0.0, "1 on the episode's last step (the time horizon) if it succeeded, else 0: "
                     "the sparse reward (off by default; the reward ablation's arm)"),
    "margin": (0.0, f"clip(load_margin / {MARGIN_SCALE:g}, -1, 1): spare friction of the applied "
                    "contact forces along the weight, in weights (-1 without contact force; "
                    "off by default; the reward redesign arm)"),
}
REWARD_TERMS, DEFAULT_WEIGHTS, DEFINITIONS = term_table(TERMS)

#: Keys of ``info`` on every step (the unstable-step path included), with their meaning.
STEP_INFO: dict[str, str] = {
    **ENGINE_STEP_INFO,
    "released": "True once the support is gone and gravity acts",
    "disturbance_force": ("(3,) external force on the object's com during this step, world, N "
                          "(zeros without disturbances)"),
    "disturbance_torque": ("(3,) external torque on the object during this step, world, N m "
                           "(zeros without disturbances)"),
}
STEP_INFO_KEYS: tuple[str, ...] = tuple(STEP_INFO)
#: Keys of ``info`` on ``reset`` beside ``object``.
RESET_INFO: dict[str, str] = dict(ENGINE_RESET_INFO)

#: The ``observe_object`` block (v1): weight m g (N), friction mu, crush limit (N).
OBJECT_PROPS: dict[str, int] = {"object_props": 3}
OBJECT_PROPS_DOC = ("known object (``observe_object=True``, v1): weight m g (N), friction "
                    "mu, crush limit (N of grip force, 0 when objects never crush)")

_NO_OUTCOME = Outcome(held_now=False, dropped=False, success=False)
_NO_PUSH = np.zeros(6)
_NO_PUSH.flags.writeable = False


def reward_terms(*, tip_gaps: np.ndarray, fingers_in_contact: int, n_fingers: int,
                 epsilon: float, force_closure: bool, residual: float, released: bool,
                 held_now: bool, dropped: bool, applied_tension: float,
                 tension_needed: float, max_tension: float, load_margin: float,
                 success: bool = False, last_step: bool = False) -> dict[str, float]:
    """The unscaled terms of one step (definitions in :data:`DEFINITIONS`).

    The shared grasp terms (``tasks.rewards.grasp_terms``, weight on the hand once
    ``released``, ``dropped``: failed on this step) plus ``success``
    (``tasks.rewards.success_term``: 1 on the ``last_step``, the episode's time horizon, if
    ``success``, its success flag now, is set) and ``margin`` (``load_margin``: the
    applied forces' spare friction along the weight, ``mechanics.applied.load_margin``).
    """
    terms = grasp_terms(
        tip_gaps=tip_gaps, fingers_in_contact=fingers_in_contact, n_fingers=n_fingers,
        epsilon=epsilon, force_closure=force_closure, residual=residual, loaded=released,
        held_now=held_now, failed=dropped, applied_tension=applied_tension,
        tension_needed=tension_needed, max_tension=max_tension)
    terms["success"] = success_term(success, last_step)
    terms["margin"] = margin_term(load_margin)
    return terms


@dataclass(frozen=True, kw_only=True)
class HoldConfig(EngineConfig):
    """Validated arguments of one hold task (see :data:`ARGUMENTS` for meanings)."""

    settle_time: float
    position_jitter: float
    yaw_jitter: float
    success_distance: float
    success_angle: float
    hold_delay: float
    drop_distance: float
    observe_object: bool
    upright_angle: float | None = None

    @classmethod
    def from_kwargs(cls, shape: ObjectShape, kwargs: Mapping[str, Any]) -> HoldConfig:
        """Validate ``kwargs`` (as given to ``gymnasium.make``) for a hold task on ``shape``."""
        args = config.parse_kwargs(shape, kwargs, ARGUMENTS, REWARD_TERMS)
        fields = config.engine_fields(shape, args, DEFAULT_WEIGHTS, config.DEFAULT_RANGES)
        hl = fields["hand"].hand_length
        real = arguments.real
        return cls(
            **fields,
            settle_time=real(args["settle_time"], "settle_time", 0.0, config.MAX_PHASE_TIME),
            position_jitter=real(args["position_jitter"], "position_jitter", 0.0,
                                 config.MAX_JITTER_HL * hl, why=" m for this hand"),
            yaw_jitter=real(args["yaw_jitter"], "yaw_jitter", 0.0, math.pi),
            success_distance=real(args["success_distance"], "success_distance", 0.0, 1.0,
                                  low_open=True),
            success_angle=real(args["success_angle"], "success_angle", 0.0, math.pi,
                               low_open=True),
            hold_delay=real(args["hold_delay"], "hold_delay", 0.0, config.MAX_PHASE_TIME),
            drop_distance=real(args["drop_distance"], "drop_distance", 0.0, 1.0,
                               low_open=True),
            observe_object=arguments.boolean(args["observe_object"], "observe_object"),
            upright_angle=config.optional_real(args["upright_angle"], "upright_angle", 0.0,
                                               math.pi),
            disturbance=_disturbance(args),
        )


def _disturbance(args: Mapping[str, Any]) -> DisturbanceSpec:
    return DisturbanceSpec(
        pulses=arguments.integer(args["disturbance_pulses"], "disturbance_pulses", 0,
                                 config.MAX_PULSES),
        force_scale=arguments.real(args["disturbance_force"], "disturbance_force", 0.0,
                                   config.MAX_PULSE_SCALE),
        torque_scale=arguments.real(args["disturbance_torque"], "disturbance_torque", 0.0,
                                    config.MAX_PULSE_SCALE),
        duration_range=arguments.real_pair(args["disturbance_duration"],
                                           "disturbance_duration", 0.0, config.MAX_PHASE_TIME),
    )


class HoldTask(Task):
    """Hold the object after the support is released (see the module docstring)."""

    config_type = HoldConfig
    config: HoldConfig
    arguments, terms = ARGUMENTS, TERMS
    step_info_doc, reset_info_doc = STEP_INFO, RESET_INFO

    def __init__(self, shape: ObjectShape, kwargs: Mapping[str, Any]) -> None:
        super().__init__(shape, kwargs)
        if self.config.observe_object:
            self.observation_extras = OBJECT_PROPS
        self.released = False
        self.pulses = NO_PULSES
        self._push = _NO_PUSH
        self._props = np.zeros(3)

    def bind(self, scene: HandScene, dt: float) -> None:
        super().bind(scene, dt)
        cfg, m = self.config, scene.model
        self.settle_steps = int(round(cfg.settle_time / dt))
        hold_steps = self.settle_steps + int(round(cfg.hold_delay / dt))
        self.tracker = HoldTracker(cfg.drop_distance, cfg.success_distance,
                                   cfg.success_angle, hold_steps, cfg.upright_angle)
        self._support_mocap = int(m.body(constants.SUPPORT_BODY).mocapid[0])
        self._support_half_z = float(m.geom_size[m.geom(constants.SUPPORT_GEOM).id, 2])

    # ------------------------------------------------------------------ reset
    def load_object(self, obj: SceneObject) -> None:
        """The object, weightless and damped for the settle phase; the data at rest."""
        scene = self.scene
        m, d, ids = scene.model, scene.data, scene.ids
        scene.write_object(obj)
        m.body_gravcomp[ids.object_body] = 1.0
        m.dof_damping[ids.object_dof:ids.object_dof + 3] = SETTLE_DAMPING[0]
        m.dof_damping[ids.object_dof + 3:ids.object_dof + 6] = SETTLE_DAMPING[1]
        scene.reset_data()
        mujoco.mj_kinematics(m, d)

    def place(self, obj: SceneObject, rng: np.random.Generator) -> None:
        """At the grasp-region centre, jittered (``envs.placement``), out of the hand."""
        cfg, d, ids = self.config, self.scene.data, self.scene.ids
        shape = obj.shape
        palm_pos, palm_rot = features.palm_pose(d, ids)
        pos, quat = start_pose(cfg.hand, shape, palm_pos, palm_rot, rng, cfg.position_jitter,
                               cfg.yaw_jitter)
        self._place_object(shape, pos, quat)
        self._clear_initial_contacts(shape)
        start, start_quat = features.object_pose(d, ids)
        self.tracker.start(start, start_quat)
        self.released = self.settle_steps == 0
        if self.released:
            self._release()

    def start(self, obj: SceneObject, weight: float, crush_limit: float, horizon: int,
              rng: np.random.Generator) -> None:
        """Draw the disturbance pulses (nothing when off, so v0's random stream holds); the
        ``object_props`` block."""
        self.pulses = draw_schedule(self.config.disturbance, rng, self.tracker.hold_step + 1,
                                    horizon, self.dt, weight, obj.shape.half_extent)
        self._push = _NO_PUSH
        self._props = np.array([weight, obj.mu,
                                crush_limit if np.isfinite(crush_limit) else 0.0])

    def episode_state(self) -> dict[str, Any]:
        pulses = None if self.pulses is NO_PULSES else self.pulses
        return {"released": self.released, "pulses": pulses, "push": self._push.copy(),
                "props": self._props.copy(), "tracker": self.tracker.episode_state()}

    def restore_episode(self, state: dict[str, Any]) -> None:
        """The tracker, the disturbance schedule and, once released, the release's model
        writes (the support is MuJoCo state: the mocap pose)."""
        self.tracker.restore_episode(state["tracker"])
        pulses = state["pulses"]
        self.pulses = NO_PULSES if pulses is None else pulses
        self._push = _NO_PUSH if pulses is None else np.array(state["push"])
        self._props = np.array(state["props"])
        self.released = bool(state["released"])
        if self.released:
            self._release_model()

    def _place_object(self, shape: ObjectShape, pos: np.ndarray, quat: np.ndarray) -> None:
        """Object at ``pos``/``quat`` (world); a shape that rests on the support gets the
        support column under it, others have it parked. Runs ``mj_forward``."""
        scene = self.scene
        m, d = scene.model, scene.data
        scene.set_object_pose(pos, quat)
        if shape.rests_on_support:
            top = pos[2] - 0.5 * shape.height
            d.mocap_pos[self._support_mocap] = [pos[0], pos[1], top - self._support_half_z]
        else:
            release_support(m, d)
        mujoco.mj_forward(m, d)

    def _clear_initial_contacts(self, shape: ObjectShape, tries: int = 8) -> None:
        """Move the object out of any hand geom it was placed into (the largest objects can
        touch the resting thumb, ~1 % of resets): along the deepest contact's normal by its
        depth + 0.5 mm, until no hand contact is left (the support moves with it)."""
        scene = self.scene
        m, d, ids = scene.model, scene.data, scene.ids
        for _ in range(tries):
            if features.hand_object_contacts(m, d, ids.object_geom_mask,
                                             ids.geom_finger).count == 0:
                return
            deepest = features.deepest_hand_contact(d, ids)
            assert deepest is not None
            dist, normal = deepest  # the normal points into the object
            shift = (0.0005 - dist) * normal
            d.qpos[ids.object_qpos:ids.object_qpos + 3] += shift
            if shape.rests_on_support:
                d.mocap_pos[self._support_mocap] += shift
            mujoco.mj_forward(m, d)

    def _release(self) -> None:
        """End of the settle phase: support, damper and gravity compensation removed; the
        hold is measured from here until the hold pose is taken."""
        scene = self.scene
        release_support(scene.model, scene.data)
        self._release_model()
        self.released = True
        pos, quat = features.object_pose(scene.data, scene.ids)
        self.tracker.set_hold_pose(pos, quat)

    def _release_model(self) -> None:
        """The release's writes to the model: no gravity compensation, no damper."""
        m, ids = self.scene.model, self.scene.ids
        m.body_gravcomp[ids.object_body] = 0.0
        m.dof_damping[ids.object_dof:ids.object_dof + 6] = 0.0

    # ------------------------------------------------------------------ step
    def before_physics(self, step: int) -> None:
        """Release at ``settle_time``; this step's disturbance wrench on the object's com."""
        if not self.released and step >= self.settle_steps:
            self._release()
        if self.pulses is not NO_PULSES:
            self._push = self.pulses.at(step + 1)
            self.scene.data.xfrc_applied[self.scene.ids.object_body] = self._push

    def outcome(self, step: int) -> Outcome:
        pos, quat = features.object_pose(self.scene.data, self.scene.ids)
        return self.tracker.update(step, self.released, pos, quat)

    def crushed(self, outcome: Outcome) -> Outcome:
        self.tracker.fail()
        return Outcome(held_now=False, dropped=outcome.dropped, success=False)

    def reward_terms(self, readings: StepReadings, outcome: Outcome) -> dict[str, float]:
        r, summary, grasp = readings, readings.contacts, readings.grasp
        return reward_terms(
            tip_gaps=summary.tip_gaps, fingers_in_contact=summary.fingers_in_contact,
            n_fingers=r.n_fingers, epsilon=grasp.epsilon, force_closure=grasp.force_closure,
            residual=summary.residual, released=self.released, held_now=outcome.held_now,
            dropped=r.failed, applied_tension=r.applied_tension,
            tension_needed=grasp.tension_needed, max_tension=r.max_tension,
            load_margin=r.forces.load_margin,
            success=outcome.success, last_step=r.step >= r.horizon)

    def add_step_info(self, info: dict[str, Any], outcome: Outcome, stable: bool) -> None:
        push = self._push if stable else _NO_PUSH
        info["released"] = self.released
        info["disturbance_force"] = push[:3].copy()
        info["disturbance_torque"] = push[3:].copy()

    def unstable(self) -> Outcome:
        return _NO_OUTCOME

    # ------------------------------------------------------------------ observation
    def phase(self) -> float:
        return 1.0 if self.released else 0.0

    def write_observation_extras(self, buf: np.ndarray, start: int) -> None:
        buf[start:start + 3] = self._props
