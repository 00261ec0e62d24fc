"""Spectral transport through curved space: a reflected blackbody seen through a shift.

A static camera at r_c = 12 M looks at a static Lambertian sphere of radius R = 4 M centred on
a Schwarzschild hole, lit by a constant sky glowing as a blackbody at T (the frame of static
observers at infinity). R > 3 M, so every ray leaving the sphere's surface outward escapes:
one scattering (max_depth 1) sees the whole sky. Closed forms (G = c = M = 1):

* sky pixels: the camera's static frame sees the sky blueshifted by g = 1 / sqrt(1 - 2/r_c),
  I_lambda(lambda) = g^5 I_lambda,sky(g lambda), which for a blackbody is B_lambda(lambda; g T);
* sphere pixels: the sky reaches the surface shifted by g1 = 1 / sqrt(1 - 2/R), is reflected
  by rho at the surface's wavelength, and reaches the camera shifted by g2 = sqrt(1 - 2/R) /
  sqrt(1 - 2/r_c): I_lambda(lambda) = rho(g2 lambda) B_lambda(lambda; g1 g2 T), g1 g2 = g
  (a Lambertian under uniform light reflects rho times it).

With spp = 1 each pixel is one path at its pixel's hero wavelengths (``path_wavelengths``,
the renderer's own draw), so the expected RGB of every pixel is the film of those spectra at
those wavelengths, computed here from Planck's law at g T (not the renderer's g^5 B(g lambda,
T)) and the sigmoid at g2 lambda. Tolerance 1e-5 relative: the shifts are exact to ~1e-6
(the hit radius is located to the integrator's tolerance, as the RGB shell test of
test_curved_surfaces.py states), and B and rho vary by O(1) relative per unit relative g.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

import geodesic
import scenes
from geodesic import Status
from geodesic.rendering._spectral import film_rgb
from geodesic.rendering._spectral_paths import path_wavelengths
from scenes._spectrum import (
    blackbody_luminance,
    planck,
    reflectance_coefficients,
    sigmoid_polynomial,
)

CAMERA_R, SPHERE_R, TEMPERATURE = 12.0, 4.0, 6000.0
REFLECTANCE = (0.2, 0.5, 0.8)
WIDTH, HEIGHT = 16, 12
FOV = "60 deg"


def _scene(color, speed=0.0):
    return scenes.load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [CAMERA_R, "90 deg", "0 deg"],
                "look_at": "center",
                "fov": FOV,
                "width": WIDTH,
                "height": HEIGHT,
                # at a = 0 the ZAMO is the static observer; a boost relative to it,
                # toward the hole: along the view axis (-r-hat of the frame)
                **(
                    {"frame": "static"}
                    if speed == 0
                    else {"frame": "zamo", "speed": speed, "direction": [-1, 0, 0]}
                ),
            },
            "sky": {
                "type": "constant",
                "radiance": {"type": "blackbody", "temperature": TEMPERATURE},
            },
            "render": {"spp": 1, "max_depth": 1, "color": color},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0, 0, 0],
                    "radius": SPHERE_R,
                    "bsdf": {"type": "lambertian", "reflectance": list(REFLECTANCE)},
                }
            ],
        }
    )


@pytest.fixture(scope="module")
def spectral_image():
    return geodesic.render(_scene("spectral"))


def _expected(wavelengths, reflectance_shift, doppler=1.0):
    """Film RGB (n, 3) of rho(g2 lambda) B(lambda; g T) / Y(T) at per-pixel wavelengths;
    ``doppler`` (n,) multiplies both shifts (a moving camera's factor)."""
    doppler = np.asarray(doppler, dtype=np.float64)
    doppler = doppler[:, None] if doppler.ndim else doppler  # per pixel, over wavelengths
    g = doppler / np.sqrt(1.0 - 2.0 / CAMERA_R)
    lam = jnp.asarray(wavelengths)
    spectrum = planck(lam, g * TEMPERATURE) / blackbody_luminance(TEMPERATURE)
    if reflectance_shift is not None:
        spectrum = spectrum * sigmoid_polynomial(
            reflectance_coefficients(REFLECTANCE), reflectance_shift * doppler * lam
        )
    return np.asarray(film_rgb(lam, spectrum))


def test_reflected_blackbody_has_the_colour_of_the_shifted_spectrum(spectral_image):
    status = spectral_image.channels["status"].ravel()
    sphere = np.flatnonzero(status == int(Status.SURFACE))
    sky = np.flatnonzero(status == int(Status.SKY))
    assert sphere.size > 50 and sky.size > 20
    wavelengths = path_wavelengths(0, np.arange(WIDTH * HEIGHT), 0, 4)
    rgb = spectral_image.rgb.reshape(-1, 3)
    g2 = np.sqrt(1.0 - 2.0 / SPHERE_R) / np.sqrt(1.0 - 2.0 / CAMERA_R)
    np.testing.assert_allclose(
        spectral_image.channels["redshift"].ravel()[sphere], g2, rtol=0, atol=1e-6
    )
    np.testing.assert_allclose(
        rgb[sphere], _expected(wavelengths[sphere], g2), rtol=1e-5, atol=1e-9
    )
    np.testing.assert_allclose(rgb[sky], _expected(wavelengths[sky], None), rtol=1e-5, atol=1e-9)
    # not the unshifted reflectance: rho(lambda) instead of rho(g2 lambda) is far off
    unshifted = _expected(wavelengths[sphere], 1.0)
    assert (
        np.median(np.abs(rgb[sphere] - unshifted) / np.abs(unshifted).max(axis=1, keepdims=True))
        > 0.05
    )


def test_emitting_shell_is_the_blackbody_at_g_t():
    """The emission branch: a static camera at r = 5 M inside a shell of radius 8 M that
    glows as a blackbody at T (luminance 2 at rest, normals inward) sees on every shell pixel
    g^5 B(g lambda; T) = B(lambda; g T), g = sqrt(1 - 2/8) / sqrt(1 - 2/5) (blueshift: light
    falls inward), at each pixel's own hero wavelengths: to 1e-5 relative (as above)."""
    shell_r, camera_r, temperature = 8.0, 5.0, 4000.0
    scene = scenes.load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [camera_r, "90 deg", "0 deg"],
                "frame": "static",
                "look_at": "center",
                "fov": "120 deg",
                "width": 12,
                "height": 8,
            },
            "sky": {"type": "constant", "radiance": 0.0},
            "render": {"spp": 1, "max_depth": 0, "color": "spectral"},
            "shapes": [
                {
                    "type": "sphere",
                    "center": [0, 0, 0],
                    "radius": shell_r,
                    "flip_normals": True,
                    "bsdf": {"type": "lambertian", "reflectance": 0.0},
                    "emitter": {"type": "blackbody", "temperature": temperature, "scale": 2.0},
                }
            ],
        }
    )
    image = geodesic.render(scene)
    shell = np.flatnonzero(image.channels["status"].ravel() == int(Status.SURFACE))
    assert shell.size > 20
    g = np.sqrt(1 - 2 / shell_r) / np.sqrt(1 - 2 / camera_r)
    lam = jnp.asarray(path_wavelengths(0, np.arange(12 * 8), 0, 4)[shell])
    expected = np.asarray(
        film_rgb(lam, 2.0 * planck(lam, g * temperature) / blackbody_luminance(temperature))
    )
    np.testing.assert_allclose(image.rgb.reshape(-1, 3)[shell], expected, rtol=1e-5, atol=1e-12)
    # the horizon adds nothing
    horizon = image.channels["status"].ravel() == int(Status.HORIZON)
    assert horizon.sum() > 5 and np.all(image.rgb.reshape(-1, 3)[horizon] == 0)


def test_reflected_blackbody_through_a_doppler_shift():
    """The same sphere and sky seen by a camera boosted toward the hole at v = 0.5 relative to
    the static frame: every photon the static observer there measures at nu_s reaches the
    moving camera at nu_s D, D = 1 / (gamma (1 - v cos theta')), theta' the angle between the
    pixel's view direction and the velocity in the camera's frame (the pinhole's
    cos theta' = 1 / sqrt(1 + X^2 + Y^2), X = (2x/W - 1) tan(fov/2), Y = (1 - 2y/H)
    tan(fov/2) H/W, the boost along the view axis). So the sphere's shift is g2 D per pixel
    (to 1e-6, as above) and its colour rho(g2 D lambda) B(lambda; g D T), the sky's
    B(lambda; g D T): to 1e-5 relative (as above), at shifts D from 1.48 to 1.73 (the
    sphere looks smaller than from the static camera: aberration)."""
    speed = 0.5
    image = geodesic.render(_scene("spectral", speed=speed))
    status = image.channels["status"].ravel()
    sphere = np.flatnonzero(status == int(Status.SURFACE))
    sky = np.flatnonzero(status == int(Status.SKY))
    assert sphere.size > 30 and sky.size > 20
    tan_half = np.tan(np.radians(float(FOV.split()[0])) / 2)
    x = (np.arange(WIDTH) + 0.5)[None, :]
    y = (np.arange(HEIGHT) + 0.5)[:, None]
    big_x = (2 * x / WIDTH - 1) * tan_half
    big_y = (1 - 2 * y / HEIGHT) * tan_half * HEIGHT / WIDTH
    cos_view = (1 / np.sqrt(1 + big_x**2 + big_y**2)).ravel()
    doppler = 1 / (np.sqrt(1 / (1 - speed**2)) * (1 - speed * cos_view))
    g2 = np.sqrt(1.0 - 2.0 / SPHERE_R) / np.sqrt(1.0 - 2.0 / CAMERA_R)
    np.testing.assert_allclose(
        image.channels["redshift"].ravel()[sphere], g2 * doppler[sphere], rtol=0, atol=1e-6
    )
    wavelengths = path_wavelengths(0, np.arange(WIDTH * HEIGHT), 0, 4)
    rgb = image.rgb.reshape(-1, 3)
    np.testing.assert_allclose(
        rgb[sphere], _expected(wavelengths[sphere], g2, doppler[sphere]), rtol=1e-5, atol=1e-9
    )
    np.testing.assert_allclose(
        rgb[sky], _expected(wavelengths[sky], None, doppler[sky]), rtol=1e-5, atol=1e-9
    )
