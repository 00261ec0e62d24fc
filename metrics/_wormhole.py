"""Ultrastatic, spherically symmetric wormholes: Dneg (Interstellar), Ellis, thin shell.

G = c = 1; lengths in units of the throat radius rho (normally rho = 1); signature (-, +, +, +);
chart "wormhole": x_up = (t, l, theta, phi), l in (-inf, inf) the proper radial distance
(l > 0 the "upper" universe, l < 0 the "lower" one). James, von Tunzelmann, Franklin & Thorne,
"Visualizing Interstellar's Wormhole", Am. J. Phys. 83, 486 (2015), arXiv:1502.03809 (JVFT15),
Eq. (1):

    ds^2 = -dt^2 + dl^2 + r(l)^2 (dtheta^2 + sin^2 theta dphi^2).

g_tt = -1: static observers see no frequency shift, E = -p_t is the frequency at any static
observer. The shape function r(l) of each metric, with r' = dr/dl:

* :class:`DnegWormhole` (JVFT15 Eqs. 5a-c): r = rho inside the cylinder |l| <= a, and
  r = rho + M [x arctan x - ln(1 + x^2) / 2], x = 2(|l| - a) / (pi M) outside;
  r' = sgn(l) (2/pi) arctan x (JVFT15 footnote 19). M = lensing mass; the lensing width is
  W = 1.42953 M (JVFT15 Eq. 7). M = 0 is the thin-shell limit r = rho + max(|l| - a, 0)
  (two flat spaces glued on a sphere, or on the ends of a cylinder); there r' jumps.
* :class:`EllisWormhole`: r^2 = rho^2 + max(|l| - a, 0)^2 (Ellis 1973; Morris & Thorne 1988,
  AJP 56, 395; with a > 0 the "Ellis with a cylinder" of sirxemic/wormhole). a = 0 is the
  Ellis-Bronnikov wormhole, smooth everywhere.

Smoothness: r and r' are continuous everywhere for Dneg with M > 0 and for Ellis, r'' jumps at
the seams |l| = a (it is 0 inside the cylinder); with M = 0 r' itself jumps there. The seams
are exposed by :meth:`AbstractSphericalWormhole.seams` so that integrators can land steps on
them (``geodesic.rays._spherical_table`` does; the adaptive controller alone also converges across
a C^1 seam, at reduced local order there, which the tests check).

Null rays (JVFT15 A.7a-e, Hamilton's equations of the super-Hamiltonian below):
H = 1/2 [-p_t^2 + p_l^2 + p_theta^2 / r^2 + p_phi^2 / (r^2 sin^2 theta)].
"""

from __future__ import annotations

import abc
import math
from typing import ClassVar

from ._array import SIN_FLOOR, away_from_zero, namespace, vector
from ._base import AbstractMetric, ultrastatic_spherical_g_dd, ultrastatic_spherical_g_uu
from ._parameters import metric_param
from ._pytree import pytree_dataclass
from ._sincos import sincos

#: W / M of JVFT15 Eq. (7), the value the paper prints (its footnote 19 has the typo 1.42053);
#: the closed form (pi / 2 sqrt 2) tan(pi / 2 sqrt 2) - ln sec(pi / 2 sqrt 2) = 1.4295268...
LENSING_WIDTH_PER_MASS = 1.42953

#: M below this is treated as the thin-shell limit M = 0 (x = 2 u / (pi M) stays finite, and
#: M ln(x) -> 0); any physical lensing mass is far above it
_MASS_FLOOR = 1e-200


class AbstractSphericalWormhole(AbstractMetric):
    """An ultrastatic, spherically symmetric wormhole in the chart "wormhole" (t, l, theta, phi).

    Final subclasses supply :meth:`radius_and_slope_piece` and the fields ``throat_radius``
    and ``half_length``; g, g^-1, Hamilton's equations, the radius, the side and the escape
    test are closed forms here. Conserved along null geodesics: E = -p_t, b = L_z = p_phi, and
    the total angular momentum squared B^2 = p_theta^2 + p_phi^2 / sin^2 theta.
    """

    chart: ClassVar[str] = "wormhole"

    @abc.abstractmethod
    def radius_and_slope_piece(self, l, piece):
        """(r, dr/dl) of one smooth piece of r(l), continued analytically past its ends:
        ``piece`` = +1 the upper exterior (l >= a), 0 the cylinder (|l| <= a, r = rho),
        -1 the lower exterior (l <= -a); arrays broadcast together. Integrators that stop on
        the seams use the piece a ray is in, so no step straddles a jump of r'' or r'."""

    def piece(self, l):
        """Which smooth piece l lies in: +1 (l > a), 0 (|l| <= a), -1 (l < -a), as floats."""
        xp = namespace(l)
        a = self.half_length
        return xp.where(l > a, 1.0, xp.where(l < -a, -1.0, 0.0))

    def radius_and_slope(self, l):
        """(r(l), dr/dl), both shaped like l (any shape); r is the areal radius, in rho."""
        return self.radius_and_slope_piece(l, self.piece(l))

    def seams(self):
        """The l values (-a, a) where r'' (for M = 0: r') is discontinuous."""
        return (-self.half_length, self.half_length)

    # ----------------------------------------------------------------------------- components
    def g_dd(self, x_up):
        xp = namespace(x_up)
        r, _ = self.radius_and_slope(x_up[..., 1])
        return ultrastatic_spherical_g_dd(xp, r, xp.sin(x_up[..., 2]))

    def g_uu(self, x_up):
        xp = namespace(x_up)
        r, _ = self.radius_and_slope(x_up[..., 1])
        sin_theta = away_from_zero(xp, sincos(x_up[..., 2])[0], SIN_FLOOR)
        # r(l) >= rho > 0, so only sin theta needs the floor
        return ultrastatic_spherical_g_uu(xp, r, sin_theta)

    def hamiltonian_rhs(self, x_up, p_down):
        """JVFT15 (A.7a-e) for any p_t (A.7 is the case p_t = -1, lambda = t):

        dt = -p_t, dl = p_l, dtheta = p_theta / r^2, dphi = p_phi / (r^2 sin^2 theta),
        dp_l = B^2 r' / r^3, dp_theta = p_phi^2 cos theta / (r^2 sin^3 theta), dp_t = dp_phi = 0.
        """
        xp = namespace(x_up, p_down)
        r, slope = self.radius_and_slope(x_up[..., 1])
        theta = x_up[..., 2]
        p_t, p_l, p_theta, p_phi = (p_down[..., i] for i in range(4))
        sin_theta, cos_theta = sincos(theta)
        inv_sin = 1.0 / away_from_zero(xp, sin_theta, SIN_FLOOR)
        # q = p_phi / sin theta is 0 on the axis for a ray in a meridian plane: written with
        # it, the 1 / sin^n terms and their jvp (the beam) are 0 * finite there (as
        # p_phi^2 / sin^3 the jvp's 1 / denominator^2 underflows to 0 * inf)
        q = p_phi * inv_sin
        b2_total = p_theta**2 + q**2
        dx_up = vector(xp, [-p_t, p_l, p_theta / r**2, q * inv_sin / r**2])
        zero = xp.zeros_like(r)
        dp_down = vector(
            xp, [zero, b2_total * slope / r**3, q**2 * cos_theta * inv_sin / r**2, zero]
        )
        return dx_up, dp_down

    # --------------------------------------------------------------------------- stop tests
    def radius(self, x_up):
        """Areal radius r(l), shape (*b,); grows like |l| on both sides, so the base escape
        test (r > r_escape, moving outward) works in either universe."""
        return self.radius_and_slope(x_up[..., 1])[0]

    def side(self, x_up):
        """Which universe: +1 for l >= 0 (upper), -1 for l < 0 (lower), shape (*b,)."""
        xp = namespace(x_up)
        l = x_up[..., 1]
        return xp.where(l >= 0, xp.ones_like(l), -xp.ones_like(l))

    def radial_velocity(self, x_up, p_down):
        """dr/dlambda = r'(l) p_l (g^{ll} = 1), shape (*b,)."""
        _, slope = self.radius_and_slope(x_up[..., 1])
        return slope * p_down[..., 1]

    def receding(self, x_up, p_down):
        """sgn(l) dl/dlambda, shape (*b,): > 0 where the ray moves away from the throat."""
        return self.side(x_up) * p_down[..., 1]

    def escaped(self, x_up, p_down, r_escape):
        """|l|-side escape: r > r_escape and moving away from the throat (also inside a
        cylinder's flat end, where dr/dl = 0), shape (*b,)."""
        xp = namespace(x_up)
        return xp.logical_and(self.radius(x_up) > r_escape, self.receding(x_up, p_down) > 0)

    # ----------------------------------------------------------------------------- constants
    def axial_angular_momentum(self, x_up, p_down):
        return p_down[..., 3]

    def conserved(self, x_up, p_down):
        """E = -p_t, L_z = b = p_phi and B2 = p_theta^2 + p_phi^2 / sin^2 theta."""
        xp = namespace(x_up, p_down)
        sin_theta = away_from_zero(xp, xp.sin(x_up[..., 2]), SIN_FLOOR)
        return {
            "E": -p_down[..., 0],
            "L_z": p_down[..., 3],
            "B2": p_down[..., 2] ** 2 + (p_down[..., 3] / sin_theta) ** 2,
        }

    def apparent_disc_radius(self, l_camera):
        """Angular radius psi_edge = arcsin(rho / r(l_c)) of the wormhole's disc seen by a static
        camera at l_c (an array; docs/theory/wormholes.md: b^2 / r^2 peaks at r = rho), in
        radians. Exact, for any of these shapes (r >= rho everywhere)."""
        r_c, _ = self.radius_and_slope(l_camera)
        xp = namespace(r_c)
        return xp.asin(xp.minimum(self.throat_radius / r_c, 1.0))


def _check_positive(name, value, allow_zero=False):
    v = float(value)
    ok = math.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {v:g} must be a finite number {bound}")


@pytree_dataclass
class DnegWormhole(AbstractSphericalWormhole):
    """Interstellar's wormhole "without gravity" (JVFT15 Eqs. 5a-c; g_tt = -1, their Eq. 8's
    tiny Phi dropped, as the paper does for every traced ray).

    Parameters (lengths in the unit of the scene, normally rho = 1): ``throat_radius`` rho,
    ``half_length`` a of the cylindrical interior (length 2a), ``lensing_mass`` M (>= 0; 0 is the
    thin-shell limit). Interstellar's final wormhole: a = 0.005 rho, W = 0.05 rho
    (:meth:`from_lensing_width`).

    TOML: ``[spacetime] type = "dneg_wormhole"  throat_radius = 1.0  half_length = 0.005
    lensing_mass = 0.0349766``.
    """

    throat_radius: float = metric_param(1.0, doc="throat radius rho", min=0.0)
    half_length: float = metric_param(
        0.005, doc="half-length a of the cylindrical interior", min=0.0
    )
    lensing_mass: float = metric_param(
        0.05 / LENSING_WIDTH_PER_MASS, doc="lensing mass M (W = 1.42953 M)", min=0.0
    )

    @classmethod
    def create(cls, throat_radius=1.0, half_length=0.005, lensing_mass=0.05 / 1.42953):
        out = cls(throat_radius=throat_radius, half_length=half_length, lensing_mass=lensing_mass)
        out.validate()
        return out

    @classmethod
    def from_lensing_width(cls, throat_radius=1.0, half_length=0.005, lensing_width=0.05):
        """The Dneg wormhole with lensing width W (JVFT15 Eq. 7: M = W / 1.42953)."""
        _check_positive("lensing width W", lensing_width, allow_zero=True)
        return cls.create(throat_radius, half_length, lensing_width / LENSING_WIDTH_PER_MASS)

    @classmethod
    def thin_shell(cls, throat_radius=1.0, half_length=0.0):
        """The M -> 0 limit: r = rho + max(|l| - a, 0) (a = 0: two flat spaces glued on a
        sphere; docs/theory/wormholes.md). Not the Ellis wormhole."""
        return cls.create(throat_radius, half_length, 0.0)

    def validate(self):
        """ValueError unless rho > 0, a >= 0, M >= 0 (concrete parameters, outside jit)."""
        _check_positive("throat radius rho", self.throat_radius)
        _check_positive("half-length a", self.half_length, allow_zero=True)
        _check_positive("lensing mass M", self.lensing_mass, allow_zero=True)

    @property
    def lensing_width(self):
        """W = 1.42953 M (JVFT15 Eq. 7)."""
        return LENSING_WIDTH_PER_MASS * self.lensing_mass

    def radius_and_slope_piece(self, l, piece):
        xp = namespace(l)
        sign = xp.where(piece < 0, -1.0, 1.0)
        v = sign * l - self.half_length  # signed distance beyond the cylinder's end
        mass = xp.maximum(self.lensing_mass, _MASS_FLOOR)
        x = 2.0 * v / (math.pi * mass)
        # M x = 2v / pi exactly; ln(1 + x^2) / 2 as ln|x| + log1p(1/x^2) / 2 for |x| > 1 (no
        # overflow of x^2)
        x_abs = xp.abs(x)
        x_big = xp.maximum(x_abs, 1.0)
        half_log = xp.where(
            x_abs > 1.0,
            xp.log(x_big) + 0.5 * xp.log1p(1.0 / x_big / x_big),
            0.5 * xp.log1p(xp.minimum(x_abs, 1.0) ** 2),
        )
        arctan_x = xp.atan(x)
        r_dneg = self.throat_radius + (2.0 / math.pi) * v * arctan_x - self.lensing_mass * half_log
        slope_dneg = sign * (2.0 / math.pi) * arctan_x
        # M = 0: the thin shell r = rho + v, continued linearly (not the kinked limit rho + |v|)
        thin = self.lensing_mass < _MASS_FLOOR
        r_out = xp.where(thin, self.throat_radius + v, r_dneg)
        slope_out = xp.where(thin, sign, slope_dneg)
        cylinder = piece == 0
        return (
            xp.where(cylinder, self.throat_radius + 0.0 * l, r_out),
            xp.where(cylinder, 0.0 * l, slope_out),
        )


@pytree_dataclass
class EllisWormhole(AbstractSphericalWormhole):
    """The Ellis(-Bronnikov) wormhole r^2 = rho^2 + l^2, optionally with a flat cylinder of
    half-length a in the middle: r^2 = rho^2 + max(|l| - a, 0)^2 (docs/theory/wormholes.md).

    Dneg does not reduce to Ellis; Ellis is the one-parameter closed-form benchmark (exact
    deflection 2 K(rho/b) - pi, Nakajima & Asada 2012, PRD 85, 107501).

    TOML: ``[spacetime] type = "ellis_wormhole"  throat_radius = 1.0``.
    """

    throat_radius: float = metric_param(1.0, doc="throat radius rho", min=0.0)
    half_length: float = metric_param(0.0, doc="half-length a of a cylindrical interior", min=0.0)

    @classmethod
    def create(cls, throat_radius=1.0, half_length=0.0):
        out = cls(throat_radius=throat_radius, half_length=half_length)
        out.validate()
        return out

    def validate(self):
        _check_positive("throat radius rho", self.throat_radius)
        _check_positive("half-length a", self.half_length, allow_zero=True)

    def radius_and_slope_piece(self, l, piece):
        xp = namespace(l)
        sign = xp.where(piece < 0, -1.0, 1.0)
        v = sign * l - self.half_length
        r = xp.sqrt(self.throat_radius**2 + v**2)
        cylinder = piece == 0
        return (
            xp.where(cylinder, self.throat_radius + 0.0 * l, r),
            xp.where(cylinder, 0.0 * l, sign * v / r),
        )
