"""The energy-normalised modified Phong BRDF."""

from __future__ import annotations

from typing import final

import jax.numpy as jnp

from geodesic import AbstractBSDF
from geodesic.rendering import dot
from metrics import pytree_dataclass
from scenes._registry import param, register

from ._diffuse_specular import (
    diffuse_reflectance_param,
    mixture_eval,
    mixture_pdf,
    mixture_sample,
)
from ._sampling import (
    cosine_power,
    cosine_power_pdf,
    reflect_about_normal,
    rotate_to_axis,
    square_to_cosine_power,
)


@register("bsdf", "phong")
@pytree_dataclass
@final
class Phong(AbstractBSDF):
    r"""The energy-normalised modified Phong BRDF (Lafortune & Willems, "Using the modified
    Phong reflectance model for physically based rendering", Tech. Rep. CW197, KU Leuven 1994;
    Lewis, "Making shaders more physically plausible", CGF 13(2), 1994):

    f_r = kd / pi + ks (n + 2) / (2 pi) cos^n(alpha)  (0 where cos alpha <= 0),

    alpha the angle between wi and the mirror direction of wo about the normal. Reciprocal
    (cos alpha is symmetric in wo, wi). The specular factor is normalised so that its albedo
    is exactly ks at normal incidence and less elsewhere, so the BRDF conserves energy when
    kd + ks <= 1 per channel. That constraint is documented, not enforced: eval, pdf and
    sample are correct for any non-negative input.

    Sampling picks the specular lobe with probability mean(ks) / (mean(kd) + mean(ks)) and
    draws a cos^n lobe about the mirror direction, or else a cosine-weighted direction; pdf is
    the mixture density. Lobe directions that fall below the surface are failed samples (weight
    and pdf 0), so the pdf integrates to less than one over the hemisphere.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | diffuse_reflectance | rgb or texture, 0..1 | 0.5 | kd |
    | specular_reflectance | rgb, 0..1 | 0.2 | ks |
    | exponent | float >= 0 | 30 | n |

    ```toml
    [bsdfs.plastic]
    type = "phong"
    diffuse_reflectance = 0.5
    specular_reflectance = 0.3
    exponent = 50.0
    ```
    """

    diffuse_reflectance: object = diffuse_reflectance_param()
    specular_reflectance: object = param(
        (0.2, 0.2, 0.2),
        kind="rgb",
        doc="specular albedo ks (kd + ks <= 1 conserves energy)",
        min=0.0,
        max=1.0,
    )
    exponent: object = param(30.0, kind="float", doc="Phong exponent n", min=0.0)

    def _cos_alpha(self, wo, wi):
        return dot(wi, reflect_about_normal(wo))

    def eval(self, wo, wi):
        n = self.exponent
        lobe = (n + 2.0) / (2.0 * jnp.pi) * cosine_power(self._cos_alpha(wo, wi), n)
        return mixture_eval(self, wo, wi, lobe)

    def pdf(self, wo, wi):
        return mixture_pdf(self, wo, wi, cosine_power_pdf(self._cos_alpha(wo, wi), self.exponent))

    def sample(self, wo, u):
        def about_mirror(wo_up, u2):  # a cos^n lobe about the mirror direction
            return rotate_to_axis(
                square_to_cosine_power(u2, self.exponent), reflect_about_normal(wo_up)
            )

        return mixture_sample(self, wo, u, about_mirror)
