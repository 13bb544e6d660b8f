"""``assess``: every per-grasp figure the envs and agents use, from one ``Grasp`` and one load.

Why one entry point: the env's reward and the scripted agent need the same chain - epsilon and
force closure, the minimum grip for the load, the tendon tensions that would hold it - and
each used to assemble it from different pieces. ``assess`` composes the mechanics functions;
it knows no task (no env, no object kinds).

Contract (what a caller may rely on):

* ``epsilon`` = ``ferrari_canny(grasp, num_edges, method, backend=backend)`` (method "auto",
  the certified kernel, for the compiled backend; "qhull" for the reference), except that grasps
  that cannot be force closure by their contact count alone - fewer than 3 point contacts,
  fewer than 2 soft ones (their wrenches have rank < 6), fewer than 7 frictionless ones -
  get 0.0 without building a hull; ``force_closure`` = ``epsilon > 0``. Both None when
  ``quality=False``.
* ``grip`` = ``min_grip_forces(grasp, load, num_edges, backend=backend)``: point-contact
  cones; ``load`` is the external wrench on the object (6,) [F (N), M (N m) about the grasp
  centre], e.g. ``[m g, 0, 0, 0]`` for the weight (gravity pointing down).
* ``tensions`` (only with ``statics``): ``statics.tensions(data, bodies, grasp.positions,
  forces, max_tension, backend)``, with ``forces`` = ``grip.forces`` when the grip is
  feasible and zeros otherwise (then they are the tensions that hold the posture alone).
* ``wrench_residual`` (only with ``applied_forces``, the (k, 3) forces on the object):
  ``wrench_residual(grasp.positions, applied_forces, grasp.center, load)``, (6,) N and N m;
  ``load_margin`` = ``load_margin(grasp, applied_forces, load)`` and ``friction_margin`` =
  ``friction_margin(grasp, applied_forces)`` (``grasp_env.mechanics.applied``), None without
  ``applied_forces`` (``load_margin`` also None for a load with no force part).
* ``backend`` ("compiled" | "reference", ``grasp_env.mechanics.backend``) selects every
  step at once: the compiled wrench builder + certified epsilon kernel + dense simplex +
  hinge-chain statics, or numpy + qhull + HiGHS + mj_jac/NNLS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasp_env.mechanics import closure, hull_epsilon
from grasp_env.mechanics.applied import friction_margin, load_margin
from grasp_env.mechanics.backend import check_backend, compiled_twin
from grasp_env.mechanics.checks import as_point, check_num_edges
from grasp_env.mechanics.closure import ferrari_canny
from grasp_env.mechanics.contacts import edge_trig
from grasp_env.mechanics.grasp import MODELS, Grasp
from grasp_env.mechanics.grip import (
    GripResult,
    compiled_grip_result,
    min_grip_forces,
    wrench_residual,
)

#: fewest contacts whose primitive wrenches can have rank 6 (below: epsilon 0 exactly).
MIN_CONTACTS_FOR_CLOSURE = {"frictionless": 7, "point": 3, "soft": 2}


@dataclass(frozen=True)
class GraspQuality:
    """What :func:`assess` found for one grasp and load (fields: see the module contract)."""

    epsilon: float | None
    force_closure: bool | None
    grip: GripResult
    tensions: np.ndarray | None
    wrench_residual: np.ndarray | None
    load_margin: float | None = None
    friction_margin: float | None = None

    @property
    def grip_feasible(self) -> bool:
        return self.grip.feasible

    @property
    def grip_total(self) -> float:
        """Minimum total normal force (N); inf when no forces in the cones balance the load."""
        return self.grip.total_normal_force

    @property
    def grip_forces(self) -> np.ndarray:
        """(k, 3) minimum-grip contact forces on the object (N); zeros when infeasible."""
        if self.grip.feasible:
            return self.grip.forces
        return np.zeros((self.grip.forces.shape[0], 3))


def assess(
    grasp: Grasp,
    load: object,
    *,
    num_edges: int = 8,
    backend: str = "compiled",
    quality: bool = True,
    applied_forces: object = None,
    statics: Any = None,
    data: Any = None,
    bodies: object = None,
    max_tension: object = None,
) -> GraspQuality:
    """Epsilon, force closure, minimum grip, tendon tensions and residual of one grasp.

    ``statics`` is a :class:`grasp_env.mechanics.statics.TendonStatics` of the hand; with it,
    ``data`` (the MuJoCo state) and ``bodies`` (the hand body of each contact) are required.
    ``quality=False`` skips epsilon and force closure (an agent that needs only the grip).
    """
    if not isinstance(grasp, Grasp):
        raise ValueError(f"grasp must be a Grasp, got {type(grasp).__name__}")
    check_backend(backend)
    load = as_point(load, "load", 6)
    epsilon = closure = None
    if quality:
        if grasp.count >= MIN_CONTACTS_FOR_CLOSURE[grasp.model]:
            method = "auto" if backend == "compiled" else "qhull"
            epsilon = float(ferrari_canny(grasp, num_edges=num_edges, method=method,
                                          backend=backend))
        else:
            epsilon = 0.0
        closure = epsilon > 0.0
    grip = min_grip_forces(grasp, load, num_edges=num_edges, backend=backend)
    tensions = None
    if statics is not None:
        if data is None or bodies is None:
            raise ValueError("statics needs data (the MuJoCo state) and bodies (one per contact)")
        forces = grip.forces if grip.feasible else np.zeros((grasp.count, 3))
        tensions = statics.tensions(data, bodies, grasp.positions, forces,
                                    max_tension=max_tension, backend=backend)
    residual = margin = spare = None
    if applied_forces is not None:
        residual = wrench_residual(grasp.positions, applied_forces, grasp.center, load)
        if np.any(load[:3] != 0.0):  # a pure moment has no direction to carry along
            margin = load_margin(grasp, applied_forces, load)
        spare = friction_margin(grasp, applied_forces)
    return GraspQuality(epsilon, closure, grip, tensions, residual, margin, spare)


_F64 = np.dtype(np.float64)


def assess_contacts(
    positions: np.ndarray,
    normals: np.ndarray,
    mu: np.ndarray,
    torsion: np.ndarray,
    center: np.ndarray,
    load: np.ndarray,
    *,
    model: str,
    torque_scale: float,
    statics: Any,
    data: Any,
    bodies: np.ndarray,
    num_edges: int = 8,
) -> GraspQuality:
    """``assess(Grasp(positions, normals, mu, center, model, torsion, torque_scale), load,
    num_edges=num_edges, statics=statics, data=data, bodies=bodies)``, compiled backend, the
    same figures bit for bit (tested), from the raw contact arrays.

    Why: on a per-step grasp the Python between the compiled kernels (building the Grasp,
    the wrenches, the epsilon, grip and statics calls) costs about as much as the kernels;
    here one compiled call (``assess_compiled.assess_pass``) runs them all, and only the answers'
    post-processing (``closure.certified_epsilon``, the NNLS of ``statics.solve_tensions``)
    is Python. Anything off the common case (k = 0, other dtypes or layouts, a value the
    checks doubt, a kernel that cannot certify or needs a larger workspace) goes to
    :func:`assess`, which raises the documented errors.
    """
    twin = compiled_twin("assess")
    k = positions.shape[0] if type(positions) is np.ndarray and positions.ndim == 2 else 0
    if (twin is None or k == 0 or closure.hull_kernel is not hull_epsilon
            or statics is None or data is None or statics.compiled_unsupported is not None
            or type(model) is not str or model not in MODELS or model == "frictionless"
            or not _plain(positions, (k, 3)) or not _plain(normals, (k, 3))
            or not _plain(mu, (k,)) or not _plain(torsion, (k,)) or not _plain(center, (3,))
            or not _plain(load, (6,)) or type(bodies) is not np.ndarray
            or bodies.dtype != np.int64 or bodies.shape != (k,)
            or not bodies.flags.c_contiguous
            or type(torque_scale) is not float or not torque_scale > 0.0
            or not math.isfinite(torque_scale)):
        return _slow(positions, normals, mu, torsion, center, load, model, torque_scale,
                     statics, data, bodies, num_edges)
    m = check_num_edges(num_edges)
    ca, sa = edge_trig(m)
    need_eps = k >= MIN_CONTACTS_FOR_CLOSURE[model]
    per = m if model == "point" else m + 2
    status, w, eps_status, grip_status, lam, normal, forces, b, clears = twin.assess_pass(
        positions, normals, center, mu, torsion, twin.MODEL_CODES[model], torque_scale,
        ca, sa, need_eps, load, *hull_epsilon.workspace_args(k * per), bodies,
        *statics.kernel_inputs(data))
    if status != twin.ASSESS_OK:
        return _slow(positions, normals, mu, torsion, center, load, model, torque_scale,
                     statics, data, bodies, num_edges)
    epsilon = 0.0
    if eps_status == twin.EPA_POSITIVE:
        epsilon = hull_epsilon.kernel_epsilon()
        if not clears:  # near a cut: the reference decides (clear of them it answers epsilon)
            epsilon = float(closure.certified_epsilon(epsilon, w))
    elif eps_status == twin.EPA_UNCERTAIN:
        epsilon = float(closure.uncertified_epsilon(w))
    grip = compiled_grip_result(grip_status, lam, normal, forces, m)
    tensions = statics.solve_tensions(b)
    return GraspQuality(epsilon, epsilon > 0.0, grip, tensions, None)


def _plain(a: object, shape: tuple[int, ...]) -> bool:
    return (type(a) is np.ndarray and a.dtype == _F64 and a.shape == shape
            and a.flags.c_contiguous)


def _slow(positions, normals, mu, torsion, center, load, model, torque_scale, statics, data,
          bodies, num_edges) -> GraspQuality:
    grasp = Grasp(positions, normals, mu, center, model=model, torsion=torsion,
                  torque_scale=torque_scale)
    return assess(grasp, load, num_edges=num_edges, statics=statics, data=data, bodies=bodies)


__all__ = ["MIN_CONTACTS_FOR_CLOSURE", "GraspQuality", "assess", "assess_contacts"]
