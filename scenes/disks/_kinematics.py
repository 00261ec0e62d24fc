"""Keplerian (prograde circular equatorial geodesic) motion of a thin disk in Kerr.

G = c = 1; Boyer-Lindquist radius ``r`` in units of ``mass`` (M = 1 by default); ``spin`` is
the dimensionless a/M in [0, 1). Per unit rest mass (Bardeen, Press & Teukolsky 1972, ApJ 178,
347, "BPT72", eqs. 2.12-2.13, 2.16), with everything in units of M:

    Omega = 1 / (r^(3/2) + a),
    u^t = (r^(3/2) + a) / D,   E = -u_t = (r^(3/2) - 2 r^(1/2) + a) / D,
    L = u_phi = (r^2 - 2 a r^(1/2) + a^2) / D,   D = r^(3/4) sqrt(r^(3/2) - 3 r^(1/2) + 2 a),

and the 4-velocity u^mu = u^t (1, 0, 0, Omega) in BL (t, r, theta, phi). Its speed relative
to the ZAMO (DNGR = James et al. 2015, CQG 32 065001, A.7; in the equatorial plane) is
v = (varpi / alpha)(Omega - omega), alpha = r sqrt(Delta) / Sigma, omega = 2 a r / Sigma^2,
varpi = Sigma / r, Sigma^2 = (r^2 + a^2)^2 - a^2 Delta, Delta = r^2 - 2 r + a^2.

Circular orbits exist (are timelike) only outside the prograde photon orbit, where
r^(3/2) - 3 r^(1/2) + 2 a > 0; there ``valid`` is False and u^t, E, L, v are 0 (finite, never
NaN), and also inside the inner horizon, where the radicand is positive again. They are
stable only outside the ISCO; the disks emit only there.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from metrics import photon_orbit_radius


class KeplerianOrbit(NamedTuple):
    """A prograde circular equatorial geodesic, each field (*b,), per unit rest mass:
    ``omega`` = d phi/dt (1/M), ``u_t_up`` = dt/dtau, ``energy`` = -u_t, ``angular_momentum``
    = u_phi (M), ``valid``: the orbit exists (r outside the prograde photon orbit)."""

    omega: object
    u_t_up: object
    energy: object
    angular_momentum: object
    valid: object


@jax.jit
def keplerian_orbit(r, spin, mass=1.0) -> KeplerianOrbit:
    """The Keplerian orbit at BL radius ``r`` (*b,) (units of length; ``mass`` M), BPT72 2.12-2.16.

    Returns zeros (``valid`` False) where no circular orbit exists (inside the photon orbit,
    r <= 0, non-finite r) instead of NaN.
    """
    r = jnp.asarray(r, dtype=jnp.float64)
    mass = jnp.asarray(mass, dtype=jnp.float64)
    a = jnp.asarray(spin, dtype=jnp.float64)
    r_m = r / mass
    finite_positive = jnp.isfinite(r_m) & (r_m > 0)
    r_m = jnp.where(finite_positive, r_m, 1.0)
    sqrt_r = jnp.sqrt(r_m)
    r32 = r_m * sqrt_r
    radicand = r32 - 3.0 * sqrt_r + 2.0 * a
    # radicand > 0 also on a branch inside the inner horizon: keep the outer one only
    valid = finite_positive & (radicand > 0) & (r_m > photon_orbit_radius(a))
    denominator = r_m**0.75 * jnp.sqrt(jnp.where(valid, radicand, 1.0))
    omega = jnp.where(finite_positive, 1.0 / (r32 + a), 0.0) / mass
    u_t_up = jnp.where(valid, (r32 + a) / denominator, 0.0)
    energy = jnp.where(valid, (r32 - 2.0 * sqrt_r + a) / denominator, 0.0)
    angular_momentum = (
        jnp.where(valid, (r_m**2 - 2.0 * a * sqrt_r + a**2) / denominator, 0.0) * mass
    )
    return KeplerianOrbit(
        omega=omega, u_t_up=u_t_up, energy=energy, angular_momentum=angular_momentum, valid=valid
    )


@jax.jit
def keplerian_four_velocity(r, spin, mass=1.0):
    """u^mu = u^t (1, 0, 0, Omega) in BL (t, r, theta, phi), shape (*b, 4); zero where no
    circular orbit exists."""
    orbit = keplerian_orbit(r, spin, mass)
    zero = jnp.zeros_like(orbit.u_t_up)
    return jnp.stack([orbit.u_t_up, zero, zero, orbit.u_t_up * orbit.omega], axis=-1)


@jax.jit
def zamo_relative_speed(r, spin, mass=1.0):
    """Speed (units of c) of the Keplerian emitter relative to the ZAMO at BL radius ``r``,
    v = (varpi / alpha)(Omega - omega) (DNGR A.7), (*b,); 0 where no circular orbit exists.

    E.g. 0.5 at the ISCO for a = 0, 0.577 for a = 0.6 (DNGR section 4.4).
    """
    orbit = keplerian_orbit(r, spin, mass)
    a = jnp.asarray(spin, dtype=jnp.float64)
    r_m = jnp.where(orbit.valid, jnp.asarray(r, dtype=jnp.float64) / mass, 4.0)
    delta = r_m**2 - 2.0 * r_m + a**2  # > 0 wherever the orbit exists (outside r_ph > r_+)
    sigma2 = (r_m**2 + a**2) ** 2 - a**2 * delta
    alpha = r_m * jnp.sqrt(jnp.maximum(delta, 1e-300)) / jnp.sqrt(sigma2)
    omega_zamo = 2.0 * a * r_m / sigma2
    varpi = jnp.sqrt(sigma2) / r_m
    speed = varpi / alpha * (orbit.omega * mass - omega_zamo)
    return jnp.where(orbit.valid, speed, 0.0)


@jax.jit
def zero_angular_momentum_redshift(r, spin, mass=1.0):
    """g = 1 / u^t: the shift to infinity of a photon of zero angular momentum (b = 0) emitted
    by the Keplerian disk at ``r``: gravitational plus transverse (time-dilation) Doppler, the
    part of g that does not depend on the photon's direction; sqrt(1 - 3/r) for a = 0.
    0 where no circular orbit exists."""
    orbit = keplerian_orbit(r, spin, mass)
    return jnp.where(orbit.valid, 1.0 / jnp.where(orbit.valid, orbit.u_t_up, 1.0), 0.0)
