"""The abstract spacetime.

Conventions (all metrics): G = c = M = 1 (lengths and times in units of the mass where a metric
has one), signature (-, +, +, +), coordinates ``x_up = (t, x1, x2, x3)`` in the metric's named
``chart``, covariant momenta ``p_down``, affine parameter ``lambda``. Arrays carry a leading
batch shape ``*b``: a position is ``(*b, 4)``, a metric ``(*b, 4, 4)``, its derivative
``(*b, 4, 4, 4)``.

A new metric must supply only :meth:`AbstractMetric.g_dd` and its ``chart`` name; everything
else has a default (the inverse by linear algebra, derivatives by autodiff, observers by
Gram-Schmidt) that a metric may override with a closed form for speed. The defaults are the
test oracle for such overrides. Metric formulas are written against the array namespace of the
input (``metrics._array.namespace``), so one physics source serves the jax and torch backends;
the autodiff defaults live in ``metrics._autodiff`` (jax).

Chart kinds: a "spherical-type" chart has ``x1`` = a radius and ``(x2, x3) = (theta, phi)``
(``spherical``, ``schwarzschild``, ``boyer_lindquist``); a "Cartesian-type" chart has
``(x1, x2, x3) = (x, y, z)`` (``cartesian``, ``kerr_schild``). Observers' spatial legs follow
the chart's coordinate directions: (r-hat, theta-hat, phi-hat) for spherical-type charts, as in
DNGR (A.3), and (x-hat, y-hat, z-hat) for Cartesian-type ones.
"""

from __future__ import annotations

import abc
from typing import ClassVar

from . import _autodiff
from ._array import SIN_FLOOR, away_from_zero, mat_vec, matrix, namespace, quadratic_form
from ._tetrad import gram_schmidt_tetrad

#: charts whose x1 is a radius and (x2, x3) the polar angles (theta, phi)
SPHERICAL_CHARTS = frozenset({"spherical", "schwarzschild", "boyer_lindquist"})
#: charts whose spatial coordinates are Cartesian-like (x, y, z), z the symmetry axis
CARTESIAN_CHARTS = frozenset({"cartesian", "kerr_schild"})


class AbstractMetric(abc.ABC):
    """A stationary, axisymmetric spacetime in one chart (t the Killing time, z/theta the axis).

    Final subclasses are ``@pytree_dataclass`` classes whose fields (mass, spin) are pytree
    leaves that ``jit``, ``vmap`` and ``grad`` see; they have no ``__post_init__`` checks (the
    fields may be tracers), so parameters are checked by ``validate()`` / ``create(...)``.
    """

    #: name of the coordinate chart of ``x_up``: "cartesian", "spherical", "schwarzschild",
    #: "boyer_lindquist" or "kerr_schild"
    chart: ClassVar[str]

    # ----------------------------------------------------------------------------- components
    @abc.abstractmethod
    def g_dd(self, x_up):
        """Covariant metric components g_{mu nu}(x), shape (*b, 4, 4)."""

    def g_uu(self, x_up):
        """Contravariant metric g^{mu nu}(x), shape (*b, 4, 4); default: matrix inverse of g_dd."""
        xp = namespace(x_up)
        return xp.linalg.inv(self.g_dd(x_up))

    def dg_dd(self, x_up):
        """Coordinate derivatives d_lambda g_{mu nu}, indexed ``[..., lambda, mu, nu]``, shape
        (*b, 4, 4, 4). Default: forward-mode autodiff of :meth:`g_dd`."""
        xp = namespace(x_up)
        partials = _autodiff.coordinate_partials(self.g_dd, x_up)  # (4, *b, 4, 4)
        return xp.moveaxis(partials, 0, -3)

    def dg_uu(self, x_up):
        """d_lambda g^{mu nu} = -g^{mu a} (d_lambda g_{ab}) g^{b nu}, ``[..., lambda, mu, nu]``."""
        g_uu = self.g_uu(x_up)[..., None, :, :]
        return -(g_uu @ self.dg_dd(x_up) @ g_uu)

    # ---------------------------------------------------------------------------- Hamiltonian
    def hamiltonian(self, x_up, p_down):
        """Super-Hamiltonian H = 1/2 g^{mu nu} p_mu p_nu, shape (*b,): 0 on null rays, -1/2 for
        a unit-mass particle (MTW 25.2; DNGR A.15)."""
        return 0.5 * quadratic_form(self.g_uu(x_up), p_down, p_down)

    def hamiltonian_rhs(self, x_up, p_down):
        """Hamilton's equations (dx^mu/dlambda, dp_mu/dlambda) = (dH/dp_mu, -dH/dx^mu).

        dx^mu/dlambda = g^{mu nu} p_nu exactly; dp/dlambda by autodiff of :meth:`hamiltonian`
        (per ray). Both (*b, 4). Metrics with a closed form override this.
        """
        dx_up = mat_vec(self.g_uu(x_up), p_down)
        dh_dx = _autodiff.gradient_of_sum(lambda x: self.hamiltonian(x, p_down), x_up)
        return dx_up, -dh_dx

    # --------------------------------------------------------------------------- stop tests
    def radius(self, x_up):
        """The chart's radius r (areal / Boyer-Lindquist r, in M), shape (*b,), for escape and
        horizon tests. Default: x1 in spherical-type charts, |(x, y, z)| in Cartesian ones."""
        xp = namespace(x_up)
        if self.chart in SPHERICAL_CHARTS:
            return x_up[..., 1]
        return xp.sqrt(xp.sum(x_up[..., 1:] ** 2, axis=-1))

    def horizon_radius(self):
        """Radius of the event horizon, in the units of :meth:`radius` (0 where there is none)."""
        return 0.0

    def radial_velocity(self, x_up, p_down):
        """dr/dlambda along the ray through (x, p), shape (*b,); default: a jvp of :meth:`radius`
        along dx/dlambda = g^{mu nu} p_nu."""
        dx_up = mat_vec(self.g_uu(x_up), p_down)
        if self.chart in SPHERICAL_CHARTS:
            return dx_up[..., 1]
        return _autodiff.directional_derivative(self.radius, x_up, dx_up)

    def terminal(self, x_up, epsilon=1e-3):
        """True where the ray is inside r_+ (1 + epsilon), shape (*b,): it has reached the
        horizon (DNGR A.1 step (v); docs/theory/geodesics.md). Always False without one."""
        # radius >= 0, so with r_+ = 0 this is False everywhere
        return self.radius(x_up) < self.horizon_radius() * (1.0 + epsilon)

    def escaped(self, x_up, p_down, r_escape):
        """True where r > r_escape and the ray moves outward (dr/dlambda > 0), shape (*b,)."""
        xp = namespace(x_up)
        return xp.logical_and(self.radius(x_up) > r_escape, self.radial_velocity(x_up, p_down) > 0)

    # ----------------------------------------------------------------------------- observers
    def static_tetrad(self, x_up):
        """Orthonormal frame of the static observer (4-velocity along the Killing field d_t).

        Returns ``coords_from_tetrad`` e_a^mu, shape (*b, 4, 4): row a is leg a in coordinate
        components; leg 0 is u = d_t / sqrt(-g_tt), legs 1-3 are Gram-Schmidt of the chart's
        spatial coordinate directions. Exists only where g_tt < 0 (outside the ergoregion);
        elsewhere the result is finite but meaningless.
        """
        xp = namespace(x_up)
        g_dd = self.g_dd(x_up)
        norm = xp.sqrt(xp.maximum(-g_dd[..., 0, 0], 1e-300))
        zeros = xp.zeros_like(norm)
        u_up = xp.stack([1.0 / norm, zeros, zeros, zeros], axis=-1)
        return gram_schmidt_tetrad(g_dd, u_up)

    def zamo_tetrad(self, x_up):
        """Orthonormal frame of the zero-angular-momentum observer (ZAMO / FIDO), as
        :meth:`static_tetrad`. Default: u is the unit normal of the t = const slices,
        u^mu = -g^{t mu} / sqrt(-g^{tt}) (Bardeen, Press & Teukolsky 1972; DNGR A.1), which is
        the ZAMO in charts adapted to the Killing time (all but Kerr-Schild, which overrides).
        """
        xp = namespace(x_up)
        g_uu = self.g_uu(x_up)
        norm = xp.sqrt(xp.maximum(-g_uu[..., 0, 0], 1e-300))
        u_up = -g_uu[..., 0, :] / norm[..., None]
        return gram_schmidt_tetrad(self.g_dd(x_up), u_up)

    # ----------------------------------------------------------------------------- constants
    def axial_angular_momentum(self, x_up, p_down):
        """L_z = p_mu (d_phi)^mu, the momentum along the axial Killing field, shape (*b,)."""
        if self.chart in SPHERICAL_CHARTS:
            return p_down[..., 3]
        # d_phi = (0, -y, x, 0) in Cartesian-type charts
        return x_up[..., 1] * p_down[..., 2] - x_up[..., 2] * p_down[..., 1]

    def conserved(self, x_up, p_down):
        """Constants of geodesic motion, dict of (*b,) arrays: ``E`` = -p_t (energy at infinity),
        ``L_z`` = p_phi; metrics add Carter's ``Q`` where they have it."""
        return {"E": -p_down[..., 0], "L_z": self.axial_angular_momentum(x_up, p_down)}

    # -------------------------------------------------------------------------------- charts
    def chart_maps(self):
        """Dict of chart name -> function (x_up, p_down) -> (x_up, p_down) in that chart."""
        return {}

    def to_chart(self, x_up, p_down, chart):
        """The same event and covector in another chart (positions mapped, covectors carried by
        the inverse transpose Jacobian, p_dst = J^{-T} p_src). ValueError for an unknown chart."""
        if chart == self.chart:
            return x_up, p_down
        maps = self.chart_maps()
        if chart not in maps:
            known = ", ".join(sorted({self.chart, *maps}))
            raise ValueError(f"{type(self).__name__} has no map to chart {chart!r}; known: {known}")
        return maps[chart](x_up, p_down)


def carter_q(xp, theta, p_theta, energy, l_z, a):
    """Carter's constant Q = p_theta^2 + cos^2 theta (L_z^2 / sin^2 theta - a^2 E^2)
    (Carter 1968; DNGR A.12 with E = 1), shape (*b,). a = 0 gives L^2 - L_z^2."""
    sin_theta = away_from_zero(xp, xp.sin(theta), SIN_FLOOR)
    cos2 = xp.cos(theta) ** 2
    return p_theta**2 + cos2 * (l_z**2 / sin_theta**2 - a**2 * energy**2)


# --------------------------------------------------------- ultrastatic spherical metrics
# ds^2 = -dt^2 + dx1^2 + r^2 (dtheta^2 + sin^2 theta dphi^2) in a chart (t, x1, theta, phi) whose
# x1 is the proper radial distance and r = r(x1) the areal radius (both in the metric's length
# unit): flat space in spherical coordinates (x1 = r) and the wormholes (x1 = l, r = r(l)).
def ultrastatic_spherical_g_dd(xp, r, sin_theta):
    """g_{mu nu} = diag(-1, 1, r^2, r^2 sin^2 theta), shape (*b, 4, 4), from the areal radius
    ``r`` and ``sin_theta`` (both (*b,))."""
    zero, one = xp.zeros_like(r), xp.ones_like(r)
    return matrix(
        xp,
        [
            [-one, zero, zero, zero],
            [zero, one, zero, zero],
            [zero, zero, r**2, zero],
            [zero, zero, zero, (r * sin_theta) ** 2],
        ],
    )


def ultrastatic_spherical_g_uu(xp, r, sin_theta):
    """g^{mu nu} = diag(-1, 1, 1 / r^2, 1 / (r^2 sin^2 theta)), shape (*b, 4, 4); the caller
    keeps ``r`` and ``sin_theta`` away from zero (``away_from_zero``) where they can vanish."""
    zero, one = xp.zeros_like(r), xp.ones_like(r)
    return matrix(
        xp,
        [
            [-one, zero, zero, zero],
            [zero, one, zero, zero],
            [zero, zero, 1.0 / r**2, zero],
            [zero, zero, zero, 1.0 / (r * sin_theta) ** 2],
        ],
    )
