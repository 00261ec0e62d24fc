"""Surfaces in curved spacetime: the local frame a ray meets a shape in, and the ray it leaves by.

Conventions: G = c = M = 1, signature (-, +, +, +), the metric's chart; ``p_down`` covariant
and future-directed (the photon that travels toward the camera; the engine traces it
backward). Shapes live in the world frame of :func:`geodesic._stops.world_position`.

Every scattering happens in the rest frame of its surface: the **static observer**
(4-velocity along the Killing field d_t, :meth:`metrics.AbstractMetric.static_tetrad`), which
exists outside the ergoregion only (the loader keeps shapes outside r = 2 M). In that frame's
orthonormal spatial legs e_1..e_3 the surface's unit normal has the components
n_i = N . (dX/dx^mu e_i^mu) (N the world normal the shape reports: the pull-back of the
shape's level-set gradient, oriented as the shape orients it), and the photon's direction of
travel is p^(i) / p^(0). The BSDF's local frame (z = n) is built from these, so a BSDF sees
exactly what it sees in flat space.

The photon that arrives at the surface from direction wi (the next segment of the backward
path) has tetrad momentum p^(a) = (1, -wi): its frequency in the surface's frame is 1, so
the light that segment brings back is measured in that frame
(:func:`geodesic._beams.p_down_from_view`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._beams import p_down_from_view
from ._stops import world_position
from ._vec import dot, normalize


def _world_jacobian(metric, x_up):
    """dX^k / dx^mu (n, 3, 4) of the world map at ``x_up`` (n, 4)."""
    def one(x):
        return world_position(metric, x[None, :])[0]

    return jax.vmap(jax.jacfwd(one))(x_up)


def static_energy(metric, x_up, p_down):
    """-p . u of the static observer at ``x_up``: -p_t / sqrt(-g_tt), (n,)."""
    g_tt = metric.g_dd(x_up)[:, 0, 0]
    return -p_down[:, 0] / jnp.sqrt(jnp.maximum(-g_tt, 1e-300))


def surface_frame(metric, x_up, p_down, world_normal):
    """The static observer's view of a ray meeting a surface at ``x_up`` (n, 4).

    Returns ``(tetrad (n, 4, 4), normal (n, 3), wo (n, 3), energy (n,))``: the static tetrad
    (row a = leg a), the unit surface normal and the unit direction toward the camera (the
    photon's direction of travel) in its spatial legs, and the photon's frequency there
    (-p . u_static, in the units of ``p_down``).
    """
    tetrad = metric.static_tetrad(x_up)
    jac = _world_jacobian(metric, x_up)
    legs_world = jnp.einsum("nkm,nam->nak", jac, tetrad[:, 1:, :])  # dX along each leg
    normal = normalize(jnp.einsum("nak,nk->na", legs_world, world_normal))
    p_tetrad = jnp.einsum("nam,nm->na", tetrad, p_down)  # covariant: p_(a) = e_a^mu p_mu
    energy = -p_tetrad[:, 0]
    wo = normalize(p_tetrad[:, 1:] / jnp.where(energy != 0, energy, 1.0)[:, None])
    return tetrad, normal, wo, energy


#: how far a scattered ray starts off its surface: this fraction of (1 + r), plus twice the
#: level-set value at the located hit (which may lie just past the surface)
OFFSET_FRACTION = 1e-7


def leave_surface(metric, x_up, tetrad, normal, wi, level):
    """The start (x_up, p_down), each (n, 4), of the backward ray leaving a surface at
    ``x_up`` toward the tetrad direction ``wi`` (n, 3) (its side of the surface set by the
    sign of wi . ``normal``), moved off the surface along the normal by a proper length of
    ``OFFSET_FRACTION`` (1 + r) + 2 |``level``| (through the static ``tetrad``'s legs: the
    same in any chart) so it does not meet the surface it leaves; its momentum has frequency
    1 in the static frame there."""
    side = jnp.where(dot(wi, normal) >= 0, 1.0, -1.0)
    shift = OFFSET_FRACTION * (1.0 + metric.radius(x_up)) + 2.0 * jnp.abs(level)
    normal_up = jnp.einsum("na,nam->nm", normal, tetrad[:, 1:, :])
    x_new = x_up + (side * shift)[:, None] * normal_up
    p_new = p_down_from_view(metric, x_new, metric.static_tetrad(x_new), wi)
    return x_new, p_new
