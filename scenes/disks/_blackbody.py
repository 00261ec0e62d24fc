"""A disk of one temperature: Interstellar's artistic disk (DNGR section 4.1)."""

from __future__ import annotations

import jax.numpy as jnp

from metrics import pytree_dataclass

from .._registry import param, register
from . import _base


@register("disk", "blackbody")
@pytree_dataclass
@_base.disk_fields
class BlackbodyDisk(_base.AbstractDisk):
    """A thin disk glowing as a blackbody of one ``temperature`` everywhere, with uniform
    rest-frame luminance ``brightness`` (DNGR = James et al. 2015, CQG 32 065001, section 4.1:
    "a uniform T = 4500 K blackbody"). The film's look is ``doppler_color = beaming = false``;
    DNGR Fig. 15(b, c) turn them on.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``temperature`` | temperature | 4500 K | the disk's temperature |
    (shared disk parameters: _base.SHARED_PARAMETER_ROWS)
    | ``brightness`` | float | 1.0 | rest-frame luminance |

    ```toml
    [disk]
    type = "blackbody"
    temperature = "4500 K"
    inner_radius = "isco"
    outer_radius = 18.7
    ```
    """

    temperature: object = param(4500.0, kind="temperature", min=0.0, doc="temperature (K)")

    def rest_frame(self, r, phi):
        temperature_k = jnp.full(jnp.shape(r), 1.0) * self.temperature
        return jnp.ones(jnp.shape(r) + (3,)), temperature_k
