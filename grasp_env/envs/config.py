"""The grasp task's configuration: every constructor argument, its default, its valid range.

:class:`TaskConfig` is the validated, typed form of the ``gymnasium.make`` keyword arguments;
:data:`ARGUMENTS` (names, defaults, meanings) is what the docstring's Arguments section is
rendered from (``envs.spec_doc``), so each default is written once, here. Errors name the
argument and the bad value; an unknown name lists the valid ones and suggests the nearest.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from grasp_env import MAX_EPISODE_STEPS
from grasp_env import constants as C
from grasp_env.envs import arguments as A
from grasp_env.envs import rewards as R
from grasp_env.envs.disturbance import LOW_FRACTION, DisturbanceSpec
from grasp_env.envs.fragility import CRUSH_MULTIPLES, FragilitySpec
from grasp_env.envs.objects import MATERIALS, ObjectRanges
from grasp_env.hand.model import TIMESTEP
from grasp_env.hand.params import HandParams
from grasp_env.shapes import ObjectShape

__all__ = ["ARGUMENTS", "DEFAULT_RANGES", "HAND_LENGTH_RANGE", "HAND_BREADTH_RANGE",
           "OBJECT_LIMITS_HL", "RENDER_MODES", "V1_CANDIDATE_KWARGS", "V1_PHYSICS", "TaskConfig",
           "argument_names"]

#: Object size limits (fractions of hand length) beyond which ``make`` raises: where the
#: scripted agent's success falls to ~50-70 % on the default hand (20 seeds per probe,
#: other ranges at their defaults; docs/environments.md lists the probes). Cylinder: radius
#: 14-15 mm 95 %, 45-47 mm 70 %, 52-55 mm 30 %; height 45-50 mm 35 %, 67-70 mm 75 %,
#: 180-190 mm 100 %. Pyramid: base 35-40 mm 10 %, 45-50 mm 70 %, 50-55 mm 100 %,
#: 70-75 mm 50 %; height 40-45 mm 100 %, 120-130 mm 60 %.
OBJECT_LIMITS_HL: dict[str, dict[str, tuple[float, float]]] = {
    "cylinder": {"size": (0.07, 0.25), "height": (0.33, 1.00)},
    "pyramid": {"size": (0.23, 0.40), "height": (0.20, 0.70)},
}

#: Default object ranges (m, kg) for the default hand (``HandParams()``, HL 190 mm). Sizes and
#: heights scale with ``hand_length / 0.19`` for another hand; masses do not.
DEFAULT_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "cylinder": {"size": (0.022, 0.035), "height": (0.08, 0.13), "mass": (0.05, 0.25)},
    "pyramid": {"size": (0.05, 0.07), "height": (0.06, 0.10), "mass": (0.05, 0.20)},
}

#: Plausible adult hands (m): from about the 5th-percentile woman to the 95th-percentile man of
#: British adults (Pheasant & Haslegrave, *Bodyspace*, 3rd ed., items 28-29: hand length about
#: 159-205 mm, breadth about 69-95 mm), rounded outward. ``allow_any_hand_size=True`` lifts it.
HAND_LENGTH_RANGE = (0.15, 0.22)
HAND_BREADTH_RANGE = (0.065, 0.10)

#: The v1 physics (issue 9's probes, docs/environments.md "Candidate v1 physics"): 5 ms x 8
#: substeps per 40 ms env step, ~0.5x the physics cost of v0's 2 ms x 20, scripted success and
#: slip within the adoption bar.
V1_PHYSICS: dict[str, Any] = {"timestep": 0.005, "frame_skip": 8}

#: The candidate v1 rules (issue 10; not registered yet): the v1 ids will be the v1 physics
#: plus these kwargs once the scripted reference holds >= 85 % and no trivial policy > 20 %
#: (``benchmarks/trivial_policies.py``; table and probes: docs/environments.md, "Candidate v1
#: rules"). Soft-finger contacts (condim 4, the paper's soft-finger model: with point contacts
#: the scripted grip tips heavy, slippery cylinders ~40 degrees onto the palm), heavier objects
#: and glass, a crush limit, the object's weight, friction and crush limit observed. Cylinder:
#: two pulses of up to one weight and a 20-degree upright bound (every constant <= 18 %, the
#: searched per-tendon constant 24 %, scripted 66 %: short on both). Pyramid: no pulses and no
#: upright bound yet (the apex-down wedge locks itself into any gentle grip; pulses lift it
#: out; the scripted reference tilts it ~20 degrees median).
V1_CANDIDATE_KWARGS: dict[str, dict[str, Any]] = {
    "cylinder": {
        **V1_PHYSICS,
        "object_condim": 4,
        "materials": ("plastic", "metal", "rubber", "glass"),
        "mass_range": (0.15, 0.45),
        "crush_scale": 1.0,
        "disturbance_pulses": 2,
        "disturbance_force": 1.0,
        "disturbance_torque": 0.25,
        "upright_angle": 0.35,
        "observe_object": True,
    },
    "pyramid": {**V1_PHYSICS, "object_condim": 4,
                "materials": ("plastic", "metal", "rubber", "glass"),
                "mass_range": (0.05, 0.3), "crush_scale": 1.0, "observe_object": True},
}

RENDER_MODES: tuple[str, ...] = ("human", "rgb_array")
#: Largest frame side (pixels); the offscreen buffer is sized to the frame asked for.
MAX_FRAME_SIDE = 8192
#: Most physics substeps per env step.
MAX_FRAME_SKIP = 500
#: Longest physics step, s: beyond it the finger joints' limit and contact time constants
#: (4 ms, raised by MuJoCo to 2 timesteps) stop resolving a closing finger.
MAX_TIMESTEP = 0.01
#: Longest env step (timestep x frame_skip), s.
MAX_ENV_STEP = 1.0
#: Largest phase length (settle_time, hold_delay), s.
MAX_PHASE_TIME = 60.0
#: Largest |reward weight|: the reward stays finite and no term drowns the others in float32.
MAX_WEIGHT = 1e6
#: Largest position jitter and torsional friction length, as fractions of hand length:
#: beyond them the object starts outside the grasp region / the soft contacts blow up.
MAX_JITTER_HL = 0.1
MAX_TORSION_HL = 0.1
#: Disturbance limits: pulses per episode, force (weights), torque (weight x L), pulse length.
MAX_PULSES = 100
MAX_PULSE_SCALE = 100.0
#: Crush-limit scale and averaging window (env steps) limits.
MAX_CRUSH_SCALE = 1e3
MAX_CRUSH_WINDOW = 50


@dataclass(frozen=True)
class Argument:
    """One constructor argument: name, default, meaning (and how to print a derived default)."""

    name: str
    default: Any
    doc: str
    default_doc: str | None = None


#: Every argument but the shape's size range and the reward weights (added per task).
ARGUMENTS: tuple[Argument, ...] = (
    Argument("height_range", None, "(low, high) object height, m", "see Starting State"),
    Argument("mass_range", None, "(low, high) object mass, kg", "see Starting State"),
    Argument("materials", ("plastic", "metal", "rubber"), f"names from {sorted(MATERIALS)}"),
    Argument("mu_range", None, "(low, high) friction, overrides the materials' mu ranges",
             "None: the materials' ranges"),
    Argument("object_condim", 3, "3 point contacts, 4 soft-finger (torsional friction)"),
    Argument("torsion", 0.005, f"torsional friction length, m (condim 4), <= "
             f"{MAX_TORSION_HL:g} HL"),
    Argument("hand_length", HandParams().hand_length,
             f"HL, m, in [{HAND_LENGTH_RANGE[0]:g}, {HAND_LENGTH_RANGE[1]:g}]"),
    Argument("hand_breadth", HandParams().hand_breadth,
             f"HB, m, in [{HAND_BREADTH_RANGE[0]:g}, {HAND_BREADTH_RANGE[1]:g}]"),
    Argument("allow_any_hand_size", False, "True: skip the plausible hand-size range"),
    Argument("frame_skip", 20, f"physics steps per env step, 1-{MAX_FRAME_SKIP}"),
    Argument("timestep", TIMESTEP, f"physics step, s, in (0, {MAX_TIMESTEP:g}]; the env step "
             "is timestep x frame_skip"),
    Argument("settle_time", 0.2, "s before the support is released"),
    Argument("position_jitter", 0.003, f"+- m per axis at reset, <= {MAX_JITTER_HL:g} HL"),
    Argument("yaw_jitter", 0.2, "+- rad about the vertical at reset, <= pi"),
    Argument("success_distance", 0.01, "m from the hold pose"),
    Argument("success_angle", 0.25, "rad of axis tilt from the hold pose"),
    Argument("hold_delay", 0.32, "s after release before the hold pose is taken"),
    Argument("drop_distance", 0.05, "m from the start: the object left the grasp region"),
    Argument("upright_angle", None,
             "rad of axis tilt from the pose at reset allowed on every hold step (v1: 0.35)",
             "None: no bound (v0)"),
    Argument("disturbance_pulses", 0,
             f"wrench pulses on the object per episode during the hold, 0-{MAX_PULSES} "
             "(0 = none, v0; see Disturbances)"),
    Argument("disturbance_force", 1.0,
             f"largest pulse force, in object weights (each pulse U({LOW_FRACTION:g}, 1) x it)"),
    Argument("disturbance_torque", 0.5,
             f"largest pulse torque, in weight x L (each pulse U({LOW_FRACTION:g}, 1) x it)"),
    Argument("disturbance_duration", (0.08, 0.24), "(low, high) pulse duration, s"),
    Argument("crush_scale", None,
             f"factor on the per-material crush limits {CRUSH_MULTIPLES} x m g / mu "
             "(see Disturbances)", "None: objects never crush (v0)"),
    Argument("crush_window", 3, f"env steps the crush measure averages over, 1-"
             f"{MAX_CRUSH_WINDOW}"),
    Argument("observe_object", False,
             "True: append the object's weight, friction and crush limit to the observation "
             "(``object_props``, v1)"),
    Argument("max_episode_steps_hint", MAX_EPISODE_STEPS,
             "horizon of the ``time`` observation when no TimeLimit is known (see Episode "
             "End)"),
    Argument("render_mode", None, f"one of {RENDER_MODES} or None"),
    Argument("camera", "closeup", f"one of {C.CAMERAS}"),
    Argument("width", 480, f"frame width, pixels, <= {MAX_FRAME_SIDE}"),
    Argument("height", 480, f"frame height, pixels, <= {MAX_FRAME_SIDE}"),
)
_DEFAULTS = {a.name: a.default for a in ARGUMENTS}


def argument_names(shape: ObjectShape) -> tuple[str, ...]:
    """Every keyword the task built on ``shape`` accepts."""
    return (f"{shape.size_name}_range", *(a.name for a in ARGUMENTS),
            *(t + "_weight" for t in R.REWARD_TERMS))


def _synonyms(shape: ObjectShape) -> dict[str, str]:
    """Other shapes' size arguments -> this shape's (``radius_range`` -> ``base_range``)."""
    from grasp_env.shapes import SHAPES

    own = f"{shape.size_name}_range"
    return {f"{cls.size_name}_range": own for cls in SHAPES.values() if cls.size_name
            != shape.size_name}


@dataclass(frozen=True)
class TaskConfig:
    """Validated arguments of one grasp task (see :data:`ARGUMENTS` for meanings)."""

    shape: ObjectShape
    ranges: ObjectRanges
    hand: HandParams
    object_condim: int
    torsion: float
    frame_skip: int
    timestep: float
    settle_time: float
    position_jitter: float
    yaw_jitter: float
    success_distance: float
    success_angle: float
    hold_delay: float
    drop_distance: float
    max_episode_steps_hint: int
    observe_object: bool
    render_mode: str | None
    camera: str
    width: int
    height: int
    weights: Mapping[str, float] = field(default_factory=lambda: dict(R.DEFAULT_WEIGHTS))
    upright_angle: float | None = None
    disturbance: DisturbanceSpec = DisturbanceSpec()
    fragility: FragilitySpec = FragilitySpec()

    @classmethod
    def from_kwargs(cls, shape: ObjectShape, kwargs: Mapping[str, Any]) -> TaskConfig:
        """Validate ``kwargs`` (as given to ``gymnasium.make``) for a task on ``shape``."""
        valid = argument_names(shape)
        for name in kwargs:
            if name not in valid:
                raise A.unknown_argument(name, valid, _synonyms(shape))
        size_name = f"{shape.size_name}_range"
        args = {**_DEFAULTS, size_name: None, **kwargs}
        weights = dict(R.DEFAULT_WEIGHTS)
        for term in R.REWARD_TERMS:
            key = term + "_weight"
            if key in args:
                weights[term] = A.real(args[key], key, -MAX_WEIGHT, MAX_WEIGHT)
        hand = _hand(args)
        hl = hand.hand_length
        render_mode = args["render_mode"]
        if render_mode is not None:
            A.choice(render_mode, "render_mode", RENDER_MODES)
        return cls(
            shape=shape,
            ranges=_ranges(shape, args, size_name, hl),
            hand=hand,
            object_condim=A.integer(args["object_condim"], "object_condim", 3, 4,
                                    " (3 point, 4 soft finger)"),
            torsion=A.real(args["torsion"], "torsion", 0.0, MAX_TORSION_HL * hl,
                           why=" m for this hand"),
            frame_skip=A.integer(args["frame_skip"], "frame_skip", 1, MAX_FRAME_SKIP),
            timestep=_timestep(args),
            settle_time=A.real(args["settle_time"], "settle_time", 0.0, MAX_PHASE_TIME),
            position_jitter=A.real(args["position_jitter"], "position_jitter", 0.0,
                                   MAX_JITTER_HL * hl, why=" m for this hand"),
            yaw_jitter=A.real(args["yaw_jitter"], "yaw_jitter", 0.0, math.pi),
            success_distance=A.real(args["success_distance"], "success_distance", 0.0, 1.0,
                                    low_open=True),
            success_angle=A.real(args["success_angle"], "success_angle", 0.0, math.pi,
                                 low_open=True),
            hold_delay=A.real(args["hold_delay"], "hold_delay", 0.0, MAX_PHASE_TIME),
            drop_distance=A.real(args["drop_distance"], "drop_distance", 0.0, 1.0,
                                 low_open=True),
            max_episode_steps_hint=A.integer(args["max_episode_steps_hint"],
                                             "max_episode_steps_hint", 1, 10**9),
            observe_object=A.boolean(args["observe_object"], "observe_object"),
            render_mode=render_mode,
            camera=A.choice(args["camera"], "camera", C.CAMERAS),  # type: ignore[arg-type]
            width=A.integer(args["width"], "width", 1, MAX_FRAME_SIDE),
            height=A.integer(args["height"], "height", 1, MAX_FRAME_SIDE),
            weights=weights,
            upright_angle=_optional_real(args["upright_angle"], "upright_angle", 0.0, math.pi),
            disturbance=_disturbance(args),
            fragility=FragilitySpec(
                scale=_optional_real(args["crush_scale"], "crush_scale", 0.0, MAX_CRUSH_SCALE),
                window=A.integer(args["crush_window"], "crush_window", 1, MAX_CRUSH_WINDOW)),
        )


def _timestep(args: Mapping[str, Any]) -> float:
    step = A.real(args["timestep"], "timestep", 0.0, MAX_TIMESTEP, low_open=True)
    frame_skip = args["frame_skip"]
    if isinstance(frame_skip, int) and step * frame_skip > MAX_ENV_STEP:
        raise ValueError(f"timestep x frame_skip must be <= {MAX_ENV_STEP:g} s, got timestep="
                         f"{step!r} x frame_skip={frame_skip!r}")
    return step


def _optional_real(value: object, name: str, low: float, high: float) -> float | None:
    """None (the option is off) or a finite real in ``(low, high]``."""
    return None if value is None else A.real(value, name, low, high, low_open=True)


def _disturbance(args: Mapping[str, Any]) -> DisturbanceSpec:
    return DisturbanceSpec(
        pulses=A.integer(args["disturbance_pulses"], "disturbance_pulses", 0, MAX_PULSES),
        force_scale=A.real(args["disturbance_force"], "disturbance_force", 0.0,
                           MAX_PULSE_SCALE),
        torque_scale=A.real(args["disturbance_torque"], "disturbance_torque", 0.0,
                            MAX_PULSE_SCALE),
        duration_range=A.real_pair(args["disturbance_duration"], "disturbance_duration", 0.0,
                                   MAX_PHASE_TIME),
    )


def _hand(args: Mapping[str, Any]) -> HandParams:
    allow = A.boolean(args["allow_any_hand_size"], "allow_any_hand_size")
    lo_l, hi_l = (0.0, math.inf) if allow else HAND_LENGTH_RANGE
    lo_b, hi_b = (0.0, math.inf) if allow else HAND_BREADTH_RANGE
    why = "" if allow else " (plausible adult hands; allow_any_hand_size=True to go outside)"
    length = A.real(args["hand_length"], "hand_length", lo_l, hi_l, low_open=allow, why=why)
    breadth = A.real(args["hand_breadth"], "hand_breadth", lo_b, hi_b, low_open=allow,
                     why=why)
    return HandParams(hand_length=length, hand_breadth=breadth)


def _ranges(shape: ObjectShape, args: Mapping[str, Any], size_name: str,
            hl: float) -> ObjectRanges:
    lim = OBJECT_LIMITS_HL[shape.kind]
    dflt = DEFAULT_RANGES[shape.kind]
    scale = hl / HandParams().hand_length

    def pair(name: str, key: str, scaled: bool) -> tuple[float, float]:
        value = args[name]
        if value is None:
            value = tuple(s * scale for s in dflt[key]) if scaled else dflt[key]
        if key == "mass":
            return A.real_pair(value, name, 0.0)
        low, high = lim[key][0] * hl, lim[key][1] * hl
        got = A.real_pair(value, name, 0.0, high, why=" m for this hand")
        if got[0] < low:
            raise ValueError(f"{name} must be >= {low:g} m for this hand (the fingers cannot "
                             f"close on a smaller object), got {value!r}")
        return got

    materials = args["materials"]
    if isinstance(materials, str):
        materials = (materials,)
    mats = tuple(materials)
    if not mats:
        raise ValueError("materials must name at least one material")
    for name in mats:
        if name not in MATERIALS:
            raise ValueError(f"materials: unknown material {name!r}; known: {sorted(MATERIALS)}")
    mu = args["mu_range"]
    return ObjectRanges(
        shape=shape,
        size_range=pair(size_name, "size", True),
        height_range=pair("height_range", "height", True),
        mass_range=pair("mass_range", "mass", False),
        materials=mats,
        mu_range=None if mu is None else A.real_pair(mu, "mu_range", 0.0),
    )


#: The hand-size and object-range checks, shared with the lift tasks (``envs.lift_config``).
hand_from_args = _hand
ranges_from_args = _ranges
