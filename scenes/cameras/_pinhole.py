"""The pinhole perspective camera of flat scenes."""

from __future__ import annotations

import math

import jax.numpy as jnp

from geodesic import AbstractCamera
from geodesic.rendering import cross, normalize
from metrics import pytree_dataclass

from .._registry import param


@pytree_dataclass
class PinholeCamera(AbstractCamera):
    """A pinhole camera at ``position`` looking at the point ``look_at`` with ``up`` roughly up.

    The image's x axis runs to the camera's right (forward x up), y down; ``fov`` is the
    horizontal full field of view. Pixel (i, j) covers film positions [i, i+1] x [j, j+1].
    Rays leave the pinhole itself (no near clip), directions are unit vectors in world space.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | position | vec3 | (0, 0, 5) | the pinhole, world units |
    | look_at | vec3 | (0, 0, 0) | the point at the image centre |
    | up | vec3 | (0, 1, 0) | the world direction that appears up |
    | fov | angle (deg) | 40 deg | horizontal field of view, 0 < fov < 180 deg |
    | width, height | int | 256 | image size in pixels |

    Built by the ``[camera]`` type ``pinhole`` in flat space (``scenes/cameras/_camera.py``)::

        [camera]
        type = "pinhole"
        position = [0, 0, 3.9]
        look_at = [0, 0, 0]
        fov = "39.3077 deg"
    """

    position: object = param((0.0, 0.0, 5.0), kind="vec3", doc="the pinhole (world units)")
    look_at: object = param((0.0, 0.0, 0.0), kind="vec3", doc="the point seen at the image centre")
    up: object = param((0.0, 1.0, 0.0), kind="vec3", doc="the world direction that appears up")
    fov: float = param(
        math.radians(40.0),
        kind="angle",
        unit="deg",
        doc="horizontal field of view",
        min=1e-6,
        max=math.pi - 1e-6,
    )
    width: int = param(256, kind="int", doc="image width in pixels", min=1, max=65536)
    height: int = param(256, kind="int", doc="image height in pixels", min=1, max=65536)

    def _basis(self):
        position = jnp.asarray(self.position, dtype=jnp.float64)
        forward = normalize(jnp.asarray(self.look_at, dtype=jnp.float64) - position)
        right = normalize(cross(forward, jnp.asarray(self.up, dtype=jnp.float64)))
        true_up = cross(right, forward)
        return position, forward, right, true_up

    def _film_extent(self):
        """Half-width and half-height of the film at unit distance."""
        half_w = jnp.tan(0.5 * jnp.asarray(self.fov, dtype=jnp.float64))
        return half_w, half_w * (self.height / self.width)

    def generate_rays(self, pixel_xy):
        position, forward, right, true_up = self._basis()
        half_w, half_h = self._film_extent()
        ndc_x = 2.0 * pixel_xy[..., 0] / self.width - 1.0
        ndc_y = 1.0 - 2.0 * pixel_xy[..., 1] / self.height
        direction = normalize(
            forward[None, :]
            + (ndc_x * half_w)[..., None] * right[None, :]
            + (ndc_y * half_h)[..., None] * true_up[None, :]
        )
        origin = jnp.broadcast_to(position, direction.shape)
        return origin, direction

    def pixel_solid_angle(self, pixel_xy):
        half_w, half_h = self._film_extent()
        ndc_x = 2.0 * pixel_xy[..., 0] / self.width - 1.0
        ndc_y = 1.0 - 2.0 * pixel_xy[..., 1] / self.height
        x, y = ndc_x * half_w, ndc_y * half_h
        pixel_area = (2.0 * half_w / self.width) * (2.0 * half_h / self.height)
        # solid angle of a small film patch at unit focal distance: dA cos^3(theta)
        return pixel_area / (1.0 + x * x + y * y) ** 1.5
