"""The Novikov-Thorne / Page-Thorne radiative flux of a thin Kerr disk, and its peak.

G = c = 1, BL radius r in units of M, accretion rate Mdot = 1: flux F in units of Mdot / M^2
(energy per unit proper time per unit proper area of one face, in the disk's rest frame).
Zero torque at the ISCO. With x = sqrt(r / M), x0 = sqrt(r_isco / M), a = spin and x1, x2, x3
the roots of x^3 - 3 x + 2 a = 0,

    x1 = 2 cos(arccos(a)/3 - pi/3),  x2 = 2 cos(arccos(a)/3 + pi/3),  x3 = -2 cos(arccos(a)/3),
    F = 3 / (8 pi) [x - x0 - (3/2) a ln(x/x0)
                    - sum_i 3 (x_i - a)^2 / (x_i prod_{j != i}(x_i - x_j))
                            ln((x - x_i)/(x0 - x_i))]
        / (x^4 (x^3 - 3 x + 2 a)),

i.e. F = Mdot f / (4 pi r) with Page & Thorne's f (Page & Thorne 1974, ApJ 191, 499, eqs. 11b,
14, 15n; Gyoto ``lib/PageThorneDisk.C``). It equals the direct
integral f = -Omega_,r (E - Omega L)^-2 int_{r_isco}^r (E - Omega L) L_,r dr.

??? cite
    Page, D. N. & Thorne, K. S. 1974, "Disk-accretion onto a black hole. I. Time-averaged
    structure of accretion disk", ApJ 191, 499. Novikov, I. D. & Thorne, K. S. 1973, in Black
    Holes (Les Houches), 343.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from metrics import isco_radius

#: bracket of the peak search in x = sqrt(r): the peak lies below r = 10 M for every spin
#: (9.55 M at a = 0 and it moves inward with spin)
_PEAK_X_MAX = math.sqrt(12.0)
_BISECTION_STEPS = 80


def _roots(a):
    """The three roots x1 > x2 > x3 of x^3 - 3 x + 2 a (a in [0, 1])."""
    third = jnp.arccos(jnp.clip(a, -1.0, 1.0)) / 3.0
    return (
        2.0 * jnp.cos(third - math.pi / 3.0),
        2.0 * jnp.cos(third + math.pi / 3.0),
        -2.0 * jnp.cos(third),
    )


@jax.jit
def page_thorne_flux(r, spin, mass=1.0):
    """Page-Thorne flux F(r) (*b,) in units of Mdot / M^2 (module docstring); 0 inside the ISCO
    (and at it), for non-finite r and r <= 0, never NaN. ``r`` in units of length, ``mass`` M."""
    r = jnp.asarray(r, dtype=jnp.float64)
    a = jnp.asarray(spin, dtype=jnp.float64)
    r_m = r / mass
    x0 = jnp.sqrt(isco_radius(a))
    outside = jnp.isfinite(r_m) & (r_m > x0**2)
    # clamp to the ISCO where outside is False: the logs below need x > x1 (the photon orbit)
    x = jnp.sqrt(jnp.where(outside, r_m, x0**2 * (1.0 + 1e-6)))
    roots = _roots(a)
    bracket = x - x0 - 1.5 * a * jnp.log(x / x0)
    for i, x_i in enumerate(roots):
        others = [x_j for j, x_j in enumerate(roots) if j != i]
        denominator = x_i * (x_i - others[0]) * (x_i - others[1])
        # at a = 0, x2 = 0 and (x2 - a)^2 / x2 -> 0 (x2 ~ 2a/3); avoid 0/0 there
        small = jnp.abs(denominator) < 1e-300
        coefficient = jnp.where(
            small, 0.0, 3.0 * (x_i - a) ** 2 / jnp.where(small, 1.0, denominator)
        )
        bracket = bracket - coefficient * jnp.log((x - x_i) / (x0 - x_i))
    flux = 3.0 / (8.0 * math.pi) * bracket / (x**4 * (x**3 - 3.0 * x + 2.0 * a)) / mass**2
    # rounding of x0^2 makes F a few 1e-16 negative at the ISCO itself
    return jnp.where(outside, jnp.maximum(flux, 0.0), 0.0)


def _peak_x_scalar(a):
    """x = sqrt(r) of the maximum of F for a scalar spin: bisection on the sign of dF/dx."""
    slope = jax.grad(lambda x: page_thorne_flux(x**2, a))
    x_lo = jnp.sqrt(isco_radius(a)) * (1.0 + 1e-9)
    x_hi = jnp.asarray(_PEAK_X_MAX, dtype=jnp.float64)

    def step(_, bounds):
        lo, hi = bounds
        mid = 0.5 * (lo + hi)
        rising = slope(mid) > 0
        return jnp.where(rising, mid, lo), jnp.where(rising, hi, mid)

    lo, hi = jax.lax.fori_loop(0, _BISECTION_STEPS, step, (x_lo, x_hi))
    return 0.5 * (lo + hi)


@jax.jit
def page_thorne_peak_radius(spin, mass=1.0):
    """BL radius of the maximum of the Page-Thorne flux (units of length; shape of ``spin``):
    9.55093 M at a = 0, 5.94501 M at 0.6, 3.44184 M at 0.9 (tests/unit/test_disks.py).
    Found to ~1e-8 relative (the slope's rounding near its zero limits it)."""
    a = jnp.asarray(spin, dtype=jnp.float64)
    return mass * jnp.vectorize(_peak_x_scalar)(a) ** 2
