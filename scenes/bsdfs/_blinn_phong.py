"""The normalised Blinn-Phong BRDF."""

from __future__ import annotations

from typing import final

import jax.numpy as jnp

from geodesic import AbstractBSDF
from geodesic.rendering import dot, normalize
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
    flip_z,
    reflect,
    safe_divide,
    side_sign,
    square_to_cosine_power,
)


@register("bsdf", "blinn_phong")
@pytree_dataclass
@final
class BlinnPhong(AbstractBSDF):
    r"""The normalised Blinn-Phong BRDF (Blinn, "Models of light reflection for computer
    synthesized pictures", SIGGRAPH 1977; normalisation of Akenine-Moller, Haines & Hoffman,
    *Real-Time Rendering*, 3rd ed., eq. 7.47):

    f_r = kd / pi + ks (n + 8) / (8 pi) cos^n(theta_h),  h = (wo + wi) / |wo + wi|.

    Reciprocal (h is symmetric). The (n + 8)/(8 pi) factor is an approximation: the specular
    albedo is exactly ks for n = 0 but exceeds it near normal incidence for moderate n. At
    normal incidence it is ks (n + 8) int_{1/sqrt 2}^1 c^(n+1) (2 c^2 - 1) dc, at most
    1.0752 ks (n = 8.8; 1.0748 ks at n = 10, tending to ks like (n + 8)/(n + 2)); it is
    below ks away from the normal. Strict energy conservation thus needs
    kd + 1.0752 ks <= 1 per channel. eval/pdf/sample are correct for any non-negative input.

    Sampling: with probability mean(ks) / (mean(kd) + mean(ks)) a half vector with density
    (n + 1)/(2 pi) cos^n(theta_h) is reflected, pdf_wi = pdf_h / (4 |wo.h|) (Walter 2007,
    eq. 14); otherwise a cosine-weighted direction. Directions below the surface are failed
    samples (weight and pdf 0).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | diffuse_reflectance | rgb or texture, 0..1 | 0.5 | kd |
    | specular_reflectance | rgb, 0..1 | 0.2 | ks |
    | exponent | float >= 0 | 30 | n |

    ```toml
    [bsdfs.shiny]
    type = "blinn_phong"
    diffuse_reflectance = 0.4
    specular_reflectance = 0.4
    exponent = 100.0
    ```
    """

    diffuse_reflectance: object = diffuse_reflectance_param()
    specular_reflectance: object = param(
        (0.2, 0.2, 0.2), kind="rgb", doc="specular reflectance ks", min=0.0, max=1.0
    )
    exponent: object = param(30.0, kind="float", doc="Blinn-Phong exponent n", min=0.0)

    def _upper(self, wo, wi):
        sign = side_sign(wo)
        return flip_z(wo, sign), flip_z(wi, sign)

    def eval(self, wo, wi):
        wo_up, wi_up = self._upper(wo, wi)
        h = normalize(wo_up + wi_up)
        n = self.exponent
        lobe = (n + 8.0) / (8.0 * jnp.pi) * cosine_power(h[..., 2], n)
        return mixture_eval(self, wo, wi, lobe)

    def pdf(self, wo, wi):
        wo_up, wi_up = self._upper(wo, wi)
        h = normalize(wo_up + wi_up)
        pdf_h = cosine_power_pdf(h[..., 2], self.exponent)
        # the half vector's density carried to wi (Walter et al. 2007, eq. 14)
        return mixture_pdf(self, wo, wi, safe_divide(pdf_h, 4.0 * jnp.abs(dot(wo_up, h))))

    def sample(self, wo, u):
        def reflect_about_half_vector(wo_up, u2):
            return reflect(wo_up, square_to_cosine_power(u2, self.exponent))

        return mixture_sample(self, wo, u, reflect_about_half_vector)
