"""Parametric anthropometric tendon-driven hand (seed: Amanuddin; Parida 2013; Neha 2019).

Model card: ``grasp_env/hand/README.md``.
"""

import os

# Headless rendering by default: MuJoCo picks its GL backend when it is first imported, so this
# only has an effect if nothing imported mujoco before us; an explicit MUJOCO_GL always wins.
os.environ.setdefault("MUJOCO_GL", "egl")

from grasp_env.hand.joints import DOF, JOINTS, JointSpec, joint_names, joint_spec
from grasp_env.hand.kinematics import (
    BASE_SYMBOLIC,
    DH_SYMBOLIC,
    DHTable,
    FKResult,
    base_transform,
    dh_matrix,
    dh_table,
    dh_tables,
    forward_kinematics,
)
from grasp_env.hand.model import REST_KEY, build_hand, rest_qpos
from grasp_env.hand.params import (
    DEFAULT_HAND_BREADTH,
    DEFAULT_HAND_LENGTH,
    FINGERS,
    HandParams,
)
from grasp_env.hand.scene import (
    build_scene,
    build_table_scene,
    grasp_centre_palm,
    object_qpos_slice,
    place_object,
    release_support,
    reset_scene,
    restore_support,
    set_cylinder_size,
    support_mocap_id,
)
from grasp_env.hand.tendons import (
    TENDONS,
    TendonSpec,
    actuator_name,
    ctrl_to_tension,
    joint_stiffness,
    moment_arms,
    tendon_coefficients,
    tension_to_ctrl,
)
from grasp_env.hand.wrist import WRIST_JOINTS, WristLimits, add_wrist
from grasp_env.shapes import (
    Cylinder,
    CylinderSpec,
    ObjectShape,
    Pyramid,
    PyramidSpec,
    SceneObject,
)

__all__ = [
    "BASE_SYMBOLIC",
    "DEFAULT_HAND_BREADTH",
    "DEFAULT_HAND_LENGTH",
    "DH_SYMBOLIC",
    "DOF",
    "FINGERS",
    "JOINTS",
    "REST_KEY",
    "TENDONS",
    "WRIST_JOINTS",
    "Cylinder",
    "CylinderSpec",
    "DHTable",
    "FKResult",
    "HandParams",
    "JointSpec",
    "ObjectShape",
    "Pyramid",
    "PyramidSpec",
    "SceneObject",
    "TendonSpec",
    "WristLimits",
    "actuator_name",
    "add_wrist",
    "base_transform",
    "build_hand",
    "build_scene",
    "build_table_scene",
    "ctrl_to_tension",
    "dh_matrix",
    "dh_table",
    "dh_tables",
    "forward_kinematics",
    "grasp_centre_palm",
    "joint_names",
    "joint_spec",
    "joint_stiffness",
    "moment_arms",
    "object_qpos_slice",
    "place_object",
    "release_support",
    "reset_scene",
    "rest_qpos",
    "restore_support",
    "set_cylinder_size",
    "support_mocap_id",
    "tendon_coefficients",
    "tension_to_ctrl",
]
