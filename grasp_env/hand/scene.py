"""Scene: the hand (palm vertical, fingers horizontal), one free object, a releasable support,
floor, lights and named cameras.

Gravity pulls an ungripped object *out* of the hand: the palm normal is horizontal and the
object is an upright cylinder (like a drinking glass) or a pyramid, so a grasp must carry the
weight by friction (the seed's "vertical hold by friction", sections 2.6 and 3.1).

World frame: z up. The palm frame (x distal, y ulnar, z palmar) is mounted with x_palm = +x,
y_palm = -z (thumb up), z_palm = +y, so the object sits at +y in front of the palm.

Using it from an environment:
1. reset: ``reset_scene`` (keyframe ``rest``: hand at its spring rest pose, object upright at
   ``grasp_site``, support under it); ``place_object`` moves the object elsewhere;
2. settle: step with the support in place;
3. release: ``release_support`` moves the mocap body ``support`` out of the way
   (``data.mocap_pos[model.body('support').mocapid[0]]``), after which only the hand holds it;
4. ``data.site('grasp_site').xpos`` is the grasp-region centre.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from grasp_env import constants
from grasp_env.hand.model import (
    ENV_CONAFFINITY,
    ENV_CONTYPE,
    HAND_CONTYPE,
    OBJECT_CONAFFINITY,
    OBJECT_CONTYPE,
    PALM_HALF_THICK_HB,
    REST_KEY,
    TIMESTEP,
    build_hand,
    rest_qpos,
)
from grasp_env.hand.params import HandParams
from grasp_env.hand.wrist import WristLimits, add_wrist
from grasp_env.shapes import Cylinder, ObjectShape, SceneObject, refresh_body_bvh

#: Palm frame -> world: rotation of -90 deg about x (x_palm=+x, y_palm=-z, z_palm=+y).
HAND_QUAT = (math.cos(-math.pi / 4), math.sin(-math.pi / 4), 0.0, 0.0)
#: Height of the wrist (palm-frame origin) above the floor (m).
HAND_HEIGHT = 0.25
#: Grasp-region centre in the palm frame as fractions of HL (x), HB (y); z is set per object
#: so the object clears the palm by ``PALM_CLEARANCE``.
GRASP_X_HL = 0.45
GRASP_Y_HB = -0.25
PALM_CLEARANCE = 0.005
SUPPORT_HALF_XY = 0.03
#: Where ``release_support`` puts the support (world), far below the floor.
SUPPORT_PARKED_Z = -1.0


def _palm_to_world(p_palm: np.ndarray) -> np.ndarray:
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(HAND_QUAT))
    return np.array([0.0, 0.0, HAND_HEIGHT]) + r.reshape(3, 3) @ p_palm


def grasp_centre_palm(params: HandParams, shape: ObjectShape) -> np.ndarray:
    """Grasp-region centre (object centre at reset) in the palm frame: the object's
    palm-facing side ``PALM_CLEARANCE`` off the palm."""
    hl, hb = params.hand_length, params.hand_breadth
    z = PALM_HALF_THICK_HB * hb + shape.half_width + PALM_CLEARANCE
    return np.array([GRASP_X_HL * hl, GRASP_Y_HB * hb, z])


def _add_object(spec: mujoco.MjSpec, world: mujoco.MjsBody, obj: SceneObject,
                centre: np.ndarray) -> None:
    """The free object body at ``centre`` (world) with its geom; the object's friction wins
    its contacts (priority 1), with the hand and, in the lift scene, the table."""
    body = world.add_body(name=constants.OBJECT_BODY, pos=centre.tolist())
    body.add_freejoint(name=constants.OBJECT_JOINT)
    obj.shape.add_geom(
        spec,
        body,
        mesh_name=constants.OBJECT_MESH,
        name=constants.OBJECT_GEOM,
        mass=obj.mass,
        friction=[obj.mu, 0.005, 0.0001],
        priority=1,
        contype=OBJECT_CONTYPE,
        conaffinity=OBJECT_CONAFFINITY,
        condim=3,
        rgba=[0.25, 0.55, 0.85, 1.0],
    )


def build_scene(
    params: HandParams | None = None,
    obj: SceneObject | None = None,
) -> mujoco.MjSpec:
    """Hand + free object at the grasp site + mocap support + floor, lights, cameras."""
    params = HandParams() if params is None else params
    obj = SceneObject(Cylinder()) if obj is None else obj
    if not isinstance(obj, SceneObject):
        raise ValueError(f"obj must be a SceneObject (e.g. CylinderSpec(...)), "
                         f"got {type(obj).__name__}")
    spec = build_hand(params, pos=(0.0, 0.0, HAND_HEIGHT), quat=HAND_QUAT, add_rest_key=False)
    spec.modelname = "grasp_env_scene"
    centre = _palm_to_world(grasp_centre_palm(params, obj.shape))
    world = spec.worldbody

    # Floor, lights
    tex = spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.32, 0.36, 0.40],
        rgb2=[0.26, 0.29, 0.33],
        width=256,
        height=256,
    )
    mat = spec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    world.add_geom(
        name=constants.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.05],
        material="grid",
        contype=ENV_CONTYPE,
        conaffinity=ENV_CONAFFINITY,
    )
    _add_lights(world)

    # Grasp-region centre (world-fixed)
    world.add_site(
        name=constants.GRASP_SITE, pos=centre.tolist(), size=[0.003, 0, 0], group=4,
        rgba=[1, 1, 0, 1]
    )

    # Object
    _add_object(spec, world, obj, centre)

    # Support: mocap column whose top face is the object's bottom at reset.
    top = centre[2] - 0.5 * obj.shape.height
    support = world.add_body(name=constants.SUPPORT_BODY, mocap=True,
                             pos=[centre[0], centre[1], 0.5 * top])
    support.add_geom(
        name=constants.SUPPORT_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[SUPPORT_HALF_XY, SUPPORT_HALF_XY, 0.5 * top],
        density=0.0,  # mocap: its mass plays no role, keep it independent of the size
        contype=ENV_CONTYPE,
        conaffinity=ENV_CONAFFINITY,
        rgba=[0.55, 0.5, 0.45, 1.0],
    )

    # Reset state: hand at its spring rest pose, object upright at the grasp site, support under.
    spec.add_key(
        name=REST_KEY,
        qpos=[*rest_qpos().tolist(), *centre.tolist(), 1.0, 0.0, 0.0, 0.0],
        mpos=[centre[0], centre[1], 0.5 * top],
    )

    # Cameras (all look at the grasp centre)
    _add_camera(world, "front", centre, centre + np.array([0.10, 0.40, 0.12]))
    _add_camera(world, "side", centre, centre + np.array([0.45, 0.02, 0.08]))
    _add_camera(world, "top", centre, centre + np.array([0.0, 0.05, 0.45]))
    _add_camera(world, "closeup", centre, centre + np.array([0.16, 0.16, 0.10]))
    return spec


def _add_lights(world: mujoco.MjsBody) -> None:
    world.add_light(
        name="key_light", pos=[0.3, 0.6, 0.9], dir=[-0.3, -0.6, -0.9], diffuse=[0.8, 0.8, 0.8]
    )
    world.add_light(
        name="fill_light", pos=[-0.4, -0.3, 0.8], dir=[0.4, 0.3, -0.8], diffuse=[0.35, 0.35, 0.35]
    )


def _add_camera(world: mujoco.MjsBody, name: str, target: np.ndarray, eye: np.ndarray) -> None:
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    # MuJoCo cameras look along -z; xyaxes give the camera x (right) and y (up) axes.
    world.add_camera(name=name, pos=eye.tolist(), xyaxes=[*right.tolist(), *up.tolist()])


def reset_scene(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Reset to the ``rest`` keyframe and run ``mj_forward``."""
    mujoco.mj_resetDataKeyframe(model, data, model.key(REST_KEY).id)
    mujoco.mj_forward(model, data)


def object_qpos_slice(model: mujoco.MjModel) -> slice:
    """qpos slice (7: pos, quat) of the object's free joint."""
    adr = int(model.jnt_qposadr[model.joint(constants.OBJECT_JOINT).id])
    return slice(adr, adr + 7)


def place_object(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    pos: np.ndarray | None = None,
    quat: np.ndarray | None = None,
) -> None:
    """Put the object at ``pos``/``quat`` (world; default: the grasp site, upright), at rest."""
    if pos is None:
        site = model.site(constants.GRASP_SITE).id
        pos = model.site_pos[site]
    quat = np.array([1.0, 0.0, 0.0, 0.0]) if quat is None else np.asarray(quat, dtype=float)
    pos = np.asarray(pos, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ValueError(f"pos must be 3 finite numbers, got {pos}")
    if quat.shape != (4,) or not np.all(np.isfinite(quat)) or np.linalg.norm(quat) == 0.0:
        raise ValueError(f"quat must be 4 finite numbers, not all zero, got {quat}")
    data.qpos[object_qpos_slice(model)] = np.concatenate([pos, quat / np.linalg.norm(quat)])
    dadr = int(model.jnt_dofadr[model.joint(constants.OBJECT_JOINT).id])
    data.qvel[dadr : dadr + 6] = 0.0


def support_mocap_id(model: mujoco.MjModel) -> int:
    """Index into ``data.mocap_pos`` of the support."""
    return int(model.body(constants.SUPPORT_BODY).mocapid[0])


def restore_support(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put the support back at its compiled (reset) position."""
    data.mocap_pos[support_mocap_id(model)] = model.body_pos[model.body(constants.SUPPORT_BODY).id]


def release_support(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Move the support far below the floor so only the hand can hold the object."""
    mid = support_mocap_id(model)
    data.mocap_pos[mid] = [data.mocap_pos[mid][0], data.mocap_pos[mid][1], SUPPORT_PARKED_Z]


def set_cylinder_size(
    model: mujoco.MjModel, radius: float, height: float, mass: float | None = None
) -> None:
    """Resize the scene's cylinder in the compiled model (no recompile).

    Afterwards the model equals
    ``build_scene(params, CylinderSpec(radius, height, mass, friction))`` in every field
    that depends on the cylinder (``tests/test_hand_scene.py`` compares every
    numeric model array): the object's geom_size and its bounding volumes (geom_rbound,
    geom_aabb and the body's BVH box ``bvh_aabb``, which the broad/mid phase use to cull
    pairs: stale ones make an enlarged cylinder miss contacts), mass / inertia (solid
    cylinder), the grasp site (moved along the palm normal so the palm clearance is kept),
    the object's initial pose (qpos0, qpos_spring, body_pos, ``rest`` keyframe), the support
    column (size, position, bounding volumes, keyframe mocap position), the cameras (they aim
    at the grasp centre), the derived constants of ``mj_setConst`` and the solver's
    ``stat.meaninertia`` (its tolerance scale) and ``stat.meanmass``. Not updated:
    ``stat.extent``/``center``/``meansize`` (default viewer scale only). Reset data afterwards.
    """
    g = model.geom(constants.OBJECT_GEOM).id
    b = model.body(constants.OBJECT_BODY).id
    old_radius = float(model.geom_size[g, 0])
    obj = SceneObject(Cylinder(radius=radius, height=height),
                      mass=float(model.body_mass[b]) if mass is None else mass)
    shape, m = obj.shape, obj.mass
    writer = shape.bind(model, g)  # any Cylinder binds: the writer keeps no reference size
    writer.write(model, shape, m)
    h = 0.5 * height

    # grasp centre: keep the clearance to the palm (move along the palm normal)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_quat[model.body(constants.PALM_BODY).id])
    normal = rot.reshape(3, 3)[:, 2]
    site = model.site(constants.GRASP_SITE).id
    shift = (radius - old_radius) * normal
    centre = model.site_pos[site] + shift
    model.site_pos[site] = centre
    model.body_pos[b] = centre
    qs = object_qpos_slice(model)
    model.qpos0[qs] = [*centre, 1.0, 0.0, 0.0, 0.0]
    key = model.key(REST_KEY).id
    model.key_qpos[key, qs] = [*centre, 1.0, 0.0, 0.0, 0.0]
    model.qpos_spring[qs] = model.qpos0[qs]
    for name in constants.CAMERAS:  # world-fixed, aimed at the grasp centre: translate with it
        model.cam_pos[model.camera(name).id] += shift

    # support column: top face at the object's bottom
    sb, sg = model.body(constants.SUPPORT_BODY).id, model.geom(constants.SUPPORT_GEOM).id
    top = centre[2] - h
    half = np.array([SUPPORT_HALF_XY, SUPPORT_HALF_XY, 0.5 * top])
    model.geom_size[sg] = half
    new_pos = np.array([centre[0], centre[1], 0.5 * top])
    # The support is massless; the compiler puts a massless body's inertial frame at an
    # offset from its body frame (MuJoCo 4.0.1: ipos = body_pos). Keep that offset: the body's
    # BVH box is expressed in the inertial frame, so ipos and bvh_aabb must move together.
    model.body_ipos[sb] += new_pos - model.body_pos[sb]
    model.body_pos[sb] = new_pos
    mid = support_mocap_id(model)
    model.key_mpos[key, 3 * mid : 3 * mid + 3] = new_pos

    # derived constants (subtree masses, inverse weights used by the constraint solver, camera
    # reference poses). MuJoCo 4.0.1's mj_setConst also recomputes the bounding volumes from
    # geom_size, but that is outside its documented contract, so they are written after it.
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)
    writer.write(model, shape, m)
    model.geom_rbound[sg] = float(np.linalg.norm(half))
    model.geom_aabb[sg] = [0.0, 0.0, 0.0, *half]
    refresh_body_bvh(model, sb)
    _set_mass_statistics(model, data)


def _set_mass_statistics(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """``stat.meanmass`` and ``stat.meaninertia`` as the compiler computes them (at qpos0).

    meaninertia scales the constraint solver's convergence tolerance, so it is dynamics.
    """
    model.stat.meanmass = float(np.mean(model.body_mass[1:]))
    data.qpos[:] = model.qpos0
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_crb(model, data)
    diag = model.M_rowadr + model.M_rownnz - 1
    model.stat.meaninertia = float(np.mean(data.M[diag]))


# ---------------------------------------------------------------- table scene (lift tasks)
#: The table top is the plane z = 0 (world); it is drawn as a square of this half side (m).
TABLE_HALF_SIDE = 0.35
#: Wrist mounting pose (wrist joints at 0) of the table scene: palm orientation as in the
#: hold scene, palm-frame origin at (-GRASP_X_HL * HL, TABLE_HAND_Y, TABLE_HAND_Z) (m), so
#: the grasp-region centre is above and to the side (-y) of the table centre.
TABLE_HAND_Y = -0.20
TABLE_HAND_Z = 0.16
#: Hand-table contacts: time constant 2 x timestep (as the joint limits), near-critical
#: damping, so a hand driven onto the table at the wrist's speed limit sinks < 5 mm
#: (``tests/test_lift_env.py``); ``solmix`` makes these the contact's parameters.
TABLE_SOLREF = (2.0 * TIMESTEP, 1.0)
TABLE_SOLMIX = 1e6
#: Where the table scene's cameras look (world, m): above the table centre, between the
#: resting and the lifted object.
TABLE_VIEW_TARGET = (0.0, 0.0, 0.10)


def table_hand_pos(params: HandParams) -> np.ndarray:
    """Palm-frame origin (world, m) of the table scene's hand at wrist zero."""
    return np.array([-GRASP_X_HL * params.hand_length, TABLE_HAND_Y, TABLE_HAND_Z])


def build_table_scene(
    params: HandParams | None = None,
    obj: SceneObject | None = None,
    wrist: WristLimits | None = None,
) -> mujoco.MjSpec:
    """The hand on a 6-dof wrist (``hand.wrist``) above a table, a free object resting on it
    at the table centre, lights and named cameras (the hold scene's names).

    The table top is a collision plane at z = 0 (plane contacts give a resting object several
    contact points, so a pyramid's base sits flat). It collides with the object and, unlike
    the hold scene's floor, with the hand, so the hand cannot pass through it; table contacts
    are not hand-object contacts (the grasp metrics never see them). Keyframe ``rest``:
    wrist at zero, hand at its spring rest pose, object upright on the table.
    """
    params = HandParams() if params is None else params
    obj = SceneObject(Cylinder()) if obj is None else obj
    if not isinstance(obj, SceneObject):
        raise ValueError(f"obj must be a SceneObject (e.g. CylinderSpec(...)), "
                         f"got {type(obj).__name__}")
    spec = build_hand(params, pos=table_hand_pos(params).tolist(), quat=HAND_QUAT,
                      add_rest_key=False)
    add_wrist(spec, wrist)
    spec.modelname = "grasp_env_table_scene"
    world = spec.worldbody
    mat = spec.add_material(name="table", reflectance=0.05, rgba=[0.55, 0.42, 0.30, 1.0])
    world.add_geom(
        name=constants.TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[TABLE_HALF_SIDE, TABLE_HALF_SIDE, 0.05],
        material=mat.name,
        contype=ENV_CONTYPE,
        conaffinity=ENV_CONAFFINITY | HAND_CONTYPE,
        # hand-table contacts take the table's stiff solref (the weight of the mix)
        solref=list(TABLE_SOLREF),
        solmix=TABLE_SOLMIX,
    )
    _add_lights(world)
    centre = np.array([0.0, 0.0, 0.5 * obj.shape.height])
    _add_object(spec, world, obj, centre)
    spec.add_key(name=REST_KEY,
                 qpos=[*np.zeros(6).tolist(), *rest_qpos().tolist(), *centre.tolist(),
                       1.0, 0.0, 0.0, 0.0])
    target = np.asarray(TABLE_VIEW_TARGET)
    _add_camera(world, "front", target, target + np.array([0.15, -0.55, 0.12]))
    _add_camera(world, "side", target, target + np.array([0.50, 0.02, 0.12]))
    _add_camera(world, "top", target, target + np.array([0.0, 0.05, 0.55]))
    _add_camera(world, "closeup", target, target + np.array([0.22, -0.22, 0.14]))
    return spec
