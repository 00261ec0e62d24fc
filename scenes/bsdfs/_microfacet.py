"""The Torrance-Sparrow / Cook-Torrance microfacet BRDF with GGX or Beckmann normals."""

from __future__ import annotations

from typing import final

import jax.numpy as jnp

from geodesic import AbstractBSDF
from geodesic.rendering import dot, normalize
from metrics import pytree_dataclass
from scenes._registry import param, register

from . import _microfacet_distributions as mf
from ._fresnel import fresnel_schlick
from ._sampling import (
    INV_PI,
    finish_sample,
    flip_z,
    reflect,
    rgb,
    safe_divide,
    same_side,
    side_sign,
    square_to_cosine_hemisphere,
)


def distribution_d(distribution, h, alpha):
    """D(h) of the named distribution ("ggx" or "beckmann", a static string)."""
    return mf.ggx_d(h, alpha) if distribution == "ggx" else mf.beckmann_d(h, alpha)


def distribution_g1(distribution, w, alpha):
    """Smith G1(w) of the named distribution (exact Lambda for both)."""
    return mf.ggx_g1(w, alpha) if distribution == "ggx" else mf.beckmann_g1(w, alpha)


def sample_half_vector(distribution, wo_up, u, alpha):
    """GGX: a visible normal from wo (Heitz 2018); Beckmann: a normal with density D cos."""
    if distribution == "ggx":
        return mf.sample_ggx_visible_normal(wo_up, u, alpha)
    return mf.sample_beckmann_normal(u, alpha)


def reflection_pdf(distribution, wo_up, wi_up, alpha):
    """Solid-angle density of wi = reflect(wo, h) under :func:`sample_half_vector`, for wo, wi
    in the upper hemisphere: pdf_h / (4 wo.h) (Walter 2007, eq. 14), i.e.
    GGX: G1(wo) D(h) / (4 wo.z) (Heitz 2018, eq. 17); Beckmann: D(h) h.z / (4 wo.h)."""
    h = normalize(wo_up + wi_up)
    d = distribution_d(distribution, h, alpha)
    if distribution == "ggx":
        return safe_divide(distribution_g1("ggx", wo_up, alpha) * d, 4.0 * wo_up[..., 2])
    return safe_divide(d * h[..., 2], 4.0 * dot(wo_up, h))


def specular_term(distribution, wo_up, wi_up, alpha):
    """D(h) G2(wo, wi) / (4 cos_o cos_i) and wo.h, for wo, wi in the upper hemisphere (the
    Fresnel factor is left to the caller). G2 is the height-correlated Smith term."""
    h = normalize(wo_up + wi_up)
    d = distribution_d(distribution, h, alpha)
    g2 = mf.smith_g2(
        distribution_g1(distribution, wo_up, alpha), distribution_g1(distribution, wi_up, alpha)
    )
    value = safe_divide(d * g2, 4.0 * wo_up[..., 2] * wi_up[..., 2])
    return value, dot(wo_up, h)


@register("bsdf", "microfacet")
@pytree_dataclass
@final
class Microfacet(AbstractBSDF):
    r"""Torrance-Sparrow microfacet reflection (Cook & Torrance, "A reflectance model for
    computer graphics", ACM TOG 1(1), 1982; Walter et al., "Microfacet models for refraction
    through rough surfaces", EGSR 2007, eq. 20), two-sided:

    f_r = F(wo.h) D(h) G2(wo, wi) / (4 |cos theta_o| |cos theta_i|) + kd / pi.

    * D: GGX (Trowbridge-Reitz) or Beckmann, roughness alpha (Walter 2007, eqs. 25 and 33).
    * G2: height-correlated Smith masking-shadowing 1 / (1 + Lambda_o + Lambda_i) (Heitz 2014,
      eq. 99) with the exact Lambda of each distribution: the GGX closed form and Beckmann's
      erf form (not the rational approximation).
    * F: Schlick's approximation with rgb F0 = ``specular_reflectance`` (conductor-like).
    * kd: an optional Lambertian term, simply added (not coupled to the lobe). The lobe
      alone conserves energy (its albedo E(wo) is F(wo.h) averaged over the visible normals
      times G2/G1 <= 1, so E <= max F <= 1), but E exceeds F0 at grazing angles (0.59 for
      F0 = 0.5, alpha = 0.2 at 89 deg), so kd + F0 <= 1 is not enough: energy conservation
      needs kd + max_wo E(wo) <= 1 per channel. The "dichromatic" BSDF couples a diffuse
      body to a (dielectric) lobe so that it always conserves energy.

    Sampling: GGX samples the distribution of **visible** normals (Heitz, "Sampling the GGX
    distribution of visible normals", JCGT 7(4), 2018), pdf_wi = G1(wo) D(h) / (4 cos_o);
    Beckmann samples D(h) cos(theta_h) (Walter 2007, eq. 28), pdf_wi = D(h) cos(theta_h) /
    (4 wo.h). With kd > 0, the cosine lobe is mixed in with probability mean(kd) /
    (mean(kd) + mean(F_schlick(cos_o))). Reflections below the surface are failed samples.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | distribution | choice ggx, beckmann (static) | ggx | microfacet normal distribution |
    | roughness | float 0.001..1 | 0.2 | alpha |
    | specular_reflectance | rgb, 0..1 | 0.9 | Schlick F0 |
    | diffuse_reflectance | rgb or texture, 0..1 | 0 | kd |

    ```toml
    [bsdfs.brushed]
    type = "microfacet"
    distribution = "beckmann"
    roughness = 0.3
    specular_reflectance = [0.95, 0.64, 0.54]
    ```
    """

    distribution: str = param(
        "ggx",
        kind="choice",
        doc="microfacet normal distribution",
        choices=("ggx", "beckmann"),
        static=True,
    )
    roughness: object = param(0.2, kind="float", doc="roughness alpha", min=0.001, max=1.0)
    specular_reflectance: object = param(
        (0.9, 0.9, 0.9),
        kind="rgb",
        doc="Fresnel F0 at normal incidence (Schlick)",
        min=0.0,
        max=1.0,
    )
    diffuse_reflectance: object = param(
        (0.0, 0.0, 0.0),
        kind="rgb_or_texture",
        doc="albedo of an added Lambertian term, or a texture of it",
        min=0.0,
        max=1.0,
    )

    def __post_init__(self):
        if self.distribution not in ("ggx", "beckmann"):
            raise ValueError(f"distribution must be 'ggx' or 'beckmann', not {self.distribution!r}")

    def _upper(self, wo, wi):
        sign = side_sign(wo)
        return flip_z(wo, sign), flip_z(wi, sign)

    def _p_spec(self, wo_up):
        batch = wo_up.shape[:-1]
        ws = jnp.mean(
            fresnel_schlick(wo_up[..., 2], rgb(self.specular_reflectance, batch)), axis=-1
        )
        wd = jnp.mean(rgb(self.diffuse_reflectance, batch), axis=-1)
        total = ws + wd
        return jnp.where(total > 0.0, ws / jnp.where(total > 0.0, total, 1.0), 1.0)

    def eval(self, wo, wi):
        batch = wo.shape[:-1]
        wo_up, wi_up = self._upper(wo, wi)
        spec, wo_dot_h = specular_term(self.distribution, wo_up, wi_up, self.roughness)
        fresnel = fresnel_schlick(wo_dot_h, rgb(self.specular_reflectance, batch))
        f = fresnel * spec[..., None] + rgb(self.diffuse_reflectance, batch) * INV_PI
        return jnp.where(same_side(wo, wi)[..., None], f, 0.0)

    def pdf(self, wo, wi):
        wo_up, wi_up = self._upper(wo, wi)
        p_spec = self._p_spec(wo_up)
        p = (
            p_spec * reflection_pdf(self.distribution, wo_up, wi_up, self.roughness)
            + (1.0 - p_spec) * jnp.abs(wi[..., 2]) * INV_PI
        )
        return jnp.where(same_side(wo, wi), p, 0.0)

    def sample(self, wo, u):
        sign = side_sign(wo)
        wo_up = flip_z(wo, sign)
        h = sample_half_vector(self.distribution, wo_up, u[..., :2], self.roughness)
        wi_spec = reflect(wo_up, h)
        wi_diff = square_to_cosine_hemisphere(u[..., :2])
        wi_up = jnp.where((u[..., 2] < self._p_spec(wo_up))[..., None], wi_spec, wi_diff)
        return finish_sample(self, wo, flip_z(wi_up, sign))
