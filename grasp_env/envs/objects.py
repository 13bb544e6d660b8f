"""Object randomisation for the grasp tasks: the materials table and validated ranges.

Pure numpy: sampling takes a ``numpy.random.Generator`` (the env's ``self.np_random``) so
episodes are reproducible from the reset seed. The shapes themselves (geometry, inertia,
resizing a compiled model) are ``grasp_env.shapes``.

Materials: the seed (section 2.3) assumes ``mu`` 0.2-0.4 for plastic and metal on the
fingers; rubber (``mu`` ~ 0.8-1.0 on skin-like pads) is added so the task spans an easy
and a hard friction regime. Glass (``mu`` 0.15-0.25, below every v0 material) is for the
candidate v1 rules' wider friction range; the v0 default materials do not include it.
``mu`` is the finger-object coefficient (the object's geom has contact priority, so MuJoCo
uses it for every hand-object contact).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasp_env.shapes import ObjectShape, SceneObject

__all__ = ["FRICTION_LIMITS", "MASS_LIMITS", "MATERIALS", "Material", "ObjectRanges"]

#: Object masses ``mass_range`` may span, kg: from 1 g (a foam or paper object of these sizes
#: weighs about a gram or more) to 10 kg (a solid tungsten cylinder of the largest default
#: size, 35 mm x 130 mm, weighs 9.7 kg). Far outside it the weight underflows or overflows
#: the grip mechanics (1e-200 kg, 1e200 kg).
MASS_LIMITS = (0.001, 10.0)
#: Friction coefficients ``mu_range`` and the materials may span: from 0.01 (ice on ice,
#: lubricated PTFE: about the slipperiest pairs of solids) to 3 (above soft rubber on a clean
#: dry surface, ~1-2; beyond it "friction" stands for adhesion, which a Coulomb contact does
#: not model). Far above it the physics blows up every step (1e200) and the minimum-grip LP
#: that draws the lift tasks' objects loses its precision (above ~1e3).
FRICTION_LIMITS = (0.01, 3.0)


@dataclass(frozen=True)
class Material:
    """A finger-object material: Coulomb friction range and a display colour."""

    name: str
    mu: tuple[float, float]
    rgba: tuple[float, float, float, float]


#: Finger-object friction per material; ``mu`` is drawn uniformly from the range.
MATERIALS: dict[str, Material] = {
    "plastic": Material("plastic", (0.3, 0.4), (0.2, 0.45, 0.85, 1.0)),
    "metal": Material("metal", (0.2, 0.3), (0.7, 0.7, 0.72, 1.0)),
    "rubber": Material("rubber", (0.8, 1.0), (0.15, 0.15, 0.15, 1.0)),
    # below v0's friction (planned for v1; not in the v0 default materials)
    "glass": Material("glass", (0.15, 0.25), (0.75, 0.9, 0.9, 1.0)),
}


@dataclass(frozen=True)
class ObjectRanges:
    """Sampling ranges of one task's objects (validated by ``envs.config``).

    Attributes:
        shape: the task's shape; samples are ``shape.resized(size, height)``.
        size_range: the shape's ``size`` (cylinder radius, pyramid base side), m.
        height_range: m.
        mass_range: kg.
        materials: names from :data:`MATERIALS`, drawn uniformly.
        mu_range: if given, overrides the materials' friction ranges (the material name is
            still drawn and reported).
    """

    shape: ObjectShape
    size_range: tuple[float, float]
    height_range: tuple[float, float]
    mass_range: tuple[float, float]
    materials: tuple[str, ...]
    mu_range: tuple[float, float] | None = None

    def sample(self, rng: np.random.Generator) -> SceneObject:
        """Draw one object (uniform in every range)."""
        size = float(rng.uniform(*self.size_range))
        height = float(rng.uniform(*self.height_range))
        mass = float(rng.uniform(*self.mass_range))
        material = self.materials[int(rng.integers(len(self.materials)))]
        mu_lo, mu_hi = self.mu_range if self.mu_range is not None else MATERIALS[material].mu
        mu = float(rng.uniform(mu_lo, mu_hi))
        return SceneObject(self.shape.resized(size, height), mass=mass, mu=mu,
                           material=material)

    def describe(self) -> dict[str, object]:
        """The resolved ranges, keyed by argument name (``radius_range`` / ``base_range``)."""
        return {f"{self.shape.size_name}_range": self.size_range,
                "height_range": self.height_range, "mass_range": self.mass_range,
                "materials": self.materials, "mu_range": self.mu_range}
