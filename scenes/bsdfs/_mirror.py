"""Perfect specular reflection."""

from __future__ import annotations

from typing import ClassVar, final

import jax.numpy as jnp

from geodesic import AbstractBSDF, BSDFSample
from metrics import pytree_dataclass
from scenes._registry import param, register

from ._sampling import channels, reflect_about_normal, rgb


@register("bsdf", "mirror")
@pytree_dataclass
@final
class Mirror(AbstractBSDF):
    r"""A perfect mirror (Whitted, "An improved illumination model for shaded display", CACM
    23(6), 1980), two-sided: f_r = R delta(wi - reflect(wo)) / |cos theta_i|.

    ``sample`` returns wi = (-wo_x, -wo_y, wo_z) with weight R and nominal pdf 1; ``eval`` and
    ``pdf`` are 0 (a Dirac lobe is never hit by another sampler). At wo.z == 0 the weight is 0.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | reflectance | rgb, 0..1 | 1 | R per channel |

    ```toml
    [bsdfs.silvered]
    type = "mirror"
    reflectance = 0.95
    ```
    """

    is_delta_only: ClassVar[bool] = True

    reflectance: object = param(
        (1.0, 1.0, 1.0), kind="rgb", doc="reflectance R per channel", min=0.0, max=1.0
    )

    def eval(self, wo, wi):
        return jnp.zeros(wo.shape[:-1] + (channels(self.reflectance),))

    def pdf(self, wo, wi):
        return jnp.zeros(wo.shape[:-1])

    def sample(self, wo, u):
        batch = wo.shape[:-1]
        ok = wo[..., 2] != 0.0
        weight = jnp.where(ok[..., None], rgb(self.reflectance, batch), 0.0)
        return BSDFSample(
            wi=reflect_about_normal(wo),
            weight=weight,
            pdf=jnp.where(ok, 1.0, 0.0),
            is_delta=jnp.ones(batch, dtype=bool),
        )
