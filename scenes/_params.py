"""Reading one parameter value by its metadata ``kind`` (scenes/_registry.py): the value kinds.

Each key of a table is read by its parameter's ``kind`` (units converted once here: angles to
radians, temperatures to kelvin). Bounds ``min``/``max`` and defaults apply to the stored value,
so for an ``angle`` they are in radians whatever its ``unit`` (the unit of a plain number in the
file); messages show them in that unit. A plain number as a ``rotate`` angle inside a transform
is in degrees (mitsuba's convention).

:func:`describe` says what a kind accepts; the readers here take the kinds that hold a value
(numbers, colours, vectors, chart positions, quantities, transforms, paths, radiances).
:func:`scenes._build.read_param` dispatches on the kind, to these readers and, for the kinds
that hold typed tables (``table:<kind>``, ``ref:bsdf``, ``rgb_or_texture``), to the builder.
"""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from ._context import _type_word, _unknown_key
from ._registry import names, param_metadata
from ._units import Coordinates, UnitError, parse_coordinate, parse_quantity, unit_factor


def _meta(kind, doc="", *, static=True, **options):
    """Parameter metadata for a value read outside a plugin field (``unit``, ``min``, ``max``,
    ``choices`` as for :func:`scenes._registry.param`); static unless told otherwise."""
    return param_metadata(kind, doc, static=static, **options)


_TRANSFORM_OPS = ("translate", "rotate", "scale", "matrix", "look_at")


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
        rng = _range_text(
            {"min": 0.0 if meta.get("min") is None else meta["min"], "max": meta.get("max")}
        )
        return f"an RGB colour (3 numbers, or 1 number for grey) each{rng}"
    if kind == "vec3":
        return "a 3-vector [x, y, z] of numbers"
    if kind == "vec3_or_choice":
        return (
            " or ".join(f'"{c}"' for c in meta.get("choices") or ())
            + " or a 3-vector [x, y, z] of numbers"
        )
    if kind == "coordinates":
        return (
            "a position [a, b, c] in the spacetime's chart: numbers (lengths, angles in "
            'radians) or strings with a unit, like "90 deg"'
        )
    if kind == "angle":
        unit = meta.get("unit") or "rad"
        factor = unit_factor(unit, "angle")
        shown = {
            key: None if meta.get(key) is None else meta[key] / factor for key in ("min", "max")
        }
        return f'an angle{_range_text(shown, unit)} (a number in {unit} or a string like "40 deg")'
    if kind == "temperature":
        # every temperature is finite and above 0 K (scenes/_units.py), whatever its min
        bounds = dict(meta, min=None) if meta.get("min") in (None, 0.0) else meta
        range_text = _range_text(bounds, "K") or " above 0 K"
        return f'a temperature{range_text} (a number in K or a string like "4500 K")'
    if kind == "transform":
        return (
            "a list of transform operations ({translate = [x, y, z]}, {rotate = {axis = "
            '[x, y, z], angle = "90 deg"}}, {scale = [sx, sy, sz] or s}, {matrix = '
            "[[4 numbers] x 4]}, {look_at = {origin = .., target = .., up = ..}})"
        )
    if kind == "path":
        return "the path of an existing file (relative to the scene file)"
    if kind == "radiance":
        rng = "" if meta.get("max") is None else f" <= {_number_text(meta['max'])}"
        return (
            f"a radiance (3 non-negative numbers{rng}, 1 number for grey, or "
            '{type = "blackbody", temperature = "4500 K", scale = 1})'
        )
    if kind == "rgb_or_texture":
        return (
            describe({**meta, "kind": "rgb"}) + ', or a texture table ({type = "bitmap", '
            'file = "map.png", scale = 1} or {type = "checkerboard", color0 = [..], '
            "color1 = [..], frequency = 8})"
        )
    if kind == "choice":
        return "one of " + ", ".join(f'"{c}"' for c in meta.get("choices") or ())
    if kind == "number_or_choice":
        return (
            "a number"
            + _range_text(meta)
            + ", a numeric string, or "
            + " or ".join(f'"{c}"' for c in meta.get("choices") or ())
        )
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
        raise ctx.error(
            path, expected=expected, found=value, reason=f"a {_type_word(value)}, not a list"
        )
    if len(value) != count:
        raise ctx.error(
            path,
            expected=expected,
            found=value,
            reason=f"{len(value)} element{'' if len(value) == 1 else 's'}, need {count}",
        )
    for index, item in enumerate(value):
        if not _is_number(item):
            raise ctx.error(
                path + (index,), expected="a number", found=item, reason=f"a {_type_word(item)}"
            )
        if not math.isfinite(item):
            raise ctx.error(path + (index,), expected="a finite number", found=item)
    return [float(item) for item in value]


def _wrong_type(ctx, path, meta, value, expected=None):
    return ctx.error(
        path, expected=expected or describe(meta), found=value, reason=f"a {_type_word(value)}"
    )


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
        _check_range(
            ctx,
            where,
            bounds,
            x,
            value[index] if isinstance(value, list) else value,
            expected=expected,
        )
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
        raise ctx.error(
            path, expected=expected, found=value, reason=f"a {_type_word(value)}, not a list"
        )
    if len(value) != 3:
        raise ctx.error(
            path,
            expected=expected,
            found=value,
            reason=f"{len(value)} element{'' if len(value) == 1 else 's'}, need 3",
        )
    numbers, dimensions = [], []
    for index, item in enumerate(value):
        try:
            x, dimension = parse_coordinate(item)
        except UnitError as error:
            raise ctx.error(
                path + (index,),
                expected="a number or a quantity with a unit (like \"90 deg\")",
                found=item,
                reason=error.reason,
            ) from None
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
            raise ctx.error(
                where,
                expected="a table with exactly one of " + ", ".join(_TRANSFORM_OPS),
                found=op,
                reason=f"a {_type_word(op)}" if not isinstance(op, dict) else f"{len(op)} keys",
            )
        ((name, arg),) = op.items()
        if name not in _TRANSFORM_OPS:
            raise _unknown_key(ctx, where, name, _TRANSFORM_OPS, "a transform operation")
        where = where + (name,)
        if name == "translate":
            converted.append({name: _read_numbers(arg, 3, ctx, where, "a 3-vector [x, y, z]")})
        elif name == "scale":
            if _is_number(arg):
                converted.append({name: float(arg)})
            else:
                converted.append(
                    {
                        name: _read_numbers(
                            arg, 3, ctx, where, "a 3-vector [sx, sy, sz] or one number"
                        )
                    }
                )
        elif name == "matrix":
            if not isinstance(arg, list) or len(arg) != 4:
                raise ctx.error(where, expected="4 rows of 4 numbers", found=arg)
            converted.append(
                {
                    name: [
                        _read_numbers(row, 4, ctx, where + (r,), "a row of 4 numbers")
                        for r, row in enumerate(arg)
                    ]
                }
            )
        elif name == "rotate":
            keys = ("axis", "angle")
            converted.append(
                {
                    name: _read_subtable(
                        arg,
                        keys,
                        ctx,
                        where,
                        "a rotation {axis = [x, y, z], angle = \"90 deg\"}",
                        axis=lambda v, p: _read_numbers(v, 3, ctx, p, "a 3-vector axis [x, y, z]"),
                        angle=lambda v, p: _read_quantity(
                            v, _meta("angle", unit="deg"), ctx, p, "angle", "deg"
                        ),
                    )
                }
            )
        else:  # look_at
            vec = lambda v, p: _read_numbers(v, 3, ctx, p, "a 3-vector [x, y, z]")  # noqa: E731
            converted.append(
                {
                    name: _read_subtable(
                        arg,
                        ("origin", "target", "up"),
                        ctx,
                        where,
                        "{origin = .., target = .., up = ..}",
                        origin=vec,
                        target=vec,
                        up=vec,
                    )
                }
            )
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
        raise ctx.error(
            path, expected=describe(meta), found=value, reason=f"no such file: {resolved}"
        )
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
        raise ctx.error(
            path + ("type",),
            expected='"blackbody"',
            found=value.get("type"),
            reason="the only radiance table type",
        )
    if "temperature" not in value:
        raise ctx.error(path + ("temperature",), expected=expected, reason='missing "temperature"')
    spec = {
        "type": "blackbody",
        "temperature": _read_quantity(
            value["temperature"],
            _meta("temperature", min=0.0),
            ctx,
            path + ("temperature",),
            "temperature",
            "K",
        ),
    }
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
