"""Beams: the deviation-vector ellipse against finite differences of the ray map, and
regression vectors of an independent DNGR A.2 implementation for a ZAMO (FIDO) camera.
G = c = M = 1."""

import jax.numpy as jnp
import numpy as np
import pytest

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode._status import Status
from geodesic.rays._beams import Beams, observer_beams
from geodesic.rays._sky_map import ellipse_from_jacobian
from geodesic.rays._stops import Stops

STOPS = Stops(r_escape=1e4)


def zamo_view(theta_cs, phi_cs):
    """DNGR A.8-A.10 for a FIDO camera (beta = 0, B = e_phi-hat): the direction the light
    comes from, N, in the FIDO's (r-hat, theta-hat, phi-hat) legs, and the two unit tangents
    dN/dtheta_cs and dN/dphi_cs / sin(theta_cs). Camera axes: e_x = e_r, e_y = e_phi,
    e_z = -e_theta (DNGR A.10), so N_F = (N_x, -N_z, N_y)."""

    def to_fido(v):
        return np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1)

    st, ct, sp, cp = np.sin(theta_cs), np.cos(theta_cs), np.sin(phi_cs), np.cos(phi_cs)
    n_cam = np.stack([st * cp, st * sp, ct], axis=-1)
    d_theta = np.stack([ct * cp, ct * sp, -st], axis=-1)
    d_phi = np.stack([-sp, cp, 0 * sp], axis=-1)
    return to_fido(n_cam), np.stack([to_fido(d_theta), to_fido(d_phi)], axis=-2)


# those regression rows with beta = 0: a, r_c, theta_c, (theta_cs, phi_cs), b, q,
# theta', phi', delta+, delta-, mu
DNGR_ROWS = [
    (
        0.999,
        6.03,
        np.pi / 2,
        1.2,
        0.9,
        -5.747223701,
        7.849580900,
        1.1381339,
        1.1636715,
        1.414428,
        1.157115,
        1.658488,
    ),
    (
        0.6,
        10.0,
        1.2,
        2.0,
        2.5,
        -5.720743971,
        26.847861375,
        1.7405169,
        3.2926624,
        4.061917,
        -0.453386,
        2.358853,
    ),
    (
        0.9,
        8.0,
        1.0,
        1.7,
        -0.6,
        4.315238191,
        8.817888119,
        1.2735650,
        5.5467393,
        1.150369,
        1.122510,
        2.119628,
    ),
    (
        0.0,
        10.0,
        np.pi / 2,
        1.3,
        1.0,
        -9.065089516,
        8.944452914,
        1.2796749,
        1.1389907,
        1.164069,
        1.073006,
        1.702297,
    ),
]


@pytest.mark.parametrize("row", DNGR_ROWS, ids=[f"a={r[0]}" for r in DNGR_ROWS])
def test_dngr_regression_vectors_zamo_camera(row):
    a, r_c, theta_c, theta_cs, phi_cs, b, q, theta_s, phi_s, d_plus, d_minus, mu = row
    metric = metrics.Kerr(spin=a)
    x = np.array([[0.0, r_c, theta_c, 0.0]])
    view, tangents = zamo_view(np.array([theta_cs]), np.array([phi_cs]))
    beams = observer_beams(
        metric,
        x,
        view,
        tetrad=metric.zamo_tetrad(jnp.asarray(x)),
        tangents=tangents,
        pixel_radius=1.0,
    )
    p = np.asarray(beams.p_down)[0]
    # the constants (A.12), per unit energy: 9 printed digits
    b_num = p[3] / -p[0]
    q_num = (
        p[2] ** 2 + np.cos(theta_c) ** 2 * (p[3] ** 2 / np.sin(theta_c) ** 2 - a**2 * p[0] ** 2)
    ) / p[0] ** 2
    np.testing.assert_allclose([b_num, q_num], [b, q], rtol=0, atol=2e-9)
    # the rows' theta', phi' are the position theta(zeta_f), phi(zeta_f) at r_max = 1e6 (7
    # decimals; they carry the O(b / r_max) ~ 1e-5 the position still has to turn): compare
    # our position there, then our sky map (limit r -> infinity) from 1e4 and from 1e6
    far = trace(metric, beams, Stops(r_escape=1e6))
    np.testing.assert_allclose(np.asarray(far.x_up)[0, 2:], [theta_s, phi_s], rtol=0, atol=1e-7)
    hits = trace(metric, beams, STOPS)
    assert int(hits.status[0]) == Status.SKY
    # the corrected sky map does not depend on the escape radius (1e-8: O(a M / r^2) at 1e4)
    np.testing.assert_allclose(
        [float(hits.sky_theta[0]), float(hits.sky_phi[0])],
        [float(far.sky_theta[0]), float(far.sky_phi[0])],
        atol=1e-8,
    )
    # ... and is 1e-5 away from the position at 1e6 (~ b / r; so the map is not the position)
    assert abs(float(hits.sky_phi[0]) - phi_s) > 1e-6
    # delta+-: the rows' optical-scalar implementation agrees with finite differences to ~5e-5
    # relative; mu to 1e-6 rad
    np.testing.assert_allclose(
        [float(hits.beam_major[0]), float(hits.beam_minor[0])], [d_plus, d_minus], rtol=1e-4
    )
    dmu = np.angle(np.exp(2j * (float(hits.beam_angle[0]) - mu))) / 2
    assert abs(dmu) < 5e-6
    np.testing.assert_allclose(float(hits.magnification[0]), 1 / abs(d_plus * d_minus), rtol=2e-4)


def _rays_only(beams):
    n = beams.x_up.shape[0]
    return Beams(
        x_up=beams.x_up,
        p_down=beams.p_down,
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )


def test_beam_ellipse_matches_finite_difference_jacobian():
    """J from the deviation vectors against central differences of the ray map (theta_cs,
    phi_cs) -> (theta', sin theta' phi') for a Kerr a = 0.9 ZAMO camera, on a few directions
    including a strongly lensed one (near the shadow edge) and a parity-flipped one."""
    a = 0.9
    metric = metrics.Kerr(spin=a)
    r_c, theta_c = 8.0, 1.0
    directions = np.array([[1.7, -0.6], [1.2, 0.9], [2.0, 2.5], [1.45, 2.4], [0.6, 1.9]])
    th, ph = directions[:, 0], directions[:, 1]
    x = np.tile([0.0, r_c, theta_c, 0.0], (len(th), 1))
    tetrad = metric.zamo_tetrad(jnp.asarray(x))
    view, tangents = zamo_view(th, ph)
    beams = observer_beams(metric, x, view, tetrad=tetrad, tangents=tangents, pixel_radius=1.0)
    hits = trace(metric, beams, STOPS)
    sky = np.asarray(hits.status) == Status.SKY
    assert sky.sum() >= 4
    # central differences, step 1e-5 rad: truncation ~ h^2 ~ 1e-10 relative; the differenced
    # rays run at rtol 1e-13 so their integration noise / h stays ~1e-8
    h = 1e-5
    offsets = [(h, 0), (-h, 0), (0, h), (0, -h)]
    xs, views = [], []
    for dt, dp in offsets:
        v, _ = zamo_view(th + dt, ph + dp / np.sin(th))
        views.append(v)
        xs.append(x)
    big_x = np.concatenate(xs)
    big_view = np.concatenate(views)
    fd_beams = observer_beams(
        metric, big_x, big_view, tetrad=metric.zamo_tetrad(jnp.asarray(big_x))
    )
    from geodesic.ode import IntegratorSettings

    tight = TraceSettings(beams=False, integrator=IntegratorSettings(rtol=1e-13, atol=1e-15))
    fd = trace(metric, _rays_only(fd_beams), STOPS, tight)
    n = len(th)
    t_s = np.asarray(fd.sky_theta).reshape(4, n)
    p_s = np.asarray(fd.sky_phi).reshape(4, n)
    theta0 = np.asarray(hits.sky_theta)
    dphi = lambda u, v: np.angle(np.exp(1j * (u - v)))  # noqa: E731
    jac = np.empty((n, 2, 2))
    jac[:, 0, 0] = (t_s[0] - t_s[1]) / (2 * h)
    jac[:, 1, 0] = np.sin(theta0) * dphi(p_s[0], p_s[1]) / (2 * h)
    jac[:, 0, 1] = (t_s[2] - t_s[3]) / (2 * h)
    jac[:, 1, 1] = np.sin(theta0) * dphi(p_s[2], p_s[3]) / (2 * h)
    s1, s2, angle = (np.asarray(v) for v in ellipse_from_jacobian(jnp.asarray(jac)))
    # 1e-5 relative (measured <= 2e-8, mu 5e-8 rad)
    np.testing.assert_allclose(np.asarray(hits.beam_major)[sky], s1[sky], rtol=1e-5)
    minor_error = np.abs(np.asarray(hits.beam_minor)[sky] - s2[sky])
    assert np.all(minor_error <= 1e-5 * np.abs(s1[sky]))  # relative to the beam size
    dmu = np.angle(np.exp(2j * (np.asarray(hits.beam_angle) - angle))) / 2
    assert np.all(np.abs(dmu[sky]) < 1e-5)
    np.testing.assert_allclose(
        np.asarray(hits.magnification)[sky], 1 / np.abs(s1 * s2)[sky], rtol=2e-5
    )
