"""Shadows by bisection on the ray status (HORIZON vs SKY): Synge's static-camera shadow of
Schwarzschild and Bardeen's critical curve of Kerr (Synge 1966; Bardeen 1973). G = c = M = 1."""

import jax.numpy as jnp
import numpy as np
import scipy.optimize

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode._status import Status
from geodesic.rays._beams import Beams, observer_beams
from geodesic.rays._stops import Stops

RAYS = TraceSettings(beams=False)


def _rays(x, p):
    n = x.shape[0]
    return Beams(
        x_up=jnp.asarray(x),
        p_down=jnp.asarray(p),
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )


def _multisect(captured, lo, hi, lo_value, tol, points=3):
    """Shrink brackets [lo, hi] (k,) (either order) on whose ends ``captured`` differs
    (``lo_value`` at lo) by testing ``points`` interior points per bracket in one batch,
    until |hi - lo| < tol; returns the midpoints."""
    frac = np.arange(1, points + 1) / (points + 1)
    while np.max(np.abs(hi - lo)) > tol:
        xs = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
        same = captured(xs.ravel()).reshape(xs.shape) == lo_value[:, None]
        # index of the first interior point on hi's side (points if none)
        k = np.where(same.all(axis=1), points, np.argmin(same, axis=1))
        rows = np.arange(len(lo))
        padded = np.concatenate([lo[:, None], xs, hi[:, None]], axis=1)
        lo, hi = padded[rows, k], padded[rows, k + 1]
    return 0.5 * (lo + hi)


def test_synge_shadow_static_camera():
    metric = metrics.Kerr(spin=0.0)
    r_c = np.array([4.0, 6.03, 10.0, 30.0, 100.0])
    # Synge: sin psi = (3 sqrt 3 / r) sqrt(1 - 2 / r), psi > 90 deg inside r = 3
    expected = np.degrees(np.arcsin(3 * np.sqrt(3) / r_c * np.sqrt(1 - 2 / r_c)))
    # validation/data/synge_shadow.csv (a DNGR reimplementation, 1e-6 deg)
    np.testing.assert_allclose(expected[:4], [66.716268, 44.786210, 27.694561, 9.632732], atol=1e-6)
    stops = Stops(r_escape=1e4)

    def captured(psi_deg):
        r = np.repeat(r_c[:, None], len(psi_deg) // len(r_c), axis=1).ravel()
        psi = np.radians(psi_deg)
        x = np.stack([0 * r, r, np.full_like(r, np.pi / 2), 0 * r], axis=-1)
        # angle psi from the hole's direction (-r-hat), toward phi-hat (the equatorial plane)
        view = np.stack([-np.cos(psi), 0 * psi, np.sin(psi)], axis=-1)
        hits = trace(metric, observer_beams(metric, x, view), stops, RAYS)
        status = np.asarray(hits.status)
        assert np.all((status == Status.SKY) | (status == Status.HORIZON))
        return status == Status.HORIZON

    lo, hi = expected - 2.0, expected + 2.0
    ends = captured(np.stack([lo, hi], axis=-1).ravel()).reshape(-1, 2)
    assert np.all(ends[:, 0]) and not np.any(ends[:, 1])  # inside captured, outside free
    psi = _multisect(captured, lo, hi, np.ones(len(r_c), bool), tol=1e-5)
    # 1e-5 deg: the bisection's own resolution; the stop itself is exact
    np.testing.assert_allclose(psi, expected, rtol=0, atol=1e-5)


def _bardeen_alpha_extremes(a, theta_o):
    """alpha at beta = 0 of Bardeen's critical curve: roots in r of
    beta^2 = q_o + a^2 cos^2 - b_o^2 cot^2 = 0 on [r_1, r_2], alpha = -b_o / sin(theta_o)."""
    r1 = 2 * (1 + np.cos(2 / 3 * np.arccos(-a)))
    r2 = 2 * (1 + np.cos(2 / 3 * np.arccos(a)))

    def beta2(r):
        b, q = metrics.spherical_photon_orbit(r, a)
        return q + a**2 * np.cos(theta_o) ** 2 - b**2 / np.tan(theta_o) ** 2

    rs = np.linspace(r1, r2, 2001)
    values = beta2(rs)
    roots = []
    for i in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]:
        roots.append(scipy.optimize.brentq(beta2, rs[i], rs[i + 1], xtol=1e-14))
    if abs(np.cos(theta_o)) < 1e-12:
        roots = [r1, r2]
    alphas = [-metrics.spherical_photon_orbit(r, a)[0] / np.sin(theta_o) for r in roots]
    return min(alphas), max(alphas)


def test_bardeen_critical_curve_kerr():
    cases = [
        (0.5, np.pi / 2),
        (0.9, np.pi / 2),
        (0.999, np.pi / 2),
        (0.5, np.pi / 3),
        (0.9, np.pi / 3),
        (0.999, np.pi / 3),
    ]
    published = {
        (0.5, 90): (-4.09622, 6.13816),
        (0.9, 90): (-2.84439, 6.83224),
        (0.999, 90): (-2.07813, 6.99824),
        (0.999, 60): (-2.38179, 6.72828),
        (0.5, 60): (-4.23100, 6.00377),
    }
    expected = []
    for a, th in cases:
        lo, hi = _bardeen_alpha_extremes(a, th)
        key = (a, round(np.degrees(th)))
        if key in published:
            # the closed form against validation/data/bardeen_shadow.csv (5 decimals, from a
            # sampled curve: it is 4.7e-5 off the exact photon-orbit value -b_o(r_1) =
            # -4.096267 at a = 0.5)
            np.testing.assert_allclose([lo, hi], published[key], atol=1e-4)
        expected += [lo, hi]
    expected = np.array(expected)
    spins = np.repeat([c[0] for c in cases], 2)
    thetas = np.repeat([c[1] for c in cases], 2)
    r_o = 1e4
    stops = Stops(r_escape=2e4)

    def captured_for(alpha, spin):
        """Distant observer at r_o: (alpha, beta = 0) -> lambda = -alpha sin(theta_o),
        eta = (alpha^2 - a^2) cos^2(theta_o) (Bardeen 1973), p_theta = 0 there."""
        out = np.zeros(len(alpha), bool)
        for a in np.unique(spin):
            sel = spin == a
            th = thetas_rep[sel]
            lam = -alpha[sel] * np.sin(th)
            eta = (alpha[sel] ** 2 - a**2) * np.cos(th) ** 2
            delta = r_o**2 - 2 * r_o + a**2
            big_r = (r_o**2 + a**2 - a * lam) ** 2 - delta * ((lam - a) ** 2 + eta)
            p = np.stack([-np.ones_like(lam), np.sqrt(big_r) / delta, 0 * lam, lam], -1)
            x = np.stack([0 * lam, np.full_like(lam, r_o), th, 0 * lam], -1)
            status = np.asarray(trace(metrics.Kerr(spin=a), _rays(x, p), stops, RAYS).status)
            assert np.all((status == Status.SKY) | (status == Status.HORIZON))
            out[sel] = status == Status.HORIZON
        return out

    thetas_rep = thetas
    lo = expected - np.where(np.arange(12) % 2 == 0, 0.05, -0.05)
    hi = expected + np.where(np.arange(12) % 2 == 0, 0.05, -0.05)
    # lo is outside the curve (sky), hi inside (horizon), for both extremes
    assert not np.any(captured_for(lo, spins)) and np.all(captured_for(hi, spins))
    alpha = _multisect(
        lambda xs: captured_for(xs, spins), lo, hi, np.zeros(12, bool), tol=2e-5, points=1
    )
    # 1e-4 M (the brief's tolerance; bisection resolution 1e-5)
    np.testing.assert_allclose(alpha, expected, rtol=0, atol=1e-4)
