"""Tests of the batched adaptive integrator: tableaus, convergence order, error control,
per-ray independence under batching and refill, events, statuses, and a Schwarzschild
deflection smoke test against Darwin's exact formula.

Functions passed to the integrator are module-level objects so that repeated calls reuse the
compiled code (jit caches on their identity); compile time dominates this file's run time.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate
import scipy.special

from geodesic.ode import IntegratorSettings, integrate, trace_batched
from geodesic.ode._events import Event
from geodesic.ode._rk_tableaus import DOP853, DOPRI5
from geodesic.ode._settings import RUNNING
from geodesic.ode._status import Status

# --- test problems (batched, autonomous) ---------------------------------------------------


def oscillator(y, args):
    """x'' = -x; y = (x, v)."""
    return jnp.stack([y[:, 1], -y[:, 0]], axis=-1)


def kepler(y, args):
    """Kepler problem with GM = 1; y = (x, y, vx, vy)."""
    r2 = y[:, 0] ** 2 + y[:, 1] ** 2
    r3 = r2 * jnp.sqrt(r2)  # not r2**1.5: XLA's vectorised pow differs from its scalar pow by ulps
    return jnp.stack([y[:, 2], y[:, 3], -y[:, 0] / r3, -y[:, 1] / r3], axis=-1)


def ball(y, args):
    """Ball thrown up under unit gravity, y'' = -1; y = (height, velocity)."""
    return jnp.stack([y[:, 1], -jnp.ones_like(y[:, 0])], axis=-1)


def guarded_line(y, args):
    """x' = 1 while x <= c, NaN beyond (a ray that produces NaN); y = (x, c)."""
    dx = jnp.where(y[:, 0] > y[:, 1], jnp.nan, 1.0)
    return jnp.stack([dx, jnp.zeros_like(dx)], axis=-1)


def height(y, args):
    return y[:, 0]


def height_minus_half(y, args):
    return y[:, 0] - 0.5


def kepler_radius_minus(y, args):
    return jnp.hypot(y[:, 0], y[:, 1]) - 0.35


def kepler_y(y, args):
    return y[:, 1]


def kepler_at_apocentre(e):
    """State at apocentre of the orbit with a = 1, GM = 1 and eccentricity e (period 2 pi)."""
    e = np.asarray(e, np.float64)
    zero = np.zeros_like(e)
    return np.stack([1 + e, zero, zero, np.sqrt((1 - e) / (1 + e))], axis=-1)


def kepler_at_pericentre(e):
    e = np.asarray(e, np.float64)
    zero = np.zeros_like(e)
    return np.stack([1 - e, zero, zero, np.sqrt((1 + e) / (1 - e))], axis=-1)


# --- tableaus: order conditions --------------------------------------------------------------


def _order_conditions(a, b, c, order):
    """Residuals of the Runge-Kutta order conditions for the 'tall' and 'bushy' trees up to
    ``order`` plus all trees of order <= 4 (Hairer, Norsett & Wanner, sect. II.2)."""
    a, b, c = np.asarray(a), np.asarray(b), np.asarray(c)
    res = [b.sum() - 1.0, np.abs(a.sum(axis=1) - c).max()]
    for k in range(1, order):  # bushy trees: b . c^k = 1/(k+1)
        res.append(b @ c**k - 1.0 / (k + 1))
    for k in range(1, order - 1):  # b . A c^k = 1/((k+1)(k+2))
        res.append(b @ (a @ c**k) - 1.0 / ((k + 1) * (k + 2)))
    res.append(b @ (c * (a @ c)) - 1.0 / 8)  # order-4 trees
    res.append(b @ (a @ (a @ c)) - 1.0 / 24)
    return np.abs(np.asarray(res))


@pytest.mark.parametrize("tab", [DOPRI5, DOP853], ids=lambda t: t.name)
def test_tableau_order_conditions(tab):
    # the coefficients are decimal transcriptions: 1e-14 is float64 rounding of ~15 digits
    assert _order_conditions(tab.a, tab.b, tab.c, tab.order).max() < 1e-14
    # FSAL: the last stage is evaluated at y_new
    np.testing.assert_array_equal(np.asarray(tab.a[-1]), np.asarray(tab.b))


def test_dopri5_embedded_and_dense_order():
    a, b, c = np.asarray(DOPRI5.a), np.asarray(DOPRI5.b), np.asarray(DOPRI5.c)
    b_hat = b - np.asarray(DOPRI5.error_weights)
    # the embedded solution is of order 4 (all 8 conditions up to order 4 included)
    assert _order_conditions(a, b_hat, c, 4).max() < 1e-14
    assert abs(b_hat @ c**4 - 1 / 5) > 1e-4  # ... and not of order 5, or it estimates nothing
    p = np.asarray(DOPRI5.dense_weights)
    for theta in (0.25, 0.6, 1.0):
        bt = p @ theta ** np.arange(1, 5)  # b_i(theta)
        # continuous extension of order 4: sum b_i(theta) Phi_i = theta^rho(t) / gamma(t)
        checks = [
            bt.sum() - theta,
            bt @ c - theta**2 / 2,
            bt @ c**2 - theta**3 / 3,
            bt @ (a @ c) - theta**3 / 6,
            bt @ c**3 - theta**4 / 4,
            bt @ (c * (a @ c)) - theta**4 / 8,
            bt @ (a @ c**2) - theta**4 / 12,
            bt @ (a @ (a @ c)) - theta**4 / 24,
        ]
        assert np.abs(checks).max() < 1e-14
    np.testing.assert_allclose(p.sum(axis=1), b, atol=1e-15)  # theta = 1 gives y_new


# --- convergence order ---------------------------------------------------------------------

_FIXED = {
    m: IntegratorSettings(method=m, adaptive=False, max_steps=10_000) for m in ("dopri5", "dop853")
}


def _slope(rhs, y0, y_exact, t_end, method, n_steps):
    errors = []
    for n in n_steps:
        res = integrate(rhs, jnp.asarray(y0), t_end, _FIXED[method], h0=t_end / n)
        assert int(res.n_accepted[0]) == n
        errors.append(np.abs(np.asarray(res.y) - y_exact).max())
    return np.polyfit(np.log(n_steps), np.log(errors), 1)[0]


@pytest.mark.parametrize(
    "method, n_steps, expected, tol",
    [
        # ranges chosen above round-off (smallest error ~1e-13) and in the asymptotic regime
        ("dopri5", [100, 141, 200, 283, 400], 5.0, 0.5),
        ("dop853", [100, 141, 200, 283], 8.0, 1.0),
    ],
)
def test_convergence_order_kepler(method, n_steps, expected, tol):
    # one period of the e = 0.5 Kepler orbit returns exactly to the initial state
    y0 = kepler_at_pericentre([0.5])
    slope = -_slope(kepler, y0, y0, 2 * np.pi, method, n_steps)
    assert abs(slope - expected) < tol, slope


@pytest.mark.parametrize(
    "method, n_steps, expected, tol",
    [("dopri5", [10, 14, 20, 28, 40], 5.0, 0.5), ("dop853", [6, 8, 11, 16], 8.0, 1.0)],
)
def test_convergence_order_oscillator(method, n_steps, expected, tol):
    t_end = 2.0  # x = cos t, v = -sin t
    y0 = np.array([[1.0, 0.0]])
    exact = np.array([[math.cos(t_end), -math.sin(t_end)]])
    slope = -_slope(oscillator, y0, exact, t_end, method, n_steps)
    assert abs(slope - expected) < tol, slope


# --- adaptive error control ----------------------------------------------------------------


def test_adaptive_kepler_reaches_tolerance():
    e = 0.5
    y0 = kepler_at_pericentre([e])
    errors = []
    for rtol in (1e-8, 1e-10, 1e-12):
        res = integrate(
            kepler, jnp.asarray(y0), 2 * np.pi, IntegratorSettings(rtol=rtol, atol=1e-2 * rtol)
        )
        assert int(res.status[0]) == Status.MAX_STEPS  # the default status at the end of the span
        assert float(res.t[0]) == 2 * np.pi
        y = np.asarray(res.y)[0]
        err = np.abs(y - y0[0]).max()
        energy = 0.5 * (y[2] ** 2 + y[3] ** 2) - 1 / math.hypot(y[0], y[1])
        ang_mom = y[0] * y[3] - y[1] * y[2]
        # global error over ~100-600 steps: within 1000 rtol (measured: ~60 rtol)
        assert err < 1e3 * rtol
        # E = -1/2a = -1/2 and L = sqrt(a(1 - e^2)): drift within 100 rtol (measured ~0.5-5 rtol)
        assert abs(energy + 0.5) < 1e2 * rtol
        assert abs(ang_mom - math.sqrt(1 - e * e)) < 1e2 * rtol
        errors.append(err)
    # tolerance proportionality: the error follows rtol (log-log slope ~1, measured 1.07)
    slope = np.polyfit(np.log([1e-8, 1e-10, 1e-12]), np.log(errors), 1)[0]
    assert 0.8 < slope < 1.3, slope


# --- per-ray independence, batching, refill ----------------------------------------------------

_INDEP_EVENTS = (
    Event(kepler_radius_minus, direction=-1, status=Status.HORIZON),
    Event(kepler_y, direction=0, terminal=False, name="y=0"),
)
_INDEP_SETTINGS = IntegratorSettings(rtol=1e-9, atol=1e-11, max_steps=400)


def test_ray_result_independent_of_batch_slots_and_chunks():
    # 24 very different rays: circular to e = 0.9 orbits; those with e > 0.65 plunge below
    # r = 0.35 (terminal), all count their y = 0 crossings, spans differ, some run out of steps
    # (max_steps = 400). 24 rays on 16 slots forces refills.
    rng = np.random.default_rng(7)
    ecc = rng.permutation(np.linspace(0.0, 0.9, 24))
    t_end = rng.uniform(1.0, 60.0, 24)
    y0 = kepler_at_apocentre(ecc)
    kw = dict(events=_INDEP_EVENTS)
    fields = (
        "y",
        "t",
        "h",
        "status",
        "event_index",
        "n_accepted",
        "n_rejected",
        "event_count",
        "event_t",
        "event_y",
    )
    reference = trace_batched(kepler, y0, t_end, _INDEP_SETTINGS, slots=16, chunk=5, **kw)
    statuses = set(reference.status.tolist())
    assert statuses == {Status.HORIZON, Status.MAX_STEPS}, statuses
    assert np.any(reference.n_accepted + reference.n_rejected == 400)
    assert np.any(reference.event_count[:, 1] >= 2)
    # other neighbours, other slots, other chunk size, refills in another order: bitwise equal
    # (a ray's arithmetic is elementwise and its own, and the batch is padded to full vector
    # blocks, BATCH_MULTIPLE, so neither its neighbours, its slot nor the chunking matter)
    perm = rng.permutation(24)
    permuted = trace_batched(
        kepler, y0[perm], t_end[perm], _INDEP_SETTINGS, slots=16, chunk=37, **kw
    )
    permuted = jax.tree_util.tree_map(lambda a: a[np.argsort(perm)], permuted)
    for field in fields:
        np.testing.assert_array_equal(
            getattr(permuted, field), getattr(reference, field), err_msg=field
        )
    for i in (0, 5, 11, 23):  # a ray alone
        alone = jax.device_get(
            integrate(kepler, jnp.asarray(y0[i : i + 1]), t_end[i], _INDEP_SETTINGS, **kw)
        )
        for field in fields:
            np.testing.assert_array_equal(
                getattr(alone, field)[0], getattr(reference, field)[i], err_msg=field
            )
    # another working-batch size (32): XLA may emit other instruction sequences, the stages
    # differ by ulps and the error estimate (a difference of O(1) stage values) by ~1e-7
    # relative, so the step sequence is another valid one: outcomes and step counts agree,
    # event stops agree to the integration accuracy (rtol 1e-9; measured <1e-8), while rays
    # cut by max_steps stop at slightly different t (not compared)
    wide = jax.device_get(integrate(kepler, jnp.asarray(y0), t_end, _INDEP_SETTINGS, **kw))
    for field in ("status", "event_index", "n_accepted", "event_count"):
        np.testing.assert_array_equal(
            getattr(wide, field), getattr(reference, field), err_msg=field
        )
    stopped = reference.status == Status.HORIZON
    np.testing.assert_allclose(wide.t[stopped], reference.t[stopped], rtol=1e-7)
    np.testing.assert_allclose(wide.y[stopped], reference.y[stopped], rtol=0, atol=1e-7)


def test_tail_shrinking_keeps_every_result_bitwise(monkeypatch):
    # 300 rays on 256 slots: once no ray waits and at most 64 run, the batch moves to 64
    # slots (geodesic.ode._scheduler.TAIL_SHRINK). Which rays are in that tail, and when, depends
    # on the others; every result must still be bitwise what 16 slots (never shrunk) give.
    import geodesic.ode._scheduler as scheduler_module

    shrinks = []
    original = scheduler_module._shrink_batch
    monkeypatch.setattr(
        scheduler_module,
        "_shrink_batch",
        lambda *a, **k: shrinks.append(k["n_slots"]) or original(*a, **k),
    )
    rng = np.random.default_rng(3)
    ecc = rng.permutation(np.linspace(0.0, 0.9, 300))
    t_end = rng.uniform(1.0, 60.0, 300)
    y0 = kepler_at_apocentre(ecc)
    kw = dict(events=_INDEP_EVENTS)
    shrunk = trace_batched(kepler, y0, t_end, _INDEP_SETTINGS, slots=256, chunk=5, **kw)
    assert shrinks == [64]
    never = trace_batched(kepler, y0, t_end, _INDEP_SETTINGS, slots=16, chunk=7, **kw)
    for field in (
        "y",
        "t",
        "h",
        "status",
        "event_index",
        "n_accepted",
        "n_rejected",
        "event_count",
        "event_t",
        "event_y",
    ):
        np.testing.assert_array_equal(getattr(shrunk, field), getattr(never, field), err_msg=field)


# --- events ------------------------------------------------------------------------------------

_FALL = Event(height, direction=-1, status=Status.DISK)
_RISE = Event(height, direction=+1, status=Status.SURFACE)
_ANY = Event(height, direction=0, status=Status.SKY)
_HALF_FALL = Event(height_minus_half, direction=-1, status=Status.HORIZON)


@pytest.mark.parametrize("method", ["dopri5", "dop853"])
def test_event_ball_landing(method):
    # y(t) = y0 + v0 t - t^2/2 lands at t* = v0 + sqrt(v0^2 + 2 y0) with speed -sqrt(v0^2 + 2 y0)
    y0 = np.array([[0.0, 1.0], [0.5, 2.0], [3.0, -0.5]])
    res = integrate(
        ball, jnp.asarray(y0), 100.0, IntegratorSettings(method=method), events=(_FALL,)
    )
    speed = np.sqrt(y0[:, 1] ** 2 + 2 * y0[:, 0])
    np.testing.assert_array_equal(np.asarray(res.status), Status.DISK)
    np.testing.assert_array_equal(np.asarray(res.event_index), 0)
    # 1e-10 as required; root search to 1e-12 of a step of size <~ 10
    np.testing.assert_allclose(np.asarray(res.t), y0[:, 1] + speed, rtol=0, atol=1e-10)
    np.testing.assert_allclose(np.asarray(res.y)[:, 0], 0.0, atol=1e-10)
    np.testing.assert_allclose(np.asarray(res.y)[:, 1], -speed, rtol=0, atol=1e-10)
    assert np.all(np.asarray(res.y)[:, 0] <= 0)  # the far side of the surface, never the overshoot
    assert np.all(np.asarray(res.y)[:, 0] > -1e-10)


def test_event_direction_filter():
    # from height -1 with v0 = 2: up through 0 at t1 = 2 - sqrt(2), down at t2 = 2 + sqrt(2);
    # the three directions watched at once as non-terminal events record their first crossing
    t1, t2 = 2 - math.sqrt(2), 2 + math.sqrt(2)
    events = tuple(dataclasses.replace(ev, terminal=False) for ev in (_RISE, _FALL, _ANY))
    res = integrate(
        ball, jnp.asarray([[-1.0, 2.0]]), 6.0, IntegratorSettings(max_step=0.5), events=events
    )
    np.testing.assert_array_equal(np.asarray(res.event_count[0]), [1, 1, 2])
    # 1e-10: the solution is quadratic, so the dense output is exact; 1e-12 root tolerance
    np.testing.assert_allclose(np.asarray(res.event_t[0]), [t1, t2, t1], rtol=0, atol=1e-10)


def test_earliest_of_two_events_wins():
    # falling from 1 (v0 = 0): y = 0.5 at t = 1, y = 0 at t = sqrt(2); the exact quadratic lets
    # the first step (h0 = 10) be accepted with both crossings inside it; the earlier event is
    # listed second, so the winner is not simply the first one in the tuple
    res = integrate(
        ball,
        jnp.asarray([[1.0, 0.0]]),
        100.0,
        IntegratorSettings(),
        events=(_FALL, _HALF_FALL),
        h0=10.0,
    )
    assert int(res.n_accepted[0]) == 1
    assert int(res.event_index[0]) == 1
    assert int(res.status[0]) == Status.HORIZON
    assert abs(float(res.t[0]) - 1.0) < 1e-10
    np.testing.assert_allclose(np.asarray(res.y[0]), [0.5, -1.0], atol=1e-10)
    # the later crossing never happened: not counted
    np.testing.assert_array_equal(np.asarray(res.event_count[0]), [0, 1])


def test_nonterminal_event_counts_and_records_first_crossing():
    # x = cos t crosses 0 at pi/2 + k pi: 10 times in [0, 10 pi]
    event = Event(height, direction=0, terminal=False)
    res = integrate(
        oscillator,
        jnp.asarray([[1.0, 0.0]]),
        10 * np.pi,
        IntegratorSettings(rtol=1e-11, atol=1e-13),
        events=(event,),
    )
    assert int(res.status[0]) == Status.MAX_STEPS  # reached the end of the span
    assert int(res.event_count[0, 0]) == 10
    assert int(res.event_index[0]) == -1
    # 1e-9: the global error of x near t = pi/2 at rtol 1e-11 is ~1e-11, and |x'| = 1 there
    assert abs(float(res.event_t[0, 0]) - np.pi / 2) < 1e-9
    np.testing.assert_allclose(np.asarray(res.event_y[0, 0]), [0.0, -1.0], atol=1e-9)


def test_nan_ray_fails_without_affecting_others():
    # ray 0 produces NaN beyond x = 1; ray 1 never does (x reaches 5 < 100)
    y0 = np.array([[0.0, 1.0], [0.0, 100.0]])
    both = integrate(guarded_line, jnp.asarray(y0), 5.0)
    alone = integrate(guarded_line, jnp.asarray(y0[1:]), 5.0)
    assert int(both.status[0]) == Status.FAILED
    assert np.all(np.isfinite(np.asarray(both.y[0])))  # last finite state, never NaN
    assert 0.99 < float(both.y[0, 0]) <= 1.0  # it got as close to the wall as it could
    assert int(both.status[1]) == Status.MAX_STEPS  # end of span
    np.testing.assert_allclose(float(both.y[1, 0]), 5.0, rtol=1e-14)
    for field in ("y", "t", "n_accepted", "n_rejected"):
        np.testing.assert_array_equal(
            np.asarray(getattr(both, field))[1], np.asarray(getattr(alone, field))[0]
        )
    # a non-finite initial state fails at once
    bad = integrate(guarded_line, jnp.asarray([[np.nan, 1.0]]), 5.0)
    assert int(bad.status[0]) == Status.FAILED and int(bad.n_accepted[0]) == 0


def test_max_steps_gives_max_steps_status():
    settings = IntegratorSettings(max_steps=10, t_end_status=Status.SKY)
    res = integrate(oscillator, jnp.asarray([[1.0, 0.0]]), 1e3, settings)
    assert int(res.status[0]) == Status.MAX_STEPS
    assert int(res.n_accepted[0]) + int(res.n_rejected[0]) == 10
    assert float(res.t[0]) < 1e3
    # the t_end status is configurable and distinct from running out of steps
    short = integrate(oscillator, jnp.asarray([[1.0, 0.0]]), 0.1, settings)
    assert int(short.status[0]) == Status.SKY and float(short.t[0]) == 0.1
    assert RUNNING not in (int(res.status[0]), int(short.status[0]))


def test_backward_integration():
    # integrating x'' = -x from t = 0 to -2 gives x = cos(-2), v = -sin(-2)
    res = integrate(
        oscillator, jnp.asarray([[1.0, 0.0]]), -2.0, IntegratorSettings(rtol=1e-12, atol=1e-14)
    )
    assert float(res.t[0]) == -2.0
    # 1e-10: ~30 steps at rtol 1e-12
    np.testing.assert_allclose(np.asarray(res.y[0]), [math.cos(2.0), math.sin(2.0)], atol=1e-10)


# --- geodesic smoke test: Schwarzschild deflection -----------------------------------------------


def _schwarzschild_h(y):
    """H = 1/2 g^{mu nu} p_mu p_nu in the equatorial plane, y = (t, r, phi, p_t, p_r, p_phi)."""
    r = y[..., 1]
    f = 1.0 - 2.0 / r
    return 0.5 * (-(y[..., 3] ** 2) / f + f * y[..., 4] ** 2 + y[..., 5] ** 2 / r**2)


_grad_h = jax.grad(lambda y: jnp.sum(_schwarzschild_h(y)))


def schwarzschild_rhs(y, args):
    """Hamilton's equations dx/dl = dH/dp, dp/dl = -dH/dx (autodiff; rays are independent,
    so the gradient of the batch sum is the per-ray gradient)."""
    g = _grad_h(y)
    return jnp.concatenate([g[:, 3:], -g[:, :3]], axis=-1)


def schwarzschild_hamiltonian(y, args):
    return _schwarzschild_h(y)


_R_FAR = 1e4


def escaped(y, args):
    return y[:, 1] - _R_FAR


def _darwin(periastron):
    """Darwin's exact deflection (Darwin 1959, in Luminet 1979 notation)."""
    p = periastron
    q = np.sqrt((p - 2) * (p + 6))
    m = (q - p + 6) / (2 * q)
    zeta = np.arcsin(np.sqrt((q - p + 2) / (q - p + 6)))
    return 4 * np.sqrt(p / q) * (scipy.special.ellipk(m) - scipy.special.ellipkinc(zeta, m)) - np.pi


def test_schwarzschild_deflection_darwin():
    periastron = np.array([4.0, 6.0, 10.0, 100.0])
    published = np.array([2.184100188, 1.014875432, 0.500235657, 0.040795613])  # Darwin 1959
    b = np.sqrt(periastron**3 / (periastron - 2))
    # start at r = R_FAR moving in, with p_t = -1, p_phi = b and p_r from H = 0; stop at R_FAR
    f = 1 - 2 / _R_FAR
    p_r = -np.sqrt((1 / f - b**2 / _R_FAR**2) / f)
    y0 = np.stack([0 * b, np.full_like(b, _R_FAR), 0 * b, -np.ones_like(b), p_r, b], axis=-1)
    escape = Event(escaped, direction=+1, status=Status.SKY)
    res = integrate(
        schwarzschild_rhs,
        jnp.asarray(y0),
        1e7,
        IntegratorSettings(rtol=1e-12, atol=1e-14),
        events=(escape,),
        diagnostic=schwarzschild_hamiltonian,
    )
    np.testing.assert_array_equal(np.asarray(res.status), Status.SKY)
    assert np.asarray(res.diag_max).max() < 1e-11  # null constraint kept (measured 2e-12)
    # bending beyond R_FAR on both legs: 2 int_0^{1/R} b du / sqrt(1 - b^2 u^2 (1 - 2u)), u = 1/r
    # (quadrature to 1e-12 relative; ~b/R = 1e-2 at b = 101, so no first-order estimate)
    tail = np.array(
        [
            scipy.integrate.quad(
                lambda u, bb=bb: bb / np.sqrt(1 - bb**2 * u**2 * (1 - 2 * u)),
                0,
                1 / _R_FAR,
                epsabs=0,
                epsrel=1e-12,
            )[0]
            for bb in b
        ]
    )
    deflection = np.asarray(res.y)[:, 2] + 2 * tail - np.pi
    # 1e-8 relative to the exact formula (measured: <= 6e-10)
    np.testing.assert_allclose(deflection, _darwin(periastron), rtol=1e-8)
    # and to the published table, which is rounded to 1e-9 absolute
    np.testing.assert_allclose(deflection, published, rtol=0, atol=1.5e-9)


def test_unlocated_event_stops_at_the_end_of_the_crossing_step():
    # the ball landing with fixed steps h = 0.3 and locate=False: the ray stops at the end of
    # the first step past the surface (t = 7 h = 2.1 for the landing at t* = 2), not at t*;
    # the same event with locate=True finds t*
    unlocated = dataclasses.replace(_FALL, locate=False)
    y0 = jnp.asarray([[0.0, 1.0]])  # y = t - t^2 / 2 lands at t* = 2
    settings = IntegratorSettings(adaptive=False)
    res = integrate(ball, y0, 100.0, settings, events=(unlocated,), h0=0.3)
    t_star = 1.0 + math.sqrt(1.0)
    steps = math.ceil(t_star / 0.3)
    assert int(res.status[0]) == Status.DISK
    assert int(res.n_accepted[0]) == steps
    # the dense output is exact for this quadratic, so the step end is y(steps h) to 1e-12
    t_end = steps * 0.3
    assert abs(float(res.t[0]) - t_end) < 1e-12
    np.testing.assert_allclose(
        np.asarray(res.y[0]), [t_end - t_end**2 / 2, 1.0 - t_end], atol=1e-12
    )
    assert float(res.y[0, 0]) < 0  # past the surface by up to one step
    located = integrate(ball, y0, 100.0, settings, events=(_FALL,), h0=0.3)
    assert abs(float(located.t[0]) - t_star) < 1e-10
