"""The scene loader (scenes/_loader.py), overrides, TOML line lookup and writing, errors.

Most tests use small plugins registered here under test-only names (``_t_*``), so they check
the loader alone. Independent numbers: angles against pi/180 (exact definitions, compared to
1e-15 relative: one multiplication), line numbers counted in the test's own TOML text, and the
Cornell box light's transform against the matrix mitsuba 3 itself printed (float32: 1e-6).
"""

import math
import tomllib

import jax.numpy as jnp
import numpy as np
import pytest

import scenes._loader as loader
from geodesic.rendering._base import (
    AbstractBSDF,
    AbstractCamera,
    AbstractEmitter,
    AbstractShape,
    AbstractSky,
)
from metrics import pytree_dataclass
from scenes import _plugins
from scenes._errors import SceneError
from scenes._loader import dump_scene, load
from scenes._overrides import apply_overrides, format_key_path, parse_value
from scenes._presets import list_presets, presets_dir
from scenes._registry import param, register
from scenes._toml_lines import dumps, key_lines, line_of

REL = 1e-15  # unit conversions are one multiplication by an exact factor


# --- test-only plugins -----------------------------------------------------------------------


@register("camera", "_t_cam")
@pytree_dataclass
class _Cam(AbstractCamera):
    width: int = param(kind="int", doc="required width", min=1, static=True)
    height: int = param(16, kind="int", doc="height", min=1, static=True)
    position: object = param((0.0, 0.0, 5.0), kind="vec3", doc="pinhole")
    fov: float = param(
        math.radians(40.0), kind="angle", unit="deg", doc="fov", min=1e-6, max=math.pi - 1e-6
    )
    mode: str = param("fast", kind="choice", choices=("fast", "exact"), doc="mode", static=True)

    def generate_rays(self, pixel_xy):
        raise NotImplementedError

    def pixel_solid_angle(self, pixel_xy):
        raise NotImplementedError


@register("shape", "_t_ball")
@pytree_dataclass
class _Ball(AbstractShape):
    radius: float = param(1.0, kind="float", doc="radius", min=0.0)
    center: object = param((0.0, 0.0, 0.0), kind="vec3", doc="centre")
    to_world: object = param(None, kind="transform", doc="world_from_object")
    texture: object = param(None, kind="path", doc="an image file")
    hidden: bool = param(False, kind="bool", doc="flag", static=True)

    def __post_init__(self):
        if self.radius == 0.0:
            raise ValueError("radius must be > 0")

    def intersect(self, origin, direction, t_min):
        raise NotImplementedError

    def sample_area(self, u):
        raise NotImplementedError

    def area(self):
        return 4 * math.pi * self.radius**2


@register("bsdf", "_t_matte")
@pytree_dataclass
class _Matte(AbstractBSDF):
    reflectance: object = param((0.5, 0.5, 0.5), kind="rgb", doc="albedo", min=0.0, max=1.0)
    roughness: float = param(0.2, kind="float", doc="alpha", min=0.001, max=1.0)

    def eval(self, wo, wi):
        raise NotImplementedError

    def pdf(self, wo, wi):
        raise NotImplementedError

    def sample(self, wo, u):
        raise NotImplementedError


@register("emitter", "_t_glow")
@pytree_dataclass
class _Glow(AbstractEmitter):
    power: object = param((1.0, 1.0, 1.0), kind="radiance", doc="radiance")
    temperature: float = param(300.0, kind="temperature", doc="T", min=0.0)

    def emitted(self, cos_theta_out):
        raise NotImplementedError


@register("sky", "_t_sky")
@pytree_dataclass
class _Sky(AbstractSky):
    level: object = param((0.0, 0.0, 0.0), kind="rgb", doc="radiance")
    halo: object = param(None, kind="table:emitter", doc="a nested typed table")
    material: object = param(None, kind="ref:bsdf", doc="a bsdf reference")

    def incoming(self, direction):
        raise NotImplementedError

    def incoming_beam(self, theta, phi, major, minor, angle, magnification):
        raise NotImplementedError


@pytest.fixture
def no_plugin_packages(monkeypatch):
    """Tests of the loader alone: do not import the real plugin packages, only the [spacetime]
    types (the default spacetime, minkowski, is one)."""
    _plugins.load_plugins(("scenes._spacetimes",))
    monkeypatch.setattr(_plugins, "load_plugins", lambda packages=None: None)


def _scene(**changes):
    tree = {
        "camera": {"type": "_t_cam", "width": 32, "fov": "90 deg"},
        "sky": {"type": "_t_sky", "level": 0.25},
        "bsdfs": {
            "grey": {"type": "_t_matte"},
            "red": {"type": "_t_matte", "reflectance": [0.8, 0.1, 0.1]},
        },
        "shapes": [
            {
                "type": "_t_ball",
                "name": "ball",
                "radius": 2.0,
                "bsdf": "red",
                "emitter": {"type": "_t_glow", "power": 3},
            },
            {"type": "_t_ball", "bsdf": {"type": "_t_matte", "roughness": 0.5}},
        ],
    }
    tree.update(changes)
    return tree


# --- reading ---------------------------------------------------------------------------------


def test_dict_scene_converts_values_and_fills_defaults(no_plugin_packages):
    scene = load(_scene())
    # flat space: the Cartesian Minkowski metric (straight lines)
    assert scene.path is None and type(scene.spacetime).__name__ == "Minkowski"
    assert scene.camera.width == 32 and scene.camera.height == 16
    assert scene.camera.fov == pytest.approx(math.pi / 2, rel=REL)
    np.testing.assert_array_equal(scene.camera.position, [0.0, 0.0, 5.0])
    np.testing.assert_array_equal(scene.sky.level, [0.25, 0.25, 0.25])
    ball, other = scene.objects
    assert ball.name == "ball" and other.name == "shapes[1]"
    assert ball.shape.radius == 2.0 and isinstance(ball.emitter, _Glow)
    np.testing.assert_array_equal(ball.emitter.power, [3.0, 3.0, 3.0])
    np.testing.assert_array_equal(ball.bsdf.reflectance, [0.8, 0.1, 0.1])
    assert other.bsdf.roughness == 0.5 and other.emitter is None
    assert ball.bsdf is scene.objects[0].bsdf
    assert scene.settings.spp == 16  # RenderSettings' own default
    source = scene.source
    assert source["spacetime"] == {"type": "minkowski"}
    assert source["camera"]["height"] == 16 and source["camera"]["mode"] == "fast"
    assert source["camera"]["fov"] == "90 deg"
    assert source["render"]["max_depth"] == 8 and source["render"]["backend"] == "jax"
    assert source["shapes"][0]["name"] == "ball" and source["shapes"][0]["bsdf"] == "red"
    assert source["shapes"][1]["bsdf"] == {
        "type": "_t_matte",
        "reflectance": [0.5, 0.5, 0.5],
        "roughness": 0.5,
    }


def test_plain_number_angle_is_in_the_params_unit(no_plugin_packages):
    scene = load(_scene(camera={"type": "_t_cam", "width": 4, "fov": 30}))
    assert scene.camera.fov == pytest.approx(math.pi / 6, rel=REL)
    scene = load(
        _scene(camera={"type": "_t_cam", "width": 4, "fov": {"value": 1800, "unit": "arcmin"}})
    )
    assert scene.camera.fov == pytest.approx(math.pi / 6, rel=REL)


def test_kinds_temperature_radiance_table_ref_path_transform(no_plugin_packages, tmp_path):
    texture = tmp_path / "tex.png"
    texture.write_bytes(b"not really a png")
    scene_file = tmp_path / "s.toml"
    scene_file.write_text(
        '[camera]\ntype = "_t_cam"\nwidth = 2\n'
        '[sky]\ntype = "_t_sky"\nmaterial = "grey"\n'
        'halo = {type = "_t_glow", temperature = "4500 K", power = [1, 2, 3]}\n'
        '[bsdfs.grey]\ntype = "_t_matte"\n'
        '[[shapes]]\ntype = "_t_ball"\ntexture = "tex.png"\nbsdf = "grey"\n'
        'to_world = [{translate = [1, 2, 3]}, {rotate = {axis = [0, 0, 1], angle = 90}}]\n'
    )
    scene = load(scene_file)
    assert scene.path == str(scene_file)
    assert scene.sky.halo.temperature == 4500.0
    np.testing.assert_array_equal(scene.sky.halo.power, [1.0, 2.0, 3.0])
    assert isinstance(scene.sky.material, _Matte)
    shape = scene.objects[0].shape
    assert shape.texture == str(texture.resolve())
    # translate(1, 2, 3) @ rotate(z, 90 deg): x -> y; a plain rotate angle is in degrees
    expected = np.array([[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], float)
    np.testing.assert_allclose(np.asarray(shape.to_world), expected, atol=1e-15)
    assert isinstance(shape.to_world, jnp.ndarray)


def test_dump_scene_round_trips(no_plugin_packages, tmp_path):
    scene = load(_scene(render={"spp": 4}))
    text = dump_scene(scene)
    assert tomllib.loads(text) == scene.source
    (tmp_path / "dumped.toml").write_text(text)
    again = load(tmp_path / "dumped.toml")
    assert again.source == scene.source
    assert again.camera.fov == scene.camera.fov and again.settings == scene.settings


def test_toml_writer_round_trips_awkward_values():
    data = {
        "a": 1,
        "s": 'quote " back \\ tab\t nl\n \u00e9 \x7f',
        "x": [1.5, -2e-300, float("inf")],
        "empty": [],
        "t": {"inner": {"deep": True}, "k with space": "v"},
        "arr": [{"name": "a", "nested": {"p": [1, 2]}, "ops": [{"m": 1}]}, {"name": "b"}],
    }
    assert tomllib.loads(dumps(data)) == data


def test_key_lines_counts_tables_arrays_and_inline_keys():
    text = (
        '# comment\n'  # 1
        '[camera]\n'  # 2
        'fov = "40 deg" # trailing\n'  # 3
        '[[shapes]]\n'  # 4
        'name = "a"\n'  # 5
        '[[shapes]]\n'  # 6
        's = """multi\n[fake]\n"""\n'  # 7-9
        'bsdf = {type = "x", r = [1,\n'  # 10
        '  2]}\n'  # 11
        'ops = [\n'  # 12
        '  {translate = [0, 1, 2]},\n'  # 13
        '  {rotate = {angle = 3}},\n'  # 14
        ']\n'  # 15
        '[shapes.emitter]\n'  # 16
        'radiance = 1\n'
    )  # 17
    lines = key_lines(text)
    assert lines[("camera",)] == 2 and lines[("camera", "fov")] == 3
    assert lines[("shapes", 0)] == 4 and lines[("shapes", 0, "name")] == 5
    assert lines[("shapes", 1)] == 6 and ("fake",) not in lines
    assert lines[("shapes", 1, "bsdf", "r")] == 10
    assert lines[("shapes", 1, "ops", 1, "rotate", "angle")] == 14
    assert lines[("shapes", 1, "emitter", "radiance")] == 17
    assert line_of(lines, ("shapes", 1, "radius")) == 6  # falls back to the table


# --- errors ----------------------------------------------------------------------------------

_GOOD_FILE = """\
[camera]
type = "_t_cam"
width = 8
fov = "40 deg"

[bsdfs.grey]
type = "_t_matte"

[bsdfs.shiny]
type = "_t_matte"

[[shapes]]
type = "_t_ball"
bsdf = "grey"
[[shapes]]
type = "_t_ball"
radius = 0.5
bsdf = "grey"
"""


def _error_for(tmp_path, text, overrides=()):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load(path, overrides=overrides)
    return info.value, str(path)


def _sky_text():
    return '\n[sky]\ntype = "_t_sky"\n'


@pytest.mark.parametrize(
    "old, new, line, key_path, words",
    [
        # bad unit: the brief's message, word for word from "camera.fov" on
        (
            'fov = "40 deg"',
            'fov = "40 degs"',
            4,
            "camera.fov",
            [
                'camera.fov: expected an angle between 5.72958e-05 and 180 deg (a number in deg or a '
                'string like "40 deg"), found "40 degs" (unknown unit "degs"'
            ],
        ),
        ('type = "_t_cam"', 'type = "_t_camm"', 2, "camera.type", ["_t_cam", '"_t_camm"']),
        ("width = 8", "widht = 8", 3, "camera.widht", ['did you mean "width"?']),
        (
            "width = 8",
            'width = "8"',
            3,
            "camera.width",
            ["an integer >= 1", 'found "8"', "a string"],
        ),
        ("radius = 0.5", "radius = -1.0", 17, "shapes[1].radius", ["below the minimum", ">= 0"]),
        ("radius = 0.5", "center = [1, 2]", 17, "shapes[1].center", ["2 elements, need 3"]),
        ("width = 8", "", 1, "camera.width", ['missing required key "width"']),
        (
            'bsdf = "grey"\n[[shapes]]',
            'bsdf = "gery"\n[[shapes]]',
            14,
            "shapes[0].bsdf",
            ['"grey", "shiny"', 'did you mean "grey"?'],
        ),
        ("radius = 0.5", "radius = 0.0", 15, "shapes[1]", ["radius must be > 0"]),
        (
            "[bsdfs.grey]\ntype",
            "[bsdfs.grey]\nreflectance = [0.5, 1.2, 0.5]\ntype",
            7,
            "bsdfs.grey.reflectance[1]",
            ["above the maximum", "between 0 and 1"],
        ),
        ("width = 8", "width = = 8", 3, None, ["invalid TOML", "column 9"]),
    ],
)
def test_error_names_file_line_and_key_path(
    no_plugin_packages, tmp_path, old, new, line, key_path, words
):
    text = _GOOD_FILE + _sky_text()
    assert old in text
    error, path = _error_for(tmp_path, text.replace(old, new, 1))
    assert error.file == path and error.line == line and error.key_path == key_path
    assert str(error).startswith(f"{path}:{line}: ")
    for word in words:
        assert word in str(error)


def test_missing_file_names_the_resolved_path(no_plugin_packages, tmp_path):
    text = _GOOD_FILE.replace("radius = 0.5", 'texture = "maps/nope.png"') + _sky_text()
    error, _ = _error_for(tmp_path, text)
    assert error.key_path == "shapes[1].texture" and error.line == 17
    assert str((tmp_path / "maps" / "nope.png").resolve()) in str(error)


def test_syntax_error_line_comes_from_tomllib(no_plugin_packages, tmp_path):
    error, path = _error_for(tmp_path, '[camera]\ntype = "_t_cam"\nwidth = = 3\n')
    assert error.line == 3 and "invalid TOML" in str(error) and error.file == path


def test_unknown_top_level_table_and_bad_trees_are_scene_errors(no_plugin_packages):
    bad_trees = [
        _scene(camra={}),  # unknown top-level key
        {"sky": {"type": "_t_sky"}},  # no camera
        _scene(camera="pinhole"),  # not a table
        _scene(camera={"width": 3}),  # no type
        _scene(camera={"type": 3, "width": 3}),  # type not a string
        _scene(shapes={"type": "_t_ball"}),  # not an array of tables
        _scene(
            shapes=[
                {"type": "_t_ball", "name": "a", "bsdf": "grey"},
                {"type": "_t_ball", "name": "a", "bsdf": "grey"},
            ]
        ),
        _scene(render={"spp": 0}),
        _scene(render={"backend": "cuda"}),
        _scene(render={"spp": True}),
        _scene(spacetime={"type": "warp_drive"}),
        _scene(sky={"type": "_t_sky", "halo": {"type": "_t_glow", "power": [1, -1, 0]}}),
        _scene(sky={"type": "_t_sky", "halo": {"type": "_t_glow", "temperature": "300 deg"}}),
        _scene(sky={"type": "_t_sky", "material": 7}),
        _scene(camera={"type": "_t_cam", "width": 3, "mode": "exactt"}),
        _scene(camera={"type": "_t_cam", "width": 3, "fov": float("nan")}),
    ]
    for tree in bad_trees:
        with pytest.raises(SceneError) as info:
            load(tree)
        assert info.value.file is None and info.value.line is None
    with pytest.raises(SceneError, match='did you mean "camera"'):
        load(_scene(camra={}))
    with pytest.raises(SceneError, match='render.spp: expected an integer >= 1, found 0'):
        load(_scene(render={"spp": 0}))
    with pytest.raises(SceneError, match=r'shapes\[1\].name: .*\(shapes\[0\] has it too\)'):
        load(bad_trees[6])


# --- overrides -------------------------------------------------------------------------------


def test_overrides_set_existing_and_known_keys(no_plugin_packages):
    scene = load(
        _scene(),
        overrides=[
            "render.spp=4",
            'camera.fov="30 deg"',
            "camera.mode=exact",
            "shapes.1.radius=0.5",
            "shapes.ball.emitter.power=[1, 2, 3]",
            "shapes[0].center=[0, 1, 0]",
            'bsdfs.blue={type="_t_matte"}',
            'shapes.1.bsdf="blue"',
        ],
    )
    assert scene.settings.spp == 4
    assert scene.camera.fov == pytest.approx(math.pi / 6, rel=REL)
    assert scene.camera.mode == "exact"  # a bare string, not TOML
    assert scene.objects[1].shape.radius == 0.5
    np.testing.assert_array_equal(scene.objects[0].emitter.power, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(scene.objects[0].shape.center, [0.0, 1.0, 0.0])
    assert scene.source["shapes"][1]["bsdf"] == "blue"
    assert scene.source["render"]["spp"] == 4


def test_override_errors(no_plugin_packages, tmp_path):
    with pytest.raises(SceneError, match='did you mean "fov"'):
        load(_scene(), overrides=["camera.fvo=1"])
    with pytest.raises(SceneError, match="ball"):  # lists the shape names
        load(_scene(), overrides=["shapes.lamp.radius=1"])
    with pytest.raises(SceneError, match="no '='"):
        load(_scene(), overrides=["render.spp"])
    path = tmp_path / "s.toml"
    path.write_text(_GOOD_FILE + _sky_text())
    with pytest.raises(SceneError) as info:
        load(path, overrides=['camera.fov="40 degs"'])
    error = info.value
    assert error.file == str(path) and error.line is None and error.key_path == "camera.fov"
    assert "set by override 'camera.fov=\"40 degs\"'" in str(error)


def test_apply_overrides_alone_leaves_the_input_unchanged():
    tree = {"a": {"b": 1}, "items": [{"name": "x", "v": 1}]}
    new, origins = apply_overrides(tree, ["a.b=2", "items.x.v='s'"])
    assert tree == {"a": {"b": 1}, "items": [{"name": "x", "v": 1}]}
    assert new == {"a": {"b": 2}, "items": [{"name": "x", "v": "s"}]}
    assert origins == {("a", "b"): "a.b=2", ("items", 0, "v"): "items.x.v='s'"}
    assert parse_value("30 deg") == "30 deg" and parse_value("[1, 2]") == [1, 2]
    assert format_key_path(("shapes", 3, "bsdf", "roughness")) == "shapes[3].bsdf.roughness"


# --- presets and plugins ---------------------------------------------------------------------


def test_presets_are_listed_and_loaded_by_name(no_plugin_packages, tmp_path, monkeypatch):
    (tmp_path / "tiny.toml").write_text("# A tiny scene.\n# more\n" + _GOOD_FILE + _sky_text())
    (tmp_path / "blank.toml").write_text('[camera]\ntype = "_t_cam"\nwidth = 1\n')
    monkeypatch.setattr("scenes._presets.presets_dir", lambda: tmp_path)
    assert list_presets() == [("blank", ""), ("tiny", "A tiny scene.")]
    scene = load("tiny")
    assert scene.path == str(tmp_path / "tiny.toml") and len(scene.objects) == 2
    with pytest.raises(SceneError, match="presets: blank, tiny"):
        load("nope")


def test_missing_plugin_package_is_an_import_error():
    with pytest.raises(ImportError, match="scenes._no_such_plugins"):
        _plugins.load_plugins(("scenes._no_such_plugins",))


def _real_plugins():
    _plugins.load_plugins()


def test_real_presets_load_with_the_real_plugins():
    _real_plugins()
    names = [name for name, _ in list_presets()]
    assert "cornell_box" in names
    scene = load("cornell_box")
    assert len(scene.objects) == 8 and scene.objects[0].name == "light"
    assert scene.camera.fov == pytest.approx(math.radians(39.3077), rel=REL)
    # mitsuba 3's own matrix for the light (float32, hence 1e-6)
    mitsuba_light = [
        [0.23, 0, 0, 0],
        [0, -8.30516e-09, -0.19, 0.99],
        [0, 0.19, -8.30516e-09, 0.01],
        [0, 0, 0, 1],
    ]
    np.testing.assert_allclose(
        np.asarray(scene.objects[0].shape.to_world), mitsuba_light, atol=1e-6
    )
    assert scene.objects[0].emitter is not None and scene.objects[1].emitter is None
    for name in names:
        text = (presets_dir() / f"{name}.toml").read_text()
        # the line scanner reads every preset to its last key (it stops early on what it
        # does not understand, which would leave later errors without a line)
        assert max(key_lines(text).values()) == len(text.rstrip().splitlines())
        resolved = load(name)
        assert load(tomllib.loads(dump_scene(resolved))).source == resolved.source


def test_real_plugin_errors_name_the_key_path():
    _real_plugins()
    with pytest.raises(
        SceneError,
        match=r"shapes\[1\].bsdf.roughness: expected a number between "
        r"0.001 and 1, found 2",
    ):
        load("materials", overrides=["shapes.1.bsdf={type='microfacet', roughness=2}"])
    with pytest.raises(SceneError, match=r"shapes\[0\].emitter.radiance.temperature"):
        load("materials", overrides=["shapes.light.emitter.radiance.temperature='5500 deg'"])


def test_python_trees_may_use_tuples_and_arrays(no_plugin_packages):
    tree = _scene(
        camera={"type": "_t_cam", "width": np.int64(4), "position": np.array([1.0, 2, 3])}
    )
    tree["shapes"][0]["center"] = (0.5, 0.5, 0.5)
    scene = load(tree)
    np.testing.assert_array_equal(scene.camera.position, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(scene.objects[0].shape.center, [0.5, 0.5, 0.5])
    assert scene.source["camera"]["width"] == 4 and type(scene.source["camera"]["width"]) is int
    assert isinstance(tree["camera"]["position"], np.ndarray)  # the caller's tree is untouched


def test_override_paths_are_relative_to_the_working_directory(
    no_plugin_packages, tmp_path, monkeypatch
):
    (tmp_path / "scene").mkdir()
    (tmp_path / "scene" / "s.toml").write_text(_GOOD_FILE + _sky_text())
    (tmp_path / "here.png").write_bytes(b"x")
    monkeypatch.chdir(tmp_path)
    scene = load(tmp_path / "scene" / "s.toml", overrides=['shapes.0.texture="here.png"'])
    assert scene.objects[0].shape.texture == str((tmp_path / "here.png").resolve())


def _leaf_paths(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaf_paths(value, path + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from _leaf_paths(value, path + (index,))
    if path:
        yield path


def test_bad_input_raises_only_scene_errors():
    """Replace one value of a real preset at a time by junk: the scene loads or raises a
    SceneError, never anything else (the CLI's exit status 2 relies on it)."""
    _real_plugins()
    import copy
    import random

    junk = [
        "x",
        "40 degs",
        "4500 K",
        -1.0,
        0,
        1e300,
        float("nan"),
        True,
        [],
        [1, 2],
        [1, 2, 3, 4],
        {"type": "nope"},
        {},
        {"value": 1, "unit": "deg"},
        [[1]],
        [{"bogus": 1}],
        "white",
        {"type": "blackbody"},
    ]
    rng = random.Random(0)
    for preset in ("materials", "cornell_box"):
        tree = tomllib.loads((presets_dir() / f"{preset}.toml").read_text())
        paths = list(_leaf_paths(tree))
        for _ in range(120):
            mutated = copy.deepcopy(tree)
            path = rng.choice(paths)
            node = mutated
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = copy.deepcopy(rng.choice(junk))
            try:
                load(mutated)
            except SceneError as error:
                assert error.key_path is None or error.key_path.split("[")[0].split(".")[
                    0
                ] in loader.TOP_KEYS + (path[0],)
