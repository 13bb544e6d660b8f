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

from grasp_env.envs.objects import FRICTION_LIMITS, MATERIALS, ObjectRanges
from grasp_env.mechanics import Grasp, min_grip_forces
from grasp_env.shapes import ObjectShape, SceneObject

__all__ = ["GRAVITY", "easiest_lift", "is_liftable", "lift_grip_weights", "liftability_advice"]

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


def easiest_lift(ranges: ObjectRanges) -> tuple[ObjectShape, float, float]:
    """(shape, mu, squeeze in weights) of the object in ``ranges`` that needs the least
    squeeze: the top of its friction range (mu_range, else the materials') on the steepest
    corner of the size and height ranges (the squeeze falls as mu and the face tilt rise)."""
    if ranges.mu_range is not None:
        mu = ranges.mu_range[1]
    else:
        mu = max(MATERIALS[name].mu[1] for name in ranges.materials)
    corners = [ranges.shape.resized(size, height) for size in ranges.size_range
               for height in ranges.height_range]
    need = [lift_grip_weights(shape, mu) for shape in corners]
    # ties (all inf: no squeeze lifts any corner) go to the steepest faces
    best = min(range(len(corners)), key=lambda i: (need[i], -corners[i].side_face_tilt))
    return corners[best], mu, need[best]


def liftability_advice(ranges: ObjectRanges, max_grip_weights: float) -> str:
    """What to change when too few objects in ``ranges`` are liftable: said from the easiest
    object (:func:`easiest_lift`), so it never advises more friction than
    :data:`~grasp_env.envs.objects.FRICTION_LIMITS` allows or steeper faces on a cylinder."""
    shape, mu, need = easiest_lift(ranges)
    down_tilt = -shape.side_face_tilt  # > 0: inward normals point down (apex-up pyramid)
    tan_a = math.tan(down_tilt)
    easiest = (f"the easiest object ({shape.size_name} {shape.size:.3g} m, height "
               f"{shape.height:.3g} m, mu {mu:g})")
    steeper = "use steeper faces (a smaller base or a taller object)"
    more_mu = mu < FRICTION_LIMITS[1]
    if math.isinf(need):
        fixes = ([f"raise mu above tan a = {tan_a:.3g} (materials, mu_range)"]
                 if tan_a < FRICTION_LIMITS[1] else []) + [steeper]
        return (f"{easiest} cannot be lifted by any squeeze: its side faces tilt a = "
                f"{down_tilt:.3g} rad with inward normals down, and a lift needs mu > tan a = "
                f"{tan_a:.3g}; " + " or ".join(fixes))
    tilted = (f" (faces tilted a = {down_tilt:.3g} rad: the squeeze grows without bound as mu "
              f"falls to tan a = {tan_a:.3g})" if down_tilt > 0 else "")
    fixes = ([f"raise max_grip_weights to at least {need:.3g}" if need > max_grip_weights
              else "raise max_grip_weights"]
             + (["raise mu (materials, mu_range)"] if more_mu else [])
             + ([steeper] if down_tilt > 0 else []))
    if need > max_grip_weights:
        return f"{easiest} needs {need:.3g} weights of squeeze{tilted}; " + " or ".join(fixes)
    return (f"only objects near {easiest}, which needs {need:.3g} weights of squeeze{tilted}, "
            f"are liftable; " + " or ".join(fixes))
