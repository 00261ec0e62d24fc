"""Next-event estimation toward area emitters in curved space, against BSDF sampling alone.

A Lambertian sphere beside a Schwarzschild hole (the disk test's, tests/integration/
test_curved_nee.py), lit by an emitting sphere (a "sun") farther out: the straight segments
from the lit sphere to the sun pass about 10 M from the hole, where light bends by
hundredths of a radian, so next-event estimation's connections are found by Newton in a few
iterations from the straight line (the class excludes the sun's far side, points behind the
vertex's surface and connections Newton loses: unbiased, only less effective). Black sky,
one scattering. The two renders estimate the same integral with different strategies and
seeds.

Known limit: where the bending exceeds the emitter's angular size (a sun behind the hole),
the first trial misses the emitter and Newton has no iterate in the class to go on from:
those connections are lost (measured: 27 of 1825 found with the sun at (-7, 2, 3)), and
BSDF sampling carries that light alone.

Conventions: G = c = M = 1.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_curved_nee import _block_z, _sphere_z

import geodesic
import scenes
from geodesic import Status

SUN = {
    "type": "sphere",
    "center": [6.0, 14.0, 10.0],
    "radius": 3.0,
    "bsdf": {"type": "lambertian", "reflectance": [0.0, 0.0, 0.0]},
    "emitter": {"type": "area", "radiance": [10.0, 10.0, 10.0]},
}


def _render(light_sampling, spp, seed, size):
    return geodesic.render(
        scenes.load(
            {
                "spacetime": {"type": "schwarzschild"},
                "camera": {
                    "type": "pinhole",
                    "position": [30.0, "80 deg", "90 deg"],
                    "frame": "static",
                    "look_at": [-19.5, -1.72, 0.0],
                    "fov": "20 deg",
                    "width": size,
                    "height": size,
                },
                "sky": {"type": "constant", "radiance": [0.0, 0.0, 0.0]},
                "render": {
                    "spp": spp,
                    "max_depth": 1,
                    "light_sampling": light_sampling,
                    "seed": seed,
                },
                "shapes": [
                    {
                        "type": "sphere",
                        "center": [0.0, 10.0, 3.5],
                        "radius": 2.5,
                        "bsdf": {"type": "lambertian", "reflectance": [0.8, 0.8, 0.8]},
                    },
                    SUN,
                ],
            }
        )
    )


def _lit_sphere(image):
    return (image.channels["status"] == int(Status.SURFACE)) & (image.channels["hit.object"] != 1)


def _check(nee, bsdf, bound):
    sphere = _lit_sphere(nee)
    assert sphere.sum() > 60
    lit = nee.rgb[sphere].mean()
    assert lit > 0.02  # the sun does light the sphere
    meta = nee.metadata
    # connections are tried and found near the geometric bound: half the vertices face away
    # from the sun, and a point 9 M from a sun of radius 3 sees (1 - 3/9) / 2 = 1/3 of its
    # area (uniformly sampled, as the flat tracer does): at most ~17 % (measured 16 %)
    assert meta["nee_emitter_connections"] > 200, meta
    assert meta["nee_emitter_found"] > 0.1 * meta["nee_emitter_connections"], meta
    z_blocks, z_sphere = _block_z(nee, bsdf), _sphere_z(nee, bsdf)
    print(
        f"\nlit {lit:.4f}, block z {z_blocks[:, 1]}, sphere z {z_sphere[1]:.2f}, "
        f"found {meta['nee_emitter_found']} / {meta['nee_emitter_connections']}"
    )
    assert np.abs(z_blocks[:, 1]).max() < bound, z_blocks
    assert abs(z_sphere[1]) < bound, z_sphere
    # and the test can fail: counting the direct light twice (a lost MIS weight) lies
    # beyond the bound
    sigma = abs(nee.rgb[sphere].mean() - bsdf.rgb[sphere].mean()) / max(abs(z_sphere[1]), 1e-12)
    assert lit > bound * sigma, (lit, sigma)
    return z_blocks, z_sphere


def test_emitter_nee_agrees_with_bsdf_sampling():
    """16 x 16 pixels at 16 spp: the four 8 x 8 blocks and the sphere's mean within
    4.5 sigma in G (white light, grey spheres: one channel is the test; sigma from 16
    samples per pixel is uncertain by ~10 %, 4.5 keeps a false alarm below 1e-4)."""
    nee = _render("nee", 16, seed=1, size=16)
    bsdf = _render("bsdf", 16, seed=2, size=16)
    _check(nee, bsdf, 4.5)
    assert "nee_emitter_connections" not in bsdf.metadata


@pytest.mark.slow
def test_emitter_nee_agrees_with_bsdf_sampling_at_high_spp():
    """32 x 32 at 128 spp: each of the sixteen 8 x 8 blocks and the sphere's mean within
    3 sigma; prints the variance ratio."""
    nee = _render("nee", 128, seed=1, size=32)
    bsdf = _render("bsdf", 128, seed=2, size=32)
    z_blocks, z_sphere = _check(nee, bsdf, 3.0)
    sphere = _lit_sphere(nee)
    ratio = bsdf.channels["variance.G"][sphere].sum() / nee.channels["variance.G"][sphere].sum()
    print(
        f"\nsphere variance bsdf / nee at equal spp {ratio:.2f}; block z max "
        f"{np.abs(z_blocks).max():.2f}; sphere z {z_sphere[1]:.2f}; "
        f"{nee.metadata['nee_emitter_found']} / {nee.metadata['nee_emitter_connections']}"
    )


def test_nee_with_only_an_emitting_shape_loads_and_spectral_nee_is_refused():
    """A black hole scene without a [disk] takes light_sampling = "nee" when a shape emits;
    with color = "spectral" it is refused (exit 2, the key path): curved NEE is RGB only."""
    tree = {
        "spacetime": {"type": "schwarzschild"},
        "camera": {
            "type": "pinhole",
            "position": [30.0, "80 deg", "90 deg"],
            "frame": "static",
            "look_at": "center",
            "width": 4,
            "height": 4,
        },
        "render": {"light_sampling": "nee"},
        "shapes": [SUN],
    }
    assert scenes.load(tree).settings.light_sampling == "nee"
    tree["render"]["color"] = "spectral"
    with pytest.raises(scenes.SceneError, match=r"render\.light_sampling") as info:
        scenes.load(tree)
    assert "spectral" in str(info.value)
