"""The lift tasks' docstrings (the specification), rendered from the code's definitions.

Numbers come from where they are defined: the observation layout (``envs.observation`` and
the task's blocks), the reward terms, arguments and info keys (``tasks.lift``), the wrist's
gains, limits and speeds (``hand.wrist``), the table scene (``hand.scene``), the hand's
timestep. ``tests/test_lift_env.py`` checks the rendered text against the spaces and these
definitions.
"""

from __future__ import annotations

from grasp_env import LIFT_EPISODE_STEPS
from grasp_env.envs.liftability import lift_grip_weights
from grasp_env.envs.objects import MATERIALS
from grasp_env.envs.observation import observation_layout
from grasp_env.hand import wrist
from grasp_env.hand.model import TIMESTEP
from grasp_env.hand.scene import GRASP_X_HL, TABLE_HAND_Y, TABLE_HAND_Z
from grasp_env.shapes import ObjectShape
from grasp_env.tasks import lift
from grasp_env.tasks.spec_doc import argument_list, clip_text, layout_table, refill, reward_list

__all__ = ["render_lift_doc"]

_DEFAULT = {a.name: a.default for a in lift.ARGUMENTS}

def _orientation(shape: ObjectShape) -> str:
    if shape.kind == "cylinder":
        return "upright (axis vertical), standing on its base"
    r = lift.LIFT_DEFAULT_RANGES[shape.kind]
    lo = 0.5 * r["size"][0] / r["height"][1]
    hi = 0.5 * r["size"][1] / r["height"][0]
    steepest = shape.resized(r["size"][0], r["height"][1])
    top_mu = {name: MATERIALS[name].mu[1] for name in _DEFAULT["materials"]}
    need = {name: lift_grip_weights(steepest, mu, "reference") for name, mu in top_mu.items()}
    return ("apex UP, standing on its base (a pinch on faces tilted a from vertical whose "
            f"inward normals point down needs mu > tan a: {lo:.2f}-{hi:.2f} over the default "
            "sizes; at the top of each material's mu range the steepest default pyramid needs "
            + ", ".join(f"{n} {w:.3g}" for n, w in need.items())
            + " weights of squeeze, so with the default ``max_grip_weights`` only "
            + " and ".join(n for n, w in need.items() if w <= _DEFAULT["max_grip_weights"])
            + " pyramids are drawn)")


def _ranges_text(shape: ObjectShape) -> str:
    r = lift.LIFT_DEFAULT_RANGES[shape.kind]
    return (f"{shape.size_name} U{r['size']} m, height U{r['height']} m (both times "
            f"``hand_length / 0.19``), mass U{r['mass']} kg")


def _wrist_ranges() -> str:
    lim = wrist.WristLimits().ranges()
    parts = []
    for name, (lo, hi) in zip(wrist.WRIST_JOINTS, lim, strict=True):
        unit = "m" if name in wrist.WRIST_JOINTS[:3] else "rad"
        parts.append(f"{name} [{lo:+.3g}, {hi:+.3g}] {unit}")
    return ", ".join(parts)


_DOC = """Tendon-driven hand on a 6-dof wrist lifting a{article} {kind} off a table (MuJoCo).

    ## Description
    The hand of the hold tasks (``grasp_env.hand``: 4 fingers, 19 hinges, 16 tendon motors)
    is mounted on an actuated wrist (``grasp_env.hand.wrist``): 3 slides along the world axes
    and 3 hinges (yaw about the vertical, pitch about the palm normal, roll about the finger
    axis), each a position servo, the hand's own weight gravity-compensated. A {kind} rests
    on a table; the hand starts open above and to the side of it. The agent must reach it,
    close the fingers on it, lift it at least ``lift_height`` and hold it there. Every step:
    wrist targets and tendon commands -> MuJoCo -> hand-object contacts (``envs.features``;
    object-table contacts are never part of them) -> grasp mechanics
    (``envs.grasp_mechanics``: Ferrari-Canny epsilon, force closure, minimum grip forces,
    tendon statics) and the wrench residual of the hand's forces -> reward terms
    (``tasks.lift``) -> ``info`` (``tasks.lift.STEP_INFO``).

    ## Action Space
    ``Box(-1, 1, ({n_act},), float32)``, entries clipped to [-1, 1]. Entries 0-5 move the
    wrist servo targets, in joint space: ``target += a * v_max * dt`` with v_max
    {v_lin:g} m/s for the slides (x, y, z: deltas along the WORLD axes, not the palm's) and
    {v_ang:g} rad/s for the hinges (yaw, pitch, roll: deltas of the joint angles of the
    chain yaw-pitch-roll, i.e. about the world vertical, then the palm normal, then the
    finger axis), dt = {dt_s:g} s; targets are clipped to the joint ranges ({wrist_ranges},
    about the mounting pose). Servo gains kp, kv: slides {kp_s:g} N/m, {kv_s:g} N s/m (force
    limit {f_s:g} N), hinges {kp_h:g} N m/rad, {kv_h:g} N m s/rad (limit {f_h:g} N m).
    Entries 6-21: one per tendon motor (``ALL_ACTUATORS`` order), mapped to the cable
    tension ``T_i = (a_i + 1) / 2 * T_max_i`` as in the hold tasks. A NaN/inf entry raises
    ``ValueError`` naming its indices, a complex one ``TypeError``.

    ## Observation Space
    ``Box(-{clip}, {clip}, ({obs_size},), float32)``, layout (``env.unwrapped.obs_layout``):
    the hold tasks' {hold_size} entries (palm frame, which now moves with the wrist), then
    the wrist and the table::

{obs_table}

    Mass and friction are not observed. Kinematic quantities are those of MuJoCo's last
    substep.

    ## Rewards
    ``reward = sum_t info["reward_<t>"]`` with ``info["reward_<t>"] = <t>_weight * term``:

{reward_list}

    The grasp terms are the hold tasks' (``tasks.rewards``) on the hand-object contacts only:
    the table's support is not part of the grasp, so before lift-off ``wrench_residual``
    says what the hand alone would carry (1: nothing, 0: the hand alone balances the
    weight) and the grip LP and tendon statics are those of the weight on the hand's
    contacts. The wrist's effort is not in ``effort`` (tendon tensions only).

    ``lift_gate`` (default ``'none'``) makes ``lift`` and ``hold`` count only on the steps
    where the grasp carries the object, all other terms unchanged: ``'load_margin'``, where
    ``info["load_margin"] >= lift_gate_margin`` (default 0: the applied contact forces'
    friction along the weight at least carries it, ``grasp_env.mechanics.applied``; no
    contact is -1); ``'contacts'``, where the thumb and at least one other finger each press
    on the object with more than ``lift_gate_force`` N (default 1, Isaac Lab Dexsuite's
    heuristic: each finger's contact normal forces summed over the hand-object contacts the
    mechanics read). ``env.unwrapped.task.gate_open`` says whether the last step's gate was
    open. ``success`` (weight 0 by default) is the sparse reward.

    ## Starting State
    Object drawn per reset (seeded by ``reset(seed=...)``): {ranges}, material uniformly
    from ``materials`` (mu uniform in its range: plastic 0.3-0.4, metal 0.2-0.3, rubber
    0.8-1.0); a draw is kept only if the minimum-grip LP on four side-face contacts
    (``envs.liftability``) can lift it with at most ``max_grip_weights`` ({mgw:g}) weights
    of total squeeze, otherwise it is drawn again. The object is {orientation}, its centre
    uniform in +-``position_range`` ({pr:g} m) about the table centre per horizontal axis,
    its yaw uniform in +-``yaw_range``. The hand: open (joint springs' rest pose), the wrist
    mounting pose has the palm vertical (thumb up, palm facing +y), the palm-frame origin
    at (-{gx:g} HL, {hy:g}, {hand_z:g}) m (world frame: table-top centre at the origin, z
    up); the wrist starts at that pose plus uniform
    +-``hand_position_jitter`` ({hj:g} m) per slide and +-``hand_yaw_jitter`` ({hyj:g} rad)
    of yaw, at rest. ``info["object"]`` (reset) = dict(kind, {size_name}, height, mass, mu,
    material); ``info["object_pose"]``: the resting pose.

    ## Episode End
    Truncated by the TimeLimit (``max_episode_steps``, default {max_steps} steps,
    {episode_s:g} s at {hz:g} Hz; ``gymnasium.make(..., max_episode_steps=n)`` sets it and
    the ``time`` observation follows it) or when the physics becomes unstable (then
    ``truncated=True``, ``info["sim_unstable"] = True``, all reward terms 0, a finite
    observation). Terminated when the object is dropped: after lift-off (rise >=
    ``lift_off_height``, {lo:g} m) it moved more than ``drop_distance`` ({dd:g} m) in the
    palm frame from where it was at lift-off; or crushed (``crush_scale`` set, as in the
    hold tasks). ``info["is_success"]``: not dropped nor crushed, and the object's rise
    above its resting pose has been at least ``lift_height`` ({lh:g} m) on each of the last
    ``hold_time`` ({ht:g} s = {hold_steps} steps); the flag at the last step is the
    episode's outcome.

    ## Arguments
    ``gymnasium.make("grasp_env/{env_id}", **kwargs)``; every argument is checked at make
    (a bool, string or complex number where a number is expected raises, naming it; an
    unknown name lists the valid ones and suggests the nearest):

{argument_list}

    Headless, ``gymnasium.utils.env_checker.check_env`` needs ``skip_render_check=True``.

    ## Version History
    - v0: initial version.
    - v1: v0's rules on cheaper physics, ``timestep=0.004, frame_skip=10``
      (``grasp_env.LIFT_V1_PHYSICS``: 4 ms x 10 MuJoCo steps per 40 ms env step instead of
      2 ms x 20, every other solver option v0's; 0.58x / 0.61x of v0's physics per env step
      on the hold tasks under random actions). It MISSES the fidelity bar (scripted
      success within 3 points of v0), so Lift v1 results are not comparable with Lift v0
      results: against v0 on the same 400 held-out seeds (``python -m
      benchmarks.lift_reference_agents --version v0 v1 --episodes 400 --only scripted_lift``)
      the scripted reference lifts 94.8 % vs 89.8 % of the cylinders (paired +5.0 points
      [+2.0, +8.0]: it grips more at lift-off and holds less in flight) and 89.5 % of the
      pyramids on both (+0.0 [-3.2, +3.2]) but drops 1.7x as many of them (6.0 % against
      3.5 %); no trivial policy lifts (0 % of 100 each); contact sanity v0's, no MuJoCo
      warning. It is the best point measured: the hold tasks' ``timestep=0.005,
      frame_skip=8`` (``grasp_env.V1_PHYSICS``) lifts 65.5 % vs 91.0 % of the cylinders
      (paired -25.5 [-31.5, -19.5], 200 seeds) (docs/v1_physics.md).
    """


def render_lift_doc(shape: ObjectShape, env_id: str) -> str:
    """The docstring of the lift task on ``shape`` registered as ``env_id``."""
    hold = observation_layout()
    layout = observation_layout(extras=lift.OBSERVATION_EXTRAS)
    dt = TIMESTEP * _DEFAULT["frame_skip"]
    return refill(_DOC.format(
        article="n" if shape.kind[0] in "aeiou" else "", kind=shape.kind,
        n_act=len(wrist.WRIST_JOINTS) + hold["tendon_tension"],
        v_lin=wrist.MAX_LINEAR_SPEED, v_ang=wrist.MAX_ANGULAR_SPEED, dt_s=dt,
        wrist_ranges=_wrist_ranges(), kp_s=wrist.SLIDE_GAINS[0], kv_s=wrist.SLIDE_GAINS[1],
        f_s=wrist.SLIDE_FORCE, kp_h=wrist.HINGE_GAINS[0], kv_h=wrist.HINGE_GAINS[1],
        f_h=wrist.HINGE_TORQUE, clip=clip_text(), obs_size=sum(layout.values()),
        hold_size=sum(hold.values()), obs_table=layout_table(layout, lift.OBSERVATION_DOC),
        reward_list=reward_list(lift.REWARD_TERMS, lift.DEFAULT_WEIGHTS, lift.DEFINITIONS),
        ranges=_ranges_text(shape), mgw=_DEFAULT["max_grip_weights"],
        orientation=_orientation(shape), pr=_DEFAULT["position_range"],
        hy=TABLE_HAND_Y, gx=GRASP_X_HL, hand_z=TABLE_HAND_Z, hj=_DEFAULT["hand_position_jitter"],
        hyj=_DEFAULT["hand_yaw_jitter"], size_name=shape.size_name,
        max_steps=LIFT_EPISODE_STEPS, episode_s=LIFT_EPISODE_STEPS * dt, hz=1.0 / dt,
        lo=_DEFAULT["lift_off_height"], dd=_DEFAULT["drop_distance"],
        lh=_DEFAULT["lift_height"], ht=_DEFAULT["hold_time"],
        hold_steps=round(_DEFAULT["hold_time"] / dt), env_id=env_id,
        argument_list=argument_list(shape, lift.ARGUMENTS, "the hold tasks' limits"),
    ))
