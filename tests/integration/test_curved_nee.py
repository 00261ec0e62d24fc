"""Next-event estimation toward the disk in curved space, against BSDF sampling alone.

A Lambertian sphere beside a Schwarzschild hole, lit by a blackbody disk (r_in = ISCO = 6 M,
r_out = 20 M), seen from a static camera slightly above the disk plane; black sky, one
scattering (max_depth = 1), so the sphere shows the disk light it reflects. The two renders
estimate the same integral with different strategies and different seeds (independent
noise): per 8 x 8 pixel block, their means agree within the noise that the per-pixel
``variance.{R,G,B}`` channels (variances of the pixel means) give.

Conventions: G = c = M = 1; the camera's ``look_at`` is a direction on its static legs
(r-hat, theta-hat, phi-hat).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import geodesic
import scenes
from geodesic import Status
from scenes._errors import SceneError


def _scene(light_sampling, spp, seed, size=16):
    """The test scene: the sphere (centre (0, 10, 3.5), radius 2.5) fills the middle of the
    frame from the camera at r = 30 M, theta = 80 deg, phi = 90 deg."""
    return scenes.load(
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
            "disk": {"type": "blackbody", "temperature": "6500 K", "outer_radius": 20.0},
            "render": {"spp": spp, "max_depth": 1, "light_sampling": light_sampling, "seed": seed},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0.0, 10.0, 3.5],
                    "radius": 2.5,
                    "bsdf": {"type": "lambertian", "reflectance": [0.8, 0.8, 0.8]},
                }
            ],
        }
    )


def _render(light_sampling, spp, seed, size=16):
    started = time.perf_counter()
    image = geodesic.render(_scene(light_sampling, spp, seed, size))
    return image, time.perf_counter() - started


def _block_z(a, b, block=8):
    """z-scores (blocks, 3) of the difference of two images' 8 x 8 block means, sigma from
    the sum of both images' per-pixel variances of the mean (independent pixels and
    renders): var(block mean) = sum var / block^4."""
    rgb_a, rgb_b = a.rgb, b.rgb
    var = np.stack(
        [a.channels[f"variance.{c}"] + b.channels[f"variance.{c}"] for c in "RGB"], axis=-1
    )
    h, w = rgb_a.shape[:2]
    out = []
    for i in range(0, h, block):
        for j in range(0, w, block):
            cut = (slice(i, i + block), slice(j, j + block))
            diff = (rgb_a[cut] - rgb_b[cut]).mean(axis=(0, 1))
            sigma = np.sqrt(var[cut].sum(axis=(0, 1))) / block**2
            out.append(diff / sigma)
    return np.asarray(out)


def _sphere_z(a, b):
    """z-score (3,) of the difference of the mean over the sphere's pixels."""
    sphere = a.channels["status"] == int(Status.SURFACE)
    assert np.array_equal(sphere, b.channels["status"] == int(Status.SURFACE))
    n = int(sphere.sum())
    var = np.stack(
        [a.channels[f"variance.{c}"] + b.channels[f"variance.{c}"] for c in "RGB"], axis=-1
    )[sphere]
    return (a.rgb[sphere].mean(axis=0) - b.rgb[sphere].mean(axis=0)) / (
        np.sqrt(var.sum(axis=0)) / n
    )


def _check_connections(image):
    meta = image.metadata
    assert meta["nee_connections"] > 100
    # the sampler's pdf in the MIS weight ignores Newton's failures: they must be rare
    assert meta["nee_failures"] <= 1e-3 * meta["nee_connections"], meta


@pytest.fixture(scope="module")
def low_spp():
    return _render("nee", 8, seed=1), _render("bsdf", 8, seed=2)


def test_nee_agrees_with_bsdf_sampling_at_low_spp(low_spp):
    """The cheap version: 16 x 16 pixels at 8 spp. Each of the four 8 x 8 blocks and the
    sphere's mean agree within 4.5 sigma (the variances themselves come from only 8 samples
    per pixel, so sigma is uncertain by ~10 %; 4.5 keeps a false alarm below 1e-4 over the
    test's 15 z-scores). Missing the MIS weight (light counted twice where both strategies
    reach it) or dropping the NEE term moves the sphere's mean by tens of percent, many
    sigma at this noise."""
    (nee, _), (bsdf, _) = low_spp
    sphere = nee.channels["status"] == int(Status.SURFACE)
    assert sphere.sum() > 60
    lit = nee.rgb[sphere].mean()
    assert lit > 0.05  # the disk does light the sphere
    z_blocks, z_sphere = _block_z(nee, bsdf), _sphere_z(nee, bsdf)
    assert np.abs(z_blocks).max() < 4.5, z_blocks
    assert np.abs(z_sphere).max() < 4.5, z_sphere
    # and it can fail: a bias of half the sphere's light would lie beyond 4.5 sigma
    sigma = (nee.rgb[sphere].mean() - bsdf.rgb[sphere].mean()) / z_sphere[1]
    assert abs(0.5 * lit) > 4.5 * abs(sigma)
    _check_connections(nee)
    # BSDF-only renders carry no NEE metadata
    assert "nee_connections" not in bsdf.metadata


def test_light_sampling_setting_is_checked():
    """An unknown value is refused with the key path (exit 2 at the command line)."""
    with pytest.raises(SceneError, match=r"render\.light_sampling"):
        _scene("next_event", 1, 0)


def _tree(spacetime, **render):
    tree = _scene("bsdf", 1, 0).source
    tree["render"] = {**tree["render"], **render}
    tree["spacetime"] = {"type": spacetime}
    if spacetime != "schwarzschild":
        tree.pop("disk")
        tree["camera"] = {"type": "pinhole", "width": 4, "height": 4}
        tree["shapes"][0]["center"] = (
            [0.0, 10.0, 0.0] if spacetime == "ellis_wormhole" else [0.0, 0.0, -10.0]
        )
    return tree


@pytest.mark.parametrize(
    "spacetime,missing_disk",
    [("minkowski", False), ("ellis_wormhole", False), ("schwarzschild", True)],
)
def test_nee_where_there_is_no_disk_to_sample_is_refused(spacetime, missing_disk):
    """light_sampling = "nee" is refused (exit 2, with the key path) where it would change
    nothing: flat scenes (their path tracer always samples lights), wormholes (no disk), a
    black hole without a [disk]; "bsdf" loads in all of them."""
    tree = _tree(spacetime, light_sampling="nee")
    if missing_disk:
        tree.pop("disk")
    with pytest.raises(SceneError, match=r"render\.light_sampling") as info:
        scenes.load(tree)
    assert "nee" in str(info.value)
    tree["render"]["light_sampling"] = "bsdf"
    assert scenes.load(tree).settings.light_sampling == "bsdf"


@pytest.mark.slow
def test_nee_agrees_with_bsdf_sampling_at_high_spp():
    """The issue's check: 32 x 32 pixels at 128 spp, each of the sixteen 8 x 8 blocks within
    3 sigma in G (grey sphere, white 6500 K disk: R, G, B carry the same numbers, so one
    channel is the test; a normal exceeds 3 sigma with probability 0.27 %, so 16 blocks pass
    with probability 0.96 for a fixed seed: the bound is the issue's), and the sphere's mean
    within 3 sigma. Prints the variance ratio at equal spp and at equal time, and the
    failure rate."""
    nee, nee_seconds = _render("nee", 128, seed=1, size=32)
    bsdf, bsdf_seconds = _render("bsdf", 128, seed=2, size=32)
    z_blocks, z_sphere = _block_z(nee, bsdf), _sphere_z(nee, bsdf)
    sphere = nee.channels["status"] == int(Status.SURFACE)
    ratio = bsdf.channels["variance.G"][sphere].sum() / nee.channels["variance.G"][sphere].sum()
    print(
        f"\nsphere variance bsdf / nee at equal spp: {ratio:.3f}; time nee {nee_seconds:.0f} s,"
        f" bsdf {bsdf_seconds:.0f} s; at equal time: {ratio * bsdf_seconds / nee_seconds:.3f};"
        f" failures {nee.metadata['nee_failures']} / {nee.metadata['nee_connections']};"
        f" block z max {np.abs(z_blocks).max():.2f}; sphere z {z_sphere}"
    )
    assert np.abs(z_blocks[:, 1]).max() < 3.0, z_blocks
    assert abs(z_sphere[1]) < 3.0, z_sphere
    _check_connections(nee)
