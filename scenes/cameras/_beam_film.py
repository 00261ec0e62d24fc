"""The film of the beam cameras (Kerr, wormhole): its scene parameters and the exact solid
angle of a pixel, shared by both.

A pinhole film sits at unit focal distance, ``fov`` its horizontal extent; the equirectangular
film covers the whole sky, theta from 0 (top row) to pi. A pixel's beam starts as the disc
of the pixel's solid angle (docs/theory/beams.md).
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from .._registry import param


def up_param():
    return param(
        (0.0, -1.0, 0.0),
        kind="vec3",
        doc="the direction that appears up, camera legs (default north)",
    )


def projection_param():
    return param(
        "pinhole",
        kind="choice",
        choices=("pinhole", "equirectangular"),
        doc="pinhole perspective or full-sky equirectangular",
        static=True,
    )


def fov_param():
    return param(
        math.radians(60.0),
        kind="angle",
        unit="deg",
        doc="pinhole: horizontal field of view",
        min=1e-6,
        max=math.pi - 1e-6,
    )


def size_param(default: int, axis: str):
    return param(default, kind="int", doc=f"image {axis} in pixels", min=1, max=65536)


class BeamFilm:
    """Pixel geometry for a beam camera with fields ``projection``, ``fov``, ``width``,
    ``height`` and methods ``camera_direction``, ``position_up`` (a mixin: no fields)."""

    def _film_extent(self):
        """Half-width and half-height of the pinhole film at unit distance."""
        half_w = jnp.tan(0.5 * jnp.asarray(self.fov, dtype=jnp.float64))
        return half_w, half_w * (self.height / self.width)

    def pixel_solid_angle(self, pixel_xy):
        """Solid angle (sr, camera frame) of the pixel-sized cell centred on ``pixel_xy``
        (*b, 2), exact: for the pinhole the rectangle's solid angle at unit focal distance,
        sum of +-atan(X Y / sqrt(1 + X^2 + Y^2)) over its corners; for the full sky the band
        (2 pi / W)(cos theta_0 - cos theta_1), theta clipped to [0, pi]."""
        x, y = pixel_xy[..., 0], pixel_xy[..., 1]
        if self.projection == "pinhole":
            half_w, half_h = self._film_extent()
            x0 = (2.0 * (x - 0.5) / self.width - 1.0) * half_w
            x1 = (2.0 * (x + 0.5) / self.width - 1.0) * half_w
            y0 = (1.0 - 2.0 * (y + 0.5) / self.height) * half_h
            y1 = (1.0 - 2.0 * (y - 0.5) / self.height) * half_h

            def corner(u, v):
                return jnp.arctan(u * v / jnp.sqrt(1.0 + u * u + v * v))

            return corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0)
        theta_0 = jnp.clip(math.pi * (y - 0.5) / self.height, 0.0, math.pi)
        theta_1 = jnp.clip(math.pi * (y + 0.5) / self.height, 0.0, math.pi)
        return 2.0 * math.pi / self.width * (jnp.cos(theta_0) - jnp.cos(theta_1))

    def pixel_radius(self, pixel_xy):
        """Angular radius (radians) of the disc with the pixel's solid angle, sqrt(Omega / pi)."""
        return jnp.sqrt(jnp.maximum(self.pixel_solid_angle(pixel_xy), 0.0) / math.pi)

    def generate_rays(self, pixel_xy):
        """(origin, direction) for the flat-camera interface: the spatial chart position and
        the unit look direction in the camera's legs; curved-space renders use ``beams``."""
        look = self.camera_direction(pixel_xy)[0]
        return jnp.broadcast_to(self.position_up()[1:], look.shape), look
