"""Physical quantities in scene files, converted once at load time (docs/architecture.md).

A quantity is written as a plain number (in the parameter's documented unit), a string
``"40 deg"``, ``"0.5 rad"``, ``"30 arcmin"``, ``"10 arcsec"``, ``"150 uas"``, ``"4500 K"``, or a
table ``{value = 150, unit = "uas"}`` (as Gyoto's ``unit="..."`` attributes).

Canonical units (what :func:`parse_quantity` returns):

* ``angle``: radians.
* ``temperature``: kelvin, an absolute scale: a temperature must be finite and above 0 K.
* ``length``: M, the mass of the central body (geometric units G = c = M = 1; in flat scenes
  lengths are plain scene units and are given as plain numbers).
"""

from __future__ import annotations

import math
import numbers
import re

#: conversion factor to the canonical unit, per dimension and unit symbol
UNITS: dict[str, dict[str, float]] = {
    "angle": {
        "rad": 1.0,
        "deg": math.pi / 180.0,
        "arcmin": math.pi / (180.0 * 60.0),
        "arcsec": math.pi / (180.0 * 3600.0),
        "mas": math.pi / (180.0 * 3600.0e3),
        "uas": math.pi / (180.0 * 3600.0e6),
    },
    "temperature": {"K": 1.0},
    "length": {"M": 1.0},
}

#: other spellings accepted for a unit symbol
ALIASES = {
    "radian": "rad",
    "radians": "rad",
    "degree": "deg",
    "degrees": "deg",
    "\u00b0": "deg",
    "\u00b5as": "uas",
    "\u03bcas": "uas",  # micro sign and Greek mu
    "kelvin": "K",
    "Kelvin": "K",
    "k": "K",
}

#: how a dimension is named in messages ("an angle unit")
_ARTICLE_NAMES = {"angle": "an angle", "temperature": "a temperature", "length": "a length"}

#: dimensions whose canonical values must be finite and above a bound (kelvin is absolute),
#: with the reason given otherwise
_ABOVE = {"temperature": (0.0, "not a finite temperature above absolute zero (0 K)")}

_NUMBER_AND_UNIT = re.compile(
    r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|[+-]?inf|nan)\s*(\S.*?)?\s*$"
)


class UnitError(ValueError):
    """A quantity that could not be read; ``reason`` is the short cause for a SceneError."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def canonical_unit(unit: str) -> str:
    """The symbol of ``unit`` as in :data:`UNITS` (aliases resolved, whitespace stripped)."""
    unit = unit.strip()
    return ALIASES.get(unit, unit)


def unit_dimension(unit: str) -> str | None:
    """The dimension of ``unit`` ("angle", "temperature", "length"), or ``None`` if unknown."""
    symbol = canonical_unit(unit)
    for dimension, factors in UNITS.items():
        if symbol in factors:
            return dimension
    return None


def describe_dimension(dimension: str) -> str:
    """'an angle', 'a temperature', ... for messages."""
    return _ARTICLE_NAMES.get(dimension, f"a {dimension}")


def unit_factor(unit: str, dimension: str) -> float:
    """Factor taking a value in ``unit`` to the canonical unit of ``dimension``.

    Raises :class:`UnitError` naming the unit for an unknown unit, and naming both dimensions
    for a unit of another dimension (e.g. "K" where an angle is expected).
    """
    if dimension not in UNITS:
        raise ValueError(f"unknown dimension {dimension!r}; known: {', '.join(UNITS)}")
    symbol = canonical_unit(unit)
    factors = UNITS[dimension]
    if symbol in factors:
        return factors[symbol]
    known = ", ".join(factors)
    other = unit_dimension(symbol)
    if other is None:
        raise UnitError(f'unknown unit "{unit}"; {dimension} units: {known}')
    raise UnitError(
        f'"{unit}" is {describe_dimension(other)} unit, not '
        f"{describe_dimension(dimension)} unit ({known})"
    )


def parse_quantity(value, dimension: str, *, default_unit: str | None = None) -> float:
    """Read a quantity of ``dimension`` and return it in the canonical unit (radians, kelvin, M).

    **Arguments:**

    * ``value``: a number (read in ``default_unit``), a string ``"<number> <unit>"`` (a
      string with no unit is read in ``default_unit``), or a mapping ``{value, unit}``.
    * ``dimension``: "angle", "temperature" or "length".
    * ``default_unit``: the unit of plain numbers; ``None`` means the canonical unit.

    **Returns:** a Python float in the canonical unit.

    Raises :class:`UnitError` (a ``ValueError``) with a short ``reason``, also for a
    temperature that is not finite or not above absolute zero (0 K).
    """
    default_unit = default_unit or next(iter(UNITS[dimension]))
    if isinstance(value, bool):
        raise UnitError("a boolean is not a quantity")
    if isinstance(value, numbers.Real):  # numpy scalars too
        return _bounded(float(value) * unit_factor(default_unit, dimension), dimension)
    if isinstance(value, str):
        match = _NUMBER_AND_UNIT.match(value)
        if match is None:
            raise UnitError('not a number followed by a unit, like "40 deg"')
        number, unit = match.groups()
        return _bounded(
            float(number) * unit_factor(unit if unit else default_unit, dimension), dimension
        )
    if isinstance(value, dict):
        extra = sorted(set(value) - {"value", "unit"})
        if extra:
            raise UnitError(f"unknown key {extra[0]!r} in a quantity table (keys: value, unit)")
        if "value" not in value or "unit" not in value:
            raise UnitError("a quantity table needs both value and unit")
        number, unit = value["value"], value["unit"]
        if isinstance(number, bool) or not isinstance(number, (int, float)):
            raise UnitError("the value of a quantity table must be a number")
        if not isinstance(unit, str):
            raise UnitError("the unit of a quantity table must be a string")
        return _bounded(float(number) * unit_factor(unit, dimension), dimension)
    raise UnitError(f"a {type(value).__name__} is not a quantity")


def _bounded(x: float, dimension: str) -> float:
    """``x``, or UnitError where ``dimension`` has a bound in :data:`_ABOVE` and ``x`` is not
    finite and above it."""
    low, reason = _ABOVE.get(dimension, (None, None))
    if low is not None and not (math.isfinite(x) and x > low):
        raise UnitError(reason or f"{dimension} {x} out of range")
    return x


class Coordinates(tuple):
    """A point of a spacetime's chart as read from a scene file: three floats in canonical
    units (lengths in M or scene units, angles in radians), with the dimension each element
    was written in (``dimensions``: "angle", "length", ... or None for a bare number), so that
    the camera can check them against its chart. A plain tuple works wherever this does."""

    dimensions: tuple

    def __new__(cls, values, dimensions=None):
        self = super().__new__(cls, (float(v) for v in values))
        self.dimensions = tuple(dimensions) if dimensions is not None else (None,) * len(self)
        return self

    def __reduce__(self):
        return (Coordinates, (tuple(self), self.dimensions))


def parse_coordinate(value) -> tuple[float, str | None]:
    """One element of a chart position: a bare number (returned as is, dimension None), a
    string ``"<number> <unit>"`` or a table ``{value, unit}`` with a unit of any known
    dimension (converted to its canonical unit). Returns (float, dimension or None).

    Raises :class:`UnitError` with a short ``reason``."""
    if isinstance(value, bool):
        raise UnitError("a boolean is not a coordinate")
    if isinstance(value, (int, float)):
        return float(value), None
    if isinstance(value, str):
        match = _NUMBER_AND_UNIT.match(value)
        if match is None:
            raise UnitError('not a number followed by a unit, like "90 deg"')
        number, unit = match.groups()
        if not unit:
            return float(number), None
        dimension = unit_dimension(unit)
        if dimension is None:
            known = ", ".join(symbol for factors in UNITS.values() for symbol in factors)
            raise UnitError(f'unknown unit "{unit}" (units: {known})')
        return float(number) * unit_factor(unit, dimension), dimension
    if isinstance(value, dict):
        unit = value.get("unit")
        dimension = unit_dimension(unit) if isinstance(unit, str) else None
        if dimension is None:
            raise UnitError("a quantity table needs a number value and a known unit")
        return parse_quantity(value, dimension), dimension
    raise UnitError(f"a {type(value).__name__} is not a coordinate")
