"""A sky of one radiance in every direction (the furnace test's environment)."""

from __future__ import annotations

import jax.numpy as jnp

from geodesic import AbstractSky
from metrics import pytree_dataclass

from .._registry import param, register


@register("sky", "constant")
@pytree_dataclass
class ConstantSky(AbstractSky):
    """The same radiance from every direction.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``radiance`` | radiance | (1, 1, 1) | linear Rec.709 radiance: an rgb, one grey number, or a blackbody table |

    ```toml
    [sky]
    type = "constant"
    radiance = 0.5            # or [0.2, 0.3, 0.5], or { type = "blackbody", temperature = "6500 K" }
    ```

    ``sky.incoming(direction)`` returns the radiance (*b, 3) for directions (*b, 3).
    """

    radiance: object = param(
        (1.0, 1.0, 1.0), kind="radiance", doc="radiance from every direction (linear Rec.709)"
    )

    def incoming(self, direction):
        rgb = _as_rgb(self.radiance)
        return jnp.broadcast_to(rgb, jnp.shape(direction)[:-1] + (3,))

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        return jnp.broadcast_to(_as_rgb(self.radiance), jnp.shape(theta) + (3,))


def _as_rgb(value):
    """(3,) float64 from an rgb sequence or one grey number (the loader has checked it)."""
    rgb = jnp.asarray(value, dtype=jnp.float64)
    return jnp.broadcast_to(rgb, (3,)) if rgb.ndim == 0 else rgb
