"""Object shapes: writing a shape into a compiled model equals a fresh compile (so resets need
no recompilation), bounding boxes included, and the shapes validate their dimensions."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_env import constants
from grasp_env.hand.params import HandParams
from grasp_env.hand.scene import build_scene
from grasp_env.shapes import SHAPES, Cylinder, Pyramid, SceneObject, refresh_body_bvh


def _contacts(m, qpos):
    """Hand-object contacts (the support and floor sit elsewhere in a fresh scene)."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    skip = {m.geom(constants.SUPPORT_GEOM).id, m.geom(constants.FLOOR_GEOM).id}
    return sorted((tuple(d.contact.geom[i]), round(float(d.contact.dist[i]), 6),
                   tuple(np.round(d.contact.pos[i], 6))) for i in range(d.ncon)
                  if not skip & set(d.contact.geom[i].tolist()))


def _compare(ref_shape, new: SceneObject):
    params = HandParams()
    m = build_scene(params, obj=SceneObject(ref_shape)).compile()
    g, b = m.geom(constants.OBJECT_GEOM).id, m.body(constants.OBJECT_BODY).id
    ref_shape.bind(m, g).write(m, new.shape, new.mass)  # no mj_setConst: the writer alone
    fresh = build_scene(params, obj=new).compile()
    if np.allclose(fresh.geom_quat[g], [1, 0, 0, 0]):  # else MuJoCo permuted the mesh axes
        for name in ("geom_size", "geom_pos", "geom_aabb"):
            np.testing.assert_allclose(getattr(m, name)[g], getattr(fresh, name)[g], atol=1e-7)
        # the body's BVH box, in the inertial frame (ipos subtracted), as the compiler writes it
        np.testing.assert_allclose(m.bvh_aabb[m.body_bvhadr[b]],
                                   fresh.bvh_aabb[fresh.body_bvhadr[b]], atol=1e-7)
    np.testing.assert_allclose(np.sort(m.body_inertia[b]), np.sort(fresh.body_inertia[b]),
                               rtol=1e-5)
    np.testing.assert_allclose(m.body_ipos[b], fresh.body_ipos[b], atol=1e-7)
    assert m.body_mass[b] == fresh.body_mass[b]
    # same collisions with the closed hand in many object poses
    rng = np.random.default_rng(0)
    adr = int(m.jnt_qposadr[m.joint(constants.OBJECT_JOINT).id])
    lo, hi = m.jnt_range[:19].T
    for _ in range(30):
        q = fresh.qpos0.copy()
        q[:19] = rng.uniform(lo, hi)  # hand joints come first in the model
        q[adr:adr + 3] += rng.normal(0, 0.01, 3)
        quat = rng.normal(size=4)
        q[adr + 3:adr + 7] = quat / np.linalg.norm(quat)
        assert _contacts(m, q) == _contacts(fresh, q)


def test_resized_cylinder_equals_fresh_compile():
    _compare(Cylinder(radius=0.03, height=0.10), SceneObject(Cylinder(0.024, 0.12), mass=0.2))


def test_resized_pyramid_equals_fresh_compile():
    ref = Pyramid(base=0.06, height=0.08, apex_up=False)
    _compare(ref, SceneObject(Pyramid(0.07, 0.065, apex_up=False), mass=0.15))
    _compare(ref, SceneObject(Pyramid(0.05, 0.095, apex_up=False), mass=0.1))


def test_body_bvh_box_is_in_the_inertial_frame():
    """The compiler's body box is geom box - body_ipos: for a pyramid (com off the box
    centre) leaving ipos out puts the box h/4 too high, off the apex."""
    m = build_scene(obj=SceneObject(Pyramid(base=0.06, height=0.08, apex_up=False))).compile()
    b, g = m.body(constants.OBJECT_BODY).id, m.geom(constants.OBJECT_GEOM).id
    compiled = m.bvh_aabb[m.body_bvhadr[b]].copy()
    assert m.body_ipos[b][2] == pytest.approx(0.02)  # h/4: the com is off the box centre
    without_ipos = np.r_[m.geom_pos[g] + m.geom_aabb[g, :3], m.geom_aabb[g, 3:]]
    assert not np.allclose(without_ipos, compiled)
    m.bvh_aabb[m.body_bvhadr[b]] = 0.0
    refresh_body_bvh(m, b)
    np.testing.assert_allclose(m.bvh_aabb[m.body_bvhadr[b]], compiled, atol=1e-12)


def test_writer_refuses_another_shape():
    m = build_scene(obj=SceneObject(Cylinder())).compile()
    w = Cylinder().bind(m, m.geom(constants.OBJECT_GEOM).id)
    with pytest.raises(ValueError, match="Pyramid"):
        w.write(m, Pyramid(), 0.1)
    with pytest.raises(ValueError, match="not a mesh"):
        Pyramid().bind(m, m.geom(constants.OBJECT_GEOM).id)


@pytest.mark.parametrize(("make", "name"), [
    (lambda: Cylinder(radius=0.0), "radius"), (lambda: Cylinder(height=True), "height"),
    (lambda: Pyramid(base="0.05"), "base"), (lambda: Pyramid(apex_up=1), "apex_up"),
    (lambda: SceneObject(Cylinder(), mass=float("nan")), "mass"),
    (lambda: SceneObject("cylinder"), "shape"),
])
def test_shapes_validate_naming_the_field(make, name):
    with pytest.raises(ValueError, match=name):
        make()


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_every_shape_knows_its_size_and_inertia(kind):
    shape = SHAPES[kind]()
    again = shape.resized(shape.size, shape.height)
    assert again == shape and type(again) is type(shape)
    assert shape.half_extent >= max(shape.half_width, 0.5 * shape.height)
    i = shape.inertia(0.2)
    assert i.shape == (3,) and np.all(i > 0) and i[0] == i[1]
    assert SceneObject(shape).info()[shape.size_name] == shape.size
