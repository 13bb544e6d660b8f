"""Names of everything in the hand/scene model, grouped by finger (one place to look them up).

Plain data (no MuJoCo import). ``tests/test_hand_model.py`` checks that the compiled model uses
exactly these names.
"""

from __future__ import annotations

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring")

JOINT_NAMES: dict[str, tuple[str, ...]] = {
    "thumb": ("thumb_cmc_abd", "thumb_cmc_flex", "thumb_mcp_abd", "thumb_mcp_flex", "thumb_ip"),
    "index": ("index_mcp_abd", "index_mcp_flex", "index_pip", "index_dip"),
    "middle": ("middle_mcp_abd", "middle_mcp_flex", "middle_pip", "middle_dip"),
    "ring": (
        "ring_cmc_abd",
        "ring_cmc_flex",
        "ring_mcp_abd",
        "ring_mcp_flex",
        "ring_pip",
        "ring_dip",
    ),
}
ALL_JOINTS: tuple[str, ...] = tuple(j for f in FINGERS for j in JOINT_NAMES[f])
NUM_JOINTS = len(ALL_JOINTS)  # 19

TENDON_NAMES: dict[str, tuple[str, ...]] = {
    "thumb": (
        "thumb_flexor",
        "thumb_extensor",
        "thumb_opponens",
        "thumb_adductor",
        "thumb_abductor",
    ),
    "index": ("index_flexor", "index_abductor", "index_adductor"),
    "middle": ("middle_flexor", "middle_radial", "middle_ulnar"),
    "ring": ("ring_flexor", "ring_abductor", "ring_adductor", "ring_arch", "ring_arch_release"),
}
ALL_TENDONS: tuple[str, ...] = tuple(t for f in FINGERS for t in TENDON_NAMES[f])
#: One motor per tendon, named ``act_<tendon>``; this order is the model's actuator order.
ACTUATOR_NAMES: dict[str, tuple[str, ...]] = {
    f: tuple(f"act_{t}" for t in TENDON_NAMES[f]) for f in FINGERS
}
ALL_ACTUATORS: tuple[str, ...] = tuple(a for f in FINGERS for a in ACTUATOR_NAMES[f])
NUM_ACTUATORS = len(ALL_ACTUATORS)  # 16
#: Flexor tendons (the ones that close the hand).
FLEXOR_TENDONS: dict[str, str] = {f: f"{f}_flexor" for f in FINGERS}

BODY_NAMES: dict[str, tuple[str, ...]] = {
    "thumb": ("thumb_metacarpal", "thumb_proximal", "thumb_distal"),
    "index": ("index_proximal", "index_middle", "index_distal"),
    "middle": ("middle_proximal", "middle_middle", "middle_distal"),
    "ring": ("ring_metacarpal", "ring_proximal", "ring_middle", "ring_distal"),
}
#: Collision geoms of the links: ``<body>_geom``; fingertip pads: ``<finger>_pad``.
LINK_GEOMS: dict[str, tuple[str, ...]] = {
    f: tuple(f"{b}_geom" for b in BODY_NAMES[f]) for f in FINGERS
}
PAD_GEOMS: dict[str, str] = {f: f"{f}_pad" for f in FINGERS}
FINGERTIP_SITES: dict[str, str] = {f: f"{f}_tip" for f in FINGERS}
TOUCH_SITES: dict[str, str] = {f: f"{f}_touch_site" for f in FINGERS}
TOUCH_SENSORS: dict[str, str] = {f: f"{f}_touch" for f in FINGERS}

PALM_BODY = "palm"
PALM_GEOM = "palm_geom"
PALM_TOUCH_SITE = "palm_touch_site"
PALM_TOUCH_SENSOR = "palm_touch"
#: Site at the wrist origin of the palm frame (x distal, y ulnar, z palmar).
PALM_SITE = "palm_frame"

# Scene (build_scene)
OBJECT_BODY = "object"
OBJECT_GEOM = "object_geom"
OBJECT_JOINT = "object_freejoint"
OBJECT_MESH = "object_mesh"  # pyramid only
SUPPORT_BODY = "support"  # mocap body: move data.mocap_pos away to release the object
SUPPORT_GEOM = "support_geom"
GRASP_SITE = "grasp_site"  # grasp-region centre (world-fixed site)
FLOOR_GEOM = "floor"
CAMERAS: tuple[str, ...] = ("front", "side", "top", "closeup")
LIGHTS: tuple[str, ...] = ("key_light", "fill_light")
# Table scene (build_table_scene): the lift tasks' table top, a collision plane
TABLE_GEOM = "table"
