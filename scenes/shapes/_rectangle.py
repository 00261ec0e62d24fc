"""mitsuba's rectangle: the square [-1, 1]^2 of the object z = 0 plane, mapped by ``to_world``."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from geodesic._base import AbstractShape, SurfaceHit
from metrics import pytree_dataclass

from .._registry import param, register
from ._affine import (IDENTITY, apply_point, as_matrix, intersect_object_z0_region, length,
                      object_z0_normal, plane_area_factor, translation)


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
    flip_normals: bool = param(False, kind="bool", doc="report the object -z side as the normal",
                               static=True)

    def _world_normal(self, shape):
        return object_z0_normal(as_matrix(self.to_world), self.flip_normals, shape)

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss."""
        return intersect_object_z0_region(
            as_matrix(self.to_world), self.flip_normals, origin, direction, t_min,
            inside=lambda p: (jnp.abs(p[..., 0]) <= 1.0) & (jnp.abs(p[..., 1]) <= 1.0),
            uv_of=lambda p: 0.5 * (p[..., :2] + 1.0))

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
