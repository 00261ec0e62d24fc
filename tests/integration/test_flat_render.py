"""The flat-space path tracer end to end, against closed forms and statistical laws.

Scenes come through the real loader (presets and dicts), so these tests cover the pipeline a
user runs: scene file -> Scene -> render -> channels.
"""

import numpy as np
import pytest

import scenes
from geodesic import render


def _render(scene, *overrides):
    return render(scenes.load(scene, overrides=list(overrides)))


def test_furnace_mean_radiance_is_one():
    image = _render(
        "furnace",
        "camera.width=32",
        "camera.height=32",
        "render.spp=16",
        "render.bounce_channels=true",
    )
    # closed form: L = Le / (1 - Kd) = 0.5 / 0.5 = 1 in every pixel. The issue's bound is 2.5 %;
    # the standard error of the image mean at 16384 paths is about 0.001.
    assert abs(image.rgb.mean() - 1.0) < 0.025
    # Neumann series: the light that scattered k times is Le Kd^k = 0.5^(k+1) in every pixel.
    # bounce.0 is exact; the others are Monte-Carlo means over 16384 paths (a few 1e-3 error).
    np.testing.assert_allclose(image.channels["bounce.0.R"], 0.5, rtol=1e-12)
    for k in range(1, 5):
        assert abs(image.channels[f"bounce.{k}.G"].mean() / 0.5 ** (k + 1) - 1.0) < 0.02


def test_bounce_channels_sum_to_the_beauty_pass():
    image = _render(
        "cornell_box",
        "camera.width=24",
        "camera.height=24",
        "render.spp=4",
        "render.bounce_channels=true",
    )
    for c in "RGB":
        total = sum(image.channels[f"bounce.{k}.{c}"] for k in range(8))  # max_depth 7
        # the same numbers summed in another order: rounding only
        np.testing.assert_allclose(total, image.channels[c], rtol=1e-12, atol=1e-12)
    # direct emission only where the light is seen; the rest of the room is lit by bounces
    assert image.channels["bounce.0.R"].max() > 10 and np.median(image.channels["bounce.0.R"]) == 0


def test_same_seed_same_bits_and_other_seed_differs():
    a = _render("cornell_box", "camera.width=16", "camera.height=16", "render.spp=2")
    b = _render("cornell_box", "camera.width=16", "camera.height=16", "render.spp=2")
    c = _render(
        "cornell_box", "camera.width=16", "camera.height=16", "render.spp=2", "render.seed=1"
    )
    assert a.rgb.tobytes() == b.rgb.tobytes()
    assert a.rgb.tobytes() != c.rgb.tobytes()


def test_tiling_does_not_change_the_pixels():
    a = _render(
        "cornell_box", "camera.width=20", "camera.height=12", "render.spp=2", "render.tile_size=8"
    )
    b = _render(
        "cornell_box", "camera.width=20", "camera.height=12", "render.spp=2", "render.tile_size=16"
    )
    # each pixel's samples are keyed by (seed, pixel, sample): same paths, same sums
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-13, atol=1e-13)


def test_variance_falls_as_one_over_spp():
    # In the furnace every pixel has the same expectation (1) and no edges, so pixel jitter
    # does nothing and a pixel is the mean of spp i.i.d. path samples: Var = sigma^2 / spp.
    # The variance across the 48 x 48 independent pixels of one image estimates it.
    def pixel_variance(spp):
        image = _render("furnace", "camera.width=48", "camera.height=48", f"render.spp={spp}")
        return image.rgb[..., 1].var(ddof=1)

    v1, v4, v16 = pixel_variance(1), pixel_variance(4), pixel_variance(16)
    # each estimate has a relative spread of about sqrt(2/2304) * (kurtosis factor) ~ 5-8 %,
    # so a ratio of two has about 10 %: accept 4 within [3.2, 5.0]
    assert 3.2 < v1 / v4 < 5.0
    assert 3.2 < v4 / v16 < 5.0


def test_cornell_noise_falls_at_least_as_fast_as_one_over_spp():
    # with stratified pixel jitter the variance may fall faster than 1/spp, never slower
    def pixel_variance(spp, seeds):
        images = [
            _render(
                "cornell_box",
                "camera.width=12",
                "camera.height=12",
                f"render.spp={spp}",
                f"render.seed={s}",
            ).rgb
            for s in seeds
        ]
        return np.stack(images).var(axis=0, ddof=1).mean()

    assert pixel_variance(1, range(0, 24)) / pixel_variance(4, range(100, 124)) > 3.0


def test_lambertian_plane_under_a_uniform_sky():
    # an infinite diffuse plane under a constant sky sees the whole upper hemisphere of sky
    # and nothing else: L = rho * L_sky exactly (one bounce), whatever the view direction.
    scene = {
        "camera": {
            "type": "pinhole",
            "position": [0, 1, 0],
            "look_at": [0, 0.5, -3],
            "fov": "40 deg",
            "width": 16,
            "height": 16,
        },
        "sky": {"type": "constant", "radiance": [2.0, 1.0, 0.5]},
        "render": {"spp": 64, "max_depth": 4},
        "shapes": [
            {
                "type": "plane",
                "point": [0, 0, 0],
                "normal": [0, 1, 0],
                "bsdf": {"type": "lambertian", "reflectance": [0.5, 0.25, 0.8]},
            }
        ],
    }
    image = render(scenes.load(scene))
    rows = image.rgb[10:]  # the lower rows see the plane
    expected = np.array([1.0, 0.25, 0.4])
    # cosine-weighted sampling of a Lambertian BSDF under a constant sky has zero variance
    np.testing.assert_allclose(
        rows.reshape(-1, 3), np.tile(expected, (rows[..., 0].size, 1)), rtol=1e-12
    )
    np.testing.assert_allclose(image.rgb[0], np.tile([2.0, 1.0, 0.5], (16, 1)), rtol=1e-12)


def test_emitter_seen_directly_has_its_radiance():
    # a camera looking straight at a rectangle light sees exactly its radiance (bounce 0)
    scene = {
        "camera": {
            "type": "pinhole",
            "position": [0, 0, 2],
            "look_at": [0, 0, 0],
            "fov": "10 deg",
            "width": 8,
            "height": 8,
        },
        "render": {"spp": 4, "max_depth": 2},
        "shapes": [
            {
                "type": "rectangle",
                "bsdf": {"type": "lambertian", "reflectance": 0.0},
                "emitter": {"type": "area", "radiance": [3.0, 2.0, 1.0]},
            }
        ],
    }
    image = render(scenes.load(scene))
    np.testing.assert_allclose(
        image.rgb.reshape(-1, 3), np.tile([3.0, 2.0, 1.0], (64, 1)), rtol=1e-12
    )


@pytest.mark.parametrize("preset", ["cornell_box", "materials"])
def test_presets_render_finite(preset):
    image = _render(preset, "camera.width=16", "camera.height=12", "render.spp=1")
    assert np.isfinite(image.rgb).all() and image.rgb.min() >= 0 and image.rgb.max() > 0


def test_scene_without_shapes_shows_its_sky():
    # no [[shapes]]: every pixel is the constant sky (it used to fail in the estimator)
    scene = {
        "camera": {
            "type": "pinhole",
            "position": [0, 0, 0],
            "look_at": [0, 0, -1],
            "fov": "60 deg",
            "width": 8,
            "height": 6,
        },
        "sky": {"type": "constant", "radiance": [0.5, 0.25, 1.0]},
        "render": {"spp": 2},
    }
    image = render(scenes.load(scene))
    np.testing.assert_array_equal(image.rgb.reshape(-1, 3), np.tile([0.5, 0.25, 1.0], (48, 1)))
    np.testing.assert_array_equal(image.channels["samples"], 2)
    np.testing.assert_array_equal(image.channels["variance.G"], 0)
