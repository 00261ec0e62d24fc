"""The frequency shift g = nu_obs / nu_em of light from the Keplerian disk.

G = c = 1, signature (-, +, +, +). With p the photon's covariant momentum at the disk hit and
u_em the emitter's 4-velocity (:func:`keplerian_four_velocity`),

    g = (-p . u_cam)|_camera / (-p . u_em)|_hit,   -p . u_em = -u^t (p_t + Omega p_phi),

(Gyoto ``PageThorneDisk``: nu_em / nu_obs = -p . u_em with p normalised so nu_obs = 1;
docs/theory/redshift.md). For p_t = -1 and b = p_phi / (-p_t) this is
g = (f_c / f') / (u^t (1 - Omega b)) with ``camera_energy`` = f_c / f' (1 for an observer at
rest at infinity).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._kinematics import keplerian_orbit


def spin_and_mass(metric_params):
    """(spin a/M, mass M) of a metric object (any object with ``spin`` and optionally ``mass``
    attributes: ``metrics.Kerr``; ``metrics.Schwarzschild`` has spin 0) or of a bare number,
    taken as the spin with M = 1."""
    if isinstance(metric_params, (int, float)) or hasattr(metric_params, "shape"):
        return metric_params, 1.0
    return getattr(metric_params, "spin", 0.0), getattr(metric_params, "mass", 1.0)


@jax.jit
def redshift(metric_params, x_up, p_down, camera_energy=1.0):
    """g = nu_obs / nu_em for photons hitting the Keplerian equatorial disk, (*b,).

    **Arguments:**

    * ``metric_params``: the metric (``metrics.Kerr`` or anything with ``spin``, ``mass``) or
      the spin a/M as a number (M = 1).
    * ``x_up`` (*b, 4): the hit in Boyer-Lindquist (t, r, theta, phi); only r is used. (Any
      chart whose t and phi are Kerr's Killing coordinates and whose r is BL's, e.g. spherical
      Kerr-Schild, gives the same p_t, p_phi.)
    * ``p_down`` (*b, 4): the photon's covariant momentum at the hit, same chart; only p_t
      and p_phi are used.
    * ``camera_energy`` (*b,) or scalar: -p . u_cam at the camera for the same p (the camera
      module gives it; 1 for a static observer at infinity with p_t = -1).

    **Returns:** g (*b,); 0 where it is undefined (no circular orbit at that r, e.g. inside
    the photon orbit or the horizon, -p . u_em = 0, non-finite input, or g <= 0 from
    inconsistent signs), never NaN. Both p's may be future- or past-directed as long as they
    are the same p (the ratio does not depend on the sign).
    """
    spin, mass = spin_and_mass(metric_params)
    x_up = jnp.asarray(x_up, dtype=jnp.float64)
    p_down = jnp.asarray(p_down, dtype=jnp.float64)
    orbit = keplerian_orbit(x_up[..., 1], spin, mass)
    emitter_energy = -orbit.u_t_up * (p_down[..., 0] + orbit.omega * p_down[..., 3])
    usable = orbit.valid & jnp.isfinite(emitter_energy) & (emitter_energy != 0)
    g = jnp.asarray(camera_energy, dtype=jnp.float64) / jnp.where(usable, emitter_energy, 1.0)
    ok = usable & jnp.isfinite(g) & (g > 0)
    return jnp.where(ok, g, 0.0)
