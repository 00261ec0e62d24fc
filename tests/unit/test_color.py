"""Blackbody colours, white balance, the fast table, luminance, and the radiance spec."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from scenes import _color
from scenes._color import (
    blackbody_rgb,
    blackbody_rgb_fast,
    luminance,
    parse_temperature,
    radiance_from_spec,
)

# ITU-R BT.709 / sRGB linear RGB -> XYZ (IEC 61966-2-1 to four digits), written out here so
# that the check of the chromaticities does not go through colour-science.
_XYZ_FROM_RGB = np.array(
    [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
)


def _planckian_xy_kim2002(temperature_k):
    """CIE 1931 xy of the Planckian locus, cubic fits of Kim et al., "Design of advanced color
    temperature control system for HDTV applications", J. Korean Phys. Soc. 41 (2002) 865,
    valid 4000 K - 25000 K."""
    t = temperature_k
    x = -3.0258469e9 / t**3 + 2.1070379e6 / t**2 + 0.2226347e3 / t + 0.240390
    y = 3.0817580 * x**3 - 5.87338670 * x**2 + 3.75112997 * x - 0.37001483
    return x, y


@pytest.mark.parametrize("temperature_k", [4000.0, 6500.0, 10000.0, 20000.0])
def test_blackbody_chromaticity_matches_the_planckian_locus(temperature_k):
    xyz = _XYZ_FROM_RGB @ blackbody_rgb(temperature_k)
    x, y = xyz[0] / xyz.sum(), xyz[1] / xyz.sum()
    x_ref, y_ref = _planckian_xy_kim2002(temperature_k)
    # the cubic fit is good to about 1e-4 in xy, the 4-digit matrix to about 1e-4: 5e-4
    assert abs(x - x_ref) < 5e-4 and abs(y - y_ref) < 5e-4


def test_white_balance_makes_6500_k_neutral():
    balanced = blackbody_rgb(6500.0, white_balance=True)
    np.testing.assert_allclose(balanced, [1.0, 1.0, 1.0], atol=1e-6)  # the brief's 1e-6
    # another white-balance temperature makes its own blackbody neutral, and only that one
    np.testing.assert_allclose(blackbody_rgb("3200 K", white_balance=3200), 1.0, atol=1e-6)
    assert np.ptp(blackbody_rgb(6500.0, white_balance=3200)) > 0.1


def test_6500_k_without_white_balance_is_near_but_not_exactly_neutral():
    rgb = blackbody_rgb(6500.0)
    # D65 is not a blackbody (CCT ~6504 K, above the Planckian locus): a few percent off
    # neutral, R and B above G (a magenta cast; measured max deviation 4.3 %)
    deviation = np.max(np.abs(rgb - 1.0))
    assert 0.01 < deviation < 0.05
    assert rgb[1] < rgb[0] and rgb[1] < rgb[2]


@pytest.mark.parametrize("options", [{}, {"white_balance": True}, {"clip_negative": True}])
def test_normalised_blackbody_has_unit_luminance(options):
    for temperature_k in (600.0, 1200.0, 2700.0, 5772.0, 30000.0):
        rgb = blackbody_rgb(temperature_k, **options)
        assert abs(luminance(rgb) - 1.0) < 1e-12  # normalised by this very sum: round-off
    assert blackbody_rgb(1000.0, clip_negative=True).min() == 0.0  # out of gamut: B < 0
    assert blackbody_rgb(1000.0)[2] < 0.0


def test_luminance_uses_the_rec709_weights():
    assert luminance(np.array([1.0, 0.0, 0.0])) == 0.2126
    assert luminance(np.array([0.0, 1.0, 0.0])) == 0.7152
    assert luminance(np.array([0.0, 0.0, 1.0])) == 0.0722
    assert abs(luminance(np.ones((2, 3))) - 1.0).max() < 1e-15


def test_hotter_is_bluer():
    # B/R is a colour ratio only where the blackbody is inside the Rec.709 gamut (all channels
    # positive, above ~1900 K); below, B is a negative colorimetric number
    temperatures = np.geomspace(2000.0, 100000.0, 15)
    rgbs = np.stack([blackbody_rgb(t) for t in temperatures])
    assert rgbs.min() > 0.0
    assert np.all(np.diff(rgbs[:, 2] / rgbs[:, 0]) > 0)
    fast = blackbody_rgb_fast(np.geomspace(2000.0, 100000.0, 2000))
    assert np.all(np.diff(fast[:, 2] / fast[:, 0]) > 0)


@pytest.mark.parametrize("white_balance", [None, True])
def test_fast_table_agrees_with_the_exact_path(white_balance):
    log_t_nodes, _ = _color._blackbody_table()
    # the worst points of linear interpolation are the midpoints between nodes: a spread of
    # them across the whole range, both ends and a few random temperatures
    midpoints = 0.5 * (log_t_nodes[1:] + log_t_nodes[:-1])
    rng = np.random.default_rng(3)
    temperatures = np.concatenate(
        [
            np.exp(midpoints[::41]),
            [_color.TABLE_MIN_K, _color.TABLE_MAX_K, 6500.0],
            np.exp(rng.uniform(math.log(500.0), math.log(1e5), 10)),
        ]
    )
    fast = np.asarray(blackbody_rgb_fast(temperatures, white_balance=white_balance))
    exact = np.stack([blackbody_rgb(t, white_balance=white_balance) for t in temperatures])
    error = np.max(np.abs(fast - exact), axis=1) / np.max(np.abs(exact), axis=1)
    assert error.max() <= _color.TABLE_RELATIVE_ACCURACY  # the documented accuracy (2e-6)


def test_fast_table_is_jittable_and_finite_for_bad_input():
    temperatures = jnp.array([[6500.0, 1e7], [0.0, jnp.nan]])
    rgb = jax.jit(lambda t: blackbody_rgb_fast(t, clip_negative=True))(temperatures)
    assert rgb.shape == (2, 2, 3) and bool(jnp.all(jnp.isfinite(rgb)))
    # out of the table: clamped to 100000 K; bad temperatures give the 500 K colour
    np.testing.assert_allclose(rgb[0, 1], blackbody_rgb(1e5, clip_negative=True), rtol=1e-6)
    np.testing.assert_allclose(rgb[1, 0], blackbody_rgb(500.0, clip_negative=True), rtol=1e-6)
    np.testing.assert_allclose(luminance(rgb), 1.0, atol=1e-12)


def test_parse_temperature():
    assert parse_temperature(4500) == 4500.0
    assert parse_temperature("4500 K") == parse_temperature("4500K") == 4500.0
    assert parse_temperature("5.5e3 kelvin") == 5500.0
    for bad in ("4500 C", "hot", -10, 0, True, float("inf"), [4500]):
        with pytest.raises(ValueError, match="expected a positive number of kelvin"):
            parse_temperature(bad)


def test_radiance_from_rgb_and_grey():
    np.testing.assert_array_equal(
        radiance_from_spec([18.387, 13.9873, 6.75357]), [18.387, 13.9873, 6.75357]
    )
    np.testing.assert_array_equal(radiance_from_spec((0, 1, 2)), [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(radiance_from_spec(np.array([1.0, 2.0, 3.0])), [1, 2, 3])
    np.testing.assert_array_equal(radiance_from_spec(0.5), [0.5, 0.5, 0.5])


def test_radiance_from_blackbody_table():
    rgb = radiance_from_spec({"type": "blackbody", "temperature": "5500 K", "scale": 6.0})
    # the scale is the luminance; the colour is the clipped, normalised blackbody
    assert abs(luminance(rgb) - 6.0) < 1e-12
    np.testing.assert_allclose(rgb, 6.0 * blackbody_rgb(5500.0), rtol=1e-12)
    cool = radiance_from_spec({"type": "blackbody", "temperature": 1000})  # scale 1 default
    assert cool.min() >= 0.0 and abs(luminance(cool) - 1.0) < 1e-12
    white = radiance_from_spec({"type": "blackbody", "temperature": 6500, "white_balance": True})
    np.testing.assert_allclose(white, 1.0, atol=1e-6)


@pytest.mark.parametrize(
    "value, message",
    [
        ([1.0, 2.0], "expected three non-negative numbers.*got 2 values"),
        ([1.0, -0.5, 2.0], r"radiance\[1\]: expected a non-negative finite number; got -0.5"),
        ([1.0, "red", 2.0], r"radiance\[1\]: expected a non-negative number; got str 'red'"),
        (-1.0, "expected a non-negative finite number; got -1.0"),
        (float("nan"), "non-negative finite"),
        ("white", "got str 'white'"),
        (True, "got the boolean True"),
        ({"type": "spectrum"}, 'must have type = "blackbody"; got type = \'spectrum\''),
        ({"type": "blackbody"}, "needs temperature"),
        ({"type": "blackbody", "temperature": 5000, "scal": 2}, r"unknown key\(s\) \['scal'\]"),
        ({"type": "blackbody", "temperature": "hot"}, "radiance.temperature: expected a positive"),
        ({"type": "blackbody", "temperature": 5000, "scale": -1}, "radiance.scale: expected"),
        (np.zeros((3, 1)), "got 3 values"),
    ],
)
def test_radiance_spec_errors_say_what_was_expected_and_found(value, message):
    with pytest.raises(ValueError, match=message):
        radiance_from_spec(value)
