"""Which objects the hand can lift from the table: a minimum-grip LP probe (no MuJoCo).

A side grip on an upright object holds it by friction on its side faces. For faces tilted
``a`` from vertical with inward normals pointing down (an apex-up pyramid, ``a < 0`` in
``ObjectShape.side_face_tilt``), squeezing pushes the object down, so a lift needs
``mu cos|a| > sin|a|``; near that bound the squeeze needed grows without limit. The probe asks
``grasp_env.mechanics.min_grip_forces`` for the least total normal force that carries the
weight on four contacts, one on each side face (at the object's mid-height; by symmetry the
radius does not change the answer), with the object's own ``mu``. An object is *liftable*
when that LP is feasible and needs at most ``max_grip_weights`` weights of squeeze; the lift
tasks draw only liftable objects (``tasks.lift``).
"""

from __future__ import annotations

import math

import numpy as np

from grasp_env.mechanics import Grasp, min_grip_forces
from grasp_env.shapes import ObjectShape, SceneObject

__all__ = ["GRAVITY", "lift_grip_weights", "is_liftable"]

#: Standard gravity (m/s^2); the scene's ``opt.gravity`` is (0, 0, -GRAVITY).
GRAVITY = 9.81


def lift_grip_weights(shape: ObjectShape, mu: float, backend: str = "compiled") -> float:
    """Least total normal force (in object weights) of a four-face grip lifting the object;
    inf when no grip on the side faces can (mu too low for the faces' tilt)."""
    tilt = shape.side_face_tilt  # > 0: inward normals up; < 0: down (apex-up pyramid)
    radial = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    r = shape.half_width
    points = np.c_[r * radial, np.zeros(4)]
    normals = np.c_[-math.cos(tilt) * radial, np.full(4, math.sin(tilt))]
    grasp = Grasp(points, normals, np.full(4, mu), np.zeros(3))
    weight = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])  # one unit weight, down
    # backend: the compiled simplex (the env draws objects with it) or the HiGHS reference
    result = min_grip_forces(grasp, weight, backend=backend)
    return result.total_normal_force if result.feasible else math.inf


def is_liftable(obj: SceneObject, max_grip_weights: float) -> bool:
    """True if :func:`lift_grip_weights` of ``obj`` is at most ``max_grip_weights``."""
    return lift_grip_weights(obj.shape, obj.mu) <= max_grip_weights
