"""Microfacet normal distributions (GGX and Beckmann), their exact Smith masking, and samplers.

Vectors are unit, in the local frame (z = macro-surface normal), batch leading; ``alpha`` is the
roughness (a scalar > 0). D(h) is normalised so that the projected microfacet area is one,
integral of D(h) cos(theta_h) d omega_h = 1 (Walter et al. 2007, eq. 4).

References
----------
* Walter, Marschner, Li, Torrance, "Microfacet models for refraction through rough surfaces",
  EGSR 2007 (D, Lambda and the D(h) cos(theta_h) samplers: eqs. 25-28 Beckmann, 33-36 GGX).
* Heitz, "Understanding the masking-shadowing function in microfacet-based BRDFs", JCGT 3(2),
  2014 (Smith Lambda, eqs. 72 and 86; height-correlated G2 = 1 / (1 + Lambda_o + Lambda_i),
  eq. 99).
* Heitz, "Sampling the GGX distribution of visible normals", JCGT 7(4), 2018 (VNDF sampler,
  listing 1; density D_wo(h) = G1(wo) max(0, wo.h) D(h) / wo.z, eq. 2).
"""

from __future__ import annotations

import jax.numpy as jnp
from jax.scipy.special import erf

from geodesic.rendering import normalize

_TINY = 1e-300


def _sin2(w):
    return w[..., 0] ** 2 + w[..., 1] ** 2


def ggx_d(h, alpha):
    """GGX / Trowbridge-Reitz D(h) = alpha^2 / (pi (h_x^2 + h_y^2 + alpha^2 h_z^2)^2) for
    h_z > 0 (Walter 2007, eq. 33, rewritten without tan), else 0."""
    a2 = alpha * alpha
    den = _sin2(h) + a2 * h[..., 2] ** 2
    return jnp.where(h[..., 2] > 0.0, a2 / (jnp.pi * jnp.maximum(den, _TINY) ** 2), 0.0)


def ggx_g1(w, alpha):
    """Smith masking G1 = 1 / (1 + Lambda) of GGX in closed form, Lambda = (-1 + sqrt(1 +
    alpha^2 tan^2 theta)) / 2 (Heitz 2014, eq. 86): G1 = 2 |z| / (|z| + sqrt(z^2 + alpha^2
    (x^2 + y^2)))."""
    z = jnp.abs(w[..., 2])
    return 2.0 * z / jnp.maximum(z + jnp.sqrt(z * z + alpha * alpha * _sin2(w)), _TINY)


def beckmann_d(h, alpha):
    """Beckmann D(h) = exp(-tan^2 theta / alpha^2) / (pi alpha^2 cos^4 theta) for h_z > 0
    (Walter 2007, eq. 25), else 0."""
    c2 = h[..., 2] ** 2
    c2_safe = jnp.maximum(c2, _TINY)
    tan2 = _sin2(h) / c2_safe
    val = jnp.exp(-tan2 / (alpha * alpha)) / (jnp.pi * alpha * alpha * c2_safe * c2_safe)
    return jnp.where(h[..., 2] > 0.0, val, 0.0)


def beckmann_lambda(w, alpha):
    """Exact Smith Lambda of Beckmann in its erf form (Walter 2007, eq. 27 before the rational
    approximation; Heitz 2014, eq. 72): Lambda = (erf(a) - 1)/2 + exp(-a^2) / (2 a sqrt(pi)),
    a = 1 / (alpha tan theta). Large for grazing w (a -> 0), 0 at the normal (a -> inf)."""
    z = jnp.abs(w[..., 2])
    sin_theta = jnp.sqrt(_sin2(w))
    a = z / jnp.maximum(alpha * sin_theta, _TINY)
    a = jnp.clip(a, 1e-150, 1e150)  # exp(-a^2) underflows to 0 harmlessly for large a
    return 0.5 * (erf(a) - 1.0) + jnp.exp(-a * a) / (2.0 * a * jnp.sqrt(jnp.pi))


def beckmann_g1(w, alpha):
    """Smith masking G1 = 1 / (1 + Lambda) of Beckmann (exact erf form)."""
    return 1.0 / (1.0 + beckmann_lambda(w, alpha))


def smith_g2(g1_o, g1_i):
    """Height-correlated masking-shadowing G2 = 1 / (1 + Lambda_o + Lambda_i) (Heitz 2014,
    eq. 99), written through G1 = 1/(1 + Lambda): G1o G1i / (G1o + G1i - G1o G1i).
    Symmetric in (o, i) bit for bit, so the BSDF stays exactly reciprocal."""
    den = g1_o + g1_i - g1_o * g1_i
    return jnp.where(den > 0.0, g1_o * g1_i / jnp.where(den > 0.0, den, 1.0), 0.0)


def sample_ggx_visible_normal(wo, u, alpha):
    """A GGX microfacet normal distributed as the visible normals seen from ``wo`` (wo.z > 0),
    density D_wo(h) = G1(wo) max(0, wo.h) D(h) / wo.z (Heitz 2018, listing 1)."""
    v_h = normalize(jnp.stack([alpha * wo[..., 0], alpha * wo[..., 1], wo[..., 2]], axis=-1))
    len2 = v_h[..., 0] ** 2 + v_h[..., 1] ** 2
    inv_len = jnp.where(len2 > 0.0, 1.0 / jnp.sqrt(jnp.where(len2 > 0.0, len2, 1.0)), 0.0)
    # at normal incidence any tangent does: take x
    t1 = jnp.stack(
        [
            jnp.where(len2 > 0.0, -v_h[..., 1] * inv_len, 1.0),
            v_h[..., 0] * inv_len,
            jnp.zeros_like(len2),
        ],
        axis=-1,
    )
    t2 = jnp.cross(v_h, t1)
    r = jnp.sqrt(u[..., 0])
    phi = 2.0 * jnp.pi * u[..., 1]
    p1 = r * jnp.cos(phi)
    p2 = r * jnp.sin(phi)
    s = 0.5 * (1.0 + v_h[..., 2])
    p2 = (1.0 - s) * jnp.sqrt(jnp.maximum(0.0, 1.0 - p1 * p1)) + s * p2
    p3 = jnp.sqrt(jnp.maximum(0.0, 1.0 - p1 * p1 - p2 * p2))
    n_h = p1[..., None] * t1 + p2[..., None] * t2 + p3[..., None] * v_h
    return normalize(
        jnp.stack(
            [alpha * n_h[..., 0], alpha * n_h[..., 1], jnp.maximum(n_h[..., 2], 0.0)], axis=-1
        )
    )


def sample_beckmann_normal(u, alpha):
    """A Beckmann microfacet normal with density D(h) cos(theta_h) (Walter 2007, eqs. 28-29):
    tan^2 theta = -alpha^2 ln(1 - u0), phi = 2 pi u1."""
    tan2 = -alpha * alpha * jnp.log1p(-jnp.clip(u[..., 0], 0.0, 1.0 - 1e-16))
    cos_theta = 1.0 / jnp.sqrt(1.0 + tan2)
    sin_theta = jnp.sqrt(jnp.maximum(0.0, 1.0 - cos_theta * cos_theta))
    phi = 2.0 * jnp.pi * u[..., 1]
    return jnp.stack([sin_theta * jnp.cos(phi), sin_theta * jnp.sin(phi), cos_theta], axis=-1)
