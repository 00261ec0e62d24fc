"""The sky map: where on the celestial sphere a backward ray ends, and the beam's ellipse there.

Conventions: G = c = M = 1, signature (-, +, +, +); angles in radians, the polar angles
(theta in [0, pi], phi in [0, 2 pi)) of the metric's own chart (Boyer-Lindquist theta, phi for
Kerr; angles about +z for Cartesian-type charts; for a wormhole the chart angles of the
celestial sphere the ray ends on, upper or lower), docs/architecture.md (``sky.theta``,
``sky.phi``, ``beam.*``, ``magnification``).

One physics source for both backends: every function is written against the array namespace
of its input (``metrics._array.namespace``: jax.numpy for jax arrays, array-api-compat's torch
for tensors) and takes its jvps through ``metrics._autodiff``, which dispatches torch tensors
to ``torch.func``; ``geodesic.rays._trace`` (jax) and ``geodesic.rays._backend_torch`` call the same
code.

**Asymptotic direction.** At the escape radius the ray is still bending, by about M b / r^2
(b the impact parameter) if the direction were read off the momentum. Instead the point of the
sky is taken as the position's direction x-hat rotated, in the plane of x-hat and the
momentum's tangential part e, by the angle beta with sin(beta) = L / (E r) that a straight line
of impact parameter b = L / E still sweeps from radius r to infinity:

    n_inf = cos(beta) x-hat + sin(beta) e,     L^2 = p_theta^2 + p_phi^2 / sin^2 theta,

with E = -p_t. This is exact in flat space; in Schwarzschild L is exactly conserved and the
remainder is the first-order term of Darwin's orbit integral beyond r,
int_0^{1/r} M b^3 u^3 (1 - b^2 u^2)^{-3/2} du ~ M b^3 / (4 r^4) (1e-11 at r = 1e4 M, b = 30 M);
Kerr adds the frame-dragging and oblateness terms O(a M / r^2) and O(a^2 / r^2). For
Cartesian-type charts the same formula is used with x-hat = X / |X| and L = |X x P|.
"Outward" is the sense of the ray in which the radius grows, the sign of dr/dlambda
(``metric.radial_velocity``), not of p_1: in a wormhole's lower universe r grows as l falls,
so there the outward ray has p_l < 0 (taking the sign of p_l turned e around and put the
point 2 beta ~ 2 b / r_escape off, the bug this replaced).
n_inf is almost, not exactly, constant along the flow: a deviation vector taken at another
point of the neighbouring ray (equal Mino time instead of equal lambda, say: shifts of
~1e4 M per radian) changes the beam by ~1e-4, so deviations are compared at equal affine
parameter (:class:`geodesic.rays._null_rhs.Flow` moves them there).

**Beam ellipse** (DNGR = James et al. 2015, CQG 32 065001, A.2.1 and the Jacobian cross-check
of docs/theory/beams.md): J = d(theta_inf, sin(theta_inf) phi_inf) / d(camera angles), from the
deviation vectors pushed through the sky map by jvp. Its SVD J = U diag(s1, s2) V^T gives the
semi-axes s1 and s2 (s2 signed: negative for a parity-flipped image) per radian at the camera,
the major axis's angle from e_theta toward e_phi (DNGR A.27's mu, mod pi), and the point-source
magnification 1 / |det J|.
"""

from __future__ import annotations

import math

from metrics import CARTESIAN_CHARTS, SIN_FLOOR, away_from_zero, directional_derivative, vector
from metrics import array_namespace as namespace

_TINY = 1e-300


def _safe_norm(xp, v):
    return xp.sqrt(xp.maximum(xp.sum(v * v, axis=-1), _TINY))


def _sign(xp, value, where_zero):
    """+1 / -1 by the sign of ``value``, ``where_zero`` (+-1 array) where it is 0; dtype of
    ``value`` (no Python-scalar branches: torch would give them its float32 default)."""
    one = xp.ones_like(value)
    return xp.where(value > 0, one, xp.where(value < 0, -one, where_zero))


def asymptotic_direction(metric, x_up, p_down):
    """Unit Cartesian direction n_inf (n, 3) of the point of the sky that the ray through
    (x_up, p_down) reaches, moving outward (either sign of p: the one along which r grows)."""
    xp = namespace(x_up, p_down)
    energy = xp.abs(p_down[:, 0])
    energy = xp.where(energy > 0, energy, xp.ones_like(energy))
    if metric.chart in CARTESIAN_CHARTS:
        position = x_up[:, 1:4]
        r = _safe_norm(xp, position)
        x_hat = position / r[:, None]
        momentum = p_down[:, 1:4]
        radial = xp.sum(momentum * x_hat, axis=-1)
        outward = _sign(xp, radial, xp.ones_like(radial))
        tangential = (momentum - radial[:, None] * x_hat) * outward[:, None]
        ang = r * _safe_norm(xp, tangential)
    else:
        r = metric.radius(x_up)
        theta, phi = x_up[:, 2], x_up[:, 3]
        st, ct, sp, cp = xp.sin(theta), xp.cos(theta), xp.sin(phi), xp.cos(phi)
        x_hat = vector(xp, [st * cp, st * sp, ct])
        e_theta = vector(xp, [ct * cp, ct * sp, -st])
        e_phi = vector(xp, [-sp, cp, xp.zeros_like(sp)])
        # dr/dlambda > 0 outward; where it vanishes (a wormhole's cylinder) fall back on p_1
        outward = _sign(
            xp, metric.radial_velocity(x_up, p_down), _sign(xp, p_down[:, 1], xp.ones_like(r))
        )
        l_theta = outward * p_down[:, 2]
        l_phi = outward * p_down[:, 3] / away_from_zero(xp, st, SIN_FLOOR)
        # tangential covector components times r (orthonormal frame: p_theta / r, ...)
        tangential = l_theta[:, None] * e_theta + l_phi[:, None] * e_phi
        ang = xp.sqrt(xp.maximum(l_theta**2 + l_phi**2, _TINY))
    e_dir = tangential / _safe_norm(xp, tangential)[:, None]
    sin_beta = xp.clip(ang / (energy * xp.maximum(r, _TINY)), 0.0, 1.0)
    cos_beta = xp.sqrt(xp.maximum(1.0 - sin_beta**2, 0.0))
    n_inf = cos_beta[:, None] * x_hat + sin_beta[:, None] * e_dir
    return n_inf / _safe_norm(xp, n_inf)[:, None]


def sky_angles(metric, x_up, p_down):
    """(theta_inf, phi_inf), each (n,): theta in [0, pi], phi in [0, 2 pi)."""
    xp = namespace(x_up, p_down)
    n = asymptotic_direction(metric, x_up, p_down)
    rho = xp.sqrt(xp.maximum(n[:, 0] ** 2 + n[:, 1] ** 2, _TINY))
    theta = xp.atan2(rho, n[:, 2])
    phi = xp.remainder(xp.atan2(n[:, 1], n[:, 0]), 2.0 * math.pi)
    phi = xp.where(phi >= 2.0 * math.pi, phi - 2.0 * math.pi, phi)
    return theta, phi


def sky_jacobian(metric, x_up, p_down, dx_up, dp_down):
    """J (n, 2, 2) = d(theta_inf, sin(theta_inf) phi_inf) / d(angle_k), column k from the
    deviation (dx_up[:, k], dp_down[:, k]) by jvp of :func:`sky_angles`."""
    xp = namespace(x_up, p_down)
    theta, _ = sky_angles(metric, x_up, p_down)
    state = xp.concat([x_up, p_down], axis=-1)

    def angles(y):
        return vector(xp, sky_angles(metric, y[:, :4], y[:, 4:8]))

    columns = []
    for k in range(2):
        tangent = xp.concat([dx_up[:, k], dp_down[:, k]], axis=-1)
        d_angles = directional_derivative(angles, state, tangent)
        columns.append(vector(xp, [d_angles[:, 0], xp.sin(theta) * d_angles[:, 1]]))
    return xp.stack(columns, axis=-1)


def ellipse_from_jacobian(jac):
    """Closed-form SVD of 2x2 matrices (n, 2, 2): returns (s1, s2_signed, angle) with
    s1 >= |s2|, sign(s2) = sign(det J), angle = direction of U's first column mod pi
    (J = R(angle) diag(s1, s2) R(psi) for some psi)."""
    xp = namespace(jac)
    a, b, c, d = jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 0], jac[:, 1, 1]
    e, f, g, h = 0.5 * (a + d), 0.5 * (a - d), 0.5 * (c + b), 0.5 * (c - b)
    q = xp.sqrt(e * e + h * h)
    r = xp.sqrt(f * f + g * g)
    angle = 0.5 * (xp.atan2(g, f) + xp.atan2(h, e))
    return q + r, q - r, xp.remainder(angle, math.pi)


def magnification_from_jacobian(jac):
    """Point-source magnification 1 / |det J| (n,), finite (1e300) where det J = 0."""
    xp = namespace(jac)
    det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
    return 1.0 / xp.maximum(xp.abs(det), 1e-300)


def fold_poles(x_up, p_down, dx_up=None, dp_down=None):
    """Bring theta of spherical-type states back into [0, pi] (docs/theory/geodesics.md):
    theta -> 2 pi - theta (mod 2 pi) with phi -> phi + pi and p_theta -> -p_theta where theta
    left [0, pi] over a pole; phi then in [0, 2 pi). Deviations (n, 2, 4) are reflected alike."""
    xp = namespace(x_up, p_down)
    theta = xp.remainder(x_up[:, 2], 2.0 * math.pi)
    flip = theta > math.pi
    one = xp.ones_like(theta)
    sign = xp.where(flip, -one, one)
    theta = xp.where(flip, 2.0 * math.pi - theta, theta)
    phi = xp.remainder(x_up[:, 3] + xp.where(flip, math.pi * one, 0.0 * one), 2.0 * math.pi)
    x_up = vector(xp, [x_up[:, 0], x_up[:, 1], theta, phi])
    p_down = vector(xp, [p_down[:, 0], p_down[:, 1], sign * p_down[:, 2], p_down[:, 3]])
    if dx_up is not None:
        # (n, 1, 4) mirror of the theta component, for both deviation vectors
        mirror = vector(xp, [one, one, sign, one])[:, None, :]
        dx_up, dp_down = dx_up * mirror, dp_down * mirror
    return x_up, p_down, dx_up, dp_down
