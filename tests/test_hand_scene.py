"""Scene: grasp geometry (the hand can wrap the env's objects), support release, resizing,
export, and headless rendering."""

import struct
import zlib

import mujoco
import numpy as np
import pytest

from grasp_env import constants
from grasp_env.hand import (
    FINGERS,
    TENDONS,
    CylinderSpec,
    HandParams,
    PyramidSpec,
    build_hand,
    build_scene,
    place_object,
    release_support,
    reset_scene,
    set_cylinder_size,
)


def _object_contacts(model, data):
    """Finger (or 'palm') -> total normal force of its contacts with the object."""
    og = model.geom(constants.OBJECT_GEOM).id
    finger_of_body = {model.body(b).id: f for f in FINGERS for b in constants.BODY_NAMES[f]}
    finger_of_body[model.body(constants.PALM_BODY).id] = "palm"
    out: dict[str, float] = {}
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if og not in (c.geom1, c.geom2):
            continue
        other = c.geom2 if c.geom1 == og else c.geom1
        who = finger_of_body.get(int(model.geom_bodyid[other]))
        if who is not None:
            mujoco.mj_contactForce(model, data, i, f6)
            out[who] = out.get(who, 0.0) + f6[0]
    return out


def _close_flexors(model, data, seconds=1.3, ramp=1.0):
    flexors = np.array([t.t_max if t.name.endswith("_flexor") else 0.0 for t in TENDONS])
    for i in range(int(seconds / model.opt.timestep)):
        data.ctrl[:] = -flexors * min(1.0, i * model.opt.timestep / ramp)
        mujoco.mj_step(model, data)


OBJECTS = [
    CylinderSpec(),
    PyramidSpec(apex_up=True),
    PyramidSpec(apex_up=False),
]


@pytest.mark.parametrize("obj", OBJECTS, ids=["cylinder", "pyramid_up", "pyramid_down"])
def test_pulling_flexors_wraps_thumb_and_two_fingers_around_object(obj, hand_params):
    model = build_scene(hand_params, obj).compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    assert _object_contacts(model, data) == {}, "hand must not touch the object at reset"
    _close_flexors(model, data)
    touching = {k for k, v in _object_contacts(model, data).items() if v > 1e-3}
    assert "thumb" in touching
    assert len(touching & {"index", "middle", "ring"}) >= 2, touching


def test_default_cylinder_is_held_against_gravity_after_release():
    model = build_scene().compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    _close_flexors(model, data)
    p0 = data.body(constants.OBJECT_BODY).xpos.copy()
    release_support(model, data)
    flexors = data.ctrl.copy()
    for _ in range(int(2.0 / model.opt.timestep)):
        data.ctrl[:] = flexors
        mujoco.mj_step(model, data)
    drop = p0[2] - data.body(constants.OBJECT_BODY).xpos[2]
    assert drop < 0.005  # slips less than 5 mm in 2 s
    assert {"thumb"} <= set(_object_contacts(model, data))


def test_gravity_pulls_an_ungripped_object_out_of_the_hand():
    """No palm cradle: with zero tension the released object falls away."""
    model = build_scene().compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    z0 = data.body(constants.OBJECT_BODY).xpos[2]
    release_support(model, data)
    for _ in range(int(0.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert z0 - data.body(constants.OBJECT_BODY).xpos[2] > 0.1


def test_reset_puts_object_at_grasp_site_on_support():
    model = build_scene().compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    np.testing.assert_allclose(
        data.body(constants.OBJECT_BODY).xpos, data.site(constants.GRASP_SITE).xpos, atol=1e-12
    )
    assert model.body(constants.SUPPORT_BODY).mocapid[0] >= 0
    for _ in range(250):  # the support alone holds it still
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(
        data.body(constants.OBJECT_BODY).xpos, data.site(constants.GRASP_SITE).xpos, atol=2e-3
    )
    place_object(model, data, pos=data.site(constants.GRASP_SITE).xpos + [0.0, 0.0, 0.01])
    mujoco.mj_forward(model, data)
    site_z = data.site(constants.GRASP_SITE).xpos[2]
    assert data.body(constants.OBJECT_BODY).xpos[2] == pytest.approx(site_z + 0.01)
    for name in constants.CAMERAS:
        model.camera(name)
    for name in constants.LIGHTS:
        model.light(name)
    model.geom(constants.FLOOR_GEOM)


def test_palm_normal_is_horizontal_and_object_upright():
    model = build_scene().compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    palm_rot = data.body(constants.PALM_BODY).xmat.reshape(3, 3)
    normal = palm_rot[:, 2]  # palm frame z = palmar
    assert abs(normal[2]) < 1e-12
    # the object's centre lies on the palmar side
    rel = data.body(constants.OBJECT_BODY).xpos - data.body(constants.PALM_BODY).xpos
    assert rel @ normal > 0.03


def _numeric_model_arrays(model):
    """Every numeric array field of an MjModel, by name."""
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        try:
            value = getattr(model, name)
        except Exception:  # noqa: BLE001 - some attributes are not readable fields
            continue
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            out[name] = value
    return out


#: default CylinderSpec is r 0.03, h 0.12, 0.1 kg: one smaller (mass kept), one larger
RESIZES = [(0.02, 0.08, None), (0.045, 0.16, 0.3)]


@pytest.mark.parametrize("radius,height,mass", RESIZES, ids=["smaller", "larger"])
def test_set_cylinder_size_equals_a_fresh_compile(radius, height, mass):
    model = build_scene(obj=CylinderSpec()).compile()
    before = {k: v.copy() for k, v in _numeric_model_arrays(model).items()}
    set_cylinder_size(model, radius=radius, height=height, mass=mass)
    spec = CylinderSpec(
        radius=radius, height=height, mass=CylinderSpec().mass if mass is None else mass
    )
    ref = build_scene(obj=spec).compile()
    got, want = _numeric_model_arrays(model), _numeric_model_arrays(ref)
    assert set(got) == set(want)
    # the fields the collision pipeline and the dynamics read must all have moved
    g, b = model.geom(constants.OBJECT_GEOM).id, model.body(constants.OBJECT_BODY).id
    assert before["geom_aabb"][g, 3] != model.geom_aabb[g, 3]
    assert before["geom_rbound"][g] != model.geom_rbound[g]
    assert before["bvh_aabb"][model.body_bvhadr[b], 3] != model.bvh_aabb[model.body_bvhadr[b], 3]
    mismatched = []
    for name, want_v in want.items():
        got_v = got[name]
        if got_v.shape != want_v.shape:
            mismatched.append(f"{name}: shape {got_v.shape} != {want_v.shape}")
        elif not np.allclose(got_v, want_v, rtol=1e-9, atol=1e-12):
            mismatched.append(f"{name}: max |diff| {np.max(np.abs(got_v - want_v)):.3g}")
    assert not mismatched, mismatched
    # the fields named in the contract, explicitly (a fresh compile is the reference)
    sb = model.body(constants.SUPPORT_BODY).id
    for field, rows in (
        ("geom_size", g),
        ("geom_aabb", g),
        ("geom_rbound", g),
        ("bvh_aabb", model.body_bvhadr[b]),
        ("bvh_aabb", model.body_bvhadr[sb]),
        ("body_mass", b),
        ("body_inertia", b),
        ("body_pos", [b, sb]),
        ("site_pos", model.site(constants.GRASP_SITE).id),
    ):
        np.testing.assert_allclose(
            getattr(model, field)[rows],
            getattr(ref, field)[rows],
            rtol=1e-9,
            atol=1e-15,
            err_msg=field,
        )
    assert model.stat.meaninertia == pytest.approx(ref.stat.meaninertia, rel=1e-12)
    assert model.stat.meanmass == pytest.approx(ref.stat.meanmass, rel=1e-12)


def test_set_cylinder_size_matches_rebuilt_model():
    model = build_scene(obj=CylinderSpec()).compile()
    set_cylinder_size(model, radius=0.035, height=0.1, mass=0.2)
    ref = build_scene(obj=CylinderSpec(radius=0.035, height=0.1, mass=0.2)).compile()
    # it behaves like the rebuilt one: same state after half a second of grasping
    d1, d2 = mujoco.MjData(model), mujoco.MjData(ref)
    for m, d in ((model, d1), (ref, d2)):
        reset_scene(m, d)
        _close_flexors(m, d, seconds=0.5)
    np.testing.assert_allclose(d1.qpos, d2.qpos, atol=1e-9)
    with pytest.raises(ValueError, match="radius"):
        set_cylinder_size(model, radius=-1.0, height=0.1)
    with pytest.raises(ValueError, match="mass"):
        set_cylinder_size(model, radius=0.03, height=0.1, mass=0.0)
    pyr = build_scene(obj=PyramidSpec()).compile()
    with pytest.raises(ValueError, match="not a cylinder"):
        set_cylinder_size(pyr, radius=0.03, height=0.1)


def _touch_tip_with_enlarged_cylinder(model, data, depth=0.001):
    """Put the object just distal of the most distal fingertip pad so that its surface
    (at the model's current size) penetrates the pad by ``depth``; return the pad geom id."""
    reset_scene(model, data)
    pads = [model.geom(constants.PAD_GEOMS[f]).id for f in FINGERS]
    pad = max(pads, key=lambda p: data.geom_xpos[p][0])  # world +x is distal
    og = model.geom(constants.OBJECT_GEOM).id
    tip, distal, fromto = data.geom_xpos[pad].copy(), np.array([1.0, 0.0, 0.0]), np.zeros(6)
    place_object(model, data, pos=tip + 0.1 * distal)
    mujoco.mj_forward(model, data)
    gap = mujoco.mj_geomDistance(model, data, pad, og, 1.0, fromto)
    place_object(model, data, pos=tip + (0.1 - gap - depth) * distal)
    mujoco.mj_forward(model, data)
    return pad


def _pad_object_contacts(model, data, pad):
    og = model.geom(constants.OBJECT_GEOM).id
    return [
        data.contact[i]
        for i in range(data.ncon)
        if {int(data.contact[i].geom1), int(data.contact[i].geom2)} == {og, pad}
    ]


def test_enlarged_cylinder_touching_a_fingertip_makes_a_contact():
    """The failing case: a fingertip touches only the enlarged surface (the default-size
    cylinder there is far from it), so stale bounding volumes would cull the pair."""
    model = build_scene(obj=CylinderSpec()).compile()
    stale = {f: getattr(model, f).copy() for f in ("geom_aabb", "geom_rbound", "bvh_aabb")}
    old_radius = float(model.geom_size[model.geom(constants.OBJECT_GEOM).id, 0])
    set_cylinder_size(model, radius=0.045, height=0.16)
    data = mujoco.MjData(model)
    pad = _touch_tip_with_enlarged_cylinder(model, data)
    contacts = _pad_object_contacts(model, data, pad)
    assert contacts, "the enlarged cylinder's surface touches the pad but no contact was made"
    assert all(c.dist < 0 for c in contacts)

    # the same pose with the default size is clear of the pad by about the radius difference
    pose = data.qpos.copy()
    small = build_scene(obj=CylinderSpec()).compile()
    ds = mujoco.MjData(small)
    ds.qpos[:] = pose
    mujoco.mj_forward(small, ds)
    fromto = np.zeros(6)
    gap = mujoco.mj_geomDistance(small, ds, pad, small.geom(constants.OBJECT_GEOM).id, 1.0, fromto)
    assert gap > 0.5 * (0.045 - old_radius)
    assert not _pad_object_contacts(small, ds, pad)

    # control: with the pre-resize bounding volumes the collision pipeline culls the pair,
    # so this test sees the bug it guards against
    for field, value in stale.items():
        getattr(model, field)[:] = value
    mujoco.mj_forward(model, data)
    assert not _pad_object_contacts(model, data, pad)


@pytest.mark.parametrize(
    "make,name",
    [
        (lambda: CylinderSpec(radius=0.0), "radius"),
        (lambda: CylinderSpec(height=float("nan")), "height"),
        (lambda: CylinderSpec(mass=-1.0), "mass"),
        (lambda: CylinderSpec(friction=0.0), "friction"),
        (lambda: PyramidSpec(base=-0.01), "base"),
        (lambda: PyramidSpec(height=float("inf")), "height"),
        (lambda: PyramidSpec(apex_up="yes"), "apex_up"),
    ],
)
def test_object_specs_validate(make, name):
    with pytest.raises(ValueError, match=name):
        make()


def test_build_scene_rejects_unknown_object():
    with pytest.raises(ValueError, match="obj"):
        build_scene(obj="sphere")


def test_pyramid_mesh_is_a_square_pyramid():
    spec = PyramidSpec(base=0.05, height=0.07)
    model = build_scene(obj=spec).compile()
    mid = model.mesh(constants.OBJECT_MESH).id
    assert model.mesh_vertnum[mid] == 5
    assert model.body_mass[model.body(constants.OBJECT_BODY).id] == pytest.approx(spec.mass)


@pytest.mark.parametrize("which", ["hand", "scene"])
def test_exported_mjcf_compiles_to_the_same_model(which, tmp_path):
    spec = build_hand() if which == "hand" else build_scene()
    model = spec.compile()
    xml = spec.to_xml()
    again = mujoco.MjModel.from_xml_string(xml)
    for field in ("nq", "nv", "nu", "ntendon", "nbody", "ngeom", "nsite", "nsensor"):
        assert getattr(again, field) == getattr(model, field)
    # MuJoCo's MJCF writer prints 6 significant digits: equal to that precision
    np.testing.assert_allclose(again.jnt_range, model.jnt_range, atol=1e-5)
    np.testing.assert_allclose(again.body_pos, model.body_pos, atol=1e-6)
    np.testing.assert_allclose(again.actuator_ctrlrange, model.actuator_ctrlrange)
    assert again.opt.timestep == model.opt.timestep
    assert int(again.opt.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC)


def _read_png(path):
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", raw[16:24])
    pos, idat = 8, b""
    while pos < len(raw):
        (n,) = struct.unpack(">I", raw[pos : pos + 4])
        tag = raw[pos + 4 : pos + 8]
        if tag == b"IDAT":
            idat += raw[pos + 8 : pos + 8 + n]
        pos += 12 + n
    rows = zlib.decompress(idat)
    img = np.frombuffer(rows, np.uint8).reshape(h, 1 + 3 * w)[:, 1:].reshape(h, w, 3)
    return img


def test_headless_render_png_is_not_blank(tmp_path):
    from grasp_env.hand.__main__ import main

    out = tmp_path / "hand.png"
    assert main(["--render", str(out), "--hand-length", "0.18", "--hand-breadth", "0.08"]) == 0
    img = _read_png(out)
    assert img.shape == (720, 960, 3)
    assert img.std() > 20  # not a flat image
    # the hand's skin colour is present (reddish pixels: r > g > b)
    skin = (img[..., 0] > 150) & (img[..., 0] > img[..., 1] + 20) & (img[..., 1] > img[..., 2])
    assert skin.mean() > 0.01


def test_cli_summary_and_export(tmp_path, capsys):
    from grasp_env.hand.__main__ import main

    xml = tmp_path / "hand.xml"
    assert main(["--summary", "--export", str(xml)]) == 0
    text = capsys.readouterr().out
    for needle in ("index_mcp_flex", "act_thumb_opponens", "Link lengths", "DH tables", "N"):
        assert needle in text
    assert mujoco.MjModel.from_xml_path(str(xml)).nu == len(TENDONS)
    with pytest.raises(SystemExit):
        main(["--hand-length", "-1"])


def test_hand_params_scale_the_scene():
    small = build_scene(HandParams(0.165, 0.072)).compile()
    large = build_scene(HandParams(0.215, 0.1)).compile()
    assert small.body_mass[1:15].sum() < large.body_mass[1:15].sum()
    assert build_hand(HandParams(0.165, 0.072)).compile().nq == 19


@pytest.mark.parametrize("mu", [0.25, 0.8])
def test_hand_object_contacts_use_the_object_friction(mu):
    model = build_scene(obj=CylinderSpec(friction=mu)).compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    _close_flexors(model, data, seconds=0.8)
    og = model.geom(constants.OBJECT_GEOM).id
    hand_contacts = [
        data.contact[i]
        for i in range(data.ncon)
        if og in (data.contact[i].geom1, data.contact[i].geom2)
        and model.geom(constants.FLOOR_GEOM).id not in (data.contact[i].geom1,
                                                        data.contact[i].geom2)
        and model.geom(constants.SUPPORT_GEOM).id not in (data.contact[i].geom1,
                                                          data.contact[i].geom2)
    ]
    assert hand_contacts
    for c in hand_contacts:
        assert c.friction[0] == pytest.approx(mu)
        assert c.dim == 3
    for i in range(len(data.warning)):
        assert data.warning[i].number == 0


def test_touch_sensors_report_the_grasp():
    model = build_scene().compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    mujoco.mj_forward(model, data)
    assert all(data.sensor(s).data[0] == 0.0 for s in constants.TOUCH_SENSORS.values())
    _close_flexors(model, data)
    mujoco.mj_forward(model, data)
    touch = {f: float(data.sensor(constants.TOUCH_SENSORS[f]).data[0]) for f in FINGERS}
    assert touch["thumb"] > 0.1
    assert sum(touch[f] > 0.1 for f in ("index", "middle", "ring")) >= 2
    assert data.sensor(constants.PALM_TOUCH_SENSOR).data[0] >= 0.0
