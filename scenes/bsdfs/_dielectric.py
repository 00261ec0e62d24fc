"""A smooth dielectric interface (glass): Fresnel reflection and Snell refraction."""

from __future__ import annotations

from typing import ClassVar, final

import jax.numpy as jnp

from geodesic import AbstractBSDF, BSDFSample
from metrics import pytree_dataclass
from scenes._registry import param, register

from ._fresnel import fresnel_dielectric_sp
from ._sampling import reflect_about_normal


def refract_about_normal(wo, eta, cos_theta_t):
    """Snell refraction of ``wo`` through the interface z = 0 (Whitted 1980; pbrt v4 eq. 9.4).

    ``eta`` (*b,) is the relative index n_t / n_o of the side entered over wo's side and
    ``cos_theta_t`` (*b,) > 0 the refracted cosine; the result points away from the surface
    on the other side: wi = -wo / eta + (|cos_o| / eta - cos_t) n, n = sign(wo.z) z.
    """
    sign = jnp.where(wo[..., 2] >= 0.0, 1.0, -1.0)
    inv_eta = 1.0 / eta
    tangential = -wo[..., :2] * inv_eta[..., None]
    return jnp.concatenate([tangential, (-sign * cos_theta_t)[..., None]], axis=-1)


@register("bsdf", "dielectric")
@pytree_dataclass
@final
class Dielectric(AbstractBSDF):
    r"""Smooth glass (Whitted, "An improved illumination model for shaded display", CACM 23(6),
    1980): specular reflection with the exact unpolarised Fresnel reflectance F = (R_s + R_p)/2
    and Snell refraction with 1 - F, total internal reflection included.

    The side wo.z > 0 is outside (``ext_ior``), wo.z < 0 inside (``int_ior``). ``sample``
    reflects with probability F and refracts otherwise, so a reflection has weight 1 and a
    refraction weight 1 / eta'^2, where eta' = n_(wi side) / n_(wo side) = n_t / n_o, the
    ratio for the direction the light comes from: radiance is carried as L / n^2
    ("Radiance" transport mode of pbrt v4, sec. 9.5.2, eq. 9.21; Veach's thesis sec. 5.2).
    Paths of importance (light tracing) would drop that factor. The pdf is a nominal 1 and
    ``is_delta`` is true; ``eval`` and ``pdf`` are 0. At wo.z == 0 the weight is 0.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | int_ior | float >= 1 | 1.5 | refractive index inside (z < 0) |
    | ext_ior | float >= 1 | 1.0 | refractive index outside (z > 0) |

    ```toml
    [bsdfs.glass]
    type = "dielectric"
    int_ior = 1.5
    ext_ior = 1.0
    ```
    """

    is_delta_only: ClassVar[bool] = True

    int_ior: object = param(
        1.5, kind="float", doc="refractive index inside (normal points out)", min=1.0
    )
    ext_ior: object = param(1.0, kind="float", doc="refractive index outside", min=1.0)

    def eval(self, wo, wi):
        return jnp.zeros(wo.shape[:-1] + (3,))

    def pdf(self, wo, wi):
        return jnp.zeros(wo.shape[:-1])

    def reflectance(self, cos_theta_o):
        """Unpolarised Fresnel reflectance F for light leaving along wo, (*b,)."""
        r_s, r_p, _ = fresnel_dielectric_sp(cos_theta_o, self.int_ior / self.ext_ior)
        return 0.5 * (r_s + r_p)

    def sample(self, wo, u):
        batch = wo.shape[:-1]
        eta = jnp.asarray(self.int_ior / self.ext_ior, dtype=jnp.float64)
        cos_o = wo[..., 2]
        r_s, r_p, cos_t = fresnel_dielectric_sp(cos_o, eta)
        fresnel = 0.5 * (r_s + r_p)
        eta_t_over_o = jnp.where(cos_o >= 0.0, eta, 1.0 / eta)
        eta_t_over_o = jnp.broadcast_to(eta_t_over_o, batch)
        is_reflection = u[..., 0] < fresnel
        wi = jnp.where(
            is_reflection[..., None],
            reflect_about_normal(wo),
            refract_about_normal(wo, eta_t_over_o, cos_t),
        )
        scale = jnp.where(is_reflection, 1.0, 1.0 / (eta_t_over_o * eta_t_over_o))
        scale = jnp.where(cos_o != 0.0, scale, 0.0)
        weight = jnp.broadcast_to(scale[..., None], batch + (3,))
        return BSDFSample(
            wi=wi,
            weight=weight,
            pdf=jnp.where(cos_o != 0.0, 1.0, 0.0),
            is_delta=jnp.ones(batch, dtype=bool),
        )
