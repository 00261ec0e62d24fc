"""The two-point solver x -> y on the disk plane (geodesic/rendering/_connect.py) and the disk sampler's
density (geodesic/rendering/_light_sampling.py).

Conventions: G = c = M = 1; Schwarzschild in its (t, r, theta, phi) chart; the disk plane
theta = pi/2; world points r (sin theta cos phi, sin theta sin phi, cos theta).
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate

import metrics
from geodesic.ode import IntegratorSettings
from geodesic.rays._stops import Stops, world_position
from geodesic.rays._trace import RENDER_TRACE_SETTINGS
from geodesic.rendering._connect import (
    angular_diameter_distance,
    connect,
    connection_stops,
    launch_beams,
    straight_line_guess,
    trace_launch,
)
from geodesic.rendering._light_sampling import (
    disk_density,
    in_support,
    power_heuristic,
    sample_disk,
)
from geodesic.rendering._surfaces import observer_tetrad
from geodesic.runtime._padding import padded_call

#: the renderer's trace settings (its Mino-time flow, deviations outside the step control),
#: in this process, at tolerances 2000x tighter than its rtol 2e-8: the straight-line limit
#: is asked for to 1e-8 rad, which the renderer's own tolerance (position errors ~ 2e-8 r
#: over ~10 M: ~3e-8 rad, measured) cannot resolve
SETTINGS = dataclasses.replace(
    RENDER_TRACE_SETTINGS,
    threads=1,
    parallel="threads",
    integrator=IntegratorSettings(rtol=1e-11, atol=1e-13),
)


def _vertices(metric, n, seed):
    """n static points above the plane (r in [9, 13] M, theta in [0.95, 1.3] rad), with the
    static tetrad, the normal theta-hat reversed (toward the plane) and level 0."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 4))
    x[:, 1] = rng.uniform(9.0, 13.0, n)
    x[:, 2] = rng.uniform(0.95, 1.3, n)
    x[:, 3] = rng.uniform(0.0, 1.0, n)
    tetrad = np.asarray(observer_tetrad(metric, jnp.asarray(x), jnp.zeros(n)))
    return x, tetrad, np.tile([0.0, -1.0, 0.0], (n, 1)), np.zeros(n), np.zeros(n)


def _solve(metric, vertices, r_y, phi_y):
    return connect(
        metric, *vertices, r_y, phi_y, connection_stops(Stops(r_escape=1e4)), SETTINGS, "jax"
    )


def _launch(metric, vertices, w):
    return padded_call(lambda *a: launch_beams(metric, *a)[:2], *vertices, w)


@pytest.fixture(scope="module")
def flat_limit():
    """Connections in Schwarzschild with M = 1e-9 (lengths in the same units as the M = 1
    cases: the metric is Minkowski to 1e-10 at r ~ 10)."""
    metric = metrics.Schwarzschild(mass=1e-9)
    vertices = _vertices(metric, 6, seed=1)
    rng = np.random.default_rng(2)
    r_y, phi_y = rng.uniform(6.0, 20.0, 6), rng.uniform(-1.0, 2.0, 6)
    return metric, vertices, r_y, phi_y, _solve(metric, vertices, r_y, phi_y)


def test_flat_limit_connection_is_the_straight_line(flat_limit):
    """With M -> 0 the connection is the straight line from the launch point to y: its launch
    direction equals the world-frame line's to 1e-8 rad (the bending is 4 M / b ~ 1e-9, the
    trace's error ~rtol 1e-11 in r over |x - y| ~ 10), and Newton ends on y to its
    tolerance."""
    metric, vertices, r_y, phi_y, found = flat_limit
    assert found.converged.all(), found.iterations
    x_new, _ = _launch(metric, vertices, found.w)
    # the launch direction is read in the frame at the launch point (leave_surface), 1e-7 M
    # off the surface: the static legs there are turned by ~1e-8 rad from those at x
    tetrad_new = np.asarray(observer_tetrad(metric, jnp.asarray(x_new), jnp.zeros(6)))
    line = padded_call(lambda *a: straight_line_guess(metric, *a), x_new, tetrad_new, r_y, phi_y)
    angle = np.linalg.norm(np.cross(line, found.w), axis=1)
    assert angle.max() < 1e-8, angle
    np.testing.assert_allclose(found.x_up[:, 1], r_y, rtol=0, atol=1e-9 * 21)
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (found.x_up[:, 3] - phi_y))), 0.0, rtol=0, atol=1e-9
    )


def test_flat_limit_angular_diameter_distance_is_the_euclidean_distance(flat_limit):
    """D_A from the beam's Jacobi map (deviation vectors projected on the plane) equals
    |X - Y| in the flat limit, to 1e-8 relative: the deviation vectors ride along outside the
    step control (deviation_error_weight 0), so they are only as good as the steps the ray
    chose (rtol 1e-11 here), and M = 1e-9 changes D_A by ~M / r ~ 1e-10."""
    metric, vertices, r_y, phi_y, found = flat_limit
    x_new, _ = _launch(metric, vertices, found.w)
    x_world = np.asarray(world_position(metric, jnp.asarray(x_new)))
    y_world = np.stack([r_y * np.cos(phi_y), r_y * np.sin(phi_y), np.zeros(6)], axis=-1)
    distance = np.linalg.norm(y_world - x_world, axis=1)
    np.testing.assert_allclose(angular_diameter_distance(metric, found), distance, rtol=1e-8)


def _swept_angle(b, u_start, u_end):
    """Schwarzschild (M = 1) orbit of a photon with impact parameter b moving monotonically in
    u = 1/r: dphi/du = 1 / sqrt(1/b^2 - u^2 (1 - 2u)) (e.g. Misner, Thorne & Wheeler eq.
    25.57), integrated by quadrature."""
    value, _ = integrate.quad(
        lambda u: 1.0 / math.sqrt(1.0 / b**2 - u * u * (1.0 - 2.0 * u)),
        min(u_start, u_end),
        max(u_start, u_end),
        epsabs=1e-13,
        epsrel=1e-12,
    )
    return value


def test_schwarzschild_connection_ends_on_y_and_sweeps_the_orbit_equations_angle():
    """In Schwarzschild (M = 1), Newton lands on y to 1e-9 in r and phi (its tolerance is
    1e-10 (1 + r) and 1e-10 rad; 1e-9 leaves room for the located crossing, which the engine
    reports just past the plane). Independently, the angle swept between the launch point
    and y equals the orbit equation's integral for the connection's impact parameter
    b = L / E (L^2 = p_theta^2 + p_phi^2 / sin^2 theta), to 1e-8 rad: the trace's rtol 1e-11
    over a path of ~10 M, against a quadrature accurate to 1e-12. Rays moving outward or
    inward all the way are chosen (no turning point)."""
    metric = metrics.Schwarzschild()
    vertices = _vertices(metric, 8, seed=3)
    rng = np.random.default_rng(4)
    r_y, phi_y = rng.uniform(14.0, 20.0, 8), rng.uniform(0.0, 1.0, 8)
    found = _solve(metric, vertices, r_y, phi_y)
    assert found.converged.all(), found.iterations
    assert found.iterations.max() <= 8
    np.testing.assert_allclose(found.x_up[:, 1], r_y, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (found.x_up[:, 3] - phi_y))), 0.0, rtol=0, atol=1e-9
    )
    x_new, p_new = _launch(metric, vertices, found.w)
    # p_r of the same sign at both ends: r monotonic along the ray, no periapsis between
    assert np.all(np.sign(p_new[:, 1]) == np.sign(found.p_down[:, 1]))
    energy = -p_new[:, 0]
    angular = np.sqrt(p_new[:, 2] ** 2 + p_new[:, 3] ** 2 / np.sin(x_new[:, 2]) ** 2)
    b = angular / energy
    x_world = np.asarray(world_position(metric, jnp.asarray(x_new)))
    y_world = np.stack([r_y * np.cos(phi_y), r_y * np.sin(phi_y), np.zeros(8)], axis=-1)
    swept = np.arccos(
        np.sum(x_world * y_world, axis=1)
        / np.linalg.norm(x_world, axis=1)
        / np.linalg.norm(y_world, axis=1)
    )
    expected = [_swept_angle(b[i], 1.0 / x_new[i, 1], 1.0 / r_y[i]) for i in range(8)]
    np.testing.assert_allclose(swept, expected, rtol=0, atol=1e-8)
    # and the bending is real: the connections are not the straight lines
    line = padded_call(lambda *a: straight_line_guess(metric, *a), x_new, vertices[1], r_y, phi_y)
    assert np.linalg.norm(np.cross(line, found.w), axis=1).min() > 1e-3


class _Annulus:
    """A stand-in disk with the two methods the sampler reads."""

    outer_radius = 20.0

    def inner_edge(self):
        return 6.0


def test_disk_sampler_density_integrates_to_the_annulus():
    """E[1 / p(r, phi)] over the sampler's points is the (r, phi) coordinate area of the
    annulus, 2 pi (r_out - r_in) (the density is per dr dphi), within 4 standard errors; and
    the density is 0 off the disk."""
    disk = _Annulus()
    u = np.random.default_rng(5).random((200_000, 2))
    r, phi, p = sample_disk(disk, u)
    np.testing.assert_allclose(p, disk_density(disk, r), rtol=1e-14)
    inverse = 1.0 / p
    sigma = inverse.std() / math.sqrt(inverse.size)
    assert abs(inverse.mean() - 2 * math.pi * 14.0) < 4 * sigma
    assert np.all(disk_density(disk, np.array([5.9, 20.1, np.nan])) == 0.0)
    assert np.all((phi >= 0) & (phi < 2 * math.pi))


def test_power_heuristic_and_support_rule():
    """The two strategies' power-heuristic weights sum to 1 wherever either density is
    positive (Veach 1997 eq. 9.13) and are 0 where both vanish; the support keeps disk points
    on the vertex's side of its tangent plane whose straight segment clears the hole."""
    a = np.array([0.0, 1.0, 2.0, 0.0, 1e-300])
    b = np.array([0.0, 0.0, 3.0, 5.0, 1e-300])
    total = power_heuristic(a, b) + power_heuristic(b, a)
    np.testing.assert_allclose(total, [0.0, 1.0, 1.0, 1.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(power_heuristic(a, b)[2], 4.0 / 13.0, rtol=1e-15)
    vertex = np.array([[10.0, 0.0, 3.0]] * 3)
    down = np.array([[0.0, 0.0, -1.0]] * 3)
    r = np.array([12.0, 10.0, 10.0])
    phi = np.array([0.0, math.pi, 0.0])
    # below the vertex: in; behind the hole (segment through the origin): out; the normal
    # turned away: out
    sides = down * np.array([[1.0], [1.0], [-1.0]])
    np.testing.assert_array_equal(in_support(vertex, sides, r, phi), [True, False, False])


def test_jacobian_of_the_hit_is_the_finite_difference_of_traced_hits():
    """J = d(r, phi)_hit / d(a, b) from the deviation vectors (slid onto the plane) equals the
    central difference of two traced rays +-1e-5 rad apart in each launch angle, to 1e-6
    relative (the difference's truncation error ~ (1e-5)^2, its rounding ~ 1e-11 / 1e-5, far
    below): the density p_nee = p(y) |det J| that NEE and the MIS weights use rests on it."""
    metric = metrics.Schwarzschild()
    vertices = _vertices(metric, 6, seed=8)
    rng = np.random.default_rng(9)
    r_y, phi_y = rng.uniform(6.0, 20.0, 6), rng.uniform(-1.0, 2.0, 6)
    found = _solve(metric, vertices, r_y, phi_y)
    assert found.converged.all()
    _, _, _, t_1, t_2 = padded_call(lambda *a: launch_beams(metric, *a), *vertices, found.w)
    eps = 1e-5
    stops = connection_stops(Stops(r_escape=1e4))
    for k, tangent in enumerate((t_1, t_2)):
        plus, minus = (
            trace_launch(metric, *vertices, found.w + sign * eps * tangent, stops, SETTINGS, "jax")
            for sign in (1.0, -1.0)
        )
        difference = np.stack(
            [
                plus.x_up[:, 1] - minus.x_up[:, 1],
                np.angle(np.exp(1j * (plus.x_up[:, 3] - minus.x_up[:, 3]))),
            ],
            axis=-1,
        ) / (2 * eps)
        np.testing.assert_allclose(
            difference, found.jacobian[:, :, k], rtol=0, atol=1e-6 * np.abs(found.jacobian).max()
        )
