"""Tendon statics on a MuJoCo model: contact forces -> joint torques -> tendon tensions.

Everything here works on any ``mujoco.MjModel`` / ``mujoco.MjData`` pair (no hand is
imported), in SI units: forces in N, torques in N m (hinge) or N (slide), lengths in m,
tendon tensions in N.

Conventions (MuJoCo's, stated once because every sign below follows from them):

* Generalised forces are ``(nv,)`` vectors in MuJoCo's dof order (``qfrc_*`` convention):
  a positive entry pushes the dof towards positive velocity.
* The tendon Jacobian ``J_t = d(ten_length) / dq`` has shape ``(ntendon, nv)``; for a fixed
  tendon its entries are the joint coefficients.  A tendon *force* ``F`` (MuJoCo's sign: a
  positive force lengthens the tendon) gives ``qfrc = J_t^T F``.  A cable can only pull,
  i.e. shorten itself, so a tension ``T >= 0`` is the force ``F = -T`` and produces
  ``tau_tendon = -J_t^T T``.  A tendon motor actuator (gear 1) with ``ctrl = -T``
  reproduces exactly this ``qfrc_actuator`` (tested).
* The seed's moment arm ``d`` (tau = T d) is therefore ``d = -J_t``: the torque per newton
  of tension, positive in the direction the tendon flexes the joint.

``data`` must hold the kinematics of the configuration of interest (call
``mujoco.mj_forward`` or at least ``mj_kinematics`` + ``mj_comPos`` + ``mj_tendon``); the
functions read it and never step the simulation.

The package's modules, by what they compute: ``joint_torques`` (``J^T f`` of contacts and
gravity), ``springs`` (linear spring torques), ``tendon_arms`` (the tendon Jacobian),
``tensions`` (tensions for a required torque, the seed's closed forms), ``tendon_statics``
(:class:`TendonStatics`, one hand's statics with a compiled backend). Everything is
re-exported here.
"""

from grasp_env.mechanics.statics.joint_torques import (
    BALL,
    FREE,
    HINGE,
    SLIDE,
    body_id,
    contact_joint_torques,
    contacts_joint_torques,
    gravity_torques,
    static_holding_torques,
)
from grasp_env.mechanics.statics.springs import (
    joint_spring_torques,
    spring_torques,
    tendon_spring_forces,
)
from grasp_env.mechanics.statics.tendon_arms import tendon_moment_arms
from grasp_env.mechanics.statics.tendon_statics import TendonStatics
from grasp_env.mechanics.statics.tensions import (
    TendonTensionResult,
    seed_joint_split,
    seed_tendon_torque,
    tendon_tensions_for_torques,
)

__all__ = [
    "BALL",
    "FREE",
    "HINGE",
    "SLIDE",
    "TendonStatics",
    "TendonTensionResult",
    "body_id",
    "contact_joint_torques",
    "contacts_joint_torques",
    "gravity_torques",
    "joint_spring_torques",
    "seed_joint_split",
    "seed_tendon_torque",
    "spring_torques",
    "static_holding_torques",
    "tendon_moment_arms",
    "tendon_spring_forces",
    "tendon_tensions_for_torques",
]
