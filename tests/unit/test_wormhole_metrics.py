"""Dneg / Ellis / thin-shell wormhole metrics (metrics._wormhole): shape functions against
JVFT15 (5a-c, 7) and closed forms, closed-form g^-1 and Hamilton's equations against the
AbstractMetric autodiff defaults, conserved quantities along integrated A.7 rays, and the exact
hemisphere split for a camera inside the cylinder (docs/theory/wormholes.md). rho = 1.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from geodesic.ode import IntegratorSettings, integrate
from geodesic.ode._events import Event
from metrics import AbstractMetric
from metrics._wormhole import LENSING_WIDTH_PER_MASS, DnegWormhole, EllisWormhole

FILM = DnegWormhole.from_lensing_width(1.0, 0.005, 0.05)
METRICS = {
    "dneg_film": FILM,
    "dneg_long": DnegWormhole.create(1.0, 1.0, 0.5),
    "ellis": EllisWormhole.create(1.0),
    "ellis_cylinder": EllisWormhole.create(1.0, 0.7),
}


def test_lensing_width_constant():
    # JVFT15 Eq. 7: W/M = (pi/2sqrt2) tan(pi/2sqrt2) - ln sec(pi/2sqrt2); the paper's 1.42953
    # is that value rounded to 6 digits, so they agree to its last digit (5e-6)
    c = math.pi / (2 * math.sqrt(2))
    assert abs(c * math.tan(c) + math.log(math.cos(c)) - LENSING_WIDTH_PER_MASS) < 5e-6
    # and W is r - rho where r' = 1/sqrt(2) (the 45-degree point of the embedding): exact to
    # the same rounding
    m = DnegWormhole.create(1.0, 0.3, 0.2)
    x = math.tan(c)
    l45 = 0.3 + x * math.pi * 0.2 / 2
    r, slope = m.radius_and_slope(np.float64(l45))
    assert abs(float(slope) - 1 / math.sqrt(2)) < 1e-14
    assert abs((float(r) - 1.0) - m.lensing_width) < 5e-6 * 0.2


@pytest.mark.parametrize("name", sorted(METRICS))
def test_slope_is_derivative_and_continuous(name):
    m = METRICS[name]
    a = float(m.half_length)
    l = jnp.array([-7.3, -a - 0.2, -a + 1e-3, 0.0, 0.4 * a, a + 1e-4, a + 2.5, 300.0])
    r, slope = m.radius_and_slope(l)
    _, dr = jax.jvp(lambda v: m.radius_and_slope(v)[0], (l,), (jnp.ones_like(l),))
    # autodiff of r is an independent derivative of the same formula: rounding only
    np.testing.assert_allclose(slope, dr, rtol=1e-12, atol=1e-14)
    # continuity of r and r' across the seams l = +-a (C^1): differences O(eps) and O(r'' eps)
    for seam in (-a, a):
        lo, hi = m.radius_and_slope(jnp.array([seam - 1e-9, seam + 1e-9]))
        assert abs(float(lo[1] - lo[0])) < 1e-8 and abs(float(hi[1] - hi[0])) < 1e-7
    # r is even, r' odd, r >= rho
    r_m, slope_m = m.radius_and_slope(-l)
    np.testing.assert_array_equal(r, r_m)
    np.testing.assert_array_equal(slope, -slope_m)
    assert np.all(np.asarray(r) >= 1.0)


def test_shape_closed_forms():
    # Dneg (5a) written out in plain math at the film camera l = 6.255; the reference r_c =
    # 7.04944107 (docs/theory/wormholes.md) used a rounded M, which moves r by ~4e-7
    film = DnegWormhole.create(1.0, 0.005, 0.0349766)
    x = 2 * (6.255 - 0.005) / (math.pi * 0.0349766)
    r_5a = 1 + 0.0349766 * (x * math.atan(x) - 0.5 * math.log(1 + x * x))
    assert abs(float(film.radius_and_slope(np.float64(6.255))[0]) - r_5a) < 1e-14
    assert abs(r_5a - 7.04944107) < 1e-6
    # far field r ~ (|l| - a) + rho - M - M ln x (JVFT15 5a, large x), error O(M / x^2)
    l = 1e4
    x = 2 * (l - 0.005) / (math.pi * film.lensing_mass)
    far = (l - 0.005) + 1 - film.lensing_mass * (1 + math.log(x))
    assert abs(float(film.radius_and_slope(np.float64(l))[0]) - far) < 1e-9
    # thin shell: r = rho + max(|l| - a, 0) exactly, r' = sgn(l) outside the cylinder
    thin = DnegWormhole.thin_shell(1.0, 1.0)
    l = np.array([-3.0, -0.5, 0.0, 0.9, 1.5, 2e4])
    r, slope = thin.radius_and_slope(l)
    np.testing.assert_allclose(r, 1 + np.maximum(np.abs(l) - 1, 0), rtol=1e-15)
    np.testing.assert_array_equal(slope, np.where(np.abs(l) > 1, np.sign(l), 0.0))
    # Ellis r = sqrt(rho^2 + l^2)
    r, slope = METRICS["ellis"].radius_and_slope(l)
    np.testing.assert_allclose(r, np.hypot(1, l), rtol=1e-15)
    np.testing.assert_allclose(slope, l / np.hypot(1, l), rtol=1e-15)


def test_validation_errors():
    with pytest.raises(ValueError):
        DnegWormhole.create(0.0, 0.1, 0.1)
    with pytest.raises(ValueError):
        DnegWormhole.create(1.0, -0.1, 0.1)
    with pytest.raises(ValueError):
        DnegWormhole.from_lensing_width(1.0, 0.1, -1.0)
    with pytest.raises(ValueError):
        EllisWormhole.create(float("nan"))
    assert abs(FILM.lensing_mass - 0.05 / 1.42953) < 1e-16


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    x = np.stack(
        [
            rng.normal(size=n),
            rng.uniform(-4, 4, n),
            rng.uniform(0.3, 2.8, n),
            rng.uniform(-3, 3, n),
        ],
        axis=-1,
    )
    p = rng.normal(size=(n, 4))
    return jnp.asarray(x), jnp.asarray(p)


@jax.jit
def _closed_and_default(metric, x, p):
    closed = (metric.g_uu(x), *metric.hamiltonian_rhs(x, p))
    default = (AbstractMetric.g_uu(metric, x), *AbstractMetric.hamiltonian_rhs(metric, x, p))
    return closed, default


@pytest.mark.parametrize("name", sorted(METRICS))
def test_closed_forms_match_autodiff_defaults(name):
    m = METRICS[name]
    x, p = _random_states(64, 1)
    closed, default = _closed_and_default(m, x, p)
    # matrix inverse and autodiff of H vs the written-out A.7: rounding-level agreement
    for c, d in zip(closed, default):
        np.testing.assert_allclose(c, d, rtol=1e-11, atol=1e-12)
    eye = np.asarray(m.g_dd(x)) @ np.asarray(closed[0])
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(4), eye.shape), atol=1e-13)
    side = np.asarray(m.side(x))
    np.testing.assert_array_equal(side, np.where(np.asarray(x[:, 1]) >= 0, 1, -1))


# ------------------------------------------------------------------ integrated A.7 rays
def _rhs(y, metric):
    dx, dp = metric.hamiltonian_rhs(y[:, :4], y[:, 4:])
    return jnp.concatenate([dx, dp], axis=-1)


def _hamiltonian(y, metric):
    return metric.hamiltonian(y[:, :4], y[:, 4:])


def _escape(y, metric):
    return jnp.abs(y[:, 1]) - 2e3


_ESCAPE = (Event(_escape, +1, 0, True, "escape"),)


def camera_rays(metric, l_c, directions):
    """JVFT15 (A.9) initial states (backward rays, p_t = -1) for sky directions N (n, 3)."""
    n = np.asarray(directions, np.float64)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    r_c = float(metric.radius_and_slope(np.float64(l_c))[0])
    k = len(n)
    x = np.stack([np.zeros(k), np.full(k, l_c), np.full(k, 0.5 * math.pi), np.zeros(k)], -1)
    # propagation n_prop = -N: n_l = -N_x, n_phi = -N_y, n_theta = +N_z (A.9b, c)
    p = np.stack([-np.ones(k), -n[:, 0], r_c * n[:, 2], -r_c * n[:, 1]], -1)
    return np.concatenate([x, p], -1)


def test_a7_rays_conserve_and_split_hemispheres():
    # camera on the throat of the long Dneg wormhole (inside the cylinder): each universe fills
    # one hemisphere exactly, side = sgn(N_l) (docs/theory/wormholes.md); H, b and B^2 are
    # conserved by A.7
    m = METRICS["dneg_long"]
    rng = np.random.default_rng(3)
    n = rng.normal(size=(32, 3))
    n[:, 2] *= 0.4  # keep the ray planes below ~60 deg inclination (A.7 is singular on the axis)
    n[:, 0] = np.where(np.abs(n[:, 0]) < 0.05, 0.05 * np.sign(n[:, 0] + 1e-3), n[:, 0])
    y0 = camera_rays(m, 0.3, n)
    settings = IntegratorSettings(method="dop853", rtol=1e-11, atol=1e-13)
    res = integrate(_rhs, y0, -1e6, settings, events=_ESCAPE, args=m, diagnostic=_hamiltonian)
    assert np.all(np.asarray(res.status) == 0)
    # backward ray ends on side sgn(l) = sgn(N_x): the look direction's l component
    np.testing.assert_array_equal(np.sign(np.asarray(res.y[:, 1])), np.sign(n[:, 0]))
    # H stays at 0: DOP853 at rtol 1e-11 keeps |H| ~ 1e-11 (bound: 1e-9)
    assert float(np.max(res.diag_max)) < 1e-9
    c0 = m.conserved(jnp.asarray(y0[:, :4]), jnp.asarray(y0[:, 4:]))
    c1 = m.conserved(res.y[:, :4], res.y[:, 4:])
    for key in ("E", "L_z"):
        np.testing.assert_allclose(c1[key], c0[key], rtol=0, atol=1e-14)
    # B^2 is conserved only up to the integration error (it is not a component of p)
    np.testing.assert_allclose(c1["B2"], c0["B2"], rtol=1e-8)
