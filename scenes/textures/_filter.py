"""The beam filter of a footprint given in uv space, carried to a texture's own coordinates.

The footprint is the ellipse E = {uv + a d0 + b d1 : a^2 + b^2 <= 1}, d0 = duv[..., 0, :] and
d1 = duv[..., 1, :] the images of its semi-axes (any two conjugate semi-diameters). The filter
is the image sky's (``scenes/skies/_ewa.py``): a Gaussian of standard deviation
``BEAM_FILTER_SIGMA`` = 0.3 in the unit-disc coordinates (a, b), cut at the ellipse, so in a
texture's coordinates (x, y) = (scale_u u, scale_v v) its covariance is
s^2 (A0 A0^T + A1 A1^T) with A_k = (scale_u d_k,u, scale_v d_k,v). The weighted mean is a
quadrature on ``_ewa``'s fixed grid in the Gaussian's eigenframe (9 points across the minor
axis, 65 along the major one, over +-3.33 sigma; 385 points inside the ellipse).

Filtered lookups run over blocks of :data:`ROWS_PER_BLOCK` rows (:func:`map_rows`), so their
temporaries stay at a few tens of MB whatever the batch (a renderer's 65536 paths would
otherwise need GB for the (n, 385, 3) samples).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from scenes.skies._ewa import _N_MAJOR, _N_MINOR, BEAM_FILTER_SIGMA, _quadrature_grid

#: rows of a filtered lookup evaluated together (the rest in sequence, by ``lax.map``)
ROWS_PER_BLOCK = 4096
#: spacing of the quadrature grid along the major / minor axis, in sigmas of that axis
GRID_STEP_MAJOR = 2.0 / BEAM_FILTER_SIGMA / (_N_MAJOR - 1)
GRID_STEP_MINOR = 2.0 / BEAM_FILTER_SIGMA / (_N_MINOR - 1)


def clean(uv, duv):
    """(uv (n, 2), duv (n, 2, 2)) as float64, non-finite uv entries set to 0 and rows of duv
    with a non-finite entry set to 0 (a point lookup)."""
    uv = jnp.asarray(uv, dtype=jnp.float64)
    duv = jnp.broadcast_to(jnp.asarray(duv, dtype=jnp.float64), uv.shape[:-1] + (2, 2))
    uv = jnp.where(jnp.isfinite(uv), uv, 0.0)
    finite = jnp.all(jnp.isfinite(duv), axis=(-2, -1))
    return uv, jnp.where(finite[..., None, None], duv, 0.0)


def gaussian_axes(duv, scale_u, scale_v):
    """The filter's Gaussian in (x, y) = (scale_u u, scale_v v): (sigma_1, sigma_2, e_x, e_y),
    each (n,): standard deviations sigma_1 >= sigma_2 >= 0 along the major axis (e_x, e_y)
    (a unit vector) and across it."""
    s = BEAM_FILTER_SIGMA
    ax, ay = s * scale_u * duv[..., 0, 0], s * scale_v * duv[..., 0, 1]
    bx, by = s * scale_u * duv[..., 1, 0], s * scale_v * duv[..., 1, 1]
    c_xx = ax * ax + bx * bx
    c_yy = ay * ay + by * by
    c_xy = ax * ay + bx * by
    half_trace = 0.5 * (c_xx + c_yy)
    radius = jnp.hypot(0.5 * (c_xx - c_yy), c_xy)
    sigma_1 = jnp.sqrt(half_trace + radius)
    sigma_2 = jnp.sqrt(jnp.maximum(half_trace - radius, 0.0))
    angle = 0.5 * jnp.arctan2(2.0 * c_xy, c_xx - c_yy)
    return sigma_1, sigma_2, jnp.cos(angle), jnp.sin(angle)


def quadrature(sigma_1, sigma_2, e_x, e_y):
    """Sample offsets (dx, dy), each (n, k), in the Gaussian's coordinates, and their weights
    (k,) (summing to 1): ``_ewa``'s grid along (e_x, e_y) and across it."""
    xi, eta, weights = (jnp.asarray(a) for a in _quadrature_grid())
    major_x, major_y = (sigma_1 * e_x)[..., None], (sigma_1 * e_y)[..., None]
    minor_x, minor_y = (-sigma_2 * e_y)[..., None], (sigma_2 * e_x)[..., None]
    xi, eta = xi[None, :], eta[None, :]
    dx = xi * major_x + eta * minor_x
    dy = xi * major_y + eta * minor_y
    return dx, dy, weights


def grid_cell_half_widths(sigma_1, sigma_2, e_x, e_y):
    """Half-widths (h_x, h_y) (n,) of the axis-aligned box around one quadrature cell (the
    parallelogram of the grid steps along and across the major axis)."""
    step_1 = GRID_STEP_MAJOR * sigma_1
    step_2 = GRID_STEP_MINOR * sigma_2
    h_x = 0.5 * (jnp.abs(step_1 * e_x) + jnp.abs(step_2 * e_y))
    h_y = 0.5 * (jnp.abs(step_1 * e_y) + jnp.abs(step_2 * e_x))
    return h_x, h_y


def map_rows(fn, *arrays, block: int = ROWS_PER_BLOCK):
    """``fn(*arrays)`` for arrays with a common leading axis n, evaluated ``block`` rows at a
    time (zero-padded to a multiple of it; the padding rows are dropped). ``fn`` must work
    row by row and return one array with that leading axis."""
    n = arrays[0].shape[0]
    if n <= block:
        return fn(*arrays)
    count = -(-n // block)
    pad = count * block - n
    blocks = tuple(
        jnp.concatenate([a, jnp.zeros((pad,) + a.shape[1:], a.dtype)]).reshape(
            (count, block) + a.shape[1:]
        )
        for a in arrays
    )
    out = jax.lax.map(lambda xs: fn(*xs), blocks)
    return out.reshape((count * block,) + out.shape[2:])[:n]
