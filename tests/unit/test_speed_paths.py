"""The speed paths of the integrator: weighted error norm and the on-device refill queue."""

import jax.numpy as jnp
import numpy as np

from geodesic.ode import IntegratorSettings, integrate, trace_batched
from geodesic.ode._scheduler import _step_chunk


def oscillator_with_quadrature(y, args):
    """x'' = -x, and q' = 50 cos(50 t) with t = y[3] (a fast quadrature nothing reads)."""
    return jnp.stack(
        [y[:, 1], -y[:, 0], 50.0 * jnp.cos(50.0 * y[:, 3]), jnp.ones_like(y[:, 3])], axis=-1
    )


def test_zero_weight_leaves_a_quadrature_out_of_step_control():
    # with q in the norm the steps resolve its 50x faster oscillation; with weight 0 they
    # follow x alone (several times fewer), and x still meets the tolerance against the
    # closed form cos(t) (rtol 1e-8 over 10 periods: global error below 1e-6)
    y0 = jnp.asarray([[1.0, 0.0, 0.0, 0.0]])
    t_end = 20 * np.pi
    all_in = integrate(oscillator_with_quadrature, y0, t_end, IntegratorSettings(rtol=1e-8))
    x_only = integrate(
        oscillator_with_quadrature,
        y0,
        t_end,
        IntegratorSettings(rtol=1e-8, error_weights=(1.0, 1.0, 0.0, 0.0)),
    )
    assert int(x_only.n_accepted[0]) * 4 < int(all_in.n_accepted[0])
    for res in (all_in, x_only):
        assert abs(float(res.y[0, 0]) - 1.0) < 1e-6
        assert abs(float(res.y[0, 1])) < 1e-6
    # unit weights are the plain rms norm (same steps)
    unit = integrate(
        oscillator_with_quadrature,
        y0,
        t_end,
        IntegratorSettings(rtol=1e-8, error_weights=(1.0,) * 4),
    )
    assert int(unit.n_accepted[0]) == int(all_in.n_accepted[0])


def decay(y, args):
    return -y * jnp.arange(1, 3, dtype=y.dtype)[None, :]


def test_queue_results_progress_and_one_program_per_size():
    # 40 rays on 16 slots with spans from 0.5 to 8: each result is the closed form e^{-k t}
    # (rtol 1e-9 per step; the global error grows to ~1.4e-8 relative over the 16 e-folds of
    # the longest span: 5e-8), progress counts up to 40, and a second call with 50
    # rays (same padded queue length, 64) reuses the compiled chunk program
    rng = np.random.default_rng(1)
    spans = rng.uniform(0.5, 8.0, 40)
    y0 = np.ones((40, 2))
    seen = []
    res = trace_batched(
        decay,
        y0,
        spans,
        IntegratorSettings(rtol=1e-9, atol=1e-14),
        slots=16,
        chunk=7,
        progress=lambda done, total: seen.append((done, total)),
    )
    expected = np.exp(-spans[:, None] * np.array([1.0, 2.0]))
    np.testing.assert_allclose(res.y, expected, rtol=5e-8)
    np.testing.assert_allclose(res.t, spans, rtol=1e-14)
    assert seen[-1] == (40, 40)
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    compiled = _step_chunk._cache_size()
    more = trace_batched(
        decay,
        np.ones((50, 2)),
        rng.uniform(0.5, 8.0, 50),
        IntegratorSettings(rtol=1e-9, atol=1e-14),
        slots=16,
        chunk=7,
    )
    assert _step_chunk._cache_size() == compiled
    assert more.y.shape == (50, 2)


def test_threads_give_bitwise_the_results_of_one_thread():
    # 40 Schwarzschild beams (sky and horizon) in 3 threads of >= 8 rays against one thread:
    # every field bitwise equal (parts share the compiled program; a ray's result does not
    # depend on its neighbours), and the progress callback reaches the total
    import metrics
    from geodesic import TraceSettings, trace
    from geodesic.rays._beams import observer_beams
    from geodesic.rays._stops import Stops

    metric = metrics.Schwarzschild()
    psi = np.radians(np.linspace(20.0, 40.0, 40))
    view = np.stack([-np.cos(psi), 0 * psi, np.sin(psi)], axis=-1)  # equatorial
    x = np.tile([0.0, 10.0, np.pi / 2, 0.0], (len(psi), 1))
    beams = observer_beams(metric, x, view, pixel_radius=1e-3)
    one = trace(metric, beams, Stops(r_escape=1e3), TraceSettings(slots=8))
    seen = []
    three = trace(
        metric,
        beams,
        Stops(r_escape=1e3),
        TraceSettings(slots=8, threads=3),
        progress=lambda done, total: seen.append((done, total)),
    )
    assert set(np.asarray(one.status).tolist()) == {0, 2}
    for name in (
        "status",
        "x_up",
        "p_down",
        "sky_theta",
        "sky_phi",
        "beam_major",
        "beam_minor",
        "magnification",
        "steps",
        "constraint",
    ):
        np.testing.assert_array_equal(
            np.asarray(getattr(three, name)), np.asarray(getattr(one, name)), err_msg=name
        )
    assert seen and seen[-1] == (40, 40)


def test_long_inputs_are_queued_in_parts_with_the_same_results(monkeypatch):
    # 40 rays with at most 16 queued at a time (3 parts): bitwise the one-queue results
    import geodesic.rays._trace as trace_module
    import metrics
    from geodesic.rays._beams import observer_beams
    from geodesic.rays._stops import Stops

    metric = metrics.Schwarzschild()
    psi = np.radians(np.linspace(20.0, 40.0, 40))
    view = np.stack([-np.cos(psi), 0 * psi, np.sin(psi)], axis=-1)
    x = np.tile([0.0, 10.0, np.pi / 2, 0.0], (len(psi), 1))
    beams = observer_beams(metric, x, view, pixel_radius=1e-3)
    settings = trace_module.TraceSettings(slots=8)
    one = trace_module.trace_jax(metric, beams, Stops(r_escape=1e3), settings)
    monkeypatch.setattr(trace_module, "QUEUE_RAYS", 16)
    parts = trace_module.trace_jax(metric, beams, Stops(r_escape=1e3), settings)
    for name in ("status", "x_up", "sky_theta", "beam_major", "steps"):
        np.testing.assert_array_equal(
            np.asarray(getattr(parts, name)), np.asarray(getattr(one, name)), err_msg=name
        )


def test_no_rays_gives_empty_results():
    # an empty queue returns empty arrays of the right shapes (it raised NameError before)
    res = trace_batched(decay, np.zeros((0, 2)), 1.0)
    assert res.y.shape == (0, 2) and res.status.shape == (0,)


def test_constants_carried_not_integrated_give_bitwise_the_same_beams():
    # The Mino flow's E, L, K (and their deviations) have zero derivative: carrying them
    # outside the stage arithmetic must change nothing, bitwise, for 48 Kerr beams of the
    # renderer's settings (sky, horizon and the capture boundary between them)
    import metrics
    from geodesic.rays._beams import observer_beams
    from geodesic.rays._null_rhs import flow_for
    from geodesic.rays._stops import Stops, build_events, trace_args

    metric = metrics.Kerr(spin=0.9)
    theta, phi = np.meshgrid(np.linspace(-0.25, 0.25, 8), np.linspace(-0.25, 0.25, 6))
    view = np.stack([-np.ones(theta.size), theta.ravel(), phi.ravel()], -1)
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    x = np.tile([0.0, 30.0, np.radians(80.0), 0.0], (len(view), 1))
    beams = observer_beams(metric, x, view, pixel_radius=1e-3)
    flow = flow_for(metric, "mino")
    y0 = flow.beam_state(
        metric, *(jnp.asarray(a) for a in (beams.x_up, beams.p_down, beams.dx_up, beams.dp_down))
    )
    stops = Stops(r_escape=1e3)
    kw = dict(
        events=build_events(stops, flow, False),
        args=trace_args(metric, stops, 0.5),
        diagnostic=flow.diagnostic,
        max_step_fn=flow.max_step,
        slots=16,
    )
    weights = flow.error_weights + (0.0,) * 2 * flow.size
    constants = flow.constant_components(True)
    assert constants == (6, 7, 8, 16, 17, 18, 26, 27, 28)
    integrated = trace_batched(
        flow.beam_rhs,
        y0,
        -1e12,
        IntegratorSettings(rtol=2e-8, atol=2e-10, error_weights=weights),
        **kw,
    )
    carried = trace_batched(
        flow.beam_rhs,
        y0,
        -1e12,
        IntegratorSettings(
            rtol=2e-8, atol=2e-10, error_weights=weights, constant_components=constants
        ),
        **kw,
    )
    assert set(np.unique(integrated.status).tolist()) == {0, 2}  # sky and horizon
    for field in (
        "y",
        "t",
        "h",
        "status",
        "n_accepted",
        "n_rejected",
        "diag_max",
        "event_count",
        "event_t",
        "event_y",
    ):
        np.testing.assert_array_equal(
            getattr(carried, field), getattr(integrated, field), err_msg=field
        )
