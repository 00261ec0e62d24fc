"""A diffuse area light glowing as a blackbody: exact under any frequency shift."""

from __future__ import annotations

import jax.numpy as jnp

from geodesic import AbstractEmitter
from metrics import pytree_dataclass

from .._color import blackbody_rgb_fast, blackbody_rgb_shifted_fast
from .._registry import param, register


@register("emitter", "blackbody")
@pytree_dataclass
class BlackbodyEmitter(AbstractEmitter):
    """Lambertian emission from the shape's front side with the spectrum of a blackbody at
    ``temperature``, of luminance ``scale`` in its own rest frame (the static observer's, in
    curved space).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``temperature`` | temperature | 5800 K | the blackbody's temperature |
    | ``scale`` | float | 1 | rest-frame luminance (linear Rec.709 Y) |
    | ``two_sided`` | bool (static) | false | emit from the back side too |

    ```toml
    [[shapes]]
    type = "sphere"
    radius = 8.0
    emitter = { type = "blackbody", temperature = "5800 K", scale = 1.0 }
    ```

    Seen with frequency shift g = nu_obs / nu_em (a surface deep in a potential well, seen
    from above, or a moving one), the light is exactly a blackbody at g T (I_nu / nu^3 is
    invariant): :meth:`emitted_shifted` gives that colour, scaled by the ratio of absolute
    luminances Y(g T) / Y(T) (James et al. 2015, CQG 32 065001, section 4.1; Misner, Thorne &
    Wheeler 1973, section 22.6). An ``area`` emitter with a blackbody ``radiance`` is the
    same light in flat space but has only its RGB, which a shift cannot change.
    """

    temperature: object = param(5800.0, kind="temperature", min=0.0, doc="temperature (K)")
    scale: object = param(1.0, kind="float", min=0.0, doc="rest-frame luminance")
    two_sided: bool = param(False, kind="bool", doc="also emit from the back side", static=True)

    def _emits(self, cos_theta_out):
        cos_theta_out = jnp.asarray(cos_theta_out, dtype=jnp.float64)
        emits = cos_theta_out > 0
        return emits | (cos_theta_out < 0) if self.two_sided else emits

    def emitted(self, cos_theta_out):
        """scale x the luminance-1 blackbody colour where the front (or back) side faces."""
        emits = self._emits(cos_theta_out)
        rgb = jnp.asarray(self.scale, dtype=jnp.float64) * blackbody_rgb_fast(
            jnp.asarray(self.temperature, dtype=jnp.float64), clip_negative=True
        )
        return jnp.where(emits[..., None], jnp.broadcast_to(rgb, emits.shape + (3,)), 0.0)

    def emitted_shifted(self, cos_theta_out, g):
        """The colour a blackbody at g T shows, times the luminance ratio Y(g T) / Y(T)."""
        emits = self._emits(cos_theta_out)
        temperature = jnp.broadcast_to(
            jnp.asarray(self.temperature, dtype=jnp.float64), emits.shape
        )
        rgb = jnp.asarray(self.scale, dtype=jnp.float64) * blackbody_rgb_shifted_fast(
            temperature, g
        )
        return jnp.where(emits[..., None], rgb, 0.0)
