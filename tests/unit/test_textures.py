"""Textured reflectances (scenes/textures): lookups, filtering, orientation on the sphere, BSDFs
at surface points, the loader's texture tables, and the shipped ocean-planet map.

Independent numbers: texel values of synthetic images, bilinear weights worked by hand,
checker squares counted by hand, a brute-force Gaussian average over the footprint ellipse
(801^2 point lookups in the ellipse's own disc coordinates, the filter written out from its
definition), and the untextured BSDF of each row's colour (eval / pdf / sample must agree
exactly per row).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import scenes
from scenes._errors import SceneError
from scenes.bsdfs import BlinnPhong, Dichromatic, Lambertian, Microfacet, Phong
from scenes.shapes import Sphere
from scenes.textures import TEXTURE_TYPES, Bitmap, Checkerboard

ROOT = Path(__file__).resolve().parents[2]
OCEAN_PNG = ROOT / "scenes" / "data" / "ocean_planet.png"


def _zeros(n):
    return jnp.zeros((n, 2, 2))


def _footprint(n, d0, d1):
    return jnp.broadcast_to(jnp.asarray([d0, d1], dtype=jnp.float64), (n, 2, 2))


def _brute_force(texture, uv, d0, d1, n=801):
    """The beam filter's mean over the ellipse {uv + a d0 + b d1 : a^2 + b^2 <= 1}, weight
    exp(-(a^2 + b^2) / (2 0.3^2)), from point lookups on an n x n grid of (a, b)."""
    a = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(a, a, indexing="ij")
    weight = np.exp(-(a**2 + b**2) / (2 * 0.3**2)) * (a**2 + b**2 <= 1.0)
    points = (
        np.asarray(uv)[None, None] + a[..., None] * np.asarray(d0) + b[..., None] * np.asarray(d1)
    ).reshape(-1, 2)
    values = np.asarray(texture.lookup(jnp.asarray(points), _zeros(len(points))))
    return (values * weight.reshape(-1, 1)).sum(axis=0) / weight.sum()


def _image(height, width):
    """Texels with distinct values: red = column, green = row, blue = 1 (linear)."""
    image = np.zeros((height, width, 3), dtype=np.float32)
    image[..., 0] = np.arange(width)[None, :]
    image[..., 1] = np.arange(height)[:, None]
    image[..., 2] = 1.0
    return image


# --- bitmap: point lookups ---------------------------------------------------------------------


def test_bitmap_point_lookup_at_texel_centres_and_between():
    texture = Bitmap.from_array(_image(4, 8))
    # centre of texel (column 3, row 2): uv = ((3 + 1/2) / 8, (2 + 1/2) / 4)
    uv = jnp.asarray(
        [
            [3.5 / 8, 2.5 / 4],
            [4.0 / 8, 2.5 / 4],  # halfway between columns 3 and 4
            [3.75 / 8, 1.75 / 4],
        ]
    )  # 1/4 of the way to column 4, 3/4 to row 1
    got = np.asarray(texture.lookup(uv, _zeros(3)))
    np.testing.assert_allclose(got[0], [3.0, 2.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(got[1], [3.5, 2.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(got[2], [3.25, 1.25, 1.0], atol=1e-12)


def test_bitmap_wraps_in_u_and_clamps_in_v():
    texture = Bitmap.from_array(_image(4, 8))
    uv = jnp.asarray(
        [
            [0.0, 0.5 / 4],  # the seam: columns 7 and 0 averaged
            [1.0 + 3.5 / 8, 0.5 / 4],  # u + 1 is u
            [-1.0 + 3.5 / 8, 0.5 / 4],
            [3.5 / 8, 0.0],  # above row 0's centre: row 0
            [3.5 / 8, -0.7],
            [3.5 / 8, 1.0],  # below the last row's centre: row 3
            [3.5 / 8, 2.3],
        ]
    )
    got = np.asarray(texture.lookup(uv, _zeros(7)))
    np.testing.assert_allclose(got[0], [3.5, 0.0, 1.0], atol=1e-12)  # (7 + 0) / 2 in red
    np.testing.assert_allclose(got[1:3], [[3.0, 0.0, 1.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(got[3:5], [[3.0, 0.0, 1.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(got[5:7], [[3.0, 3.0, 1.0]] * 2, atol=1e-12)


def test_bitmap_scale_and_non_finite_input():
    texture = Bitmap.from_array(_image(4, 8), scale=0.5)
    got = np.asarray(
        texture.lookup(
            jnp.asarray([[3.5 / 8, 2.5 / 4], [np.nan, 0.3]]),
            jnp.asarray([[[0.0, 0.0], [0.0, 0.0]], [[np.inf, 0.0], [0.0, 0.0]]]),
        )
    )
    np.testing.assert_allclose(got[0], [1.5, 1.0, 0.5], atol=1e-12)
    assert np.all(np.isfinite(got))
    assert texture.value_range() == (0.0, 3.5)


def test_bitmap_lookup_keeps_batch_shape_and_jits():
    texture = Bitmap.from_array(_image(4, 8))
    uv = jnp.full((2, 3, 2), 0.3)
    out = jax.jit(lambda t, a, d: t.lookup(a, d))(texture, uv, jnp.zeros((2, 3, 2, 2)))
    assert out.shape == (2, 3, 3)


# --- bitmap: filtered lookups -------------------------------------------------------------------


def test_bitmap_tiny_footprint_is_the_point_lookup():
    texture = Bitmap.from_array(np.random.default_rng(3).random((16, 16, 3)))
    uv = jnp.asarray([[0.31, 0.42], [0.97, 0.05]])
    point = texture.lookup(uv, _zeros(2))
    tiny = texture.lookup(uv, _footprint(2, (1e-9, 2e-10), (-1e-10, 1e-9)))
    np.testing.assert_allclose(tiny, point, atol=1e-9)


@pytest.mark.parametrize(
    "uv, d0, d1",
    [
        ((0.3, 0.4), (0.06, 0.03), (-0.015, 0.03)),  # conjugate, not orthogonal, semi-axes
        ((0.02, 0.5), (0.05, 0.0), (0.0, 0.02)),  # across the seam at u = 0
    ],
)
def test_bitmap_ewa_is_the_gaussian_mean_over_the_ellipse(uv, d0, d1):
    """Footprints below one texel across (level 0 only): the quadrature against the filter
    written out on an 801^2 grid."""
    texture = Bitmap.from_array(np.random.default_rng(1).random((16, 16, 3)))
    got = np.asarray(texture.lookup(jnp.asarray([uv]), _footprint(1, d0, d1)))[0]
    np.testing.assert_allclose(got, _brute_force(texture, uv, d0, d1), atol=1e-3)


def test_bitmap_ewa_in_the_mip_pyramid_is_close_to_the_gaussian_mean():
    """Footprints of many texels (coarser levels, 2x2 box mips): within 0.03 of the exact
    filter on white noise (the box-filtered levels are not Gaussians)."""
    texture = Bitmap.from_array(np.random.default_rng(2).random((64, 64, 3)))
    for uv, d0, d1 in [
        ((0.3, 0.4), (0.2, 0.1), (-0.05, 0.1)),
        ((0.7, 0.3), (0.1, 0.0), (0.0, 0.05)),
    ]:
        got = np.asarray(texture.lookup(jnp.asarray([uv]), _footprint(1, d0, d1)))[0]
        np.testing.assert_allclose(got, _brute_force(texture, uv, d0, d1, n=401), atol=0.03)


def test_bitmap_footprint_around_u_gives_the_row_mean():
    """Rows all alike, random along u: a footprint longer than the period in u averages the
    row (wrapping), whatever v."""
    row = np.random.default_rng(4).random((1, 32, 3))
    texture = Bitmap.from_array(np.repeat(row, 16, axis=0))
    uv = jnp.asarray([[0.1, 0.5], [0.77, 0.02]])
    got = texture.lookup(uv, _footprint(2, (4.0, 0.0), (0.0, 0.01)))
    np.testing.assert_allclose(got, np.repeat(row.mean(axis=(0, 1))[None], 2, axis=0), atol=1e-4)


def test_bitmap_filter_follows_the_ellipse_orientation():
    """Horizontal stripes 4 texels high: an ellipse along u keeps a stripe's value, the same
    ellipse along v averages the stripes to 1/2."""
    stripes = ((np.arange(64) // 4) % 2).astype(np.float32)
    texture = Bitmap.from_array(np.repeat(stripes[:, None, None], 64, axis=1).repeat(3, 2))
    uv = jnp.asarray([[0.4, 38.0 / 64]])  # the middle of the stripe of rows 36-39 (value 1)
    along = float(texture.lookup(uv, _footprint(1, (0.25, 0.0), (0.0, 0.001)))[0, 0])
    across = float(texture.lookup(uv, _footprint(1, (0.0, 0.25), (0.001, 0.0)))[0, 0])
    diagonal = float(texture.lookup(uv, _footprint(1, (0.25, 0.25), (0.0, 0.0)))[0, 0])
    assert along > 0.95
    assert abs(across - 0.5) < 0.02 and abs(diagonal - 0.5) < 0.02


# --- bitmap orientation on the sphere -----------------------------------------------------------


def test_bitmap_on_the_sphere_top_row_north_left_edge_plus_x():
    """Each texel of a synthetic 8 x 16 map is the colour the sphere shows at its direction:
    theta = (j + 1/2) pi / 8 from +z (row j, top row = north), phi = (i + 1/2) 2 pi / 16
    from +x toward +y (column i, left to right)."""
    height, width = 8, 16
    texture = Bitmap.from_array(_image(height, width))
    rows, cols = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    theta = (rows.ravel() + 0.5) * math.pi / height
    phi = (cols.ravel() + 0.5) * 2.0 * math.pi / width
    d = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)
    sphere = Sphere(center=(0.0, 0.0, 0.0), radius=1.0)
    hit = sphere.intersect(jnp.asarray(3.0 * d), jnp.asarray(-d), 0.0)  # from outside, at d
    got = np.asarray(texture.lookup(hit.uv, _zeros(len(d))))
    np.testing.assert_allclose(got[:, 0], cols.ravel(), atol=1e-6)  # column i
    np.testing.assert_allclose(got[:, 1], rows.ravel(), atol=1e-6)  # row j
    np.testing.assert_allclose(np.asarray(sphere.surface_at(jnp.asarray(d)).uv), hit.uv, atol=1e-12)
    # by name: near +z the top row, near -z the bottom one; +y a quarter across
    names = np.asarray(
        texture.lookup(
            sphere.surface_at(jnp.asarray([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])).uv,
            _zeros(3),
        )
    )
    assert names[0, 1] == 0.0 and names[1, 1] == height - 1
    assert names[2, 0] == pytest.approx(width / 4 - 0.5)


# --- checkerboard -------------------------------------------------------------------------------

WHITE_BLACK = Checkerboard.from_params(color0=(1.0, 1.0, 1.0), color1=(0.0, 0.0, 0.0), frequency=8)


def test_checkerboard_point_values_by_hand():
    c = Checkerboard.from_params(color0=(0.9, 0.5, 0.1), color1=(0.1, 0.2, 0.3), frequency=4)
    # squares of 1/4: (0.1, 0.1) is square (0, 0); (0.3, 0.1) square (1, 0); (0.3, 0.3) (1, 1)
    uv = jnp.asarray([[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.6, 0.9], [0.95, 0.05]])
    got = np.asarray(c.lookup(uv, _zeros(5)))
    c0, c1 = [0.9, 0.5, 0.1], [0.1, 0.2, 0.3]
    np.testing.assert_allclose(got, [c0, c1, c0, c1, c1], atol=1e-15)  # (2, 3) odd, (3, 0) odd


def test_checkerboard_wraps_in_u_and_clamps_in_v():
    c = Checkerboard.from_params(color0=(1.0, 1.0, 1.0), color1=(0.0, 0.0, 0.0), frequency=3)
    pairs = [
        ((1.03, 0.5), (0.03, 0.5)),
        ((-0.01, 0.5), (0.99, 0.5)),  # odd f: wrap is not
        ((0.5, -0.2), (0.5, 0.01)),
        ((0.5, 1.3), (0.5, 0.99)),
    ]  # the infinite pattern
    a = jnp.asarray([p[0] for p in pairs])
    b = jnp.asarray([p[1] for p in pairs])
    np.testing.assert_array_equal(c.lookup(a, _zeros(4)), c.lookup(b, _zeros(4)))
    # f = 3: u = 1.03 would be square 3 of the unwrapped pattern (odd): wrapped, it is square 0
    assert float(c.lookup(jnp.asarray([[1.03, 0.1]]), _zeros(1))[0, 0]) == 1.0


def test_checkerboard_large_footprint_gives_the_mean_colour():
    """Footprints over many squares (sigma of 3 squares and more), inside 0 < v < 1 (beyond,
    the clamped edge rows would weigh in)."""
    c = Checkerboard.from_params(color0=(0.9, 0.5, 0.1), color1=(0.1, 0.2, 0.3), frequency=32)
    uv = jnp.asarray([[0.1, 0.45], [0.5, 0.5], [0.93, 0.61]])
    for d0, d1 in [
        ((0.3, 0.0), (0.0, 0.3)),
        ((0.25, 0.15), (-0.15, 0.25)),
        ((2.0, 0.0), (0.0, 0.3)),
    ]:
        got = np.asarray(c.lookup(uv, _footprint(3, d0, d1)))
        np.testing.assert_allclose(got, [[0.5, 0.35, 0.2]] * 3, atol=1e-3)


def test_checkerboard_narrow_footprint_along_the_squares_keeps_them():
    """A footprint much smaller than a square (or long only along u where a thin one covers
    whole rows of squares: then the mean) inside a square gives that square's colour."""
    uv = jnp.asarray([[0.5 / 8, 0.5 / 8], [1.5 / 8, 0.5 / 8]])
    small = np.asarray(WHITE_BLACK.lookup(uv, _footprint(2, (0.005, 0.0), (0.0, 0.005))))
    np.testing.assert_allclose(small[:, 0], [1.0, 0.0], atol=1e-9)
    across_u = np.asarray(WHITE_BLACK.lookup(uv, _footprint(2, (0.8, 0.0), (0.0, 0.005))))
    np.testing.assert_allclose(across_u[:, 0], [0.5, 0.5], atol=2e-3)


@pytest.mark.parametrize(
    "uv, d0, d1",
    [
        ((0.3, 0.4), (0.06, 0.03), (-0.015, 0.03)),
        ((0.51, 0.77), (0.2, 0.0), (0.0, 0.01)),
        ((0.1, 0.1), (0.02, 0.02), (-0.02, 0.02)),
    ],
)
def test_checkerboard_filter_is_the_gaussian_mean_over_the_ellipse(uv, d0, d1):
    got = np.asarray(WHITE_BLACK.lookup(jnp.asarray([uv]), _footprint(1, d0, d1)))[0]
    np.testing.assert_allclose(got, _brute_force(WHITE_BLACK, uv, d0, d1), atol=4e-3)


# --- BSDFs at surface points --------------------------------------------------------------------

UV = jnp.asarray([[0.5 / 8, 0.5 / 8], [1.5 / 8, 0.5 / 8], [0.3, 0.6], [0.77, 0.21]])
SOFT = Checkerboard.from_params(color0=(0.9, 0.6, 0.3), color1=(0.1, 0.3, 0.05), frequency=8)


def _per_row_cases():
    rows = SOFT.lookup(UV, _zeros(len(UV)))
    return [
        (Lambertian(reflectance=SOFT), lambda c: Lambertian(reflectance=c)),
        (
            Phong(diffuse_reflectance=SOFT, specular_reflectance=(0.05, 0.05, 0.05), exponent=20.0),
            lambda c: Phong(
                diffuse_reflectance=c, specular_reflectance=(0.05, 0.05, 0.05), exponent=20.0
            ),
        ),
        (
            BlinnPhong(
                diffuse_reflectance=SOFT, specular_reflectance=(0.05, 0.05, 0.05), exponent=30.0
            ),
            lambda c: BlinnPhong(
                diffuse_reflectance=c, specular_reflectance=(0.05, 0.05, 0.05), exponent=30.0
            ),
        ),
        (
            Microfacet(
                roughness=0.3, specular_reflectance=(0.04, 0.04, 0.04), diffuse_reflectance=SOFT
            ),
            lambda c: Microfacet(
                roughness=0.3, specular_reflectance=(0.04, 0.04, 0.04), diffuse_reflectance=c
            ),
        ),
        (
            Dichromatic(body_reflectance=SOFT, roughness=0.2, ior=1.5),
            lambda c: Dichromatic(body_reflectance=c, roughness=0.2, ior=1.5),
        ),
    ], rows


def _directions(n, seed):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(n, 3))
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    w[:, 2] = np.abs(w[:, 2]) + 0.05
    return jnp.asarray(w / np.linalg.norm(w, axis=-1, keepdims=True))


@jax.jit
def _evaluate(bsdf, wo, wi, u):
    """(eval, pdf, sampled wi, sample weight) of ``bsdf``, compiled once per BSDF layout."""
    sample = bsdf.sample(wo, u)
    return bsdf.eval(wo, wi), bsdf.pdf(wo, wi), sample.wi, sample.weight


def test_untextured_bsdf_at_surface_is_itself():
    bsdf = Lambertian(reflectance=(0.3, 0.4, 0.5))
    assert bsdf.at_surface(UV, _zeros(len(UV))) is bsdf


def test_textured_parameter_needs_at_surface():
    with pytest.raises(TypeError, match="at_surface"):
        Lambertian(reflectance=SOFT).eval(_directions(2, 0), _directions(2, 1))


def test_at_surface_gives_per_row_bsdfs_that_conserve_energy():
    """At n hits, eval / pdf / sample of the textured BSDF are, row by row, those of the
    untextured BSDF with that row's colour (Lambertian and the diffuse parts of the others),
    on batches of 1024 rows per hit (wo fixed per hit, wi random, u stratified); and the
    white furnace per hit: the mean sample weight (the albedo) is <= 1 in every channel, and
    exactly rho for the Lambertian."""
    cases, rows = _per_row_cases()
    n, m = len(UV), 1024
    k = int(math.sqrt(m))
    grid = (
        np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2) + 0.5
    ) / k
    u = np.concatenate([grid, np.random.default_rng(8).random((m, 1))], axis=-1)
    u = jnp.asarray(np.tile(u, (n, 1)))
    uv = jnp.repeat(UV, m, axis=0)
    # wo per hit at 25 to 55 deg from the normal (the specular lobes' documented energy
    # bounds hold there: kd + ks <= 1 is not enough for them at grazing angles)
    theta_o = np.radians(np.linspace(25.0, 55.0, n))
    wo = jnp.repeat(
        jnp.asarray(
            np.stack(
                [
                    np.sin(theta_o) * np.cos(1.0 + theta_o),
                    np.sin(theta_o) * np.sin(1.0 + theta_o),
                    np.cos(theta_o),
                ],
                -1,
            )
        ),
        m,
        axis=0,
    )
    wi = _directions(n * m, 6)
    for textured, plain in cases:
        name = type(textured).__name__
        here = textured.at_surface(uv, _zeros(n * m))
        (field,) = [key for key, value in vars(textured).items() if value is SOFT]
        np.testing.assert_array_equal(getattr(here, field), jnp.repeat(rows, m, axis=0))
        got = _evaluate(here, wo, wi, u)
        assert [a.shape for a in got] == [(n * m, 3), (n * m,), (n * m, 3), (n * m, 3)], name
        for i in range(n):  # the plain BSDF of row i's colour on the whole batch: block i
            want = _evaluate(plain(rows[i]), wo, wi, u)
            block = slice(i * m, (i + 1) * m)
            for a, b in zip(got, want):
                np.testing.assert_allclose(a[block], b[block], rtol=1e-12, atol=1e-15, err_msg=name)
        albedo = np.asarray(got[3]).reshape(n, m, 3).mean(axis=1)
        assert np.all(albedo <= 1.0 + 1e-3) and np.all(albedo >= 0.0), (name, albedo)
        if isinstance(textured, Lambertian):
            np.testing.assert_allclose(albedo, rows, rtol=1e-12)


def test_at_surface_inside_jit_with_footprints():
    bsdf = Lambertian(reflectance=SOFT)
    n = len(UV)

    @jax.jit
    def f(b, uv, duv, wo):
        return b.at_surface(uv, duv).eval(wo, wo)

    wo = _directions(n, 9)
    wide = f(bsdf, UV, _footprint(n, (0.5, 0.0), (0.0, 0.5)), wo)
    np.testing.assert_allclose(wide * math.pi, [[0.5, 0.45, 0.175]] * n, atol=2e-3)


# --- the loader ---------------------------------------------------------------------------------


def _write_png(path, image):
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)


SCENE = """
[camera]
type = "pinhole"
width = 8
height = 8

[bsdfs.planet]
type = "lambertian"
reflectance = {reflectance}

[[shapes]]
type = "sphere"
bsdf = "planet"
"""


def _scene_file(tmp_path, reflectance):
    file = tmp_path / "scene.toml"
    file.write_text(SCENE.replace("{reflectance}", reflectance))
    return file


def test_loader_reads_a_bitmap_relative_to_the_scene_file(tmp_path):
    image = np.zeros((2, 4, 3), dtype=np.uint8)
    image[0, 0] = [255, 128, 0]
    _write_png(tmp_path / "textures" / "map.png", image)
    file = _scene_file(tmp_path, '{ type = "bitmap", file = "textures/map.png", scale = 0.5 }')
    scene = scenes.load(file)
    texture = scene.objects[0].bsdf.reflectance
    assert isinstance(texture, Bitmap) and texture.shape == (2, 4)
    assert texture.file == str((tmp_path / "textures" / "map.png").resolve())
    assert scene.source["bsdfs"]["planet"]["reflectance"] == {
        "type": "bitmap",
        "file": texture.file,
        "scale": 0.5,
    }
    # sRGB decoded: 128 -> 0.2158605 (IEC 61966-2-1), times the scale
    texel = texture.lookup(jnp.asarray([[0.125, 0.25]]), _zeros(1))[0]
    np.testing.assert_allclose(texel, [0.5, 0.5 * 0.21586050011389926, 0.0], rtol=1e-6)
    # the resolved scene loads again to the same texture
    again = scenes.load(_scene_file(tmp_path, "0.5").parent / "scene.toml")  # a plain rgb
    np.testing.assert_array_equal(again.objects[0].bsdf.reflectance, [0.5, 0.5, 0.5])
    dumped = tmp_path / "dumped.toml"
    dumped.write_text(scenes.dump_scene(scene))
    assert scenes.load(dumped).objects[0].bsdf.reflectance.file == texture.file


def test_loader_reads_a_checkerboard_with_defaults_and_overrides(tmp_path):
    file = _scene_file(tmp_path, '{ type = "checkerboard", color0 = [0.9, 0.9, 0.9] }')
    scene = scenes.load(file, ["bsdfs.planet.reflectance.frequency=16"])
    texture = scene.objects[0].bsdf.reflectance
    assert isinstance(texture, Checkerboard) and texture.frequency == 16.0
    np.testing.assert_array_equal(texture.color1, [0.2, 0.2, 0.2])
    assert scene.source["bsdfs"]["planet"]["reflectance"] == {
        "type": "checkerboard",
        "color0": [0.9, 0.9, 0.9],
        "color1": [0.2, 0.2, 0.2],
        "frequency": 16,
    }
    inline = scenes.load(
        _scene_file(tmp_path, "[0.1, 0.2, 0.3]"),
        ['shapes[0].bsdf={type = "dichromatic", body_reflectance = {type = "checkerboard"}}'],
    )
    assert isinstance(inline.objects[0].bsdf.body_reflectance, Checkerboard)


@pytest.mark.parametrize(
    "reflectance, key_path, words",
    [
        (
            '{ type = "bitmap", file = "missing.png" }',
            "bsdfs.planet.reflectance.file",
            ["no such file"],
        ),
        ('{ type = "bitmap" }', "bsdfs.planet.reflectance.file", ['missing required key "file"']),
        (
            '{ type = "bitmap", file = "map.png", scael = 1 }',
            "bsdfs.planet.reflectance.scael",
            ['did you mean "scale"'],
        ),
        (
            '{ type = "bitmap", file = "map.png", scale = 2.0 }',
            "bsdfs.planet.reflectance.scale",
            ["above the maximum"],
        ),
        (
            '{ type = "bitmap", file = "map.png", scale = -1 }',
            "bsdfs.planet.reflectance.scale",
            [">= 0"],
        ),
        (
            '{ type = "bitmap", file = "not_an_image.png" }',
            "bsdfs.planet.reflectance",
            ["invalid \"bitmap\" texture", "not a readable"],
        ),
        ('{ type = "checker" }', "bsdfs.planet.reflectance.type", ['did you mean "checkerboard"']),
        ('{ file = "map.png" }', "bsdfs.planet.reflectance.type", ['missing required key "type"']),
        (
            '{ type = "checkerboard", color0 = [1.5, 0, 0] }',
            "bsdfs.planet.reflectance.color0[0]",
            ["above the maximum", "between 0 and 1"],
        ),
        (
            '{ type = "checkerboard", frequency = 0 }',
            "bsdfs.planet.reflectance",
            ["frequency must be > 0"],
        ),
        (
            '{ type = "checkerboard", colour0 = 0.5 }',
            "bsdfs.planet.reflectance.colour0",
            ['did you mean "color0"'],
        ),
        ('"white"', "bsdfs.planet.reflectance", ["texture table", "a string"]),
    ],
)
def test_loader_texture_errors_name_the_key_path(tmp_path, reflectance, key_path, words):
    _write_png(tmp_path / "map.png", np.full((2, 2, 3), 255, dtype=np.uint8))
    (tmp_path / "not_an_image.png").write_text("hello")
    with pytest.raises(SceneError) as info:
        scenes.load(_scene_file(tmp_path, reflectance))
    assert info.value.key_path == key_path, info.value.message
    for word in words:
        assert word in info.value.message, info.value.message
    assert info.value.line == 9  # the reflectance line (inline tables: their line)


def test_every_texture_type_is_documented_in_the_describe_text():
    from scenes._params import describe

    text = describe({"kind": "rgb_or_texture", "min": 0.0, "max": 1.0})
    assert all(f'type = "{name}"' in text for name in TEXTURE_TYPES)


# --- the ocean-planet map -----------------------------------------------------------------------


def test_ocean_planet_png_is_small_equirectangular_and_north_is_ice():
    assert OCEAN_PNG.is_file() and OCEAN_PNG.stat().st_size <= 60_000
    texture = Bitmap.from_params(str(OCEAN_PNG))
    assert texture.shape == (256, 512)
    low, high = texture.value_range()
    assert 0.0 <= low and high <= 1.0
    rgb = np.asarray(
        texture.lookup(
            jnp.asarray(
                [[u, v] for u in np.linspace(0, 1, 16, endpoint=False) for v in (0.005, 0.995)]
            ),
            _zeros(32),
        )
    )
    assert np.all(rgb.min(axis=-1) > 0.5)  # polar caps: white at both poles
    whole = np.asarray(
        texture.lookup(jnp.asarray([[0.5, 0.5]]), _footprint(1, (3.0, 0.0), (0.0, 0.02)))
    )[0]
    assert whole[2] > whole[0]  # the equator is mostly ocean: blue


def test_ocean_texture_generator_is_deterministic(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "make_ocean_texture", ROOT / "scripts" / "make_ocean_texture.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "ocean.png"
    module.main(["-o", str(out)])
    assert out.read_bytes() == OCEAN_PNG.read_bytes()
