"""A disk painted with an image, or with a procedural paint-swatch pattern (DNGR Fig. 13)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass

from .._color import blackbody_rgb_fast
from .._registry import param, register
from ..skies._image import bilinear_lookup
from ..skies._image_io import load_environment_image
from . import _base

#: linear Rec.709 paint colours of the procedural swatches (red, orange, yellow, green, cyan,
#: blue, violet, white), each a clearly different hue at a mid luminance
SWATCH_PALETTE = (
    (0.80, 0.06, 0.04),
    (0.90, 0.35, 0.02),
    (0.85, 0.75, 0.05),
    (0.10, 0.60, 0.10),
    (0.05, 0.60, 0.70),
    (0.08, 0.15, 0.85),
    (0.50, 0.10, 0.70),
    (0.85, 0.85, 0.85),
)


def swatch_texels(rings: int, sectors: int) -> np.ndarray:
    """The procedural swatch pattern, (rings, sectors, 3): cell (ring i, sector j) gets the
    palette colour (3 i + j) mod 8, so neighbours differ in both directions."""
    palette = np.asarray(SWATCH_PALETTE, dtype=np.float64)
    ring, sector = np.meshgrid(np.arange(rings), np.arange(sectors), indexing="ij")
    return palette[(3 * ring + sector) % len(palette)]


def disk_uv(r, phi, inner_edge, outer_radius):
    """(u, v) (*b,) of the disk point (r, phi): u = phi / (2 pi) mod 1 (the image's columns,
    left to right, follow phi), v = (r - inner) / (outer - inner) clipped to [0, 1] (row 0 at
    the inner edge)."""
    u = jnp.mod(phi / (2.0 * math.pi), 1.0)
    v = jnp.clip((r - inner_edge) / (outer_radius - inner_edge), 0.0, 1.0)
    return u, v


@register("disk", "texture")
@pytree_dataclass
@_base.disk_fields
class TextureDisk(_base.AbstractDisk):
    """A thin disk whose rest-frame radiance is an image mapped onto (r, phi), or, without an
    image, DNGR's paint-swatch pattern (James et al. 2015, Fig. 13: "no frequency shifts, I_nu
    transported unchanged"): ``rings`` x ``sectors`` cells of :data:`SWATCH_PALETTE`.

    Mapping (:func:`disk_uv`): the image's columns run with phi from 0 (left edge) to 2 pi
    (right edge), wrapping; its rows from the inner edge (top row) to ``outer_radius`` (bottom);
    images are filtered bilinearly between texel centres, swatches are sharp cells. Texels are
    linear Rec.709 radiance times ``brightness``. Frequency shifts treat each texel as a tint of
    a 6500 K blackbody (the white-balance neutral): ``doppler_color`` multiplies it by the
    colour of a 6500 g K blackbody, ``beaming`` by g^4.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``path`` | path (static) | none | image (EXR linear; PNG/JPEG sRGB); none: swatches |
    | ``rings`` | int (static) | 6 | swatch rings (radial cells) |
    | ``sectors`` | int (static) | 24 | swatch sectors (azimuthal cells) |
    (shared disk parameters: _base.SHARED_PARAMETER_ROWS)
    | ``brightness`` | float | 1.0 | radiance scale |

    ```toml
    [disk]                  # DNGR Fig. 13
    type = "texture"
    inner_radius = 9.26
    outer_radius = 18.70
    ```
    """

    path: object = param(
        None,
        kind="path",
        static=True,
        doc="image on (phi, r): EXR, PNG or JPEG; none for the swatches",
    )
    rings: int = param(6, kind="int", min=1, static=True, doc="swatch rings")
    sectors: int = param(24, kind="int", min=1, static=True, doc="swatch sectors")
    #: linear Rec.709 texels (H, W, 3); from ``path`` or the swatches if not given
    texels: object = None

    def __post_init__(self):
        if self.texels is None:
            texels = (
                swatch_texels(self.rings, self.sectors)
                if self.path is None
                else load_environment_image(self.path)
            )
            object.__setattr__(self, "texels", jnp.asarray(texels, dtype=jnp.float64))

    def texture(self, r, phi):
        """Rest-frame texel colour (*b, 3) at (r, phi), before ``brightness``."""
        u, v = disk_uv(r, phi, self.inner_edge(), self.outer_radius)
        if self.path is None:  # sharp swatch cells
            height, width = self.texels.shape[0], self.texels.shape[1]
            column = jnp.clip(jnp.floor(u * width).astype(jnp.int32), 0, width - 1)
            row = jnp.clip(jnp.floor(v * height).astype(jnp.int32), 0, height - 1)
            return self.texels[row, column]
        return bilinear_lookup(self.texels, u, v)

    def rest_frame(self, r, phi):
        neutral = blackbody_rgb_fast(
            _base.NEUTRAL_TEMPERATURE_K, white_balance=True, clip_negative=True
        )
        temperature_k = jnp.full(jnp.shape(r), _base.NEUTRAL_TEMPERATURE_K)
        texels = self.texture(r, phi)
        return texels / jnp.reshape(neutral, (1,) * (texels.ndim - 1) + (3,)), temperature_k
