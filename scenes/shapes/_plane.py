"""An infinite plane through a point with a given normal (world space)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from geodesic import AbstractShape, SurfaceHit
from geodesic.rendering import dot, normalize, orthonormal_basis
from metrics import pytree_dataclass

from .._registry import param, register
from ._affine import as_vec3, miss_normal


def _uv(offset, n):
    """Fractional parts (*b, 2) of ``offset`` = x - point (*b, 3) along the tangents of the
    unit normal ``n`` (*b, 3) (see the class)."""
    s, tangent = orthonormal_basis(n)
    uv = jnp.stack([dot(offset, s), dot(offset, tangent)], axis=-1)
    return uv - jnp.floor(uv)


@register("shape", "plane")
@pytree_dataclass
class Plane(AbstractShape):
    """The infinite plane {x : (x - point) . normal = 0}.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``point`` | vec3 | (0, 0, 0) | a point on the plane (world space) |
    | ``normal`` | vec3 | (0, 0, 1) | its normal (normalised here; must be non-zero) |
    | ``flip_normals`` | bool (static) | false | report -normal |

    ```toml
    [[shapes]]
    type = "plane"
    point = [0, -1, 0]
    normal = [0, 1, 0]
    ```

    Rays hit it from either side; the reported normal is always ``normal`` (or its negative
    with ``flip_normals``). ``uv`` tiles the plane with period 1 scene unit: the fractional
    parts of the hit's coordinates along the tangents (s, t) of ``geodesic.rendering._vec.orthonormal_basis``.

    A plane has infinite area, so it **cannot be an emitter**: ``area()`` is +inf and
    ``sample_area`` returns ``point`` with pdf_area = 0 (a zero-weight sample, never NaN).
    """

    point: object = param((0.0, 0.0, 0.0), kind="vec3", doc="a point on the plane (world space)")
    normal: object = param((0.0, 0.0, 1.0), kind="vec3", doc="normal of the plane (non-zero)")
    flip_normals: bool = param(False, kind="bool", doc="report the opposite normal", static=True)

    def _unit_normal(self, like):
        n = normalize(jnp.asarray(self.normal, dtype=jnp.float64))
        return as_vec3((-1.0 if self.flip_normals else 1.0) * n, like)

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss (behind,
        parallel, or a zero normal)."""
        origin = jnp.asarray(origin, dtype=jnp.float64)
        direction = jnp.asarray(direction, dtype=jnp.float64)
        n = as_vec3(normalize(jnp.asarray(self.normal, dtype=jnp.float64)), origin)
        to_plane = as_vec3(self.point, origin) - origin
        denom = dot(direction, n)
        t = dot(to_plane, n) / jnp.where(denom != 0, denom, 1.0)
        hit = (denom != 0) & jnp.isfinite(t) & (t > t_min)
        t = jnp.where(hit, t, jnp.inf)
        t_safe = jnp.where(hit, t, 0.0)
        offset = t_safe[..., None] * direction - to_plane  # hit - point
        uv = jnp.where(hit[..., None], _uv(offset, n), 0.0)
        normal = jnp.where(hit[..., None], self._unit_normal(origin), miss_normal(origin.shape))
        return SurfaceHit(t=t, normal=normal, uv=uv)

    @jax.jit
    def sample_area(self, u):
        """Not samplable: returns (point, normal, 0) for each ``u`` (*b, 2) (see the class)."""
        u = jnp.asarray(u, dtype=jnp.float64)
        like = jnp.zeros(u.shape[:-1] + (3,))
        return as_vec3(self.point, like), self._unit_normal(like), jnp.zeros(u.shape[:-1])

    def area(self):
        """+inf."""
        return jnp.asarray(jnp.inf)

    def bounding_sphere(self):
        """(``point`` (3,), +inf): an unbounded shape."""
        return (
            jnp.reshape(jnp.asarray(self.point, dtype=jnp.float64), (3,)),
            jnp.asarray(jnp.inf, dtype=jnp.float64),
        )

    @jax.jit
    def level(self, position):
        """Signed distance (x - point) . normal / |normal| (*b,) of world points (*b, 3):
        positive on the side ``normal`` points to, whatever ``flip_normals``; world lengths
        (scene units, or M)."""
        position = jnp.asarray(position, dtype=jnp.float64)
        n = as_vec3(normalize(jnp.asarray(self.normal, dtype=jnp.float64)), position)
        return dot(position - as_vec3(self.point, position), n)

    @jax.jit
    def level_where(self, position):
        """All True (*b,): the whole zero set of :meth:`level` is the plane."""
        return jnp.ones(jnp.shape(position)[:-1], dtype=bool)

    @jax.jit
    def distance_bound(self, position):
        """The exact world distance |level| (*b,) to the plane."""
        return jnp.abs(self.level(position))

    @jax.jit
    def surface_at(self, position) -> SurfaceHit:
        """t = 0, the reported normal (``normal``, or its negative with ``flip_normals``) and
        the tiling uv of the point, as :meth:`intersect` reports them at a hit."""
        position = jnp.asarray(position, dtype=jnp.float64)
        n = as_vec3(normalize(jnp.asarray(self.normal, dtype=jnp.float64)), position)
        uv = _uv(position - as_vec3(self.point, position), n)
        return SurfaceHit(
            t=jnp.zeros(position.shape[:-1]), normal=self._unit_normal(position), uv=uv
        )
