"""A plugin written against the public API only renders like a built-in.

The BSDF below imports nothing private (``geodesic``, ``metrics``, ``scenes`` faces only, as a
user's package would): a grey two-sided Lambertian of albedo 0.5 sampled uniformly over the
hemisphere (not by cosine, so its sample weights are not constant, unlike the built-in), put in
the furnace preset's sphere. Independent number: the furnace's closed form, every pixel
Le / (1 - albedo) = 1 (the Neumann series of the closed sphere).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

import geodesic
import metrics
import scenes


@scenes.register("bsdf", "public_api_grey")
@metrics.pytree_dataclass
class PublicApiGrey(geodesic.AbstractBSDF):
    """Grey Lambertian, f = albedo / pi, two-sided, sampled uniformly on the hemisphere."""

    albedo: object = scenes.param(0.5, kind="float", doc="albedo", min=0.0, max=1.0)

    def _same_side(self, wo, wi):
        return wo[..., 2] * wi[..., 2] > 0.0

    def eval(self, wo, wi):
        f = jnp.where(self._same_side(wo, wi), self.albedo / math.pi, 0.0)
        return jnp.broadcast_to(f[..., None], wo.shape)

    def pdf(self, wo, wi):
        return jnp.where(self._same_side(wo, wi), 1.0 / (2.0 * math.pi), 0.0)

    def sample(self, wo, u):
        z = u[..., 0]
        radius = jnp.sqrt(jnp.maximum(0.0, 1.0 - z * z))
        phi = 2.0 * math.pi * u[..., 1]
        side = jnp.where(wo[..., 2] >= 0.0, 1.0, -1.0)
        wi = jnp.stack([radius * jnp.cos(phi), radius * jnp.sin(phi), side * z], axis=-1)
        pdf = self.pdf(wo, wi)
        cos = jnp.abs(wi[..., 2])
        weight = self.eval(wo, wi) * (cos / jnp.where(pdf > 0, pdf, 1.0))[..., None]
        return geodesic.BSDFSample(
            wi=wi, weight=weight, pdf=pdf, is_delta=jnp.zeros(wo.shape[:-1], dtype=bool)
        )


def test_a_public_api_plugin_renders_the_furnace():
    scene = scenes.load(
        "furnace",
        overrides=[
            'shapes[0].bsdf={type = "public_api_grey", albedo = 0.5}',
            "camera.width=8",
            "camera.height=8",
            "render.spp=32",
        ],
    )
    assert isinstance(scene.objects[0].bsdf, PublicApiGrey)
    image = geodesic.render(scene)
    mean = float(np.mean(image.channels["R"]))
    # the error of the frame's mean from the pixels' own variance estimates
    sigma = math.sqrt(float(np.sum(image.channels["variance.R"]))) / image.channels["R"].size
    assert sigma > 0
    assert abs(mean - 1.0) < 4 * sigma + 1e-12, (mean, sigma)
