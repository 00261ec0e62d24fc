"""The scene loader: a TOML file, a preset name or a dict -> :class:`geodesic.Scene`.

The scene is a nested, ``type``-keyed tree (mitsuba's ``load_dict``; DESIGN.md "Scene files"):

.. code-block:: toml

    [spacetime]            # optional; default minkowski (flat space: Scene.spacetime None)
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

Every table's ``type`` is looked up in the registry (scenes/_registry.py) and each key is read
by its parameter's ``kind`` (units converted once here: angles to radians, temperatures to
kelvin). Bounds ``min``/``max`` and defaults apply to the stored value, so for an ``angle``
they are in radians whatever its ``unit`` (the unit of a plain number in the file); messages
show them in that unit. A plain number as a ``rotate`` angle inside a transform is in degrees
(mitsuba's convention).

Bad input raises :class:`scenes._errors.SceneError` only, naming the file, the line, the key
path, what was expected and what was found. A plugin may define a classmethod
``from_params(**params)`` to be built by (e.g. to read a file); otherwise it is called as
``cls(**params)``; ``ValueError``, ``TypeError`` and ``OSError`` from either become SceneErrors.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from geodesic.render._base import AbstractBeamCamera, SceneObject
from geodesic.render._scene import RenderSettings, Scene
from metrics import AbstractSphericalWormhole, Minkowski

from . import _plugins
from ._errors import SceneError
from ._overrides import ANY_KEY, apply_overrides, format_key_path
from ._registry import lookup, names, parameters
from ._rules import check_scene
from ._toml_lines import dump_value, dumps, key_lines, line_of
from ._units import Coordinates, UnitError, parse_coordinate, parse_quantity, unit_factor

TOP_KEYS = ("spacetime", "camera", "sky", "disk", "render", "bsdfs", "shapes")
#: keys of a [[shapes]] entry that are not parameters of the shape itself
SHAPE_ENTRY_KEYS = ("name", "bsdf", "emitter", "frame")
DEFAULT_SPACETIME = {"type": "minkowski"}
DEFAULT_SKY = {"type": "constant", "radiance": [0.0, 0.0, 0.0]}
DEFAULT_BSDF = {"type": "lambertian"}
#: keys of a wormhole's two-sky [sky] table (``_read_wormhole_skies``)
WORMHOLE_SKY_KEYS = ("upper", "lower", "mirror_lower")


def _meta(kind, doc="", *, unit=None, min=None, max=None, choices=None, static=True):
    return {"kind": kind, "doc": doc, "unit": unit, "min": min, "max": max, "choices": choices,
            "static": static}


#: how each geodesic.RenderSettings field is read (fields not listed: by their default's type)
RENDER_PARAMS = {
    "spp": _meta("int", "samples per pixel", min=1),
    "max_depth": _meta("int", "most scattering events per path", min=0),
    "rr_depth": _meta("int", "scatterings before Russian roulette starts", min=0),
    "seed": _meta("int", "RNG seed", min=0, max=2**32 - 1),
    "tile_size": _meta("int", "pixels per tile edge", min=1),
    "bounce_channels": _meta("bool", "also write the bounce.k channels"),
    "backend": _meta("choice", "integrator backend of curved renders (flat scenes: no effect)",
                     choices=("jax", "torch")),
    "light_sampling": _meta("choice", "curved scenes: bsdf (BSDF sampling only) or nee (also "
                            "next-event estimation toward the disk and emitting shapes, MIS-combined); flat "
                            "scenes always use NEE + MIS", choices=("bsdf", "nee")),
    "color": _meta("choice", "colour transport: rgb (three channels, the default, faster) or "
                   "spectral (hero wavelengths; flat scenes)", choices=("rgb", "spectral")),
}

_TRANSFORM_OPS = ("translate", "rotate", "scale", "matrix", "look_at")
_NOTHING = object()


# --- where errors are --------------------------------------------------------------------------

def _found_text(value) -> str:
    try:
        text = dump_value(value)
    except TypeError:
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclasses.dataclass
class _Context:
    """What the readers need to place an error, and the named materials built so far."""

    file: str | None
    base_dir: Path
    lines: dict
    origins: dict  # resolved key path -> the override that set it
    bsdfs: dict = dataclasses.field(default_factory=dict)

    def origin(self, path) -> str | None:
        """The override that set the value at ``path`` (or a table above it), if any."""
        return next((text for where, text in self.origins.items()
                     if tuple(path[:len(where)]) == where), None)

    def error(self, path, *, expected=None, found=_NOTHING, reason=None) -> SceneError:
        origin = self.origin(path)
        if origin is not None:
            reason = (f"{reason}; " if reason else "") + f"set by override {origin!r}"
        return SceneError(file=self.file, line=None if origin else line_of(self.lines, path),
                          key_path=format_key_path(path) or None, expected=expected,
                          found=None if found is _NOTHING else _found_text(found), reason=reason)


def _suggest(word, candidates) -> str | None:
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=1)
    return f'did you mean "{close[0]}"?' if close else None


def _unknown_key(ctx, path, key, known, what) -> SceneError:
    return ctx.error(path + (key,), expected=f"a key of {what} ({', '.join(known)})",
                     found=str(key), reason=_suggest(key, known) or "unknown key")


# --- what is expected ------------------------------------------------------------------------

def _number_text(x) -> str:
    return f"{x:g}"


def _range_text(meta, unit: str | None = None) -> str:
    low, high = meta.get("min"), meta.get("max")
    suffix = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f" between {_number_text(low)} and {_number_text(high)}{suffix}"
    if low is not None:
        return f" >= {_number_text(low)}{suffix}"
    if high is not None:
        return f" <= {_number_text(high)}{suffix}"
    return ""


def describe(meta) -> str:
    """What a parameter of this metadata accepts, as a phrase for messages and docs."""
    kind = meta["kind"]
    if kind == "float":
        return "a number" + _range_text(meta)
    if kind == "int":
        return "an integer" + _range_text(meta)
    if kind == "bool":
        return "true or false"
    if kind == "str":
        return "a string"
    if kind == "rgb":
        rng = _range_text({"min": 0.0 if meta.get("min") is None else meta["min"],
                           "max": meta.get("max")})
        return f"an RGB colour (3 numbers, or 1 number for grey) each{rng}"
    if kind == "vec3":
        return "a 3-vector [x, y, z] of numbers"
    if kind == "vec3_or_choice":
        return (" or ".join(f'"{c}"' for c in meta.get("choices") or ())
                + " or a 3-vector [x, y, z] of numbers")
    if kind == "coordinates":
        return ("a position [a, b, c] in the spacetime's chart: numbers (lengths, angles in "
                'radians) or strings with a unit, like "90 deg"')
    if kind == "angle":
        unit = meta.get("unit") or "rad"
        factor = unit_factor(unit, "angle")
        shown = {key: None if meta.get(key) is None else meta[key] / factor
                 for key in ("min", "max")}
        return f'an angle{_range_text(shown, unit)} (a number in {unit} or a string like "40 deg")'
    if kind == "temperature":
        return f'a temperature{_range_text(meta, "K")} (a number in K or a string like "4500 K")'
    if kind == "transform":
        return ("a list of transform operations ({translate = [x, y, z]}, {rotate = {axis = "
                '[x, y, z], angle = "90 deg"}}, {scale = [sx, sy, sz] or s}, {matrix = '
                "[[4 numbers] x 4]}, {look_at = {origin = .., target = .., up = ..}})")
    if kind == "path":
        return "the path of an existing file (relative to the scene file)"
    if kind == "radiance":
        rng = "" if meta.get("max") is None else f" <= {_number_text(meta['max'])}"
        return (f"a radiance (3 non-negative numbers{rng}, 1 number for grey, or "
                '{type = "blackbody", temperature = "4500 K", scale = 1})')
    if kind == "rgb_or_texture":
        return (describe({**meta, "kind": "rgb"}) + ', or a texture table ({type = "bitmap", '
                'file = "map.png", scale = 1} or {type = "checkerboard", color0 = [..], '
                "color1 = [..], frequency = 8})")
    if kind == "choice":
        return "one of " + ", ".join(f'"{c}"' for c in meta.get("choices") or ())
    if kind == "number_or_choice":
        return ("a number" + _range_text(meta) + ", a numeric string, or "
                + " or ".join(f'"{c}"' for c in meta.get("choices") or ()))
    if kind.startswith("table:"):
        plugin_kind = kind.split(":", 1)[1]
        return f"a {plugin_kind} table with a type ({', '.join(names(plugin_kind)) or 'none'})"
    if kind == "ref:bsdf":
        return "the name of a [bsdfs] entry or an inline bsdf table"
    return f"a value of kind {kind}"


# --- reading values by kind ------------------------------------------------------------------

def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_range(ctx, path, meta, x, found, *, expected=None):
    """``x`` (in the stored, canonical unit) within meta's inclusive min/max."""
    expected = expected or describe(meta)
    if not math.isfinite(x):
        raise ctx.error(path, expected=expected, found=found, reason="not a finite number")
    low, high = meta.get("min"), meta.get("max")
    if low is not None and x < low:
        raise ctx.error(path, expected=expected, found=found, reason="below the minimum")
    if high is not None and x > high:
        raise ctx.error(path, expected=expected, found=found, reason="above the maximum")


def _read_numbers(value, count, ctx, path, expected):
    """A list of ``count`` finite numbers -> list of floats."""
    if not isinstance(value, list):
        raise ctx.error(path, expected=expected, found=value,
                        reason=f"a {_type_word(value)}, not a list")
    if len(value) != count:
        raise ctx.error(path, expected=expected, found=value,
                        reason=f"{len(value)} element{'' if len(value) == 1 else 's'}, "
                        f"need {count}")
    for index, item in enumerate(value):
        if not _is_number(item):
            raise ctx.error(path + (index,), expected="a number", found=item,
                            reason=f"a {_type_word(item)}")
        if not math.isfinite(item):
            raise ctx.error(path + (index,), expected="a finite number", found=item)
    return [float(item) for item in value]


def _type_word(value) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


def _wrong_type(ctx, path, meta, value, expected=None):
    return ctx.error(path, expected=expected or describe(meta), found=value,
                     reason=f"a {_type_word(value)}")


def _array(values, meta):
    if meta.get("static"):
        return tuple(values)
    return jnp.asarray(np.asarray(values, dtype=np.float64))


def _read_rgb(value, meta, ctx, path):
    expected = describe(meta)
    if _is_number(value):
        values = [float(value)] * 3
    else:
        values = _read_numbers(value, 3, ctx, path, expected)
    bounds = {"min": 0.0 if meta.get("min") is None else meta["min"], "max": meta.get("max")}
    for index, x in enumerate(values):
        where = path + (index,) if isinstance(value, list) else path
        _check_range(ctx, where, bounds, x, value[index] if isinstance(value, list) else value,
                     expected=expected)
    return _array(values, meta), value


def _read_quantity(value, meta, ctx, path, dimension, default_unit):
    expected = describe(meta)
    try:
        x = parse_quantity(value, dimension, default_unit=default_unit)
    except UnitError as error:
        raise ctx.error(path, expected=expected, found=value, reason=error.reason) from None
    _check_range(ctx, path, meta, x, value)
    return x


def _read_coordinates(value, meta, ctx, path):
    """A chart position: 3 elements, each a bare number or a quantity with a unit (converted
    per element); a :class:`scenes._units.Coordinates` that remembers each element's dimension."""
    expected = describe(meta)
    if not isinstance(value, list):
        raise ctx.error(path, expected=expected, found=value,
                        reason=f"a {_type_word(value)}, not a list")
    if len(value) != 3:
        raise ctx.error(path, expected=expected, found=value,
                        reason=f"{len(value)} element{'' if len(value) == 1 else 's'}, need 3")
    numbers, dimensions = [], []
    for index, item in enumerate(value):
        try:
            x, dimension = parse_coordinate(item)
        except UnitError as error:
            raise ctx.error(path + (index,), expected="a number or a quantity with a unit "
                            '(like "90 deg")', found=item, reason=error.reason) from None
        if not math.isfinite(x):
            raise ctx.error(path + (index,), expected="a finite number", found=item)
        numbers.append(x)
        dimensions.append(dimension)
    return Coordinates(numbers, dimensions)


def _read_transform(value, meta, ctx, path):
    from ._transform import build_transform

    expected = describe(meta)
    ops = [value] if isinstance(value, dict) else value
    if not isinstance(ops, list):
        raise _wrong_type(ctx, path, meta, value)
    converted = []
    for index, op in enumerate(ops):
        where = path + (index,) if isinstance(value, list) else path
        if not isinstance(op, dict) or len(op) != 1:
            raise ctx.error(where,
                            expected="a table with exactly one of " + ", ".join(_TRANSFORM_OPS),
                            found=op, reason=f"a {_type_word(op)}" if not isinstance(op, dict)
                            else f"{len(op)} keys")
        (name, arg), = op.items()
        if name not in _TRANSFORM_OPS:
            raise _unknown_key(ctx, where, name, _TRANSFORM_OPS, "a transform operation")
        where = where + (name,)
        if name == "translate":
            converted.append({name: _read_numbers(arg, 3, ctx, where, "a 3-vector [x, y, z]")})
        elif name == "scale":
            if _is_number(arg):
                converted.append({name: float(arg)})
            else:
                converted.append({name: _read_numbers(arg, 3, ctx, where,
                                                      "a 3-vector [sx, sy, sz] or one number")})
        elif name == "matrix":
            if not isinstance(arg, list) or len(arg) != 4:
                raise ctx.error(where, expected="4 rows of 4 numbers", found=arg)
            converted.append({name: [_read_numbers(row, 4, ctx, where + (r,), "a row of 4 numbers")
                                     for r, row in enumerate(arg)]})
        elif name == "rotate":
            keys = ("axis", "angle")
            converted.append({name: _read_subtable(
                arg, keys, ctx, where, "a rotation {axis = [x, y, z], angle = \"90 deg\"}",
                axis=lambda v, p: _read_numbers(v, 3, ctx, p, "a 3-vector axis [x, y, z]"),
                angle=lambda v, p: _read_quantity(v, _meta("angle", unit="deg"), ctx, p,
                                                  "angle", "deg"))})
        else:  # look_at
            vec = lambda v, p: _read_numbers(v, 3, ctx, p, "a 3-vector [x, y, z]")  # noqa: E731
            converted.append({name: _read_subtable(
                arg, ("origin", "target", "up"), ctx, where, "{origin = .., target = .., up = ..}",
                origin=vec, target=vec, up=vec)})
    try:
        matrix = np.asarray(build_transform(converted), dtype=np.float64)
    except (ValueError, TypeError) as error:
        raise ctx.error(path, expected=expected, found=value, reason=str(error)) from None
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise ctx.error(path, expected=expected, found=value, reason="not a finite 4x4 matrix")
    return jnp.asarray(matrix), value


def _read_subtable(value, keys, ctx, path, expected, **readers):
    if not isinstance(value, dict):
        raise ctx.error(path, expected=expected, found=value, reason=f"a {_type_word(value)}")
    for key in value:
        if key not in keys:
            raise _unknown_key(ctx, path, key, keys, expected)
    out = {}
    for key in keys:
        if key not in value:
            raise ctx.error(path + (key,), expected=expected, reason=f'missing key "{key}"')
        out[key] = readers[key](value[key], path + (key,))
    return out


def _read_path(value, meta, ctx, path):
    if not isinstance(value, str) or not value:
        raise _wrong_type(ctx, path, meta, value)
    # a path typed on the command line (an override) is relative to where it was typed
    base_dir = Path.cwd() if ctx.origin(path) is not None else ctx.base_dir
    resolved = (base_dir / Path(value).expanduser()).resolve()
    if not resolved.is_file():
        raise ctx.error(path, expected=describe(meta), found=value,
                        reason=f"no such file: {resolved}")
    return str(resolved), str(resolved)


def _read_radiance(value, meta, ctx, path):
    if not isinstance(value, dict):
        return _read_rgb(value, {**meta, "min": 0.0}, ctx, path)
    from ._color import radiance_from_spec

    expected = describe(meta)
    keys = ("type", "temperature", "scale", "white_balance")
    for key in value:
        if key not in keys:
            raise _unknown_key(ctx, path, key, keys, "a blackbody")
    if value.get("type") != "blackbody":
        raise ctx.error(path + ("type",), expected='"blackbody"', found=value.get("type"),
                        reason="the only radiance table type")
    if "temperature" not in value:
        raise ctx.error(path + ("temperature",), expected=expected, reason='missing "temperature"')
    spec = {"type": "blackbody",
            "temperature": _read_quantity(value["temperature"], _meta("temperature", min=0.0), ctx,
                                          path + ("temperature",), "temperature", "K")}
    if "scale" in value:
        scale = value["scale"]
        if not _is_number(scale):
            raise _wrong_type(ctx, path + ("scale",), _meta("float", min=0.0), scale)
        _check_range(ctx, path + ("scale",), _meta("float", min=0.0), float(scale), scale)
        spec["scale"] = float(scale)
    if "white_balance" in value:
        spec["white_balance"] = value["white_balance"]  # checked by radiance_from_spec
    try:
        rgb = np.asarray(radiance_from_spec(spec), dtype=np.float64)
    except (ValueError, TypeError) as error:
        raise ctx.error(path, expected=expected, found=value, reason=str(error)) from None
    high = meta.get("max")
    if high is not None and np.any(rgb > high):
        raise ctx.error(path, expected=expected, found=value, reason="above the maximum")
    return _array(rgb.tolist(), meta), value


def _read_rgb_or_texture(value, meta, ctx, path):
    """An ``rgb`` as by :func:`_read_rgb`, or a texture table (scenes/textures): its keys read
    by the kinds of the texture's own parameters (``file``: a path relative to the scene
    file), colours within the parameter's bounds, and the texture's values checked against
    them. Returns (an rgb array or the texture, source with defaults filled in)."""
    if not isinstance(value, dict):
        return _read_rgb(value, meta, ctx, path)
    from .textures import TEXTURE_TYPES

    known_types = ", ".join(f'"{name}"' for name in sorted(TEXTURE_TYPES))
    if "type" not in value:
        raise ctx.error(path + ("type",), expected=f"a texture type ({known_types})",
                        reason='missing required key "type" of a texture table')
    type_name = value["type"]
    if not isinstance(type_name, str) or type_name not in TEXTURE_TYPES:
        reason = (_suggest(type_name, TEXTURE_TYPES) or "unknown texture type"
                  if isinstance(type_name, str) else f"a {_type_word(type_name)}")
        raise ctx.error(path + ("type",), expected=f"a texture type ({known_types})",
                        found=type_name, reason=reason)
    cls = TEXTURE_TYPES[type_name]
    fields = {field.name: field for field in parameters(cls)}
    known = ("type",) + tuple(fields)
    for key in value:
        if key not in known:
            raise _unknown_key(ctx, path, key, known, f'a "{type_name}" texture')
    low, high = meta.get("min"), meta.get("max")
    kwargs, source = {}, {"type": type_name}
    for name, field in fields.items():
        field_meta = field.metadata
        if field_meta["kind"] == "rgb":  # a colour of the texture: the parameter's bounds
            field_meta = {**field_meta, "min": low, "max": high}
        if name in value:
            kwargs[name], source[name] = read_param(value[name], field_meta, ctx, path + (name,))
        elif _has_default(field):
            default = _default_source(field)
            if default is not None:
                source[name] = default
        else:
            raise ctx.error(path + (name,), expected=describe(field_meta),
                            reason=f'missing required key "{name}" of a "{type_name}" texture')
    try:
        texture = cls.from_params(**kwargs)
    except (ValueError, TypeError, OSError) as error:
        raise ctx.error(path, reason=f'invalid "{type_name}" texture: {error}') from None
    smallest, largest = texture.value_range()
    where = path + ("scale",) if "scale" in value else path
    found = value.get("scale", value)
    if high is not None and largest > high:
        raise ctx.error(where, expected=describe(meta), found=found,
                        reason=f"the texture reaches {largest:g}, above the maximum "
                        f"{_number_text(high)}")
    if low is not None and smallest < low:
        raise ctx.error(where, expected=describe(meta), found=found,
                        reason=f"the texture reaches {smallest:g}, below the minimum "
                        f"{_number_text(low)}")
    return texture, source


def _read_bsdf_ref(value, ctx, path):
    if isinstance(value, str):
        if value not in ctx.bsdfs:
            defined = sorted(ctx.bsdfs)
            hint = _suggest(value, defined)
            listing = ", ".join(f'"{n}"' for n in defined) if defined else "none are defined"
            raise ctx.error(path, expected=f"the name of a [bsdfs] entry ({listing}) or an inline "
                            "bsdf table", found=value,
                            reason=hint or "no bsdf of that name")
        return ctx.bsdfs[value], value
    if isinstance(value, dict):
        return build_plugin("bsdf", value, path, ctx)
    raise _wrong_type(ctx, path, _meta("ref:bsdf"), value)


def read_param(value, meta, ctx, path):
    """(constructor argument, source value) for ``value`` read by parameter metadata ``meta``."""
    kind = meta["kind"]
    if kind == "float":
        if not _is_number(value):
            raise _wrong_type(ctx, path, meta, value)
        _check_range(ctx, path, meta, float(value), value)
        return float(value), value
    if kind == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not _is_number(value) or not isinstance(value, int):
            raise _wrong_type(ctx, path, meta, value)
        _check_range(ctx, path, meta, value, value)
        return value, value
    if kind == "bool":
        if not isinstance(value, bool):
            raise _wrong_type(ctx, path, meta, value)
        return value, value
    if kind == "str":
        if not isinstance(value, str):
            raise _wrong_type(ctx, path, meta, value)
        return value, value
    if kind == "choice":
        choices = tuple(meta.get("choices") or ())
        if not isinstance(value, str) or value not in choices:
            reason = (_suggest(value, choices) or "not one of them") if isinstance(value, str) \
                else f"a {_type_word(value)}"
            raise ctx.error(path, expected=describe(meta), found=value, reason=reason)
        return value, value
    if kind == "number_or_choice":
        # a plain TOML number, or a string (a keyword of ``choices`` or a number such as
        # "6 M") that the plugin's own parser reads
        if _is_number(value):
            _check_range(ctx, path, meta, float(value), value)
            return float(value), value
        if not isinstance(value, str):
            raise _wrong_type(ctx, path, meta, value)
        return value, value
    if kind == "rgb":
        return _read_rgb(value, meta, ctx, path)
    if kind == "vec3":
        return _array(_read_numbers(value, 3, ctx, path, describe(meta)), meta), value
    if kind == "vec3_or_choice":
        if isinstance(value, str):
            choices = tuple(meta.get("choices") or ())
            if value not in choices:
                raise ctx.error(path, expected=describe(meta), found=value,
                                reason=_suggest(value, choices) or "not one of them")
            return value, value
        if not isinstance(value, list):
            raise _wrong_type(ctx, path, meta, value)
        return _array(_read_numbers(value, 3, ctx, path, describe(meta)), meta), value
    if kind == "coordinates":
        return _read_coordinates(value, meta, ctx, path), value
    if kind == "angle":
        unit = meta.get("unit") or "rad"
        return _read_quantity(value, meta, ctx, path, "angle", unit), value
    if kind == "temperature":
        return _read_quantity(value, meta, ctx, path, "temperature", "K"), value
    if kind == "transform":
        return _read_transform(value, meta, ctx, path)
    if kind == "path":
        return _read_path(value, meta, ctx, path)
    if kind == "radiance":
        return _read_radiance(value, meta, ctx, path)
    if kind == "rgb_or_texture":
        return _read_rgb_or_texture(value, meta, ctx, path)
    if kind.startswith("table:"):
        return build_plugin(kind.split(":", 1)[1], value, path, ctx)
    if kind == "ref:bsdf":
        return _read_bsdf_ref(value, ctx, path)
    raise RuntimeError(f"parameter at {format_key_path(path)} has unknown kind {kind!r}")


# --- defaults as plain data ------------------------------------------------------------------

def _plain(value):
    """A default as TOML-able data, or None where it has no such form."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        items = [_plain(v) for v in value]
        return None if any(v is None for v in items) else items
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items() if _plain(v) is not None}
    return None


def _default_source(field):
    default = field.default
    if default is dataclasses.MISSING:
        default = field.default_factory()
    kind = field.metadata["kind"]
    if kind == "angle" and _is_number(default):
        return f"{float(default)!r} rad"  # unambiguous whatever the parameter's unit
    plain = _plain(default)
    if kind == "transform" and isinstance(plain, list) and len(plain) == 4:
        return [{"matrix": plain}]
    return plain


def _has_default(field) -> bool:
    return (field.default is not dataclasses.MISSING
            or field.default_factory is not dataclasses.MISSING)


# --- plugins and tables ----------------------------------------------------------------------

def _check_table(ctx, path, value, expected):
    if not isinstance(value, dict):
        raise ctx.error(path, expected=expected, found=value, reason=f"a {_type_word(value)}")


def _plugin_class(kind, table, path, ctx):
    known = names(kind)
    expected = f"a {kind} table with a type ({', '.join(known) or 'none registered'})"
    _check_table(ctx, path, table, expected)
    if "type" not in table:
        raise ctx.error(path + ("type",), expected=f"a {kind} type ({', '.join(known)})",
                        reason='missing required key "type"')
    type_name = table["type"]
    if not isinstance(type_name, str):
        raise ctx.error(path + ("type",), expected=f"a {kind} type name ({', '.join(known)})",
                        found=type_name, reason=f"a {_type_word(type_name)}")
    try:
        return lookup(kind, type_name)
    except KeyError:
        hint = _suggest(type_name, known)
        raise ctx.error(path + ("type",), expected=f"a {kind} type ({', '.join(known) or 'none'})",
                        found=type_name, reason=hint or f"unknown {kind} type") from None


def build_plugin(kind, table, path, ctx, extra_keys=()):
    """Instantiate the ``kind`` plugin described by ``table``; returns (instance, source).

    ``extra_keys`` are keys of the table the caller reads itself (a shape's name, bsdf ...).
    """
    cls = _plugin_class(kind, table, path, ctx)
    fields = {field.name: field for field in parameters(cls)}
    known = ("type",) + tuple(fields) + tuple(extra_keys)
    for key in table:
        if key not in known:
            hint = getattr(cls, "moved_key_hint", None)
            moved = hint(key) if hint is not None else None
            if moved:
                raise ctx.error(path + (key,), found=str(key), reason=moved,
                                expected=f'a key of a "{cls.type_name}" {kind} '
                                f"({', '.join(known)})")
            raise _unknown_key(ctx, path, key, known, f'a "{cls.type_name}" {kind}')
    kwargs, source = {}, {"type": table["type"]}
    for name, field in fields.items():
        where = path + (name,)
        if name in table:
            kwargs[name], source[name] = read_param(table[name], field.metadata, ctx, where)
        elif _has_default(field):
            default = _default_source(field)
            if default is not None:
                source[name] = default
        else:
            raise ctx.error(where, expected=describe(field.metadata),
                            reason=f'missing required key "{name}" of a "{cls.type_name}" {kind}')
    factory = getattr(cls, "from_params", cls)
    try:
        instance = factory(**kwargs)
    except (ValueError, TypeError, OSError) as error:
        raise ctx.error(path, reason=f'invalid "{cls.type_name}" {kind}: {error}') from None
    return instance, source


def _read_spacetime(table, ctx):
    path = ("spacetime",)
    table = DEFAULT_SPACETIME if table is None else table
    if names("spacetime"):
        return build_plugin("spacetime", table, path, ctx)
    # no spacetime plugins yet: flat space only, transported as straight lines (spacetime None)
    _check_table(ctx, path, table, 'a spacetime table with a type ("minkowski")')
    for key in table:
        if key != "type":
            raise _unknown_key(ctx, path, key, ("type",), 'a "minkowski" spacetime')
    if table.get("type") != "minkowski":
        raise ctx.error(path + ("type",), expected='a spacetime type ("minkowski")',
                        found=table.get("type"),
                        reason="only flat space is available so far")
    return None, {"type": "minkowski"}


def _render_metas():
    metas = {}
    for field in dataclasses.fields(RenderSettings):
        if field.name in RENDER_PARAMS:
            metas[field.name] = RENDER_PARAMS[field.name]
        else:
            kind = {bool: "bool", int: "int", float: "float", str: "str"}.get(type(field.default))
            metas[field.name] = _meta(kind or "str")
    return metas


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
                table[field.name], metas[field.name], ctx, path + (field.name,))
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
    flat = spacetime is None or isinstance(spacetime, Minkowski)
    expected = '"static", "orbit" or { angular_velocity = <rad per unit time> }'
    if value == "static":
        return 0.0, value
    if flat or isinstance(spacetime, AbstractSphericalWormhole):
        raise ctx.error(path, expected='"static" in flat space and in wormholes', found=value,
                        reason="surfaces there are at rest (moving shapes are not supported "
                        "yet)")
    if value == "orbit":
        center, _ = shape.bounding_sphere()
        r = float(np.linalg.norm(np.asarray(center, dtype=np.float64)))
        mass = float(getattr(spacetime, "mass", 1.0))
        spin = float(getattr(spacetime, "a", getattr(spacetime, "spin", 0.0)))
        return float(mass**0.5 / (r**1.5 + spin * mass**0.5)), value
    if isinstance(value, dict) and set(value) == {"angular_velocity"} and _is_number(
            value["angular_velocity"]):
        return float(value["angular_velocity"]), value
    raise ctx.error(path, expected=expected, found=value)


def _read_shapes(entries, ctx, spacetime=None):
    path = ("shapes",)
    entries = [] if entries is None else entries
    if not isinstance(entries, list):
        raise ctx.error(path, expected="an array of tables ([[shapes]])", found=entries,
                        reason=f"a {_type_word(entries)}")
    objects, sources, seen = [], [], {}
    for index, entry in enumerate(entries):
        where = path + (index,)
        _plugin_class("shape", entry, where, ctx)  # a table with a known type, checked first
        name = entry.get("name")
        if name is not None:
            if not isinstance(name, str) or not name or name.isdigit():
                raise ctx.error(where + ("name",), found=name,
                                expected="a non-empty string that is not a number")
            if name in seen:
                raise ctx.error(where + ("name",), expected="a name no other shape has", found=name,
                                reason=f"shapes[{seen[name]}] has it too")
            seen[name] = index
        shape, source = build_plugin("shape", entry, where, ctx, extra_keys=SHAPE_ENTRY_KEYS)
        if name is not None:
            source = {"type": source["type"], "name": name,
                      **{k: v for k, v in source.items() if k != "type"}}
        if "bsdf" in entry:
            bsdf, source["bsdf"] = _read_bsdf_ref(entry["bsdf"], ctx, where + ("bsdf",))
        elif DEFAULT_BSDF["type"] in names("bsdf"):
            bsdf, source["bsdf"] = build_plugin("bsdf", dict(DEFAULT_BSDF), where + ("bsdf",), ctx)
        else:
            raise ctx.error(where + ("bsdf",), expected=describe(_meta("ref:bsdf")),
                            reason='missing required key "bsdf"')
        emitter = None
        if "emitter" in entry:
            emitter, source["emitter"] = build_plugin("emitter", entry["emitter"],
                                                      where + ("emitter",), ctx)
        omega = 0.0
        if "frame" in entry:
            omega, source["frame"] = _read_shape_frame(entry["frame"], spacetime, shape, ctx,
                                                       where + ("frame",))
        objects.append(SceneObject(shape, bsdf, emitter, name=name or format_key_path(where),
                                   angular_velocity=omega))
        sources.append(source)
    return tuple(objects), sources


# --- the schema, for overrides ---------------------------------------------------------------

def _child_schema(schema, key, node):
    """The schema of ``node[key]`` given the schema of ``node``."""
    form = schema[0]
    if form == "top":
        if key == "sky" and isinstance(node, dict) and isinstance(node.get("sky"), dict) \
                and ("upper" in node["sky"] or "lower" in node["sky"]):
            return ("wormhole_sky",)
        return {"camera": ("plugin", "camera", ()), "sky": ("plugin", "sky", ("mirror_lower",)),
                "disk": ("plugin", "disk", ()),
                "spacetime": ("plugin", "spacetime", ()), "render": ("render",),
                "bsdfs": ("named", "bsdf"),
                "shapes": ("list", ("plugin", "shape", SHAPE_ENTRY_KEYS))}.get(key, ("opaque",))
    if form == "named":
        return ("plugin", schema[1], ())
    if form == "wormhole_sky":
        return ("plugin", "sky", ()) if key in ("upper", "lower") else ("opaque",)
    if form == "list":
        return schema[1]
    if form == "plugin":
        if schema[1] == "shape" and key == "bsdf":
            return ("plugin", "bsdf", ())
        if schema[1] == "shape" and key == "emitter":
            return ("plugin", "emitter", ())
        field = _plugin_fields(schema[1], node).get(key)
        if field is not None:
            kind = field.metadata["kind"]
            if kind.startswith("table:"):
                return ("plugin", kind.split(":", 1)[1], ())
            if kind == "ref:bsdf":
                return ("plugin", "bsdf", ())
            if kind == "rgb_or_texture":
                return ("texture",)
    return ("opaque",)


def _plugin_fields(kind, node) -> dict:
    if not isinstance(node, dict) or not isinstance(node.get("type"), str):
        return {}
    try:
        return {field.name: field for field in parameters(lookup(kind, node["type"]))}
    except KeyError:
        return {}


def _texture_keys(node):
    """The keys of a texture table ``node`` of a known type (else none: an rgb, or unknown)."""
    from .textures import TEXTURE_TYPES

    type_name = node.get("type") if isinstance(node, dict) else None
    if not isinstance(type_name, str) or type_name not in TEXTURE_TYPES:
        return ()
    return ("type",) + tuple(field.name for field in parameters(TEXTURE_TYPES[type_name]))


def known_keys(path, tree):
    """The keys the schema allows in the table at ``path`` of ``tree`` (for overrides)."""
    schema, node = ("top",), tree
    for key in path:
        schema = _child_schema(schema, key, node)
        if isinstance(node, dict):
            node = node.get(key)
        elif isinstance(node, list) and isinstance(key, int) and key < len(node):
            node = node[key]
        else:
            node = None
    form = schema[0]
    if form == "top":
        return TOP_KEYS
    if form == "render":
        return tuple(field.name for field in dataclasses.fields(RenderSettings))
    if form == "named":
        return ANY_KEY
    if form == "wormhole_sky":
        return WORMHOLE_SKY_KEYS
    if form == "texture":
        return _texture_keys(node)
    if form == "plugin":
        return ("type",) + tuple(schema[2]) + tuple(_plugin_fields(schema[1], node))
    return ()


# --- files, presets, the entry point ---------------------------------------------------------

def presets_dir() -> Path:
    """The folder of the preset scene files (package data ``scenes/presets/*.toml``)."""
    return Path(__file__).resolve().parent / "presets"


def list_presets() -> list[tuple[str, str]]:
    """(name, one-line description) of every preset, sorted by name; the description is the
    text of the preset file's first comment line."""
    presets = []
    for file in sorted(presets_dir().glob("*.toml")):
        description = ""
        for line in file.read_text(encoding="utf-8").splitlines():
            if line.strip().startswith("#"):
                description = line.strip().lstrip("#").strip()
                break
        presets.append((file.stem, description))
    return presets


def _parse_toml(text: str, file: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        match = re.search(r"\(at line (\d+), column (\d+)\)", message)
        line = int(match.group(1)) if match else None
        reason = (message[:match.start()].strip() + f" (column {match.group(2)})" if match
                  else message)
        raise SceneError(file=file, line=line, reason=f"invalid TOML: {reason}") from None


def _plain_tree(node):
    """A Python scene tree as TOML would give it: tuples and arrays become lists, numpy
    scalars Python numbers (a copy; the caller's dict is left alone)."""
    if isinstance(node, Mapping):
        return {key: _plain_tree(value) for key, value in node.items()}
    if isinstance(node, (list, tuple)):
        return [_plain_tree(value) for value in node]
    if isinstance(node, (np.ndarray, np.generic)) or type(node).__module__.startswith("jax"):
        return _plain_tree(np.asarray(node).tolist())
    return copy.deepcopy(node)


def _read_scene(scene):
    """(tree, file as given or None, TOML text or None, base folder for relative paths)."""
    if isinstance(scene, Mapping):
        return _plain_tree(scene), None, None, Path.cwd()
    if not isinstance(scene, (str, os.PathLike)):
        raise SceneError(expected="a scene file path, a preset name or a dict",
                         found=type(scene).__name__, reason="cannot load this")
    file = Path(scene)
    if not file.is_file() and isinstance(scene, str) and re.fullmatch(r"[A-Za-z0-9_.-]+", scene):
        preset = presets_dir() / f"{scene}.toml"
        if preset.is_file():
            file = preset
    if not file.is_file():
        presets = ", ".join(name for name, _ in list_presets()) or "none"
        raise SceneError(file=str(scene),
                         reason=f"no such scene file or preset (presets: {presets})")
    shown = str(scene) if file == Path(scene) else str(file)
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise SceneError(file=shown, reason=f"cannot read the scene file: {error}") from None
    return _parse_toml(text, shown), shown, text, file.resolve().parent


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
    ctx = _Context(file=file, base_dir=base_dir, lines=key_lines(text) if text else {},
                   origins=origins)
    for key in tree:
        if key not in TOP_KEYS:
            raise _unknown_key(ctx, (), key, TOP_KEYS, "a scene")
    source: dict = {}
    bsdf_sources = _read_bsdfs(tree.get("bsdfs"), ctx)  # first: any table may refer to them
    spacetime, source["spacetime"] = _read_spacetime(tree.get("spacetime"), ctx)
    if "camera" not in tree:
        raise ctx.error(("camera",), expected=describe(_meta("table:camera")),
                        reason="missing required table [camera]")
    camera, source["camera"] = _read_camera(tree["camera"], spacetime, ctx)
    disk = None
    if tree.get("disk") is not None:
        if isinstance(spacetime, (Minkowski, type(None))):
            raise ctx.error(("disk",), reason="an accretion disk needs a black-hole spacetime "
                            '([spacetime] type = "kerr" or "schwarzschild")')
        disk, source["disk"] = build_plugin("disk", tree["disk"], ("disk",), ctx)
        disk = disk.for_spacetime(spacetime)
    sky_table = tree.get("sky")
    if sky_table is None and DEFAULT_SKY["type"] not in names("sky"):
        raise ctx.error(("sky",), expected=describe(_meta("table:sky")),
                        reason="missing [sky] and no default constant sky")
    sky_lower = None
    if isinstance(spacetime, AbstractSphericalWormhole):
        sky, sky_lower, source["sky"] = _read_wormhole_skies(sky_table, ctx)
    else:
        if isinstance(sky_table, dict) and any(key in sky_table for key in WORMHOLE_SKY_KEYS):
            raise ctx.error(("sky",), expected="a sky table with a type",
                            reason="[sky.upper], [sky.lower] and mirror_lower need a wormhole "
                            '([spacetime] type = "dneg_wormhole" or "ellis_wormhole")')
        sky, source["sky"] = build_plugin("sky", copy.deepcopy(DEFAULT_SKY) if sky_table is None
                                          else sky_table, ("sky",), ctx)
    settings, source["render"] = _read_render(tree.get("render"), ctx)
    if bsdf_sources:
        source["bsdfs"] = bsdf_sources
    objects, shape_sources = _read_shapes(tree.get("shapes"), ctx, spacetime)
    if shape_sources:
        source["shapes"] = shape_sources
    scene = Scene(camera=camera, objects=objects, sky=sky, settings=settings, spacetime=spacetime,
                  disk=disk, sky_lower=sky_lower, source=source,
                  path=None if file is None else str(file))
    check_scene(scene, ctx)  # the rules across sections (scenes/_rules.py)
    if settings.color == "spectral":
        scene = dataclasses.replace(scene, spectral=_spectral_scene(scene, ctx))
    return scene


def _spectral_scene(scene, ctx):
    """The scene's colours as spectra (scenes/_spectral_scene.py), or a SceneError at the key
    that spectral mode cannot render."""
    from geodesic.render._spectral import HERO_WAVELENGTHS

    from ._spectral_scene import SpectralSceneError, build_spectral_scene

    if isinstance(scene.spacetime, AbstractSphericalWormhole):
        raise ctx.error(("render", "color"), found="spectral",
                        expected='"rgb" in a wormhole spacetime',
                        reason="spectral transport is built for flat scenes and black holes "
                        "(two skies are not upsampled)")
    if scene.disk is not None:
        raise ctx.error(("render", "color"), found="spectral",
                        expected='"rgb" in a scene with a [disk]',
                        reason="the accretion disk has no spectral shading yet")
    try:
        return build_spectral_scene(scene, HERO_WAVELENGTHS)
    except SpectralSceneError as error:
        found = _NOTHING if error.found is None else error.found
        raise ctx.error(error.key_path, found=found, reason=error.reason) from None


def _read_camera(table, spacetime, ctx):
    """(camera, source) of [camera]: the projection's table (scenes/cameras/_camera.py) built
    for ``spacetime``, with the spacetime's defaults in the source; a camera registered as
    itself (test plugins) is used as it is (a beam camera placed in the spacetime)."""
    path = ("camera",)
    if isinstance(table, dict) and table.get("type") in ("kerr", "wormhole"):
        from .cameras._camera import old_spelling

        raise ctx.error(path + ("type",), found=table["type"],
                        expected="a camera projection type (" + ", ".join(
                            f'"{name}"' for name in names("camera") if not name.startswith("_"))
                        + ")", reason=old_spelling(table))
    spec, source = build_plugin("camera", table, path, ctx)
    if isinstance(spec, AbstractBeamCamera):
        return spec.with_spacetime(spacetime), source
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
        raise ctx.error(where, expected=error.expected, found=found,
                        reason=error.reason) from None
    filled = spec.source_defaults(spacetime)
    order = ["type"] + [field.name for field in parameters(type(spec))]
    source = {key: source[key] if key in source else filled[key] for key in order
              if key in source or key in filled}
    return camera, source


def _read_wormhole_skies(table, ctx):
    """(upper sky, lower sky, source) of a wormhole scene's [sky].

    A wormhole has two celestial spheres: ``[sky.upper]`` (l -> +inf) and ``[sky.lower]``
    (l -> -inf), each any sky type; a missing one is the other's copy. A single typed [sky]
    serves both. ``mirror_lower = true`` (in [sky], either form) shows the lower sky mirrored,
    phi -> -phi: for panoramas authored for an observer inside the lower universe, whose
    (theta, phi) is left-handed seen from ours (refs wormhole.md 3; default false).
    """
    from geodesic.render._render_wormhole import MirroredSky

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


def dump_scene(scene: Scene) -> str:
    """The resolved scene ``scene.source`` as TOML text (for the EXR header, ``--dump-scene``);
    loading that text gives the same scene."""
    return dumps(scene.source)
