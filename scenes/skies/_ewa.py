"""Beam footprints on the celestial sphere, and their filtered (EWA) lookup in an equirectangular
mip pyramid.

**The footprint** (the interface between the renderer and every sky's ``incoming_beam``): a
pixel's beam meets the celestial sphere in an ellipse centred on the sky point (``theta``,
``phi``) of its central ray (polar angles about +z of the chart, radians). It lives in the
tangent plane there, with orthonormal axes e_theta (toward increasing theta, "south") and e_phi
(toward increasing phi): a nearby point has tangent coordinates (x, y) = (d . e_theta,
d . e_phi) (orthographic projection of its unit vector d; to first order x = dtheta,
y = sin(theta) dphi, the coordinates of docs/theory/beams.md). ``major`` >= |``minor``| are
the ellipse's semi-axes (radians; a negative ``minor`` marks a parity-flipped image and only
its magnitude is used); ``angle`` is the direction of the major axis measured from e_theta
toward e_phi (mod pi), as DNGR's mu (A.27).

**The filter** (DNGR A.3: a truncated Gaussian across the beam): in the ellipse's own frame
(x', y'), with Q = (x'/major)^2 + (y'/minor)^2, the weight is

    w = exp(-Q / (2 s^2))  for Q <= 1,   0 outside,     s = ``BEAM_FILTER_SIGMA`` = 0.3,

i.e. a Gaussian of standard deviation 0.3 semi-axes, cut at the ellipse (3.33 sigma, where it
has fallen to 0.4 %). With DNGR's beam radius of two pixel pitches this is sigma = 0.6 pixel,
above the 0.55 pixel that keeps the grid-sum ripple of a point source below 2 % (Poisson
summation: ripple ~ 8 exp(-2 pi^2 sigma^2)). A sky's
``incoming_beam`` returns the mean radiance over the footprint weighted by w; its integral
over the tangent plane is :func:`filter_integral`.

**EWA lookup** (Greene & Heckbert 1986, "Creating raster omnimax images from multiple
perspective views using the elliptical weighted average filter", IEEE CG&A 6(6) 21; Heckbert
1989, "Fundamentals of texture mapping and image warping", MSc thesis, UC Berkeley, ch. 3):
the tangent-plane Gaussian is carried to texel space with the local Jacobian of the
equirectangular map, d(x_tex, y_tex) / d(y, x) = diag(W / (2 pi sin theta), H / pi), clamped in
anisotropy, and a mip level is chosen from its minor axis. The weighted average is evaluated
by quadrature: a fixed grid of points in the ellipse's own frame (spacing below one texel of
the chosen level and below one sigma), each a bilinear lookup, with the Gaussian weights above
(this is EWA's Gaussian applied to the bilinear reconstruction, so a footprint much smaller
than a texel reproduces bilinear lookup exactly). Levels are blended linearly in log2 of the
minor axis (trilinear), so the result is continuous as footprints grow.

* Seams: the texel column wraps in phi. Poles: a sample point past a pole (theta < 0 or
  > pi in the linearised map) is reflected across it (theta -> -theta, phi -> phi + pi), and
  sin(theta) in the Jacobian is floored at its value half a texel row from the pole.
* Anisotropy: texel-space ellipses more elongated than ``MAX_ANISOTROPY`` = 8 have their minor
  axis widened to major / 8 (pbrt's clamp; extra blur across the major axis, never aliasing).
  Near the poles the equirectangular map itself is that anisotropic (a round footprint covers
  1 / sin(theta) times more columns than rows), so there the clamp blurs footprints in theta;
  it is what bounds the cost.
* Levels: ``build_mip_pyramid`` halves both dimensions by 2x2 box averages while both are even
  and at least 2; the level is chosen so the texel-space minor standard deviation is in
  [0.5, 1) texels (the minor axis of the cut ellipse, 2 x 3.33 sigma, then spans 3-7 texels),
  clamped to the coarsest level.

Cost: ``_N_MINOR`` x ``_N_MAJOR`` = 9 x 65 bilinear samples on each of two levels per beam.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass, static_field

#: Standard deviation of the beam filter, in units of the ellipse's semi-axes (see above).
BEAM_FILTER_SIGMA = 0.3
#: Largest texel-space axis ratio of an EWA footprint (the minor axis is widened beyond it).
MAX_ANISOTROPY = 8.0
#: Quadrature points across the minor / along the major axis, over +-1/s sigma (3.33 sigma):
#: spacing 0.83 sigma_minor (< 1 texel at the chosen level), and for the widest allowed
#: ellipse the same along the major axis.
_N_MINOR = 9
_N_MAJOR = (_N_MINOR - 1) * int(MAX_ANISOTROPY) + 1


def filter_integral(major, minor, sigma: float = BEAM_FILTER_SIGMA):
    """Integral of the truncated Gaussian filter over the tangent plane (sr), (*b,).

    In the ellipse's unit-disc coordinates the weight is exp(-r^2 / (2 s^2)) on r <= 1, whose
    integral is 2 pi s^2 (1 - exp(-1 / (2 s^2))); the ellipse maps the unit disc with
    Jacobian major |minor|.
    """
    disc = 2.0 * math.pi * sigma**2 * (1.0 - math.exp(-0.5 / sigma**2))
    return disc * jnp.abs(major) * jnp.abs(minor)


def direction_from_angles(theta, phi):
    """Unit vectors (*b, 3) of polar angles (theta, phi) (*b,) about +z."""
    sin_theta = jnp.sin(theta)
    return jnp.stack([sin_theta * jnp.cos(phi), sin_theta * jnp.sin(phi), jnp.cos(theta)], axis=-1)


def tangent_basis(theta, phi):
    """(e_theta, e_phi), each (*b, 3): the orthonormal tangent axes of the footprint frame.

    At the poles (sin theta = 0) these are still orthonormal: the limits along the meridian
    ``phi`` (the footprint's angle is then measured from that meridian's e_theta).
    """
    cos_theta, sin_theta = jnp.cos(theta), jnp.sin(theta)
    cos_phi, sin_phi = jnp.cos(phi), jnp.sin(phi)
    e_theta = jnp.stack([cos_theta * cos_phi, cos_theta * sin_phi, -sin_theta], axis=-1)
    e_phi = jnp.stack([-sin_phi, cos_phi, jnp.zeros_like(phi)], axis=-1)
    return e_theta, e_phi


def footprint_from_jacobian(jacobian, radius):
    """The footprint (major, minor, angle) of a beam from its linear map, (*b,) each.

    ``jacobian`` (*b, 2, 2) maps camera-plane offsets (radians) to tangent-plane offsets
    (x along e_theta, y along e_phi) on the sky; the beam is the image of the camera-side disc
    of radius ``radius`` (radians; DNGR: two pixel pitches). With the SVD J = U diag(s1, s2)
    V^T: major = radius s1, minor = radius s2 sign(det J), angle = atan2(U_10, U_00) mod pi
    (the Jacobian route of docs/theory/beams.md). The magnification of this beam is
    1 / |det J| = radius^2 / (major |minor|).
    """
    jacobian = jnp.asarray(jacobian, dtype=jnp.float64)
    a, b = jacobian[..., 0, 0], jacobian[..., 0, 1]
    c, d = jacobian[..., 1, 0], jacobian[..., 1, 1]
    # closed-form 2x2 SVD: singular values from the conformal and anticonformal parts
    e, f = 0.5 * (a + d), 0.5 * (a - d)
    g, h = 0.5 * (c + b), 0.5 * (c - b)
    q, r = jnp.hypot(e, h), jnp.hypot(f, g)
    s1, s2 = q + r, q - r  # s2 < 0 exactly when det J < 0
    angle = 0.5 * (jnp.arctan2(g, f) + jnp.arctan2(h, e))  # the left rotation's angle
    return radius * s1, radius * s2, jnp.mod(angle, math.pi)


def footprint_covariance(major, minor, angle, sigma: float = BEAM_FILTER_SIGMA):
    """The filter's tangent-plane covariance (*b, 2, 2), components (theta, phi)."""
    cos_a, sin_a = jnp.cos(angle), jnp.sin(angle)
    var_major = (sigma * major) ** 2
    var_minor = (sigma * minor) ** 2
    c_tt = var_major * cos_a**2 + var_minor * sin_a**2
    c_pp = var_major * sin_a**2 + var_minor * cos_a**2
    c_tp = (var_major - var_minor) * cos_a * sin_a
    return jnp.stack([jnp.stack([c_tt, c_tp], axis=-1), jnp.stack([c_tp, c_pp], axis=-1)], axis=-2)


@pytree_dataclass
class MipPyramid:
    """Mip levels of an equirectangular image packed in one array (dynamic level per lookup).

    ``texels`` (sum_l H_l W_l, C): level l's rows one after another from ``offsets[l]``.
    """

    texels: object
    offsets: object
    widths: object
    heights: object
    n_levels: int = static_field(default=1)


def build_mip_pyramid(image) -> MipPyramid:
    """2x2 box-filtered levels of ``image`` (H, W, C), while both sides are even and >= 2.

    Each coarser texel is the mean of the four it covers, so every level keeps the image's mean
    exactly (in texel measure). Built with numpy, once, when the sky is made.
    """
    level = np.asarray(image)
    dtype = level.dtype if np.issubdtype(level.dtype, np.floating) else np.float64
    level = level.astype(dtype)
    levels = [level]
    while level.shape[0] % 2 == 0 and level.shape[1] % 2 == 0 and min(level.shape[:2]) >= 2:
        level = 0.25 * (
            level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2]
        )
        levels.append(level.astype(dtype))
    sizes = [lv.shape[0] * lv.shape[1] for lv in levels]
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    flat = np.concatenate([lv.reshape(-1, lv.shape[2]) for lv in levels], axis=0)
    return MipPyramid(
        texels=jnp.asarray(flat),
        offsets=jnp.asarray(offsets),
        widths=jnp.asarray([lv.shape[1] for lv in levels], dtype=jnp.int64),
        heights=jnp.asarray([lv.shape[0] for lv in levels], dtype=jnp.int64),
        n_levels=len(levels),
    )


def _bilinear_at(pyramid: MipPyramid, level, x, y):
    """Bilinear lookup at texel coordinates (x, y) (centres at integers) of ``level``.

    ``level`` (*b,) broadcasts against x, y (*b, k). Wraps in x; reflects across the poles
    (y < -1/2 or y > H - 1/2: y -> mirrored, x -> x + W/2), then clamps the last half texel.
    """
    width = pyramid.widths[level].astype(jnp.float64)
    height = pyramid.heights[level].astype(jnp.float64)
    past_north = y < -0.5
    past_south = y > height - 0.5
    y = jnp.where(past_north, -1.0 - y, jnp.where(past_south, 2.0 * height - 1.0 - y, y))
    x = jnp.where(past_north | past_south, x + 0.5 * width, x)
    y = jnp.clip(y, -0.5, height - 0.5)  # a footprint reaching past both poles
    x0, y0 = jnp.floor(x), jnp.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    w_int = pyramid.widths[level]
    h_int = pyramid.heights[level]
    i0 = jnp.mod(x0.astype(jnp.int64), w_int)
    i1 = jnp.mod(i0 + 1, w_int)
    j0 = jnp.clip(y0.astype(jnp.int64), 0, h_int - 1)
    j1 = jnp.clip(y0.astype(jnp.int64) + 1, 0, h_int - 1)
    base = pyramid.offsets[level]
    texels = pyramid.texels

    def fetch(j, i):
        return texels[base + j * w_int + i].astype(jnp.float64)

    top = (1.0 - fx) * fetch(j0, i0) + fx * fetch(j0, i1)
    bottom = (1.0 - fx) * fetch(j1, i0) + fx * fetch(j1, i1)
    return (1.0 - fy) * top + fy * bottom


def _quadrature_grid():
    """Normalised sample offsets (xi along major, eta along minor) in sigmas, and weights."""
    extent = 1.0 / BEAM_FILTER_SIGMA
    xi = np.linspace(-extent, extent, _N_MAJOR)
    eta = np.linspace(-extent, extent, _N_MINOR)
    xi, eta = np.meshgrid(xi, eta, indexing="ij")
    xi, eta = xi.reshape(-1), eta.reshape(-1)
    weight = np.exp(-0.5 * (xi**2 + eta**2)) * (xi**2 + eta**2 <= extent**2 * (1 + 1e-12))
    keep = weight > 0
    return xi[keep], eta[keep], weight[keep] / weight[keep].sum()


@jax.jit
def ewa_lookup(pyramid: MipPyramid, theta, phi, major, minor, angle):
    """Filtered radiance (*b, C) of the equirectangular pyramid over beam footprints (*b,).

    See the module docstring for the filter, the texel-space Jacobian, the anisotropy clamp,
    the level choice and the pole and seam handling. Non-finite footprints give the bilinear
    value at the centre (a zero-size footprint); a non-finite centre gives the texel at
    theta = phi = 0 (finite, never NaN).
    """
    theta = jnp.asarray(theta, dtype=jnp.float64)
    phi = jnp.asarray(phi, dtype=jnp.float64)
    centre_ok = jnp.isfinite(theta) & jnp.isfinite(phi)
    theta = jnp.where(centre_ok, theta, 0.0)
    phi = jnp.where(centre_ok, phi, 0.0)
    shape_ok = jnp.isfinite(major) & jnp.isfinite(minor) & jnp.isfinite(angle)
    major = jnp.where(shape_ok, jnp.abs(major), 0.0)
    minor = jnp.where(shape_ok, jnp.abs(minor), 0.0)
    angle = jnp.where(shape_ok, angle, 0.0)

    width0 = pyramid.widths[0].astype(jnp.float64)
    height0 = pyramid.heights[0].astype(jnp.float64)
    # sin(theta) floored at its value half a texel row from the pole
    sin_theta = jnp.maximum(jnp.abs(jnp.sin(theta)), jnp.sin(0.5 * math.pi / height0))
    # texel-space (x = column, y = row) axes of the footprint's Gaussian at level 0
    scale_x = width0 / (2.0 * math.pi * sin_theta)  # texels per radian along e_phi
    scale_y = height0 / math.pi  # texels per radian along e_theta
    cos_a, sin_a = jnp.cos(angle), jnp.sin(angle)
    s = BEAM_FILTER_SIGMA
    # columns of A: the major and minor sigma vectors in texel space
    major_x, major_y = s * major * sin_a * scale_x, s * major * cos_a * scale_y
    minor_x, minor_y = -s * minor * cos_a * scale_x, s * minor * sin_a * scale_y
    # covariance C = A A^T and its eigen-decomposition (closed form, 2x2 symmetric)
    c_xx = major_x**2 + minor_x**2
    c_yy = major_y**2 + minor_y**2
    c_xy = major_x * major_y + minor_x * minor_y
    half_trace = 0.5 * (c_xx + c_yy)
    radius = jnp.hypot(0.5 * (c_xx - c_yy), c_xy)
    var_1 = half_trace + radius
    var_2 = jnp.maximum(half_trace - radius, 0.0)
    axis_angle = 0.5 * jnp.arctan2(2.0 * c_xy, c_xx - c_yy)  # direction of the major axis
    sigma_1 = jnp.sqrt(var_1)
    sigma_2 = jnp.maximum(jnp.sqrt(var_2), sigma_1 / MAX_ANISOTROPY)
    # level: sigma_2 / 2^level in [0.5, 1) texels; blend floor and floor + 1
    level_f = jnp.log2(jnp.maximum(sigma_2, 1e-30) / 0.5)
    level_f = jnp.clip(level_f, 0.0, float(pyramid.n_levels - 1))
    level_lo = jnp.floor(level_f).astype(jnp.int64)
    level_hi = jnp.minimum(level_lo + 1, pyramid.n_levels - 1)
    blend = (level_f - level_lo)[..., None]

    xi, eta, weights = (jnp.asarray(a) for a in _quadrature_grid())
    u1x, u1y = jnp.cos(axis_angle), jnp.sin(axis_angle)
    # sample offsets in level-0 texels (*b, k)
    dx = xi[None, :] * (sigma_1 * u1x)[..., None] - eta[None, :] * (sigma_2 * u1y)[..., None]
    dy = xi[None, :] * (sigma_1 * u1y)[..., None] + eta[None, :] * (sigma_2 * u1x)[..., None]
    x_centre = phi / (2.0 * math.pi) * width0  # in level-0 texel edges from the left
    y_centre = theta / math.pi * height0

    def at_level(level):
        factor = jnp.exp2(-level.astype(jnp.float64))[..., None]
        x = (x_centre[..., None] + dx) * factor - 0.5
        y = (y_centre[..., None] + dy) * factor - 0.5
        samples = _bilinear_at(pyramid, level[..., None], x, y)  # (*b, k, C)
        return jnp.einsum("...kc,k->...c", samples, weights)

    return (1.0 - blend) * at_level(level_lo) + blend * at_level(level_hi)


def beam_radiance(sky, theta, phi, major, minor, angle, magnification=None):
    """``sky.incoming_beam(...)`` (*b, 3): the beam-filtered radiance of any sky."""
    return sky.incoming_beam(theta, phi, major, minor, angle, magnification)
