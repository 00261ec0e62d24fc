"""Surfaces in curved spacetime through the one estimator: closed forms and the flat limit.

Conventions: G = c = M = 1; the black hole at the origin of the world frame
(:func:`geodesic.rays._stops.world_position`).
"""

from __future__ import annotations

import numpy as np
import pytest

import geodesic
import scenes
from geodesic import Status
from scenes._color import _blackbody_rgb_unnormalised, luminance

SHELL_RADIUS = 8.0
CAMERA_R = 5.0
TEMPERATURE = 5000.0


def _shell_scene(emitter, reflectance=0.0, sky=0.0, max_depth=0, spp=1, size=(12, 8)):
    """A static camera at r = CAMERA_R inside an emitting sphere of radius SHELL_RADIUS centred
    on a Schwarzschild hole (normals flipped: the emitting side faces the camera)."""
    return scenes.load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [CAMERA_R, "90 deg", "0 deg"],
                "frame": "static",
                "look_at": "center",
                "fov": "120 deg",
                "width": size[0],
                "height": size[1],
            },
            "sky": {"type": "constant", "radiance": [sky, sky, sky]},
            "render": {"spp": spp, "max_depth": max_depth},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0, 0, 0],
                    "radius": SHELL_RADIUS,
                    "flip_normals": True,
                    "bsdf": {"type": "lambertian", "reflectance": [reflectance] * 3},
                    "emitter": emitter,
                }
            ],
        }
    )


@pytest.fixture(scope="module")
def blackbody_shell():
    scene = _shell_scene({"type": "blackbody", "temperature": f"{TEMPERATURE} K", "scale": 1.0})
    return geodesic.render(scene)


def test_shell_redshift_is_the_static_observers_ratio(blackbody_shell):
    """g = sqrt(1 - 2M/R) / sqrt(1 - 2M/r_c) on every shell pixel, to 1e-6 (the hit radius
    is located to the integrator's event tolerance; g' = 1/R^2 ~ 0.02 makes even 1e-5 M of
    radial error only 2e-7)."""
    status = blackbody_shell.channels["status"]
    shell = status == int(Status.SURFACE)
    assert shell.sum() > 20 and (status == int(Status.HORIZON)).sum() > 10
    expected = np.sqrt(1 - 2 / SHELL_RADIUS) / np.sqrt(1 - 2 / CAMERA_R)
    assert expected > 1.1  # falling light is blueshifted: a real test of the frames
    np.testing.assert_allclose(
        blackbody_shell.channels["redshift"][shell], expected, rtol=0, atol=1e-6
    )
    np.testing.assert_allclose(blackbody_shell.channels["hit.r"][shell], SHELL_RADIUS, rtol=1e-7)


def test_shell_colour_is_the_blackbody_at_g_t(blackbody_shell):
    """The RGB of a blackbody emitter at T seen with shift g is that of a blackbody at g T
    (I_nu / nu^3 invariant), luminance scaled by Y(gT)/Y(T): against colour-science's
    spectral integration (the exact path, not the renderer's table), to 1e-4 relative (the
    table is accurate to 2e-6; the log-luminance interpolation adds less than 1e-5)."""
    status = blackbody_shell.channels["status"]
    shell = status == int(Status.SURFACE)
    g = np.sqrt(1 - 2 / SHELL_RADIUS) / np.sqrt(1 - 2 / CAMERA_R)
    rest = _blackbody_rgb_unnormalised(TEMPERATURE)
    shifted = _blackbody_rgb_unnormalised(g * TEMPERATURE)
    expected = (
        np.maximum(shifted, 0.0) / luminance(shifted) * (luminance(shifted) / luminance(rest))
    )
    got = blackbody_shell.rgb[shell]
    np.testing.assert_allclose(got, np.broadcast_to(expected, got.shape), rtol=1e-4)
    # and not the unshifted colour: the shift is large enough to tell them apart
    assert np.abs(got[0] / luminance(got[0]) - rest / luminance(rest)).max() > 1e-2


def test_rgb_emitter_is_not_shifted():
    """RGB mode: an RGB emitter's colour has no spectrum to shift, so the shell shows its
    radiance exactly (and the horizon nothing)."""
    image = geodesic.render(_shell_scene({"type": "area", "radiance": [1.0, 0.5, 0.25]}))
    shell = image.channels["status"] == int(Status.SURFACE)
    np.testing.assert_allclose(
        image.rgb[shell], [[1.0, 0.5, 0.25]] * int(shell.sum()), rtol=0, atol=1e-12
    )
    assert np.all(image.rgb[~shell] == 0.0)


def test_scattered_light_follows_geodesics_into_the_horizon():
    """Light scattered along geodesics, against Synge's capture cone.

    Inside a shell of uniform emission L = 1 and Lambertian albedo rho around the hole, a
    path that scatters off the shell (at r = R, by symmetry every time) is lost exactly when
    its cosine-distributed direction falls inside the hole's shadow seen by the static
    observer there, a cone about the inward normal of half-angle alpha with
    sin(alpha) = 3 sqrt(3) M / R sqrt(1 - 2M/R) (Synge 1966): probability sin^2 alpha. So
    bounce.k = rho^k (1 - sin^2 alpha)^k L in expectation, with no Russian roulette. Each
    sample of bounce.1 is rho or 0: the tolerance is 4 standard errors of that Bernoulli
    mean over all shell samples.
    """
    rho, spp = 0.5, 32
    scene = _shell_scene(
        {"type": "area", "radiance": [1.0, 1.0, 1.0]},
        reflectance=rho,
        max_depth=2,
        spp=spp,
        size=(16, 12),
    )
    scene = scenes.load(
        scene.source, overrides=["render.rr_depth=100", "render.bounce_channels=true"]
    )
    image = geodesic.render(scene)
    # bounce.0 counts the samples that saw the shell (L = 1): a whole number of 1/spp
    seen = image.channels["bounce.0.R"] * spp
    np.testing.assert_allclose(seen, np.round(seen), rtol=0, atol=1e-9)
    total = sum(image.channels[f"bounce.{k}.R"] for k in range(3))
    np.testing.assert_allclose(total, image.channels["R"], rtol=1e-12, atol=1e-15)
    captured = 27.0 / SHELL_RADIUS**2 * (1 - 2 / SHELL_RADIUS)
    survive = rho * (1 - captured)
    n = int(round(seen.sum()))  # samples that scattered off the shell
    assert n > 1000
    got = image.channels["bounce.1.R"].sum() * spp / n
    sigma = rho * np.sqrt(captured * (1 - captured) / n)
    assert abs(got - survive) < 4 * sigma, (got, survive, sigma)
    got2 = image.channels["bounce.2.R"].sum() * spp / n
    assert abs(got2 - survive**2) < 4 * rho**2 * np.sqrt(0.25 / n), (got2, survive**2)
    np.testing.assert_array_equal(image.channels["samples"], spp)


def _cornell_in_schwarzschild(box_unit: float, width: int, spp: int, seed: int):
    """The cornell_box preset in a Schwarzschild spacetime whose hole (mass 1) sits at box
    coordinates (0, 0, 0.3), on the camera's axis, a box unit being ``box_unit`` M: the
    cornell_black_hole preset's placement with another scale."""
    tree = scenes.load("cornell_box").source
    s = float(box_unit)
    world_from_box = [
        [0.0, 0.0, s, -0.3 * s],
        [s, 0.0, 0.0, 0.0],
        [0.0, s, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
    for shape in tree["shapes"]:
        shape["to_world"] = [{"matrix": world_from_box}] + list(shape.get("to_world", []))
    tree["spacetime"] = {"type": "schwarzschild"}
    tree["camera"] = {
        "type": "pinhole",
        "position": [3.6 * s, "90 deg", "0 deg"],
        "frame": "static",
        "look_at": "center",
        "fov": tree["camera"]["fov"],
        "width": width,
        "height": width,
    }
    tree["render"] = {**tree["render"], "spp": spp, "seed": seed, "escape_radius": 100.0 * s}
    return scenes.load(tree)


def test_cornell_black_hole_preset_is_the_same_placement():
    """The preset and the test's construction place the box identically (a box unit of 15 M):
    same camera and the same world_from_object of every shape."""
    preset = scenes.load("cornell_black_hole")
    built = _cornell_in_schwarzschild(15.0, 256, 64, 0)
    assert float(preset.camera.r) == pytest.approx(float(built.camera.r))
    for a, b in zip(preset.objects, built.objects):
        np.testing.assert_allclose(
            np.asarray(a.shape.to_world), np.asarray(b.shape.to_world), rtol=1e-12, atol=1e-12
        )


@pytest.mark.slow
def test_cornell_box_around_a_tiny_hole_is_the_flat_cornell_box():
    """The flat limit of the one estimator: with the hole's mass 1e-9 of the box's size, the
    Cornell box traced along Schwarzschild geodesics matches the flat path tracer's, both
    with NEE + MIS (curved: ``light_sampling = "nee"``, the emitter connections of
    geodesic.rendering._emitter_next_event; flat: straight shadow rays), another seed, max_depth 3 on
    both (the estimator is the same at every depth; 3 keeps the curved render near 20 min).
    Per-pixel z-scores from both images' variance channels: at most 0.5 % of pixels beyond
    3 sigma (a normal gives 0.27 %), the sum of z^2 consistent with chi-square (N dof) at
    the 1e-3 level, and the image's summed difference within 4 sigma of its own noise.

    (A BSDF-only curved side cannot pass a per-pixel test at any affordable spp: most of its
    pixels' direct light comes from rare hits of the small light, many pixels have no hit
    and a sample variance of 0 while the flat side's NEE pixel is lit; the first complete run
    of that version, 24 x 24 x 256, had 18.75 % of pixels beyond 3 sigma.)"""
    from scipy import stats

    width, spp, depth = 24, 64, 3
    flat = geodesic.render(
        scenes.load(
            "cornell_box",
            overrides=[
                f"camera.width={width}",
                f"camera.height={width}",
                f"render.spp={spp}",
                f"render.max_depth={depth}",
            ],
        )
    )
    tree = _cornell_in_schwarzschild(1e9, width, spp, seed=1).source
    tree["render"] = {**tree["render"], "light_sampling": "nee", "max_depth": depth}
    curved = geodesic.render(scenes.load(tree))
    assert np.all(curved.channels["status"] != int(Status.HORIZON))
    meta = curved.metadata
    assert meta["nee_emitter_found"] > 0.5 * meta["nee_emitter_connections"], meta
    a, b = flat.rgb, curved.rgb
    var = np.stack(
        [flat.channels[f"variance.{c}"] + curved.channels[f"variance.{c}"] for c in "RGB"], axis=-1
    )
    lit = var > 0
    z = (a - b)[lit] / np.sqrt(var[lit])
    print(
        f"\nflat limit: {np.mean(np.abs(z) > 3):.4f} beyond 3 sigma, max |z| "
        f"{np.abs(z).max():.2f}, chi2 / N {np.mean(z * z):.3f}, means flat "
        f"{a.mean(axis=(0, 1))} curved {b.mean(axis=(0, 1))}, "
        f"{meta['render_seconds']:.0f} s curved, NEE {meta['nee_emitter_found']} / "
        f"{meta['nee_emitter_connections']}"
    )
    assert np.mean(np.abs(z) > 3) <= 0.005, np.sort(np.abs(z))[-10:]
    p_value = stats.chi2.sf(np.sum(z * z), z.size)
    assert p_value > 1e-3, (np.sum(z * z), z.size)
    total_z = (a - b).sum(axis=(0, 1)) / np.sqrt(var.sum(axis=(0, 1)))
    assert np.abs(total_z).max() < 4.0, total_z


def test_furnace_beside_the_ellis_throat():
    """A furnace in curved space: the Ellis wormhole is ultrastatic (g_tt = -1: static
    observers see no shift, so RGB mode is exact), both skies are a constant L, and an
    albedo-1 Lambertian sphere near the throat returns every path's weight unchanged
    (cosine sampling: f cos / pdf = 1) until it escapes to either sky: every pixel is L,
    up to rounding (1e-12), whatever the lensing, including paths that scatter, pass through
    the throat and come back."""
    light = 0.7
    scene = scenes.load(
        {
            "spacetime": {"type": "ellis_wormhole", "throat_radius": 1.0},
            "camera": {
                "type": "pinhole",
                "position": [5.0, "90 deg", "0 deg"],
                "look_at": "center",
                "fov": "90 deg",
                "width": 16,
                "height": 12,
            },
            "sky": {
                "upper": {"type": "constant", "radiance": [light] * 3},
                "lower": {"type": "constant", "radiance": [light] * 3},
            },
            "render": {"spp": 4, "max_depth": 8},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0.5, 2.5, 0.0],
                    "radius": 1.0,
                    "bsdf": {"type": "lambertian", "reflectance": [1.0, 1.0, 1.0]},
                }
            ],
        }
    )
    image = geodesic.render(scene)
    status = image.channels["status"]
    assert (status == int(Status.SURFACE)).sum() >= 8  # the sphere is in view
    assert (status == int(Status.FAR_SKY)).sum() >= 4  # and the far sky through the throat
    np.testing.assert_allclose(image.rgb, light, rtol=1e-12)


def test_rotating_shell_redshift_is_doppler_times_gravity():
    """A shell rotating rigidly (d phi / dt = Omega) about a Schwarzschild hole, seen from a
    static camera at r_c inside it looking outward: on the equatorial row (rays in the plane,
    hitting at theta = pi/2) the redshift channel is the closed form
    g = nu_cam / nu_em = [1 / sqrt(1 - 2M/r_c)] / [u^t (1 - Omega b)] for p_t = -1,
    u^t = 1 / sqrt(1 - 2M/R - Omega^2 R^2), b = p_phi the ray's conserved angular momentum
    (the camera's own constants), to 1e-6 (as for the static shell)."""
    omega = 0.02
    scene = scenes.load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [CAMERA_R, "90 deg", "0 deg"],
                "frame": "static",
                "look_at": [1.0, 0.0, 0.0],
                "fov": "100 deg",
                "width": 9,
                "height": 7,
            },
            "sky": {"type": "constant", "radiance": [0.0, 0.0, 0.0]},
            "render": {"spp": 1, "max_depth": 0},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0, 0, 0],
                    "radius": SHELL_RADIUS,
                    "flip_normals": True,
                    "frame": {"angular_velocity": omega},
                    "bsdf": {"type": "lambertian", "reflectance": [0.0] * 3},
                    "emitter": {"type": "area", "radiance": [1.0, 1.0, 1.0]},
                }
            ],
        }
    )
    image = geodesic.render(scene)
    row = 3  # the middle of 7 rows: rays in the equatorial plane
    assert np.all(image.channels["status"][row] == int(Status.SURFACE))
    xy = np.stack([np.arange(9) + 0.5, np.full(9, row + 0.5)], axis=-1)
    b, _ = scene.camera.constants(xy)
    u_t = 1 / np.sqrt(1 - 2 / SHELL_RADIUS - (omega * SHELL_RADIUS) ** 2)
    expected = (1 / np.sqrt(1 - 2 / CAMERA_R)) / (u_t * (1 - omega * np.asarray(b)))
    assert np.ptp(expected) > 0.05  # one side approaches, the other recedes
    np.testing.assert_allclose(image.channels["redshift"][row], expected, rtol=0, atol=1e-6)
