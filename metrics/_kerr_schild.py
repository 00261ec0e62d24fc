"""The Kerr black hole in Cartesian Kerr-Schild coordinates.

G = c = 1, lengths in the units of ``mass``; signature (-, +, +, +); x_up = (t, x, y, z), chart
"kerr_schild"; ``spin`` = a/M, a = spin * M, the spin along +z. The metric is flat plus a null
dyad (Kerr 1963; Visser, arXiv:0706.0622, eq. 32-35):

    g_{mu nu} = eta_{mu nu} + f l_mu l_nu,      f = 2 M r^3 / (r^4 + a^2 z^2),
    l_mu = (1, sigma (r x + sigma a y) / (r^2 + a^2), sigma (r y - sigma a x) / (r^2 + a^2),
            sigma z / r),
    g^{mu nu} = eta^{mu nu} - f l^mu l^nu        (l is null for both eta and g),

with r(x, y, z) the positive root of r^4 - (R^2 - a^2) r^2 - a^2 z^2 = 0 (see
``metrics._charts``), sigma = +1 for the ingoing chart (regular across the future horizon) and
sigma = -1 for the outgoing one (regular across the past horizon). Both are regular on the axis
and across their horizon; only the ring r = 0, z = 0 is singular.

Which to use: a ray traced backward from the camera (past-directed) that falls toward the hole
approaches the *past* horizon; in the ingoing chart it piles up at r -> r_+ with t -> -inf, as
in Boyer-Lindquist, while the outgoing chart carries it smoothly through r_+.
"""

from __future__ import annotations

from typing import ClassVar

from ._array import DENOMINATOR_FLOOR, away_from_zero, matrix, namespace, vector
from ._base import AbstractMetric
from ._charts import (
    boyer_lindquist_from_kerr_schild,
    kerr_schild_from_boyer_lindquist_jacobian,
    kerr_schild_radius,
    pull_covector,
)
from ._kerr import Kerr, kerr_lapse_shift
from ._parameters import check_mass, check_spin, metric_param
from ._pytree import pytree_dataclass, static_field
from ._tetrad import gram_schmidt_tetrad


@pytree_dataclass
class KerrSchild(AbstractMetric):
    """Kerr spacetime of mass M and spin a/M in [0, 1), Cartesian Kerr-Schild chart.

    ``ingoing`` (static): True for the ingoing chart, False for the outgoing one.
    Observers: the static one (u = d_t / sqrt(-g_tt)) and the Boyer-Lindquist ZAMO
    (u = (d_t + omega d_phi) / alpha with d_phi = (0, -y, x, 0)), both with spatial legs
    (x-hat, y-hat, z-hat) by Gram-Schmidt. Conserved: E, L_z = x p_y - y p_x, Carter's Q.
    """

    mass: float = metric_param(1.0, doc="mass M (the unit of length and time)", min=0.0)
    spin: float = metric_param(0.0, doc="dimensionless spin a/M, in [0, 1)", min=0.0, max=1.0)
    ingoing: bool = static_field(default=True)

    chart: ClassVar[str] = "kerr_schild"

    @classmethod
    def create(cls, mass=1.0, spin=0.0, ingoing=True):
        """A checked instance: ValueError unless mass > 0 and 0 <= spin < 1."""
        out = cls(mass=mass, spin=spin, ingoing=ingoing)
        out.validate()
        return out

    def validate(self):
        """ValueError unless mass > 0 and spin a/M in [0, 1) (concrete parameters only)."""
        check_mass(self.mass)
        check_spin(self.spin)

    @property
    def a(self):
        """Spin parameter a = (a/M) M, in units of length."""
        return self.spin * self.mass

    @property
    def _sigma(self):
        return 1.0 if self.ingoing else -1.0

    def horizon_radius(self):
        return self.mass * (1.0 + (1.0 - self.spin**2) ** 0.5)

    def radius(self, x_up):
        """Boyer-Lindquist r of the point (the quartic's positive root), shape (*b,)."""
        return kerr_schild_radius(x_up, self.a)

    def _f_and_l_down(self, x_up):
        xp = namespace(x_up)
        a, sigma = self.a, self._sigma
        x, y, z = x_up[..., 1], x_up[..., 2], x_up[..., 3]
        r = self.radius(x_up)
        r2_a2 = r**2 + a**2
        f = 2.0 * self.mass * r**3 / away_from_zero(xp, r**4 + (a * z) ** 2, DENOMINATOR_FLOOR)
        l_down = vector(
            xp,
            [
                xp.ones_like(r),
                sigma * (r * x + sigma * a * y) / r2_a2,
                sigma * (r * y - sigma * a * x) / r2_a2,
                sigma * z / r,
            ],
        )
        return f, l_down

    def _flat(self, xp, f):
        zero, one = xp.zeros_like(f), xp.ones_like(f)
        return matrix(
            xp,
            [
                [-one, zero, zero, zero],
                [zero, one, zero, zero],
                [zero, zero, one, zero],
                [zero, zero, zero, one],
            ],
        )

    def g_dd(self, x_up):
        xp = namespace(x_up)
        f, l_down = self._f_and_l_down(x_up)
        # f (l_i l_j): the outer product first, so g_dd is exactly symmetric
        outer = l_down[..., :, None] * l_down[..., None, :]
        return self._flat(xp, f) + f[..., None, None] * outer

    def g_uu(self, x_up):
        """Closed form eta^{mu nu} - f l^mu l^nu, with l^mu = eta^{mu nu} l_nu."""
        xp = namespace(x_up)
        f, l_down = self._f_and_l_down(x_up)
        l_up = vector(xp, [-l_down[..., 0], l_down[..., 1], l_down[..., 2], l_down[..., 3]])
        outer = l_up[..., :, None] * l_up[..., None, :]
        return self._flat(xp, f) - f[..., None, None] * outer

    def zamo_tetrad(self, x_up):
        """The Boyer-Lindquist ZAMO, u = (d_t + omega d_phi) / alpha (a Killing-adapted
        observer, the same in both charts; outside the horizon only), spatial legs
        (x-hat, y-hat, z-hat). Not the normal of the Kerr-Schild slices, which falls in."""
        xp = namespace(x_up)
        r = self.radius(x_up)
        cos_theta = xp.clip(x_up[..., 3] / r, -1.0, 1.0)
        quantities = kerr_lapse_shift(r, xp.acos(cos_theta), self.a, self.mass)
        alpha = xp.maximum(quantities.alpha, 1e-300)
        omega = quantities.omega
        u_up = vector(
            xp,
            [
                1.0 / alpha,
                -omega * x_up[..., 2] / alpha,
                omega * x_up[..., 1] / alpha,
                xp.zeros_like(r),
            ],
        )
        return gram_schmidt_tetrad(self.g_dd(x_up), u_up)

    def conserved(self, x_up, p_down):
        """E = -p_t, L_z = x p_y - y p_x, and Carter's Q from the Boyer-Lindquist p_theta
        (p_theta = cot(theta) (x p_x + y p_y) - r sin(theta) p_z, from the chart map)."""
        xp = namespace(x_up, p_down)
        out = super().conserved(x_up, p_down)
        a = self.a
        x, y, z = x_up[..., 1], x_up[..., 2], x_up[..., 3]
        r = self.radius(x_up)
        cos_theta = xp.clip(z / r, -1.0, 1.0)
        # sin(theta) = sqrt(x^2 + y^2) / sqrt(r^2 + a^2) is exact also near the axis
        sin_theta = xp.sqrt(x**2 + y**2) / xp.sqrt(r**2 + a**2)
        sin_safe = xp.maximum(sin_theta, 1e-60)
        p_theta = (
            cos_theta * (x * p_down[..., 1] + y * p_down[..., 2]) / sin_safe
            - r * sin_theta * p_down[..., 3]
        )
        energy, l_z = out["E"], out["L_z"]
        out["Q"] = p_theta**2 + cos_theta**2 * (l_z**2 / sin_safe**2 - a**2 * energy**2)
        return out

    def chart_maps(self):
        return {"boyer_lindquist": self.to_boyer_lindquist}

    def boyer_lindquist(self):
        """The same spacetime in the Boyer-Lindquist chart."""
        return Kerr(mass=self.mass, spin=self.spin)

    def to_boyer_lindquist(self, x_up, p_down):
        """(x, p) in Boyer-Lindquist: p_BL = J^T p_KS with J = d x_KS / d x_BL (singular on the
        axis and the horizon, where the Boyer-Lindquist chart is)."""
        x_bl = boyer_lindquist_from_kerr_schild(x_up, self.mass, self.spin, self.ingoing)
        jac = kerr_schild_from_boyer_lindquist_jacobian(x_bl, self.mass, self.spin, self.ingoing)
        return x_bl, pull_covector(jac, p_down)
