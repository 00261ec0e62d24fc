"""The Carter/Mino-time flow of Kerr (metrics.kerr_mino) against Hamilton's equations.

Independent references: jax.jvp of the right-hand side (for the written-out Jacobian), the
metric's own Hamiltonian and Hamilton's equations (metrics.Kerr closed forms, themselves held
to autodiff in test_metrics.py), and whole traces through the generic Hamiltonian flow.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode import IntegratorSettings
from geodesic.rays._beams import observer_beams
from geodesic.rays._stops import Stops
from metrics.kerr_mino import (
    AFFINE,
    DTHETA,
    DU,
    MINO_SIZE,
    mino_hamiltonian,
    mino_rhs,
    mino_rhs_with_tangents,
    mino_state_from_ray,
    ray_from_mino_state,
)

SPIN = 0.9


def _random_rays(n, seed=0, null=True):
    """Kerr (a = 0.9) rays at r in [2, 60], theta away from the axis, E = 1 momenta from
    random local directions of the static observer (null), or random covectors."""
    rng = np.random.default_rng(seed)
    metric = metrics.Kerr(spin=SPIN)
    x = np.column_stack(
        [
            rng.normal(size=n),
            rng.uniform(2.5, 60.0, n),
            rng.uniform(0.3, np.pi - 0.3, n),
            rng.uniform(0, 2 * np.pi, n),
        ]
    )
    if not null:
        return metric, jnp.asarray(x), jnp.asarray(rng.normal(size=(n, 4)))
    view = rng.normal(size=(n, 3))
    beams = observer_beams(metric, jnp.asarray(x), jnp.asarray(view))
    return metric, beams.x_up, beams.p_down


def test_tangent_matches_jvp():
    # written-out Jacobian vs forward-mode autodiff of the same right-hand side, on random
    # (not necessarily physical) states: both are exact, so only rounding differs (1e-12)
    rng = np.random.default_rng(3)
    n = 64
    y = np.column_stack(
        [
            rng.normal(size=n),
            rng.uniform(1e-3, 0.6, n),
            rng.uniform(0.05, 3.1, n),
            rng.normal(size=n),
            rng.normal(size=n),
            rng.normal(size=n),
            rng.uniform(0.5, 2.0, n),
            3 * rng.normal(size=n),
            rng.uniform(1.0, 30.0, n),
            rng.normal(size=n),
        ]
    )
    tangents = [jnp.asarray(rng.normal(size=(n, MINO_SIZE))) for _ in range(2)]
    f, out = mino_rhs_with_tangents(jnp.asarray(y), tangents, 1.0, SPIN)
    np.testing.assert_allclose(f, mino_rhs(jnp.asarray(y), 1.0, SPIN), rtol=1e-12, atol=1e-15)
    for tangent, mine in zip(tangents, out):
        _, ref = jax.jvp(lambda q: mino_rhs(q, 1.0, SPIN), (jnp.asarray(y),), (tangent,))
        scale = np.abs(np.asarray(ref)) + np.abs(np.asarray(f)) + 1.0
        assert np.max(np.abs(np.asarray(mine) - np.asarray(ref)) / scale) < 1e-12


def test_state_round_trip_and_hamiltonian():
    # any covector (not only null): the state map is invertible for r > r_+, and the Mino
    # state's H is Kerr's H = 1/2 g^{mu nu} p_mu p_nu (same algebra rearranged: 1e-12)
    metric, x, p = _random_rays(64, null=False)
    y = mino_state_from_ray(x, p, metric.mass, metric.a)
    x_back, p_back = ray_from_mino_state(y, metric.mass, metric.a)
    np.testing.assert_allclose(x_back, x, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(p_back, p, rtol=1e-12, atol=1e-14)
    h_ref = np.asarray(metric.hamiltonian(x, p))
    h = np.asarray(mino_hamiltonian(y, metric.mass, metric.a))
    assert np.max(np.abs(h - h_ref) / (np.abs(h_ref) + 1.0)) < 1e-12


def test_rhs_is_hamilton_in_mino_time():
    # on null rays d/dtau = Sigma d/dlambda: t, theta, lambda directly; u' = -u^2 r';
    # theta'' = Sigma dp_theta/dlambda (for H = 0), and u'' from r'' = R'(r)/2, checked
    # through d(u')/dtau = d/dtau(-(1 - 2u + a^2 u^2) p_r) = Sigma d/dlambda of the same
    metric, x, p = _random_rays(64, seed=1)
    m, a = metric.mass, metric.a
    y = mino_state_from_ray(x, p, m, a)
    dy = np.asarray(mino_rhs(y, m, a))
    dx, dp = (np.asarray(v) for v in metric.hamiltonian_rhs(x, p))
    r, theta = np.asarray(x[:, 1]), np.asarray(x[:, 2])
    sigma = r**2 + (a * np.cos(theta)) ** 2
    u = 1 / r
    np.testing.assert_allclose(dy[:, 0], sigma * dx[:, 0], rtol=1e-11)
    np.testing.assert_allclose(dy[:, 1], -(u**2) * sigma * dx[:, 1], rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(dy[:, 2], sigma * dx[:, 2], rtol=1e-11, atol=1e-13)
    # psi = phi - a F(r), dF/dr = 1 / Delta: dpsi/dtau = Sigma (dphi/dlambda - a r' / Delta)
    delta = r**2 - 2 * m * r + a**2
    np.testing.assert_allclose(
        dy[:, 3], sigma * (dx[:, 3] - a * dx[:, 1] / delta), rtol=1e-11, atol=1e-13
    )
    np.testing.assert_allclose(dy[:, DTHETA], sigma * dp[:, 2], rtol=1e-9, atol=1e-11)
    delta_scaled = 1 - 2 * m * u + a**2 * u**2
    p_r = np.asarray(p[:, 1])
    d_u_dlambda = -(u**2) * dx[:, 1]
    du_ref = -((-2 * m + 2 * a**2 * u) * d_u_dlambda * p_r + delta_scaled * dp[:, 1]) * sigma
    np.testing.assert_allclose(dy[:, DU], du_ref, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(dy[:, AFFINE], sigma, rtol=1e-14)


@pytest.fixture(scope="module")
def kerr_beams():
    """36 beams of the benchmark camera (r = 30, inclination 80 deg, 30 deg field of view),
    including horizon rays and rays near the shadow's edge."""
    metric = metrics.Kerr(spin=SPIN)
    half = np.tan(np.radians(15.0))
    u = np.linspace(-1, 1, 6) * half
    xs, ys = np.meshgrid(u, u)
    view = np.stack([-np.ones_like(xs), -ys, xs], axis=-1).reshape(-1, 3)
    x = np.tile([0.0, 30.0, np.radians(80.0), 0.0], (len(view), 1))
    return metric, observer_beams(metric, x, view, pixel_radius=1e-3)


def test_trace_mino_matches_hamiltonian(kerr_beams):
    # the same beams through both flows at dop853 rtol 1e-13: sky points agree to 1e-8 rad
    # (each flow's own error is ~1e-10 there; the asymptotic correction is the same function
    # of the same state at r_escape), statuses agree, beam axes to 1e-6 relative (the sky
    # Jacobian of rays near the critical curve is the least accurate part), E, L_z, Q are
    # exact in the Mino flow (Q up to the drift of theta' off Theta, ~1e-10 here)
    metric, beams = kerr_beams
    stops = Stops(r_escape=1e3)
    tight = IntegratorSettings(method="dop853", rtol=1e-13, atol=1e-15)
    ham = trace(metric, beams, stops, TraceSettings(integrator=tight, flow="hamiltonian"))
    mino = trace(metric, beams, stops, TraceSettings(integrator=tight, flow="mino"))
    status = np.asarray(ham.status)
    np.testing.assert_array_equal(np.asarray(mino.status), status)
    assert set(status.tolist()) == {0, 2}
    sky = status == 0
    for hits in (ham, mino):
        assert np.all(np.asarray(hits.magnification)[sky] > 0)
    n_h = np.stack(
        [
            np.sin(ham.sky_theta) * np.cos(ham.sky_phi),
            np.sin(ham.sky_theta) * np.sin(ham.sky_phi),
            np.cos(ham.sky_theta),
        ],
        -1,
    )
    n_m = np.stack(
        [
            np.sin(mino.sky_theta) * np.cos(mino.sky_phi),
            np.sin(mino.sky_theta) * np.sin(mino.sky_phi),
            np.cos(mino.sky_theta),
        ],
        -1,
    )
    assert np.max(np.linalg.norm(n_h - n_m, axis=-1)[sky]) < 1e-8
    for field in ("beam_major", "beam_minor"):
        ref = np.asarray(getattr(ham, field))[sky]
        assert np.max(np.abs(np.asarray(getattr(mino, field))[sky] / ref - 1)) < 1e-6, field
    # the end states lie on the same stop surfaces, with the same conserved quantities
    np.testing.assert_allclose(np.asarray(mino.x_up[:, 1]), np.asarray(ham.x_up[:, 1]), rtol=1e-9)
    c_ref = metric.conserved(beams.x_up, beams.p_down)
    c_end = metric.conserved(mino.x_up, mino.p_down)
    for key, tol in (("E", 1e-14), ("L_z", 1e-14), ("Q", 1e-9)):
        np.testing.assert_allclose(
            np.asarray(c_end[key]), np.asarray(c_ref[key]), rtol=tol, atol=tol
        )
    assert np.max(np.asarray(mino.constraint)) < 1e-9


def test_render_settings_keep_sky_points_and_beams(kerr_beams):
    # RENDER_TRACE_SETTINGS (Mino flow, rtol 2e-8, deviations out of step control, sky and
    # horizon stops not located: rays end at the step past r_escape) against the tight
    # Hamiltonian reference: the same statuses, sky points within 1e-6 rad (the bound the
    # settings were chosen for; bench_kerr measures ~3e-7 over a frame), beam axes within
    # 1e-4 relative (measured 4e-5), and the end points of sky rays beyond r_escape but
    # within the step cap (r grows by less than a factor 2 per Mino step there)
    from geodesic.rays._trace import RENDER_TRACE_SETTINGS

    metric, beams = kerr_beams
    stops = Stops(r_escape=1e3)
    tight = IntegratorSettings(method="dop853", rtol=1e-13, atol=1e-15)
    ref = trace(metric, beams, stops, TraceSettings(integrator=tight, flow="hamiltonian"))
    fast = trace(metric, beams, stops, RENDER_TRACE_SETTINGS)
    status = np.asarray(ref.status)
    np.testing.assert_array_equal(np.asarray(fast.status), status)
    sky = status == 0

    def unit(h):
        return np.stack(
            [
                np.sin(h.sky_theta) * np.cos(h.sky_phi),
                np.sin(h.sky_theta) * np.sin(h.sky_phi),
                np.cos(h.sky_theta),
            ],
            -1,
        )

    assert np.max(np.linalg.norm(unit(fast) - unit(ref), axis=-1)[sky]) < 1e-6
    for field in ("beam_major", "beam_minor"):
        rel = np.asarray(getattr(fast, field))[sky] / np.asarray(getattr(ref, field))[sky] - 1
        assert np.max(np.abs(rel)) < 1e-4, field
    r_end = np.asarray(fast.x_up[:, 1])[sky]
    assert np.all((r_end >= 1e3) & (r_end < 2e3)), r_end
    horizon = metric.horizon_radius() * (1 + stops.horizon_epsilon)
    assert np.all(np.asarray(fast.x_up[:, 1])[~sky] <= horizon)
