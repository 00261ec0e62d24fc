"""Chart maps: flat spherical <-> Cartesian, Boyer-Lindquist <-> Cartesian Kerr-Schild.

Conventions: G = c = 1, lengths in the units of ``mass``; ``spin`` is the dimensionless a/M, and
a = spin * mass. Positions ``x_up`` (*b, 4); Jacobians ``dst_from_src`` are
J^mu_nu = d x_dst^mu / d x_src^nu, shape (*b, 4, 4). Vectors are pushed forward, v_dst = J v_src;
covectors are carried by the inverse transpose, p_dst = J^{-T} p_src (so p_src = J^T p_dst and
p . v is chart-independent).

Kerr-Schild (Kerr 1963; Visser, "The Kerr spacetime: a brief introduction", arXiv:0706.0622,
eqs. 8-14 and 32-35), with sigma = +1 for the ingoing chart (regular across the future horizon)
and sigma = -1 for the outgoing one (regular across the past horizon, which rays traced
backward in time cross):

    dt_KS = dt_BL + sigma (2 M r / Delta) dr,     dphi_KS = dphi_BL + sigma (a / Delta) dr,
    x + i y = (r + i sigma a) sin(theta) exp(i phi_KS),     z = r cos(theta),

and r(x, y, z) is the positive root of r^4 - (R^2 - a^2) r^2 - a^2 z^2 = 0, R^2 = x^2 + y^2 + z^2.
The outgoing chart is the ingoing one composed with the isometry (t, phi) -> (-t, -phi) and the
reflection y -> -y.
"""

from __future__ import annotations

from ._array import DENOMINATOR_FLOOR, away_from_zero, mat_vec, matrix, namespace, vector


# --------------------------------------------------------------------------------- covectors
def push_vector(dst_from_src, v_up):
    """v_dst = J v_src, shape (*b, 4)."""
    return mat_vec(dst_from_src, v_up)


def carry_covector(dst_from_src, p_src):
    """p_dst = J^{-T} p_src (solves J^T p_dst = p_src), shape (*b, 4)."""
    xp = namespace(dst_from_src, p_src)
    return xp.linalg.solve(xp.matrix_transpose(dst_from_src), p_src[..., None])[..., 0]


def pull_covector(dst_from_src, p_dst):
    """p_src = J^T p_dst, shape (*b, 4)."""
    xp = namespace(dst_from_src, p_dst)
    return mat_vec(xp.matrix_transpose(dst_from_src), p_dst)


# ---------------------------------------------------------------------- flat space, M = 0
def cartesian_from_spherical(x_sph):
    """(t, r, theta, phi) -> (t, x, y, z), shape (*b, 4)."""
    xp = namespace(x_sph)
    t, r, theta, phi = (x_sph[..., i] for i in range(4))
    return vector(
        xp, [t, r * xp.sin(theta) * xp.cos(phi), r * xp.sin(theta) * xp.sin(phi), r * xp.cos(theta)]
    )


def spherical_from_cartesian(x_cart):
    """(t, x, y, z) -> (t, r, theta, phi), theta in [0, pi], phi in (-pi, pi]."""
    xp = namespace(x_cart)
    t, x, y, z = (x_cart[..., i] for i in range(4))
    r = xp.sqrt(x**2 + y**2 + z**2)
    theta = xp.atan2(xp.sqrt(x**2 + y**2), z)
    return vector(xp, [t, r, theta, xp.atan2(y, x)])


def cartesian_from_spherical_jacobian(x_sph):
    """d(t, x, y, z) / d(t, r, theta, phi) at spherical x_sph, shape (*b, 4, 4)."""
    xp = namespace(x_sph)
    r, theta, phi = x_sph[..., 1], x_sph[..., 2], x_sph[..., 3]
    st, ct, sp, cp = xp.sin(theta), xp.cos(theta), xp.sin(phi), xp.cos(phi)
    zero, one = xp.zeros_like(r), xp.ones_like(r)
    return matrix(
        xp,
        [
            [one, zero, zero, zero],
            [zero, st * cp, r * ct * cp, -r * st * sp],
            [zero, st * sp, r * ct * sp, r * st * cp],
            [zero, ct, -r * st, zero],
        ],
    )


# ------------------------------------------------------------------------------ Kerr-Schild
def kerr_schild_radius(x_up, a):
    """Boyer-Lindquist r of a Kerr-Schild point: the positive root of
    r^4 - (R^2 - a^2) r^2 - a^2 z^2 = 0, shape (*b,).

    Two algebraically equal forms avoid cancellation: r^2 = (u + sqrt(D)) / 2 for u = R^2 - a^2
    >= 0, r^2 = 2 a^2 z^2 / (sqrt(D) - u) for u < 0 (inside the ring), D = u^2 + 4 a^2 z^2.
    r is regular everywhere except on the ring r = 0, z = 0 (the curvature singularity).
    """
    xp = namespace(x_up)
    x, y, z = x_up[..., 1], x_up[..., 2], x_up[..., 3]
    u = x**2 + y**2 + z**2 - a**2
    sqrt_d = xp.sqrt(xp.maximum(u**2 + 4.0 * a**2 * z**2, DENOMINATOR_FLOOR))
    outer = xp.where(u >= 0, u + sqrt_d, 1.0) * 0.5
    inner_denominator = xp.where(u < 0, sqrt_d - u, 1.0)
    inner = 2.0 * a**2 * z**2 / inner_denominator
    r_squared = xp.where(u >= 0, outer, inner)
    return xp.sqrt(xp.maximum(r_squared, DENOMINATOR_FLOOR))


def _horizon_logs(r, mass, spin):
    """T(r) = int 2 M r / Delta dr and Phi(r) = int a / Delta dr (integration constants 0).

    With r_+- = M (1 +- k), k = sqrt(1 - spin^2):
    T = (1/k) [r_+ ln|r - r_+| - r_- ln|r - r_-|],  Phi = (spin / (2 k)) ln|(r - r_+)/(r - r_-)|
    (finite for M -> 0 at fixed spin).
    """
    xp = namespace(r)
    k = xp.sqrt(1.0 - spin**2)
    r_plus, r_minus = mass * (1.0 + k), mass * (1.0 - k)
    log_plus = xp.log(xp.maximum(xp.abs(r - r_plus), DENOMINATOR_FLOOR))
    log_minus = xp.log(xp.maximum(xp.abs(r - r_minus), DENOMINATOR_FLOOR))
    return (r_plus * log_plus - r_minus * log_minus) / k, 0.5 * spin / k * (log_plus - log_minus)


def kerr_schild_from_boyer_lindquist(x_bl, mass, spin, ingoing=True):
    """(t, r, theta, phi)_BL -> (t, x, y, z)_KS, shape (*b, 4). Singular on the horizon
    (Delta = 0), where the Boyer-Lindquist chart is."""
    xp = namespace(x_bl)
    sigma = 1.0 if ingoing else -1.0
    a = spin * mass
    t, r, theta, phi = (x_bl[..., i] for i in range(4))
    big_t, big_phi = _horizon_logs(r, mass, spin)
    t_ks, phi_ks = t + sigma * big_t, phi + sigma * big_phi
    st = xp.sin(theta)
    return vector(
        xp,
        [
            t_ks,
            st * (r * xp.cos(phi_ks) - sigma * a * xp.sin(phi_ks)),
            st * (r * xp.sin(phi_ks) + sigma * a * xp.cos(phi_ks)),
            r * xp.cos(theta),
        ],
    )


def boyer_lindquist_from_kerr_schild(x_ks, mass, spin, ingoing=True):
    """(t, x, y, z)_KS -> (t, r, theta, phi)_BL, theta in [0, pi], phi in (-pi, pi]."""
    xp = namespace(x_ks)
    sigma = 1.0 if ingoing else -1.0
    a = spin * mass
    r = kerr_schild_radius(x_ks, a)
    cos_theta = xp.clip(x_ks[..., 3] / r, -1.0, 1.0)
    theta = xp.acos(cos_theta)
    big_t, big_phi = _horizon_logs(r, mass, spin)
    phi_ks = xp.atan2(x_ks[..., 2], x_ks[..., 1]) - xp.atan2(sigma * a * xp.ones_like(r), r)
    phi = phi_ks - sigma * big_phi
    phi = xp.atan2(xp.sin(phi), xp.cos(phi))
    return vector(xp, [x_ks[..., 0] - sigma * big_t, r, theta, phi])


def kerr_schild_from_boyer_lindquist_jacobian(x_bl, mass, spin, ingoing=True):
    """J = d x_KS / d x_BL at the Boyer-Lindquist point x_bl, shape (*b, 4, 4)."""
    xp = namespace(x_bl)
    sigma = 1.0 if ingoing else -1.0
    a = spin * mass
    x_ks = kerr_schild_from_boyer_lindquist(x_bl, mass, spin, ingoing)
    x, y = x_ks[..., 1], x_ks[..., 2]
    r, theta = x_bl[..., 1], x_bl[..., 2]
    _, big_phi = _horizon_logs(r, mass, spin)
    phi_ks = x_bl[..., 3] + sigma * big_phi
    delta = away_from_zero(xp, r**2 - 2.0 * mass * r + a**2, DENOMINATOR_FLOOR)
    st, ct, sp, cp = xp.sin(theta), xp.cos(theta), xp.sin(phi_ks), xp.cos(phi_ks)
    dphi_ks_dr = sigma * a / delta
    zero, one = xp.zeros_like(r), xp.ones_like(r)
    # d(x, y)/d phi_KS = (-y, x); phi_KS depends on r and on phi_BL
    return matrix(
        xp,
        [
            [one, sigma * 2.0 * mass * r / delta, zero, zero],
            [zero, st * cp - y * dphi_ks_dr, ct * (r * cp - sigma * a * sp), -y],
            [zero, st * sp + x * dphi_ks_dr, ct * (r * sp + sigma * a * cp), x],
            [zero, ct, -r * st, zero],
        ],
    )
