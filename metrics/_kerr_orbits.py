"""Characteristic radii and circular orbits of Kerr (Boyer-Lindquist r), for disks and cameras.

G = c = 1; ``spin`` is the dimensionless a/M in [0, 1); radii are returned in units of ``mass``
(default M = 1). ``prograde=True`` means co-rotating with the hole. All functions are
array-API, elementwise in ``spin`` and ``r``.

??? cite
    Bardeen, Press & Teukolsky 1972, ApJ 178, 347 ("BPT72"): eqs. 2.12-2.13 (circular orbits),
    2.18 (photon orbit), 2.21 (ISCO). Teo 2003, GRG 35, 1909 and DNGR (James et al. 2015) A.5-A.6
    (spherical photon orbits).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ._array import namespace


def _xp(*values):
    try:
        return namespace(*values)
    except TypeError:  # plain Python numbers
        import array_api_compat.numpy as np_namespace

        return np_namespace


def horizon_radius(spin, mass=1.0):
    """Outer (event) horizon r_+ = M + sqrt(M^2 - a^2) = M (1 + sqrt(1 - spin^2))."""
    xp = _xp(spin)
    return mass * (1.0 + xp.sqrt(1.0 - xp.asarray(spin) ** 2))


def inner_horizon_radius(spin, mass=1.0):
    """Inner (Cauchy) horizon r_- = M (1 - sqrt(1 - spin^2))."""
    xp = _xp(spin)
    return mass * (1.0 - xp.sqrt(1.0 - xp.asarray(spin) ** 2))


def photon_orbit_radius(spin, prograde=True, mass=1.0):
    """Circular equatorial photon orbit, BPT72 (2.18) = DNGR (A.6):
    r_ph = 2 M {1 + cos[(2/3) arccos(-+ spin)]} (- prograde, + retrograde)."""
    xp = _xp(spin)
    sign = -1.0 if prograde else 1.0
    return 2.0 * mass * (1.0 + xp.cos(2.0 / 3.0 * xp.acos(sign * xp.asarray(spin))))


def isco_radius(spin, prograde=True, mass=1.0):
    """Innermost stable circular orbit, BPT72 (2.21):
    Z1 = 1 + (1 - a^2)^(1/3) [(1 + a)^(1/3) + (1 - a)^(1/3)], Z2 = sqrt(3 a^2 + Z1^2),
    r_isco = M [3 + Z2 -+ sqrt((3 - Z1)(3 + Z1 + 2 Z2))] (- prograde)."""
    xp = _xp(spin)
    a = xp.asarray(spin)
    z1 = 1.0 + (1.0 - a**2) ** (1.0 / 3.0) * ((1.0 + a) ** (1.0 / 3.0) + (1.0 - a) ** (1.0 / 3.0))
    z2 = xp.sqrt(3.0 * a**2 + z1**2)
    sign = -1.0 if prograde else 1.0
    return mass * (3.0 + z2 + sign * xp.sqrt((3.0 - z1) * (3.0 + z1 + 2.0 * z2)))


class CircularOrbit(NamedTuple):
    """A circular equatorial geodesic (BPT72 2.12-2.13, 2.16), per unit rest mass:
    ``omega`` = d phi / dt, ``u_t_up`` = dt/dtau, ``energy`` = -u_t, ``angular_momentum`` = u_phi
    (negative for retrograde)."""

    omega: object
    u_t_up: object
    energy: object
    angular_momentum: object


def circular_orbit(r, spin, prograde=True, mass=1.0):
    """Circular equatorial geodesic at Boyer-Lindquist radius r (timelike for r > r_ph):

        Omega = +-M^(1/2) / (r^(3/2) +- a M^(1/2)),
        E = (r^(3/2) - 2 M r^(1/2) +- a M^(1/2)) / D,
        L = +-M^(1/2) (r^2 -+ 2 a M^(1/2) r^(1/2) + a^2) / D,
        u^t = (r^(3/2) +- a M^(1/2)) / D,   D = r^(3/4) sqrt(r^(3/2) - 3 M r^(1/2) +- 2 a M^(1/2)),

    upper signs prograde (BPT72 2.12-2.13, 2.16).
    """
    xp = _xp(r, spin)
    s = 1.0 if prograde else -1.0
    a = xp.asarray(spin) * mass
    sqrt_m = math.sqrt(mass) if isinstance(mass, (int, float)) else xp.sqrt(mass)
    sqrt_r = xp.sqrt(xp.asarray(r))
    r32 = sqrt_r**3
    denominator = r**0.75 * xp.sqrt(r32 - 3.0 * mass * sqrt_r + 2.0 * s * a * sqrt_m)
    return CircularOrbit(
        omega=s * sqrt_m / (r32 + s * a * sqrt_m),
        u_t_up=(r32 + s * a * sqrt_m) / denominator,
        energy=(r32 - 2.0 * mass * sqrt_r + s * a * sqrt_m) / denominator,
        angular_momentum=s * sqrt_m * (r**2 - 2.0 * s * a * sqrt_m * sqrt_r + a**2) / denominator,
    )


def radiative_efficiency(spin, prograde=True):
    """eta = 1 - E(r_isco), the binding energy of a thin disk's inner edge (Novikov-Thorne)."""
    return 1.0 - circular_orbit(isco_radius(spin, prograde), spin, prograde).energy


def spherical_photon_orbit(r, spin):
    """Constants of the spherical photon orbit at radius r (M = 1), DNGR (A.5) after Teo 2003:

        b = -(r^3 - 3 r^2 + a^2 r + a^2) / (a (r - 1)),
        q = -r^3 (r^3 - 6 r^2 + 9 r - 4 a^2) / (a^2 (r - 1)^2),

    with b = L_z / E and q = Q / E^2, for r between the prograde and retrograde photon-orbit
    radii (DNGR A.6). Returns (b, q). Undefined at a = 0 (all orbits at r = 3, any b).
    """
    xp = _xp(r, spin)
    a = xp.asarray(spin)
    b = -(r**3 - 3.0 * r**2 + a**2 * r + a**2) / (a * (r - 1.0))
    q = -(r**3) * (r**3 - 6.0 * r**2 + 9.0 * r - 4.0 * a**2) / (a**2 * (r - 1.0) ** 2)
    return b, q
