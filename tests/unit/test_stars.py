"""Star skies: filter normalisation (flux conservation, magnification), sub-pixel invariance,
the banded search against all pairs, the Euclidean count, and the BSC5 catalogue."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from scenes._registry import lookup
from scenes.skies import CatalogSky, StarSky, ballesteros_temperature, read_bsc5
from scenes.skies._ewa import (
    direction_from_angles,
    filter_integral,
    footprint_from_jacobian,
    tangent_basis,
)
from scenes.skies._stars import (
    build_star_index,
    candidate_counts,
    euclidean_magnitudes,
    star_beam_radiance,
)

PIXEL = 5e-4  # pixel pitch (rad)


def _brute_force(index, theta, phi, major, minor, angle):
    """All-pairs numpy evaluation of the documented weight (independent of the search)."""
    s = np.asarray(index.direction)
    flux = np.asarray(index.flux_rgb)
    e_theta, e_phi = (np.asarray(a) for a in tangent_basis(jnp.asarray(theta), jnp.asarray(phi)))
    centre = np.asarray(direction_from_angles(jnp.asarray(theta), jnp.asarray(phi)))
    x, y = s @ e_theta.T, s @ e_phi.T
    xp = x * np.cos(angle) + y * np.sin(angle)
    yp = -x * np.sin(angle) + y * np.cos(angle)
    q = (xp / major) ** 2 + (yp / np.abs(minor)) ** 2
    w = np.where((q <= 1.0) & (s @ centre.T > 0), np.exp(-q / (2 * 0.3**2)), 0.0)
    return (w.T @ flux) / np.asarray(filter_integral(major, minor))[:, None]


def _camera(theta0, phi0, n, lens):
    """A pinhole patch of n x n pixels around (theta0, phi0), optionally lensed by a constant
    2x2 map ``lens`` of the gnomonic plane: returns the beams, the pixel solid angle, and a
    function giving the magnification at a film point."""
    d0 = np.asarray(direction_from_angles(theta0, phi0))
    e1, e2 = (np.asarray(a) for a in tangent_basis(theta0, phi0))
    lens = jnp.asarray(lens)

    def sky(film, lens_map):
        g = lens_map @ film
        d = d0 + g[0] * e1 + g[1] * e2
        return d / jnp.linalg.norm(d)

    def jacobian(film, lens_map):
        d = sky(film, lens_map)
        theta = jnp.arccos(d[2])
        phi = jnp.arctan2(d[1], d[0])
        e_t, e_p = tangent_basis(theta, phi)
        dd = jax.jacfwd(sky)(film, lens_map)  # (3, 2)
        return theta, phi, jnp.stack([e_t @ dd, e_p @ dd])

    coords = (np.arange(n) + 0.5 - n / 2) * PIXEL
    film = np.stack(np.meshgrid(coords, coords, indexing="ij"), axis=-1).reshape(-1, 2)
    batch = jax.jit(jax.vmap(jacobian, in_axes=(0, None)))
    theta, phi, jac = batch(jnp.asarray(film), lens)
    _, _, jac0 = batch(jnp.asarray(film), jnp.eye(2))
    major, minor, angle = footprint_from_jacobian(jac, 2.0 * PIXEL)
    solid_angle = np.abs(np.linalg.det(np.asarray(jac0))) * PIXEL**2

    def magnification(film_point):
        j = jacobian(jnp.asarray(film_point), lens)[2]
        j0 = jacobian(jnp.asarray(film_point), jnp.eye(2))[2]
        return abs(float(jnp.linalg.det(j0)) / float(jnp.linalg.det(j)))

    beams = (theta, jnp.mod(phi, 2 * math.pi), major, minor, angle)
    return beams, solid_angle, magnification, d0, e1, e2


@pytest.mark.parametrize("lens", [np.eye(2), np.array([[0.6, 0.1], [0.0, 0.8]])])
def test_flux_conservation_and_magnification(lens):
    # a patch straddling the phi = 0 seam; stars at random gnomonic points inside it
    n = 96
    beams, solid_angle, magnification, d0, e1, e2 = _camera(1.0, 0.005, n, lens)
    rng = np.random.default_rng(3)
    g = rng.uniform(-0.25, 0.25, (12, 2)) * n * PIXEL
    d = d0 + g[:, :1] * e1 + g[:, 1:] * e2
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    theta, phi = np.arccos(d[:, 2]), np.arctan2(d[:, 1], d[:, 0])
    flux = rng.uniform(0.5, 2.0, (12, 3))
    index = build_star_index(theta, phi, flux)
    # each star alone, so each one's total is checked against its own magnification
    for k in range(len(theta)):
        single = build_star_index(theta[k : k + 1], phi[k : k + 1], flux[k : k + 1])
        total = np.einsum("jc,j->c", np.asarray(star_beam_radiance(single, *beams)), solid_angle)
        mu = magnification(np.linalg.solve(lens, g[k]))
        # 1 %: the pixel-grid sum of the sigma = 0.6 px Gaussian ripples by < 0.7 %
        np.testing.assert_allclose(total, flux[k] * mu, rtol=0.01)
    if np.allclose(lens, np.eye(2)):
        total = np.einsum("jc,j->c", np.asarray(star_beam_radiance(index, *beams)), solid_angle)
        np.testing.assert_allclose(total, flux.sum(axis=0), rtol=0.01)
    else:
        assert magnification(np.zeros(2)) == pytest.approx(1 / np.linalg.det(lens), rel=1e-3)


def test_subpixel_invariance():
    # fixed circular beams of radius 2 pixel pitches on a pixel grid; the star moves in 10 steps
    # from a pixel centre to the corner between four pixels (DNGR A.3: <= 2 % variation)
    theta0, phi0, n = 1.3, 2.0, 24
    i, j = np.meshgrid(np.arange(n) - n // 2, np.arange(n) - n // 2, indexing="ij")
    theta = theta0 + i.reshape(-1) * PIXEL
    phi = phi0 + j.reshape(-1) * PIXEL / np.sin(theta)
    radius = np.full(theta.shape, 2.0 * PIXEL)
    totals = []
    for step in np.linspace(0.0, 0.5, 10):
        star_theta = theta0 + step * PIXEL
        star_phi = phi0 + step * PIXEL / np.sin(star_theta)
        index = build_star_index([star_theta], [star_phi], [[1.0, 1.0, 1.0]])
        rgb = star_beam_radiance(index, theta, phi, radius, radius, np.zeros_like(theta))
        totals.append(float(np.sum(np.asarray(rgb)[:, 0])) * PIXEL**2)
    totals = np.asarray(totals)
    assert totals.max() / totals.min() - 1.0 <= 0.02
    np.testing.assert_allclose(totals, 1.0, rtol=0.02)  # and the level is the flux


def test_search_matches_all_pairs_everywhere():
    # random beams (including poles, the seam, parity flips, whole-hemisphere footprints)
    # against the all-pairs evaluation: the search drops nothing
    sky = StarSky(count=1500, seed=4)
    rng = np.random.default_rng(1)
    n = 400
    theta = np.arccos(rng.uniform(-1, 1, n))
    phi = rng.uniform(0, 2 * math.pi, n)
    theta[:20] = rng.uniform(0, 0.05, 20)
    theta[20:40] = math.pi - rng.uniform(0, 0.05, 20)
    phi[40:60] = np.mod(rng.uniform(-0.03, 0.03, 20), 2 * math.pi)
    major = rng.uniform(0.01, 0.3, n)
    major[60:65] = [1.0, 1.5, 3.0, 0.9, 2.0]
    minor = major * rng.uniform(-1, 1, n)
    angle = rng.uniform(0, math.pi, n)
    got = np.asarray(sky.incoming_beam(theta, phi, major, minor, angle, np.ones(n)))
    expected = _brute_force(sky.index, theta, phi, major, minor, angle)
    # float64 sums of the same terms in a different order
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    assert np.count_nonzero(expected.sum(axis=1)) > n // 3  # the test sees stars
    # the candidate lists hold every star with a weight (the check the search relies on)
    counts = np.asarray(candidate_counts(sky.index, theta, phi, major))
    s = np.asarray(sky.index.direction)
    centre = np.asarray(direction_from_angles(jnp.asarray(theta), jnp.asarray(phi)))
    assert np.all(counts >= (s @ centre.T > 0).sum(axis=0)[None, :] * (major >= 1.0)[:, None].T)


def test_background_and_bad_footprints():
    sky = StarSky(count=50, seed=0, background=(0.1, 0.2, 0.3))
    rgb = np.asarray(
        sky.incoming_beam(
            np.array([np.nan, 1.0, 1.0]),
            np.array([0.0, np.inf, 1.0]),
            np.array([0.1, 0.1, 0.0]),
            np.array([0.1, 0.1, 0.0]),
            np.zeros(3),
        )
    )
    assert np.all(np.isfinite(rgb))
    np.testing.assert_allclose(rgb[:2], [[0.1, 0.2, 0.3]] * 2)
    np.testing.assert_allclose(sky.incoming(jnp.ones((2, 3))), [[0.1, 0.2, 0.3]] * 2)
    assert lookup("sky", "stars") is StarSky and lookup("sky", "catalog") is CatalogSky


def test_euclidean_count_slope():
    # N(< m) ~ 10^(0.6 m): the slope of log10 N(< m) fitted over [0, 5]; 2e5 draws give a
    # Poisson scatter of ~0.3 % in the counts, so 0.01 in the slope is several sigma
    m = euclidean_magnitudes(np.random.default_rng(0), 200_000, -1.0, 6.0)
    grid = np.linspace(0.0, 5.0, 11)
    counts = np.array([(m < x).sum() for x in grid])
    slope = np.polyfit(grid, np.log10(counts), 1)[0]
    assert slope == pytest.approx(0.6, abs=0.01)
    assert m.min() >= -1.0 and m.max() <= 6.0


def test_bsc5_sirius():
    stars = read_bsc5()
    assert len(stars["hr"]) == 9096  # README: 9,096 entries, all with position and V
    k = int(np.nonzero(stars["hr"] == 2491)[0][0])
    assert "CMa" in stars["name"][k]
    # RA 06 45 08.9, Dec -16 42 58 (J2000), V = -1.46, B-V = 0.00 (README check values)
    assert stars["ra"][k] == pytest.approx((6 + 45 / 60 + 8.9 / 3600) * math.pi / 12, abs=1e-12)
    assert stars["dec"][k] == pytest.approx(-math.radians(16 + 42 / 60 + 58 / 3600), abs=1e-12)
    assert stars["v"][k] == -1.46 and stars["b_v"][k] == 0.0
    # Ballesteros 2012: 4600 (1/1.7 + 1/0.62) at B-V = 0
    assert ballesteros_temperature(0.0) == pytest.approx(4600 * (1 / 1.7 + 1 / 0.62), rel=1e-14)


def test_catalog_sirius_in_a_beam():
    sky = CatalogSky(magnitude_limit=2.0, scale=1.0)
    stars = read_bsc5()
    k = int(np.nonzero(stars["hr"] == 2491)[0][0])
    theta, phi = math.pi / 2 - stars["dec"][k], stars["ra"][k]
    radius = 1e-4  # no other V <= 2 star within 1e-4 rad of Sirius
    rgb = np.asarray(
        sky.incoming_beam(
            np.array([theta]), np.array([phi]), np.array([radius]), np.array([radius]), np.zeros(1)
        )
    )[0]
    # the star at the centre: weight 1, so luminance = 10^(0.4 x 1.46) / filter integral
    z = 2 * math.pi * 0.09 * (1 - math.exp(-0.5 / 0.09)) * radius**2
    luminance = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
    assert luminance == pytest.approx(10 ** (0.4 * 1.46) / z, rel=1e-6)
    assert rgb[2] > rgb[0]  # a 10000 K star is blue-white
