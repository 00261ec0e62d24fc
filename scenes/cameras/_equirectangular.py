"""The full-sky (equirectangular) camera of flat scenes.

The projection of the curved-space cameras (``_kerr_camera`` module docstring) in world space:
the polar angle from ``up`` runs down the image, theta_v = pi y / H (top row up, bottom row
down), the azimuth across it, psi = 2 pi x / W - pi from forward towards the right (right =
forward x up), so the image centre looks at ``look_at`` and the left and right edges behind
the camera. Rays leave ``position``; a pixel's solid angle is the band (2 pi / W)(cos theta_0 -
cos theta_1).
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from geodesic import AbstractCamera
from metrics import pytree_dataclass

from ._camera_frames import film_directions, view_basis


@pytree_dataclass
class FlatEquirectangularCamera(AbstractCamera):
    """A full-sky camera at ``position`` with ``look_at`` at the image centre and ``up`` at the
    top row (module doc). Built by the ``[camera]`` type ``equirectangular`` in flat space."""

    position: object = (0.0, 0.0, 5.0)
    look_at: object = (0.0, 0.0, 0.0)
    up: object = (0.0, 1.0, 0.0)
    width: int = 256
    height: int = 256

    def _view(self):
        position = jnp.asarray(self.position, dtype=jnp.float64)
        forward = jnp.asarray(self.look_at, dtype=jnp.float64) - position
        return view_basis(forward, jnp.asarray(self.up, dtype=jnp.float64))

    def generate_rays(self, pixel_xy):
        look, _, _ = film_directions(pixel_xy, self._view(), self.width, self.height, None)
        position = jnp.asarray(self.position, dtype=jnp.float64)
        return jnp.broadcast_to(position, look.shape), look

    def pixel_solid_angle(self, pixel_xy):
        y = pixel_xy[..., 1]
        theta_0 = jnp.clip(math.pi * (y - 0.5) / self.height, 0.0, math.pi)
        theta_1 = jnp.clip(math.pi * (y + 0.5) / self.height, 0.0, math.pi)
        return 2.0 * math.pi / self.width * (jnp.cos(theta_0) - jnp.cos(theta_1))
