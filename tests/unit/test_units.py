"""Quantities with units (scenes/_units.py) against the closed-form definitions of the units.

Tolerances: the conversions are one float64 multiplication from exact definitions
(1 deg = pi/180 rad, 1 arcmin = 1/60 deg, 1 arcsec = 1/3600 deg, 1 uas = 1e-6 arcsec), so they
are compared to 1e-15 relative (a few ulp).
"""

import math

import pytest

from scenes._units import UnitError, parse_quantity, unit_dimension

REL = 1e-15  # a few float64 ulp: one multiplication by an exactly defined factor


@pytest.mark.parametrize(
    "text, radians",
    [
        ("40 deg", 40 * math.pi / 180),
        ("0.5 rad", 0.5),
        ("30 arcmin", 30 / 60 * math.pi / 180),
        ("10 arcsec", 10 / 3600 * math.pi / 180),
        ("150 uas", 150e-6 / 3600 * math.pi / 180),
        ("150 \u00b5as", 150e-6 / 3600 * math.pi / 180),
        ("2.5 mas", 2.5e-3 / 3600 * math.pi / 180),
        ("-90deg", -math.pi / 2),
        ("1e2 degrees", 100 * math.pi / 180),
        ("45\u00b0", math.pi / 4),
    ],
)
def test_angle_strings_convert_to_radians(text, radians):
    assert parse_quantity(text, "angle") == pytest.approx(radians, rel=REL)


def test_plain_numbers_use_the_default_unit():
    assert parse_quantity(90, "angle", default_unit="deg") == pytest.approx(math.pi / 2, rel=REL)
    assert parse_quantity(0.25, "angle") == 0.25  # canonical unit (rad) when none is given
    assert parse_quantity("12", "angle", default_unit="deg") == pytest.approx(
        12 * math.pi / 180, rel=REL
    )


def test_tables_and_temperatures():
    assert parse_quantity({"value": 150, "unit": "uas"}, "angle") == pytest.approx(
        150e-6 / 3600 * math.pi / 180, rel=REL
    )
    assert parse_quantity("4500 K", "temperature") == 4500.0
    assert parse_quantity(6500, "temperature") == 6500.0
    assert parse_quantity("6 M", "length") == 6.0
    assert unit_dimension("arcsec") == "angle" and unit_dimension("K") == "temperature"
    assert unit_dimension("furlong") is None


def test_unknown_unit_names_the_unit():
    with pytest.raises(UnitError) as info:
        parse_quantity("40 degs", "angle")
    assert '"degs"' in info.value.reason and "unknown unit" in info.value.reason
    assert "deg" in info.value.reason  # lists the accepted angle units


def test_wrong_dimension_names_both():
    with pytest.raises(UnitError) as info:
        parse_quantity("4500 K", "angle")
    assert "temperature" in info.value.reason and "angle" in info.value.reason
    assert '"K"' in info.value.reason
    with pytest.raises(UnitError, match="an angle unit, not a temperature"):
        parse_quantity({"value": 3, "unit": "deg"}, "temperature")


@pytest.mark.parametrize(
    "bad",
    [
        True,
        "deg",
        "forty deg",
        [40, "deg"],
        {"value": 1},
        {"value": "1", "unit": "deg"},
        {"value": 1, "unit": "deg", "x": 0},
    ],
)
def test_malformed_quantities_are_unit_errors(bad):
    with pytest.raises(UnitError):
        parse_quantity(bad, "angle")


def test_one_temperature_rule_set():
    """scenes._color.parse_temperature is parse_quantity's temperature (once a second parser):
    the cases where the two rule sets differed (spellings of kelvin, numpy scalars, tables,
    zero, negative and non-finite values) now read alike in both, and a refusal keeps the key
    path."""
    import numpy as np

    from scenes._color import parse_temperature

    for value in (
        4500,
        "4500 K",
        "4500K",
        "4.5e3 kelvin",
        "4500 k",
        "4500 Kelvin",
        np.int64(4500),
        np.float32(4500.0),
        {"value": 4500, "unit": "K"},
    ):
        assert parse_quantity(value, "temperature") == parse_temperature(value) == 4500.0
    for bad in (
        0,
        0.0,
        "0 K",
        -10,
        "-10 K",
        {"value": -1, "unit": "K"},
        float("inf"),
        "nan K",
        "4500 C",
        "4500 deg",
        "hot",
        True,
        [4500],
    ):
        with pytest.raises(UnitError):
            parse_quantity(bad, "temperature")
        with pytest.raises(ValueError, match=r"^disk\.temperature: expected a positive number"):
            parse_temperature(bad, what="disk.temperature")
