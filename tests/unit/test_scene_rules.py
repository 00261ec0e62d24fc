"""The load-time rules across sections (scenes/_rules.py): every section of a scene is used,
or ``scenes.load`` raises a SceneError naming the key path and saying what to do.

Loads only, no renders. Independent numbers: the Kerr horizon r_+ = 1 + sqrt(1 - 0.81) =
1.43589 M and the ergosphere r_E = 1 + sqrt(1 - a^2 cos^2 theta) (2 M on the equator, r_+ on
the axis) for a = 0.9, M = 1; the Schwarzschild photon orbit r = 3 M (where a circular orbit
would move at the speed of light); shape reaches |center| - radius by hand.
"""

import dataclasses
import math
import tomllib

import jax.numpy as jnp
import numpy as np
import pytest

import scenes
from geodesic.rendering._base import AbstractShape, SurfaceHit
from metrics import pytree_dataclass
from scenes import SceneError, load
from scenes._registry import param, register
from scenes.cli import main

# --- test-only shapes with a known bounding sphere (independent of the real shapes) ----------


@register("shape", "_t_rules_ball")
@pytree_dataclass
class _Ball(AbstractShape):
    center: object = param((0.0, 0.0, 0.0), kind="vec3", doc="centre")
    radius: float = param(1.0, kind="float", doc="radius", min=0.0)
    unbounded: bool = param(False, kind="bool", doc="report an infinite radius", static=True)

    def bounding_sphere(self):
        return self.center, math.inf if self.unbounded else self.radius

    def distance_bound(self, position):  # the sphere's surface: | |x - c| - R |
        center = jnp.broadcast_to(jnp.asarray(self.center), position.shape)
        return jnp.abs(jnp.linalg.norm(position - center, axis=-1) - self.radius)

    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 4 * math.pi * self.radius**2


@register("shape", "_t_rules_orb")
@pytree_dataclass
class _Orb(AbstractShape):
    """A shape known only by its bounding sphere (no distance bound)."""

    center: object = param((0.0, 0.0, 0.0), kind="vec3", doc="centre")
    radius: float = param(1.0, kind="float", doc="radius", min=0.0)

    def bounding_sphere(self):
        return self.center, self.radius

    def distance_bound(self, position):
        raise NotImplementedError

    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 4 * math.pi * self.radius**2


@register("shape", "_t_rules_blob")
@pytree_dataclass
class _Blob(AbstractShape):
    """A shape that cannot say where it is (AbstractShape's own bounding_sphere, if any)."""

    size: float = param(1.0, kind="float", doc="size", min=0.0)

    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 1.0


# --- scenes ------------------------------------------------------------------------------

PINHOLE = {
    "type": "pinhole",
    "position": [0.0, -20.0, 0.0],
    "look_at": [0.0, 0.0, 0.0],
    "up": [0.0, 0.0, 1.0],
    "width": 8,
    "height": 4,
}
KERR_CAMERA = {"type": "pinhole", "position": [20.0, "90 deg", "0 deg"], "width": 8, "height": 4}
WORMHOLE_CAMERA = {"type": "pinhole", "position": [6.0, "90 deg", "0 deg"], "width": 8, "height": 4}
SPACETIMES = {
    "minkowski": ({"type": "minkowski"}, PINHOLE),
    "schwarzschild": ({"type": "schwarzschild"}, KERR_CAMERA),
    "kerr": ({"type": "kerr", "spin": 0.9}, KERR_CAMERA),
    "dneg_wormhole": ({"type": "dneg_wormhole"}, WORMHOLE_CAMERA),
    "ellis_wormhole": ({"type": "ellis_wormhole"}, WORMHOLE_CAMERA),
}
WORMHOLES = ("dneg_wormhole", "ellis_wormhole")
BLACK_HOLES = ("schwarzschild", "kerr")
SPHERE = {"type": "sphere", "center": [0.0, 12.0, 0.0], "radius": 1.0}
SECTIONS = {
    "sky": {"sky": {"type": "constant", "radiance": [0.1, 0.2, 0.3]}},
    "disk": {"disk": {"type": "blackbody", "temperature": "4500 K", "outer_radius": 15.0}},
    "shapes": {"shapes": [SPHERE]},
    "bsdfs": {"bsdfs": {"white": {"type": "lambertian"}}},
}


def _tree(spacetime="kerr", camera=None, **sections):
    table, default_camera = SPACETIMES[spacetime]
    tree = {
        "spacetime": dict(table),
        "camera": dict(default_camera, **(camera or {})),
        "render": {"spp": 1},
    }
    tree.update(sections)
    return tree


def _error(tree, overrides=()) -> SceneError:
    with pytest.raises(SceneError) as info:
        load(tree, overrides)
    return info.value


def _present(scene, section) -> bool:
    if section == "sky":
        return scene.sky is not None and scene.source["sky"]["type"] == "constant"
    if section == "disk":
        return scene.disk is not None
    if section == "shapes":
        return len(scene.objects) == 1
    return "white" in scene.source.get("bsdfs", {})


def _real_shapes_have_bounding_spheres() -> bool:
    from scenes.shapes import Sphere

    try:
        Sphere().bounding_sphere()
    except (AttributeError, NotImplementedError, TypeError):
        return False
    return True


#: the combinations that must be refused (all others load, the section in the Scene)
REFUSED = {("disk", "minkowski"), ("disk", "dneg_wormhole"), ("disk", "ellis_wormhole")}


@pytest.mark.parametrize("spacetime", list(SPACETIMES))
@pytest.mark.parametrize("section", list(SECTIONS))
def test_every_section_in_every_spacetime_is_used_or_refused(section, spacetime):
    tree = _tree(spacetime, **SECTIONS[section])
    refused = (section, spacetime) in REFUSED
    if (
        section == "shapes"
        and spacetime != "minkowski"
        and not _real_shapes_have_bounding_spheres()
    ):
        refused = True  # a shape that cannot say where it is is refused, not dropped
    if not refused:
        assert _present(load(tree), section)
        return
    error = _error(tree)
    assert error.key_path is not None and error.key_path.split("[")[0].split(".")[0] == section
    assert section in error.message


# --- the camera: one table for every spacetime (scenes/cameras/_camera.py) --------------------

#: one camera table; only [spacetime] and the position change between the spacetimes
SAME_CAMERA = {
    "type": "pinhole",
    "look_at": "center",
    "fov": "50 deg",
    "width": 8,
    "height": 4,
    "frame": "static",
}
POSITIONS = {
    "minkowski": [0.0, 0.0, 20.0],
    "schwarzschild": [20.0, "90 deg", "0 deg"],
    "kerr": [20.0, "90 deg", "0 deg"],
    "dneg_wormhole": [20.0, "90 deg", "0 deg"],
    "ellis_wormhole": [20.0, "90 deg", "0 deg"],
}
CONCRETE = {
    "minkowski": "PinholeCamera",
    "schwarzschild": "KerrCamera",
    "kerr": "KerrCamera",
    "dneg_wormhole": "WormholeCamera",
    "ellis_wormhole": "WormholeCamera",
}


@pytest.mark.parametrize("spacetime", list(SPACETIMES))
@pytest.mark.parametrize("projection", ["pinhole", "equirectangular"])
def test_the_same_camera_table_works_in_every_spacetime(spacetime, projection):
    camera = dict(SAME_CAMERA, type=projection, position=POSITIONS[spacetime])
    if projection == "equirectangular":
        del camera["fov"]
    scene = load(dict(_tree(spacetime), camera=camera))
    built = scene.camera
    expected = (
        CONCRETE[spacetime]
        if projection == "pinhole" or spacetime != "minkowski"
        else "FlatEquirectangularCamera"
    )
    assert type(built).__name__ == expected
    assert (built.width, built.height) == (8, 4)
    if projection == "pinhole":
        assert built.fov == pytest.approx(math.radians(50.0), rel=1e-15)
    if spacetime == "minkowski":
        np.testing.assert_array_equal(built.position, [0.0, 0.0, 20.0])
        np.testing.assert_array_equal(built.look_at, [0.0, 0.0, 0.0])  # "center": the origin
    else:
        first = built.r if spacetime in BLACK_HOLES else built.l
        assert (first, built.theta, built.phi) == (20.0, math.pi / 2, 0.0)
        assert built.look_at == "center" and built.projection == projection
    if spacetime in BLACK_HOLES:
        assert built.frame == "static"
        assert built.spin == (0.9 if spacetime == "kerr" else 0.0)  # from [spacetime]
    source = scene.source["camera"]
    assert source["type"] == projection and source["position"] == POSITIONS[spacetime]
    # the resolved table (the spacetime's defaults filled in) loads again to the same camera
    again = load(tomllib.loads(scenes.dump_scene(scene)))
    assert again.source == scene.source and type(again.camera) is type(built)
    for field in dataclasses.fields(built):
        if field.name != "metric":
            np.testing.assert_array_equal(
                np.asarray(getattr(again.camera, field.name)),
                np.asarray(getattr(built, field.name)),
            )


def test_the_camera_of_each_spacetime_loads():
    for name in SPACETIMES:
        scene = load(_tree(name))
        assert scene.camera.width == 8
    assert load(_tree("kerr")).camera.spin == 0.9  # copied from [spacetime]


def test_defaults_are_each_spacetimes_own():
    flat = load({"camera": {"type": "pinhole"}}).camera
    np.testing.assert_array_equal(flat.position, [0.0, 0.0, 5.0])
    np.testing.assert_array_equal(flat.up, [0.0, 1.0, 0.0])
    assert (flat.width, flat.height) == (256, 256)
    assert flat.fov == pytest.approx(math.radians(40.0), rel=1e-15)
    hole = load({"spacetime": {"type": "kerr", "spin": 0.5}, "camera": {"type": "pinhole"}})
    assert (hole.camera.r, hole.camera.theta, hole.camera.frame) == (6.03, math.pi / 2, "zamo")
    assert (hole.camera.width, hole.camera.height) == (256, 128)
    assert hole.camera.fov == pytest.approx(math.radians(60.0), rel=1e-15)
    assert hole.source["camera"]["position"] == [6.03, math.pi / 2, 0.0]
    assert hole.source["camera"]["frame"] == "zamo"
    throat = load({"spacetime": {"type": "ellis_wormhole"}, "camera": {"type": "pinhole"}})
    assert (throat.camera.l, throat.camera.theta) == (6.255, math.pi / 2)


def test_every_preset_still_loads():
    for name, _ in scenes.list_presets():
        scene = load(name)
        assert scene.source["camera"]["type"] in ("pinhole", "equirectangular", "thin_lens")
        assert "position" in scene.source["camera"]


@pytest.mark.parametrize(
    "old,spacetime,new_type,position",
    [
        (
            {
                "type": "kerr",
                "r": 74.1,
                "theta": "86.57 deg",
                "phi": "0 deg",
                "frame": "zamo",
                "projection": "pinhole",
                "fov": "40 deg",
            },
            "kerr",
            "pinhole",
            '[74.1, "86.57 deg", "0 deg"] (r, theta, phi)',
        ),
        (
            {"type": "kerr", "r": 6.03, "projection": "equirectangular"},
            "kerr",
            "equirectangular",
            '[6.03, "90 deg", "0 deg"] (r, theta, phi)',
        ),
        (
            {"type": "wormhole", "l": -6.255, "theta": 1.2},
            "dneg_wormhole",
            "pinhole",
            '[-6.255, 1.2, "0 deg"] (l, theta, phi)',
        ),
    ],
)
def test_old_camera_types_name_the_new_spelling(old, spacetime, new_type, position):
    error = _error(dict(_tree(spacetime), camera=old))
    assert error.key_path == "camera.type" and f'found "{old["type"]}"' in error.message
    assert f'camera type "{old["type"]}" is gone' in error.message
    assert f'write type = "{new_type}" (its projection) and position = {position}' in error.message
    # what the message says to write loads
    fixed = {
        key: value
        for key, value in old.items()
        if key not in ("r", "l", "theta", "phi", "projection")
    }
    fixed["type"] = new_type
    fixed["position"] = [
        old.get("r", old.get("l")),
        old.get("theta", "90 deg"),
        old.get("phi", "0 deg"),
    ]
    assert load(dict(_tree(spacetime), camera=fixed))


def test_old_look_direction_and_spin_are_rewritten_in_the_message():
    old = {
        "type": "kerr",
        "r": 20.0,
        "look_at": "direction",
        "look_direction": [0, 0, 1],
        "spin": 0.9,
    }
    error = _error(dict(_tree("kerr"), camera=old))
    assert "look_at = [0, 0, 1] (the direction)" in error.message
    assert "remove spin" in error.message


@pytest.mark.parametrize(
    "key,hint",
    [
        ("r", "position = [r, theta, phi]"),
        ("l", "position = [l, theta, phi]"),
        ("projection", 'type = "pinhole" or "equirectangular"'),
        ("look_direction", "look_at = [x, y, z]"),
        ("spin", "takes the spin from [spacetime]"),
    ],
)
def test_old_keys_in_a_new_table_say_what_replaces_them(key, hint):
    error = _error(_tree("kerr", camera={key: 1.0}))
    assert error.key_path == f"camera.{key}" and hint in error.message


def test_cli_exits_2_on_an_old_camera_type(tmp_path, capsys):
    scene = tmp_path / "old.toml"
    scene.write_text(
        '[spacetime]\ntype = "kerr"\nspin = 0.9\n\n[camera]\ntype = "kerr"\n'
        'r = 74.1\ntheta = "86.57 deg"\n'
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "x.exr"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "old.toml:6: camera.type:" in err
    assert 'position = [74.1, "86.57 deg", "0 deg"]' in err


@pytest.mark.parametrize("spacetime", ["kerr", "dneg_wormhole"])
def test_thin_lens_in_curved_space_is_refused(spacetime):
    error = _error(_tree(spacetime, camera={"type": "thin_lens", "aperture": 0.1}))
    assert error.key_path == "camera.type"
    assert "thin_lens in curved spacetime is not supported yet; use pinhole" in error.message


@pytest.mark.parametrize(
    "spacetime,camera,key",
    [
        ("minkowski", {"position": [0.0, "90 deg", 3.0]}, "camera.position[1]"),
        ("kerr", {"position": ["20 deg", "90 deg", "0 deg"]}, "camera.position[0]"),
        ("kerr", {"position": [20.0, "2 M", "0 deg"]}, "camera.position[1]"),
        ("kerr", {"position": [20.0, "200 deg", "0 deg"]}, "camera.position[1]"),
        ("kerr", {"position": [20.0, "90 degs", "0 deg"]}, "camera.position[1]"),
        ("kerr", {"position": [20.0, "90 deg"]}, "camera.position"),
        ("minkowski", {"frame": "circular-orbit"}, "camera.frame"),
        ("ellis_wormhole", {"frame": "circular-orbit"}, "camera.frame"),
        ("minkowski", {"speed": 0.5}, "camera.speed"),
        ("minkowski", {"direction": [1.0, 0.0, 0.0]}, "camera.direction"),
        ("minkowski", {"look_at": [0.0, -20.0, 0.0]}, "camera.look_at"),
        ("minkowski", {"up": [0.0, 1.0, 0.0]}, "camera.up"),
        ("kerr", {"look_at": [0.0, 0.0, 0.0]}, "camera.look_at"),
        ("kerr", {"look_at": "centre"}, "camera.look_at"),
        ("kerr", {"type": "equirectangular", "fov": "90 deg"}, "camera.fov"),
    ],
)
def test_camera_keys_that_do_not_fit_the_spacetime_are_refused(spacetime, camera, key):
    assert _error(_tree(spacetime, camera=camera)).key_path == key


def test_wormhole_cameras_move_in_the_static_frame_and_zamo_is_the_same_observer():
    moving = load(_tree("dneg_wormhole", camera={"speed": 0.5, "direction": [-1, 0, 0]}))
    assert moving.camera.speed == 0.5
    np.testing.assert_array_equal(moving.camera.direction, [-1.0, 0.0, 0.0])
    assert load(_tree("ellis_wormhole", camera={"frame": "zamo", "speed": 0.3})).camera.speed == 0.3


def test_look_at_a_direction_on_the_camera_legs():
    camera = load(_tree("kerr", camera={"look_at": [0.0, 0.0, 1.0]})).camera
    assert camera.look_at == "direction"
    np.testing.assert_array_equal(camera.look_direction, [0.0, 0.0, 1.0])


# --- rule 2: where the black-hole camera may be ----------------------------------------------


def _at(r, theta="90 deg"):
    return {"position": [r, theta, "0 deg"]}


def test_camera_inside_the_horizon_gives_r_plus():
    error = _error(_tree("kerr", camera=_at(1.2)))
    assert error.key_path == "camera.position"
    assert (
        "r > r_+ = 1.43589 M" in error.message and 'found [1.2, "90 deg", "0 deg"]' in error.message
    )
    assert "inside the horizon" in error.message and "place it at r > 1.43589 M" in error.message
    assert _error(_tree("schwarzschild", camera=_at(2.0))).key_path == "camera.position"
    assert load(_tree("kerr", camera=_at(1.5))).camera.r == 1.5  # zamo between r_+ and r_E


def test_static_camera_in_the_ergoregion_is_told_to_use_zamo():
    error = _error(_tree("kerr", camera={**_at(1.8), "frame": "static"}))
    assert error.key_path == "camera.frame" and 'found "static"' in error.message
    assert "static observers do not exist inside the ergoregion" in error.message
    assert "= 2 M here" in error.message and 'use frame = "zamo"' in error.message
    # the ergosphere touches the horizon on the axis: r = 1.8 M is outside it there
    assert load(_tree("kerr", camera={**_at(1.8, "0 deg"), "frame": "static"}))
    assert load(_tree("kerr", camera={**_at(2.01), "frame": "static"}))


def test_circular_orbit_camera_inside_the_photon_orbit_is_refused():
    error = _error(_tree("schwarzschild", camera={**_at(2.9), "frame": "circular-orbit"}))
    assert error.key_path == "camera.frame" and "no circular orbit exists" in error.message
    assert load(_tree("schwarzschild", camera={**_at(3.1), "frame": "circular-orbit"}))
    # a = 0.9: the prograde photon orbit is at 1.5579 M (BPT72 Eq. 2.18)
    error = _error(_tree("kerr", camera={**_at(1.5), "frame": "circular-orbit"}))
    assert error.key_path == "camera.frame" and "r_ph = 1.55785 M" in error.message
    assert load(_tree("kerr", camera={**_at(1.6), "frame": "circular-orbit"}))


def test_black_hole_mass_other_than_one_is_refused():
    tree = _tree("kerr")
    tree["spacetime"]["mass"] = 2.0
    error = _error(tree)
    assert error.key_path == "spacetime.mass" and "set mass = 1" in error.message


def test_camera_spin_is_no_camera_key():
    # the spin is [spacetime]'s alone: a camera.spin (of the old kerr camera) is refused
    error = _error(_tree("kerr", camera={"spin": 0.9}))
    assert error.key_path == "camera.spin" and "remove camera.spin" in error.message


@pytest.mark.parametrize(
    "camera,key",
    [
        ({"frame": "static", "speed": 0.3}, "speed"),
        ({"frame": "circular-orbit", "direction": [1.0, 0.0, 0.0]}, "direction"),
    ],
)
def test_camera_keys_that_the_camera_ignores_are_refused(camera, key):
    error = _error(_tree("kerr", camera=camera))
    assert error.key_path == f"camera.{key}" and "would be ignored" in error.message
    assert load(_tree("kerr", camera={"frame": "zamo", "speed": 0.3}))
    assert load(_tree("kerr", camera={"type": "equirectangular", "width": 8}))
    # fov with the full-sky projection is no key of it
    error = _error(_tree("kerr", camera={"type": "equirectangular", "fov": "90 deg"}))
    assert error.key_path == "camera.fov"


# --- rule 3: shapes in curved space --------------------------------------------------------


def _ball(center, radius=1.0, **more):
    return {"type": "_t_rules_ball", "center": center, "radius": radius, **more}


def test_shape_outside_two_m_loads():
    scene = load(_tree("kerr", shapes=[_ball([0.0, 12.0, 0.0])]))
    assert len(scene.objects) == 1
    assert load(_tree("schwarzschild", shapes=[_ball([0.0, 0.0, 3.5], 1.0)])).objects


@pytest.mark.parametrize("spacetime", BLACK_HOLES)
@pytest.mark.parametrize(
    "center,radius,reach",
    [
        ([0.0, 2.5, 0.0], 1.0, "1.5"),  # straddles
        ([0.0, 0.0, 0.5], 0.5, "0"),  # inside
        ([0.0, 0.0, 0.0], 1.5, "1.5"),  # shell, small
        ([3.0, 0.0, 0.0], 1.0, "2"),
    ],
)  # touches
def test_shape_reaching_two_m_names_its_index_and_reach(spacetime, center, radius, reach):
    shapes = [_ball([0.0, 12.0, 0.0]), _ball(center, radius)]
    error = _error(_tree(spacetime, shapes=shapes))
    assert error.key_path == "shapes[1]"
    assert f"reaches r = {reach} M" in error.message
    assert "must stay outside r = 2 M" in error.message and "move it out" in error.message


def test_shell_around_the_hole_with_its_surface_outside_two_m_loads():
    # the surface is at r = 8 M although the bounding sphere contains the hole
    assert load(_tree("schwarzschild", shapes=[_ball([0.0, 0.0, 0.0], 8.0)])).objects
    assert load(_tree("kerr", shapes=[_ball([0.0, 0.5, 0.0], 8.0)])).objects
    # known only by its bounding sphere, the same shell may reach the hole: refused
    error = _error(_tree("kerr", shapes=[{"type": "_t_rules_orb", "radius": 8.0}]))
    assert error.key_path == "shapes[0]" and "reaches r = 0 M" in error.message
    if _real_shapes_have_bounding_spheres():
        shell = {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 8.0, "flip_normals": True}
        assert load(_tree("schwarzschild", shapes=[shell])).objects


def test_unbounded_shape_in_curved_space_is_refused():
    error = _error(_tree("kerr", shapes=[_ball([0.0, 12.0, 0.0], unbounded=True)]))
    assert error.key_path == "shapes[0]" and "unbounded" in error.message
    # the real infinite plane: refused (unbounded, or no bounding sphere yet) either way
    plane = {"type": "plane", "point": [0.0, 0.0, -10.0], "normal": [0.0, 0.0, 1.0]}
    assert _error(_tree("kerr", shapes=[plane])).key_path == "shapes[0]"


def test_shape_without_a_bounding_sphere_in_curved_space_is_refused():
    error = _error(_tree("schwarzschild", shapes=[{"type": "_t_rules_blob"}]))
    assert error.key_path == "shapes[0]" and "bounding_sphere" in error.message
    assert load(_tree("minkowski", shapes=[{"type": "_t_rules_blob"}])).objects  # flat: fine


@pytest.mark.parametrize("spacetime", WORMHOLES)
def test_shapes_in_a_wormhole_stay_outside_the_throat(spacetime):
    # (the rule of d1289ae: shapes in the upper universe, at areal radius r > rho = 1)
    assert load(_tree(spacetime, shapes=[_ball([0.0, 12.0, 0.0])])).objects
    error = _error(_tree(spacetime, shapes=[_ball([0.0, 12.0, 0.0]), _ball([0.0, 1.5, 0.0])]))
    assert error.key_path == "shapes[1]" and "the throat is at r = 1" in error.message


def test_shapes_in_curved_space_need_the_jax_backend():
    tree = _tree("kerr", shapes=[_ball([0.0, 12.0, 0.0])])
    tree["render"]["backend"] = "torch"
    error = _error(tree)
    assert error.key_path == "render.backend" and 'set render.backend = "jax"' in error.message
    tree["shapes"] = []
    assert load(tree).settings.backend == "torch"  # no shapes: torch is fine


# --- rule 4: disks -------------------------------------------------------------------------


@pytest.mark.parametrize("spacetime", ("minkowski",) + WORMHOLES)
def test_disk_without_a_black_hole_is_refused(spacetime):
    error = _error(_tree(spacetime, **SECTIONS["disk"]))
    assert error.key_path == "disk" and "needs a black-hole spacetime" in error.message


# --- rule 5: [render] keys the spacetime's renderer never reads ------------------------------


@pytest.mark.parametrize(
    "spacetime,key,value",
    [
        ("minkowski", "beams", False),
        ("minkowski", "escape_radius", 50.0),
        ("minkowski", "beam_radius_pixels", 1.0),
        ("minkowski", "max_crossings", 1),
        ("minkowski", "wormhole_fast_path", False),
        ("kerr", "wormhole_fast_path", False),
        ("ellis_wormhole", "bounce_channels", True),
        ("dneg_wormhole", "max_crossings", 1),
    ],
)
def test_render_keys_the_renderer_ignores_are_refused(spacetime, key, value):
    tree = _tree(spacetime)
    tree["render"][key] = value
    error = _error(tree)
    assert error.key_path == f"render.{key}" and f"remove render.{key}" in error.message


@pytest.mark.parametrize(
    "spacetime,key,value",
    [
        ("minkowski", "bounce_channels", True),
        ("minkowski", "backend", "torch"),
        ("kerr", "bounce_channels", True),
        ("kerr", "max_depth", 2),
        ("kerr", "max_crossings", 1),
        ("kerr", "beams", False),
        ("kerr", "escape_radius", 50.0),
        ("dneg_wormhole", "wormhole_fast_path", False),
        ("ellis_wormhole", "beams", False),
    ],
)
def test_render_keys_the_renderer_reads_load(spacetime, key, value):
    tree = _tree(spacetime)
    tree["render"][key] = value
    assert getattr(load(tree).settings, key) == value


def test_sky_halves_need_a_wormhole():  # refused by the loader itself
    sky = {"upper": {"type": "constant"}, "lower": {"type": "constant"}}
    assert _error(_tree("kerr", sky=sky)).key_path == "sky"
    scene = load(_tree("ellis_wormhole", sky=sky))
    assert scene.sky is not None and scene.sky_lower is not None
