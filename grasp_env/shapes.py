"""Object shapes the hand grasps: geometry, inertia, bounding volumes, placement, resizing.

One class per shape (:class:`Cylinder`, :class:`Pyramid`), used by the hand scene
(``grasp_env.hand.scene``: which geom to build) and by the envs (how to draw, place and
resize an object every reset), so adding a shape is one class here and nothing else
branches on the kind. :class:`SceneObject` is the physical object: a shape with a mass and
a friction coefficient.

Frames: every shape is upright (axis = z of its body frame), its body frame origin at the
middle of its bounding box. Resizing writes into a *compiled* model (:meth:`ObjectShape.bind`
returns the writer), checked against a fresh compile in ``tests/test_shapes.py``.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

__all__ = [
    "DEFAULT_FRICTION",
    "DEFAULT_MASS",
    "SHAPES",
    "Cylinder",
    "CylinderSpec",
    "ObjectShape",
    "Pyramid",
    "PyramidSpec",
    "SceneObject",
    "ShapeWriter",
    "refresh_body_bvh",
]

#: Default payload: 100 g (seed section 2.5), and a mid-range Coulomb friction.
DEFAULT_MASS = 0.1
DEFAULT_FRICTION = 0.5


def _positive(name: str, value: object) -> float:
    """A finite real number > 0 (bools and strings rejected), else ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


class ShapeWriter(ABC):
    """Writes a shape of the same kind into a compiled model in place (no recompile)."""

    #: mesh id to re-upload to a renderer after a resize, or None (primitive geoms).
    mesh: int | None = None

    @abstractmethod
    def write(self, model: mujoco.MjModel, shape: ObjectShape, mass: float) -> None:
        """Size, bounding volumes, mass, inertia and com of ``shape`` (any size, same kind)."""


class ObjectShape(ABC):
    """An upright object shape. Subclasses are frozen dataclasses of their dimensions (m)."""

    #: the shape's name (``info["object"]["kind"]``).
    kind: ClassVar[str]
    #: name of the horizontal dimension (``radius`` / ``base``) in info and arguments.
    size_name: ClassVar[str]
    height: float

    @property
    def rests_on_support(self) -> bool:
        """True if the shape can stand on the (flat-topped) support column until release."""
        return True

    @property
    @abstractmethod
    def size(self) -> float:
        """The horizontal dimension named :attr:`size_name`, m."""

    @abstractmethod
    def resized(self, size: float, height: float) -> ObjectShape:
        """The same shape with another size and height."""

    @property
    @abstractmethod
    def half_width(self) -> float:
        """Distance from the axis to the surface facing the palm (unrotated), m."""

    @property
    @abstractmethod
    def half_extent(self) -> float:
        """Largest half-dimension about the axis or along it, m (a torque length scale)."""

    @property
    @abstractmethod
    def side_face_tilt(self) -> float:
        """Tilt (rad) of the side faces a grip holds from vertical, positive where their
        inward normals point up (a wedge the squeeze lifts), negative where they point down."""

    @abstractmethod
    def inertia(self, mass: float) -> np.ndarray:
        """Principal moments (kg m^2) of the solid shape about its com, axis along z."""

    def yaw_reach(self, yaw: float) -> float:
        """Extra reach toward the palm (m) when yawed by ``yaw`` about the axis."""
        return 0.0

    @property
    def yaw_period(self) -> float:
        """Smallest yaw (rad) about the axis that maps the shape onto itself (inf: any)."""
        return math.inf

    @abstractmethod
    def add_geom(self, spec: mujoco.MjSpec, body: mujoco.MjsBody, mesh_name: str,
                 **attrs: Any) -> None:
        """Add the shape's one geom (``attrs``: name, mass, friction, ...) to ``body``;
        ``mesh_name`` names its mesh asset where the shape needs one."""

    @abstractmethod
    def bind(self, model: mujoco.MjModel, geom: int) -> ShapeWriter:
        """A writer for ``geom`` of a model compiled with this shape (its reference size)."""


@dataclass(frozen=True)
class Cylinder(ObjectShape):
    """Upright solid cylinder."""

    radius: float = 0.03
    height: float = 0.12

    kind: ClassVar[str] = "cylinder"
    size_name: ClassVar[str] = "radius"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("radius", self.radius))
        object.__setattr__(self, "height", _positive("height", self.height))

    @property
    def size(self) -> float:
        return self.radius

    def resized(self, size: float, height: float) -> Cylinder:
        return Cylinder(radius=size, height=height)

    @property
    def half_width(self) -> float:
        return self.radius

    @property
    def half_extent(self) -> float:
        return max(self.radius, 0.5 * self.height)

    @property
    def side_face_tilt(self) -> float:
        return 0.0  # a vertical wall

    def inertia(self, mass: float) -> np.ndarray:
        ixx = mass * (3.0 * self.radius**2 + self.height**2) / 12.0
        return np.array([ixx, ixx, 0.5 * mass * self.radius**2])

    def add_geom(self, spec: mujoco.MjSpec, body: mujoco.MjsBody, mesh_name: str,
                 **attrs: Any) -> None:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[self.radius, 0.5 * self.height, 0.0], **attrs)

    def bind(self, model: mujoco.MjModel, geom: int) -> ShapeWriter:
        if int(model.geom_type[geom]) != int(mujoco.mjtGeom.mjGEOM_CYLINDER):
            raise ValueError(f"geom {geom} is not a cylinder (the model was not built with a "
                             "Cylinder)")
        return _CylinderWriter(geom)


class _CylinderWriter(ShapeWriter):
    def __init__(self, geom: int) -> None:
        self.geom = geom

    def write(self, model: mujoco.MjModel, shape: ObjectShape, mass: float) -> None:
        if not isinstance(shape, Cylinder):
            raise ValueError(f"a cylinder geom cannot take a {type(shape).__name__}")
        g, r, h = self.geom, shape.radius, 0.5 * shape.height
        model.geom_size[g] = [r, h, 0.0]
        model.geom_rbound[g] = float(np.hypot(r, h))
        model.geom_aabb[g] = [0.0, 0.0, 0.0, r, r, h]
        body = int(model.geom_bodyid[g])
        model.body_mass[body] = mass
        model.body_inertia[body] = shape.inertia(mass)
        refresh_body_bvh(model, body)


@dataclass(frozen=True)
class Pyramid(ObjectShape):
    """Solid square pyramid (a convex mesh): base edge ``base``, apex up or down."""

    base: float = 0.06
    height: float = 0.08
    apex_up: bool = True

    kind: ClassVar[str] = "pyramid"
    size_name: ClassVar[str] = "base"

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", _positive("base", self.base))
        object.__setattr__(self, "height", _positive("height", self.height))
        if not isinstance(self.apex_up, bool):
            raise ValueError(f"apex_up must be a bool, got {self.apex_up!r}")

    @property
    def size(self) -> float:
        return self.base

    @property
    def rests_on_support(self) -> bool:
        """Apex up it stands on its base; a flat-topped column cannot hold an apex."""
        return self.apex_up

    def resized(self, size: float, height: float) -> Pyramid:
        return Pyramid(base=size, height=height, apex_up=self.apex_up)

    @property
    def half_width(self) -> float:
        return 0.5 * self.base

    @property
    def half_extent(self) -> float:
        return max(self.base * math.sqrt(0.5), 0.5 * self.height)

    @property
    def side_face_tilt(self) -> float:
        tilt = math.atan2(self.half_width, self.height)  # apex down: inward normals point up
        return -tilt if self.apex_up else tilt

    def inertia(self, mass: float) -> np.ndarray:
        ixx = mass * (self.base**2 / 20.0 + 3.0 * self.height**2 / 80.0)
        return np.array([ixx, ixx, mass * self.base**2 / 10.0])

    @property
    def yaw_period(self) -> float:
        return 0.5 * math.pi  # a square base

    def yaw_reach(self, yaw: float) -> float:
        """A yawed square reaches ``(b/2)(|cos| + |sin|)`` toward the palm."""
        return 0.5 * self.base * (abs(math.cos(yaw)) + abs(math.sin(yaw)) - 1.0)

    def vertices(self) -> np.ndarray:
        """(5, 3) vertices in the object frame (origin at mid-height of the bounding box)."""
        b, h = 0.5 * self.base, 0.5 * self.height
        s = 1.0 if self.apex_up else -1.0
        return np.array(
            [[b, b, -s * h], [-b, b, -s * h], [-b, -b, -s * h], [b, -b, -s * h], [0, 0, s * h]]
        )

    def add_geom(self, spec: mujoco.MjSpec, body: mujoco.MjsBody, mesh_name: str,
                 **attrs: Any) -> None:
        mesh = spec.add_mesh(name=mesh_name)
        mesh.uservert = self.vertices().reshape(-1).tolist()
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name, **attrs)

    def bind(self, model: mujoco.MjModel, geom: int) -> ShapeWriter:
        return _PyramidWriter(model, geom, self)


class _PyramidWriter(ShapeWriter):
    """The compiled mesh at its reference size; every write scales it from there.

    An axis-aligned scaling S = diag(sb, sb, sh) maps the convex hull to the convex hull, so
    the hull graph stays valid: vertices, bounding boxes and the mesh/geom offsets scale by
    S, face normals by S^-1 (renormalised). Inertia is the solid pyramid's (analytic).
    """

    def __init__(self, model: mujoco.MjModel, geom: int, ref: Pyramid) -> None:
        if int(model.geom_type[geom]) != int(mujoco.mjtGeom.mjGEOM_MESH):
            raise ValueError(f"geom {geom} is not a mesh (the model was not built with a "
                             "Pyramid)")
        if not np.allclose(model.geom_quat[geom], [1.0, 0.0, 0.0, 0.0]):
            raise ValueError("the reference pyramid's mesh frame is rotated (MuJoCo aligned "
                             "its principal axes): use a base/height with distinct moments")
        self.ref = ref
        self.geom = geom
        self.mesh = int(model.geom_dataid[geom])
        mid = self.mesh
        va, vn = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        pa, pn = model.mesh_polyadr[mid], model.mesh_polynum[mid]
        ba, bn = model.mesh_bvhadr[mid], model.mesh_bvhnum[mid]
        na, nn = model.mesh_normaladr[mid], model.mesh_normalnum[mid]
        self.vert, self.poly = slice(va, va + vn), slice(pa, pa + pn)
        self.bvh, self.normal = slice(ba, ba + bn), slice(na, na + nn)
        self.ref_vert = model.mesh_vert[self.vert].astype(np.float64)
        self.ref_polynormal = model.mesh_polynormal[self.poly].copy()
        self.ref_normal = model.mesh_normal[self.normal].astype(np.float64)
        self.ref_bvh = model.bvh_aabb[self.bvh].copy()
        self.ref_mesh_pos = model.mesh_pos[mid].copy()
        self.ref_geom_pos = model.geom_pos[geom].copy()
        self.ref_geom_size = model.geom_size[geom].copy()
        self.ref_aabb = model.geom_aabb[geom].copy()

    def write(self, model: mujoco.MjModel, shape: ObjectShape, mass: float) -> None:
        if not isinstance(shape, Pyramid) or shape.apex_up != self.ref.apex_up:
            raise ValueError(f"this pyramid geom takes a Pyramid(apex_up={self.ref.apex_up}), "
                             f"got {shape!r}")
        g, mid = self.geom, self.mesh
        sb, sh = shape.base / self.ref.base, shape.height / self.ref.height
        s = np.array([sb, sb, sh])
        model.mesh_vert[self.vert] = self.ref_vert * s
        model.mesh_polynormal[self.poly] = _unit_rows(self.ref_polynormal / s)
        model.mesh_normal[self.normal] = _unit_rows(self.ref_normal / s)
        model.bvh_aabb[self.bvh] = self.ref_bvh * np.r_[s, s]
        model.mesh_pos[mid] = self.ref_mesh_pos * s
        model.geom_pos[g] = self.ref_geom_pos * s
        model.geom_size[g] = self.ref_geom_size * s
        model.geom_aabb[g] = self.ref_aabb * np.r_[s, s]
        model.geom_rbound[g] = float(np.linalg.norm(
            np.max(np.abs(model.mesh_vert[self.vert]), axis=0)))
        body = int(model.geom_bodyid[g])
        model.body_mass[body] = mass
        model.body_inertia[body] = shape.inertia(mass)
        model.body_ipos[body] = model.geom_pos[g]  # the com (the mesh is centred on it)
        refresh_body_bvh(model, body)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def refresh_body_bvh(model: mujoco.MjModel, body: int) -> None:
    """The body's BVH box (one node: one geom) from its geom's box, as the compiler writes it.

    The box is expressed in the body's *inertial* frame (checked against fresh compiles in
    ``tests/test_shapes.py``), so the com offset ``body_ipos`` is subtracted. The collision
    mid-phase culls by this box: a stale one makes a moved or enlarged geom miss contacts.
    """
    geoms = np.flatnonzero(model.geom_bodyid == body)
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    if (len(geoms) != 1 or int(model.body_bvhnum[body]) != 1
            or not np.allclose(model.geom_quat[geoms[0]], identity)
            or not np.allclose(model.body_iquat[body], identity)):
        raise ValueError(f"body {body} must hold exactly one geom aligned with its inertial frame")
    g = int(geoms[0])
    aabb = model.geom_aabb[g]
    model.bvh_aabb[model.body_bvhadr[body]] = np.r_[
        model.geom_pos[g] + aabb[:3] - model.body_ipos[body], aabb[3:]]


#: Shape classes by kind.
SHAPES: dict[str, type[ObjectShape]] = {cls.kind: cls for cls in (Cylinder, Pyramid)}


@dataclass(frozen=True)
class SceneObject:
    """A physical object: a shape, its mass (kg), the finger-object Coulomb friction ``mu``
    and, for display, the name of its material."""

    shape: ObjectShape
    mass: float = DEFAULT_MASS
    mu: float = DEFAULT_FRICTION
    material: str = "custom"

    def __post_init__(self) -> None:
        if not isinstance(self.shape, ObjectShape):
            raise ValueError(f"shape must be an ObjectShape (one of {sorted(SHAPES)}), "
                             f"got {type(self.shape).__name__}")
        object.__setattr__(self, "mass", _positive("mass", self.mass))
        object.__setattr__(self, "mu", _positive("mu (friction)", self.mu))

    def info(self) -> dict[str, float | str]:
        """``dict(kind, height, mass, mu, material, <radius|base>)`` (the env's reset info)."""
        d: dict[str, float | str] = {"kind": self.shape.kind, "height": self.shape.height,
                                     "mass": self.mass, "mu": self.mu,
                                     "material": self.material}
        d[self.shape.size_name] = self.shape.size
        return d

    def describe(self) -> dict[str, Any]:
        return {"shape": type(self.shape).__name__, **asdict(self.shape), "mass": self.mass,
                "mu": self.mu, "material": self.material}


def CylinderSpec(radius: float = 0.03, height: float = 0.12, mass: float = DEFAULT_MASS,  # noqa: N802
                 friction: float = DEFAULT_FRICTION) -> SceneObject:
    """Convenience: an upright solid cylinder as a :class:`SceneObject`."""
    return SceneObject(Cylinder(radius=radius, height=height), mass=mass, mu=friction)


def PyramidSpec(base: float = 0.06, height: float = 0.08, mass: float = DEFAULT_MASS,  # noqa: N802
                friction: float = DEFAULT_FRICTION, apex_up: bool = True) -> SceneObject:
    """Convenience: a solid square pyramid as a :class:`SceneObject`."""
    return SceneObject(Pyramid(base=base, height=height, apex_up=apex_up), mass=mass,
                       mu=friction)
