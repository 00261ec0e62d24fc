"""mitsuba's rectangle: the square [-1, 1]^2 of the object z = 0 plane, mapped by ``to_world``."""

from __future__ import annotations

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
    length,
    object_z0_normal,
    object_z0_plane_coordinates,
    plane_area_factor,
    segment_distance,
    translation,
)


def _uv(x, y):
    """((x + 1) / 2, (y + 1) / 2) (*b, 2) of object-plane coordinates, unclipped."""
    return 0.5 * (jnp.stack([x, y], axis=-1) + 1.0)


@register("shape", "rectangle")
@pytree_dataclass
class Rectangle(AbstractShape):
    """A parallelogram: the object square [-1, 1]^2 x {0}, normal +z, mapped by ``to_world``.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``to_world`` | transform | identity | world_from_object, any invertible affine map |
    | ``flip_normals`` | bool (static) | false | report the object -z side as the normal |

    ```toml
    [[shapes]]
    type = "rectangle"
    to_world = [{translate = [0, 0.99, 0]}, {rotate = {axis = [1, 0, 0], angle = "90 deg"}},
                {scale = [0.23, 0.19, 1]}]
    ```

    Rays hit it from either side; the normal is always the world image of object +z (by the
    inverse transpose), negated with ``flip_normals``. ``uv`` = ((x + 1) / 2, (y + 1) / 2) of the
    object-space hit (mitsuba's). Area = 4 |A e_x x A e_y| for the linear part A of to_world.
    """

    to_world: object = param(IDENTITY, kind="transform", doc="world_from_object 4x4 matrix")
    flip_normals: bool = param(
        False, kind="bool", doc="report the object -z side as the normal", static=True
    )

    def _world_normal(self, shape):
        return object_z0_normal(as_matrix(self.to_world), self.flip_normals, shape)

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss."""
        return intersect_object_z0_region(
            as_matrix(self.to_world),
            self.flip_normals,
            origin,
            direction,
            t_min,
            inside=lambda p: (jnp.abs(p[..., 0]) <= 1.0) & (jnp.abs(p[..., 1]) <= 1.0),
            uv_of=lambda p: _uv(p[..., 0], p[..., 1]),
        )

    @jax.jit
    def sample_area(self, u):
        """Uniform point from ``u`` (*b, 2): object (2 u0 - 1, 2 u1 - 1, 0) mapped to world,
        uniform in world too (affine map: constant area Jacobian). (position, normal, 1/area)."""
        u = jnp.asarray(u, dtype=jnp.float64)
        p_object = jnp.concatenate([2.0 * u - 1.0, jnp.zeros_like(u[..., :1])], axis=-1)
        position = apply_point(as_matrix(self.to_world), p_object)
        pdf = jnp.broadcast_to(1.0 / self.area(), u.shape[:-1])
        return position, self._world_normal(position.shape), pdf

    def area(self):
        """4 |A e_x x A e_y|."""
        return 4.0 * plane_area_factor(as_matrix(self.to_world), 0, 1)

    def bounding_sphere(self):
        """(center (3,), radius), world space: the image of the object origin and the longer
        half-diagonal max(|A e_x + A e_y|, |A e_x - A e_y|) (the smallest enclosing sphere of a
        parallelogram)."""
        m = as_matrix(self.to_world)
        c0, c1 = m[:3, 0], m[:3, 1]
        return translation(m), jnp.maximum(length(c0 + c1), length(c0 - c1))

    @jax.jit
    def level(self, position):
        """Signed world distance (*b,) of world points (*b, 3) to the rectangle's plane,
        positive on the side of the geometric normal (object +z, before ``flip_normals``);
        world lengths (scene units, or M). Its zero set is the whole plane: see
        :meth:`level_where`."""
        return object_z0_plane_coordinates(as_matrix(self.to_world), position)[2]

    @jax.jit
    def level_where(self, position):
        """(*b,) bool: the foot of the perpendicular from ``position`` (*b, 3) to the plane is
        on the rectangle, |x|, |y| <= 1 + 1e-9 in object coordinates."""
        u, v, _ = object_z0_plane_coordinates(as_matrix(self.to_world), position)
        limit = 1.0 + EDGE_TOLERANCE
        return (jnp.abs(u) <= limit) & (jnp.abs(v) <= limit)

    @jax.jit
    def distance_bound(self, position):
        """The world distance (*b,) to the parallelogram itself (not its plane), exact for
        any affine to_world: |h|, the distance to the plane, where the foot of the perpendicular
        is on the parallelogram, and otherwise the distance to the nearest of its four edges."""
        m = as_matrix(self.to_world)
        position = jnp.asarray(position, dtype=jnp.float64)
        u, v, h = object_z0_plane_coordinates(m, position)
        corners = [
            apply_point(m, jnp.array(c))
            for c in ((-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (1.0, 1.0, 0.0), (-1.0, 1.0, 0.0))
        ]
        to_edges = jnp.min(
            jnp.stack([segment_distance(position, corners[k], corners[k - 1]) for k in range(4)]),
            axis=0,
        )
        over = (jnp.abs(u) <= 1.0) & (jnp.abs(v) <= 1.0)
        return jnp.where(over, jnp.abs(h), to_edges)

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
