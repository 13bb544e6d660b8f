"""Where an episode's object starts: the grasp-region centre, jittered (pure numpy).

The object's frame origin (bounding-box centre) is put at the hand's grasp-region centre
(``hand.scene.grasp_centre_palm``: its palm-facing side ``PALM_CLEARANCE`` off the palm), then
jittered uniformly by +-``position_jitter`` per axis (never toward the palm) and yawed by
+-``yaw_jitter`` about the vertical; a shape whose yawed footprint reaches further toward the
palm (a square) is moved out by that much.
"""

from __future__ import annotations

import math

import numpy as np

from grasp_env.hand.params import HandParams
from grasp_env.hand.scene import grasp_centre_palm
from grasp_env.shapes import ObjectShape

__all__ = ["start_pose"]


def start_pose(params: HandParams, shape: ObjectShape, palm_pos: np.ndarray,
               palm_rot: np.ndarray, rng: np.random.Generator, position_jitter: float,
               yaw_jitter: float) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and quaternion (4,) of the object at reset (draws 4 uniforms)."""
    centre = palm_pos + palm_rot @ grasp_centre_palm(params, shape)
    jitter = rng.uniform(-position_jitter, position_jitter, 3)
    jitter[1] = abs(jitter[1])  # world +y points away from the palm: never into it
    yaw = float(rng.uniform(-yaw_jitter, yaw_jitter))
    reach = shape.yaw_reach(yaw)
    if reach != 0.0:
        centre = centre + reach * palm_rot[:, 2]
    quat = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
    return centre + jitter, quat
