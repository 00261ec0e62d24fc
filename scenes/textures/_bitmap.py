"""An image texture: a PNG, JPEG or OpenEXR file on the unit square of uv."""

from __future__ import annotations

import os
from typing import final

import jax
import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass
from scenes._registry import param
from scenes.skies._ewa import MAX_ANISOTROPY, MipPyramid, build_mip_pyramid
from scenes.skies._image_io import load_environment_image

from ._base import AbstractTexture, texture_type
from ._filter import clean, gaussian_axes, map_rows, quadrature


def _bilinear(pyramid: MipPyramid, level, x, y):
    """Bilinear lookup (..., C) at texel coordinates (x, y) (texel centres at integers) of
    mip ``level`` (broadcasting against x, y): wraps in x, clamps in y (the first and last
    rows continue past the image's top and bottom edges)."""
    w_int = pyramid.widths[level]
    h_int = pyramid.heights[level]
    x0, y0 = jnp.floor(x), jnp.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    i0 = jnp.mod(x0.astype(jnp.int64), w_int)
    i1 = jnp.mod(i0 + 1, w_int)
    j0 = jnp.clip(y0.astype(jnp.int64), 0, h_int - 1)
    j1 = jnp.clip(y0.astype(jnp.int64) + 1, 0, h_int - 1)
    base = pyramid.offsets[level]

    def fetch(j, i):
        return pyramid.texels[base + j * w_int + i].astype(jnp.float64)

    top = (1.0 - fx) * fetch(j0, i0) + fx * fetch(j0, i1)
    bottom = (1.0 - fx) * fetch(j1, i0) + fx * fetch(j1, i1)
    return (1.0 - fy) * top + fy * bottom


@jax.jit
def _point_lookup(pyramid: MipPyramid, uv):
    width = pyramid.widths[0].astype(jnp.float64)
    height = pyramid.heights[0].astype(jnp.float64)
    return _bilinear(pyramid, 0, uv[..., 0] * width - 0.5, uv[..., 1] * height - 0.5)


@jax.jit
def _ewa_lookup(pyramid: MipPyramid, uv, duv):
    """EWA over the footprints (the module docstring of ``_filter``) in the mip pyramid."""
    width = pyramid.widths[0].astype(jnp.float64)
    height = pyramid.heights[0].astype(jnp.float64)
    # the Gaussian in level-0 texels
    sigma_1, sigma_2, e_x, e_y = gaussian_axes(duv, width, height)
    sigma_2 = jnp.maximum(sigma_2, sigma_1 / MAX_ANISOTROPY)  # pbrt's anisotropy clamp
    # level: sigma_2 / 2^level in [0.5, 1) texels (a quadrature step below one texel of it),
    # blending floor and floor + 1 (trilinear); level 0 for footprints below half a texel
    level_f = jnp.log2(jnp.maximum(sigma_2, 1e-30) / 0.5)
    level_f = jnp.clip(level_f, 0.0, float(pyramid.n_levels - 1))
    level_lo = jnp.floor(level_f).astype(jnp.int64)
    level_hi = jnp.minimum(level_lo + 1, pyramid.n_levels - 1)
    blend = (level_f - level_lo)[..., None]
    dx, dy, weights = quadrature(sigma_1, sigma_2, e_x, e_y)
    x_centre = (uv[..., 0] * width)[..., None] + dx  # level-0 texel units from the left edge
    y_centre = (uv[..., 1] * height)[..., None] + dy

    def at_level(level):
        factor = jnp.exp2(-level.astype(jnp.float64))[..., None]
        samples = _bilinear(
            pyramid, level[..., None], x_centre * factor - 0.5, y_centre * factor - 0.5
        )  # (n, k, C)
        return jnp.einsum("...kc,k->...c", samples, weights)

    return (1.0 - blend) * at_level(level_lo) + blend * at_level(level_hi)


@texture_type("bitmap")
@pytree_dataclass
@final
class Bitmap(AbstractTexture):
    """An image on the unit square of uv: OpenEXR (linear), or PNG / JPEG (8-bit sRGB,
    decoded to linear with the exact curve), read by the image sky's reader
    (``scenes/skies/_image_io.py``), times ``scale``.

    | key | kind | default | meaning |
    |---|---|---|---|
    | ``file`` | path | required | the image, relative to the scene file |
    | ``scale`` | float >= 0 | 1 | multiplies the texels |

    ```toml
    reflectance = { type = "bitmap", file = "textures/ocean.png", scale = 1.0 }
    ```

    **Orientation**: uv (0, 0) is the image's top-left corner, u runs to the right and v
    **down** (row 0 at v = 0). Texel (i, j) (column i, row j, width W, height H) covers u in
    [i/W, (i+1)/W] and v in [j/H, (j+1)/H]; a point lookup at its centre returns it exactly,
    and is bilinear between centres, wrapping in u (columns W - 1 and 0 are neighbours) and
    clamped in v (the top and bottom rows continue beyond the edges). On a sphere the top row
    is the +z pole and u = 0 the meridian through +x (the image sky's layout, seen from
    outside): an equirectangular world map wraps it north up.

    **Filtered lookups** (``duv`` != 0): EWA (Greene & Heckbert 1986) with the beam filter's
    Gaussian carried to texel space, in a 2x2-box mip pyramid, blended between the two levels
    around sigma_minor in [0.5, 1) texels (trilinear), texel-space anisotropy clamped to 8,
    as the image sky does (``scenes/skies/_ewa.py``); each quadrature point is a bilinear
    lookup, so the filter is never narrower than the bilinear reconstruction (one texel),
    and a footprint much smaller than a texel gives the bilinear value. A footprint covering
    the whole image gives its mean. Images with an odd side have a single level (large
    footprints then alias).

    Built by ``from_params(file, scale)`` or :meth:`from_array`; the texels live only in the
    mip pyramid (float32, level 0 = the image), the ``pyramid`` leaf.
    """

    file: str = param(
        kind="path", doc="the image (EXR, PNG or JPEG), relative to the scene file", static=True
    )
    scale: object = param(1.0, kind="float", doc="multiplies the texels", min=0.0)
    #: the image's mip pyramid (``scenes.skies._ewa.MipPyramid``); read from ``file`` if None
    pyramid: object = None

    def __post_init__(self):
        if self.pyramid is None:
            object.__setattr__(
                self, "pyramid", build_mip_pyramid(load_environment_image(self.file))
            )

    @classmethod
    def from_params(cls, file, scale: float = 1.0) -> Bitmap:
        """The texture of the image at ``file`` (a resolved path), times ``scale``.
        ``FileNotFoundError`` / ``ValueError`` name the path when it cannot be read."""
        return cls(file=os.fspath(file), scale=float(scale))

    @classmethod
    def from_array(cls, texels, scale: float = 1.0) -> Bitmap:
        """A texture of linear texels (H, W, 3) (row 0 at v = 0), e.g. for tests."""
        texels = np.asarray(texels, dtype=np.float32)
        if texels.ndim != 3 or texels.shape[2] != 3 or min(texels.shape[:2]) < 1:
            raise ValueError(f"texels must have shape (H, W, 3), not {texels.shape}")
        return cls(file="", scale=float(scale), pyramid=build_mip_pyramid(texels))

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) of the image in texels."""
        return int(self.pyramid.heights[0]), int(self.pyramid.widths[0])

    def value_range(self) -> tuple[float, float]:
        height, width = self.shape
        level0 = np.asarray(self.pyramid.texels[: height * width], dtype=np.float64)
        scale = float(self.scale)
        return scale * float(level0.min()), scale * float(level0.max())

    def lookup(self, uv, duv):
        return _lookup(self.pyramid, self.scale, uv, duv)


@jax.jit
def _lookup(pyramid: MipPyramid, scale, uv, duv):
    """:meth:`Bitmap.lookup` (one compiled program per batch shape and image size)."""
    uv, duv = clean(uv, duv)
    batch = uv.shape[:-1]
    uv, duv = uv.reshape(-1, 2), duv.reshape(-1, 2, 2)

    def filtered(uv, duv):
        return map_rows(lambda a, b: _ewa_lookup(pyramid, a, b), uv, duv)

    def point(uv, duv):
        del duv
        return _point_lookup(pyramid, uv)

    # point lookups (every duv 0, e.g. flat-space paths) skip the quadrature
    rgb = jax.lax.cond(jnp.any(duv != 0.0), filtered, point, uv, duv)
    return (jnp.asarray(scale, dtype=jnp.float64) * rgb).reshape(batch + (3,))
