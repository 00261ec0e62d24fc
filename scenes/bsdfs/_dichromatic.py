"""Shafer's dichromatic reflection: a coloured diffuse body under a neutral rough interface."""

from __future__ import annotations

from typing import final

import jax
import jax.numpy as jnp
import numpy as np

from geodesic import AbstractBSDF, BSDFSample
from geodesic.rendering import normalize
from metrics import pytree_dataclass
from scenes._registry import param, register

from . import _microfacet_distributions as mf
from ._fresnel import fresnel_dielectric
from ._microfacet import specular_term
from ._sampling import (
    INV_PI,
    flip_z,
    reflect,
    rgb,
    safe_divide,
    same_side,
    side_sign,
    square_to_cosine_hemisphere,
)

#: nodes in cos(theta) of the interface's albedo table, and the quadrature points per axis
ALBEDO_TABLE_NODES = 65
ALBEDO_TABLE_GRID = 48


@jax.jit
def interface_albedo_table(alpha, eta):
    """Directional albedo E(mu) of the rough dielectric interface lobe (GGX, height-correlated
    Smith, exact Fresnel), at ``ALBEDO_TABLE_NODES`` values mu = t^1.5 (t uniform in [0, 1])
    of cos(theta_o).

    Each node is a deterministic quadrature (48 x 48 points) over Heitz's (2018) visible-normal
    map, on which the integrand is the smooth, bounded F(wo.h) G2 / G1(wo) for any roughness.
    Against a 1200^2-point reference, table and linear interpolation are within 1e-4 for
    mu >= 0.3 and 3.5e-4 everywhere (the worst: near-smooth interfaces at mu ~ 0.01), for
    alpha in [0.001, 1] and ior 1.5 to 2.5; tests/unit/test_bsdfs.py checks it by Monte Carlo.
    The cost
    does not depend on the batch: the table depends on the scalar parameters only (jitted, so
    it is compiled once, also for eager callers).
    Returns (mu_nodes, albedo_nodes), each (ALBEDO_TABLE_NODES,).
    """
    # nodes denser towards grazing, where E(mu) (about F(mu) when smooth) curves most
    mu_nodes = jnp.linspace(0.0, 1.0, ALBEDO_TABLE_NODES) ** 1.5
    mu = jnp.maximum(mu_nodes, 1e-6)  # the grazing limit, approached from above
    wo = jnp.stack([jnp.sqrt(1.0 - mu * mu), jnp.zeros_like(mu), mu], axis=-1)
    m = ALBEDO_TABLE_GRID
    # u0 = s^2 removes the sqrt(u0) of the disc radius: Gauss-Legendre in s (weight 2 s);
    # u1 (the azimuth, periodic) by the midpoint rule
    s_nodes, s_weights = np.polynomial.legendre.leggauss(m)
    s_nodes, s_weights = 0.5 * (s_nodes + 1.0), 0.5 * s_weights
    u0, u1 = np.meshgrid(s_nodes**2, (np.arange(m) + 0.5) / m, indexing="ij")
    quad_weights = jnp.asarray(np.repeat(2.0 * s_nodes * s_weights / m, m))
    u = jnp.asarray(np.stack([u0, u1], axis=-1).reshape(-1, 2))
    wo_b = jnp.broadcast_to(wo[:, None, :], (ALBEDO_TABLE_NODES, m * m, 3))
    u_b = jnp.broadcast_to(u[None, :, :], (ALBEDO_TABLE_NODES, m * m, 2))
    h = mf.sample_ggx_visible_normal(wo_b, u_b, alpha)
    wi = reflect(wo_b, h)
    g1_o = mf.ggx_g1(wo_b, alpha)
    g2 = mf.smith_g2(g1_o, mf.ggx_g1(wi, alpha))
    wo_dot_h = jnp.sum(wo_b * h, axis=-1)
    weight = fresnel_dielectric(wo_dot_h, eta) * safe_divide(g2, g1_o)
    weight = jnp.where(wi[..., 2] > 0.0, weight, 0.0)
    return mu_nodes, jnp.sum(weight * quad_weights[None, :], axis=-1)


def cosine_weighted_mean(mu_nodes, values):
    """E_avg = 2 integral_0^1 E(mu) mu d mu of the piecewise-linear interpolant, exactly."""
    a, b = mu_nodes[:-1], mu_nodes[1:]
    ea, eb = values[:-1], values[1:]
    width = b - a
    return jnp.sum(width * (a * (ea + eb) + width * (ea / 3.0 + 2.0 * eb / 3.0)))


@register("bsdf", "dichromatic")
@pytree_dataclass
@final
class Dichromatic(AbstractBSDF):
    r"""Shafer's dichromatic reflection model (Shafer, "Using color to separate reflection
    components", Color Res. Appl. 10(4), 1985): reflected light is the sum of an interface
    term with the illuminant's colour and a body term with the material's colour. Two-sided.

    * Interface: a GGX microfacet lobe of a dielectric of index ``ior`` (over air) with the
      exact, neutral Fresnel F(wo.h) and height-correlated Smith G2 (Walter et al. 2007;
      Heitz 2014): f_s = F D G2 / (4 cos_o cos_i).
    * Body: Lambertian with colour rho, seen through the interface. For a smooth interface
      its weight would be the transmittance 1 - F of each crossing; for the rough one it is
      1 - E(mu), E the interface lobe's directional albedo (which is F for a smooth one), in
      the reciprocal coupling of Kelemen & Szirmay-Kalos ("A microfacet based coupled
      specular-matte BRDF model with importance sampling", Eurographics short 2001, eq. 7):

      f_b = rho (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - E_avg)),  E_avg = 2 int E(mu) mu d mu.

    **Energy.** The body albedo is then exactly rho (1 - E(mu_o)), so the total albedo is
    E(mu_o) + rho (1 - E(mu_o)) <= 1 for rho <= 1, whatever the roughness and ior. E is a
    table in mu (:func:`interface_albedo_table`, within 3.5e-4) interpolated linearly;
    E_avg is the exact cosine-weighted mean of that interpolant, so the body term's
    normalisation is exact and only the table's error in E enters the energy balance.
    **Reciprocity** is exact: both terms are symmetric in (wo, wi).

    Sampling: the interface lobe (GGX visible normals, Heitz 2018) with probability
    E(mu_o) / (E(mu_o) + mean(rho) (1 - E(mu_o))), else cosine-weighted; the mixture pdf.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | body_reflectance | rgb or texture, 0..1 | 0.5 | body (diffuse) colour rho |
    | roughness | float 0.001..1 | 0.1 | GGX alpha of the interface |
    | ior | float >= 1 | 1.5 | refractive index of the medium under the interface |

    ```toml
    [bsdfs.red_plastic]
    type = "dichromatic"
    body_reflectance = [0.7, 0.1, 0.1]
    roughness = 0.1
    ior = 1.5
    ```
    """

    body_reflectance: object = param(
        (0.5, 0.5, 0.5),
        kind="rgb_or_texture",
        doc="body colour rho, or a texture of it",
        min=0.0,
        max=1.0,
    )
    roughness: object = param(
        0.1, kind="float", doc="GGX alpha of the interface", min=0.001, max=1.0
    )
    ior: object = param(
        1.5,
        kind="float",
        doc="refractive index of the body under the interface (outside is 1)",
        min=1.0,
    )

    def _upper(self, wo, wi):
        sign = side_sign(wo)
        return flip_z(wo, sign), flip_z(wi, sign)

    def coupling_table(self):
        """(mu_nodes, E(mu_nodes), E_avg): the interface albedo table and its cosine mean."""
        mu_nodes, e_nodes = interface_albedo_table(self.roughness, self.ior)
        return mu_nodes, e_nodes, cosine_weighted_mean(mu_nodes, e_nodes)

    def interface_albedo(self, cos_theta):
        """E(|cos theta|) of the interface lobe (the table, interpolated linearly)."""
        mu_nodes, e_nodes, _ = self.coupling_table()
        return jnp.interp(jnp.abs(cos_theta), mu_nodes, e_nodes)

    def _p_spec(self, e_o, batch):
        wb = jnp.mean(rgb(self.body_reflectance, batch), axis=-1) * (1.0 - e_o)
        total = e_o + wb
        return jnp.where(total > 0.0, e_o / jnp.where(total > 0.0, total, 1.0), 0.5)

    def _eval(self, wo, wi, table):
        batch = wo.shape[:-1]
        mu_nodes, e_nodes, e_avg = table
        wo_up, wi_up = self._upper(wo, wi)
        spec, wo_dot_h = specular_term("ggx", wo_up, wi_up, self.roughness)
        f_spec = fresnel_dielectric(wo_dot_h, self.ior) * spec
        e_o = jnp.interp(jnp.abs(wo[..., 2]), mu_nodes, e_nodes)
        e_i = jnp.interp(jnp.abs(wi[..., 2]), mu_nodes, e_nodes)
        body = (1.0 - e_o) * (1.0 - e_i) * safe_divide(INV_PI, 1.0 - e_avg)
        f = rgb(self.body_reflectance, batch) * body[..., None] + f_spec[..., None]
        return jnp.where(same_side(wo, wi)[..., None], f, 0.0)

    def _pdf(self, wo, wi, table):
        batch = wo.shape[:-1]
        mu_nodes, e_nodes, _ = table
        wo_up, wi_up = self._upper(wo, wi)
        p_spec = self._p_spec(jnp.interp(jnp.abs(wo[..., 2]), mu_nodes, e_nodes), batch)
        h = normalize(wo_up + wi_up)
        pdf_spec = safe_divide(
            mf.ggx_g1(wo_up, self.roughness) * mf.ggx_d(h, self.roughness), 4.0 * wo_up[..., 2]
        )
        p = p_spec * pdf_spec + (1.0 - p_spec) * jnp.abs(wi[..., 2]) * INV_PI
        return jnp.where(same_side(wo, wi), p, 0.0)

    def eval(self, wo, wi):
        return self._eval(wo, wi, self.coupling_table())

    def pdf(self, wo, wi):
        return self._pdf(wo, wi, self.coupling_table())

    def sample(self, wo, u):
        batch = wo.shape[:-1]
        table = self.coupling_table()  # once: eval and pdf below share it
        mu_nodes, e_nodes, _ = table
        sign = side_sign(wo)
        wo_up = flip_z(wo, sign)
        e_o = jnp.interp(jnp.abs(wo[..., 2]), mu_nodes, e_nodes)
        h = mf.sample_ggx_visible_normal(wo_up, u[..., :2], self.roughness)
        wi_spec = reflect(wo_up, h)
        wi_diff = square_to_cosine_hemisphere(u[..., :2])
        wi_up = jnp.where((u[..., 2] < self._p_spec(e_o, batch))[..., None], wi_spec, wi_diff)
        wi = flip_z(wi_up, sign)
        pdf = self._pdf(wo, wi, table)
        weight = self._eval(wo, wi, table) * safe_divide(jnp.abs(wi[..., 2]), pdf)[..., None]
        return BSDFSample(wi=wi, weight=weight, pdf=pdf, is_delta=jnp.zeros(batch, dtype=bool))
