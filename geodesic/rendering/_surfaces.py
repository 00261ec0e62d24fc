"""Surfaces in curved spacetime: the local frame a ray meets a shape in, and the ray it leaves by.

Conventions: G = c = M = 1, signature (-, +, +, +), the metric's chart; ``p_down`` covariant
and future-directed (the photon that travels toward the camera; the engine traces it
backward). Shapes live in the world frame of :func:`geodesic.rays._stops.world_position`.

Every scattering happens in the rest frame of its surface: the **static observer**
(4-velocity along the Killing field d_t), which exists outside the ergoregion only (the loader
keeps shapes outside r = 2 M), or an observer rotating rigidly about the polar axis (a planet
in orbit, tidally locked: :func:`observer_tetrad`). In that frame's
orthonormal spatial legs e_1..e_3 the surface's unit normal has the components
n_i = N . (dX/dx^mu e_i^mu) (N the world normal the shape reports: the pull-back of the
shape's level-set gradient, oriented as the shape orients it), and the photon's direction of
travel is p^(i) / p^(0). The BSDF's local frame (z = n) is built from these, so a BSDF sees
exactly what it sees in flat space.

The photon that arrives at the surface from direction wi (the next segment of the backward
path) has tetrad momentum p^(a) = (1, -wi): its frequency in the surface's frame is 1, so
the light that segment brings back is measured in that frame
(:func:`geodesic.rays._beams.p_down_from_view`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from metrics import gram_schmidt_tetrad

from ..rays._beams import p_down_from_view
from ..rays._stops import world_position
from ._vec import dot, normalize


def _world_jacobian(metric, x_up):
    """dX^k / dx^mu (n, 3, 4) of the world map at ``x_up`` (n, 4)."""

    def one(x):
        return world_position(metric, x[None, :])[0]

    return jax.vmap(jax.jacfwd(one))(x_up)


def observer_tetrad(metric, x_up, angular_velocity):
    """The orthonormal frame (n, 4, 4) (row a = leg a) of the observer rotating rigidly about
    the chart's polar axis with ``angular_velocity`` (n,) Omega = d phi / d t:
    u = (d_t + Omega d_phi) / sqrt(-(g_tt + 2 Omega g_tphi + Omega^2 g_phiphi)), spatial legs
    by Gram-Schmidt of the chart's directions (:func:`metrics._tetrad.gram_schmidt_tetrad`).
    Omega = 0 is the static observer. Charts with phi as the fourth coordinate (Boyer-Lindquist,
    spherical, the wormholes'); the loader keeps u timelike over the surface."""
    g_dd = metric.g_dd(x_up)
    omega = jnp.asarray(angular_velocity, dtype=jnp.float64)
    norm2 = -(g_dd[:, 0, 0] + 2.0 * omega * g_dd[:, 0, 3] + omega * omega * g_dd[:, 3, 3])
    norm = jnp.sqrt(jnp.maximum(norm2, 1e-300))
    zeros = jnp.zeros_like(norm)
    u_up = jnp.stack([1.0 / norm, zeros, zeros, omega / norm], axis=-1)
    return gram_schmidt_tetrad(g_dd, u_up)


def surface_frame(metric, x_up, p_down, world_normal, angular_velocity):
    """The surface's rest frame's view of a ray meeting it at ``x_up`` (n, 4): the observer
    of :func:`observer_tetrad` (the static one for ``angular_velocity`` 0).

    Returns ``(tetrad (n, 4, 4), normal (n, 3), wo (n, 3), energy (n,))``: that tetrad
    (row a = leg a), the unit surface normal and the unit direction toward the camera (the
    photon's direction of travel) in its spatial legs, and the photon's frequency there
    (-p . u, in the units of ``p_down``).
    """
    tetrad = observer_tetrad(metric, x_up, angular_velocity)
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


def leave_surface(metric, x_up, tetrad, normal, wi, level, angular_velocity):
    """The start (x_up, p_down), each (n, 4), of the backward ray leaving a surface at
    ``x_up`` toward the tetrad direction ``wi`` (n, 3) (its side of the surface set by the
    sign of wi . ``normal``), moved off the surface along the normal by a proper length of
    ``OFFSET_FRACTION`` (1 + r) + 2 |``level``| (through the static ``tetrad``'s legs: the
    same in any chart) so it does not meet the surface it leaves; its momentum has frequency
    1 in the surface's frame (:func:`observer_tetrad`) there."""
    side = jnp.where(dot(wi, normal) >= 0, 1.0, -1.0)
    shift = OFFSET_FRACTION * (1.0 + metric.radius(x_up)) + 2.0 * jnp.abs(level)
    normal_up = jnp.einsum("na,nam->nm", normal, tetrad[:, 1:, :])
    x_new = x_up + (side * shift)[:, None] * normal_up
    p_new = p_down_from_view(metric, x_new, observer_tetrad(metric, x_new, angular_velocity), wi)
    return x_new, p_new


def footprint_on_surface(metric, x_up, p_down, dx_up, world_normal):
    """The world displacements (n, 2, 3) on a surface spanned by a beam's two deviation
    vectors ``dx_up`` (n, 2, 4) (per unit angle at the camera) at a hit ``x_up`` (n, 4): each
    deviation mapped to the world frame and slid along the ray onto the surface's tangent
    plane (dX - (N . dX) / (N . K) K, K the ray's world velocity), the ray differentials of
    Igehy 1999 for a beam in curved space. Zero for rays without deviations."""
    jac = _world_jacobian(metric, x_up)
    p_up = jnp.einsum("nmk,nk->nm", metric.g_uu(x_up), p_down)
    velocity = jnp.einsum("nkm,nm->nk", jac, p_up)
    along = jnp.einsum("nkm,njm->njk", jac, dx_up)
    n_dot_v = dot(world_normal, velocity)
    slide = (
        jnp.einsum("njk,nk->nj", along, world_normal)
        / jnp.where(jnp.abs(n_dot_v) > 1e-300, n_dot_v, 1.0)[:, None]
    )
    onto = along - slide[:, :, None] * velocity[:, None, :]
    return jnp.where(jnp.isfinite(onto), onto, 0.0)
