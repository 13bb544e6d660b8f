"""Tendon tensions T >= 0 that produce a required joint torque: ``-J_t^T T + tau_spring``.

By NNLS, or bounded least squares (BVLS) when tensions have a ceiling; plus the seed's
closed-form special cases (``tau = T d`` and its split over two joints), which the general
form reproduces. Conventions: the ``grasp_env.mechanics.statics`` package docstring.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import lsq_linear, nnls

from grasp_env.mechanics.checks import as_distinct_ids, as_vector
from grasp_env.mechanics.statics.springs import spring_torques
from grasp_env.mechanics.statics.tendon_arms import tendon_moment_arms

__all__ = ["TendonTensionResult", "nonnegative_tensions", "seed_joint_split",
           "seed_tendon_torque", "tendon_tensions_for_torques"]


@dataclass(frozen=True)
class TendonTensionResult:
    """Tendon tensions that best produce a required joint torque.

    ``tensions`` (N, >= 0) for ``tendon_ids``; ``tendon_torques = -J^T T`` (nv-space rows
    ``dof_ids``); ``spring_torques`` the passive part; ``residual = tendon_torques +
    spring_torques - tau_required`` (N m); ``feasible`` when ``|residual|`` is within tolerance.
    """

    tensions: np.ndarray
    residual: np.ndarray
    feasible: bool
    tendon_ids: np.ndarray
    dof_ids: np.ndarray
    tendon_torques: np.ndarray
    spring_torques: np.ndarray

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def actuator_forces(self) -> np.ndarray:
        """The same tensions as MuJoCo tendon forces (``-T``), e.g. ``ctrl`` for gear-1 motors."""
        return -self.tensions


def tendon_tensions_for_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    tau_required: Sequence[float] | np.ndarray,
    tendon_ids: Sequence[int] | np.ndarray | None = None,
    include_springs: bool = True,
    max_tension: float | Sequence[float] | np.ndarray | None = None,
    dof_ids: Sequence[int] | np.ndarray | None = None,
    rtol: float = 1e-7,
    atol: float = 1e-9,
) -> TendonTensionResult:
    """Non-negative tendon tensions T with ``-J_t^T T + tau_spring = tau_required``.

    ``tau_required`` (N m) is the generalised force the tendons and springs must supply
    together, e.g. ``-(contact torques) - gravity`` for a static grasp, restricted to the rows
    ``dof_ids`` (default: all nv dofs; then ``tau_required`` has length nv, else
    ``len(dof_ids)``).  ``J_t`` is `tendon_moment_arms` at ``data`` (rows ``tendon_ids``,
    default all tendons); ``tau_spring`` = `spring_torques` (zero if ``include_springs`` is
    False).  Solves ``min |A T - b|`` with ``A = -J_t^T``, ``b = tau_required - tau_spring``,
    ``T >= 0`` by ``scipy.optimize.nnls``, or ``0 <= T <= max_tension`` by bounded
    least squares (``lsq_linear``, BVLS).  A torque that only a pushing tendon could give
    leaves a positive residual and ``feasible=False``; the tolerance is
    ``atol + rtol * (|tau_required| + |tau_spring|)``.  With more tendons than independent
    torque directions (co-contraction) the solution is not unique; NNLS returns one of them.
    """
    nv = model.nv
    if model.ntendon == 0:
        raise ValueError("model has no tendons (model.ntendon == 0)")
    tids = (np.arange(model.ntendon) if tendon_ids is None
            else as_distinct_ids(tendon_ids, model.ntendon, "tendon_ids"))
    dids = np.arange(nv) if dof_ids is None else as_distinct_ids(dof_ids, nv, "dof_ids")
    tau_req = as_vector(tau_required, "tau_required", dids.size)
    if not (np.isfinite(rtol) and rtol >= 0 and np.isfinite(atol) and atol >= 0):
        raise ValueError(f"rtol and atol must be finite and >= 0, got {rtol}, {atol}")

    jac = tendon_moment_arms(model, data)[np.ix_(tids, dids)]
    a = -jac.T
    tau_s = spring_torques(model, data)[dids] if include_springs else np.zeros(dids.size)
    b = tau_req - tau_s

    tensions = nonnegative_tensions(a, b, max_tension, tids.size)
    tau_t = a @ tensions
    residual = tau_t + tau_s - tau_req
    scale = np.linalg.norm(tau_req) + np.linalg.norm(tau_s)
    feasible = bool(np.linalg.norm(residual) <= atol + rtol * scale)
    return TendonTensionResult(
        tensions=tensions,
        residual=residual,
        feasible=feasible,
        tendon_ids=tids,
        dof_ids=dids,
        tendon_torques=tau_t,
        spring_torques=tau_s,
    )


def _upper_bounds(max_tension: object, n: int) -> np.ndarray:
    upper = np.broadcast_to(np.asarray(max_tension, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(upper)) or np.any(upper <= 0):
        raise ValueError(f"max_tension must be finite and > 0, got {max_tension!r}")
    return upper


def nonnegative_tensions(a: np.ndarray, b: np.ndarray, max_tension: object, n: int
                          ) -> np.ndarray:
    """argmin |a T - b| over T >= 0 (NNLS), or 0 <= T <= max_tension (BVLS) when given."""
    if max_tension is None:
        tensions, _ = nnls(a, b)
    else:
        upper = _upper_bounds(max_tension, n)
        tensions = lsq_linear(a, b, bounds=(np.zeros(n), upper), method="bvls", tol=1e-14).x
        tensions = np.clip(tensions, 0.0, upper)
    return np.maximum(tensions, 0.0)


def seed_tendon_torque(tension: float | np.ndarray, d: float | np.ndarray) -> np.ndarray:
    """The seed's ``tau = T d`` (section 3.2): tension T (N, >= 0) times moment arm d (m).

    The special case of ``-J_t^T T`` for one tendon with a single coefficient ``-d``.
    """
    t = np.asarray(tension, dtype=float)
    arm = np.asarray(d, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"tension must be finite and >= 0 (a cable cannot push), got {tension}")
    if not np.all(np.isfinite(arm)):
        raise ValueError(f"d must be finite, got {d}")
    return t * arm


def seed_joint_split(
    tau: float | np.ndarray, alpha: float, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """The seed's ``tau_1 = alpha tau, tau_2 = beta tau`` for one tendon over two joints.

    With ``tau = T d`` this is ``-J_t^T T`` for a tendon whose moment arms are
    ``d_1 = alpha d`` and ``d_2 = beta d`` (fixed-tendon coefficients ``-alpha d``,
    ``-beta d``), so the seed's split ratios are ratios of moment arms, not free gains.
    """
    t = np.asarray(tau, dtype=float)
    for name, value in (("tau", t), ("alpha", alpha), ("beta", beta)):
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise ValueError(f"{name} must be finite, got {value}")
    return float(alpha) * t, float(beta) * t
