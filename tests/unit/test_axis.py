"""Rays exactly through the poles: the Boyer-Lindquist-type charts' axis (sin theta = 0).

G = c = M = 1, signature (-, +, +, +). A ray with p_phi = 0 exactly (a view direction in the
camera's meridian plane, ZAMO frame) crosses theta = 0 and theta = pi, where the closed forms
of g^phiphi ~ 1 / sin^2 theta meet 0 * (1 / sin^2 theta). Hamilton's equations (the generic
flow, flow="hamiltonian", rays only) must carry such rays over both poles and end them on the
sky where three independent references do, to 1e-7 rad (docs/architecture.md, "EXR channels"):

* the Carter/Mino flow of the engine (other equations: theta'' = cos(L^2/sin^3 - a^2 sin));
* scipy's DOP853 on the same Mino equations, integrated to u = 1/r = 0 exactly (another
  integrator, no escape sphere), which also counts the pole crossings (the test's premise);
* at a = 0 and for the wormhole (spherical symmetry): the equatorial ray of the same angle,
  which never comes near the axis, rotated by 90 deg about the camera's radial direction.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import metrics
from geodesic import TraceSettings, trace
from geodesic.ode._status import Status
from geodesic.rays._beams import Beams, observer_beams
from geodesic.rays._stops import Stops
from metrics.kerr_mino import AFFINE, PHI, THETA, T, U, mino_rhs, mino_state_from_ray

#: 1e-7 rad: the lensing map's contract (docs/architecture.md, "EXR channels"); the tight default
#: tolerances (rtol 1e-10) leave ~1e-9 rad, the escape-sphere correction at r = 1e4 ~1e-12
TOLERANCE_RAD = 1e-7
R_CAMERA = 10.0
#: angles (deg) from the hole's direction, beside Synge's 27.69 deg at a = 0: the first three
#: wind round the hole by 336-450 deg and pass both poles (at a = 0 and 0.9), the last one
#: passes one pole at a = 0.9 (the premise check counts the crossings)
ALPHAS_DEG = (27.8, 28.5, -28.0, 29.5)
STOPS = Stops(r_escape=1e4)


def _unit(theta, phi):
    theta, phi = np.asarray(theta), np.asarray(phi)
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


def _angle_between(u, v):
    """Angle (rad) between unit vectors, accurate for small angles."""
    return 2.0 * np.arcsin(np.clip(0.5 * np.linalg.norm(u - v, axis=-1), 0.0, 1.0))


def _rays(metric, alphas, plane, position):
    """Rays of a ZAMO camera at ``position`` (t, x1, theta, phi) looking at angles ``alphas``
    (rad) from the centre (-x1-hat), in its meridian plane (toward theta-hat) or its
    equatorial plane (toward phi-hat). Meridian rays get p_phi = 0 exactly."""
    alphas = np.asarray(alphas)
    side = np.sin(alphas)
    zero = np.zeros_like(alphas)
    view = np.stack(
        [-np.cos(alphas), side, zero] if plane == "meridian" else [-np.cos(alphas), zero, side],
        axis=-1,
    )
    x_up = jnp.asarray(np.tile(position, (len(alphas), 1)))
    beams = observer_beams(metric, x_up, jnp.asarray(view), tetrad=metric.zamo_tetrad(x_up))
    p_down = beams.p_down
    if plane == "meridian":
        # the ZAMO's legs are Gram-Schmidt: p_phi is 0 to rounding; make it exactly 0
        p_down = p_down.at[:, 3].set(0.0)
    return x_up, p_down


def _sky(metric, x_up, p_down, flow, with_side=False):
    """(status (n,), sky direction (n, 3)) of rays traced with ``flow``, rays only; with
    ``with_side``, also the sign of the final x1 (a wormhole's side: l > 0 or l < 0)."""
    n = x_up.shape[0]
    beams = Beams(
        x_up=x_up,
        p_down=p_down,
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )
    hits = trace(metric, beams, STOPS, TraceSettings(flow=flow, beams=False))
    out = np.asarray(hits.status), _unit(hits.sky_theta, hits.sky_phi)
    return out + (np.sign(np.asarray(hits.x_up[:, 1])),) if with_side else out


def _scipy_mino_sky(x_up, p_down, mass, a):
    """(sky direction (n, 3), pole crossings (n,)) from scipy's DOP853 on the Mino equations
    (metrics.kerr_mino) to u = 0; rtol 1e-12. Backward rays: Mino time decreasing."""
    out, crossings = [], []
    for x, p in zip(np.asarray(x_up), np.asarray(p_down)):
        y0 = np.asarray(mino_state_from_ray(x, p, mass, a))

        def escape(tau, y):
            return y[U]

        def rhs(tau, y):
            # t and lambda grow like 1/u there (quadratures that nothing else reads): frozen,
            # so that the step control can reach u = 0
            dy = np.array(mino_rhs(y, mass, a))
            dy[[T, AFFINE]] = 0.0
            return dy

        escape.terminal = True
        sol = solve_ivp(
            rhs,
            (0.0, -50.0),
            y0,
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
            events=escape,
            dense_output=True,
        )
        assert sol.status == 1, "the ray must escape (u = 0) in the Mino-time budget"
        y_end = sol.y_events[0][0]
        theta = np.linspace(0.0, sol.t_events[0][0], 20001)
        poles = np.floor(sol.sol(theta)[THETA] / math.pi)
        crossings.append(int(np.count_nonzero(np.diff(poles))))
        out.append(_unit(y_end[THETA], y_end[PHI]))
    return np.stack(out), np.asarray(crossings)


@pytest.mark.parametrize("spin", [0.0, 0.9])
def test_kerr_rays_through_both_poles_end_where_the_references_do(spin):
    metric = metrics.Kerr(spin=spin)
    alphas = np.radians(ALPHAS_DEG)
    position = np.array([0.0, R_CAMERA, math.pi / 2, 0.0])
    x_up, p_down = _rays(metric, alphas, "meridian", position)
    assert np.all(np.asarray(p_down[:, 3]) == 0.0)
    status, sky = _sky(metric, x_up, p_down, "hamiltonian")
    assert np.all(status == int(Status.SKY)), status
    assert np.all(np.isfinite(sky))

    status_mino, sky_mino = _sky(metric, x_up, p_down, "mino")
    assert np.all(status_mino == int(Status.SKY))
    np.testing.assert_array_less(_angle_between(sky, sky_mino), TOLERANCE_RAD)

    sky_scipy, crossings = _scipy_mino_sky(x_up, p_down, 1.0, spin)
    # the premise: over both poles (one pole for the last ray at a = 0.9)
    assert np.all(crossings[:3] >= 2) and np.all(crossings >= 1), crossings
    np.testing.assert_array_less(_angle_between(sky, sky_scipy), TOLERANCE_RAD)

    if spin == 0.0:
        _check_against_rotated_equatorial_rays(metric, alphas, position, sky)


def _check_against_rotated_equatorial_rays(metric, alphas, position, sky):
    """Spherical symmetry: the rotation R (x, y, z) -> (x, z, -y) about the camera's radial
    direction (+x) takes its phi-hat (+y) to theta-hat (-z) and the equatorial ray of angle
    alpha to the meridian one; so the meridian ray's sky point is R of the equatorial one's."""
    x_up, p_down = _rays(metric, alphas, "equatorial", position)
    status, sky_eq = _sky(metric, x_up, p_down, "hamiltonian")
    assert np.all(status == np.asarray(int(Status.SKY)))
    rotated = np.stack([sky_eq[:, 0], sky_eq[:, 2], -sky_eq[:, 1]], axis=-1)
    np.testing.assert_array_less(_angle_between(sky, rotated), TOLERANCE_RAD)


def test_wormhole_rays_through_the_poles_match_rotated_equatorial_rays():
    # Ellis wormhole, rho = 1, camera at l = 5 (r = sqrt(26)): rays just outside and inside the
    # throat's disc (arcsin(1/r) = 11.3 deg) wind round it and cross the axis; those inside end
    # on the far sky (l < 0), the others on the near one
    metric = metrics.EllisWormhole(throat_radius=1.0)
    position = np.array([0.0, 5.0, math.pi / 2, 0.0])
    alphas = np.radians([11.40, 11.60, 12.5, -11.45, 11.20, 10.5])
    x_up, p_down = _rays(metric, alphas, "meridian", position)
    status, sky, side = _sky(metric, x_up, p_down, "hamiltonian", with_side=True)
    # the trace reports both skies as SKY; the side of the throat (sign of l) tells them apart
    assert np.all(status == int(Status.SKY)), status
    assert set(side.tolist()) == {-1.0, 1.0}, side
    assert np.all(np.isfinite(sky))
    x_eq, p_eq = _rays(metric, alphas, "equatorial", position)
    status_eq, sky_eq, side_eq = _sky(metric, x_eq, p_eq, "hamiltonian", with_side=True)
    np.testing.assert_array_equal(status, status_eq)
    np.testing.assert_array_equal(side, side_eq)
    rotated = np.stack([sky_eq[:, 0], sky_eq[:, 2], -sky_eq[:, 1]], axis=-1)
    np.testing.assert_array_less(_angle_between(sky, rotated), TOLERANCE_RAD)
    # the premise: the meridian rays crossed the axis (an odd number of crossings puts them
    # on the far half of the sky's meridian, phi = pi: x < 0 there, with y = 0)
    assert np.any(sky[:, 0] < 0.0)


SPHERICAL_METRICS = (
    metrics.Kerr(spin=0.0),
    metrics.Kerr(spin=0.9),
    metrics.Schwarzschild(),
    metrics.MinkowskiSpherical(),
    metrics.EllisWormhole(throat_radius=1.0),
    metrics.DnegWormhole.create(),
)


@pytest.mark.parametrize("metric", SPHERICAL_METRICS, ids=lambda m: type(m).__name__)
def test_closed_forms_and_their_jvp_are_finite_on_the_axis(metric):
    """Hamilton's equations and their linearisation (what a beam integrates) at theta = 0,
    pi, 1e-200 with p_phi = 0: finite, with dp_theta = 0 (the p_phi^2 / sin^3 force is
    absent). Written as p_phi^2 / (r^2 sin^3), the jvp was 0 * inf = NaN there (its
    1 / denominator^2 underflows). Off the axis the closed form is the exact gradient: the
    autodiff default to 1e-12 (rounding of terms of size ~1)."""
    import jax

    from metrics._base import AbstractMetric

    p_down = jnp.array([[-1.0, 0.5, 3.0, 0.0]])
    for theta in (0.0, math.pi, 1e-200):
        x_up = jnp.array([[0.0, 10.0, theta, 0.3]])
        out, tangent = jax.jvp(
            metric.hamiltonian_rhs, (x_up, p_down), (jnp.ones_like(x_up), jnp.ones_like(p_down))
        )
        for part in (*out, *tangent):
            assert np.all(np.isfinite(np.asarray(part))), (theta, part)
        # 1e-12: at theta = pi, sin = 1.2e-16 leaves cos/sin^3 * 0 = 0 exactly; a residual
        # would come only from the a^2 sin cos terms of Kerr (~1e-15)
        assert abs(float(out[1][0, 2])) < 1e-12 or isinstance(metric, metrics.Kerr)
    x_up = jnp.array([[0.0, 10.0, 0.7, 0.3]])
    p_down = jnp.array([[-1.0, 0.5, 3.0, 1.7]])
    for closed, default in zip(
        metric.hamiltonian_rhs(x_up, p_down), AbstractMetric.hamiltonian_rhs(metric, x_up, p_down)
    ):
        np.testing.assert_allclose(closed, default, rtol=1e-12, atol=1e-12)
