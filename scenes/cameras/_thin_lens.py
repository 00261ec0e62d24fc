"""The thin-lens camera of flat scenes: depth of field (Cook, Porter & Carpenter 1984).

The pinhole camera (``_pinhole``) with a lens of radius ``aperture`` (scene units) centred on
the pinhole, perpendicular to the viewing direction, focused on the plane at distance
``focus_distance`` in front of it (perpendicular to the viewing direction too). The film
position (x, y) fixes the pinhole ray d(x, y) (exactly the pinhole camera's); the ray of a lens
sample leaves the lens point L = position + aperture (u right + v up), (u, v) in the unit disc,
towards the point where the pinhole ray meets the plane in focus,

    F = position + d focus_distance / (d . forward),   direction = normalize(F - L),

so every ray through one film position meets at F (the plane in focus is sharp), and a point
at distance z along the view is spread over a disc of diameter 2 aperture |z - focus_distance|
/ (z focus_distance) in film units at unit distance (the thin-lens circle of confusion; on
the film: times width / (2 tan(fov / 2)) pixels). With ``aperture = 0`` the rays are the
pinhole's, bit for bit. The two lens numbers (u1, u2) in [0, 1)^2 are mapped to the disc by
Shirley & Chiu's concentric map (area-preserving, so uniform numbers give uniform lens points).

The path tracer (``geodesic.rendering._render._run_batch``) calls :meth:`generate_lens_rays` with two
numbers of the counter RNG at dimensions ``LENS_DIMENSION``, ``LENS_DIMENSION + 1``, far above
those of the pixel jitter and the bounces, so the other random numbers of a path, and a
pinhole image, are unchanged.

??? cite
    Cook, Porter & Carpenter 1984, "Distributed ray tracing", SIGGRAPH '84 (Computer Graphics
    18(3), 137) sect. 4 "Depth of field". Shirley & Chiu 1997, "A low distortion map between
    disk and square", J. Graphics Tools 2(3), 45. Pharr, Jakob & Humphreys, PBRT 4th ed.,
    sect. 5.2.3 "The thin lens model and depth of field".
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from geodesic import AbstractCamera
from geodesic.rendering import dot, normalize
from metrics import pytree_dataclass

from ..bsdfs._sampling import square_to_concentric_disk
from ._pinhole import PinholeCamera

#: the first of the two counter-RNG dimensions of the lens sample (the pixel jitter uses 0-1,
#: bounce d the 8 from 2 + 8 d: a path would need 131071 bounces to reach this)
LENS_DIMENSION = 1 << 20


@pytree_dataclass
class ThinLensCamera(AbstractCamera):
    """A pinhole camera with a thin lens of radius ``aperture`` focused at ``focus_distance``
    (module doc); the other parameters are :class:`PinholeCamera`'s. Built by the ``[camera]``
    type ``thin_lens`` in flat space (``scenes/cameras/_camera.py``)."""

    position: object = (0.0, 0.0, 5.0)
    look_at: object = (0.0, 0.0, 0.0)
    up: object = (0.0, 1.0, 0.0)
    fov: float = math.radians(40.0)
    width: int = 256
    height: int = 256
    aperture: float = 0.0
    focus_distance: float = 1.0
    #: where the lens numbers start in the counter RNG (read by the path tracer)
    lens_dimension = LENS_DIMENSION

    def pinhole(self) -> PinholeCamera:
        """The pinhole camera at the lens centre (the rays of ``aperture = 0``)."""
        return PinholeCamera(
            position=self.position,
            look_at=self.look_at,
            up=self.up,
            fov=self.fov,
            width=self.width,
            height=self.height,
        )

    def generate_rays(self, pixel_xy):
        """The rays through the lens centre: the pinhole camera's."""
        return self.pinhole().generate_rays(pixel_xy)

    def pixel_solid_angle(self, pixel_xy):
        return self.pinhole().pixel_solid_angle(pixel_xy)

    def lens_points(self, lens_u):
        """World positions (*b, 3) on the lens of lens samples ``lens_u`` (*b, 2) in [0, 1)^2."""
        position, _, right, true_up = self.pinhole()._basis()
        disc = square_to_concentric_disk(jnp.asarray(lens_u, dtype=jnp.float64))
        radius = jnp.asarray(self.aperture, dtype=jnp.float64)
        lead = (1,) * (disc.ndim - 1) + (3,)
        return (
            position.reshape(lead)
            + radius * disc[..., 0:1] * right.reshape(lead)
            + radius * disc[..., 1:2] * true_up.reshape(lead)
        )

    def generate_lens_rays(self, pixel_xy, lens_u):
        """(origin, direction), each (*b, 3): the ray of film position ``pixel_xy`` (*b, 2)
        through the lens sample ``lens_u`` (*b, 2) (module doc); the pinhole's rays, bit for
        bit, where ``aperture`` is 0."""
        pinhole = self.pinhole()
        origin, direction = pinhole.generate_rays(pixel_xy)
        _, forward, _, _ = pinhole._basis()
        focus = jnp.asarray(self.focus_distance, dtype=jnp.float64)
        forward = forward.reshape((1,) * (direction.ndim - 1) + (3,))
        in_focus = origin + direction * (focus / dot(direction, forward))[..., None]
        lens = self.lens_points(lens_u)
        thin = jnp.asarray(self.aperture, dtype=jnp.float64) > 0.0
        return (
            jnp.where(thin, lens, origin),
            jnp.where(thin, normalize(in_focus - lens), direction),
        )
