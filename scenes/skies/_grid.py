"""The diagnostic celestial sphere of DNGR's figures: coloured quadrants ruled by a coordinate grid.

(O. James, E. von Tunzelmann, P. Franklin and K. S. Thorne 2015, Class. Quantum Grav. 32
065001, the "paint swatch" sphere of figs. 3 and 10.) Lines of constant theta (parallels, at
theta = k ``spacing``) and of constant phi (meridians, at phi = k 2 pi / round(2 pi /
``spacing``), so they close at the seam) of angular full width ``line_width``, over four
quadrant colours:

| quadrant | theta | phi |
|---|---|---|
| ``quadrant1`` | < 90 deg (north) | [0, 180) deg |
| ``quadrant2`` | < 90 deg | [180, 360) deg |
| ``quadrant3`` | > 90 deg (south) | [0, 180) deg |
| ``quadrant4`` | > 90 deg | [180, 360) deg |

A point is on a parallel when |theta - theta_k| < w/2, on a meridian when its tangent-plane
distance sin(theta) |phi - phi_k| < w/2 (so meridians keep their angular width and merge at
the poles).

**Beam filtering, analytic.** The footprint's filter (``_ewa``) is taken as the untruncated
Gaussian of the same covariance (its tail beyond the ellipse holds 0.4 % of the weight). Its
marginal across a family of lines is a 1-D Gaussian of standard deviation sigma_n (the
covariance's (theta, theta) element for parallels, (phi, phi) for meridians), and the covered
fraction of a periodic train of boxes (period T, width w) at offset d is

    f = sum_k [Phi((d - k T + w/2) / sigma) - Phi((d - k T - w/2) / sigma)]            (sigma < 0.3 T)
      = w/T + sum_n 2 sin(pi n w / T) cos(2 pi n d / T) exp(-2 pi^2 n^2 sigma^2 / T^2) / (pi n)

(the second, the Fourier series, for sigma >= 0.3 T; both converge to < 1e-15 with 5 lines or
8 terms). Parallels and meridians are treated as independent, c = 1 - (1 - c_theta)(1 - c_phi),
which is exact for a footprint aligned with e_theta, e_phi in the linearised tangent plane;
the quadrant weights are the same box fractions (north: theta < pi/2; first half: phi in
[0, pi) as a box train of period 2 pi). The radiance is (1 - c) x (quadrant mix) + c x
``line_color``.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jax.scipy.special import ndtr

from geodesic import AbstractSky
from metrics import pytree_dataclass

from .._registry import param, register
from ._ewa import footprint_covariance
from ._image import equirectangular_uv

_FOURIER_FROM = 0.3  # sigma / period above which the Fourier series is used
_N_FOURIER = 8
_N_LINES = 2  # direct sum over the nearest 2 * 2 + 1 boxes


def box_train_coverage(offset, sigma, period, width):
    """Fraction of a 1-D Gaussian (centre ``offset`` from a box centre, std ``sigma``) that
    lies on a periodic train of boxes (``period``, full ``width``), (*b,). Width >= period
    covers everything; sigma = 0 is the point test."""
    offset, sigma, period, width = jnp.broadcast_arrays(
        *(jnp.asarray(a, dtype=jnp.float64) for a in (offset, sigma, period, width))
    )
    full = width >= period
    period = jnp.where(full | (period <= 0.0), 1.0, period)
    width = jnp.where(full, 0.0, width)
    offset = offset - period * jnp.round(offset / period)
    fourier = sigma >= _FOURIER_FROM * period
    # direct sum (sigma small: floor it to keep the argument finite)
    sigma_d = jnp.maximum(jnp.where(fourier, 1.0, sigma), 1e-300)
    direct = jnp.zeros_like(offset)
    for k in range(-_N_LINES, _N_LINES + 1):
        centre = offset - k * period
        direct = (
            direct + ndtr((centre + 0.5 * width) / sigma_d) - ndtr((centre - 0.5 * width) / sigma_d)
        )
    series = width / period
    for n in range(1, _N_FOURIER + 1):
        series = series + (
            2.0
            / (math.pi * n)
            * jnp.sin(math.pi * n * width / period)
            * jnp.cos(2.0 * math.pi * n * offset / period)
            * jnp.exp(-2.0 * (math.pi * n * sigma / period) ** 2)
        )
    coverage = jnp.clip(jnp.where(fourier, series, direct), 0.0, 1.0)
    return jnp.where(full, 1.0, coverage)


@register("sky", "grid")
@pytree_dataclass
class GridSky(AbstractSky):
    """A coordinate grid over four coloured quadrants (module docstring), antialiased per beam.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``spacing`` | angle | 10 deg | between grid lines (meridians: 360 deg / round(360 deg / spacing)) |
    | ``line_width`` | angle | 0.5 deg | full angular width of a line |
    | ``line_color`` | rgb | (1, 1, 1) | colour of the lines |
    | ``quadrant1`` ... ``quadrant4`` | rgb | red, green, blue, yellow (0.5) | quadrant colours (table above) |

    ```toml
    [sky]
    type = "grid"
    spacing = "10 deg"
    line_width = "0.5 deg"
    line_color = [0, 0, 0]
    ```
    """

    spacing: float = param(
        math.radians(10.0), kind="angle", unit="deg", doc="angle between grid lines", min=1e-6
    )
    line_width: float = param(
        math.radians(0.5),
        kind="angle",
        unit="deg",
        doc="full angular width of a grid line",
        min=0.0,
    )
    line_color: object = param((1.0, 1.0, 1.0), kind="rgb", doc="colour of the grid lines")
    quadrant1: object = param((0.5, 0.0, 0.0), kind="rgb", doc="theta < 90, phi in [0, 180)")
    quadrant2: object = param((0.0, 0.5, 0.0), kind="rgb", doc="theta < 90, phi in [180, 360)")
    quadrant3: object = param((0.0, 0.0, 0.5), kind="rgb", doc="theta > 90, phi in [0, 180)")
    quadrant4: object = param((0.5, 0.5, 0.0), kind="rgb", doc="theta > 90, phi in [180, 360)")

    def _meridian_spacing(self):
        count = jnp.maximum(jnp.round(2.0 * math.pi / jnp.asarray(self.spacing)), 1.0)
        return 2.0 * math.pi / count

    def _shade(self, theta, phi, sigma_theta, sigma_phi):
        spacing = jnp.asarray(self.spacing, dtype=jnp.float64)
        width = jnp.asarray(self.line_width, dtype=jnp.float64)
        sin_theta = jnp.abs(jnp.sin(theta))
        c_theta = box_train_coverage(theta, sigma_theta, spacing, width)
        meridian = self._meridian_spacing()
        c_phi = box_train_coverage(sin_theta * phi, sigma_phi, sin_theta * meridian, width)
        on_line = 1.0 - (1.0 - c_theta) * (1.0 - c_phi)
        north = box_train_coverage(theta, sigma_theta, 2.0 * math.pi, math.pi)
        first = box_train_coverage(
            sin_theta * (phi - 0.5 * math.pi),
            sigma_phi,
            2.0 * math.pi * sin_theta,
            math.pi * sin_theta,
        )
        north, first = north[..., None], first[..., None]
        rank = (1,) * (north.ndim - 1) + (3,)  # explicit ranks (no implicit rank promotion)
        q = [
            jnp.reshape(jnp.broadcast_to(jnp.asarray(c, dtype=jnp.float64), (3,)), rank)
            for c in (self.quadrant1, self.quadrant2, self.quadrant3, self.quadrant4)
        ]
        base = north * (first * q[0] + (1.0 - first) * q[1]) + (1.0 - north) * (
            first * q[2] + (1.0 - first) * q[3]
        )
        line = jnp.reshape(
            jnp.broadcast_to(jnp.asarray(self.line_color, dtype=jnp.float64), (3,)), rank
        )
        return (1.0 - on_line[..., None]) * base + on_line[..., None] * line

    def incoming(self, direction):
        """Radiance (*b, 3) of the grid at unit ``direction`` (*b, 3) (point lookup)."""
        u, v = equirectangular_uv(direction)
        zero = jnp.zeros_like(u)
        return self._shade(math.pi * v, 2.0 * math.pi * u, zero, zero)

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        """Mean radiance (*b, 3) over beam footprints, integrated analytically (module
        docstring); ``magnification`` ignored (extended source). Non-finite footprints are
        treated as points; a non-finite centre as theta = phi = 0."""
        theta = jnp.asarray(theta, dtype=jnp.float64)
        phi = jnp.asarray(phi, dtype=jnp.float64)
        ok = jnp.isfinite(theta) & jnp.isfinite(phi)
        theta, phi = jnp.where(ok, theta, 0.0), jnp.where(ok, phi, 0.0)
        shape_ok = jnp.isfinite(major) & jnp.isfinite(minor) & jnp.isfinite(angle)
        covariance = footprint_covariance(
            jnp.where(shape_ok, major, 0.0),
            jnp.where(shape_ok, minor, 0.0),
            jnp.where(shape_ok, angle, 0.0),
        )
        sigma_theta = jnp.sqrt(covariance[..., 0, 0])
        sigma_phi = jnp.sqrt(covariance[..., 1, 1])
        return self._shade(theta, jnp.mod(phi, 2.0 * math.pi), sigma_theta, sigma_phi)
