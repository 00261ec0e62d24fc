"""Small vectorised 3-vector helpers (jax.numpy), batch in the leading axes, components last."""

from __future__ import annotations

import jax.numpy as jnp


def dot(a, b):
    """Inner product over the last axis, shape (*b,)."""
    return jnp.sum(a * b, axis=-1)


def cross(a, b):
    return jnp.cross(a, b)


def normalize(v):
    """v / |v| over the last axis (a zero vector stays zero, never NaN)."""
    n = jnp.sqrt(dot(v, v))
    return v / jnp.where(n > 0, n, 1.0)[..., None]


def orthonormal_basis(n):
    """Two unit tangents (s, t) with (s, t, n) right-handed, for unit normals n of shape (*b, 3).

    Branchless construction of Duff et al., "Building an orthonormal basis, revisited", JCGT 2017.
    """
    sign = jnp.where(n[..., 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    s = jnp.stack([1.0 + sign * n[..., 0] ** 2 * a, sign * b, -sign * n[..., 0]], axis=-1)
    t = jnp.stack([b, sign + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return s, t


def to_local(v_world, s, t, n):
    """World vector -> local shading frame whose z axis is n."""
    return jnp.stack([dot(v_world, s), dot(v_world, t), dot(v_world, n)], axis=-1)


def to_world(v_local, s, t, n):
    """Local shading-frame vector (z along n) -> world."""
    return v_local[..., 0:1] * s + v_local[..., 1:2] * t + v_local[..., 2:3] * n
