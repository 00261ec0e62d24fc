"""Ideal diffuse (Lambertian) reflection."""

from __future__ import annotations

from typing import final

import jax.numpy as jnp

from geodesic import AbstractBSDF, BSDFSample
from metrics import pytree_dataclass
from scenes._registry import param, register

from ._sampling import INV_PI, flip_z, rgb, same_side, side_sign, square_to_cosine_hemisphere


@register("bsdf", "lambertian")
@pytree_dataclass
@final
class Lambertian(AbstractBSDF):
    r"""Ideal diffuse reflection, f_r = rho / pi (Lambert 1760), two-sided.

    Sampled by Malley's method (cosine-weighted hemisphere through Shirley & Chiu's concentric
    map), so pdf = |cos theta_i| / pi and every sample has weight exactly rho.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | reflectance | rgb or texture, 0..1 | 0.5 | albedo rho per channel |

    ```toml
    [bsdfs.white]
    type = "lambertian"
    reflectance = [0.8, 0.8, 0.8]
    ```

    ``reflectance`` may be a texture (scenes/textures), e.g. ``reflectance = { type =
    "bitmap", file = "../data/ocean_planet.png" }`` or ``{ type = "checkerboard", color0 =
    [0.8, 0.8, 0.8], color1 = [0.1, 0.1, 0.1], frequency = 8 }``; renderers then evaluate
    ``at_surface(uv, duv)``, a Lambertian whose reflectance is one row (n, 3) per hit, before
    eval / pdf / sample.
    """

    reflectance: object = param(
        (0.5, 0.5, 0.5),
        kind="rgb_or_texture",
        doc="albedo rho per channel, or a texture of it",
        min=0.0,
        max=1.0,
    )

    def eval(self, wo, wi):
        rho = rgb(self.reflectance, wo.shape[:-1])
        return jnp.where(same_side(wo, wi)[..., None], rho * INV_PI, 0.0)

    def pdf(self, wo, wi):
        return jnp.where(same_side(wo, wi), jnp.abs(wi[..., 2]) * INV_PI, 0.0)

    def sample(self, wo, u):
        wi = flip_z(square_to_cosine_hemisphere(u[..., :2]), side_sign(wo))
        ok = same_side(wo, wi)
        rho = rgb(self.reflectance, wo.shape[:-1])
        return BSDFSample(
            wi=wi,
            weight=jnp.where(ok[..., None], rho, 0.0),
            pdf=self.pdf(wo, wi),
            is_delta=jnp.zeros(wo.shape[:-1], dtype=bool),
        )
