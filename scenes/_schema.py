"""The layout of a scene tree: its sections, the defaults of the optional ones, how [render] is
read, and the keys an override may add at a key path (:func:`known_keys`, for
scenes/_overrides.py)."""

from __future__ import annotations

import dataclasses

from geodesic import RenderSettings

from ._overrides import ANY_KEY
from ._params import _meta
from ._registry import lookup, parameters

TOP_KEYS = ("spacetime", "camera", "sky", "disk", "render", "bsdfs", "shapes")
#: keys of a [[shapes]] entry that are not parameters of the shape itself
SHAPE_ENTRY_KEYS = ("name", "bsdf", "emitter", "frame")
DEFAULT_SPACETIME = {"type": "minkowski"}
DEFAULT_SKY = {"type": "constant", "radiance": [0.0, 0.0, 0.0]}
DEFAULT_BSDF = {"type": "lambertian"}
#: keys of a wormhole's two-sky [sky] table (``_read_wormhole_skies``)
WORMHOLE_SKY_KEYS = ("upper", "lower", "mirror_lower")


#: how each geodesic.RenderSettings field is read (fields not listed: by their default's type)
RENDER_PARAMS = {
    "spp": _meta("int", "samples per pixel", min=1),
    "max_depth": _meta("int", "most scattering events per path", min=0),
    "rr_depth": _meta("int", "scatterings before Russian roulette starts", min=0),
    "seed": _meta("int", "RNG seed", min=0, max=2**32 - 1),
    "tile_size": _meta("int", "pixels per tile edge", min=1),
    "bounce_channels": _meta("bool", "also write the bounce.k channels"),
    "backend": _meta(
        "choice",
        "integrator backend of curved renders (flat scenes: no effect)",
        choices=("jax", "torch"),
    ),
    "light_sampling": _meta(
        "choice",
        "curved scenes: bsdf (BSDF sampling only) or nee (also "
        "next-event estimation toward the disk and emitting shapes, "
        "MIS-combined); flat scenes always use NEE + MIS",
        choices=("bsdf", "nee"),
    ),
    "color": _meta(
        "choice",
        "colour transport: rgb (three channels, the default, faster) or "
        "spectral (hero wavelengths; flat scenes)",
        choices=("rgb", "spectral"),
    ),
}


def _render_metas():
    metas = {}
    for field in dataclasses.fields(RenderSettings):
        if field.name in RENDER_PARAMS:
            metas[field.name] = RENDER_PARAMS[field.name]
        else:
            kind = {bool: "bool", int: "int", float: "float", str: "str"}.get(type(field.default))
            metas[field.name] = _meta(kind or "str")
    return metas


# --- the schema, for overrides ---------------------------------------------------------------


def _child_schema(schema, key, node):
    """The schema of ``node[key]`` given the schema of ``node``."""
    form = schema[0]
    if form == "top":
        if (
            key == "sky"
            and isinstance(node, dict)
            and isinstance(node.get("sky"), dict)
            and ("upper" in node["sky"] or "lower" in node["sky"])
        ):
            return ("wormhole_sky",)
        return {
            "camera": ("plugin", "camera", ()),
            "sky": ("plugin", "sky", ("mirror_lower",)),
            "disk": ("plugin", "disk", ()),
            "spacetime": ("plugin", "spacetime", ()),
            "render": ("render",),
            "bsdfs": ("named", "bsdf"),
            "shapes": ("list", ("plugin", "shape", SHAPE_ENTRY_KEYS)),
        }.get(key, ("opaque",))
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
