"""Skies: the constant sky, and the equirectangular image sky's documented convention."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from PIL import Image

from geodesic.rendering._film import write_exr
from scenes._registry import lookup
from scenes.skies import ConstantSky, ImageSky, equirectangular_uv

WIDTH, HEIGHT = 4, 2
# texel (row j, column i) = (100 j + i, 10 + i, 1 + j): every texel distinct, each channel
# telling a different thing, all exactly representable in float32
TEXELS = np.array(
    [[[100.0 * j + i, 10.0 + i, 1.0 + j] for i in range(WIDTH)] for j in range(HEIGHT)],
    dtype=np.float32,
)


def _direction(theta, phi):
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


@pytest.fixture
def exr_sky(tmp_path):
    path = tmp_path / "sky.exr"
    write_exr(path, {"R": TEXELS[..., 0], "G": TEXELS[..., 1], "B": TEXELS[..., 2]})
    return ImageSky.from_file(path)


def test_constant_sky_is_the_same_everywhere():
    sky = ConstantSky(radiance=np.array([0.2, 0.3, 0.5]))
    directions = _direction(np.array([0.0, 1.0, 3.0]), np.array([0.0, 2.0, 5.0]))
    np.testing.assert_array_equal(sky.incoming(directions), [[0.2, 0.3, 0.5]] * 3)
    assert sky.incoming(jnp.zeros((4, 5, 3))).shape == (4, 5, 3)
    np.testing.assert_array_equal(ConstantSky(radiance=0.25).incoming(jnp.ones(3)), [0.25] * 3)
    assert lookup("sky", "constant") is ConstantSky and lookup("sky", "image") is ImageSky


def test_image_sky_returns_each_texel_at_its_centre(exr_sky):
    j, i = np.meshgrid(np.arange(HEIGHT), np.arange(WIDTH), indexing="ij")
    theta = (j + 0.5) * math.pi / HEIGHT
    phi = (i + 0.5) * 2 * math.pi / WIDTH
    radiance = exr_sky.incoming(_direction(theta, phi))
    # at a texel centre the bilinear weights are (1, 0): the texel itself, to round-off
    np.testing.assert_allclose(radiance, TEXELS, rtol=0, atol=1e-12)


def test_image_sky_axis_convention(exr_sky):
    uv = np.stack(
        equirectangular_uv(
            jnp.array(
                [[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0], [0, 0, -1.0]]
            )
        ),
        -1,
    )
    # +x: u = 0 (left edge), +y: u = 1/4, -x: 1/2, -y: 3/4; the equator v = 1/2; +z top, -z bottom
    np.testing.assert_allclose(
        uv, [[0, 0.5], [0.25, 0.5], [0.5, 0.5], [0.75, 0.5], [0, 0], [0, 1]], atol=1e-15
    )
    # +z is the top row: just off the pole above column i's centre, exactly top-row texel i
    # (clamped in v); -z likewise the bottom row
    phi = (np.arange(WIDTH) + 0.5) * 2 * math.pi / WIDTH
    np.testing.assert_allclose(
        exr_sky.incoming(_direction(np.full(WIDTH, 1e-9), phi)), TEXELS[0], atol=1e-9
    )
    np.testing.assert_allclose(
        exr_sky.incoming(_direction(np.full(WIDTH, math.pi - 1e-9), phi)), TEXELS[-1], atol=1e-9
    )
    # +y (u = 1/4) at the row-0 centre's latitude lies on the boundary of columns 0 and 1
    plus_y = exr_sky.incoming(_direction(math.pi / 4, math.pi / 2))
    np.testing.assert_allclose(plus_y, 0.5 * (TEXELS[0, 0] + TEXELS[0, 1]), atol=1e-12)


def test_image_sky_bilinear_halfway_and_general_weights(exr_sky):
    # halfway in theta between the two rows' centres, at column 2's centre: the row mean
    halfway = exr_sky.incoming(_direction(math.pi / 2, 2.5 * 2 * math.pi / WIDTH))
    np.testing.assert_allclose(halfway, 0.5 * (TEXELS[0, 2] + TEXELS[1, 2]), atol=1e-12)
    # a general point: 30 % of the way from column 1 to 2, 80 % from row 0 to 1
    fx, fy = 0.3, 0.8
    theta = (0.5 + fy) * math.pi / HEIGHT
    phi = (1.5 + fx) * 2 * math.pi / WIDTH
    expected = (1 - fy) * ((1 - fx) * TEXELS[0, 1] + fx * TEXELS[0, 2]) + fy * (
        (1 - fx) * TEXELS[1, 1] + fx * TEXELS[1, 2]
    )
    np.testing.assert_allclose(exr_sky.incoming(_direction(theta, phi)), expected, atol=1e-11)


def test_image_sky_seam_is_continuous(exr_sky):
    theta = math.pi / 4  # row 0's centre
    at_zero = exr_sky.incoming(_direction(theta, 0.0))
    just_above = exr_sky.incoming(_direction(theta, 1e-9))
    just_below = exr_sky.incoming(_direction(theta, 2 * math.pi - 1e-9))  # phi -> 2 pi
    seam = 0.5 * (TEXELS[0, 0] + TEXELS[0, WIDTH - 1])  # wraps: last column meets the first
    for value in (at_zero, just_above, just_below):
        # the radiance changes by (texel step) * dphi * W / 2pi ~ 300 * 1e-9: 1e-6
        np.testing.assert_allclose(value, seam, atol=1e-6)
    # a quarter texel left of the seam: x = W - 0.75, 25 % of the way from column 3 to column 0
    quarter = exr_sky.incoming(_direction(theta, 2 * math.pi * (1 - 0.25 / WIDTH)))
    np.testing.assert_allclose(quarter, 0.75 * TEXELS[0, 3] + 0.25 * TEXELS[0, 0], atol=1e-9)


def test_image_sky_from_an_8_bit_png_is_srgb_decoded(tmp_path):
    encoded = np.arange(WIDTH * HEIGHT * 3, dtype=np.uint8).reshape(HEIGHT, WIDTH, 3) * 10 + 5
    Image.fromarray(encoded).save(tmp_path / "sky.png")
    sky = ImageSky(path=str(tmp_path / "sky.png"), scale=2.0)
    j, i = np.meshgrid(np.arange(HEIGHT), np.arange(WIDTH), indexing="ij")
    radiance = sky.incoming(
        _direction((j + 0.5) * math.pi / HEIGHT, (i + 0.5) * 2 * math.pi / WIDTH)
    )
    c = encoded / 255.0  # IEC 61966-2-1 decoding, written out; times the scale 2
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(radiance, 2.0 * linear, rtol=1e-6)  # float32 texels: 1e-6


def test_image_sky_is_jittable_and_finite_for_bad_directions(exr_sky):
    directions = jnp.array([[0.0, 0.0, 0.0], [jnp.nan, 0.0, 1.0], [3.0, 0.0, 0.0]])
    radiance = jax.jit(lambda sky, d: sky.incoming(d))(exr_sky, directions)
    assert bool(jnp.all(jnp.isfinite(radiance)))
    # zero and NaN directions fall back to +z; a non-unit direction counts by its direction
    np.testing.assert_allclose(radiance[0], 0.5 * (TEXELS[0, 0] + TEXELS[0, 3]), atol=1e-12)
    np.testing.assert_allclose(
        radiance[2], 0.25 * (TEXELS[0, 0] + TEXELS[0, 3] + TEXELS[1, 0] + TEXELS[1, 3]), atol=1e-12
    )
    assert jax.vmap(exr_sky.incoming)(jnp.ones((7, 3))).shape == (7, 3)


def test_image_sky_missing_or_unreadable_file_names_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.exr"):
        ImageSky(path=str(tmp_path / "nowhere.exr"))
    (tmp_path / "garbage.png").write_bytes(b"this is not an image")
    with pytest.raises(ValueError, match="garbage.png"):
        ImageSky.from_file(tmp_path / "garbage.png")
    write_exr(tmp_path / "depth.exr", {"Z": np.ones((2, 4))})
    with pytest.raises(ValueError, match=r"depth.exr.*R, G, B.*\['Z'\]"):
        ImageSky.from_file(tmp_path / "depth.exr")
