"""The scene loader: a TOML file, a preset name or a dict -> :class:`geodesic.Scene`.

The scene is a nested, ``type``-keyed tree (mitsuba's ``load_dict``; every table
and key: docs/scene-reference.md):

.. code-block:: toml

    [spacetime]            # optional; default minkowski (flat space: straight lines)
    type = "minkowski"
    [camera]               # required
    type = "pinhole"
    fov = "39.3077 deg"
    [sky]                  # optional; default constant black
    type = "constant"
    radiance = [0, 0, 0]
    [render]               # optional; geodesic.RenderSettings fields
    spp = 64
    [bsdfs.white]          # named materials
    type = "lambertian"
    [[shapes]]             # shape parameters plus name, bsdf (a [bsdfs] name or an inline
    type = "rectangle"     # table; default lambertian) and an optional emitter table
    bsdf = "white"
    emitter = {type = "area", radiance = [18.387, 13.9873, 6.75357]}

Every table's ``type`` is looked up in the registry (scenes/_registry.py). :func:`load` reads the
sections in turn here; the pieces it uses live beside it:

* scenes/_presets.py: the presets, and the scene argument (a file, a preset name or a dict)
  read into a tree;
* scenes/_schema.py: the sections, their defaults, how [render] is read, and the keys an
  override may add (the overrides themselves: scenes/_overrides.py);
* scenes/_params.py: one value read by its parameter's ``kind``, units converted once;
* scenes/_build.py: a registered plugin built from its typed table;
* scenes/_context.py: where a problem is (file, line, key path, the override that set it);
* scenes/_rules.py: the rules across sections, checked on the built scene.

Bad input raises :class:`scenes._errors.SceneError` only, naming the file, the line, the key
path, what was expected and what was found.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Iterable

import numpy as np

from geodesic import RenderSettings, Scene, SceneObject
from metrics import AbstractSphericalWormhole, Minkowski

from . import _plugins
from ._build import _plain, _plugin_class, _read_bsdf_ref, build_plugin, read_param
from ._context import _NOTHING, _check_table, _Context, _type_word, _unknown_key
from ._errors import SceneError
from ._overrides import apply_overrides, format_key_path
from ._params import _is_number, _meta, _wrong_type, describe
from ._presets import _read_scene
from ._registry import names, parameters
from ._rules import check_scene
from ._schema import (
    DEFAULT_BSDF,
    DEFAULT_SKY,
    DEFAULT_SPACETIME,
    SHAPE_ENTRY_KEYS,
    TOP_KEYS,
    WORMHOLE_SKY_KEYS,
    _render_metas,
    known_keys,
)
from ._toml_lines import dumps, key_lines

# --- the entry point -------------------------------------------------------------------------


def load(scene, overrides: Iterable[str] = ()) -> Scene:
    """Build a :class:`geodesic.Scene` from a scene file, a preset name, or a dict.

    **Arguments:**

    * ``scene``: a path to a TOML scene file, the name of a preset (``scenes/presets/<name>
      .toml``), or a dict with the same tree.
    * ``overrides``: ``"key.path=value"`` strings applied in order before reading
      (scenes/_overrides.py).

    **Returns:** the Scene; ``Scene.source`` holds the resolved tree (overrides applied,
    defaults filled in, relative paths made absolute) as plain data, ``Scene.path`` the file.

    Raises :class:`SceneError` for any bad input.
    """
    _plugins.load_plugins()
    tree, file, text, base_dir = _read_scene(scene)
    if not isinstance(tree, dict):
        raise SceneError(file=file, expected="a table at the top", found=_type_word(tree))
    if isinstance(overrides, str):
        overrides = (overrides,)
    try:
        tree, origins = apply_overrides(tree, overrides, known_keys=known_keys)
    except SceneError as error:
        raise dataclasses.replace(error, file=file) from None
    ctx = _Context(
        file=file, base_dir=base_dir, lines=key_lines(text) if text else {}, origins=origins
    )
    for key in tree:
        if key not in TOP_KEYS:
            raise _unknown_key(ctx, (), key, TOP_KEYS, "a scene")
    source: dict = {}
    bsdf_sources = _read_bsdfs(tree.get("bsdfs"), ctx)  # first: any table may refer to them
    spacetime, source["spacetime"] = _read_spacetime(tree.get("spacetime"), ctx)
    if "camera" not in tree:
        raise ctx.error(
            ("camera",),
            expected=describe(_meta("table:camera")),
            reason="missing required table [camera]",
        )
    camera, source["camera"] = _read_camera(tree["camera"], spacetime, ctx)
    disk = None
    if tree.get("disk") is not None:
        if isinstance(spacetime, Minkowski):
            raise ctx.error(
                ("disk",),
                reason="an accretion disk needs a black-hole spacetime "
                '([spacetime] type = "kerr" or "schwarzschild")',
            )
        disk, source["disk"] = build_plugin("disk", tree["disk"], ("disk",), ctx)
        disk = disk.for_spacetime(spacetime)
    sky_table = tree.get("sky")
    sky_lower = None
    if isinstance(spacetime, AbstractSphericalWormhole):
        sky, sky_lower, source["sky"] = _read_wormhole_skies(sky_table, ctx)
    else:
        if isinstance(sky_table, dict) and any(key in sky_table for key in WORMHOLE_SKY_KEYS):
            raise ctx.error(
                ("sky",),
                expected="a sky table with a type",
                reason="[sky.upper], [sky.lower] and mirror_lower need a wormhole "
                '([spacetime] type = "dneg_wormhole" or "ellis_wormhole")',
            )
        sky, source["sky"] = build_plugin(
            "sky", copy.deepcopy(DEFAULT_SKY) if sky_table is None else sky_table, ("sky",), ctx
        )
    settings, source["render"] = _read_render(tree.get("render"), ctx)
    if bsdf_sources:
        source["bsdfs"] = bsdf_sources
    objects, shape_sources = _read_shapes(tree.get("shapes"), ctx, spacetime)
    if shape_sources:
        source["shapes"] = shape_sources
    scene = Scene(
        camera=camera,
        objects=objects,
        sky=sky,
        settings=settings,
        spacetime=spacetime,
        disk=disk,
        sky_lower=sky_lower,
        source=source,
        path=None if file is None else str(file),
    )
    check_scene(scene, ctx)  # the rules across sections (scenes/_rules.py)
    if settings.color == "spectral":
        scene = dataclasses.replace(scene, spectral=_spectral_scene(scene, ctx))
    return scene


def dump_scene(scene: Scene) -> str:
    """The resolved scene ``scene.source`` as TOML text (for the EXR header, ``--dump-scene``);
    loading that text gives the same scene."""
    return dumps(scene.source)


def _spectral_scene(scene, ctx):
    """The scene's colours as spectra (scenes/_spectral_scene.py), or a SceneError at the key
    that spectral mode cannot render (the spacetimes and sections it refuses as a whole:
    scenes/_rules.py)."""
    from geodesic.rendering import HERO_WAVELENGTHS

    from ._spectral_scene import SpectralSceneError, build_spectral_scene

    try:
        return build_spectral_scene(scene, HERO_WAVELENGTHS)
    except SpectralSceneError as error:
        found = _NOTHING if error.found is None else error.found
        raise ctx.error(error.key_path, found=found, reason=error.reason) from None


# --- the sections ----------------------------------------------------------------------------


def _read_spacetime(table, ctx):
    path = ("spacetime",)
    table = DEFAULT_SPACETIME if table is None else table
    return build_plugin("spacetime", table, path, ctx)


def _read_camera(table, spacetime, ctx):
    """(camera, source) of [camera]: the projection's table (scenes/cameras/_camera.py) built
    for ``spacetime``, with the spacetime's defaults in the source; a camera registered as
    itself (test plugins) is used as it is."""
    path = ("camera",)
    if isinstance(table, dict) and table.get("type") in ("kerr", "wormhole"):
        from .cameras._camera import old_spelling

        raise ctx.error(
            path + ("type",),
            found=table["type"],
            expected="a camera projection type ("
            + ", ".join(f'"{name}"' for name in names("camera") if not name.startswith("_"))
            + ")",
            reason=old_spelling(table),
        )
    spec, source = build_plugin("camera", table, path, ctx)
    if not hasattr(spec, "for_spacetime"):
        return spec, source
    from .cameras._camera import CameraSettingError

    try:
        camera = spec.for_spacetime(spacetime)
    except CameraSettingError as error:
        where = path + error.key
        found = source
        for key in where[1:]:
            try:
                found = found[key]
            except (KeyError, IndexError, TypeError):
                found = _NOTHING
                break
        if error.key == ("type",):
            found = source["type"]
        raise ctx.error(where, expected=error.expected, found=found, reason=error.reason) from None
    filled = spec.source_defaults(spacetime)
    order = ["type"] + [field.name for field in parameters(type(spec))]
    source = {
        key: source[key] if key in source else filled[key]
        for key in order
        if key in source or key in filled
    }
    return camera, source


def _read_wormhole_skies(table, ctx):
    """(upper sky, lower sky, source) of a wormhole scene's [sky].

    A wormhole has two celestial spheres: ``[sky.upper]`` (l -> +inf) and ``[sky.lower]``
    (l -> -inf), each any sky type; a missing one is the other's copy. A single typed [sky]
    serves both. ``mirror_lower = true`` (in [sky], either form) shows the lower sky mirrored,
    phi -> -phi: for panoramas authored for an observer inside the lower universe, whose
    (theta, phi) is left-handed seen from ours (docs/theory/wormholes.md, "Two skies";
    default false).
    """
    from geodesic.rendering import MirroredSky

    path = ("sky",)
    table = copy.deepcopy(DEFAULT_SKY) if table is None else table
    _check_table(ctx, path, table, "a sky table with a type, or [sky.upper] and [sky.lower]")
    mirror = table.get("mirror_lower", False)
    if not isinstance(mirror, bool):
        raise _wrong_type(ctx, path + ("mirror_lower",), _meta("bool"), mirror)
    if "upper" in table or "lower" in table:
        for key in table:
            if key not in WORMHOLE_SKY_KEYS:
                raise _unknown_key(ctx, path, key, WORMHOLE_SKY_KEYS, "a wormhole's [sky]")
        present = [key for key in ("upper", "lower") if key in table]
        built = {key: build_plugin("sky", table[key], path + (key,), ctx) for key in present}
        upper = built.get("upper", built.get("lower"))
        lower = built.get("lower", built.get("upper"))
        source = {"upper": upper[1], "lower": lower[1], "mirror_lower": mirror}
        upper_sky, lower_sky = upper[0], lower[0]
    else:
        upper_sky, source = build_plugin("sky", table, path, ctx, extra_keys=("mirror_lower",))
        source["mirror_lower"] = mirror
        lower_sky = upper_sky
    return upper_sky, MirroredSky(lower_sky) if mirror else lower_sky, source


def _read_render(table, ctx):
    path = ("render",)
    table = {} if table is None else table
    _check_table(ctx, path, table, "a [render] table")
    metas = _render_metas()
    for key in table:
        if key not in metas:
            raise _unknown_key(ctx, path, key, tuple(metas), "[render]")
    kwargs, source = {}, {}
    for field in dataclasses.fields(RenderSettings):
        if field.name in table:
            kwargs[field.name], source[field.name] = read_param(
                table[field.name], metas[field.name], ctx, path + (field.name,)
            )
        else:
            source[field.name] = _plain(field.default)
    try:
        return RenderSettings(**kwargs), source
    except (ValueError, TypeError) as error:
        raise ctx.error(path, reason=f"invalid render settings: {error}") from None


def _read_bsdfs(table, ctx):
    path = ("bsdfs",)
    table = {} if table is None else table
    _check_table(ctx, path, table, "a table of named bsdfs ([bsdfs.<name>])")
    source = {}
    for name, entry in table.items():
        ctx.bsdfs[name], source[name] = build_plugin("bsdf", entry, path + (name,), ctx)
    return source


def _read_shape_frame(value, spacetime, shape, ctx, path):
    """The angular velocity d phi / d t of a shape's rest frame from its ``frame`` key:
    "static" (0), "orbit" (the prograde Keplerian Omega = 1 / (r^1.5 + a) of a circular
    equatorial orbit at the radius of its bounding sphere's centre, Bardeen, Press & Teukolsky
    1972 eq. 2.16: the planet turns with its orbit, tidally locked) or
    ``{ angular_velocity = Omega }`` (rad per unit coordinate time); black holes only."""
    flat = isinstance(spacetime, Minkowski)
    expected = '"static", "orbit" or { angular_velocity = <rad per unit time> }'
    if value == "static":
        return 0.0, value
    if flat or isinstance(spacetime, AbstractSphericalWormhole):
        raise ctx.error(
            path,
            expected='"static" in flat space and in wormholes',
            found=value,
            reason="surfaces there are at rest (moving shapes are not supported yet)",
        )
    if value == "orbit":
        center, _ = shape.bounding_sphere()
        r = float(np.linalg.norm(np.asarray(center, dtype=np.float64)))
        mass = float(getattr(spacetime, "mass", 1.0))
        spin = float(getattr(spacetime, "a", getattr(spacetime, "spin", 0.0)))
        return float(mass**0.5 / (r**1.5 + spin * mass**0.5)), value
    if (
        isinstance(value, dict)
        and set(value) == {"angular_velocity"}
        and _is_number(value["angular_velocity"])
    ):
        return float(value["angular_velocity"]), value
    raise ctx.error(path, expected=expected, found=value)


def _read_shapes(entries, ctx, spacetime):
    path = ("shapes",)
    entries = [] if entries is None else entries
    if not isinstance(entries, list):
        raise ctx.error(
            path,
            expected="an array of tables ([[shapes]])",
            found=entries,
            reason=f"a {_type_word(entries)}",
        )
    objects, sources, seen = [], [], {}
    for index, entry in enumerate(entries):
        where = path + (index,)
        _plugin_class("shape", entry, where, ctx)  # a table with a known type, checked first
        name = entry.get("name")
        if name is not None:
            if not isinstance(name, str) or not name or name.isdigit():
                raise ctx.error(
                    where + ("name",),
                    found=name,
                    expected="a non-empty string that is not a number",
                )
            if name in seen:
                raise ctx.error(
                    where + ("name",),
                    expected="a name no other shape has",
                    found=name,
                    reason=f"shapes[{seen[name]}] has it too",
                )
            seen[name] = index
        shape, source = build_plugin("shape", entry, where, ctx, extra_keys=SHAPE_ENTRY_KEYS)
        if name is not None:
            source = {
                "type": source["type"],
                "name": name,
                **{k: v for k, v in source.items() if k != "type"},
            }
        if "bsdf" in entry:
            bsdf, source["bsdf"] = _read_bsdf_ref(entry["bsdf"], ctx, where + ("bsdf",))
        else:
            bsdf, source["bsdf"] = build_plugin("bsdf", dict(DEFAULT_BSDF), where + ("bsdf",), ctx)
        emitter = None
        if "emitter" in entry:
            emitter, source["emitter"] = build_plugin(
                "emitter", entry["emitter"], where + ("emitter",), ctx
            )
        omega = 0.0
        if "frame" in entry:
            omega, source["frame"] = _read_shape_frame(
                entry["frame"], spacetime, shape, ctx, where + ("frame",)
            )
        objects.append(
            SceneObject(
                shape, bsdf, emitter, name=name or format_key_path(where), angular_velocity=omega
            )
        )
        sources.append(source)
    return tuple(objects), sources
