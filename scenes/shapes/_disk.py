"""mitsuba's disk (radius 1 in the object z = 0 plane), with an optional hole: an annulus."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from geodesic import AbstractShape, SurfaceHit
from metrics import pytree_dataclass

from .._registry import param, register
from ._affine import (
    EDGE_TOLERANCE,
    IDENTITY,
    apply_point,
    as_matrix,
    intersect_object_z0_region,
    object_z0_normal,
    object_z0_plane_coordinates,
    plane_area_factor,
    plane_singular_values,
    translation,
)


def _uv(x, y):
    """(r, phi / 2 pi) (*b, 2) of object-plane coordinates, phi = atan2(y, x) in [0, 2 pi)."""
    phi = jnp.arctan2(y, x)
    phi = jnp.where(phi < 0, phi + 2.0 * math.pi, phi)
    return jnp.stack([jnp.hypot(x, y), phi / (2.0 * math.pi)], axis=-1)


@register("shape", "disk")
@pytree_dataclass
class Disk(AbstractShape):
    """The object annulus inner_radius <= sqrt(x^2 + y^2) <= 1, z = 0, normal +z, mapped by
    ``to_world``.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``inner_radius`` | float | 0 | radius of the hole, object units, 0 <= r_i < 1 |
    | ``to_world`` | transform | identity | world_from_object, any invertible affine map |
    | ``flip_normals`` | bool (static) | false | report the object -z side as the normal |

    ```toml
    [[shapes]]
    type = "disk"
    inner_radius = 0.3
    to_world = [{translate = [0, 1, 0]}, {rotate = {axis = [1, 0, 0], angle = "90 deg"}},
                {scale = 0.5}]
    ```

    ``uv`` = (r, phi / 2 pi) in object space, phi = atan2(y, x) in [0, 2 pi) (mitsuba's disk).
    Area = pi (1 - r_i^2) |A e_x x A e_y|. Sampling is exact for any affine to_world, non-uniform
    scale included: the annulus is sampled uniformly in object space (r = sqrt(r_i^2 + u0 (1 -
    r_i^2)), phi = 2 pi u1) and the map's area Jacobian |A e_x x A e_y| is the same everywhere in
    the plane, so the world density is the constant 1/area (under a non-uniform scale the
    world shape is an elliptical annulus, and that is what is sampled).
    """

    inner_radius: object = param(
        0.0, kind="float", doc="radius of the hole (object units, < 1)", min=0.0, max=1.0
    )
    to_world: object = param(IDENTITY, kind="transform", doc="world_from_object 4x4 matrix")
    flip_normals: bool = param(
        False, kind="bool", doc="report the object -z side as the normal", static=True
    )

    def _world_normal(self, shape):
        return object_z0_normal(as_matrix(self.to_world), self.flip_normals, shape)

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss."""
        inner = jnp.asarray(self.inner_radius, dtype=jnp.float64)

        def inside(p):
            r2 = p[..., 0] ** 2 + p[..., 1] ** 2
            return (r2 <= 1.0) & (r2 >= inner**2)

        return intersect_object_z0_region(
            as_matrix(self.to_world),
            self.flip_normals,
            origin,
            direction,
            t_min,
            inside,
            lambda p: _uv(p[..., 0], p[..., 1]),
        )

    @jax.jit
    def sample_area(self, u):
        """Uniform point on the annulus from ``u`` (*b, 2) (inverse CDF of the radius, see the
        class docstring). Returns (position, normal, pdf_area = 1/area)."""
        u = jnp.asarray(u, dtype=jnp.float64)
        inner2 = jnp.asarray(self.inner_radius, dtype=jnp.float64) ** 2
        r = jnp.sqrt(inner2 + u[..., 0] * (1.0 - inner2))
        phi = 2.0 * math.pi * u[..., 1]
        p_object = jnp.stack([r * jnp.cos(phi), r * jnp.sin(phi), jnp.zeros_like(r)], axis=-1)
        position = apply_point(as_matrix(self.to_world), p_object)
        pdf = jnp.broadcast_to(1.0 / self.area(), r.shape)
        return position, self._world_normal(position.shape), pdf

    def area(self):
        """pi (1 - r_i^2) |A e_x x A e_y|."""
        inner2 = jnp.asarray(self.inner_radius, dtype=jnp.float64) ** 2
        return math.pi * (1.0 - inner2) * plane_area_factor(as_matrix(self.to_world), 0, 1)

    def bounding_sphere(self):
        """(center (3,), radius), world space: the image of the object origin and the world
        semi-major axis of the (elliptical) rim, the largest singular value of [A e_x, A e_y]
        (the smallest enclosing sphere of the ellipse)."""
        m = as_matrix(self.to_world)
        return translation(m), plane_singular_values(m)[1]

    @jax.jit
    def level(self, position):
        """Signed world distance (*b,) of world points (*b, 3) to the disk's plane, positive
        on the side of the geometric normal (object +z, before ``flip_normals``); world lengths
        (scene units, or M). Its zero set is the whole plane: see :meth:`level_where`."""
        return object_z0_plane_coordinates(as_matrix(self.to_world), position)[2]

    @jax.jit
    def level_where(self, position):
        """(*b,) bool: the foot of the perpendicular from ``position`` (*b, 3) to the plane is
        on the annulus, inner_radius - 1e-9 <= r <= 1 + 1e-9 in object coordinates."""
        u, v, _ = object_z0_plane_coordinates(as_matrix(self.to_world), position)
        r = jnp.hypot(u, v)
        inner = jnp.asarray(self.inner_radius, dtype=jnp.float64)
        return (r <= 1.0 + EDGE_TOLERANCE) & (r >= inner - EDGE_TOLERANCE)

    @jax.jit
    def distance_bound(self, position):
        """A lower bound (*b,) of the world distance to the annulus (not its plane):
        sqrt(h^2 + (sigma_min e)^2) for the distance h to the plane, the object-space distance
        e = max(r - 1, inner_radius - r, 0) from the foot of the perpendicular to the annulus,
        and the smallest singular value sigma_min of [A e_x, A e_y] (exact for a circular disk,
        within the ratio of the in-plane singular values for an elliptical one)."""
        m = as_matrix(self.to_world)
        u, v, h = object_z0_plane_coordinates(m, position)
        r = jnp.hypot(u, v)
        inner = jnp.asarray(self.inner_radius, dtype=jnp.float64)
        e = jnp.maximum(jnp.maximum(r - 1.0, inner - r), 0.0)
        return jnp.hypot(h, plane_singular_values(m)[0] * e)

    @jax.jit
    def surface_at(self, position) -> SurfaceHit:
        """t = 0, the reported normal and the uv of the foot of the perpendicular (clipped to
        [0, 1]), as :meth:`intersect` reports them at a hit."""
        position = jnp.asarray(position, dtype=jnp.float64)
        u, v, _ = object_z0_plane_coordinates(as_matrix(self.to_world), position)
        return SurfaceHit(
            t=jnp.zeros(position.shape[:-1]),
            normal=self._world_normal(position.shape),
            uv=jnp.clip(_uv(u, v), 0.0, 1.0),
        )
