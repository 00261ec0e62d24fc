"""The spherical fast path (geodesic.rays._spherical_table) against closed forms and the full 3-D
A.7 integration. rho = 1, angles in radians unless named _deg.

Independent numbers: the Ellis elliptic-integral forms (Nakajima & Asada 2012, computed here
with scipy), the thin-shell and cylinder closed forms, the weak-field Dneg deflection 2M/b and
the exact disc edge arcsin(rho / r_c) (docs/theory/wormholes.md), Einstein-ring radii
root-found on the closed forms (validation/data/wormhole_rings.csv lists them too), and finite
differences of 3-D integrated rays for the beam footprints.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize
from scipy.special import ellipk, ellipkinc

from geodesic.ode import IntegratorSettings, integrate
from geodesic.rays._spherical_table import build_spherical_table, disc_side, trace_plane
from metrics._wormhole import DnegWormhole, EllisWormhole
from tests.unit.test_wormhole_metrics import _ESCAPE, _rhs, camera_rays

ELLIS = EllisWormhole.create(1.0)
FILM = DnegWormhole.from_lensing_width(1.0, 0.005, 0.05)


@pytest.fixture(scope="module")
def ellis_table():
    return build_spherical_table(ELLIS, 10.0)


@pytest.fixture(scope="module")
def film_table():
    return build_spherical_table(FILM, 6.255)


def ellis_closed_form(l_c, psi):
    """Delta phi of an Ellis camera at l_c (Nakajima & Asada 2012; scipy's m = k^2)."""
    r_c = math.hypot(1.0, l_c)
    b = r_c * math.sin(psi)
    if b > 1:
        k = 1 / b
        f = ellipkinc(math.acos(math.sqrt(b * b - 1) / l_c), k * k)
        return float(ellipk(k * k) + (f if psi < math.pi / 2 else -f))
    k = b
    return float(k * (ellipk(k * k) + ellipkinc(math.atan(l_c / math.sqrt(1 - b * b)), k * k)))


def chi(table, psi):
    return float(table.delta_chi(jnp.float64(psi))[0])


def test_ellis_finite_camera_closed_form(ellis_table):
    # the table (interpolation tolerance 1e-9) against the exact elliptic forms: 1e-8
    for psi_deg in (0.5, 2, 5, 5.7, 5.8, 8, 30, 90, 120, 170):
        psi = math.radians(psi_deg)
        assert abs(chi(ellis_table, psi) - ellis_closed_form(10.0, psi)) < 1e-8, psi_deg
    assert abs(float(ellis_table.psi_edge) - math.asin(1 / math.hypot(1, 10))) < 1e-15


def test_ellis_deflection_and_through_sweep(ellis_table):
    # a whole ray = its inward half (psi) + its outward half (pi - psi) from the camera point:
    # alpha(b) = Delta chi(psi) + Delta chi(pi - psi) - pi = 2 K(1/b) - pi for b > rho, and the
    # through sweep 2 b K(b) for b < rho; to 1e-8 (two table values)
    r_c = math.hypot(1, 10)
    for b in (0.1, 0.5, 0.9, 0.99, 1.01, 1.1, 2.0, 5.0):
        psi = math.asin(b / r_c)
        total = chi(ellis_table, psi) + chi(ellis_table, math.pi - psi)
        expected = 2 * b * ellipk(b * b) if b < 1 else math.pi + 2 * ellipk(1 / b**2) - math.pi
        assert abs(total - expected) < 1e-8, b


def test_einstein_rings_and_edge_ellis(ellis_table):
    # rings: Delta phi = pi outside (camera side) and inside (far side) the disc, root-found on
    # the closed form and on the table; the wormhole_rings.csv values (ODE-checked) to 1e-5 deg
    edge = float(ellis_table.psi_edge)
    for lo, hi, ref_deg in ((edge + 1e-9, 0.5, 11.96089), (1e-6, edge - 1e-9, 4.58923)):
        exact = scipy.optimize.brentq(
            lambda p: ellis_closed_form(10.0, p) - math.pi, lo, hi, xtol=1e-14
        )
        tab = scipy.optimize.brentq(lambda p: chi(ellis_table, p) - math.pi, lo, hi, xtol=1e-14)
        assert abs(tab - exact) < 1e-9
        assert abs(math.degrees(exact) - ref_deg) < 1e-5


def test_disc_edge_from_side_predicate():
    # just inside / outside arcsin(rho / r_c) the integrated rays end where the exact predicate
    # says (film Dneg, camera outside the cylinder; a long Dneg, camera inside it)
    for metric, l_c in ((FILM, 6.255), (DnegWormhole.create(1.0, 1.0, 0.5), 0.4)):
        edge = float(metric.apparent_disc_radius(np.float64(l_c)))
        psi = np.array([0.2 * edge, edge * (1 - 1e-6), edge * (1 + 1e-6), 2.5])
        rays = trace_plane(metric, l_c, psi)
        np.testing.assert_array_equal(rays.side, disc_side(metric, l_c, psi))
        np.testing.assert_array_equal(rays.side, [-1, -1, 1, 1])


def test_thin_shell_and_cylinder_closed_forms():
    # thin shell with a cylinder (M = 0, a = 1): through sweep 2 arcsin b + 2ab / sqrt(1 - b^2)
    # (exact; docs/theory/wormholes.md), rays with b > rho undeflected (pi); the integrator
    # lands on the seams, so 1e-9
    thin = DnegWormhole.thin_shell(1.0, 1.0)
    l_c = 5.0  # r_c = 5
    b = np.array([0.3, 0.7, 0.95, 1.5, 3.0])
    psi = np.arcsin(b / 5.0)
    total = trace_plane(thin, l_c, psi).delta_chi + trace_plane(thin, l_c, math.pi - psi).delta_chi
    through = 2 * np.arcsin(np.minimum(b, 1)) + 2 * b / np.sqrt(np.abs(1 - b * b))
    np.testing.assert_allclose(total, np.where(b < 1, through, math.pi), rtol=0, atol=1e-9)
    # Ellis with a cylinder: 2 b K(b) + 2ab / sqrt(1 - b^2)
    cyl = EllisWormhole.create(1.0, 0.7)
    b = np.array([0.4, 0.9])
    r_c = math.hypot(1.0, 5.0 - 0.7)
    psi = np.arcsin(b / r_c)
    total = trace_plane(cyl, 5.0, psi).delta_chi + trace_plane(cyl, 5.0, math.pi - psi).delta_chi
    np.testing.assert_allclose(
        total, 2 * b * ellipk(b * b) + 1.4 * b / np.sqrt(1 - b * b), rtol=0, atol=1e-9
    )


def test_dneg_weak_field_deflection():
    # far from the throat alpha -> 2M/b, half Schwarzschild's (no g_tt); quadrature gives
    # alpha b / 2M within 0.006 of 1 at b = 100; the next term is O(M/b, rho^2/b^2), so 1% here
    m = DnegWormhole.create(1.0, 0.5, 0.3)
    l_c = 1500.0
    r_c = float(m.radius_and_slope(np.float64(l_c))[0])
    b = np.array([100.0, 300.0])
    psi = np.arcsin(b / r_c)
    alpha = trace_plane(m, l_c, psi).delta_chi + trace_plane(m, l_c, math.pi - psi).delta_chi
    ratio = (alpha - math.pi) * b / (2 * 0.3)
    assert np.all(np.abs(ratio - 1) < 0.01), ratio


def test_film_rings(film_table):
    # film wormhole camera-side and far-side rings (wormhole_rings.csv, 6.25 + a: 9.82952 and
    # 7.90533 deg, with M rounded to 0.0349766: 1e-4 deg)
    edge = float(film_table.psi_edge)
    ring = scipy.optimize.brentq(lambda p: chi(film_table, p) - math.pi, edge + 1e-9, 0.5)
    far = scipy.optimize.brentq(lambda p: chi(film_table, p) - math.pi, 1e-6, edge - 1e-9)
    assert abs(math.degrees(ring) - 9.82952) < 1e-4
    assert abs(math.degrees(far) - 7.90533) < 1e-4
    assert abs(math.degrees(edge) - 8.155214) < 1e-5


def _sky_3d(metric, l_c, n):
    """Asymptotic sky directions of 3-D A.7 backward rays, taken from the momentum
    (docs/theory/wormholes.md)."""
    y0 = camera_rays(metric, l_c, n)
    settings = IntegratorSettings(method="dop853", rtol=1e-12, atol=1e-14)
    res = integrate(_rhs, y0, -1e7, settings, events=_ESCAPE, args=metric)
    y = np.asarray(res.y)
    l, th, ph, p_l, p_th, p_ph = y[:, 1], y[:, 2], y[:, 3], y[:, 5], y[:, 6], y[:, 7]
    r = np.asarray(metric.radius_and_slope(l)[0])
    e_r = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    e_t = np.stack([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)], -1)
    e_p = np.stack([-np.sin(ph), np.cos(ph), np.zeros_like(ph)], -1)
    d = (
        (np.sign(l) * -p_l)[:, None] * e_r
        + (-p_th / r)[:, None] * e_t
        + (-p_ph / (r * np.sin(th)))[:, None] * e_p
    )
    return np.sign(l), d / np.linalg.norm(d, axis=-1, keepdims=True), np.asarray(res.status)


def test_fast_path_matches_3d_integration(film_table):
    # random pixels of a 40-degree view of the film wormhole; ray planes kept below ~60 deg
    # inclination (A.7 is singular on the axis; the fast path is not). Sky directions to 1e-7
    # rad; footprint semi-axes (singular values of the central-difference Jacobian of 3-D sky
    # directions, step 1e-5: truncation ~1e-9, integration noise ~1e-7 relative) to 1e-4
    rng = np.random.default_rng(7)
    k = 24
    x = rng.uniform(-0.35, 0.35, k)
    y = rng.uniform(-0.2, 0.2, k)
    n = np.stack([-np.ones(k), x, y], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    psi = np.arccos(-n[:, 0])
    keep = np.abs(psi - float(film_table.psi_edge)) > 2e-3  # FD steps must not cross the rim
    n = n[keep]
    k = len(n)
    u1 = np.cross(n, [0.0, 0.0, 1.0])
    u1 /= np.linalg.norm(u1, axis=-1, keepdims=True)
    u2 = np.cross(n, u1)
    eps = 1e-5
    probes = np.concatenate([n, n + eps * u1, n - eps * u1, n + eps * u2, n - eps * u2])
    side3, d3, status = _sky_3d(FILM, 6.255, probes)
    assert np.all(status == 0)
    fast = film_table.lookup(jnp.asarray(n))
    np.testing.assert_array_equal(np.asarray(fast.side), side3[:k])
    cos_err = np.sum(np.asarray(fast.direction) * d3[:k], -1)
    angle_err = np.arccos(np.clip(cos_err, -1, 1))
    assert float(np.max(angle_err)) < 1e-7
    jac = np.stack([(d3[k : 2 * k] - d3[2 * k : 3 * k]), (d3[3 * k : 4 * k] - d3[4 * k :])], -1) / (
        2 * eps
    )
    sv = np.linalg.svd(jac, compute_uv=False)  # (k, 2): major, minor
    np.testing.assert_allclose(np.asarray(fast.major), sv[:, 0], rtol=1e-4)
    np.testing.assert_allclose(np.asarray(fast.minor), sv[:, 1], rtol=1e-4)
    np.testing.assert_allclose(np.asarray(fast.magnification), 1 / (sv[:, 0] * sv[:, 1]), rtol=2e-4)
    # the fast theta/phi are the polar angles of the direction
    d = np.asarray(fast.direction)
    np.testing.assert_allclose(np.asarray(fast.theta), np.arccos(d[:, 2]), atol=1e-12)
