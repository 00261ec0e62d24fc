"""Kerr null geodesics in Carter's separated form, in Mino time and inverse radius (fast RHS).

G = c = 1, lengths in units of the mass M; signature (-, +, +, +); Boyer-Lindquist chart
x_up = (t, r, theta, phi) (a = 0: the Schwarzschild chart). The constants of a null ray are
E = -p_t, L = p_phi and Carter's constant Q; with P = E (r^2 + a^2) - a L, K = Q + (L - a E)^2
and Delta = r^2 - 2 M r + a^2, Carter's equations (Carter 1968; MTW 33.32; DNGR A.4) separate
in the Mino time tau, d lambda = Sigma d tau, Sigma = rho^2 = r^2 + a^2 cos^2 theta (Mino 2003,
PRD 67 084027):

    (dr/dtau)^2 = R(r) = P^2 - Delta K,
    (dtheta/dtau)^2 = Theta(theta) = Q + cos^2 theta (a^2 E^2 - L^2 / sin^2 theta),
    dphi/dtau = a P / Delta - a E + L / sin^2 theta,
    dt/dtau = (r^2 + a^2) P / Delta - a (a E sin^2 theta - L),
    dlambda/dtau = r^2 + a^2 cos^2 theta.

Far away dr/dtau ~ E r^2 (r reaches infinity at a finite tau, a pole that a step-size
controller approaches in many small steps), so the radial coordinate is u = 1/r: with
D = u^4 Delta = u^2 (1 - 2 M u + a^2 u^2), B = a (a E - L) and

    (du/dtau)^2 = U(u) = u^4 R(1/u) = (E + B u^2)^2 - K u^2 (1 - 2 M u + a^2 u^2),

u is nearly linear in tau at large r and every right-hand side is polynomial or regular in u
at u = 0 (infinity), except the quadratures t and lambda (~ 1/u^2: t ~ lambda ~ r there).
The square roots need sign tracking at turning points; their derivatives do not (the
second-order form of Fujita & Hikida 2009, CQG 26 135002, and DNGR's reason for A.15):

    u'' = U'(u) / 2 = 2 B u (E + B u^2) - K u (1 - 3 M u + 2 a^2 u^2),
    theta'' = Theta'(theta) / 2 = cos theta (L^2 / sin^3 theta - a^2 E^2 sin theta).

The state, ``MINO_SIZE`` = 10 components,

    y = (t, u, theta, psi, u', theta', E, L, K, lambda),

holds, in place of phi, psi = phi - a F(r) with F(r) = int dr / Delta =
ln|(r - r_+) / (r - r_-)| / (r_+ - r_-) (so F -> 0 at infinity, psi = phi there): the azimuth
of the outgoing Kerr-Schild-type chart, regular on the past horizon. In BL, dphi/dtau ~
a P / Delta diverges logarithmically at the horizon; a ray traced backward to the horizon
stop (in forward time it leaves the past horizon, dr/dtau = +sqrt(R) -> P) then spent many
small steps there, a third of them rejected, to resolve an azimuth nothing else depends on.
With

    dpsi/dtau = dphi/dtau - (a / Delta) dr/dtau = a (P + dr/dtau) / Delta - a E + L / sin^2
              = a (u^2 P + u') / (u^2 Delta) - a E + L / sin^2 theta,

the divergent parts cancel there (a (P^2 - R) / (Delta (P - dr/dtau)) = a K / (P + sqrt R)
for an outgoing ray): bench_kerr's beams took 22 % fewer step attempts. phi = psi + a F(r)
is restored by :func:`ray_from_mino_state` (the ray's end states) and :func:`mino_position`.

It has u' = du/dtau = -(1 - 2 M u + a^2 u^2) p_r, theta' = p_theta, the constants (zero
derivative: exactly conserved) and the affine parameter lambda as a quadrature. u'^2 - U and
theta'^2 - Theta are first integrals of the second-order system, zero for a state made by
:func:`mino_state_from_ray`, so the flow stays null up to the integration error. The flow is
regular at turning points and finite on the horizon (only t diverges there, logarithmically:
a quadrature nothing reads back, and out of the error norm). K is computed as
p_theta^2 + (L / sin theta - a E sin theta)^2, equal to Q + (L - a E)^2 identically.

The right-hand sides and H take sin theta and cos theta from :func:`metrics._sincos.sincos`
(polynomials, within 2 ulp of libm): XLA's CPU backend calls libm once per element for
``sin``/``cos``, which was 39 % of a beam trace; with the polynomials a beam costs 1.8x less
(bench_kerr 256x256, one core: 137 -> 77 us per beam).
"""

from __future__ import annotations

from ._array import DENOMINATOR_FLOOR, SIN_FLOOR, away_from_zero, namespace, vector
from ._sincos import sincos

#: components of a Mino-time state
MINO_SIZE = 10
#: index of each component of a Mino-time state (PHI holds psi = phi - a F(r), see above)
T, U, THETA, PHI, DU, DTHETA, E, L, K, AFFINE = range(MINO_SIZE)


def horizon_phase(u, mass, a):
    """a F(r) at u = 1/r, (*b,): F(r) = int dr / Delta = ln|(1 - r_+ u) / (1 - r_- u)| /
    (r_+ - r_-) (zero at infinity; needs |a| < M, r_+ > r_-), so that phi = psi + a F;
    finite on the horizons (the logarithm's argument is floored)."""
    xp = namespace(u)
    root = (mass * mass - a * a) ** 0.5
    r_plus, r_minus = mass + root, mass - root
    outer = xp.maximum(xp.abs(1.0 - r_plus * u), DENOMINATOR_FLOOR)
    inner = xp.maximum(xp.abs(1.0 - r_minus * u), DENOMINATOR_FLOOR)
    return a * (xp.log(outer) - xp.log(inner)) / (r_plus - r_minus)


def mino_rhs(y, mass, a):
    """d y / d tau for Mino-time states y (*b, 10); ``a`` = spin * mass (a length)."""
    xp = namespace(y)
    u, theta, du, dtheta = y[..., U], y[..., THETA], y[..., DU], y[..., DTHETA]
    energy, l_z, k = y[..., E], y[..., L], y[..., K]
    sin_theta, ct = sincos(theta)
    st = away_from_zero(xp, sin_theta, SIN_FLOOR)
    u2 = u * u
    b = a * (a * energy - l_z)
    p_scaled = energy + b * u2  # u^2 P
    delta_scaled = 1.0 - 2.0 * mass * u + a * a * u2  # u^2 Delta
    # u^2 P / (u^2 Delta) = P / Delta, regular at u = 0
    inv_delta = 1.0 / away_from_zero(xp, delta_scaled, DENOMINATOR_FLOOR)
    p_over_delta = p_scaled * inv_delta
    inv_u2 = 1.0 / away_from_zero(xp, u2, DENOMINATOR_FLOOR)
    inv_s2 = 1.0 / (st * st)
    zero = xp.zeros_like(u)
    return vector(
        xp,
        [
            (inv_u2 + a * a) * p_over_delta - a * (a * energy * st * st - l_z),
            du,
            dtheta,
            a * (p_scaled + du) * inv_delta - a * energy + l_z * inv_s2,  # psi: see above
            u * (2.0 * b * p_scaled - k * (1.0 - 3.0 * mass * u + 2.0 * a * a * u2)),
            ct * (l_z * l_z * inv_s2 / st - a * a * energy * energy * st),
            zero,
            zero,
            zero,
            inv_u2 + (a * ct) ** 2,
        ],
    )


def mino_position(y, mass, a):
    """x_up (*b, 4) = (t, 1/u, theta, phi = psi + a F) of Mino-time states y (*b, 10)."""
    xp = namespace(y)
    u = away_from_zero(xp, y[..., U], DENOMINATOR_FLOOR)
    return vector(
        xp, [y[..., T], 1.0 / u, y[..., THETA], y[..., PHI] + horizon_phase(y[..., U], mass, a)]
    )


def mino_state_from_ray(x_up, p_down, mass, a, affine=None):
    """The Mino-time state (*b, 10) of the ray (x_up, p_down) (*b, 4) (r > 0); affine
    parameter 0 unless ``affine`` (*b,) is given."""
    xp = namespace(x_up, p_down)
    r, theta = x_up[..., 1], x_up[..., 2]
    energy, p_r, p_theta, l_z = (-p_down[..., 0], p_down[..., 1], p_down[..., 2], p_down[..., 3])
    st = away_from_zero(xp, xp.sin(theta), SIN_FLOOR)
    u = 1.0 / away_from_zero(xp, r, DENOMINATOR_FLOOR)
    delta_scaled = 1.0 - 2.0 * mass * u + a * a * u * u
    k = p_theta**2 + (l_z / st - a * energy * st) ** 2
    lam = xp.zeros_like(r) if affine is None else affine
    psi = x_up[..., 3] - horizon_phase(u, mass, a)
    return vector(
        xp, [x_up[..., 0], u, theta, psi, -delta_scaled * p_r, p_theta, energy, l_z, k, lam]
    )


def ray_from_mino_state(y, mass, a):
    """(x_up, p_down), each (*b, 4), of Mino-time states y (*b, 10): r = 1/u,
    p_r = -u' / (1 - 2 M u + a^2 u^2), p_theta = theta', p_t = -E, p_phi = L."""
    xp = namespace(y)
    u = y[..., U]
    delta_scaled = away_from_zero(xp, 1.0 - 2.0 * mass * u + a * a * u * u, DENOMINATOR_FLOOR)
    p_down = vector(xp, [-y[..., E], -y[..., DU] / delta_scaled, y[..., DTHETA], y[..., L]])
    return mino_position(y, mass, a), p_down


def mino_hamiltonian(y, mass, a):
    """H = 1/2 g^{mu nu} p_mu p_nu of the ray a Mino-time state stands for, (*b,), 0 on a
    null ray: 2 Sigma H = (u'^2 - U(u)) / (u^2 (1 - 2 M u + a^2 u^2)) + theta'^2 - Theta."""
    xp = namespace(y)
    u, theta, du, dtheta = y[..., U], y[..., THETA], y[..., DU], y[..., DTHETA]
    energy, l_z, k = y[..., E], y[..., L], y[..., K]
    sin_theta, ct = sincos(theta)
    st = away_from_zero(xp, sin_theta, SIN_FLOOR)
    u2 = u * u
    delta_scaled = away_from_zero(xp, 1.0 - 2.0 * mass * u + a * a * u2, DENOMINATOR_FLOOR)
    b = a * (a * energy - l_z)
    big_u = (energy + b * u2) ** 2 - k * u2 * delta_scaled
    # Theta = K - (L / sin - a E sin)^2; everything times u^2 (Sigma u^2 = 1 + a^2 cos^2 u^2)
    polar = dtheta * dtheta + (l_z / st - a * energy * st) ** 2 - k
    return ((du * du - big_u) / delta_scaled + u2 * polar) / (2.0 * (1.0 + (a * ct) ** 2 * u2))


def mino_rhs_with_tangents(y, tangents, mass, a):
    """:func:`mino_rhs` at y (*b, 10) and its linearisation applied to each of ``tangents``
    (a sequence of (*b, 10) deviation vectors): (f, [J dy for dy in tangents]).

    The Jacobian is written out (it shares every subexpression with f, and E, L, K are
    constants), about 1.5x cheaper than a generic jvp; held to ``jax.jvp`` of :func:`mino_rhs`
    by tests/unit/test_kerr_mino.py.
    """
    xp = namespace(y)
    u_raw, theta, du, dtheta = y[..., U], y[..., THETA], y[..., DU], y[..., DTHETA]
    energy, l_z, k = y[..., E], y[..., L], y[..., K]
    sin_theta, ct = sincos(theta)
    st = away_from_zero(xp, sin_theta, SIN_FLOOR)
    u = away_from_zero(xp, u_raw, DENOMINATOR_FLOOR)
    inv_u = 1.0 / u
    inv_u2 = inv_u * inv_u
    u2 = u_raw * u_raw
    a2 = a * a
    b = a * (a * energy - l_z)
    p_scaled = energy + b * u2
    delta_scaled = away_from_zero(xp, 1.0 - 2.0 * mass * u_raw + a2 * u2, DENOMINATOR_FLOOR)
    inv_delta = 1.0 / delta_scaled
    p_over_delta = p_scaled * inv_delta
    inv_s = 1.0 / st
    inv_s2 = inv_s * inv_s
    g_u = 1.0 - 3.0 * mass * u_raw + 2.0 * a2 * u2
    radial_force = 2.0 * b * p_scaled - k * g_u
    polar_h = l_z * l_z * inv_s2 * inv_s - a2 * energy * energy * st
    zero = xp.zeros_like(u_raw)
    f = vector(
        xp,
        [
            (inv_u2 + a2) * p_over_delta - a * (a * energy * st * st - l_z),
            du,
            dtheta,
            a * (p_scaled + du) * inv_delta - a * energy + l_z * inv_s2,
            u_raw * radial_force,
            ct * polar_h,
            zero,
            zero,
            zero,
            inv_u2 + a2 * ct * ct,
        ],
    )
    out = []
    for tangent in tangents:
        d_u, d_theta, d_du, d_dtheta = (
            tangent[..., U],
            tangent[..., THETA],
            tangent[..., DU],
            tangent[..., DTHETA],
        )
        d_e, d_l, d_k = tangent[..., E], tangent[..., L], tangent[..., K]
        d_b = a * (a * d_e - d_l)
        d_p = d_e + d_b * u2 + 2.0 * b * u_raw * d_u
        d_delta = (2.0 * a2 * u_raw - 2.0 * mass) * d_u
        d_pod = (d_p - p_over_delta * d_delta) * inv_delta
        d_inv_u2 = -2.0 * inv_u2 * inv_u * d_u
        d_inv_s2 = -2.0 * inv_s2 * inv_s * ct * d_theta
        d_g = (4.0 * a2 * u_raw - 3.0 * mass) * d_u
        d_h = (
            2.0 * l_z * d_l * inv_s2 * inv_s
            - 3.0 * l_z * l_z * inv_s2 * inv_s2 * ct * d_theta
            - a2 * (2.0 * energy * d_e * st + energy * energy * ct * d_theta)
        )
        out.append(
            vector(
                xp,
                [
                    d_inv_u2 * p_over_delta
                    + (inv_u2 + a2) * d_pod
                    - a * (a * d_e * st * st + 2.0 * a * energy * st * ct * d_theta - d_l),
                    d_du,
                    d_dtheta,
                    a * (d_pod + (d_du - du * inv_delta * d_delta) * inv_delta)
                    - a * d_e
                    + d_l * inv_s2
                    + l_z * d_inv_s2,
                    d_u * radial_force
                    + u_raw * (2.0 * d_b * p_scaled + 2.0 * b * d_p - d_k * g_u - k * d_g),
                    -st * d_theta * polar_h + ct * d_h,
                    zero,
                    zero,
                    zero,
                    d_inv_u2 - 2.0 * a2 * ct * st * d_theta,
                ],
            )
        )
    return f, out
