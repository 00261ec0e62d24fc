"""An equirectangular (latitude-longitude) environment map.

Direction convention (world frame for flat scenes, the spacetime chart's own angles where
curved; the ``sky.theta``, ``sky.phi`` channels of docs/architecture.md): for a direction d,

* theta = the polar angle from +z, in [0, pi]; phi = atan2(d_y, d_x), in [0, 2 pi);
* u = phi / (2 pi), measured from the image's left edge; v = theta / pi, from its top edge.

So the top row looks along +z, the bottom row along -z; the left edge (u = 0) and the right
edge (u = 1) are the meridian through +x, u = 0.25 is +y, u = 0.5 is -x, u = 0.75 is -y (phi
increases to the right when the map is viewed as an image). Texel (i, j) (column i, row j,
width W, height H) covers u in [i/W, (i+1)/W], v in [j/H, (j+1)/H]; its centre is the direction
theta = (j + 1/2) pi / H, phi = (i + 1/2) 2 pi / W, where the lookup returns the texel exactly.

Filtering is bilinear between texel centres (the pbrt / mitsuba convention of texel centres
at half-integers), wrapping around in phi, so the seam at phi = 0 = 2 pi is continuous, and
clamped to the first and last rows within half a texel of the poles.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from geodesic import AbstractSky
from metrics import pytree_dataclass

from .._registry import param, register
from ._ewa import build_mip_pyramid, ewa_lookup
from ._image_io import load_environment_image


def equirectangular_uv(direction):
    """(u, v) in [0, 1]^2 (*b,) each, of unit directions (*b, 3); see the module docstring.

    Non-unit directions work (only their direction matters); the zero vector and non-finite
    vectors map to +z (u = 0, v = 0).
    """
    direction = jnp.asarray(direction, dtype=jnp.float64)
    valid = jnp.all(jnp.isfinite(direction), axis=-1)
    x = jnp.where(valid, direction[..., 0], 0.0)
    y = jnp.where(valid, direction[..., 1], 0.0)
    z = jnp.where(valid, direction[..., 2], 1.0)
    theta = jnp.arctan2(jnp.hypot(x, y), z)
    phi = jnp.mod(jnp.arctan2(y, x), 2.0 * math.pi)
    return phi / (2.0 * math.pi), theta / math.pi


def bilinear_lookup(texels, u, v):
    """Bilinear texel lookup at (u, v) (*b,), wrapping in u and clamping in v; (*b, C)."""
    height, width = texels.shape[0], texels.shape[1]
    x = u * width - 0.5
    y = v * height - 0.5
    x0 = jnp.floor(x)
    y0 = jnp.floor(y)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    i0 = jnp.mod(x0.astype(jnp.int32), width)
    i1 = jnp.mod(i0 + 1, width)
    j0 = jnp.clip(y0.astype(jnp.int32), 0, height - 1)
    j1 = jnp.clip(y0.astype(jnp.int32) + 1, 0, height - 1)
    texels = jnp.asarray(texels, dtype=jnp.float64)
    top = (1.0 - fx) * texels[j0, i0] + fx * texels[j0, i1]
    bottom = (1.0 - fx) * texels[j1, i0] + fx * texels[j1, i1]
    return (1.0 - fy) * top + fy * bottom


@register("sky", "image")
@pytree_dataclass
class ImageSky(AbstractSky):
    """An environment map: an equirectangular image on the celestial sphere.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``path`` | path (static) | required | the image: OpenEXR (linear), PNG or JPEG (8-bit sRGB, decoded to linear) |
    | ``scale`` | float >= 0 | 1 | multiplies the radiance |

    ```toml
    [sky]
    type = "image"
    path = "milky_way.exr"    # relative to the scene file
    scale = 1.0
    ```

    Directions map to the image as in the module docstring (+z the top row, +x the left and
    right edges, +y a quarter of the way across), filtered bilinearly, seamless in phi.

    The image is read when the sky is built (``ImageSky(path=...)`` or
    :meth:`from_file`) and kept as the ``texels`` leaf (H, W, 3), float32 to halve the
    memory of large maps; lookups are float64. ``incoming_beam`` filters over beam
    footprints with EWA in a mip pyramid built from the texels (``_ewa``). A missing file raises ``FileNotFoundError``,
    an unreadable one ``ValueError``, both naming the path.
    """

    path: str = param(kind="path", doc="equirectangular image: EXR, PNG or JPEG", static=True)
    scale: object = param(1.0, kind="float", doc="radiance multiplier", min=0.0)
    #: linear Rec.709 texels (H, W, 3), row 0 at theta = 0; read from ``path`` if not given
    texels: object = None
    #: the mip pyramid of ``texels`` for :meth:`incoming_beam`; built from them if not given
    pyramid: object = None

    def __post_init__(self):
        if self.texels is None:
            object.__setattr__(self, "texels", jnp.asarray(load_environment_image(self.path)))
        if self.pyramid is None:
            object.__setattr__(self, "pyramid", build_mip_pyramid(np.asarray(self.texels)))

    @classmethod
    def from_file(cls, path, scale: float = 1.0) -> "ImageSky":
        """The sky of the image at ``path`` (a resolved path), times ``scale``."""
        return cls(path=str(path), scale=scale)

    def incoming(self, direction):
        """Radiance (*b, 3) arriving from unit ``direction`` (*b, 3), bilinearly filtered."""
        u, v = equirectangular_uv(direction)
        return jnp.asarray(self.scale, dtype=jnp.float64) * bilinear_lookup(self.texels, u, v)

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        """Mean radiance (*b, 3) over beam footprints (*b,), filtered by the beam's truncated
        Gaussian: an elliptical weighted average in the mip pyramid (``_ewa`` module docstring;
        Greene & Heckbert 1986). ``magnification`` is not needed for an extended source
        (surface brightness is conserved) and is ignored."""
        rgb = ewa_lookup(self.pyramid, theta, phi, major, minor, angle)
        return jnp.asarray(self.scale, dtype=jnp.float64) * rgb
