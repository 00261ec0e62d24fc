"""The pinhole camera against closed forms of its geometry."""

import math

import jax.numpy as jnp
import numpy as np

from scenes.cameras import PinholeCamera


def _camera(width=64, height=48, fov_deg=60.0):
    return PinholeCamera(
        position=(1.0, 2.0, 3.0),
        look_at=(1.0, 2.0, 0.0),
        up=(0.0, 1.0, 0.0),
        fov=math.radians(fov_deg),
        width=width,
        height=height,
    )


def test_centre_and_edges():
    cam = _camera()
    xy = jnp.asarray([[32.0, 24.0], [64.0, 24.0], [0.0, 24.0], [32.0, 0.0]])
    origin, direction = cam.generate_rays(xy)
    np.testing.assert_allclose(origin, np.tile([1.0, 2.0, 3.0], (4, 1)))
    np.testing.assert_allclose(direction[0], [0, 0, -1], atol=1e-15)
    # the right edge of the film is at half the horizontal fov to the right (+x here)
    half = math.radians(30.0)
    np.testing.assert_allclose(direction[1], [math.sin(half), 0, -math.cos(half)], atol=1e-15)
    np.testing.assert_allclose(direction[2], [-math.sin(half), 0, -math.cos(half)], atol=1e-15)
    # the top edge: vertical half-extent tan(half) * height / width, up is +y
    top = math.atan(math.tan(half) * 48 / 64)
    np.testing.assert_allclose(direction[3], [0, math.sin(top), -math.cos(top)], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(direction, axis=-1), 1.0, atol=1e-15)


def test_pixel_solid_angles_sum_to_the_film():
    cam = _camera(width=80, height=60)
    ys, xs = np.mgrid[0:60, 0:80]
    centres = jnp.asarray(np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=-1))
    total = float(jnp.sum(cam.pixel_solid_angle(centres)))
    a = math.radians(30.0)
    b = math.atan(math.tan(a) * 60 / 80)
    # solid angle of a rectangular pyramid with half-angles a, b: 4 arcsin(sin a sin b)
    exact = 4.0 * math.asin(math.sin(a) * math.sin(b))
    # midpoint rule over 4800 pixels: error O(1/N^2) ~ 1e-5 relative
    assert abs(total / exact - 1.0) < 1e-4
