"""geodesic.trace on rays: invariants along Kerr rays, the flat limit, the poles.

G = c = M = 1. Every test compares against an independent number: a conserved quantity at the
start, a straight line, or the same ray integrated in another chart.
"""

import jax.numpy as jnp
import numpy as np
import pytest

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode import IntegratorSettings
from geodesic.ode._status import Status
from geodesic.rays._beams import Beams, observer_beams
from geodesic.rays._stops import Stops

RAYS = TraceSettings(beams=False)


def kerr_p_down(a, r, theta, b, q, sign_r=+1.0, sign_theta=+1.0):
    """Covariant momentum p = (-1, p_r, p_theta, b) with Carter constant q at BL (r, theta):
    p_theta^2 = Theta(theta) (DNGR A.4), p_r from H = 0 (Delta p_r^2 = R / Delta)."""
    delta = r**2 - 2 * r + a**2
    big_r = (r**2 + a**2 - a * b) ** 2 - delta * ((b - a) ** 2 + q)
    big_theta = q - np.cos(theta) ** 2 * (b**2 / np.sin(theta) ** 2 - a**2)
    p_theta = sign_theta * np.sqrt(np.maximum(big_theta, 0.0))
    p_r = sign_r * np.sqrt(np.maximum(big_r, 0.0)) / delta
    return np.stack([-np.ones_like(p_r), p_r, p_theta, b * np.ones_like(p_r)], axis=-1)


def ray_beams(x_up, p_down):
    x_up, p_down = np.asarray(x_up, float), np.asarray(p_down, float)
    n = x_up.shape[0]
    return Beams(
        x_up=jnp.asarray(x_up),
        p_down=jnp.asarray(p_down),
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )


@pytest.fixture(scope="module")
def kerr_rays():
    """Rays from a camera at r = 12 around Kerr a = 0.9, four of them near-critical (the
    constants of spherical photon orbits, q raised or lowered by 1e-6: they wind several
    times near the orbit before escaping or falling in)."""
    a = 0.9
    r_c, theta_c = 12.0, 1.2
    r1 = 2 * (1 + np.cos(2 / 3 * np.arccos(-a)))
    r2 = 2 * (1 + np.cos(2 / 3 * np.arccos(a)))
    r_o = np.array([r1 + 0.3 * (r2 - r1), r1 + 0.6 * (r2 - r1)])
    b_o, q_o = metrics.spherical_photon_orbit(r_o, a)
    b_free = np.array([-3.0, 2.0, 6.0, 0.5, -7.0, 1.0])
    p_theta_free = np.array([4.0, 2.0, 1.0, 5.0, 0.5, 0.1])
    q_free = p_theta_free**2 + np.cos(theta_c) ** 2 * (b_free**2 / np.sin(theta_c) ** 2 - a**2)
    b = np.concatenate([b_o, b_o, b_free])
    q = np.concatenate([q_o * (1 + 1e-6), q_o * (1 - 1e-6), q_free])
    sign_theta = np.array([1, -1, 1, -1, 1, -1, 1, 1, -1, 1.0])
    x = np.tile([0.0, r_c, theta_c, 0.3], (len(b), 1))
    p = kerr_p_down(a, r_c, theta_c, b, q, sign_r=+1.0, sign_theta=sign_theta)
    metric = metrics.Kerr(spin=a)
    hits = trace(metric, ray_beams(x, p), Stops(r_escape=1e4), RAYS)
    return metric, x, p, hits


def test_kerr_invariants_conserved(kerr_rays):
    metric, x, p, hits = kerr_rays
    start = metric.conserved(jnp.asarray(x), jnp.asarray(p))
    end = metric.conserved(hits.x_up, hits.p_down)
    assert set(np.asarray(hits.status)) <= {int(Status.SKY), int(Status.HORIZON)}
    assert np.any(np.asarray(hits.status) == Status.HORIZON)
    assert np.asarray(hits.steps)[:4].min() > 300  # the near-critical rays really wind
    # E and L_z are exact by construction (p_t, p_phi have zero derivative); Q is not:
    # 1e-9 relative at rtol 1e-10 (measured <= 9.7e-10, the ray near the axis)
    for key in ("E", "L_z"):
        np.testing.assert_array_equal(np.asarray(end[key]), np.asarray(start[key]))
    np.testing.assert_allclose(np.asarray(end["Q"]), np.asarray(start["Q"]), rtol=1e-9, atol=1e-9)
    # H = 0 to 1e-9 relative to the size of its terms: max |H| along escaping rays (terms
    # ~ p_t^2 = 1; measured 5e-10); at the horizon stop, relative to Delta p_r^2 / rho^2 ~ 1e3
    # (the BL terms grow as 1/Delta and cancel)
    status = np.asarray(hits.status)
    assert np.asarray(hits.constraint)[status == Status.SKY].max() < 1e-9
    x_end, p_end = np.asarray(hits.x_up), np.asarray(hits.p_down)
    h_end = np.abs(np.asarray(metric.hamiltonian(hits.x_up, hits.p_down)))
    g_uu = np.asarray(metric.g_uu(hits.x_up))
    scale = g_uu[:, 1, 1] * p_end[:, 1] ** 2
    assert np.max((h_end / scale)[status == Status.HORIZON]) < 1e-9
    assert x_end.shape == (10, 4)


def test_kerr_rays_finish_at_their_surface(kerr_rays):
    metric, _, _, hits = kerr_rays
    status = np.asarray(hits.status)
    r = np.asarray(metric.radius(hits.x_up))
    r_plus = 1 + np.sqrt(1 - 0.9**2)
    # located on the surface to the event tolerance (theta 1e-12 of a step)
    np.testing.assert_allclose(r[status == Status.SKY], 1e4, rtol=1e-9)
    np.testing.assert_allclose(r[status == Status.HORIZON], r_plus * (1 + 1e-3), rtol=1e-9)
    theta = np.asarray(hits.x_up)[:, 2]
    phi = np.asarray(hits.x_up)[:, 3]
    assert np.all((theta >= 0) & (theta <= np.pi)) and np.all((phi >= 0) & (phi < 2 * np.pi))
    sky = status == Status.SKY
    assert np.all(np.isfinite(np.asarray(hits.sky_theta))) and np.all(
        np.asarray(hits.sky_theta)[~sky] == 0
    )


def _straight_line_sky(p_cartesian):
    """The sky direction of a backward ray in flat space: minus the photon's 3-momentum."""
    d = -np.asarray(p_cartesian)[:, 1:4]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return np.arccos(np.clip(d[:, 2], -1, 1)), np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)


def test_flat_limit_cartesian_and_spherical():
    rng = np.random.default_rng(3)
    n = 12
    view = rng.normal(size=(n, 3))
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    # Cartesian chart: a camera at an arbitrary point
    x_cart = np.tile([0.0, 3.0, -2.0, 5.0], (n, 1))
    flat = metrics.Minkowski()
    beams = observer_beams(flat, x_cart, view)
    hits = trace(flat, beams, Stops(r_escape=1e3), RAYS)
    assert np.all(np.asarray(hits.status) == Status.SKY)
    theta, phi = _straight_line_sky(beams.p_down)
    # 1e-10: the sky map is exact for straight lines; only rounding remains
    np.testing.assert_allclose(np.asarray(hits.sky_theta), theta, atol=1e-10)
    np.testing.assert_allclose(np.asarray(hits.sky_phi), phi, atol=1e-10)
    np.testing.assert_array_equal(np.asarray(hits.p_down), np.asarray(beams.p_down))
    # spherical chart: the same directions from (r, theta, phi) = (7, 1.1, 2.0); rays that
    # pass the axis or come close to the centre are integrated in the singular chart
    sph = metrics.MinkowskiSpherical()
    x_sph = np.tile([0.0, 7.0, 1.1, 2.0], (n, 1))
    beams = observer_beams(sph, x_sph, view)
    # rtol 1e-12: in the curvilinear chart the angles carry the integration error (~10 rtol)
    tight = TraceSettings(beams=False, integrator=IntegratorSettings(rtol=1e-12, atol=1e-14))
    hits = trace(sph, beams, Stops(r_escape=1e3), tight)
    assert np.all(np.asarray(hits.status) == Status.SKY)
    _, p_cart = sph.to_cartesian(beams.x_up, beams.p_down)
    theta, phi = _straight_line_sky(p_cart)
    np.testing.assert_allclose(np.asarray(hits.sky_theta), theta, atol=1e-10)
    dphi = np.angle(np.exp(1j * (np.asarray(hits.sky_phi) - phi)))
    np.testing.assert_allclose(dphi, 0.0, atol=1e-10)


def test_poles_boyer_lindquist_agrees_with_kerr_schild():
    """Rays aimed at and near both poles of Kerr a = 0.9 (in BL theta leaves [0, pi] and is
    folded back), against the same rays integrated in the Cartesian Kerr-Schild chart, which is
    regular on the axis."""
    a = 0.9
    bl = metrics.Kerr(spin=a)
    ks = metrics.KerrSchild(spin=a, ingoing=True)
    r_c, theta_c = 15.0, 0.7
    n = 8
    # directions in the static frame (r-hat, theta-hat, phi-hat): looking past the north pole
    # (toward -theta-hat) and the south pole, exactly in the meridian plane and slightly off
    tilt = np.array([0.35, 0.5, 0.35, 0.5, 0.9, 1.2, 0.9, 1.2])
    off = np.array([0.0, 0.0, 1e-3, -2e-2, 0.0, 0.0, 1e-3, -1e-2])
    side = np.array([-1, -1, -1, -1, 1, 1, 1, 1.0])
    view = np.stack([-np.cos(tilt), side * np.sin(tilt), off], axis=-1)
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    x_bl = np.tile([0.0, r_c, theta_c, 0.4], (n, 1))
    beams_bl = observer_beams(bl, x_bl, view)
    hits_bl = trace(bl, beams_bl, Stops(r_escape=1e4), RAYS)
    x_ks, p_ks = bl.to_kerr_schild(beams_bl.x_up, beams_bl.p_down, ingoing=True)
    hits_ks = trace(ks, ray_beams(x_ks, p_ks), Stops(r_escape=1e4), RAYS)
    status = np.asarray(hits_bl.status)
    np.testing.assert_array_equal(status, np.asarray(hits_ks.status))
    sky = status == Status.SKY
    assert sky.sum() >= 6
    for h in (hits_bl, hits_ks):
        for field in (h.x_up, h.p_down, h.sky_theta, h.sky_phi):
            assert np.all(np.isfinite(np.asarray(field)))
    # 1e-7 rad: both sky maps carry O(a M / r^2) ~ 1e-8 of frame dragging beyond r = 1e4
    np.testing.assert_allclose(
        np.asarray(hits_bl.sky_theta)[sky], np.asarray(hits_ks.sky_theta)[sky], atol=1e-7
    )
    dphi = np.angle(np.exp(1j * (np.asarray(hits_bl.sky_phi) - np.asarray(hits_ks.sky_phi))))
    np.testing.assert_allclose(dphi[sky] * np.sin(np.asarray(hits_bl.sky_theta)[sky]), 0, atol=1e-7)
