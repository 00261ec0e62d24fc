"""EWA lookup in the equirectangular mip pyramid, and the footprint helpers."""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest

from scenes.skies import ConstantSky, ImageSky, beam_radiance
from scenes.skies._ewa import build_mip_pyramid, ewa_lookup, footprint_from_jacobian
from scenes.skies._image import bilinear_lookup

lookup = jax.jit(ewa_lookup)


def _sky(texels):
    return ImageSky(path="(in memory)", texels=np.asarray(texels, dtype=np.float32))


def test_pyramid_keeps_the_mean():
    image = np.random.default_rng(0).random((16, 32, 3))
    pyramid = build_mip_pyramid(image)
    assert pyramid.n_levels == 5  # 16x32 ... 1x2
    last = np.asarray(pyramid.texels)[int(pyramid.offsets[-1]) :]
    np.testing.assert_allclose(last.mean(axis=0), image.mean(axis=(0, 1)), rtol=1e-12)


def test_large_footprint_on_a_checkerboard_gives_its_mean():
    # 1-texel checkerboard, 256 x 128; a footprint of semi-axes 0.8 rad (sigma 0.24 rad = 10
    # texels): the mean 0.5 to 1 % (the residual is the footprint's share of the pattern)
    rows, cols = np.indices((128, 256))
    board = np.repeat(((rows + cols) % 2).astype(np.float64)[..., None], 3, axis=-1)
    pyramid = build_mip_pyramid(board)
    theta = np.array([1.2, math.pi / 2, 2.0])
    phi = np.array([0.0, 2.0, 6.1])
    rgb = np.asarray(
        lookup(
            pyramid,
            theta,
            phi,
            np.full(3, 0.8),
            np.array([0.8, -0.5, 0.3]),
            np.array([0.0, 0.7, 2.0]),
        )
    )
    np.testing.assert_allclose(rgb, 0.5, rtol=0.01)


def test_tiny_footprint_is_bilinear():
    image = np.random.default_rng(1).random((32, 64, 3))
    pyramid = build_mip_pyramid(image)
    rng = np.random.default_rng(2)
    theta = rng.uniform(0.05, math.pi - 0.05, 50)
    phi = rng.uniform(0, 2 * math.pi, 50)
    phi[:5] = [0.0, 1e-9, 2 * math.pi - 1e-9, 0.01, 6.28]  # across the seam
    tiny = np.full(50, 1e-9)
    rgb = np.asarray(lookup(pyramid, theta, phi, tiny, tiny, rng.uniform(0, math.pi, 50)))
    expected = np.asarray(bilinear_lookup(image, phi / (2 * math.pi), theta / math.pi))
    # samples lie within 1e-9 rad of the centre: differences ~ 1e-9 x gradient (64 / rad)
    np.testing.assert_allclose(rgb, expected, atol=1e-6)


def _stripes(along):
    """cos stripes of period 32 texels on 512 x 256: varying with phi ("phi") or theta."""
    rows, cols = np.indices((256, 512))
    index = cols if along == "phi" else rows
    value = 0.5 + 0.5 * np.cos(2 * math.pi * (index + 0.5) / 32)
    return np.repeat(value[..., None], 3, axis=-1)


@pytest.mark.parametrize("varying", ["phi", "theta"])
def test_anisotropic_footprints_blur_only_along_their_major_axis(varying):
    pyramid = build_mip_pyramid(_stripes(varying))
    period = 32 * (2 * math.pi / 512 if varying == "phi" else math.pi / 256)  # rad at theta=pi/2
    # sample the pattern at a crest and a trough, at the equator
    crest, trough = 0.0, 0.5 * period
    if varying == "phi":
        theta, phi = np.full(2, math.pi / 2), np.array([crest, trough])
    else:
        theta, phi = 4 * period + np.array([crest, trough]), np.full(2, 1.0)  # 4 P = pi/2
    major, minor = 1.6 * period, 0.2 * period  # axis ratio 8, the clamp
    along_pattern = 0.0 if varying == "theta" else math.pi / 2  # major axis across the stripes
    across = np.asarray(
        lookup(pyramid, theta, phi, np.full(2, major), np.full(2, minor), np.full(2, along_pattern))
    )
    along = np.asarray(
        lookup(
            pyramid,
            theta,
            phi,
            np.full(2, major),
            np.full(2, minor),
            np.full(2, along_pattern + math.pi / 2),
        )
    )
    # a Gaussian of std sigma multiplies a cosine of period P by exp(-2 pi^2 sigma^2 / P^2):
    # sigma = 0.3 x 1.6 P: 0.0106 (blurred away); sigma = 0.3 x 0.2 P: 0.93 (kept; the mip
    # box and the bilinear tent of levels 1-2 take up to ~8 % more)
    amplitude_across = across[0, 0] - across[1, 0]
    amplitude_along = along[0, 0] - along[1, 0]
    assert amplitude_across == pytest.approx(math.exp(-2 * (math.pi * 0.48) ** 2), abs=0.005)
    assert 0.85 < amplitude_along <= 0.94
    np.testing.assert_allclose(across[:, 0], 0.5, atol=0.01)


def test_seam_and_pole_continuity():
    image = np.random.default_rng(3).random((64, 128, 3))
    pyramid = build_mip_pyramid(image)
    eps = 1e-7
    for theta in (0.4, 1.5, 2.9):
        rgb = np.asarray(
            lookup(
                pyramid,
                np.full(2, theta),
                np.array([eps, 2 * math.pi - eps]),
                np.full(2, 0.05),
                np.full(2, 0.02),
                np.full(2, 0.3),
            )
        )
        # continuous: the two sides differ by ~ eps x gradient
        np.testing.assert_allclose(rgb[0], rgb[1], atol=1e-5)
    # across the north pole: theta = +-eps along the meridians phi and phi + pi
    rgb = np.asarray(
        lookup(
            pyramid,
            np.array([eps, eps]),
            np.array([1.0, 1.0 + math.pi]),
            np.full(2, 0.05),
            np.full(2, 0.05),
            np.array([0.0, 0.0]),
        )
    )
    # the same round footprint seen from two meridians: equal up to the clamped linearisation
    # of the map at the pole (module docstring), ~1 % of this noise texture's range
    np.testing.assert_allclose(rgb[0], rgb[1], atol=0.02)


def test_constant_skies_are_constant_for_any_footprint():
    rng = np.random.default_rng(4)
    n = 40
    theta = np.concatenate([[0.0, math.pi, 1e-12, math.pi - 1e-12], rng.uniform(0, math.pi, n - 4)])
    phi = np.concatenate([[0.0, 2 * math.pi - 1e-12, 1e-12, 3.0], rng.uniform(-1, 7, n - 4)])
    major = np.exp(rng.uniform(np.log(1e-8), np.log(3.0), n))
    minor = major * rng.uniform(-1, 1, n)
    angle = rng.uniform(-4, 4, n)
    value = np.array([0.2, 0.3, 0.5])
    image_sky = _sky(np.broadcast_to(value, (32, 64, 3)))
    for sky in (image_sky, ConstantSky(radiance=value)):
        rgb = np.asarray(beam_radiance(sky, theta, phi, major, minor, angle, np.ones(n)))
        # float32 texels of 0.2, 0.3, 0.5, and weights summing to 1 in float64
        np.testing.assert_allclose(rgb, np.broadcast_to(value, (n, 3)), rtol=1e-7)
    bad = np.asarray(
        image_sky.incoming_beam(
            np.array([np.nan, 1.0]),
            np.array([0.0, 1.0]),
            np.array([0.1, np.inf]),
            np.array([0.1, 0.1]),
            np.zeros(2),
        )
    )
    assert np.all(np.isfinite(bad))


def test_footprint_from_jacobian_is_the_svd():
    rng = np.random.default_rng(5)
    jac = rng.normal(size=(20, 2, 2))
    major, minor, angle = (np.asarray(a) for a in footprint_from_jacobian(jac, 2.0))
    u, s, _ = np.linalg.svd(jac)
    np.testing.assert_allclose(major, 2 * s[:, 0], rtol=1e-12)
    np.testing.assert_allclose(minor, 2 * s[:, 1] * np.sign(np.linalg.det(jac)), rtol=1e-10)
    expected = np.mod(np.arctan2(u[:, 1, 0], u[:, 0, 0]), math.pi)
    diff = np.mod(angle - expected + math.pi / 2, math.pi) - math.pi / 2
    np.testing.assert_allclose(diff, 0.0, atol=1e-10)
