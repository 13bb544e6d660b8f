"""The object, the hand and the static scenery of any MuJoCo scene, told apart by its tree.

A foreign env names nothing the way ours do (``grasp_env.constants``), so the grasp quality
wrapper works from the model alone: the object is a body the user names; the hand defaults to
every body that is neither the object nor static scenery. Static scenery is the world and the
bodies welded to it or to a mocap body (no joint between them and the world: they do not move,
or move only as the env prescribes) that carry no jointed body either: a table, a floor or our
hold scenes' support is static, while a palm welded to the world with jointed fingers below it
(our hold scenes) or a forearm mount is part of the hand. Errors name the valid choices.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

__all__ = ["body_id", "body_names", "default_hand_bodies", "geom_masks", "hand_body_ids",
           "primitive_half_extent", "static_bodies"]

_PRIMITIVES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): lambda size: float(size[0]),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): lambda size: float(size[0] + size[1]),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): lambda size: float(max(size[0], size[1])),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): lambda size: float(max(size[0], size[1], size[2])),
    int(mujoco.mjtGeom.mjGEOM_BOX): lambda size: float(max(size[0], size[1], size[2])),
}


def body_names(model: mujoco.MjModel) -> list[str]:
    """Every body's name, by id (``""`` for an unnamed body)."""
    return [model.body(b).name for b in range(model.nbody)]


def body_id(model: mujoco.MjModel, name: str, role: str) -> int:
    """The id of body ``name``; a ValueError listing the model's bodies when there is none."""
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) if isinstance(name, str) else -1
    if b < 0:
        valid = ", ".join(repr(n) for n in body_names(model) if n)
        raise ValueError(f"{role} {name!r} is not a body of this model; its bodies: {valid}")
    return int(b)


def static_bodies(model: mujoco.MjModel, object_body: int) -> np.ndarray:
    """(nbody,) bool: the world and the bodies welded to it or to a mocap body that carry no
    jointed body (besides ``object_body``'s subtree, which is never the hand)."""
    weld = model.body_weldid
    welded = (weld == 0) | (model.body_mocapid[weld] >= 0)
    carries_joint = np.zeros(model.nbody, dtype=bool)
    for b in range(1, model.nbody):
        if welded[b] or _descends_from(model, b, object_body):
            continue
        parent = int(model.body_parentid[b])
        while parent > 0:  # every welded ancestor of a jointed body is a mount, not scenery
            carries_joint[parent] = True
            parent = int(model.body_parentid[parent])
    static = welded & ~carries_joint
    static[0] = True
    return static


def _descends_from(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False


def default_hand_bodies(model: mujoco.MjModel, object_body: int) -> np.ndarray:
    """Ids of the bodies that are neither in ``object_body``'s subtree nor static scenery."""
    static = static_bodies(model, object_body)
    return np.array([b for b in range(model.nbody)
                     if not static[b] and not _descends_from(model, b, object_body)],
                    dtype=np.int64)


def hand_body_ids(model: mujoco.MjModel, object_body: int,
                  hand_bodies: Sequence[str] | None) -> np.ndarray:
    """Ids of the named hand bodies (the default of :func:`default_hand_bodies` for None);
    ValueErrors name the valid bodies for a missing name, the object or an empty hand."""
    if hand_bodies is None:
        ids = default_hand_bodies(model, object_body)
    elif isinstance(hand_bodies, str):
        raise ValueError(f"hand_bodies must be a sequence of body names, got {hand_bodies!r}")
    else:
        ids = np.array([body_id(model, name, "hand body") for name in hand_bodies],
                       dtype=np.int64)
        if np.any(ids == object_body):
            raise ValueError(f"hand_bodies include the object body "
                             f"{model.body(object_body).name!r}")
    if ids.size == 0:
        valid = ", ".join(repr(n) for b, n in enumerate(body_names(model))
                          if n and b != object_body)
        raise ValueError(f"no hand bodies: pass hand_bodies, some of {valid}")
    return ids


def geom_masks(model: mujoco.MjModel, object_body: int,
               hand_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(object geom mask (ngeom,) bool, hand geom index (ngeom,) int64: 0 for the hand's
    geoms, -1 elsewhere): the two arrays ``envs.features.hand_object_contacts`` reads."""
    object_mask = model.geom_bodyid == object_body
    hand_geom = np.where(np.isin(model.geom_bodyid, hand_ids), 0, -1).astype(np.int64)
    object_mask.flags.writeable = False
    hand_geom.flags.writeable = False
    return object_mask, hand_geom


def primitive_half_extent(model: mujoco.MjModel, object_body: int) -> float | None:
    """The object's largest half-dimension (m) from its collision geoms, each a primitive
    (sphere, capsule, cylinder, ellipsoid, box): the largest over geoms of the geom's own
    half-dimension plus its centre's distance from the body's com. None when a collision geom
    is not a primitive (a mesh, an SDF, ...) or the object has none."""
    geoms = [g for g in np.flatnonzero(model.geom_bodyid == object_body)
             if model.geom_contype[g] or model.geom_conaffinity[g]]
    extent = None
    for g in geoms:
        half = _PRIMITIVES.get(int(model.geom_type[g]))
        if half is None:
            return None
        offset = math.dist(model.geom_pos[g], model.body_ipos[object_body])
        value = half(model.geom_size[g]) + offset
        extent = value if extent is None else max(extent, value)
    return extent
