"""A diffuse lobe plus one specular lobe, mixed as Phong and Blinn-Phong both mix them.

Local shading frame (geodesic/rendering/_base.py): z is the geometric normal, ``wo`` and ``wi`` point
away from the surface; the BSDF is two-sided (the side of ``wo`` is the front). With kd, ks
the BSDF's ``diffuse_reflectance`` and ``specular_reflectance`` (rgb) and a specular lobe
s(wo, wi) (1/sr, per unit ks):

    f_r = kd / pi + ks s(wo, wi),   0 where wo and wi lie on opposite sides;
    pdf = (1 - P) |cos theta_i| / pi + P pdf_s(wo, wi),   P = :func:`lobe_probability`,

and sampling picks the specular lobe with probability P, else a cosine-weighted direction
(one-sample MIS over the two lobes: Veach 1997, section 9.2.4; pbrt-v4 section 2.2.3).
"""

from __future__ import annotations

import jax.numpy as jnp

from .._registry import param
from ._sampling import (
    INV_PI,
    channel_mean,
    finish_sample,
    flip_z,
    rgb,
    same_side,
    side_sign,
    square_to_cosine_hemisphere,
)


def lobe_probability(diffuse, specular):
    """Probability of sampling the specular lobe: mean(ks) / (mean(kd) + mean(ks)), 0.5 when
    both vanish (then every weight is 0 anyway). Depends on the parameters only: a scalar,
    or (n,) per row where a parameter is textured (per-row colours (n, 3))."""
    wd = channel_mean(diffuse)
    ws = channel_mean(specular)
    total = wd + ws
    return jnp.where(total > 0.0, ws / jnp.where(total > 0.0, total, 1.0), 0.5)


def mixture_eval(bsdf, wo, wi, specular_lobe):
    """f_r = kd / pi + ks s (*b, 3), 0 across the surface; ``specular_lobe`` s (*b,) in 1/sr."""
    batch = wo.shape[:-1]
    kd = rgb(bsdf.diffuse_reflectance, batch)
    ks = rgb(bsdf.specular_reflectance, batch)
    f = kd * INV_PI + ks * specular_lobe[..., None]
    return jnp.where(same_side(wo, wi)[..., None], f, 0.0)


def mixture_pdf(bsdf, wo, wi, specular_pdf):
    """The mixture's solid-angle density (*b,) given the specular lobe's ``specular_pdf``."""
    p_spec = lobe_probability(bsdf.diffuse_reflectance, bsdf.specular_reflectance)
    p = (1.0 - p_spec) * jnp.abs(wi[..., 2]) * INV_PI + p_spec * specular_pdf
    return jnp.where(same_side(wo, wi), p, 0.0)


def mixture_sample(bsdf, wo, u, specular_direction):
    """Sample the mixture with uniforms ``u`` (*b, 3): u[2] picks the lobe, u[:2] the direction.

    ``specular_direction(wo_up, u2)`` returns the specular lobe's wi (*b, 3) for ``wo`` mirrored
    into the upper hemisphere; the result is mirrored back to ``wo``'s side.
    """
    sign = side_sign(wo)
    wo_up = flip_z(wo, sign)
    p_spec = lobe_probability(bsdf.diffuse_reflectance, bsdf.specular_reflectance)
    wi_spec = specular_direction(wo_up, u[..., :2])
    wi_diff = square_to_cosine_hemisphere(u[..., :2])
    wi_up = jnp.where((u[..., 2] < p_spec)[..., None], wi_spec, wi_diff)
    return finish_sample(bsdf, wo, flip_z(wi_up, sign))


def diffuse_reflectance_param():
    """The ``diffuse_reflectance`` field kd (unitless albedo per channel, in [0, 1], default
    grey 0.5; an rgb or a texture) of the diffuse-plus-lobe BSDFs (Phong, Blinn-Phong) whose
    diffuse lobe kd / pi this module evaluates."""
    return param(
        (0.5, 0.5, 0.5),
        kind="rgb_or_texture",
        doc="diffuse albedo kd, or a texture of it",
        min=0.0,
        max=1.0,
    )
