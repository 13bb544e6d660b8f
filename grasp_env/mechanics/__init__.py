"""Analytic grasp mechanics: contact models, force closure, Ferrari-Canny quality, grip forces.

A :class:`Grasp` (contacts, model, centre, torque scale; validated once) is what every grasp
function takes; :func:`assess` gives the figures an env or agent needs in one call
(:class:`GraspQuality`; ``assess_contacts``: the same from raw contact arrays in one compiled
pass, for per-step callers); ``load_margin`` and ``friction_margin`` grade the contact forces
actually applied (``applied``; both at once, compiled: ``applied_margins``);
``wrench_residual`` and ``relative_residual`` (``residual``: the same as one number, with its
compiled twin) say how far contact forces are from balancing a load.
``backend="compiled" | "reference"`` selects the compiled twins or the numpy references
(``grasp_env.mechanics.backend``). SI units; conventions in ``grasp``, ``contacts`` and
docs/mechanics.md (normals point into the object, cone edges with unit normal
component, wrench [f, (p - c) x f / rho]). Tendon statics (``TendonStatics``) and inverse
dynamics on a MuJoCo model live in the submodules ``grasp_env.mechanics.statics`` and
``grasp_env.mechanics.dynamics`` (not imported here, so importing the array API does not load
MuJoCo).
"""

from grasp_env.mechanics.applied import applied_margins, friction_margin, load_margin
from grasp_env.mechanics.assess import GraspQuality, assess, assess_contacts
from grasp_env.mechanics.backend import BACKENDS
from grasp_env.mechanics.closure import (
    epsilon_from_wrenches,
    ferrari_canny,
    ferrari_canny_linf,
    ferrari_canny_planar,
    is_force_closure,
    planar_primitive_wrenches,
)
from grasp_env.mechanics.contacts import (
    friction_cone_edges,
    grasp_matrix,
    primitive_wrenches,
    tangent_basis,
)
from grasp_env.mechanics.grasp import Grasp
from grasp_env.mechanics.grip import GripResult, min_grip_forces, wrench_residual
from grasp_env.mechanics.residual import relative_residual

__all__ = [
    "BACKENDS",
    "applied_margins",
    "Grasp",
    "GraspQuality",
    "GripResult",
    "assess",
    "assess_contacts",
    "epsilon_from_wrenches",
    "ferrari_canny",
    "ferrari_canny_linf",
    "ferrari_canny_planar",
    "friction_cone_edges",
    "friction_margin",
    "grasp_matrix",
    "is_force_closure",
    "load_margin",
    "min_grip_forces",
    "planar_primitive_wrenches",
    "primitive_wrenches",
    "relative_residual",
    "tangent_basis",
    "wrench_residual",
]
