"""The hold tasks' docstrings (the specification), rendered from the definitions the code uses.

Numbers come from where they are defined: the observation layout (``envs.observation``), the
task's reward terms, arguments, settle damper and info keys (``tasks.hold``), the shared
reward constants (``tasks.rewards``), the mechanics cache (``envs.grasp_mechanics``), the
hand's timestep. ``tests/test_env_spec.py`` checks the rendered text against the spaces and
these definitions.
"""

from __future__ import annotations

from grasp_env import MAX_EPISODE_STEPS
from grasp_env.envs import config
from grasp_env.envs.disturbance import LOW_FRACTION
from grasp_env.envs.fragility import CRUSH_MULTIPLES
from grasp_env.envs.grasp_mechanics import CACHE_POS_TOL, CONE_EDGES
from grasp_env.envs.observation import OBSERVATION_DOC, observation_layout
from grasp_env.hand.model import TIMESTEP
from grasp_env.hand.scene import PALM_CLEARANCE
from grasp_env.shapes import ObjectShape
from grasp_env.tasks import hold
from grasp_env.tasks.spec_doc import argument_list, clip_text, layout_table, refill, reward_list

__all__ = ["render_doc"]

_DEFAULT = {a.name: a.default for a in hold.ARGUMENTS}
_DOCS = {**OBSERVATION_DOC, "object_props": hold.OBJECT_PROPS_DOC}


def _limits_text(shape: ObjectShape) -> str:
    lim = config.OBJECT_LIMITS_HL[shape.kind]
    return (f"{shape.size_name} {lim['size'][0]:g}-{lim['size'][1]:g} HL, height "
            f"{lim['height'][0]:g}-{lim['height'][1]:g} HL")


def _ranges_text(shape: ObjectShape) -> str:
    r = config.DEFAULT_RANGES[shape.kind]
    return (f"{shape.size_name} U{r['size']} m, height U{r['height']} m (both times "
            "``hand_length / 0.19``: the defaults are for the default 190 mm hand and scale "
            f"with it; ``env.unwrapped.object_ranges`` holds the resolved ranges), mass "
            f"U{r['mass']} kg")


_SHAPE_TEXT = {
    "cylinder": ("upright (axis vertical)", ", standing on the support column"),
    "pyramid": ("apex DOWN (an inverted pyramid: the faces' inward normals point up, so a "
                "squeeze carries part of the weight like a wedge; apex up, the squeeze pushes "
                "the object out of the hand unless mu > the face's tan(tilt), about 0.35-0.5, "
                "above plastic and metal)",
                " (the support column is parked: a flat top cannot hold an apex)"),
}

_DOC = """Tendon-driven hand holding a{article} {kind} against gravity (MuJoCo, Gymnasium).

    ## Description
    The anthropometric hand of ``grasp_env.hand`` (4 fingers, 19 hinges, 16 tendon motors)
    is fixed with its palm vertical; the {kind} stands upright in front of the palm, so an
    ungripped object falls out of the hand. The object starts supported inside the grasp
    region; after ``settle_time`` the support is released and the agent must hold the
    object by friction until the episode ends. Every step: tendon commands -> MuJoCo ->
    hand-object contacts (``envs.features``) -> grasp mechanics (``envs.grasp_mechanics``:
    Ferrari-Canny epsilon, force closure, minimum grip forces, tendon statics) and the net
    wrench residual -> reward terms (``tasks.hold``) -> ``info`` (``tasks.hold.STEP_INFO``).

    ## Action Space
    ``Box(-1, 1, (16,), float32)``: one entry per tendon motor (``ALL_ACTUATORS`` order),
    mapped affinely to the cable tension ``T_i = (a_i + 1) / 2 * T_max_i`` in [0, T_max_i]
    (T_max 10-40 N per tendon; tendons only pull). Out-of-range entries are clipped to
    [-1, 1]; a NaN/inf entry raises ``ValueError`` naming its indices, a complex one
    ``TypeError``.

    ## Observation Space
    ``Box(-{clip}, {clip}, ({obs_size},), float32)`` (values are clipped to the bounds,
    which only a blown-up simulation reaches), layout (``env.unwrapped.obs_layout``)::

{obs_table}

    Known object parameters: by default only the shape's dimensions (what a camera gives a
    robot); mass and friction must then be inferred from touch and slip. With
    ``observe_object=True`` the ``object_props`` block ({props_size} values) is
    appended: the object's weight (N), friction mu and crush limit (N; 0 when objects never
    crush), what a person reads from the object's look and heft.
    Kinematic quantities (sites, object pose, contacts) are those of MuJoCo's last
    substep, one timestep ({dt_ms:g} ms; 5 ms on v1) behind ``qpos``.

    ## Rewards
    ``reward = sum_t info["reward_<t>"]`` with ``info["reward_<t>"] = <t>_weight * term``:

{reward_list}

    epsilon and force closure use each contact's own friction (``contact.friction[0]``),
    the point model for condim 3 and the soft-finger model (torsion
    ``contact.friction[2]``) for condim 4, {edges} cone edges, torques about the object's
    com divided by its largest half-dimension. The wrench residual is
    ``sqrt(|F|^2 + (|M|/L)^2) / (m g)`` of MuJoCo's contact forces plus gravity (F, M about
    the com, L the largest half-dimension): 0 = balanced, 1 = free fall (before release the
    object is gravity-compensated, so there it measures how much of the weight the hand
    *would* carry). ``T_needed`` is the tendon-statics solution (NNLS, springs included)
    for the contact forces of the minimum-grip LP supporting the weight; with no feasible
    grip it is the tension that holds the current posture. Cost control: epsilon, the LP
    and T_needed are recomputed only when the set of touching hand geoms changes or a
    contact moved more than {cache_mm:g} mm (normal more than ~1 degree) in the object
    frame since the last evaluation; otherwise the cached values are reused (exact up to
    that tolerance). The LP is a compiled simplex equal to ``mechanics.min_grip_forces``
    (tested).

    Why this shaping: ``approach`` and ``contact`` give a dense gradient from the first
    step (close the fingers onto the object), ``closure``/``force_closure`` reward a
    grasp whose contacts could resist any wrench, and after release ``hold`` and
    ``equilibrium`` are the main signal; ``effort`` discourages squeezing far beyond what
    the mechanics says is needed; the drop penalty and the lost future ``hold`` make
    dropping costly.

    ## Starting State
    Hand at its joint springs' rest pose (open; ``model.qpos_spring``), zero velocity.
    Object drawn per reset (seeded by ``reset(seed=...)``): {ranges}, {orientation};
    material uniformly from ``materials`` with mu uniform in its range (plastic 0.3-0.4,
    metal 0.2-0.3, rubber 0.8-1.0); its palm-facing side {clear_mm:g} mm off the palm at the
    grasp-region centre, jittered uniformly by +-``position_jitter`` (m) per axis and
    +-``yaw_jitter`` (rad) about the vertical. During the settle phase the object is
    weightless (gravity-compensated) and held by a viscous damper on its free joint
    ({damp_lin:g} N s/m, {damp_ang:g} N m s/rad: a compliant hand-over, so closing fingers
    can centre it but not knock it away){support}; at ``settle_time`` (default
    {settle:g} s = {settle_steps} steps) the support is removed and gravity acts.
    ``info["object"]`` (reset) = dict(kind, {size_name}, height, mass, mu, material).

    ## Episode End
    Terminated when the object's centre leaves the grasp region: more than
    ``drop_distance`` (default {drop:g} m) from where it started. Truncated by the TimeLimit
    (``max_episode_steps``, default {max_steps}, {episode_s:g} s at the default
    {hz:g} Hz; ``gymnasium.make(..., max_episode_steps=n)`` sets it, and the ``time``
    observation follows it; an env built without ``gymnasium.make`` uses
    ``max_episode_steps_hint``) or when the physics becomes unstable (MuJoCo instability
    warning or non-finite state): then ``truncated=True``, ``info["sim_unstable"] = True``,
    all reward terms 0 and a finite observation.
    ``info["is_success"]``: the object never left the grasp region and, on every step from
    ``hold_delay`` (default {hold:g} s = {hold_steps} steps) after release to the end,
    stayed within ``success_distance`` ({sd:g} m) and ``success_angle`` ({sa:g} rad) of its
    *hold pose*, its pose at the end of that load-transfer window (angle = tilt of the
    object's axis; spin about the axis is ignored: it is harmless and, for the cylinder, not
    even visible). The window exists because the grip yields when the weight comes on (soft
    contacts, finger springs): with the scripted agent the object tilts up to ~0.75 rad in
    the first 0.3 s after release, then stays put.

    ## Disturbances, fragile objects, upright (v1; all off by default = v0)
    ``disturbance_pulses`` > 0: that many rectangular wrench pulses act on the object's com
    (``data.xfrc_applied``) per episode, each starting at a uniformly drawn step after the
    hold pose is taken and lasting U``disturbance_duration`` s (whole steps, at least one); its
    force is U({low:g}, 1) x ``disturbance_force`` x m g, its torque U({low:g}, 1) x
    ``disturbance_torque`` x m g x L (L the largest half-dimension), each in a uniformly random
    direction; overlapping pulses add. The schedule is drawn from the reset seed after
    everything else, so without pulses the random stream is v0's. ``info["disturbance_force"]``
    / ``info["disturbance_torque"]`` report this step's wrench (world frame); the success
    tolerances apply through the pulses. ``wrench_residual`` and the equilibrium term count
    hand contacts and gravity only, so a grip that resists a pulse shows about pulse / weight
    there. ``crush_scale`` set: the object crushes when ``info["grip_force"]`` (total
    hand-object contact normal force, averaged over the last ``crush_window`` steps) exceeds
    ``crush_scale x multiple x m g / (sin a + mu cos a)``, the least squeeze that carries the
    weight on side faces tilted a from vertical (cylinder a = 0; apex-down pyramid a =
    atan(half base / height)), with multiples per material {multiples}; a crush terminates the
    episode as a failure (``info["crushed"] = True``, the drop penalty applies);
    ``reset``'s info has ``crush_limit`` (N, inf when off). ``upright_angle`` set: success
    also needs the object's axis within that angle of its axis at reset on every hold step.

    ## Arguments
    ``gymnasium.make("grasp_env/{env_id}", **kwargs)``; every argument is checked at make
    (a bool, string or complex number where a number is expected raises, naming it; an
    unknown name lists the valid ones and suggests the nearest):

{argument_list}

    Headless, ``gymnasium.utils.env_checker.check_env`` needs ``skip_render_check=True``: it
    renders every declared mode, ``human`` included, which needs a display.

    ## Version History
    - v0: initial version (2 ms x 20 physics, point contacts, no disturbances, no crush
      limit, no upright bound). Later additions that leave every v0 figure unchanged (the
      golden replay is bitwise): the ``success`` and ``margin`` reward terms, weight 0 by
      default (the reward ablation's arms).
{v1_history}
    """


_V1_HISTORY = """\
    - v1: v0's rules on cheaper physics, ``timestep=0.005, frame_skip=8``
      (``grasp_env.V1_PHYSICS``: 5 ms x 8 MuJoCo steps per 40 ms env step instead of
      2 ms x 20, every other solver option v0's), for about half of v0's physics per env step
      (0.43x cylinder, 0.49x pyramid under random actions, MuJoCo's timer). Against v0 on the
      same 400 held-out seeds (``python -m benchmarks.physics_probes --episodes 400 --only
      v1``): scripted success 95.2 % vs 94.0 % (cylinder, paired +1.2 points [-1.6, +4.1])
      and 88.8 % vs 88.2 % (pyramid, +0.5 [-3.0, +4.0]); the constant hold keeps the same
      objects with the same slip and creep; mean epsilon +4 % / -2 %; no MuJoCo warning; the
      cylinder's contacts sink ~2 mm deeper (scripted, median per-episode deepest 12.7 vs
      10.8 mm), the pyramid's 0.2 mm (docs/v1_physics.md). The rule changes once planned for
      a v1 (disturbances, crush limit, soft fingers) were dropped (docs/hold_v1_rules.md) and
      stay keyword arguments."""


def render_doc(shape: ObjectShape, env_id: str) -> str:
    """The docstring of the hold task on ``shape`` registered as ``env_id``."""
    layout = observation_layout()
    orientation, support = _SHAPE_TEXT[shape.kind]
    dt = TIMESTEP * _DEFAULT["frame_skip"]
    return refill(_DOC.format(
        article="n" if shape.kind[0] in "aeiou" else "", kind=shape.kind,
        clip=clip_text(), obs_size=sum(layout.values()), obs_table=layout_table(layout, _DOCS),
        dt_ms=TIMESTEP * 1e3, clear_mm=PALM_CLEARANCE * 1e3,
        reward_list=reward_list(hold.REWARD_TERMS, hold.DEFAULT_WEIGHTS, hold.DEFINITIONS),
        edges=CONE_EDGES,
        cache_mm=CACHE_POS_TOL * 1e3, ranges=_ranges_text(shape), orientation=orientation,
        damp_lin=hold.SETTLE_DAMPING[0], damp_ang=hold.SETTLE_DAMPING[1], support=support,
        settle=_DEFAULT["settle_time"], settle_steps=round(_DEFAULT["settle_time"] / dt),
        size_name=shape.size_name, drop=_DEFAULT["drop_distance"], max_steps=MAX_EPISODE_STEPS,
        episode_s=MAX_EPISODE_STEPS * dt, hz=1.0 / dt, hold=_DEFAULT["hold_delay"],
        hold_steps=round(_DEFAULT["hold_delay"] / dt), sd=_DEFAULT["success_distance"],
        sa=_DEFAULT["success_angle"], env_id=env_id,
        argument_list=argument_list(
            shape, hold.ARGUMENTS, f"the hand's limits ({_limits_text(shape)})"), low=LOW_FRACTION,
        multiples=", ".join(f"{k} {v:g}" for k, v in CRUSH_MULTIPLES.items()),
        props_size=hold.OBJECT_PROPS["object_props"],
        v1_history=_V1_HISTORY,
    ))
