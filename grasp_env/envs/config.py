"""The engine's configuration: the arguments every task takes, their defaults and valid ranges.

:class:`EngineConfig` is the validated, typed form of the ``gymnasium.make`` keyword arguments
the engine itself uses (object ranges, hand, contact model, physics, crush limit, rendering,
reward weights); a task's config (``grasp_env.tasks``) extends it with the task's own fields
and :func:`engine_arguments` puts the task's :class:`Argument` rows among the engine's. The
rows (names, defaults, meanings) are what the docstrings' Arguments sections are rendered
from, so each default is written once. Errors name the argument and the bad value; an unknown
name lists the valid ones and suggests the nearest.

Variants of a task (other physics, other rules) are keyword arguments, so a new id is a
registration with ``kwargs`` (see :data:`V1_PHYSICS`), not a new class.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasp_env import V1_PHYSICS, constants
from grasp_env.envs import arguments
from grasp_env.envs.disturbance import DisturbanceSpec
from grasp_env.envs.fragility import CRUSH_MULTIPLES, FragilitySpec
from grasp_env.envs.grasp_mechanics import EXACT, MechanicsShortcuts
from grasp_env.envs.hand_sizes import HandSizeRanges, hand_size_ranges
from grasp_env.envs.objects import FRICTION_LIMITS, MASS_LIMITS, MATERIALS, ObjectRanges
from grasp_env.hand.model import TIMESTEP
from grasp_env.hand.params import HandParams
from grasp_env.shapes import ObjectShape

__all__ = ["Argument", "DEFAULT_RANGES", "EngineConfig", "HAND_LENGTH_RANGE",
           "MECHANICS_ARGUMENTS", "MAX_CACHE_NORMAL_TOL", "MAX_CACHE_POS_TOL",
           "MAX_MECHANICS_EVERY",
           "HAND_BREADTH_RANGE", "OBJECT_LIMITS_HL", "RENDER_MODES", "V1_CANDIDATE_KWARGS",
           "V1_PHYSICS", "argument_names", "engine_arguments", "engine_fields",
           "object_ranges_for_hand", "parse_kwargs",
           "optional_real"]

#: Object size limits (fractions of hand length) beyond which ``make`` raises: where the
#: scripted agent's success falls to ~50-70 % on the default hand (20 seeds per probe,
#: other ranges at their defaults; docs/hold_tasks.md lists the probes). Cylinder: radius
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


#: The candidate v1 rules (not registered yet): the v1 ids will be the v1 physics
#: plus these kwargs once the scripted reference holds >= 85 % and no trivial policy > 20 %
#: (``benchmarks/trivial_policies.py``; table and probes: docs/hold_v1_rules.md).
#: Soft-finger contacts (condim 4, the paper's soft-finger model: with point contacts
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
#: MuJoCo friction cones by argument value (the hand model's default: elliptic).
CONES: tuple[str, ...] = ("elliptic", "pyramidal")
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
#: Mechanics shortcut limits: a cache tolerance beyond them (contacts moved 5 cm, normals
#: turned ~90 degrees) keeps figures of another grasp; a reuse beyond 100 steps, a whole
#: hold episode or most of a lift.
MAX_CACHE_POS_TOL = 0.05
MAX_CACHE_NORMAL_TOL = 1.0
MAX_MECHANICS_EVERY = 100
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


#: The object's ranges and contact model, the hand and the physics (every task, first).
OBJECT_AND_HAND_ARGUMENTS: tuple[Argument, ...] = (
    Argument("height_range", None, "(low, high) object height, m", "see Starting State"),
    Argument("mass_range", None, f"(low, high) object mass, kg, within [{MASS_LIMITS[0]:g}, "
             f"{MASS_LIMITS[1]:g}]", "see Starting State"),
    Argument("materials", ("plastic", "metal", "rubber"),
             f"a name or a list of names from {sorted(MATERIALS)}, drawn uniformly"),
    Argument("mu_range", None, f"(low, high) friction, within [{FRICTION_LIMITS[0]:g}, "
             f"{FRICTION_LIMITS[1]:g}]; overrides the materials' mu ranges",
             "None: the materials' ranges"),
    Argument("object_condim", 3, "3 point contacts, 4 soft-finger (torsional friction)"),
    Argument("torsion", 0.005, f"torsional friction length, m (condim 4), <= "
             f"{MAX_TORSION_HL:g} HL"),
    Argument("hand_length", HandParams().hand_length,
             f"HL, m, in [{HAND_LENGTH_RANGE[0]:g}, {HAND_LENGTH_RANGE[1]:g}]"),
    Argument("hand_breadth", HandParams().hand_breadth,
             f"HB, m, in [{HAND_BREADTH_RANGE[0]:g}, {HAND_BREADTH_RANGE[1]:g}]"),
    Argument("allow_any_hand_size", False, "True: skip the plausible hand-size range"),
    Argument("hand_length_range", None, "(low, high) HL drawn per episode, m, within "
             "hand_length's bounds (the observation gains ``hand_size``; docs/hand_sizes.md)",
             "None: hand_length every episode"),
    Argument("hand_breadth_range", None, "(low, high) HB drawn per episode, m, within "
             "hand_breadth's bounds", "None: hand_breadth every episode"),
    Argument("frame_skip", 20, f"physics steps per env step, 1-{MAX_FRAME_SKIP}"),
    Argument("timestep", TIMESTEP, f"physics step, s, in (0, {MAX_TIMESTEP:g}]; the env step "
             "is timestep x frame_skip"),
    Argument("cone", "elliptic", f"MuJoCo's friction cone, one of {CONES}"),
)

#: The mechanics' shortcuts (every task; the defaults are v0's exact mechanics; see
#: ``envs.grasp_mechanics.MechanicsShortcuts`` and docs/performance.md for their costs).
MECHANICS_ARGUMENTS: tuple[Argument, ...] = (
    Argument("cone_edges", EXACT.cone_edges,
             "friction-cone edges per contact of epsilon and the grip LP, 3-16 (fewer: "
             "cheaper, a smaller epsilon)"),
    Argument("cache_pos_tol", EXACT.cache_pos_tol,
             f"m a contact may move in the object frame before the mechanics are "
             f"recomputed, <= {MAX_CACHE_POS_TOL:g}"),
    Argument("cache_normal_tol", EXACT.cache_normal_tol,
             f"max-norm change of a contact normal before the mechanics are recomputed, "
             f"<= {MAX_CACHE_NORMAL_TOL:g}"),
    Argument("mechanics_every", EXACT.mechanics_every,
             f"1-{MAX_MECHANICS_EVERY}: the mechanics' figures stand for this many steps "
             "while the contact set (touching geoms, count) lasts"),
)

#: The crush limit (every task, after the task's own arguments).
CRUSH_ARGUMENTS: tuple[Argument, ...] = (
    Argument("crush_scale", None,
             f"factor on the per-material crush limits {CRUSH_MULTIPLES} x m g / mu "
             "(see Disturbances)", "None: objects never crush (v0)"),
    Argument("crush_window", 3, f"env steps the crush measure averages over, 1-"
             f"{MAX_CRUSH_WINDOW}"),
)

#: Rendering (every task, last).
RENDER_ARGUMENTS: tuple[Argument, ...] = (
    Argument("render_mode", None, f"one of {RENDER_MODES} or None"),
    Argument("camera", "closeup", f"one of {constants.CAMERAS}"),
    Argument("width", 480, f"frame width, pixels, <= {MAX_FRAME_SIDE}"),
    Argument("height", 480, f"frame height, pixels, <= {MAX_FRAME_SIDE}"),
)


def engine_arguments(task_arguments: tuple[Argument, ...], horizon: int,
                     after_crush: tuple[Argument, ...] = ()) -> tuple[Argument, ...]:
    """Every argument of a task but its size range and reward weights, in documented order:
    the engine's object, hand and physics rows, the mechanics' shortcuts, the task's
    ``task_arguments``, the crush rows, ``after_crush``, the horizon hint (default
    ``horizon`` steps) and rendering."""
    hint = Argument("max_episode_steps_hint", horizon,
                    "horizon of the ``time`` observation when no TimeLimit is known (see "
                    "Episode End)")
    return (*OBJECT_AND_HAND_ARGUMENTS, *MECHANICS_ARGUMENTS, *task_arguments,
            *CRUSH_ARGUMENTS, *after_crush, hint, *RENDER_ARGUMENTS)


def argument_names(shape: ObjectShape, task_arguments: tuple[Argument, ...],
                   reward_terms: tuple[str, ...]) -> tuple[str, ...]:
    """Every keyword a task on ``shape`` with these arguments and reward terms accepts."""
    return (f"{shape.size_name}_range", *(a.name for a in task_arguments),
            *(t + "_weight" for t in reward_terms))


def _synonyms(shape: ObjectShape) -> dict[str, str]:
    """Other shapes' size arguments -> this shape's (``radius_range`` -> ``base_range``)."""
    from grasp_env.shapes import SHAPES

    own = f"{shape.size_name}_range"
    return {f"{cls.size_name}_range": own for cls in SHAPES.values() if cls.size_name
            != shape.size_name}


def parse_kwargs(shape: ObjectShape, kwargs: Mapping[str, Any],
                 task_arguments: tuple[Argument, ...],
                 reward_terms: tuple[str, ...]) -> dict[str, Any]:
    """``kwargs`` checked for unknown names and completed with the defaults (the size range
    None: the task's default)."""
    valid = argument_names(shape, task_arguments, reward_terms)
    for name in kwargs:
        if name not in valid:
            raise arguments.unknown_argument(name, valid, _synonyms(shape))
    return {**{a.name: a.default for a in task_arguments}, f"{shape.size_name}_range": None,
            **kwargs}


@dataclass(frozen=True, kw_only=True)
class EngineConfig:
    """Validated arguments the engine uses (see :data:`OBJECT_AND_HAND_ARGUMENTS`,
    :data:`CRUSH_ARGUMENTS`, :data:`RENDER_ARGUMENTS` for meanings). ``ranges`` draws the
    episode's object (``sample(rng)``, ``describe()``); ``disturbance`` is "none" unless a
    task sets it (the scripted grip reads it on every task)."""

    shape: ObjectShape
    ranges: Any
    hand: HandParams
    object_condim: int
    torsion: float
    frame_skip: int
    timestep: float
    cone: str
    max_episode_steps_hint: int
    render_mode: str | None
    camera: str
    width: int
    height: int
    weights: Mapping[str, float]
    fragility: FragilitySpec = FragilitySpec()
    disturbance: DisturbanceSpec = DisturbanceSpec()
    hand_sizes: HandSizeRanges | None = None
    mechanics: MechanicsShortcuts = EXACT


def engine_fields(shape: ObjectShape, args: Mapping[str, Any],
                  default_weights: Mapping[str, float],
                  default_ranges: Mapping[str, Mapping[str, tuple[float, float]]]
                  ) -> dict[str, Any]:
    """The :class:`EngineConfig` fields from ``args`` (as :func:`parse_kwargs` completes
    them); the object ranges default to ``default_ranges[shape.kind]`` (sizes and heights
    scaled with the hand)."""
    weights = dict(default_weights)
    for term in default_weights:
        key = term + "_weight"
        if key in args:
            weights[term] = arguments.real(args[key], key, -MAX_WEIGHT, MAX_WEIGHT)
    hand = _hand(args)
    hl = hand.hand_length
    render_mode = args["render_mode"]
    if render_mode is not None:
        arguments.choice(render_mode, "render_mode", RENDER_MODES)
    return dict(
        shape=shape,
        ranges=_ranges(shape, args, f"{shape.size_name}_range", hl, default_ranges[shape.kind]),
        hand=hand,
        object_condim=arguments.integer(args["object_condim"], "object_condim", 3, 4,
                                        " (3 point, 4 soft finger)"),
        torsion=arguments.real(args["torsion"], "torsion", 0.0, MAX_TORSION_HL * hl,
                               why=" m for this hand"),
        frame_skip=arguments.integer(args["frame_skip"], "frame_skip", 1, MAX_FRAME_SKIP),
        timestep=_timestep(args),
        cone=arguments.choice(args["cone"], "cone", CONES),
        max_episode_steps_hint=arguments.integer(args["max_episode_steps_hint"],
                                                 "max_episode_steps_hint", 1, 10**9),
        render_mode=render_mode,
        camera=arguments.choice(args["camera"], "camera", constants.CAMERAS),
        width=arguments.integer(args["width"], "width", 1, MAX_FRAME_SIDE),
        height=arguments.integer(args["height"], "height", 1, MAX_FRAME_SIDE),
        weights=weights,
        fragility=FragilitySpec(
            scale=optional_real(args["crush_scale"], "crush_scale", 0.0, MAX_CRUSH_SCALE),
            window=arguments.integer(args["crush_window"], "crush_window", 1,
                                     MAX_CRUSH_WINDOW)),
        mechanics=_mechanics_shortcuts(args),
        hand_sizes=hand_size_ranges(
            args["hand_length_range"], args["hand_breadth_range"], hand, HAND_LENGTH_RANGE,
            HAND_BREADTH_RANGE, arguments.boolean(args["allow_any_hand_size"],
                                                  "allow_any_hand_size")),
    )


def _mechanics_shortcuts(args: Mapping[str, Any]) -> MechanicsShortcuts:
    """The :data:`MECHANICS_ARGUMENTS` of ``args`` (as :func:`parse_kwargs` completes
    them), checked."""
    return MechanicsShortcuts(
        cone_edges=arguments.integer(args["cone_edges"], "cone_edges", 3, 16),
        cache_pos_tol=arguments.real(args["cache_pos_tol"], "cache_pos_tol", 0.0,
                                     MAX_CACHE_POS_TOL),
        cache_normal_tol=arguments.real(args["cache_normal_tol"], "cache_normal_tol", 0.0,
                                        MAX_CACHE_NORMAL_TOL),
        mechanics_every=arguments.integer(args["mechanics_every"], "mechanics_every", 1,
                                          MAX_MECHANICS_EVERY))


def object_ranges_for_hand(shape: ObjectShape, args: Mapping[str, Any], hand_length: float,
                           default_ranges: Mapping[str, Mapping[str, tuple[float, float]]]
                           ) -> ObjectRanges:
    """The object ranges of ``args`` (as :func:`parse_kwargs` completes them) for a hand of
    ``hand_length`` m: the defaults scaled to it, given ranges checked against its limits
    (a randomised hand's episode ranges)."""
    return _ranges(shape, args, f"{shape.size_name}_range", hand_length,
                   default_ranges[shape.kind])


def _timestep(args: Mapping[str, Any]) -> float:
    step = arguments.real(args["timestep"], "timestep", 0.0, MAX_TIMESTEP, low_open=True)
    frame_skip = args["frame_skip"]
    if isinstance(frame_skip, int) and step * frame_skip > MAX_ENV_STEP:
        raise ValueError(f"timestep x frame_skip must be <= {MAX_ENV_STEP:g} s, got timestep="
                         f"{step!r} x frame_skip={frame_skip!r}")
    return step


def optional_real(value: object, name: str, low: float, high: float) -> float | None:
    """None (the option is off) or a finite real in ``(low, high]``."""
    return None if value is None else arguments.real(value, name, low, high, low_open=True)


def _hand(args: Mapping[str, Any]) -> HandParams:
    allow = arguments.boolean(args["allow_any_hand_size"], "allow_any_hand_size")
    lo_l, hi_l = (0.0, math.inf) if allow else HAND_LENGTH_RANGE
    lo_b, hi_b = (0.0, math.inf) if allow else HAND_BREADTH_RANGE
    why = "" if allow else " (plausible adult hands; allow_any_hand_size=True to go outside)"
    length = arguments.real(args["hand_length"], "hand_length", lo_l, hi_l, low_open=allow, why=why)
    breadth = arguments.real(args["hand_breadth"], "hand_breadth", lo_b, hi_b, low_open=allow,
                     why=why)
    return HandParams(hand_length=length, hand_breadth=breadth)


_MASS_WHY = (f" kg (objects a hand grasps: {MASS_LIMITS[0] * 1e3:g} g to {MASS_LIMITS[1]:g} "
             "kg)")
_FRICTION_WHY = (f" (Coulomb friction of solids: {FRICTION_LIMITS[0]:g}, ice on ice, to "
                 f"{FRICTION_LIMITS[1]:g}, above soft rubber)")


def _ranges(shape: ObjectShape, args: Mapping[str, Any], size_name: str, hl: float,
            dflt: Mapping[str, tuple[float, float]]) -> ObjectRanges:
    lim = OBJECT_LIMITS_HL[shape.kind]
    scale = hl / HandParams().hand_length

    def pair(name: str, key: str, scaled: bool) -> tuple[float, float]:
        value = args[name]
        if value is None:
            value = tuple(s * scale for s in dflt[key]) if scaled else dflt[key]
        if key == "mass":
            return arguments.real_pair(value, name, *MASS_LIMITS, why=_MASS_WHY,
                                       low_open=False)
        low, high = lim[key][0] * hl, lim[key][1] * hl
        got = arguments.real_pair(value, name, 0.0, high, why=" m for this hand")
        if got[0] < low:
            raise ValueError(f"{name} must be >= {low:g} m for this hand (the fingers cannot "
                             f"close on a smaller object), got {value!r}")
        return got

    mu = args["mu_range"]
    return ObjectRanges(
        shape=shape,
        size_range=pair(size_name, "size", True),
        height_range=pair("height_range", "height", True),
        mass_range=pair("mass_range", "mass", False),
        materials=_materials(args["materials"]),
        mu_range=None if mu is None else arguments.real_pair(
            mu, "mu_range", *FRICTION_LIMITS, why=_FRICTION_WHY, low_open=False),
    )


def _materials(value: object) -> tuple[str, ...]:
    """A material name or an ordered sequence of names (a set has no order, so its draws
    would differ between processes) -> a non-empty tuple of known names."""
    if isinstance(value, str):
        value = (value,)
    elif isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bytes) or not isinstance(value, Sequence):
        raise ValueError(f"materials must be a material name or a list of names from "
                         f"{sorted(MATERIALS)}, got {value!r} ({type(value).__name__})")
    if not value:
        raise ValueError("materials must name at least one material")
    for name in value:
        if not isinstance(name, str):
            raise ValueError(f"materials: each entry must be a material name (str), got "
                             f"{name!r} ({type(name).__name__}) in {value!r}")
        if name not in MATERIALS:
            raise ValueError(f"materials: unknown material {name!r}; known: {sorted(MATERIALS)}")
    return tuple(str(name) for name in value)

