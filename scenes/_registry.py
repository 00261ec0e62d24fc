"""The registry that maps a scene table's ``type = "..."`` to a class (no if/elif chains).

Every plugin is a final ``@pytree_dataclass`` registered under a kind and a name::

    @register("bsdf", "lambertian")
    @pytree_dataclass
    class Lambertian(AbstractBSDF):
        \"\"\"Ideal diffuse reflection ...\"\"\"
        reflectance: object = param((0.5, 0.5, 0.5), kind="rgb", doc="albedo rho per channel",
                                    min=0.0, max=1.0)

The loader reads each field's metadata to convert and check the value from the file:

* ``kind``: how the TOML value is read. ``float``, ``int``, ``bool``, ``str``, ``rgb`` (three
  non-negative floats, or a single float for grey), ``vec3`` (three floats), ``angle`` (a
  number in ``unit``, or a string such as "40 deg"; stored in radians), ``temperature`` (a
  number in kelvin or "4500 K"), ``transform`` (a list of ``{translate = [..]}``, ``{rotate =
  {axis = [..], angle = ".. deg"}}``, ``{scale = [..] or s}``, ``{matrix = [[..] x4]}`` applied
  in order, first element outermost, as mitsuba's ``T.translate(..) @ T.rotate(..)``; stored as
  a 4x4 world_from_object matrix), ``path`` (a file that must exist, relative to the scene
  file), ``radiance`` (an ``rgb`` or a table ``{type = "blackbody", temperature = .., scale = ..}``),
  ``choice`` (one of ``choices``), ``table:<kind>`` (a nested typed table of another registry
  kind, e.g. ``table:emitter``), ``ref:bsdf`` (the name of an entry of the ``[bsdfs]`` table,
  or an inline bsdf table).
* ``doc``: one line for ``beamtracer help`` and the generated scene reference.
* ``unit``: for ``angle``, the unit of a plain number ("deg" or "rad").
* ``min``, ``max``: inclusive bounds checked at load time; ``choices`` for ``choice``.
* ``static``: a compile-time constant (pytree metadata), for strings, ints and flags.
"""

from __future__ import annotations

import dataclasses
from typing import Any

_MISSING = dataclasses.MISSING
_REGISTRY: dict[str, dict[str, type]] = {}

KINDS = ("spacetime", "camera", "shape", "bsdf", "emitter", "sky", "disk")


def param_metadata(
    kind: str,
    doc: str = "",
    *,
    unit: str | None = None,
    min: float | None = None,
    max: float | None = None,
    choices: tuple[str, ...] | None = None,
    static: bool = False,
) -> dict[str, Any]:
    """The metadata dict a :func:`param` field carries (the keys of the module docstring);
    also how values read outside a plugin field describe themselves (``scenes._params``)."""
    return {
        "kind": kind,
        "doc": doc,
        "unit": unit,
        "min": min,
        "max": max,
        "choices": choices,
        "static": static,
    }


def param(
    default: Any = _MISSING,
    *,
    kind: str,
    doc: str,
    unit: str | None = None,
    min: float | None = None,
    max: float | None = None,
    choices: tuple[str, ...] | None = None,
    static: bool = False,
):
    """A plugin parameter: a dataclass field carrying what the loader needs to read it."""
    metadata = param_metadata(
        kind, doc, unit=unit, min=min, max=max, choices=choices, static=static
    )
    if default is _MISSING:
        return dataclasses.field(metadata=metadata)
    if isinstance(default, (list, dict)):
        raise TypeError("mutable default; use a tuple")
    return dataclasses.field(default=default, metadata=metadata)


def register(kind: str, name: str):
    """Class decorator: make ``cls`` the plugin ``type = name`` of ``kind``."""
    if kind not in KINDS:
        raise ValueError(f"unknown plugin kind {kind!r}; expected one of {KINDS}")

    def decorate(cls):
        table = _REGISTRY.setdefault(kind, {})
        if name in table and table[name] is not cls:
            raise ValueError(f"{kind} type {name!r} registered twice")
        table[name] = cls
        cls.type_name = name
        return cls

    return decorate


def lookup(kind: str, name: str) -> type:
    """The class registered as ``type = name`` of ``kind``; KeyError naming the known types."""
    table = _REGISTRY.get(kind, {})
    if name not in table:
        known = ", ".join(sorted(table)) or "(none)"
        raise KeyError(f"unknown {kind} type {name!r}; known types: {known}")
    return table[name]


def names(kind: str) -> list[str]:
    """The registered type names of ``kind``, sorted."""
    return sorted(_REGISTRY.get(kind, {}))


def parameters(cls) -> list[dataclasses.Field]:
    """The loader-visible parameters of a plugin class (fields made with :func:`param`)."""
    return [f for f in dataclasses.fields(cls) if "kind" in f.metadata]
