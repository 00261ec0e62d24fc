"""Affine-map helpers shared by the shapes (batch in the leading axes, components last).

Written to be safe under ``jax_numpy_rank_promotion="raise"``: every (3,) constant is broadcast
explicitly to the batch shape. A shape stores ``to_world``, the 4x4 ``world_from_object`` matrix
acting on homogeneous column vectors (scenes._transform.build_transform makes it).
"""

from __future__ import annotations

import jax.numpy as jnp

from geodesic import SurfaceHit
from geodesic.rendering import normalize

#: the default ``to_world``: the identity, as a hashable nested tuple
IDENTITY = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def as_matrix(world_from_object):
    """The (4, 4) float64 jax array of a matrix-like ``world_from_object``."""
    return jnp.reshape(jnp.asarray(world_from_object, dtype=jnp.float64), (4, 4))


def as_vec3(v, like):
    """A (3,) parameter as float64, broadcast to the shape of ``like`` (*b, 3)."""
    return jnp.broadcast_to(jnp.asarray(v, dtype=jnp.float64), jnp.shape(like))


def _cross(a, b):
    # explicit components: cheaper to compile than jnp.cross for single 3-vectors
    return jnp.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def inverse(world_from_object):
    """``object_from_world`` of an affine 4x4 matrix: [A^-1, -A^-1 t; 0, 1].

    A^-1 by cofactors: its rows are (c1 x c2, c2 x c0, c0 x c1) / det A for the columns c_i of
    A (a closed form, no LU factorisation to compile). to_world must be invertible.
    """
    a = world_from_object[:3, :3]
    c0, c1, c2 = a[:, 0], a[:, 1], a[:, 2]
    rows = jnp.stack([_cross(c1, c2), _cross(c2, c0), _cross(c0, c1)])
    linear_inv = rows / jnp.dot(c0, rows[0])
    offset = -linear_inv @ world_from_object[:3, 3]
    top = jnp.concatenate([linear_inv, offset[:, None]], axis=1)
    return jnp.concatenate([top, jnp.array([[0.0, 0.0, 0.0, 1.0]])], axis=0)


def apply_point(m, p):
    """m applied to points p (*b, 3)."""
    return jnp.einsum("ij,...j->...i", m[:3, :3], p) + jnp.broadcast_to(m[:3, 3], jnp.shape(p))


def apply_vector(m, v):
    """The linear part of m applied to vectors v (*b, 3)."""
    return jnp.einsum("ij,...j->...i", m[:3, :3], v)


def normal_to_world(object_from_world, n_object):
    """Unit world normal of object normals (*b, 3): the inverse transpose, n_w ~ A^-T n_o."""
    return normalize(jnp.einsum("ji,...j->...i", object_from_world[:3, :3], n_object))


def plane_area_factor(world_from_object, i, j):
    """World area of a unit object area in the plane of object axes i, j: |A e_i x A e_j|.

    Constant for an affine map (the 2-D Jacobian of the map restricted to that plane), so
    uniform sampling in object space stays uniform in world space, non-uniform scale included.
    """
    c = _cross(world_from_object[:3, i], world_from_object[:3, j])
    return jnp.sqrt(jnp.sum(c * c))


def miss_normal(shape):
    """The placeholder normal (0, 0, 1) returned where a ray misses (finite and unit)."""
    return jnp.broadcast_to(jnp.array([0.0, 0.0, 1.0]), shape)


def intersect_object_z0(world_from_object, origin, direction, t_min):
    """Crossing of world rays with the object-space plane z = 0 (rectangle, disk).

    The ray is mapped to object space *without* renormalising its direction, so the parametric
    t is the same in both spaces. Returns (t, p_object, crosses): ``t`` (*b,) with t > t_min or
    +inf, the object-space point (*b, 3) (zeros where no crossing), and the mask ``crosses``.
    Rays parallel to the plane (object d_z = 0, or so small that t overflows) never cross.
    """
    object_from_world = inverse(world_from_object)
    o = apply_point(object_from_world, jnp.asarray(origin, dtype=jnp.float64))
    d = apply_vector(object_from_world, jnp.asarray(direction, dtype=jnp.float64))
    d_z = d[..., 2]
    t = -o[..., 2] / jnp.where(d_z != 0, d_z, 1.0)
    crosses = (d_z != 0) & jnp.isfinite(t) & (t > t_min)
    t_safe = jnp.where(crosses, t, 0.0)
    p = jnp.where(crosses[..., None], o + t_safe[..., None] * d, 0.0)
    # on the plane exactly (o_z + t d_z rounds to ~1e-16 o_z otherwise)
    p = p.at[..., 2].set(0.0)
    return jnp.where(crosses, t, jnp.inf), p, crosses


def object_z0_normal(world_from_object, flip_normals, shape):
    """World unit normal (broadcast to ``shape``) of the object z = 0 plane: the image of
    object +z by the inverse transpose of ``world_from_object``, negated if ``flip_normals``."""
    n = normal_to_world(inverse(world_from_object), jnp.array([0.0, 0.0, 1.0]))
    return jnp.broadcast_to((-1.0 if flip_normals else 1.0) * n, shape)


def intersect_object_z0_region(
    world_from_object, flip_normals, origin, direction, t_min, inside, uv_of
):
    """The :class:`SurfaceHit` of a region of the object z = 0 plane (rectangle, disk).

    ``inside(p)`` (*b,) says which object-space crossings p (*b, 3) are on the shape and
    ``uv_of(p)`` (*b, 2) gives their surface parameters (clipped to [0, 1]); misses get
    t = +inf, the placeholder normal and uv = 0 (see :func:`intersect_object_z0`).
    """
    origin = jnp.asarray(origin, dtype=jnp.float64)
    t, p, crosses = intersect_object_z0(world_from_object, origin, direction, t_min)
    hit = crosses & inside(p)
    normal = jnp.where(
        hit[..., None],
        object_z0_normal(world_from_object, flip_normals, origin.shape),
        miss_normal(origin.shape),
    )
    uv = jnp.where(hit[..., None], jnp.clip(uv_of(p), 0.0, 1.0), 0.0)
    return SurfaceHit(t=jnp.where(hit, t, jnp.inf), normal=normal, uv=uv)


def length(v):
    """Euclidean length over the last axis, (*b,)."""
    return jnp.sqrt(jnp.sum(v * v, axis=-1))


def translation(world_from_object):
    """World image (3,) of the object origin: the last column of ``world_from_object``."""
    return world_from_object[:3, 3]


def plane_singular_values(world_from_object):
    """(smallest, largest) singular value of the 3x2 map [A e_x, A e_y] of the object z = 0
    plane into world space: the least and greatest world length of a unit object vector in
    that plane. Closed form from the 2x2 Gram matrix G: sigma_max^2 = (tr G + sqrt((g_xx -
    g_yy)^2 + 4 g_xy^2)) / 2 and sigma_min = |A e_x x A e_y| / sigma_max (det G = sigma_min^2
    sigma_max^2, no cancellation when the map is nearly degenerate)."""
    c0, c1 = world_from_object[:3, 0], world_from_object[:3, 1]
    g00, g11, g01 = jnp.dot(c0, c0), jnp.dot(c1, c1), jnp.dot(c0, c1)
    sigma_max = jnp.sqrt(0.5 * (g00 + g11 + jnp.sqrt((g00 - g11) ** 2 + 4.0 * g01**2)))
    return plane_area_factor(world_from_object, 0, 1) / sigma_max, sigma_max


#: tolerance of ``level_where`` on the edges of the bounded planar shapes, in object units (in
#: which their extent is 1): a root located on an edge, to rounding, still counts as a hit
EDGE_TOLERANCE = 1e-9


def object_z0_plane_coordinates(world_from_object, position):
    """Where world points ``position`` (*b, 3) project orthogonally onto the world image of the
    object z = 0 plane (rectangle, disk): (u, v, h), each (*b,). (u, v) are the object-plane
    coordinates (x, y) of the foot of the perpendicular, and h is the signed world distance to
    the plane along its unit geometric normal (the image of object +z by the inverse transpose,
    whatever ``flip_normals``). That is the point's object coordinates in the frame whose third
    column is that unit normal instead of A e_z: the same as the object (x, y, 0) on the plane,
    but h is a true world distance and (u, v) do not depend on the object z scale or shear."""
    n = object_z0_normal(world_from_object, False, (3,))
    frame = jnp.concatenate(
        [world_from_object[:3, :2], n[:, None], world_from_object[:3, 3:]], axis=1
    )
    frame = jnp.concatenate([frame, world_from_object[3:]], axis=0)
    q = apply_point(inverse(frame), jnp.asarray(position, dtype=jnp.float64))
    return q[..., 0], q[..., 1], q[..., 2]


def min_singular_value(world_from_object):
    """Smallest singular value of the linear part A of ``world_from_object`` (a scalar): the
    least world length of a unit object vector, so |x - y| >= sigma_min |p - q| for world
    points x, y with object images p, q. Closed form, 1 / sqrt(lambda_max(B^T B)) for
    B = A^-1, the largest eigenvalue of a symmetric 3x3 matrix by the trigonometric solution of
    its characteristic cubic (O. K. Smith, "Eigenvalues of a symmetric 3x3 matrix", CACM 4(4),
    1961); the largest eigenvalue is the well-conditioned one (rounding ~1e-16 relative)."""
    b = inverse(world_from_object)[:3, :3]
    g = b.T @ b
    q = jnp.trace(g) / 3.0
    shifted = g - q * jnp.eye(3)
    p = jnp.sqrt(jnp.sum(shifted * shifted) / 6.0)
    m = shifted / jnp.where(p > 0, p, 1.0)
    half_det = 0.5 * jnp.dot(m[0], _cross(m[1], m[2]))
    phi = jnp.arccos(jnp.clip(half_det, -1.0, 1.0)) / 3.0
    return 1.0 / jnp.sqrt(q + 2.0 * p * jnp.cos(phi))


def segment_distance(p, a, b):
    """World distance (*b,) from points ``p`` (*b, 3) to the segment from ``a`` to ``b``
    ((3,) each, distinct): to the nearest point a + s (b - a), s clipped to [0, 1]."""
    ab = b - a
    ap = p - jnp.broadcast_to(a, jnp.shape(p))
    s = jnp.clip(
        jnp.sum(ap * jnp.broadcast_to(ab, jnp.shape(p)), axis=-1) / jnp.dot(ab, ab), 0.0, 1.0
    )
    return length(ap - s[..., None] * jnp.broadcast_to(ab, jnp.shape(p)))
