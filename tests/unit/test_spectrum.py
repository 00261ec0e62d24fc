"""The spectral core: hero wavelengths, Jakob-Hanika upsampling, D65 emitters, Planck, the film."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from geodesic.rendering._spectral import (
    LAMBDA_MAX,
    LAMBDA_MIN,
    cmf,
    film_rgb,
    hero_wavelengths,
    wavelength_pdf,
)
from scenes._color import blackbody_rgb
from scenes._spectrum import (
    blackbody_luminance,
    blackbody_spectrum,
    d65,
    emitter_coefficients,
    emitter_spectrum,
    film_rgb_of_spectrum,
    planck,
    reflectance_coefficients,
    sigmoid_polynomial,
)

# mitsuba.cornell_box()'s reflectances, a saturated magenta and a near-white
_REFLECTANCES = [
    (0.885809, 0.698859, 0.666422),
    (0.105421, 0.37798, 0.076425),
    (0.570068, 0.0430135, 0.0443706),
    (0.9, 0.05, 0.95),
    (0.97, 0.96, 0.98),
]


def _cdf_numeric(lam):
    """F(lambda) by integrating wavelength_pdf on a fine grid (independent of its table)."""
    grid = np.linspace(LAMBDA_MIN, LAMBDA_MAX, 470 * 64 + 1)
    mid = 0.5 * (grid[1:] + grid[:-1])
    cdf = np.concatenate(
        [[0.0], np.cumsum(np.asarray(wavelength_pdf(jnp.asarray(mid))) * np.diff(grid))]
    )
    return np.interp(lam, grid, cdf)


def test_wavelength_pdf_is_a_density_proportional_to_the_cmfs():
    lam = jnp.linspace(LAMBDA_MIN, LAMBDA_MAX, 470 * 8, endpoint=False) + 1 / 16
    pdf = np.asarray(wavelength_pdf(lam))
    assert np.all(pdf > 0)
    assert pdf.sum() / 8 == pytest.approx(1.0, abs=1e-12)  # integral over the band
    assert float(wavelength_pdf(359.0)) == 0.0 and float(wavelength_pdf(830.0)) == 0.0
    # proportional to xbar + ybar + zbar (bin means): the peak sits at the CMF sum's peak
    total = np.asarray(cmf(lam)).sum(axis=1)
    assert abs(float(lam[np.argmax(pdf)]) - float(lam[np.argmax(total)])) < 2.0


def test_hero_wavelengths_are_equal_rotations_in_the_cdf():
    u = np.array([0.0, 0.3, 0.999999])
    lam = np.asarray(hero_wavelengths(jnp.asarray(u), 4))
    assert lam.shape == (3, 4)
    assert np.all(lam >= LAMBDA_MIN) and np.all(lam < LAMBDA_MAX)
    # F(lambda_j) = (u + j / 4) mod 1: the CDF integrated here from the pdf, to 1e-9
    expected = np.mod(u[:, None] + np.arange(4) / 4, 1.0)
    np.testing.assert_allclose(_cdf_numeric(lam), expected, rtol=0, atol=1e-9)


def test_hero_wavelengths_follow_their_pdf():
    # each lambda_j of stratified u: its histogram over 10 bins equals n x the pdf's mass there
    n = 100000
    u = (np.arange(n) + 0.5) / n
    lam = np.asarray(hero_wavelengths(jnp.asarray(u), 4))
    edges = np.linspace(LAMBDA_MIN, LAMBDA_MAX, 11)
    expected = n * np.diff(_cdf_numeric(edges))
    for j in range(4):
        counts, _ = np.histogram(lam[:, j], bins=edges)
        assert np.all(np.abs(counts - expected) <= 2)  # stratified: off by rounding only


@pytest.mark.parametrize("rgb", _REFLECTANCES)
def test_upsampled_reflectance_reproduces_its_rgb_under_d65(rgb):
    """The spectrum of an RGB reflectance, lit by the film-normalised D65 and filmed with the
    1 nm CIE rule, gives the RGB back to 1e-3. Why not better: colour-science's solver stops
    at Delta E_76 = 1e-3 in CIE Lab, which it computes on a 5 nm grid with its own
    interpolation of the CMFs and of D65 (our film: 1 nm, linear); both together were
    measured at <= 1.5e-4 per channel for these colours."""
    c = reflectance_coefficients(rgb)
    back = film_rgb_of_spectrum(lambda lam: sigmoid_polynomial(c, lam) * d65(lam))
    np.testing.assert_allclose(back, rgb, rtol=0, atol=1e-3)


def test_grey_reflectance_is_the_constant_spectrum():
    lam = jnp.linspace(100.0, 3000.0, 301)
    # black and white exactly (infinite c2), other greys to rounding of S(S^-1(r))
    for grey in (0.0, 0.18, 0.5, 1.0):
        values = np.asarray(sigmoid_polynomial(reflectance_coefficients(grey), lam))
        np.testing.assert_allclose(values, grey, rtol=0, atol=1e-15)
    for grey in (0.0, 1.0):
        values = np.asarray(sigmoid_polynomial(reflectance_coefficients(grey), lam))
        np.testing.assert_array_equal(values, grey)


@pytest.mark.parametrize("rgb", _REFLECTANCES)
def test_reflectance_stays_in_the_unit_interval_far_outside_the_band(rgb):
    # after a frequency shift the local wavelength may be anywhere: S is defined and in [0, 1]
    lam = jnp.concatenate([jnp.linspace(1.0, 360.0, 200), jnp.linspace(830.0, 1e5, 200)])
    values = np.asarray(sigmoid_polynomial(reflectance_coefficients(rgb), lam))
    assert np.all(np.isfinite(values)) and np.all(values >= 0) and np.all(values <= 1)


def test_d65_is_zero_outside_its_table():
    values = np.asarray(d65(jnp.asarray([100.0, 299.0, 831.0, 2000.0])))
    np.testing.assert_array_equal(values, 0.0)
    assert float(d65(560.0)) > 0


@pytest.mark.parametrize("rgb", [(1.0, 1.0, 1.0), (18.387, 13.9873, 6.75357), (0.2, 3.0, 0.5)])
def test_film_maps_an_upsampled_rgb_emitter_back_to_its_rgb(rgb):
    """An RGB emitter (s S(poly) D65, Mitsuba's srgb_d65) films as its RGB: relative 1e-3
    (the reflectance round trip above at the half-max colour, times s; white is exact up to
    the D65 table's white point against BT.709's (0.3127, 0.3290), ~1e-4)."""
    c, s = emitter_coefficients(rgb)
    assert s == pytest.approx(2 * max(rgb))
    back = film_rgb_of_spectrum(lambda lam: emitter_spectrum(c, s, lam))
    np.testing.assert_allclose(back, rgb, rtol=0, atol=1e-3 * max(rgb))


def test_hero_film_estimator_agrees_with_the_1nm_rule():
    """film_rgb (the render-side estimator, mean of L xbar / p over hero wavelengths) over a
    stratified set of 20000 heroes x 4 equals the host's 1 nm sum: both are quadratures of
    the same integral of piecewise-linear CMFs times a smooth spectrum (80000 nodes spread by
    the pdf against 471 even ones; measured 2e-5 apart, each ~1e-5 from a 0.005 nm midpoint
    sum), agreement to 1e-4 relative."""
    c, s = emitter_coefficients((18.387, 13.9873, 6.75357))
    u = (jnp.arange(20000) + 0.5) / 20000
    lam = hero_wavelengths(u, 4)
    radiance = emitter_spectrum(c, s, lam)
    estimate = np.asarray(film_rgb(lam, radiance)).mean(axis=0)
    reference = film_rgb_of_spectrum(lambda w: emitter_spectrum(c, s, w))
    np.testing.assert_allclose(estimate, reference, rtol=1e-4)


@pytest.mark.parametrize("temperature_k", [2500.0, 4000.0, 5800.0, 10000.0, 30000.0])
def test_blackbody_spectrum_films_as_the_blackbody_rgb(temperature_k):
    """Planck's law here (own constants, own code) through the film's 1 nm rule equals
    scenes/_color's blackbody RGB (colour.sd_blackbody and colour.sd_to_XYZ, another
    implementation of both): luminance-1 colours to 1e-4 (measured <= 3e-5, from colour's
    radiation constant c2 = 1.4388e-2 m K against CODATA's exact h c / k = 1.438777e-2; same
    CMF data and matrix, the rest independent)."""
    lum = blackbody_luminance(temperature_k)
    rgb = film_rgb_of_spectrum(lambda lam: blackbody_spectrum(lam, temperature_k, 1.0, lum))
    np.testing.assert_allclose(rgb, blackbody_rgb(temperature_k), rtol=0, atol=1e-4)


def test_planck_law_values():
    # Wien's displacement law: the peak of B_lambda at 5800 K is b / T, b = 2.897771955e-3 m K
    lam = jnp.linspace(400.0, 600.0, 200001)
    values = np.asarray(planck(lam, 5800.0))
    peak = float(lam[int(np.argmax(values))])
    assert peak == pytest.approx(2.897771955e6 / 5800.0, abs=2e-3)
    # the Stefan-Boltzmann radiance sigma T^4 / pi from the integral over wavelength
    grid = np.geomspace(10.0, 1e6, 200001)
    total = np.trapezoid(np.asarray(planck(jnp.asarray(grid), 5800.0)), grid)
    assert total == pytest.approx(5.670374419e-8 * 5800.0**4 / math.pi, rel=1e-6)
    assert float(planck(-5.0, 5800.0)) == 0.0 and float(planck(500.0, 0.0)) == 0.0
