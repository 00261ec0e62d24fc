"""The Kerr black hole in Boyer-Lindquist coordinates, and its 3+1 quantities.

G = c = 1, lengths in the units of ``mass`` (normally M = 1); signature (-, +, +, +);
x_up = (t, r, theta, phi), chart "boyer_lindquist"; ``spin`` is the dimensionless a/M, a =
spin * M. The metric in 3+1 form (DNGR = James et al. 2015, CQG 32 065001, eqs. A.1-A.2):

    ds^2 = -alpha^2 dt^2 + (rho^2 / Delta) dr^2 + rho^2 dtheta^2 + varpi^2 (dphi - omega dt)^2,
    rho^2 = r^2 + a^2 cos^2 theta,   Delta = r^2 - 2 M r + a^2,
    Sigma^2 = (r^2 + a^2)^2 - a^2 Delta sin^2 theta,
    alpha = rho sqrt(Delta) / Sigma,   omega = 2 M a r / Sigma^2,   varpi = Sigma sin theta / rho.

The chart is singular on the axis (sin theta = 0) and on the horizon (Delta = 0); the formulas
floor those denominators so they stay finite there, but rays should be carried in
:class:`metrics.KerrSchild` near the axis.
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

from ._array import DENOMINATOR_FLOOR, SIN_FLOOR, away_from_zero, matrix, namespace, vector
from ._base import AbstractMetric, carter_q
from ._charts import (
    carry_covector,
    kerr_schild_from_boyer_lindquist,
    kerr_schild_from_boyer_lindquist_jacobian,
)
from ._parameters import check_mass, check_spin, metric_param
from ._pytree import pytree_dataclass
from ._sincos import sincos


class KerrLapseShift(NamedTuple):
    """DNGR (A.2) quantities, each of shape (*b,): lapse ``alpha``, frame-dragging angular
    velocity ``omega`` (= -g_tphi / g_phiphi), cylindrical radius ``varpi`` (= sqrt(g_phiphi)),
    and ``rho``, ``delta`` (Delta), ``sigma`` (Sigma)."""

    alpha: object
    omega: object
    varpi: object
    rho: object
    delta: object
    sigma: object


def kerr_lapse_shift(r, theta, a, mass=1.0):
    """The 3+1 quantities of Kerr at Boyer-Lindquist (r, theta), DNGR (A.2), for the spin
    parameter ``a`` in units of length (a = spin * M; with M = 1, a is a/M).

    Defined outside the horizon (Delta > 0); alpha is 0 where Delta <= 0.
    """
    xp = namespace(r, theta)
    rho2 = r**2 + (a * xp.cos(theta)) ** 2
    delta = r**2 - 2.0 * mass * r + a**2
    sigma2 = (r**2 + a**2) ** 2 - a**2 * delta * xp.sin(theta) ** 2
    rho, sigma = xp.sqrt(rho2), xp.sqrt(sigma2)
    alpha = rho * xp.sqrt(xp.maximum(delta, 0.0)) / sigma
    return KerrLapseShift(
        alpha=alpha,
        omega=2.0 * mass * a * r / sigma2,
        varpi=sigma * xp.sin(theta) / rho,
        rho=rho,
        delta=delta,
        sigma=sigma,
    )


@pytree_dataclass
class Kerr(AbstractMetric):
    """Kerr spacetime of mass M and spin a/M in [0, 1), Boyer-Lindquist chart.

    ZAMO (FIDO): u = (d_t + omega d_phi) / alpha with legs e_r = (sqrt(Delta)/rho) d_r,
    e_theta = d_theta / rho, e_phi = d_phi / varpi (DNGR A.3), outside the horizon. Static
    observer: u = d_t / sqrt(-g_tt), outside the ergosphere only. Conserved: E = -p_t,
    L_z = p_phi and Carter's Q = p_theta^2 + cos^2 theta (L_z^2 / sin^2 theta - a^2 E^2).
    """

    mass: float = metric_param(1.0, doc="mass M (the unit of length and time)", min=0.0)
    spin: float = metric_param(0.0, doc="dimensionless spin a/M, in [0, 1)", min=0.0, max=1.0)

    chart: ClassVar[str] = "boyer_lindquist"

    @classmethod
    def create(cls, mass=1.0, spin=0.0):
        """A checked instance: ValueError unless mass > 0 and 0 <= spin < 1."""
        out = cls(mass=mass, spin=spin)
        out.validate()
        return out

    @classmethod
    def from_params(cls, **params):
        """The scene loader's constructor: a checked instance (see :meth:`create`)."""
        return cls.create(**params)

    def validate(self):
        """ValueError unless mass > 0 and spin a/M in [0, 1) (concrete parameters only)."""
        check_mass(self.mass)
        check_spin(self.spin)

    @property
    def a(self):
        """Spin parameter a = (a/M) M, in units of length."""
        return self.spin * self.mass

    def horizon_radius(self):
        return self.mass * (1.0 + (1.0 - self.spin**2) ** 0.5)

    def lapse_shift(self, x_up):
        """:func:`kerr_lapse_shift` at x_up."""
        return kerr_lapse_shift(x_up[..., 1], x_up[..., 2], self.a, self.mass)

    def g_dd(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        m, a = self.mass, self.a
        s2 = xp.sin(theta) ** 2
        rho2 = r**2 + a**2 * xp.cos(theta) ** 2
        delta = away_from_zero(xp, r**2 - 2.0 * m * r + a**2, DENOMINATOR_FLOOR)
        zero = xp.zeros_like(r)
        g_tt = -(1.0 - 2.0 * m * r / rho2)
        g_tphi = -2.0 * m * a * r * s2 / rho2
        g_phiphi = (r**2 + a**2 + 2.0 * m * a**2 * r * s2 / rho2) * s2
        return matrix(
            xp,
            [
                [g_tt, zero, zero, g_tphi],
                [zero, rho2 / delta, zero, zero],
                [zero, zero, rho2, zero],
                [g_tphi, zero, zero, g_phiphi],
            ],
        )

    def g_uu(self, x_up):
        """Closed-form inverse (MTW 33.2 raised): g^tt = -Sigma^2/(rho^2 Delta),
        g^tphi = -2Mar/(rho^2 Delta), g^phiphi = (Delta - a^2 sin^2)/(rho^2 Delta sin^2),
        g^rr = Delta/rho^2, g^thetatheta = 1/rho^2."""
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        m, a = self.mass, self.a
        sin_theta, cos_theta = sincos(theta)
        st = away_from_zero(xp, sin_theta, SIN_FLOOR)
        s2 = st**2
        rho2 = away_from_zero(xp, r**2 + a**2 * cos_theta**2, DENOMINATOR_FLOOR)
        delta_raw = r**2 - 2.0 * m * r + a**2
        delta = away_from_zero(xp, delta_raw, DENOMINATOR_FLOOR)
        sigma2 = (r**2 + a**2) ** 2 - a**2 * delta_raw * s2
        zero = xp.zeros_like(r)
        g_tt = -sigma2 / (rho2 * delta)
        g_tphi = -2.0 * m * a * r / (rho2 * delta)
        g_phiphi = (delta_raw - a**2 * s2) / (rho2 * delta * s2)
        return matrix(
            xp,
            [
                [g_tt, zero, zero, g_tphi],
                [zero, delta_raw / rho2, zero, zero],
                [zero, zero, 1.0 / rho2, zero],
                [g_tphi, zero, zero, g_phiphi],
            ],
        )

    def dg_dd(self, x_up):
        """Closed-form d_r and d_theta of the Boyer-Lindquist components (d_t = d_phi = 0)."""
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        m, a = self.mass, self.a
        st, ct = xp.sin(theta), xp.cos(theta)
        s2, sc = st**2, st * ct
        rho2 = r**2 + a**2 * ct**2
        rho4 = rho2**2
        delta = away_from_zero(xp, r**2 - 2.0 * m * r + a**2, DENOMINATOR_FLOOR)
        d_rho2_r = 2.0 * r
        d_rho2_theta = -2.0 * a**2 * sc
        zero = xp.zeros_like(r)
        zero_matrix = matrix(xp, [[zero] * 4] * 4)
        # d_r of (2 M r / rho^2) = 2 M (rho^2 - 2 r^2) / rho^4
        dr_mr = 2.0 * m * (rho2 - 2.0 * r**2) / rho4
        dr_tt = dr_mr
        dr_tphi = -a * s2 * dr_mr
        dr_rr = (d_rho2_r * delta - rho2 * (2.0 * r - 2.0 * m)) / delta**2
        dr_phiphi = (2.0 * r + a**2 * s2 * dr_mr) * s2
        # d_theta of (2 M r / rho^2) = 4 M r a^2 sin cos / rho^4
        dth_mr = 4.0 * m * r * a**2 * sc / rho4
        dth_tt = dth_mr
        dth_tphi = -4.0 * m * a * r * sc * (r**2 + a**2) / rho4
        dth_rr = d_rho2_theta / delta
        dth_phiphi = (
            2.0 * sc * (r**2 + a**2)
            + 4.0 * m * a**2 * r * s2 * sc * (2.0 * rho2 + a**2 * s2) / rho4
        )
        d_r = matrix(
            xp,
            [
                [dr_tt, zero, zero, dr_tphi],
                [zero, dr_rr, zero, zero],
                [zero, zero, d_rho2_r, zero],
                [dr_tphi, zero, zero, dr_phiphi],
            ],
        )
        d_theta = matrix(
            xp,
            [
                [dth_tt, zero, zero, dth_tphi],
                [zero, dth_rr, zero, zero],
                [zero, zero, d_rho2_theta, zero],
                [dth_tphi, zero, zero, dth_phiphi],
            ],
        )
        return xp.stack([zero_matrix, d_r, d_theta, zero_matrix], axis=-3)

    def hamiltonian_rhs(self, x_up, p_down):
        """Closed form of Hamilton's equations, from 2 rho^2 H = F with (cf. DNGR A.15, MTW 33.32)

            F = Delta p_r^2 + p_theta^2 - A^2 / Delta + B^2,
            A = (r^2 + a^2) p_t + a p_phi,   B = a sin(theta) p_t + p_phi / sin(theta),

        so dx^mu = (dF/dp_mu) / (2 rho^2), dp_r = -(d_r F - 4 r H) / (2 rho^2),
        dp_theta = -(d_theta F + 4 a^2 sin cos H) / (2 rho^2); p_t and p_phi are constant.
        Valid for any p (not only null), so it is the exact gradient of :meth:`hamiltonian`.
        """
        xp = namespace(x_up, p_down)
        r, theta = x_up[..., 1], x_up[..., 2]
        p_t, p_r, p_theta, p_phi = (p_down[..., i] for i in range(4))
        m, a = self.mass, self.a
        sin_theta, ct = sincos(theta)
        st = away_from_zero(xp, sin_theta, SIN_FLOOR)
        rho2 = away_from_zero(xp, r**2 + (a * ct) ** 2, DENOMINATOR_FLOOR)
        delta = away_from_zero(xp, r**2 - 2.0 * m * r + a**2, DENOMINATOR_FLOOR)
        d_delta = 2.0 * (r - m)
        big_a = (r**2 + a**2) * p_t + a * p_phi
        big_b = a * st * p_t + p_phi / st
        big_f = delta * p_r**2 + p_theta**2 - big_a**2 / delta + big_b**2
        h = big_f / (2.0 * rho2)
        dx_up = vector(
            xp,
            [
                (-big_a * (r**2 + a**2) / delta + big_b * a * st) / rho2,
                delta * p_r / rho2,
                p_theta / rho2,
                (-big_a * a / delta + big_b / st) / rho2,
            ],
        )
        d_r_f = d_delta * p_r**2 - 4.0 * r * p_t * big_a / delta + big_a**2 * d_delta / delta**2
        d_theta_f = 2.0 * big_b * ct * (a * p_t - p_phi / st**2)
        zero = xp.zeros_like(r)
        dp_down = vector(
            xp,
            [
                zero,
                -(d_r_f - 4.0 * r * h) / (2.0 * rho2),
                -(d_theta_f + 4.0 * a**2 * st * ct * h) / (2.0 * rho2),
                zero,
            ],
        )
        return dx_up, dp_down

    def conserved(self, x_up, p_down):
        xp = namespace(x_up, p_down)
        out = super().conserved(x_up, p_down)
        out["Q"] = carter_q(xp, x_up[..., 2], p_down[..., 2], out["E"], out["L_z"], self.a)
        return out

    def chart_maps(self):
        return {"kerr_schild": self.to_kerr_schild}

    def to_kerr_schild(self, x_up, p_down, ingoing=True):
        """(x, p) in the Cartesian Kerr-Schild chart: x_KS = map(x_BL), p_KS = J^{-T} p_BL."""
        jac = kerr_schild_from_boyer_lindquist_jacobian(x_up, self.mass, self.spin, ingoing)
        return (
            kerr_schild_from_boyer_lindquist(x_up, self.mass, self.spin, ingoing),
            carry_covector(jac, p_down),
        )
