"""The lift tasks' configuration: every constructor argument, its default, its valid range.

Same conventions as the hold tasks (``envs.config``): :data:`LIFT_ARGUMENTS` holds each
default once and the docstring's Arguments section is rendered from it; errors name the
argument and the bad value; an unknown name lists the valid ones and suggests the nearest.
The hand size and the object ranges are checked by the hold tasks' own checks
(``config.hand_from_args``, ``config.ranges_from_args``, same limits and defaults), and
:class:`LiftConfig` adds the lift's rules: only objects the minimum-grip LP says can be
lifted are drawn (``envs.liftability``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasp_env import LIFT_EPISODE_STEPS
from grasp_env import constants as C
from grasp_env.envs import arguments as A
from grasp_env.envs import config as K
from grasp_env.envs import lift_rewards as LR
from grasp_env.envs.disturbance import DisturbanceSpec
from grasp_env.envs.fragility import FragilitySpec
from grasp_env.envs.liftability import is_liftable
from grasp_env.envs.objects import ObjectRanges
from grasp_env.hand.params import HandParams
from grasp_env.shapes import ObjectShape, SceneObject

__all__ = ["LIFT_ARGUMENTS", "LIFT_DEFAULT_RANGES", "LIFT_EPISODE_STEPS", "LiftConfig",
           "LiftRanges", "lift_argument_names"]

#: Object draws tried per reset before giving up (the ranges are checked at make, so this
#: only guards against pathological ranges).
MAX_DRAWS = 1000
#: Draws of the acceptance check at make (a fixed generator: ranges with no liftable object
#: raise there, not at some later reset).
CHECK_DRAWS = 256
#: Largest object position range and hand start jitter (m).
MAX_POSITION_RANGE = 0.1
MAX_HAND_JITTER = 0.05

#: Default object ranges of the lift tasks (m, kg; default 190 mm hand, sizes scale with
#: ``hand_length / 0.19``): the hold tasks' (``config.DEFAULT_RANGES``), except that the
#: pyramid is at least 80 mm tall (v0: 60 mm). Shorter ones are liftable by the LP, but the
#: side grip of this hand (lowest finger 6 mm above the table, grasp-region centre ~47 mm
#: above that) closes over or near the apex: scripted-reference probes, 12 held-out seeds
#: each, 60-65 mm 1/12, 65-80 mm 5/12, 80-100 mm 12/12 (docs/lift.md).
LIFT_DEFAULT_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "cylinder": dict(K.DEFAULT_RANGES["cylinder"]),
    "pyramid": {**K.DEFAULT_RANGES["pyramid"], "height": (0.08, 0.10)},
}

LIFT_ARGUMENTS: tuple[K.Argument, ...] = (
    K.Argument("height_range", None, "(low, high) object height, m", "see Starting State"),
    K.Argument("mass_range", None, "(low, high) object mass, kg", "see Starting State"),
    K.Argument("materials", ("plastic", "metal", "rubber"), "material names (see "
               "``envs.objects.MATERIALS``)"),
    K.Argument("mu_range", None, "(low, high) friction, overrides the materials' mu ranges",
               "None: the materials' ranges"),
    K.Argument("object_condim", 3, "3 point contacts, 4 soft-finger (torsional friction), as "
               "in the hold tasks"),
    K.Argument("torsion", 0.005, f"torsional friction length, m (condim 4), <= "
               f"{K.MAX_TORSION_HL:g} HL"),
    K.Argument("max_grip_weights", 6.0,
               "only objects whose minimum-grip LP (four side-face contacts) needs at most this "
               "total squeeze, in object weights, are drawn (> 1)"),
    K.Argument("hand_length", HandParams().hand_length,
               f"HL, m, in [{K.HAND_LENGTH_RANGE[0]:g}, {K.HAND_LENGTH_RANGE[1]:g}]"),
    K.Argument("hand_breadth", HandParams().hand_breadth,
               f"HB, m, in [{K.HAND_BREADTH_RANGE[0]:g}, {K.HAND_BREADTH_RANGE[1]:g}]"),
    K.Argument("allow_any_hand_size", False, "True: skip the plausible hand-size range"),
    K.Argument("frame_skip", 20, f"2 ms physics steps per env step, 1-{K.MAX_FRAME_SKIP}"),
    K.Argument("position_range", 0.05,
               f"object centre uniform in +- this (m) per horizontal axis about the table "
               f"centre, <= {MAX_POSITION_RANGE:g}"),
    K.Argument("yaw_range", math.pi, "object yaw uniform in +- this (rad), <= pi"),
    K.Argument("hand_position_jitter", 0.03,
               f"hand start: +- m per wrist slide about the mounting pose, <= "
               f"{MAX_HAND_JITTER:g}"),
    K.Argument("hand_yaw_jitter", 0.2, "hand start: +- rad of wrist yaw, <= 0.5"),
    K.Argument("lift_height", 0.10, "m the object must rise above its resting pose (0.02-0.2)"),
    K.Argument("hold_time", 1.0, "s the object must stay lifted to succeed"),
    K.Argument("lift_off_height", 0.02,
               "m of rise that counts as lift-off (drop detection starts), < lift_height"),
    K.Argument("drop_distance", 0.05,
               "m the object may move in the palm frame after lift-off before it counts as "
               "dropped"),
    K.Argument("crush_scale", None,
               "factor on the per-material crush limits (as in the hold tasks)",
               "None: objects never crush"),
    K.Argument("crush_window", 3, f"env steps the crush measure averages over, 1-"
               f"{K.MAX_CRUSH_WINDOW}"),
    K.Argument("max_episode_steps_hint", LIFT_EPISODE_STEPS,
               "horizon of the ``time`` observation when no TimeLimit is known"),
    K.Argument("render_mode", None, f"one of {K.RENDER_MODES} or None"),
    K.Argument("camera", "closeup", f"one of {C.CAMERAS}"),
    K.Argument("width", 480, f"frame width, pixels, <= {K.MAX_FRAME_SIDE}"),
    K.Argument("height", 480, f"frame height, pixels, <= {K.MAX_FRAME_SIDE}"),
)
_DEFAULTS = {a.name: a.default for a in LIFT_ARGUMENTS}


def lift_argument_names(shape: ObjectShape) -> tuple[str, ...]:
    """Every keyword the lift task on ``shape`` accepts."""
    return (f"{shape.size_name}_range", *(a.name for a in LIFT_ARGUMENTS),
            *(t + "_weight" for t in LR.LIFT_TERMS))


@dataclass(frozen=True)
class LiftRanges:
    """The object ranges (``envs.objects.ObjectRanges``) restricted to liftable objects."""

    ranges: ObjectRanges
    max_grip_weights: float

    def sample(self, rng: np.random.Generator) -> SceneObject:
        """Draw objects from the ranges until one is liftable (at most ``MAX_DRAWS``)."""
        for _ in range(MAX_DRAWS):
            obj = self.ranges.sample(rng)
            if is_liftable(obj, self.max_grip_weights):
                return obj
        raise RuntimeError(f"no liftable object in {MAX_DRAWS} draws from {self.describe()}")

    def acceptance(self, draws: int = CHECK_DRAWS) -> float:
        """Share of draws (fixed generator) that are liftable."""
        rng = np.random.default_rng(0)
        return sum(is_liftable(self.ranges.sample(rng), self.max_grip_weights)
                   for _ in range(draws)) / draws

    def describe(self) -> dict[str, object]:
        return {**self.ranges.describe(), "max_grip_weights": self.max_grip_weights}


@dataclass(frozen=True)
class LiftConfig:
    """Validated arguments of one lift task (see :data:`LIFT_ARGUMENTS` for meanings)."""

    shape: ObjectShape
    ranges: LiftRanges
    hand: HandParams
    object_condim: int
    torsion: float
    frame_skip: int
    position_range: float
    yaw_range: float
    hand_position_jitter: float
    hand_yaw_jitter: float
    lift_height: float
    hold_time: float
    lift_off_height: float
    drop_distance: float
    max_episode_steps_hint: int
    render_mode: str | None
    camera: str
    width: int
    height: int
    weights: Mapping[str, float] = field(default_factory=lambda: dict(LR.DEFAULT_WEIGHTS))
    fragility: FragilitySpec = FragilitySpec()
    #: no disturbance pulses in the lift tasks (the field exists so code reading the hold
    #: tasks' rules, e.g. the scripted grip, reads "none" here).
    disturbance: DisturbanceSpec = DisturbanceSpec()

    @classmethod
    def from_kwargs(cls, shape: ObjectShape, kwargs: Mapping[str, Any]) -> LiftConfig:
        """Validate ``kwargs`` (as given to ``gymnasium.make``) for a lift task on ``shape``."""
        valid = lift_argument_names(shape)
        for name in kwargs:
            if name not in valid:
                raise A.unknown_argument(name, valid)
        size_name = f"{shape.size_name}_range"
        args = {**_DEFAULTS, size_name: None, **kwargs}
        hand = K.hand_from_args(args)
        scale = hand.hand_length / HandParams().hand_length
        for key, name in (("size", size_name), ("height", "height_range")):
            if args[name] is None:  # the lift's default, scaled as the hold tasks scale theirs
                args[name] = tuple(scale * v for v in LIFT_DEFAULT_RANGES[shape.kind][key])
        if args["mass_range"] is None:
            args["mass_range"] = LIFT_DEFAULT_RANGES[shape.kind]["mass"]
        weights = dict(LR.DEFAULT_WEIGHTS)
        for term in LR.LIFT_TERMS:
            key = term + "_weight"
            if key in args:
                weights[term] = A.real(args[key], key, -K.MAX_WEIGHT, K.MAX_WEIGHT)
        render_mode = args["render_mode"]
        if render_mode is not None:
            A.choice(render_mode, "render_mode", K.RENDER_MODES)
        lift_height = A.real(args["lift_height"], "lift_height", 0.02, 0.2)
        ranges = LiftRanges(
            K.ranges_from_args(shape, args, size_name, hand.hand_length),
            A.real(args["max_grip_weights"], "max_grip_weights", 1.0, K.MAX_WEIGHT,
                   low_open=True))
        if ranges.acceptance() == 0.0:
            raise ValueError(f"no object in these ranges can be lifted (minimum-grip LP, "
                             f"max_grip_weights={ranges.max_grip_weights!r}): "
                             f"{ranges.describe()}; raise mu (materials, mu_range) or "
                             "max_grip_weights, or use steeper faces")
        return cls(
            shape=shape,
            ranges=ranges,
            hand=hand,
            object_condim=A.integer(args["object_condim"], "object_condim", 3, 4,
                                    " (3 point, 4 soft finger)"),
            torsion=A.real(args["torsion"], "torsion", 0.0, K.MAX_TORSION_HL * hand.hand_length,
                           why=" m for this hand"),
            frame_skip=A.integer(args["frame_skip"], "frame_skip", 1, K.MAX_FRAME_SKIP),
            position_range=A.real(args["position_range"], "position_range", 0.0,
                                  MAX_POSITION_RANGE),
            yaw_range=A.real(args["yaw_range"], "yaw_range", 0.0, math.pi),
            hand_position_jitter=A.real(args["hand_position_jitter"], "hand_position_jitter",
                                        0.0, MAX_HAND_JITTER),
            hand_yaw_jitter=A.real(args["hand_yaw_jitter"], "hand_yaw_jitter", 0.0, 0.5),
            lift_height=lift_height,
            hold_time=A.real(args["hold_time"], "hold_time", 0.0, K.MAX_PHASE_TIME),
            lift_off_height=_lift_off(args["lift_off_height"], lift_height),
            drop_distance=A.real(args["drop_distance"], "drop_distance", 0.0, 1.0,
                                 low_open=True),
            max_episode_steps_hint=A.integer(args["max_episode_steps_hint"],
                                             "max_episode_steps_hint", 1, 10**9),
            render_mode=render_mode,
            camera=A.choice(args["camera"], "camera", C.CAMERAS),  # type: ignore[arg-type]
            width=A.integer(args["width"], "width", 1, K.MAX_FRAME_SIDE),
            height=A.integer(args["height"], "height", 1, K.MAX_FRAME_SIDE),
            weights=weights,
            fragility=FragilitySpec(
                scale=None if args["crush_scale"] is None else A.real(
                    args["crush_scale"], "crush_scale", 0.0, K.MAX_CRUSH_SCALE, low_open=True),
                window=A.integer(args["crush_window"], "crush_window", 1,
                                 K.MAX_CRUSH_WINDOW)),
        )


def _lift_off(value: object, lift_height: float) -> float:
    """A real in (0, lift_height): the rise that counts as lift-off."""
    v = A.real(value, "lift_off_height", 0.0, lift_height, low_open=True)
    if v >= lift_height:
        raise ValueError(f"lift_off_height must be < lift_height={lift_height:g}, got "
                         f"{value!r}")
    return v
