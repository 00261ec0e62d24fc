"""Building registered plugins from their typed tables, and reading any parameter by its kind.

A table names its ``type`` (looked up in the registry, scenes/_registry.py) and gives the
plugin's parameters, each read by :func:`read_param`: the value kinds by the readers of
scenes/_params.py, the nested tables (``table:<kind>``, an inline or named bsdf, a texture) here.
A plugin may define a classmethod ``from_params(**params)`` to be built by (e.g. to read a
file); otherwise it is called as ``cls(**params)``; ``ValueError``, ``TypeError`` and
``OSError`` from either become SceneErrors. Parameters left out take their defaults, which the
resolved scene's source records as plain data.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from ._context import _check_table, _suggest, _type_word, _unknown_key
from ._overrides import format_key_path
from ._params import (
    _array,
    _check_range,
    _is_number,
    _meta,
    _number_text,
    _read_coordinates,
    _read_numbers,
    _read_path,
    _read_quantity,
    _read_radiance,
    _read_rgb,
    _read_transform,
    _wrong_type,
    describe,
)
from ._registry import lookup, names, parameters

# --- the kinds that hold tables, and the dispatch --------------------------------------------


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
        raise ctx.error(
            path + ("type",),
            expected=f"a texture type ({known_types})",
            reason='missing required key "type" of a texture table',
        )
    type_name = value["type"]
    if not isinstance(type_name, str) or type_name not in TEXTURE_TYPES:
        reason = (
            _suggest(type_name, TEXTURE_TYPES) or "unknown texture type"
            if isinstance(type_name, str)
            else f"a {_type_word(type_name)}"
        )
        raise ctx.error(
            path + ("type",),
            expected=f"a texture type ({known_types})",
            found=type_name,
            reason=reason,
        )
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
            raise ctx.error(
                path + (name,),
                expected=describe(field_meta),
                reason=f'missing required key "{name}" of a "{type_name}" texture',
            )
    try:
        texture = cls.from_params(**kwargs)
    except (ValueError, TypeError, OSError) as error:
        raise ctx.error(path, reason=f'invalid "{type_name}" texture: {error}') from None
    smallest, largest = texture.value_range()
    where = path + ("scale",) if "scale" in value else path
    found = value.get("scale", value)
    if high is not None and largest > high:
        raise ctx.error(
            where,
            expected=describe(meta),
            found=found,
            reason=f"the texture reaches {largest:g}, above the maximum {_number_text(high)}",
        )
    if low is not None and smallest < low:
        raise ctx.error(
            where,
            expected=describe(meta),
            found=found,
            reason=f"the texture reaches {smallest:g}, below the minimum {_number_text(low)}",
        )
    return texture, source


def _read_bsdf_ref(value, ctx, path):
    if isinstance(value, str):
        if value not in ctx.bsdfs:
            defined = sorted(ctx.bsdfs)
            hint = _suggest(value, defined)
            listing = ", ".join(f'"{n}"' for n in defined) if defined else "none are defined"
            raise ctx.error(
                path,
                expected=f"the name of a [bsdfs] entry ({listing}) or an inline bsdf table",
                found=value,
                reason=hint or "no bsdf of that name",
            )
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
            reason = (
                (_suggest(value, choices) or "not one of them")
                if isinstance(value, str)
                else f"a {_type_word(value)}"
            )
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
                raise ctx.error(
                    path,
                    expected=describe(meta),
                    found=value,
                    reason=_suggest(value, choices) or "not one of them",
                )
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
    return (
        field.default is not dataclasses.MISSING or field.default_factory is not dataclasses.MISSING
    )


# --- plugins and tables ----------------------------------------------------------------------


def _plugin_class(kind, table, path, ctx):
    known = names(kind)
    expected = f"a {kind} table with a type ({', '.join(known) or 'none registered'})"
    _check_table(ctx, path, table, expected)
    if "type" not in table:
        raise ctx.error(
            path + ("type",),
            expected=f"a {kind} type ({', '.join(known)})",
            reason='missing required key "type"',
        )
    type_name = table["type"]
    if not isinstance(type_name, str):
        raise ctx.error(
            path + ("type",),
            expected=f"a {kind} type name ({', '.join(known)})",
            found=type_name,
            reason=f"a {_type_word(type_name)}",
        )
    try:
        return lookup(kind, type_name)
    except KeyError:
        hint = _suggest(type_name, known)
        raise ctx.error(
            path + ("type",),
            expected=f"a {kind} type ({', '.join(known) or 'none'})",
            found=type_name,
            reason=hint or f"unknown {kind} type",
        ) from None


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
                raise ctx.error(
                    path + (key,),
                    found=str(key),
                    reason=moved,
                    expected=f'a key of a "{cls.type_name}" {kind} ({", ".join(known)})',
                )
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
            raise ctx.error(
                where,
                expected=describe(field.metadata),
                reason=f'missing required key "{name}" of a "{cls.type_name}" {kind}',
            )
    factory = getattr(cls, "from_params", cls)
    try:
        instance = factory(**kwargs)
    except (ValueError, TypeError, OSError) as error:
        raise ctx.error(path, reason=f'invalid "{cls.type_name}" {kind}: {error}') from None
    return instance, source
