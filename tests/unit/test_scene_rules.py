"""The load-time rules across sections (scenes/_rules.py): every section of a scene is used,
or ``scenes.load`` raises a SceneError naming the key path and saying what to do.

Loads only, no renders. Independent numbers: the Kerr horizon r_+ = 1 + sqrt(1 - 0.81) =
1.43589 M and the ergosphere r_E = 1 + sqrt(1 - a^2 cos^2 theta) (2 M on the equator, r_+ on
the axis) for a = 0.9, M = 1; the Schwarzschild photon orbit r = 3 M (where a circular orbit
would move at the speed of light); shape reaches |center| - radius by hand.
"""

import math

import jax.numpy as jnp
import pytest

import scenes
from geodesic._base import AbstractShape, SurfaceHit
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
        return 4 * math.pi * self.radius ** 2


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
        return 4 * math.pi * self.radius ** 2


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

PINHOLE = {"type": "pinhole", "position": [0.0, -20.0, 0.0], "look_at": [0.0, 0.0, 0.0],
           "up": [0.0, 0.0, 1.0], "width": 8, "height": 4}
KERR_CAMERA = {"type": "kerr", "r": 20.0, "width": 8, "height": 4}
WORMHOLE_CAMERA = {"type": "wormhole", "l": 6.0, "width": 8, "height": 4}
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
    tree = {"spacetime": dict(table), "camera": dict(default_camera, **(camera or {})),
            "render": {"spp": 1}}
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
REFUSED = {("disk", "minkowski"), ("disk", "dneg_wormhole"), ("disk", "ellis_wormhole"),
           ("shapes", "dneg_wormhole"), ("shapes", "ellis_wormhole")}


@pytest.mark.parametrize("spacetime", list(SPACETIMES))
@pytest.mark.parametrize("section", list(SECTIONS))
def test_every_section_in_every_spacetime_is_used_or_refused(section, spacetime):
    tree = _tree(spacetime, **SECTIONS[section])
    refused = (section, spacetime) in REFUSED
    if section == "shapes" and spacetime in BLACK_HOLES and \
            not _real_shapes_have_bounding_spheres():
        refused = True  # a shape that cannot say where it is is refused, not dropped
    if not refused:
        assert _present(load(tree), section)
        return
    error = _error(tree)
    assert error.key_path is not None and error.key_path.split("[")[0].split(".")[0] == section
    assert section in error.message


def test_the_camera_of_each_spacetime_loads():
    for name in SPACETIMES:
        scene = load(_tree(name))
        assert scene.camera.width == 8
    assert load(_tree("kerr")).camera.spin == 0.9  # copied from [spacetime]


def test_every_preset_still_loads():
    for name, _ in scenes.list_presets():
        load(name)


# --- rule 1: the camera's kind -----------------------------------------------------------

@pytest.mark.parametrize("spacetime,wanted", [("kerr", "kerr"), ("schwarzschild", "kerr"),
                                              ("dneg_wormhole", "wormhole"),
                                              ("ellis_wormhole", "wormhole")])
def test_flat_camera_in_curved_space_names_the_camera_to_use(spacetime, wanted):
    error = _error(dict(_tree(spacetime), camera=PINHOLE))
    assert error.key_path == "camera.type"
    assert f'expected the {"black-hole" if wanted == "kerr" else "wormhole"} camera type ' \
           f'"{wanted}"' in error.message
    assert 'found "pinhole"' in error.message
    assert f'set [camera] type = "{wanted}"' in error.message


@pytest.mark.parametrize("camera", [KERR_CAMERA, WORMHOLE_CAMERA])
def test_beam_camera_in_flat_space_is_refused(camera):
    # it would trace Boyer-Lindquist (or wormhole) coordinates as Cartesian ones
    error = _error(dict(_tree("minkowski"), camera=camera))
    assert error.key_path == "camera.type"
    assert 'set [camera] type = "pinhole"' in error.message
    assert f'found "{camera["type"]}"' in error.message


def test_black_hole_and_wormhole_cameras_are_not_interchangeable():
    error = _error(dict(_tree("kerr"), camera=WORMHOLE_CAMERA))
    assert error.key_path == "camera.type" and 'set [camera] type = "kerr"' in error.message
    error = _error(dict(_tree("dneg_wormhole"), camera=KERR_CAMERA))
    assert error.key_path == "camera.type" and 'set [camera] type = "wormhole"' in error.message


def test_cli_exits_2_naming_the_key_path(tmp_path, capsys):
    scene = tmp_path / "bad.toml"
    scene.write_text('[spacetime]\ntype = "kerr"\nspin = 0.9\n\n[camera]\ntype = "pinhole"\n')
    assert main(["render", str(scene), "-o", str(tmp_path / "x.exr"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "bad.toml:6: camera.type:" in err and 'type = "kerr"' in err


# --- rule 2: where the black-hole camera may be ----------------------------------------------

def test_camera_inside_the_horizon_gives_r_plus():
    error = _error(_tree("kerr", camera={"r": 1.2}))
    assert error.key_path == "camera.r"
    assert "r > r_+ = 1.43589 M" in error.message and "found 1.2" in error.message
    assert "inside the horizon" in error.message and "place it at r > 1.43589 M" in error.message
    assert _error(_tree("schwarzschild", camera={"r": 2.0})).key_path == "camera.r"
    assert load(_tree("kerr", camera={"r": 1.5})).camera.r == 1.5  # zamo between r_+ and r_E


def test_static_camera_in_the_ergoregion_is_told_to_use_zamo():
    error = _error(_tree("kerr", camera={"r": 1.8, "frame": "static"}))
    assert error.key_path == "camera.frame" and 'found "static"' in error.message
    assert "static observers do not exist inside the ergoregion" in error.message
    assert "= 2 M here" in error.message and 'use frame = "zamo"' in error.message
    # the ergosphere touches the horizon on the axis: r = 1.8 M is outside it there
    assert load(_tree("kerr", camera={"r": 1.8, "frame": "static", "theta": "0 deg"}))
    assert load(_tree("kerr", camera={"r": 2.01, "frame": "static"}))


def test_circular_orbit_camera_inside_the_photon_orbit_is_refused():
    error = _error(_tree("schwarzschild", camera={"r": 2.9, "frame": "circular-orbit"}))
    assert error.key_path == "camera.frame" and "no circular orbit exists" in error.message
    assert load(_tree("schwarzschild", camera={"r": 3.1, "frame": "circular-orbit"}))
    # a = 0.9: the prograde photon orbit is at 1.5579 M (BPT72 Eq. 2.18)
    error = _error(_tree("kerr", camera={"r": 1.5, "frame": "circular-orbit"}))
    assert error.key_path == "camera.frame" and "r_ph = 1.55785 M" in error.message
    assert load(_tree("kerr", camera={"r": 1.6, "frame": "circular-orbit"}))


def test_black_hole_mass_other_than_one_is_refused():
    tree = _tree("kerr")
    tree["spacetime"]["mass"] = 2.0
    error = _error(tree)
    assert error.key_path == "spacetime.mass" and "set mass = 1" in error.message


def test_camera_spin_that_spacetime_would_overwrite_is_refused():
    error = _error(_tree("kerr", camera={"spin": 0.5}))
    assert error.key_path == "camera.spin" and "0.9" in error.message
    assert load(_tree("kerr", camera={"spin": 0.9})).camera.spin == 0.9


@pytest.mark.parametrize("camera,key", [
    ({"frame": "static", "speed": 0.3}, "speed"),
    ({"frame": "circular-orbit", "direction": [1.0, 0.0, 0.0]}, "direction"),
    ({"projection": "equirectangular", "fov": "90 deg"}, "fov"),
    ({"look_direction": [0.0, 0.0, 1.0]}, "look_direction"),
])
def test_camera_keys_that_the_camera_ignores_are_refused(camera, key):
    error = _error(_tree("kerr", camera=camera))
    assert error.key_path == f"camera.{key}" and "would be ignored" in error.message
    error = _error(_tree("dneg_wormhole", camera={"look_direction": [0.0, 0.0, 1.0]}))
    assert error.key_path == "camera.look_direction"
    assert load(_tree("kerr", camera={"frame": "zamo", "speed": 0.3}))
    assert load(_tree("kerr", camera={"projection": "equirectangular", "width": 8}))


# --- rule 3: shapes in curved space --------------------------------------------------------

def _ball(center, radius=1.0, **more):
    return {"type": "_t_rules_ball", "center": center, "radius": radius, **more}


def test_shape_outside_two_m_loads():
    scene = load(_tree("kerr", shapes=[_ball([0.0, 12.0, 0.0])]))
    assert len(scene.objects) == 1
    assert load(_tree("schwarzschild", shapes=[_ball([0.0, 0.0, 3.5], 1.0)])).objects


@pytest.mark.parametrize("spacetime", BLACK_HOLES)
@pytest.mark.parametrize("center,radius,reach", [([0.0, 2.5, 0.0], 1.0, "1.5"),  # straddles
                                                 ([0.0, 0.0, 0.5], 0.5, "0"),  # inside
                                                 ([0.0, 0.0, 0.0], 1.5, "1.5"),  # shell, small
                                                 ([3.0, 0.0, 0.0], 1.0, "2")])  # touches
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
        shell = {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 8.0,
                 "flip_normals": True}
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
def test_shapes_in_a_wormhole_are_not_supported_yet(spacetime):
    error = _error(_tree(spacetime, shapes=[_ball([0.0, 12.0, 0.0])]))
    assert error.key_path == "shapes"
    assert "shapes in a wormhole spacetime are not supported yet" in error.message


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

@pytest.mark.parametrize("spacetime,key,value", [
    ("minkowski", "beams", False), ("minkowski", "escape_radius", 50.0),
    ("minkowski", "beam_radius_pixels", 1.0), ("minkowski", "max_crossings", 1),
    ("minkowski", "wormhole_fast_path", False), ("kerr", "wormhole_fast_path", False),
    ("ellis_wormhole", "bounce_channels", True),
    ("dneg_wormhole", "max_crossings", 1),
])
def test_render_keys_the_renderer_ignores_are_refused(spacetime, key, value):
    tree = _tree(spacetime)
    tree["render"][key] = value
    error = _error(tree)
    assert error.key_path == f"render.{key}" and f"remove render.{key}" in error.message


@pytest.mark.parametrize("spacetime,key,value", [
    ("minkowski", "bounce_channels", True), ("minkowski", "backend", "torch"),
    ("kerr", "bounce_channels", True), ("kerr", "max_depth", 2),
    ("kerr", "max_crossings", 1), ("kerr", "beams", False), ("kerr", "escape_radius", 50.0),
    ("dneg_wormhole", "wormhole_fast_path", False), ("ellis_wormhole", "beams", False),
])
def test_render_keys_the_renderer_reads_load(spacetime, key, value):
    tree = _tree(spacetime)
    tree["render"][key] = value
    assert getattr(load(tree).settings, key) == value


def test_sky_halves_need_a_wormhole():  # refused by the loader itself
    sky = {"upper": {"type": "constant"}, "lower": {"type": "constant"}}
    assert _error(_tree("kerr", sky=sky)).key_path == "sky"
    scene = load(_tree("ellis_wormhole", sky=sky))
    assert scene.sky is not None and scene.sky_lower is not None
