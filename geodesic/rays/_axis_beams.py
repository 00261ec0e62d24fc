"""Beams that pass over (or very near) the polar axis of a spherical-type chart.

Conventions: G = c = M = 1, signature (-, +, +, +); Boyer-Lindquist-type charts
(t, r, theta, phi); angles in radians; deviation vectors per radian of camera angle
(:class:`geodesic.rays._beams.Beams`).

**Why.** The chart is singular on the axis: a ray with p_phi = L near 0 swings through
Delta phi ~ pi within Delta theta ~ |L| / sqrt(K) of the pole, so phi's linearisation in L
grows like 1 / L^2 there and is infinite for a ray exactly in a meridian plane (L = 0). The
physical map from camera directions to the sky is smooth across the axis; only the deviation
vectors carried in the chart are not: their phi part blows up, the beam ellipse comes out
meaningless (hundreds of radians), and with the deviations in the error norm the step size
collapses (the ray then FAILS). DNGR's code (James et al. 2015, CQG 32 065001) has the same
chart; they do not say what they do on the axis.

**What.** A beam is *near the axis* when the change of L across its own disc is not small
against L: |L| <= ``AXIS_MARGIN`` * pixel_radius * max_k |dL_k| (L and dL_k are conserved in the
axisymmetric metrics that use these charts, so the test at the camera holds along the ray; eps =
pixel_radius, at most ``MAX_OFFSET``). Such beams are traced as five rays, the centre and x +-
eps dx_k, p +- eps dp_k (the beam's own disc), without deviation vectors; the sky Jacobian is
the central difference of the sky directions (n_+ - n_-) / (2 eps) projected on the centre's
(e_theta, e_phi), i.e. the secant of the lens map over the pixel's disc, which the linear beam
approximates elsewhere (to O(eps^2): ~1 % of the beam at the margin |L| = 10 eps |dL|).
Where one side of a pair does not reach the sky, the one-sided difference is used; where
neither does, the beam is 0. The final deviation vectors are the same differences of the
offset rays' end states (phi differences wrapped to (-pi, pi]): they differ from the linear
ones by multiples of the ray's tangent (the offset rays stop at their own crossing), which a
later segment's sky map does not see.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from ..ode._status import Status
from ._beams import Beams
from ._sky_map import ellipse_from_jacobian, magnification_from_jacobian

#: beams with |L| <= AXIS_MARGIN * (change of L across eps) are traced as rays
AXIS_MARGIN = 10.0
#: the largest offset eps (rad): a beam given per radian (pixel_radius = 1, e.g. to read the
#: lens map's Jacobian) keeps its linear meaning, from a secant over at most 1e-3 rad
MAX_OFFSET = 1e-3


def _offset(pixel_radius, n):
    radius = np.broadcast_to(np.asarray(pixel_radius, np.float64), (n,))
    return np.minimum(np.abs(radius), MAX_OFFSET)


def near_axis(p_down, dp_down, pixel_radius) -> np.ndarray:
    """(n,) bool: beams for which the change of p_phi over eps = min(pixel_radius,
    ``MAX_OFFSET``) is not small against p_phi."""
    l_z = np.abs(np.asarray(p_down)[:, 3])
    spread = np.max(np.abs(np.asarray(dp_down)[:, :, 3]), axis=1)
    return (spread > 0) & (l_z <= AXIS_MARGIN * _offset(pixel_radius, l_z.size) * spread)


def offset_rays(beams: Beams) -> Beams:
    """5 n rays without deviations: for each beam its centre, then +- eps along each of its
    two deviation vectors (eps = min(pixel_radius, MAX_OFFSET)), in that order."""
    x_up, p_down = np.asarray(beams.x_up), np.asarray(beams.p_down)
    dx_up, dp_down = np.asarray(beams.dx_up), np.asarray(beams.dp_down)
    n = x_up.shape[0]
    eps = _offset(beams.pixel_radius, n)[:, None]
    xs = [x_up]
    ps = [p_down]
    for k in range(2):
        for sign in (1.0, -1.0):
            xs.append(x_up + sign * eps * dx_up[:, k])
            ps.append(p_down + sign * eps * dp_down[:, k])
    x_all = np.stack(xs, axis=1).reshape(5 * n, 4)
    p_all = np.stack(ps, axis=1).reshape(5 * n, 4)
    zeros = np.zeros((5 * n, 2, 4))
    radius = np.repeat(eps[:, 0], 5)
    return Beams(
        x_up=jnp.asarray(x_all),
        p_down=jnp.asarray(p_all),
        dx_up=jnp.asarray(zeros),
        dp_down=jnp.asarray(zeros),
        pixel_radius=jnp.asarray(radius),
    )


def _unit(theta, phi):
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


def _state_difference(a, b):
    """a - b of chart states (..., 4), phi (index 3) wrapped to (-pi, pi]."""
    d = a - b
    d[..., 3] = np.mod(d[..., 3] + math.pi, 2.0 * math.pi) - math.pi
    return d


def beams_from_offsets(hits5, pixel_radius) -> dict:
    """The beam fields of n beams from the :class:`GeodesicHits` of their 5 n offset rays
    (:func:`offset_rays` order): a dict of numpy arrays for ``beam_major``, ``beam_minor``,
    ``beam_angle``, ``magnification``, ``dx_up``, ``dp_down`` of the centres."""
    status = np.asarray(hits5.status).reshape(-1, 5)
    n = status.shape[0]
    radius = np.broadcast_to(np.asarray(pixel_radius, np.float64), (n,))
    eps = _offset(pixel_radius, n)
    theta = np.asarray(hits5.sky_theta).reshape(n, 5)
    phi = np.asarray(hits5.sky_phi).reshape(n, 5)
    x_up = np.asarray(hits5.x_up).reshape(n, 5, 4)
    p_down = np.asarray(hits5.p_down).reshape(n, 5, 4)
    sky = status == int(Status.SKY)
    ends = status == status[:, :1]  # offsets that stopped where the centre did
    direction = _unit(theta, phi)  # (n, 5, 3)
    t0, p0 = theta[:, 0], phi[:, 0]
    e_theta = np.stack([np.cos(t0) * np.cos(p0), np.cos(t0) * np.sin(p0), -np.sin(t0)], -1)
    e_phi = np.stack([-np.sin(p0), np.cos(p0), np.zeros_like(p0)], -1)
    jac = np.zeros((n, 2, 2))
    dx_up = np.zeros((n, 2, 4))
    dp_down = np.zeros((n, 2, 4))
    have = np.ones(n, bool)
    for k in range(2):
        plus, minus = 1 + 2 * k, 2 + 2 * k
        both = sky[:, plus] & sky[:, minus]
        only_plus = sky[:, plus] & ~sky[:, minus]
        only_minus = sky[:, minus] & ~sky[:, plus]
        upper = np.where((both | only_plus)[:, None], direction[:, plus], direction[:, 0])
        lower = np.where((both | only_minus)[:, None], direction[:, minus], direction[:, 0])
        span = np.where(both, 2.0, 1.0) * eps
        delta = (upper - lower) / span[:, None]
        jac[:, 0, k] = np.sum(delta * e_theta, axis=-1)
        jac[:, 1, k] = np.sum(delta * e_phi, axis=-1)
        have &= both | only_plus | only_minus
        # deviation vectors from the end states of the offsets that stopped like the centre
        pair = ends[:, plus] & ends[:, minus]
        x_hi = np.where((pair | ends[:, plus])[:, None], x_up[:, plus], x_up[:, 0])
        x_lo = np.where((pair | ends[:, minus])[:, None], x_up[:, minus], x_up[:, 0])
        p_hi = np.where((pair | ends[:, plus])[:, None], p_down[:, plus], p_down[:, 0])
        p_lo = np.where((pair | ends[:, minus])[:, None], p_down[:, minus], p_down[:, 0])
        width = np.where(pair, 2.0, np.where(ends[:, plus] | ends[:, minus], 1.0, np.inf)) * eps
        dx_up[:, k] = _state_difference(x_hi, x_lo) / width[:, None]
        dp_down[:, k] = (p_hi - p_lo) / width[:, None]
    s1, s2, angle = (np.asarray(v) for v in ellipse_from_jacobian(jnp.asarray(jac)))
    magnification = np.asarray(magnification_from_jacobian(jnp.asarray(jac)))
    valid = sky[:, 0] & have & np.isfinite(s1) & np.isfinite(s2)
    zero = np.zeros(n)
    return {
        "beam_major": np.where(valid, s1 * radius, zero),
        "beam_minor": np.where(valid, s2 * radius, zero),
        "beam_angle": np.where(valid, angle, zero),
        "magnification": np.where(valid, magnification, zero),
        "dx_up": dx_up,
        "dp_down": dp_down,
    }
