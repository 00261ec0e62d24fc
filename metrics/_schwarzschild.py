"""The Schwarzschild black hole in Schwarzschild coordinates.

G = c = 1, lengths in the units of ``mass`` (normally M = 1); signature (-, +, +, +);
x_up = (t, r, theta, phi), chart "schwarzschild". With f = 1 - 2M/r (MTW 31.1):

    ds^2 = -f dt^2 + dr^2 / f + r^2 (dtheta^2 + sin^2 theta dphi^2).

Singular at the horizon r = 2M and on the axis (coordinates only). The metric, its
derivatives and Hamilton's equations are written out here on their own (not as Kerr with
a = 0), so that the Kerr(a = 0) comparison is a real test.
"""

from __future__ import annotations

from typing import ClassVar

from ._array import DENOMINATOR_FLOOR, SIN_FLOOR, away_from_zero, matrix, namespace, vector
from ._base import AbstractMetric, carter_q
from ._charts import (
    carry_covector,
    kerr_schild_from_boyer_lindquist,
    kerr_schild_from_boyer_lindquist_jacobian,
)
from ._parameters import check_mass, metric_param
from ._pytree import pytree_dataclass
from ._sincos import sincos


@pytree_dataclass
class Schwarzschild(AbstractMetric):
    """Schwarzschild spacetime of mass M (chart "schwarzschild").

    Static observer = ZAMO (u = d_t / sqrt(f)), legs (r-hat, theta-hat, phi-hat). Conserved:
    E = -p_t, L_z = p_phi, Q = p_theta^2 + cot^2(theta) L_z^2 (total L^2 = Q + L_z^2).
    """

    mass: float = metric_param(1.0, doc="mass M (the unit of length and time)", min=0.0)

    chart: ClassVar[str] = "schwarzschild"

    @classmethod
    def create(cls, mass=1.0):
        """A checked instance: ValueError unless mass > 0."""
        out = cls(mass=mass)
        out.validate()
        return out

    @classmethod
    def from_params(cls, **params):
        """The scene loader's constructor: a checked instance (see :meth:`create`)."""
        return cls.create(**params)

    def validate(self):
        """ValueError unless mass > 0 (call on concrete parameters, outside jit)."""
        check_mass(self.mass)

    def horizon_radius(self):
        return 2.0 * self.mass

    def _f(self, xp, r):
        return 1.0 - 2.0 * self.mass / away_from_zero(xp, r, DENOMINATOR_FLOOR)

    def g_dd(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        f = self._f(xp, r)
        zero = xp.zeros_like(r)
        return matrix(
            xp,
            [
                [-f, zero, zero, zero],
                [zero, 1.0 / away_from_zero(xp, f, DENOMINATOR_FLOOR), zero, zero],
                [zero, zero, r**2, zero],
                [zero, zero, zero, (r * xp.sin(theta)) ** 2],
            ],
        )

    def g_uu(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        f = self._f(xp, r)
        r_safe = away_from_zero(xp, r, SIN_FLOOR)
        sin_theta = away_from_zero(xp, sincos(theta)[0], SIN_FLOOR)
        zero = xp.zeros_like(r)
        return matrix(
            xp,
            [
                [-1.0 / away_from_zero(xp, f, DENOMINATOR_FLOOR), zero, zero, zero],
                [zero, f, zero, zero],
                [zero, zero, 1.0 / r_safe**2, zero],
                [zero, zero, zero, 1.0 / (r_safe * sin_theta) ** 2],
            ],
        )

    def dg_dd(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        m = self.mass
        st, ct = xp.sin(theta), xp.cos(theta)
        r_minus_2m = away_from_zero(xp, r - 2.0 * m, DENOMINATOR_FLOOR)
        r_safe = away_from_zero(xp, r, DENOMINATOR_FLOOR)
        zero = xp.zeros_like(r)
        zero_matrix = matrix(xp, [[zero] * 4] * 4)
        d_r = matrix(
            xp,
            [
                [-2.0 * m / r_safe**2, zero, zero, zero],
                [zero, -2.0 * m / r_minus_2m**2, zero, zero],
                [zero, zero, 2.0 * r, zero],
                [zero, zero, zero, 2.0 * r * st**2],
            ],
        )
        d_theta = matrix(
            xp, [[zero] * 4, [zero] * 4, [zero] * 4, [zero, zero, zero, 2.0 * r**2 * st * ct]]
        )
        return xp.stack([zero_matrix, d_r, d_theta, zero_matrix], axis=-3)

    def hamiltonian_rhs(self, x_up, p_down):
        """Closed form of Hamilton's equations for
        H = 1/2 [-p_t^2 / f + f p_r^2 + p_theta^2 / r^2 + p_phi^2 / (r^2 sin^2 theta)]."""
        xp = namespace(x_up, p_down)
        r, theta = x_up[..., 1], x_up[..., 2]
        p_t, p_r, p_theta, p_phi = (p_down[..., i] for i in range(4))
        m = self.mass
        r = away_from_zero(xp, r, DENOMINATOR_FLOOR)
        f = away_from_zero(xp, self._f(xp, r), DENOMINATOR_FLOOR)
        df_dr = 2.0 * m / r**2
        sin_theta, ct = sincos(theta)
        inv_st = 1.0 / away_from_zero(xp, sin_theta, SIN_FLOOR)
        # p_phi / sin theta: 0 on the axis for a ray in a meridian plane (p_phi = 0), so the
        # 1 / sin^n terms and their derivatives (the beam's jvp) stay 0 * finite there; as
        # p_phi^2 / (r^2 sin^3) the jvp's 1 / denominator^2 underflows (1e-356) to 0 * inf
        q = p_phi * inv_st
        dx_up = vector(xp, [-p_t / f, f * p_r, p_theta / r**2, q * inv_st / r**2])
        dp_r = -0.5 * (
            p_t**2 * df_dr / f**2 + df_dr * p_r**2 - 2.0 * p_theta**2 / r**3 - 2.0 * q**2 / r**3
        )
        dp_theta = q**2 * ct * inv_st / r**2
        zero = xp.zeros_like(r)
        return dx_up, vector(xp, [zero, dp_r, dp_theta, zero])

    def conserved(self, x_up, p_down):
        xp = namespace(x_up, p_down)
        out = super().conserved(x_up, p_down)
        out["Q"] = carter_q(xp, x_up[..., 2], p_down[..., 2], out["E"], out["L_z"], 0.0)
        return out

    def chart_maps(self):
        return {"kerr_schild": self.to_kerr_schild}

    def to_kerr_schild(self, x_up, p_down, ingoing=True):
        """(x, p) in the Cartesian Kerr-Schild chart of ``KerrSchild(mass, spin=0)``."""
        jac = kerr_schild_from_boyer_lindquist_jacobian(x_up, self.mass, 0.0, ingoing)
        return (
            kerr_schild_from_boyer_lindquist(x_up, self.mass, 0.0, ingoing),
            carry_covector(jac, p_down),
        )
