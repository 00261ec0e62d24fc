"""Schwarzschild light deflection through geodesic.trace and its sky map, against Darwin's
exact formula and the weak-field series (Darwin 1959). G = c = M = 1."""

import jax.numpy as jnp
import numpy as np
import scipy.optimize
import scipy.special

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode import IntegratorSettings
from geodesic.ode._status import Status
from geodesic.rays._beams import Beams
from geodesic.rays._sky_map import sky_angles
from geodesic.rays._stops import Stops

B_CRIT = 3 * np.sqrt(3)


def darwin(periastron):
    """Darwin's exact deflection, Luminet (1979) notation with luminet's typo fixes."""
    p = periastron
    q = np.sqrt((p - 2) * (p + 6))
    m = (q - p + 6) / (2 * q)
    zeta = np.arcsin(np.sqrt((q - p + 2) / (q - p + 6)))
    return 4 * np.sqrt(p / q) * (scipy.special.ellipk(m) - scipy.special.ellipkinc(zeta, m)) - np.pi


def periastron_of(b):
    """P with b = sqrt(P^3 / (P - 2)), P > 3."""
    return np.array(
        [
            scipy.optimize.brentq(
                lambda p: p**3 / (p - 2) - bb**2, 3.0, 2 * bb + 10, xtol=1e-15, rtol=1e-15
            )
            for bb in b
        ]
    )


def test_deflection_darwin_and_weak_field():
    """Equatorial rays of impact parameter b from a 'camera' at r = 1e7 (photon moving
    outward), traced back past the hole to r_escape = 1e7: the deflection is the angle from
    the photon's incoming direction (minus the backward ray's sky point) to its outgoing
    direction (the sky map of the camera state, forward). Both ends use the asymptotic
    correction, whose remainder M b^3 / (4 r^4) is < 3e-17 here."""
    b = np.concatenate([B_CRIT * np.array([1.001, 1.01, 1.1, 1.5, 3.0]), [30.0, 300.0, 3e3, 1e4]])
    r_far = 1e7
    metric = metrics.Kerr(spin=0.0)
    f = 1 - 2 / r_far
    p_r = np.sqrt((1 / f - b**2 / r_far**2) / f)
    x = np.stack([0 * b, np.full_like(b, r_far), np.full_like(b, np.pi / 2), 0 * b], -1)
    p = np.stack([-np.ones_like(b), p_r, 0 * b, b], -1)
    n = len(b)
    beams = Beams(
        x_up=jnp.asarray(x),
        p_down=jnp.asarray(p),
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )
    # rtol 1e-13: the small deflections at large b need ~1e-13 absolute in phi over 2e7 M
    tight = TraceSettings(beams=False, integrator=IntegratorSettings(rtol=1e-13, atol=1e-15))
    hits = trace(metric, beams, Stops(r_escape=r_far), tight)
    assert np.all(np.asarray(hits.status) == Status.SKY)
    np.testing.assert_allclose(np.asarray(hits.sky_theta), np.pi / 2, atol=1e-12)
    _, phi_out = sky_angles(metric, jnp.asarray(x), jnp.asarray(p))
    # incoming travel direction is opposite to the source: phi_src + pi
    deflection = np.asarray(phi_out) - (np.asarray(hits.sky_phi) + np.pi)
    exact = darwin(periastron_of(b))
    # compare mod 2 pi (the sky map has no winding number); 1e-8 relative (measured < 1e-9)
    error = np.angle(np.exp(1j * (deflection - exact)))
    np.testing.assert_array_less(np.abs(error), 1e-8 * exact)
    # the Darwin table (validation/data/darwin_deflection.csv, 1e-9) is covered by the formula
    np.testing.assert_allclose(
        darwin(np.array([4.0, 100.0])), [2.184100188, 0.040795613], atol=1e-9
    )
    # weak field: 4/b + 15 pi / (4 b^2) holds to its next term 128 / (3 b^3) (Keeton &
    # Petters 2005, PRD 72 104006, eq. 37), and with that term to O(170 / b^4) (1e-8 relative)
    weak = 4 / b + 15 * np.pi / (4 * b**2)
    third = 128 / (3 * b**3)
    far = b >= 3e3
    numeric = (deflection % (2 * np.pi))[far]
    np.testing.assert_array_less(np.abs(numeric - weak[far]), 1.1 * third[far])
    np.testing.assert_allclose(numeric, (weak + third)[far], rtol=1e-8)
