"""mitsuba's cube: the object box [-1, 1]^3 mapped by ``to_world`` (a parallelepiped)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from geodesic import AbstractShape, SurfaceHit
from metrics import pytree_dataclass

from .._registry import param, register
from ._affine import (
    IDENTITY,
    apply_point,
    apply_vector,
    as_matrix,
    inverse,
    length,
    min_singular_value,
    miss_normal,
    normal_to_world,
    plane_area_factor,
    translation,
)


def _face_areas(world_from_object):
    """World areas (3,) of one face normal to object axis k = 0, 1, 2: 4 |A e_i x A e_j|."""
    return 4.0 * jnp.stack(
        [
            plane_area_factor(world_from_object, 1, 2),
            plane_area_factor(world_from_object, 2, 0),
            plane_area_factor(world_from_object, 0, 1),
        ]
    )


@register("shape", "box")
@register("shape", "cube")
@pytree_dataclass
class Box(AbstractShape):
    """The object cube [-1, 1]^3 mapped by ``to_world``; registered as "box" and "cube".

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``to_world`` | transform | identity | world_from_object, any invertible affine map |
    | ``flip_normals`` | bool (static) | false | report inward normals |

    ```toml
    [[shapes]]
    type = "box"
    to_world = [{translate = [-0.33, -0.4, -0.28]},
                {rotate = {axis = [0, 1, 0], angle = "18.25 deg"}}, {scale = [0.3, 0.61, 0.3]}]
    ```

    Intersection by the slab method in object space (Kay & Kajiya, "Ray tracing complex
    scenes", SIGGRAPH 1986; Williams et al., "An efficient and robust ray-box intersection
    algorithm", JGT 10(1), 2005), with rays parallel to a slab handled explicitly (no 0 * inf).
    A ray starting inside hits the exit face. The normal is the world image (inverse transpose)
    of the object face normal +-e_k, outward unless ``flip_normals``. ``uv`` on the face normal
    to object axis k = ((p_{k+1} + 1) / 2, (p_{k+2} + 1) / 2), axes cyclic.
    Area = sum of the six faces, 8 (|A e_y x A e_z| + |A e_z x A e_x| + |A e_x x A e_y|);
    sampling picks a face with probability proportional to its area, then a uniform point on it.
    """

    to_world: object = param(IDENTITY, kind="transform", doc="world_from_object 4x4 matrix")
    flip_normals: bool = param(
        False, kind="bool", doc="report inward-pointing normals", static=True
    )

    def _sign(self):
        return -1.0 if self.flip_normals else 1.0

    @jax.jit
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min of ``origin + t direction`` (*b, 3); t = +inf on a miss."""
        origin = jnp.asarray(origin, dtype=jnp.float64)
        world_from_object = as_matrix(self.to_world)
        object_from_world = inverse(world_from_object)
        o = apply_point(object_from_world, origin)
        d = apply_vector(object_from_world, jnp.asarray(direction, dtype=jnp.float64))
        moving = d != 0
        d_safe = jnp.where(moving, d, 1.0)
        t_a = (-1.0 - o) / d_safe
        t_b = (1.0 - o) / d_safe
        # a ray parallel to a slab is inside it for all t or for none
        in_slab = jnp.abs(o) <= 1.0
        t_lo = jnp.where(moving, jnp.minimum(t_a, t_b), jnp.where(in_slab, -jnp.inf, jnp.inf))
        t_hi = jnp.where(moving, jnp.maximum(t_a, t_b), jnp.where(in_slab, jnp.inf, -jnp.inf))
        t_enter = jnp.max(t_lo, axis=-1)
        t_exit = jnp.min(t_hi, axis=-1)
        axis_enter = jnp.argmax(t_lo, axis=-1)
        axis_exit = jnp.argmin(t_hi, axis=-1)
        overlaps = t_enter <= t_exit
        use_enter = overlaps & (t_enter > t_min)
        use_exit = overlaps & ~use_enter & (t_exit > t_min)
        t = jnp.where(use_enter, t_enter, jnp.where(use_exit, t_exit, jnp.inf))
        hit = jnp.isfinite(t)
        axis = jnp.where(use_enter, axis_enter, axis_exit)
        d_axis = jnp.take_along_axis(d, axis[..., None], axis=-1)[..., 0]
        # entering through the face the ray comes from (-sign d), leaving through the other
        face_sign = jnp.where(use_enter, -1.0, 1.0) * jnp.sign(d_axis)
        t_safe = jnp.where(hit, t, 0.0)
        normal, uv = self._face_normal_uv(
            object_from_world, o + t_safe[..., None] * d, axis, face_sign
        )
        normal = jnp.where(hit[..., None], normal, miss_normal(origin.shape))
        uv = jnp.where(hit[..., None], uv, 0.0)
        return SurfaceHit(t=t, normal=normal, uv=uv)

    def _face_normal_uv(self, object_from_world, p, axis, face_sign):
        """Reported world normal (*b, 3) and uv (*b, 2) at object points ``p`` (*b, 3) on the
        face normal to object ``axis`` (*b,) on the side ``face_sign`` (*b,) = +-1."""
        n_object = face_sign[..., None] * jax.nn.one_hot(axis, 3, dtype=jnp.float64)
        normal = self._sign() * normal_to_world(object_from_world, n_object)
        u_coord = jnp.take_along_axis(p, ((axis + 1) % 3)[..., None], axis=-1)[..., 0]
        v_coord = jnp.take_along_axis(p, ((axis + 2) % 3)[..., None], axis=-1)[..., 0]
        uv = jnp.clip(0.5 * (jnp.stack([u_coord, v_coord], axis=-1) + 1.0), 0.0, 1.0)
        return normal, uv

    def _face_levels(self, position):
        """(object points p (*b, 3), face terms (*b, 3)): term k = (|p_k| - 1) / |B_k|, the
        signed world distance to the nearer of the two face planes normal to object axis k
        (B = A^-1; |B_k|, the length of its row k, is the gradient of p_k in world)."""
        object_from_world = inverse(as_matrix(self.to_world))
        p = apply_point(object_from_world, jnp.asarray(position, dtype=jnp.float64))
        row_lengths = length(object_from_world[:3, :3])
        return p, (jnp.abs(p) - 1.0) / jnp.broadcast_to(row_lengths, p.shape)

    @jax.jit
    def sample_area(self, u):
        """Uniform point from ``u`` (*b, 2): u0 picks face f (0..5: axis f // 2, side + for
        even f) by the CDF of face areas and is rescaled to [0, 1) within that face's interval;
        then (2 u0' - 1, 2 u1 - 1) on the face. Returns (position, normal, pdf_area = 1/area)."""
        u = jnp.asarray(u, dtype=jnp.float64)
        world_from_object = as_matrix(self.to_world)
        areas = _face_areas(world_from_object)
        face_probability = jnp.stack(
            [areas[0], areas[0], areas[1], areas[1], areas[2], areas[2]]
        ) / (2.0 * jnp.sum(areas))
        cdf = jnp.cumsum(face_probability)
        # face = number of CDF steps at or below u0 (an empty interval is never chosen)
        steps = jnp.broadcast_to(cdf[:5], u.shape[:-1] + (5,))
        face = jnp.sum(u[..., :1] >= steps, axis=-1)
        cdf_before = jnp.where(face > 0, cdf[jnp.maximum(face - 1, 0)], 0.0)
        p_face = face_probability[face]
        u0 = jnp.clip((u[..., 0] - cdf_before) / jnp.where(p_face > 0, p_face, 1.0), 0.0, 1.0)
        axis = face // 2
        side = jnp.where(face % 2 == 0, 1.0, -1.0)
        n_object = side[..., None] * jax.nn.one_hot(axis, 3, dtype=jnp.float64)
        p_object = (
            n_object
            + (2.0 * u0 - 1.0)[..., None] * jax.nn.one_hot((axis + 1) % 3, 3, dtype=jnp.float64)
            + (2.0 * u[..., 1] - 1.0)[..., None]
            * jax.nn.one_hot((axis + 2) % 3, 3, dtype=jnp.float64)
        )
        position = apply_point(world_from_object, p_object)
        normal = self._sign() * normal_to_world(inverse(world_from_object), n_object)
        pdf = jnp.broadcast_to(1.0 / self.area(), u.shape[:-1])
        return position, normal, pdf

    def area(self):
        """Sum of the six faces' world areas."""
        return 2.0 * jnp.sum(_face_areas(as_matrix(self.to_world)))

    def bounding_sphere(self):
        """(center (3,), radius), world space: the image of the object origin and the longest
        half-diagonal, max |A e_x +- A e_y +- A e_z| (the corner farthest from the centre)."""
        m = as_matrix(self.to_world)
        c0, c1, c2 = m[:3, 0], m[:3, 1], m[:3, 2]
        diagonals = jnp.stack([c0 + c1 + c2, c0 + c1 - c2, c0 - c1 + c2, c0 - c1 - c2])
        return translation(m), jnp.max(length(diagonals))

    @jax.jit
    def level(self, position):
        """max_k of the signed world distances to the face planes (*b,) of world points
        (*b, 3): negative inside, positive outside, 0 exactly on the faces; the same with
        ``flip_normals``. World lengths (scene units, or M): inside it is minus the exact
        distance to the surface, outside a lower bound of the distance (how far the point is
        beyond the face plane it is farthest beyond)."""
        return jnp.max(self._face_levels(position)[1], axis=-1)

    @jax.jit
    def level_where(self, position):
        """All True (*b,): the whole zero set of :meth:`level` is the box's surface."""
        return jnp.ones(jnp.shape(position)[:-1], dtype=bool)

    @jax.jit
    def distance_bound(self, position):
        """A lower bound (*b,) of the world distance to the surface: the larger of |level|
        (exact inside; outside, the distance to a half-space that contains the box) and
        sigma_min d_object (the object-space distance to the cube's surface times the smallest
        singular value of the linear part A of to_world), both lower bounds. Exact inside; for
        a cuboid (to_world without shear) exact off a face and within a factor sqrt(3) off an
        edge or corner."""
        p, faces = self._face_levels(position)
        excess = jnp.abs(p) - 1.0
        outside = length(jnp.maximum(excess, 0.0))
        inside = -jnp.minimum(jnp.max(excess, axis=-1), 0.0)
        d_object = jnp.maximum(outside, inside)  # one of the two is 0
        sigma = min_singular_value(as_matrix(self.to_world))
        return jnp.maximum(jnp.abs(jnp.max(faces, axis=-1)), sigma * d_object)

    @jax.jit
    def surface_at(self, position) -> SurfaceHit:
        """t = 0, and the normal and uv, as :meth:`intersect` reports them at a hit, of the face
        whose plane term attains the max in :meth:`level` (the face the point is on)."""
        position = jnp.asarray(position, dtype=jnp.float64)
        p, faces = self._face_levels(position)
        axis = jnp.argmax(faces, axis=-1)
        p_axis = jnp.take_along_axis(p, axis[..., None], axis=-1)[..., 0]
        normal, uv = self._face_normal_uv(
            inverse(as_matrix(self.to_world)), p, axis, jnp.where(p_axis >= 0, 1.0, -1.0)
        )
        return SurfaceHit(t=jnp.zeros(position.shape[:-1]), normal=normal, uv=uv)
