"""Flat spacetime: Minkowski in Cartesian and in spherical coordinates.

Signature (-, +, +, +), c = 1; lengths in scene units (Cartesian) or in M (spherical, the M -> 0
limit of the curved metrics). The Cartesian chart's geodesics are exact straight lines
(dp/dlambda = 0 identically), which is how flat scenes are path traced through the same engine.
"""

from __future__ import annotations

from typing import ClassVar

from ._array import SIN_FLOOR, away_from_zero, matrix, namespace, vector
from ._base import (
    AbstractMetric,
    carter_q,
    ultrastatic_spherical_g_dd,
    ultrastatic_spherical_g_uu,
)
from ._charts import (
    carry_covector,
    cartesian_from_spherical,
    cartesian_from_spherical_jacobian,
    pull_covector,
    spherical_from_cartesian,
)
from ._pytree import pytree_dataclass
from ._sincos import sincos


@pytree_dataclass
class Minkowski(AbstractMetric):
    """Flat spacetime, chart "cartesian": x_up = (t, x, y, z), g = diag(-1, 1, 1, 1).

    Static observer = ZAMO = d_t with legs (x-hat, y-hat, z-hat). Conserved: E = -p_t,
    L_z = x p_y - y p_x, and Q = |x cross p|^2 - L_z^2 (Carter's constant at a = 0).
    """

    chart: ClassVar[str] = "cartesian"

    def g_dd(self, x_up):
        xp = namespace(x_up)
        zero, one = xp.zeros_like(x_up[..., 0]), xp.ones_like(x_up[..., 0])
        return matrix(
            xp,
            [
                [-one, zero, zero, zero],
                [zero, one, zero, zero],
                [zero, zero, one, zero],
                [zero, zero, zero, one],
            ],
        )

    def g_uu(self, x_up):
        return self.g_dd(x_up)

    def dg_dd(self, x_up):
        xp = namespace(x_up)
        return xp.zeros(x_up.shape[:-1] + (4, 4, 4), dtype=x_up.dtype)

    def hamiltonian_rhs(self, x_up, p_down):
        xp = namespace(x_up, p_down)
        dx_up = vector(xp, [-p_down[..., 0], p_down[..., 1], p_down[..., 2], p_down[..., 3]])
        return dx_up, xp.zeros_like(p_down)

    def static_tetrad(self, x_up):
        xp = namespace(x_up)
        return xp.broadcast_to(xp.eye(4, dtype=x_up.dtype), x_up.shape[:-1] + (4, 4))

    def zamo_tetrad(self, x_up):
        return self.static_tetrad(x_up)

    def conserved(self, x_up, p_down):
        xp = namespace(x_up, p_down)
        position, momentum = x_up[..., 1:], p_down[..., 1:]
        angular = xp.linalg.cross(position, momentum)
        l_z = angular[..., 2]
        return {"E": -p_down[..., 0], "L_z": l_z, "Q": xp.sum(angular**2, axis=-1) - l_z**2}

    def chart_maps(self):
        return {"spherical": self.to_spherical}

    def to_spherical(self, x_up, p_down):
        """(x, p) in the "spherical" chart of :class:`MinkowskiSpherical`."""
        x_sph = spherical_from_cartesian(x_up)
        return x_sph, pull_covector(cartesian_from_spherical_jacobian(x_sph), p_down)


@pytree_dataclass
class MinkowskiSpherical(AbstractMetric):
    """Flat spacetime, chart "spherical": x_up = (t, r, theta, phi),
    g = diag(-1, 1, r^2, r^2 sin^2 theta) (``_base.ultrastatic_spherical_g_dd`` with proper
    radial distance = areal radius = r). Singular at r = 0 and on the axis (coordinates only).

    Conserved: E = -p_t, L_z = p_phi, Q = p_theta^2 + cot^2(theta) L_z^2.
    """

    chart: ClassVar[str] = "spherical"

    def g_dd(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        return ultrastatic_spherical_g_dd(xp, r, xp.sin(theta))

    def g_uu(self, x_up):
        xp = namespace(x_up)
        r, theta = x_up[..., 1], x_up[..., 2]
        r = away_from_zero(xp, r, SIN_FLOOR)
        sin_theta = away_from_zero(xp, sincos(theta)[0], SIN_FLOOR)
        return ultrastatic_spherical_g_uu(xp, r, sin_theta)

    def hamiltonian_rhs(self, x_up, p_down):
        """Closed form of Hamilton's equations for
        H = 1/2 [-p_t^2 + p_r^2 + p_theta^2 / r^2 + p_phi^2 / (r^2 sin^2 theta)], written with
        q = p_phi / sin theta so that a ray in a meridian plane (p_phi = 0) has finite
        derivatives on the axis, beams included (the autodiff default's second derivatives
        of 1 / (r sin)^2 underflow there to 0 * inf)."""
        xp = namespace(x_up, p_down)
        r, theta = x_up[..., 1], x_up[..., 2]
        p_t, p_r, p_theta, p_phi = (p_down[..., i] for i in range(4))
        r = away_from_zero(xp, r, SIN_FLOOR)
        sin_theta, cos_theta = sincos(theta)
        inv_st = 1.0 / away_from_zero(xp, sin_theta, SIN_FLOOR)
        q = p_phi * inv_st
        zero = xp.zeros_like(r)
        dx_up = vector(xp, [-p_t, p_r, p_theta / r**2, q * inv_st / r**2])
        dp_down = vector(
            xp, [zero, (p_theta**2 + q**2) / r**3, q**2 * cos_theta * inv_st / r**2, zero]
        )
        return dx_up, dp_down

    def conserved(self, x_up, p_down):
        xp = namespace(x_up, p_down)
        out = super().conserved(x_up, p_down)
        out["Q"] = carter_q(xp, x_up[..., 2], p_down[..., 2], out["E"], out["L_z"], 0.0)
        return out

    def chart_maps(self):
        return {"cartesian": self.to_cartesian}

    def to_cartesian(self, x_up, p_down):
        """(x, p) in the "cartesian" chart of :class:`Minkowski` (singular on the axis)."""
        return (
            cartesian_from_spherical(x_up),
            carry_covector(cartesian_from_spherical_jacobian(x_up), p_down),
        )
