"""One hand's tendon statics, built once from the model and evaluated on each state.

:class:`TendonStatics` has both backends: the reference (``mj_jac`` + NNLS/BVLS, the
functions of this package) and the compiled one (``statics_compiled``) that a hand with fixed
tendons, hinge joints and linear joint springs allows.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from grasp_env.mechanics.backend import check_backend, require_compiled_twin
from grasp_env.mechanics.checks import as_distinct_ids
from grasp_env.mechanics.statics.joint_torques import HINGE, contacts_joint_torques
from grasp_env.mechanics.statics.springs import (
    check_linear_springs,
    spring_torques,
    springs_disabled,
)
from grasp_env.mechanics.statics.tendon_arms import tendon_moment_arms
from grasp_env.mechanics.statics.tensions import (
    nonnegative_tensions,
    tendon_tensions_for_torques,
)

__all__ = ["TendonStatics"]

_WRAP_JOINT = int(mujoco.mjtWrap.mjWRAP_JOINT)


class TendonStatics:
    """The tendon statics of one hand: built once from the model, evaluated on each state.

    ``TendonStatics(model, tendon_ids, dof_ids)``; then ``tensions(data, bodies, points,
    forces_on_object)`` gives the tendon tensions T >= 0 that hold the posture in ``data``
    while the fingers (bodies ``bodies[i]``) push the object with ``forces_on_object[i]`` at
    ``points[i]``: ``-J_t^T T + tau_spring = -J_c^T (-f)`` on the hand dofs, by NNLS (BVLS with
    ``max_tension``). Quasi-static: gravity and velocity terms are left out (the hand model
    gravity-compensates its fingers, as in the seed's tendon statics).

    ``backend`` (``grasp_env.mechanics.backend``): "reference" evaluates
    :func:`contacts_joint_torques` (mj_jac) and :func:`tendon_tensions_for_torques` at
    ``data``; "compiled" uses what a hand with only fixed (joint) tendons, hinge joints and
    linear joint springs allows: ``J_t`` constant (computed here), ``tau_j = a_j . ((p - x_j)
    x f)`` over the hinges between each touched body and the world (``statics_compiled.
    hinge_contact_torques``, ~20 us instead of ~300 us) and ``-k (q - q_spring)``.
    ``compiled_unsupported`` says why a model does not allow it (None when it does).
    """

    def __init__(self, model: mujoco.MjModel, tendon_ids: Sequence[int] | np.ndarray,
                 dof_ids: Sequence[int] | np.ndarray) -> None:
        self.model = model
        self.tendon_ids = as_distinct_ids(tendon_ids, model.ntendon, "tendon_ids")
        self.dof_ids = as_distinct_ids(dof_ids, model.nv, "dof_ids")
        joints = model.dof_jntid[self.dof_ids]
        self.qpos_ids = model.jnt_qposadr[joints] + (self.dof_ids - model.jnt_dofadr[joints])
        self.compiled_unsupported = self._unsupported()
        if self.compiled_unsupported is None:
            self._fixed_arms(model)
            self._hinge_chains(model)

    def _unsupported(self) -> str | None:
        m = self.model
        for t in self.tendon_ids:
            adr, num = m.tendon_adr[t], m.tendon_num[t]
            if np.any(m.wrap_type[adr:adr + num] != _WRAP_JOINT):
                return f"tendon {t} is not a fixed tendon: its Jacobian varies"
        if np.any(m.tendon_stiffness[self.tendon_ids] != 0):
            return "tendon springs are not modelled by the compiled statics"
        try:
            check_linear_springs(m)
        except ValueError as exc:
            return str(exc)
        for j in m.dof_jntid[self.dof_ids]:
            if int(m.jnt_type[j]) != HINGE:
                return f"hand joint {j} is not a hinge"
        return None

    def _fixed_arms(self, model: mujoco.MjModel) -> None:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        jt = tendon_moment_arms(model, data)[np.ix_(self.tendon_ids, self.dof_ids)]
        self._arms = np.ascontiguousarray(-jt.T)  # (ndof, ntendon): torque per newton
        joints = model.dof_jntid[self.dof_ids]
        self._stiffness = model.jnt_stiffness[joints].copy()
        if springs_disabled(model):
            self._stiffness[:] = 0.0
        self._spring_ref = model.qpos_spring[self.qpos_ids].copy()

    def _hinge_chains(self, model: mujoco.MjModel) -> None:
        """Per body, the hand hinges between it and the world (CSR: adr, num, joint, row)."""
        row_of_dof = {int(d): r for r, d in enumerate(self.dof_ids)}
        adr, num, jnt, row = [], [], [], []
        for b in range(model.nbody):
            adr.append(len(jnt))
            body = b
            while body > 0:
                for j in range(model.body_jntadr[body],
                               model.body_jntadr[body] + model.body_jntnum[body]):
                    d = int(model.jnt_dofadr[j])
                    if d in row_of_dof:
                        jnt.append(j)
                        row.append(row_of_dof[d])
                body = int(model.body_parentid[body])
            num.append(len(jnt) - adr[-1])
        self._chain = tuple(np.array(x, dtype=np.int64) for x in (adr, num, jnt, row))
        self._tau = np.zeros(self.dof_ids.size)

    def _compiled(self) -> None:
        require_compiled_twin("statics")
        if self.compiled_unsupported is not None:
            raise ValueError(f'backend="compiled" is not available: {self.compiled_unsupported}')

    def spring_torques(self, data: mujoco.MjData, backend: str = "compiled") -> np.ndarray:
        """Joint spring torques on the hand dofs (N m)."""
        if check_backend(backend) == "reference":
            return spring_torques(self.model, data)[self.dof_ids]
        self._compiled()
        return -self._stiffness * (data.qpos[self.qpos_ids] - self._spring_ref)

    def contact_torques(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                        forces: np.ndarray, backend: str = "compiled") -> np.ndarray:
        """``sum_i J_p(p_i)^T f_i`` on the hand dofs for forces ``f_i`` ON the bodies."""
        if check_backend(backend) == "reference":
            return contacts_joint_torques(self.model, data, bodies, points, forces)[self.dof_ids]
        self._compiled()
        adr, num, jnt, row = self._chain
        require_compiled_twin("statics").hinge_contact_torques(
            np.ascontiguousarray(bodies, dtype=np.int64),
            np.ascontiguousarray(points, dtype=np.float64),
            np.ascontiguousarray(forces, dtype=np.float64), adr, num, jnt, row, data.xaxis,
            data.xanchor, self._tau)
        return self._tau.copy()

    def tensions(self, data: mujoco.MjData, bodies: np.ndarray, points: np.ndarray,
                 forces_on_object: np.ndarray, max_tension: object = None,
                 backend: str = "compiled") -> np.ndarray:
        """Tendon tensions (N, ``tendon_ids`` order) holding the posture against the contacts.

        The object pushes each finger with -f, so the tendons and springs must supply
        ``-J_c^T(-f)``; ``max_tension`` (scalar or per tendon) bounds T from above.
        """
        if check_backend(backend) == "reference":
            tau = -contacts_joint_torques(self.model, data, bodies, points,
                                          -np.asarray(forces_on_object, dtype=float))
            return tendon_tensions_for_torques(
                self.model, data, tau[self.dof_ids], tendon_ids=self.tendon_ids,
                dof_ids=self.dof_ids, max_tension=max_tension).tensions
        b = self.contact_torques(data, bodies, points, forces_on_object)
        b -= self.spring_torques(data)
        return self.solve_tensions(b, max_tension)

    def solve_tensions(self, torques: np.ndarray, max_tension: object = None) -> np.ndarray:
        """T >= 0 (<= ``max_tension``) with ``-J_t^T T`` closest to ``torques`` (hand dofs, N m:
        the contact torques minus the spring torques), compiled backend's constant ``J_t``."""
        self._compiled()
        return nonnegative_tensions(self._arms, torques, max_tension, self.tendon_ids.size)

    def kernel_inputs(self, data: mujoco.MjData) -> tuple:
        """What ``assess_compiled.assess_pass`` needs of this hand at ``data`` (compiled backend):
        the hinge chains, ``xaxis``/``xanchor``, ``qpos`` with the hand's qpos ids, spring
        stiffness and reference, and the torque buffer."""
        self._compiled()
        adr, num, jnt, row = self._chain
        return (adr, num, jnt, row, data.xaxis, data.xanchor, data.qpos, self.qpos_ids,
                self._stiffness, self._spring_ref, self._tau)
