"""A diffuse area light: constant radiance leaving the front side of its shape."""

from __future__ import annotations

import jax.numpy as jnp

from geodesic import AbstractEmitter
from metrics import pytree_dataclass

from .._registry import param, register


@register("emitter", "area")
@pytree_dataclass
class AreaEmitter(AbstractEmitter):
    """Lambertian emission (constant radiance) from the shape's front side: the side its
    normal points to (outward, or inward with the shape's ``flip_normals``).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``radiance`` | radiance | (1, 1, 1) | emitted, linear Rec.709: an rgb, a grey number or a blackbody table |
    | ``two_sided`` | bool (static) | false | emit from the back side too |

    ```toml
    [[shapes]]
    type = "rectangle"
    emitter = { type = "area", radiance = { type = "blackbody", temperature = "4500 K", scale = 10.0 } }
    ```

    ``emitter.emitted(cos_theta_out)`` gives (*b, 3). Radiance is in the scene's relative
    units (W sr^-1 m^-2 per channel, up to a constant).
    """

    radiance: object = param(
        (1.0, 1.0, 1.0), kind="radiance", doc="emitted radiance on the front side (linear Rec.709)"
    )
    two_sided: bool = param(False, kind="bool", doc="also emit from the back side", static=True)

    def emitted(self, cos_theta_out):
        """The rgb where cos_theta_out > 0 (also < 0 if two-sided); 0 at grazing and for NaN."""
        cos_theta_out = jnp.asarray(cos_theta_out, dtype=jnp.float64)
        emits = cos_theta_out > 0
        if self.two_sided:
            emits = emits | (cos_theta_out < 0)
        rgb = jnp.broadcast_to(_as_rgb(self.radiance), cos_theta_out.shape + (3,))
        return jnp.where(emits[..., None], rgb, 0.0)


def _as_rgb(value):
    """(3,) float64 from an rgb sequence or one grey number (the loader has checked it)."""
    rgb = jnp.asarray(value, dtype=jnp.float64)
    return jnp.broadcast_to(rgb, (3,)) if rgb.ndim == 0 else rgb
