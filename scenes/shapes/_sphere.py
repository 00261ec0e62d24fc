"""A sphere given by its centre and radius (world space, scene length units)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from geodesic import AbstractShape, SurfaceHit
from geodesic.rendering import dot
from metrics import pytree_dataclass

from .._registry import param, register
from ._affine import as_vec3, miss_normal


def _uv(outward):
    """(phi / 2 pi, theta / pi) of unit outward directions (*b, 3) (see the class)."""
    phi = jnp.arctan2(outward[..., 1], outward[..., 0])
    phi = jnp.where(phi < 0, phi + 2.0 * math.pi, phi)
    theta = jnp.arccos(jnp.clip(outward[..., 2], -1.0, 1.0))
    return jnp.stack([phi / (2.0 * math.pi), theta / math.pi], axis=-1)


def _length(v):
    """|v| over the last axis, with a finite gradient at v = 0 (the centre)."""
    r2 = dot(v, v)
    return jnp.where(r2 > 0, jnp.sqrt(jnp.where(r2 > 0, r2, 1.0)), 0.0)


@register("shape", "sphere")
@pytree_dataclass
class Sphere(AbstractShape):
    """A sphere; outward normal (x - center) / radius unless ``flip_normals``.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``center`` | vec3 | (0, 0, 0) | centre, world space |
    | ``radius`` | float | 1 | radius (> 0) |
    | ``flip_normals`` | bool (static) | false | report inward normals (e.g. a light seen from inside) |

    ```toml
    [[shapes]]
    type = "sphere"
    center = [0, 1, 0]
    radius = 0.5
    ```

    ``uv`` = (phi / 2 pi, theta / pi) of the outward direction from the centre, phi = atan2(y, x)
    in [0, 2 pi) and theta = acos(z) (mitsuba's sphere parameterisation, world axes).

    The intersection is the numerically robust form of Haines, Guenther & Akenine-Moeller,
    "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems (2019), ch. 7: the
    discriminant as r^2 - |f - (f.d/d.d) d|^2 (no cancellation of two large squares when the
    sphere is small and far) and the roots as c/q and q/a with q = -(b + sign(b) sqrt(disc))
    (Press et al., Numerical Recipes, sec. 5.6), so neither root suffers cancellation.
    """

    center: object = param((0.0, 0.0, 0.0), kind="vec3", doc="centre of the sphere (world space)")
    radius: object = param(1.0, kind="float", doc="radius (> 0)", min=0.0)
    flip_normals: bool = param(
        False, kind="bool", doc="report inward-pointing normals", static=True
    )

    def _sign(self):
        return -1.0 if self.flip_normals else 1.0

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss."""
        origin = jnp.asarray(origin, dtype=jnp.float64)
        direction = jnp.asarray(direction, dtype=jnp.float64)
        radius = jnp.asarray(self.radius, dtype=jnp.float64)
        f = origin - as_vec3(self.center, origin)
        a = dot(direction, direction)
        b = dot(f, direction)  # half the usual b
        c = dot(f, f) - radius**2
        a_safe = jnp.where(a > 0, a, 1.0)
        # RTG ch. 7: disc/a = r^2 - |f - (b/a) d|^2, the perpendicular distance computed directly
        perpendicular = f - (b / a_safe)[..., None] * direction
        disc = a * (radius**2 - dot(perpendicular, perpendicular))
        has_roots = (disc >= 0) & (a > 0)
        q = -(b + jnp.where(b >= 0, 1.0, -1.0) * jnp.sqrt(jnp.maximum(disc, 0.0)))
        q_safe = jnp.where(q != 0, q, 1.0)
        # q = 0 only if b = 0 and disc = 0: a ray tangent at its own origin (c = 0, both roots 0)
        root_c = jnp.where(q != 0, c / q_safe, 0.0)
        root_q = q / a_safe
        t_near = jnp.minimum(root_c, root_q)
        t_far = jnp.maximum(root_c, root_q)
        t = jnp.where(t_near > t_min, t_near, jnp.where(t_far > t_min, t_far, jnp.inf))
        t = jnp.where(has_roots, t, jnp.inf)
        hit = jnp.isfinite(t)
        t_safe = jnp.where(hit, t, 0.0)
        outward = (f + t_safe[..., None] * direction) / jnp.where(radius > 0, radius, 1.0)
        # unit to rounding; renormalise so |n| = 1 to 1e-16 whatever the radius
        outward = outward / jnp.sqrt(jnp.maximum(dot(outward, outward), 1e-300))[..., None]
        outward = jnp.where(hit[..., None], outward, miss_normal(origin.shape))
        uv = jnp.where(hit[..., None], _uv(outward), 0.0)
        return SurfaceHit(t=t, normal=self._sign() * outward, uv=uv)

    @jax.jit
    def sample_area(self, u):
        """Uniform point from ``u`` (*b, 2): z = 1 - 2 u0, phi = 2 pi u1 (Archimedes' theorem:
        equal z-intervals have equal area). Returns (position, normal, pdf_area = 1/area)."""
        u = jnp.asarray(u, dtype=jnp.float64)
        z = 1.0 - 2.0 * u[..., 0]
        r_xy = jnp.sqrt(jnp.maximum(0.0, 1.0 - z * z))
        phi = 2.0 * math.pi * u[..., 1]
        outward = jnp.stack([r_xy * jnp.cos(phi), r_xy * jnp.sin(phi), z], axis=-1)
        radius = jnp.asarray(self.radius, dtype=jnp.float64)
        position = as_vec3(self.center, outward) + radius * outward
        pdf = jnp.broadcast_to(1.0 / self.area(), z.shape)
        return position, self._sign() * outward, pdf

    def area(self):
        """4 pi r^2."""
        return 4.0 * math.pi * jnp.asarray(self.radius, dtype=jnp.float64) ** 2

    def bounding_sphere(self):
        """(center (3,), radius): the sphere itself (world space)."""
        return (
            jnp.reshape(jnp.asarray(self.center, dtype=jnp.float64), (3,)),
            jnp.asarray(self.radius, dtype=jnp.float64),
        )

    @jax.jit
    def level(self, position):
        """Signed distance |x - center| - radius (*b,) of world points (*b, 3): negative
        inside, world lengths (scene units, or M). The same with ``flip_normals``."""
        position = jnp.asarray(position, dtype=jnp.float64)
        return _length(position - as_vec3(self.center, position)) - jnp.asarray(
            self.radius, dtype=jnp.float64
        )

    @jax.jit
    def level_where(self, position):
        """All True (*b,): the whole zero set of :meth:`level` is the sphere."""
        return jnp.ones(jnp.shape(position)[:-1], dtype=bool)

    @jax.jit
    def distance_bound(self, position):
        """The exact world distance | |x - center| - radius | (*b,) to the sphere."""
        return jnp.abs(self.level(position))

    @jax.jit
    def surface_at(self, position) -> SurfaceHit:
        """t = 0, normal = +-(x - center) / |x - center| (- with ``flip_normals``) and its uv,
        as :meth:`intersect` reports them at a hit x; at the centre itself normal (0, 0, 1)."""
        position = jnp.asarray(position, dtype=jnp.float64)
        f = position - as_vec3(self.center, position)
        r = _length(f)
        outward = jnp.where(
            (r > 0)[..., None], f / jnp.where(r > 0, r, 1.0)[..., None], miss_normal(position.shape)
        )
        return SurfaceHit(
            t=jnp.zeros(position.shape[:-1]), normal=self._sign() * outward, uv=_uv(outward)
        )
