"""The step kernel: one adaptive Runge-Kutta step for every ray of a batch, with stop events.

The one-shot solve is :func:`geodesic.ode._solve.integrate`, the refill scheduler
:func:`geodesic.ode._scheduler.trace_batched`; their settings and results are in
:mod:`geodesic.ode._settings`.

The integrator solves autonomous systems dy/dt = rhs(y, args) for a batch of n independent
states y of shape (n, d) (n rays, d components; for geodesics t is the affine parameter, in M,
G = c = M = 1, and y holds x_up and p_down). Everything inside a chunk of steps is jax, float64
and jit-compiled; nothing returns to the host between steps.

Design choices, and why:

* **Per-ray step size and error control under one batch.** Every ray carries its own t, h,
  error history and status; one loop iteration attempts one step for every ray at once (the
  batch is the vector width). Rays near a horizon need steps 1e4 times smaller than rays far
  away; a shared h would make every ray pay for the hardest one, and a per-ray loop would
  lose vectorisation. The cost is that a rejected ray idles for an iteration while its
  neighbours advance, which is cheap.
* **Freezing by mask.** A finished ray (event, end of span, failure, out of steps) is not
  removed from the arrays inside a chunk (jax needs fixed shapes): an ``active`` mask makes
  every update of its state a no-op (``jnp.where``), so its result no longer changes and does
  not depend on what the other rays do, on the slot it sits in, or on the chunk size: bitwise
  so for a given working-batch size (padded to ``BATCH_MULTIPLE``); another batch size may
  compile to other instruction sequences, and the ulp differences then give another, equally
  valid, step sequence. The right-hand side is still evaluated on its frozen (finite) state,
  which is wasted work, not wrong work.
* **Component-major state.** Inside the loop every array has the ray axis last (y is (d, n)),
  so each component is a contiguous vector over the rays (see :class:`_State`).
* **FSAL and no recomputation.** The last stage of both tableaus is f(y_new), reused as the
  first stage of the next step: 6 right-hand-side evaluations per dopri5 step (12 for dop853).
  Events are evaluated once per step at y_new and kept for the next step's sign test; the
  root search (and dop853's 3 extra dense-output stages) runs under a ``lax.cond`` only when
  some ray of the batch crossed a level set during the step.

Step-size control (Hairer, Norsett & Wanner, *Solving ODEs I*, 2nd ed. 1993, sect. II.4):
error norm err = rms_i(e_i / (atol + rtol max(|y_i|, |y_new,i|))) with the embedded estimate e
(dop853: the blended 5th/3rd-order estimate of sect. II.10); the step is accepted if err <= 1.
PI controller (Gustafsson 1991, as in Hairer's dopri5.f): h_new = h safety err^-alpha
err_prev^beta, alpha = 1/(q + 1) - 0.75 beta, q the order of the error estimate, err_prev
the last accepted error (floored at 1e-4), the factor clipped to [min_factor, max_factor] and
to at most 1 right after a rejection; a rejected step shrinks by max(min_factor, safety
err^-alpha). The initial step, unless given, is Hairer's estimate (sect. II.4, "starting step
size"; two extra right-hand-side evaluations). The span's sign sets the direction (backward
ray tracing integrates to negative t).

Statuses (:class:`geodesic.ode._status.Status`): a terminal event sets its own code;
``Status.FAILED`` for a non-finite initial state, or step-size underflow: the step shrank to
``min_step`` or below the resolution of t, or ``max_rejects_in_row`` consecutive rejections
(what a step that keeps producing NaN/inf does: a rejected non-finite trial shrinks h by
``min_factor``, and the ray keeps its last finite state); ``Status.MAX_STEPS`` when
``max_steps`` attempts (accepted + rejected) are used up; ``settings.t_end_status`` (default
``Status.MAX_STEPS``) when the ray reaches ``t_span_max`` without a terminal event.
``RUNNING`` (-1) marks a ray still active.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ._events import crossed
from ._settings import RUNNING, IntegrationResult, IntegratorSettings
from ._status import Status


def _varying_rows(settings: IntegratorSettings, d: int):
    """Static indices of the integrated components (all but ``constant_components``)."""
    constant = set(settings.constant_components)
    if any(not 0 <= i < d for i in constant):
        raise ValueError(f"constant_components {sorted(constant)} out of range for {d} components")
    return np.asarray([i for i in range(d) if i not in constant], np.int64)


def _with_rows(varying, rows, full):
    """The (d, n) state with the ``rows`` components taken from ``varying`` (len(rows), n)
    and the others from ``full`` (d, n)."""
    if len(rows) == full.shape[0]:
        return varying
    position = {int(r): k for k, r in enumerate(rows)}
    return jnp.stack(
        [varying[position[i]] if i in position else full[i] for i in range(full.shape[0])], axis=0
    )


class _State(NamedTuple):
    """The working batch inside the compiled loop. Every array has the ray axis last
    (component-major: y is (d, n)), so each component is one contiguous vector over the rays:
    the stage arithmetic and the right-hand sides run as SIMD loops (the (n, d) layout of the
    API reads each component with stride d; measured 1.7x slower for the Kerr beam flow).
    :func:`_result` turns it back into the API's (n, ...) layout."""

    y: jax.Array  # (d, n)
    f: jax.Array  # (d_varying, n) rhs at y (FSAL), the integrated components only
    t: jax.Array  # (n,)
    t_end: jax.Array  # (n,)
    h: jax.Array  # (n,) signed
    err_prev: jax.Array  # (n,) last accepted error norm, floored at 1e-4
    rejects_in_row: jax.Array  # (n,) int32
    rejected_last: jax.Array  # (n,) bool
    active: jax.Array  # (n,) bool
    status: jax.Array  # (n,) int32
    event_index: jax.Array  # (n,) int32
    n_accepted: jax.Array  # (n,) int32
    n_rejected: jax.Array  # (n,) int32
    diag_max: jax.Array  # (n,)
    g: jax.Array  # (m, n) event functions at y
    event_count: jax.Array  # (m, n) int32
    event_t: jax.Array  # (m, n)
    event_y: jax.Array  # (m, d, n)


def _rms(v, weights=None, axis=-1):
    """Root mean square over the component axis ``axis`` (the last for (n, d) arrays, 0 for
    (d, n)), weighted by the static ``weights`` if given."""
    if weights is None:
        return jnp.sqrt(jnp.mean(v * v, axis=axis))
    return jnp.sqrt(_weighted_sum(v * v, weights, axis) / sum(weights))


def _weighted_sum(v, weights, axis=-1):
    """sum_i weights[i] v_i over the component axis ``axis`` (static weights; zero weights
    cost nothing)."""
    if weights is None:
        return jnp.sum(v, axis=axis)
    v = jnp.moveaxis(v, axis, 0)
    if len(weights) != v.shape[0]:
        raise ValueError(f"error_weights has {len(weights)} entries for {v.shape[0]} components")
    return sum(float(w) * v[i] for i, w in enumerate(weights) if w != 0.0)


def _col(mask_or_vec, like):
    """Reshape a per-ray (n,) array to broadcast against ``like`` of shape (n, ...)."""
    return jnp.reshape(mask_or_vec, mask_or_vec.shape + (1,) * (like.ndim - mask_or_vec.ndim))


def _lanes(per_ray, like):
    """Reshape a per-ray (n,) array to broadcast against ``like`` of shape (..., n)."""
    return jnp.reshape(per_ray, (1,) * (like.ndim - per_ray.ndim) + per_ray.shape)


def _select(mask, a, b):
    """Per-ray choice between ray-axis-last arrays a and b (mask (n,))."""
    return jnp.where(_lanes(mask, a), a, b)


def _lincomb(weights, ks):
    """sum_j weights[j] ks[j], skipping the zero coefficients (they are compile-time floats)."""
    acc = None
    for w, k in zip(weights, ks):
        if w != 0.0:
            acc = w * k if acc is None else acc + w * k
    return jnp.zeros_like(ks[0]) if acc is None else acc


def _eval_events(events, y, args):
    """The event functions (m, n) at states y (n, d)."""
    n = y.shape[0]
    if not events:
        return jnp.zeros((0, n), y.dtype)
    return jnp.stack([jnp.asarray(ev.fn(y, args), y.dtype) for ev in events], axis=0)


def _abs_diag(diagnostic, y, args):
    if diagnostic is None:
        return jnp.zeros(y.shape[:1], y.dtype)
    value = jnp.abs(jnp.asarray(diagnostic(y, args), y.dtype))
    return jnp.where(jnp.isfinite(value), value, jnp.inf)


def _initial_step(rhs, args, y0, f0, direction, tab, settings):
    """Hairer, Norsett & Wanner (1993) sect. II.4 starting step, per ray, magnitude only."""
    scale = settings.atol + settings.rtol * jnp.abs(y0)
    w = settings.error_weights
    d0 = _rms(y0 / scale, w)
    d1 = _rms(f0 / scale, w)
    h0 = jnp.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / jnp.where(d1 > 0, d1, 1.0))
    y1 = y0 + _col(direction * h0, y0) * f0
    f1 = rhs(y1, args)
    d2 = _rms((f1 - f0) / scale, w) / h0
    dmax = jnp.maximum(d1, d2)
    h1 = jnp.where(
        dmax <= 1e-15,
        jnp.maximum(1e-6, h0 * 1e-3),
        (0.01 / jnp.where(dmax > 0, dmax, 1.0)) ** (1.0 / (tab.error_order + 1)),
    )
    h = jnp.minimum(100.0 * h0, h1)
    return jnp.where(jnp.isfinite(h) & (h > 0), h, 1e-6)


def _init(rhs, args, y0, t_end, h0, settings, events, diagnostic):
    tab = settings.tableau
    y0 = jnp.asarray(y0, jnp.float64)
    n, d = y0.shape
    m = len(events)
    t_end = jnp.broadcast_to(jnp.asarray(t_end, y0.dtype), (n,))
    f0 = rhs(y0, args)
    direction = jnp.where(t_end < 0, -1.0, 1.0)
    if h0 is None:
        h_abs = _initial_step(rhs, args, y0, f0, direction, tab, settings)
    else:
        h_abs = jnp.abs(jnp.broadcast_to(jnp.asarray(h0, y0.dtype), (n,)))
    h_abs = jnp.minimum(h_abs, settings.max_step)
    finite = jnp.all(jnp.isfinite(y0), axis=-1) & jnp.all(jnp.isfinite(f0), axis=-1)
    empty_span = t_end == 0
    status = jnp.where(
        ~finite, int(Status.FAILED), jnp.where(empty_span, settings.t_end_status, RUNNING)
    ).astype(jnp.int32)
    zeros_i = jnp.zeros((n,), jnp.int32)
    return _State(
        y=y0.T,
        f=f0.T[_varying_rows(settings, d)],
        t=jnp.zeros((n,), y0.dtype),
        t_end=t_end,
        h=direction * h_abs,
        err_prev=jnp.full((n,), 1e-4, y0.dtype),
        rejects_in_row=zeros_i,
        rejected_last=jnp.zeros((n,), bool),
        active=finite & ~empty_span,
        status=status,
        event_index=jnp.full((n,), -1, jnp.int32),
        n_accepted=zeros_i,
        n_rejected=zeros_i,
        diag_max=_abs_diag(diagnostic, y0, args),
        g=_eval_events(events, y0, args),
        event_count=jnp.zeros((m, n), jnp.int32),
        event_t=jnp.full((m, n), jnp.nan, y0.dtype),
        event_y=jnp.full((m, d, n), jnp.nan, y0.dtype),
    )


def _dense_interpolant(tab, rhs, args, y, y_new, ks, h):
    """The step's continuous extension: a function theta (n, m) -> y(t + theta h), (n, m, d)."""
    hc = h[:, None]
    if tab.dense_kind == "polynomial":
        # y(theta) = y + sum_m Q_m theta^(m+1), Q_m = h sum_i P_im k_i (Hairer et al. II.6)
        q = [hc * _lincomb([row[mm] for row in tab.dense_weights], ks) for mm in range(4)]

        def interp(theta):
            th = theta[..., None]
            acc = q[3][:, None, :]
            for qm in (q[2], q[1], q[0]):
                acc = qm[:, None, :] + th * acc
            return y[:, None, :] + th * acc

        return interp
    # dop853: three extra stages, then the 7-term interpolant of dop853.f (contd8)
    ks = list(ks)
    for row in tab.dense_extra_a:
        ks.append(rhs(y + hc * _lincomb(row[: len(ks)], ks), args))
    dy = y_new - y
    f0, f1 = ks[0], ks[tab.n_stages - 1]
    coeffs = [dy, hc * f0 - dy, 2.0 * dy - hc * (f1 + f0)]
    coeffs += [hc * _lincomb(row, ks) for row in tab.dense_d]

    def interp(theta):
        x = theta[..., None]
        acc = jnp.zeros(theta.shape + y.shape[-1:], y.dtype)
        for i, c in enumerate(reversed(coeffs)):
            acc = acc + c[:, None, :]
            acc = acc * (x if i % 2 == 0 else 1.0 - x)
        return y[:, None, :] + acc

    return interp


def _locate(events, args, interp, g_old, g_new, cross, settings):
    """Illinois regula falsi on theta in [0, 1] for every (ray, event) with a crossing.

    Returns theta (n, m), the far end of the final bracket (+inf where no crossing), and the
    interpolated states there (n, m, d). Each entry stops iterating when its own bracket is
    below ``event_tol``, so its answer does not depend on the other entries.
    """
    tol = settings.event_tol

    def g_at(theta):
        ys = interp(theta)
        return jnp.stack([ev.fn(ys[:, j], args) for j, ev in enumerate(events)], axis=-1)

    def cond(c):
        it, _, _, _, _, _, done = c
        return (it < settings.event_max_iter) & ~jnp.all(done)

    def body(c):
        it, a, b, ga, gb, side, done = c
        x = (a * gb - b * ga) / (gb - ga)
        x = jnp.where(jnp.isfinite(x) & (x > a) & (x < b), x, 0.5 * (a + b))
        gx = g_at(x)
        zero = gx == 0
        upd_a = (gx * ga > 0) & ~done
        upd_b = ~upd_a & ~zero & ~done
        hit_zero = zero & ~done
        a_new = jnp.where(upd_a | hit_zero, x, a)
        b_new = jnp.where(upd_b | hit_zero, x, b)
        ga_new = jnp.where(upd_a, gx, jnp.where(upd_b & (side == 1), 0.5 * ga, ga))
        gb_new = jnp.where(upd_b, gx, jnp.where(upd_a & (side == -1), 0.5 * gb, gb))
        side_new = jnp.where(upd_a, -1, jnp.where(upd_b, 1, side))
        done_new = done | hit_zero | (b_new - a_new <= tol)
        return it + 1, a_new, b_new, ga_new, gb_new, side_new, done_new

    zeros = jnp.zeros_like(g_old)
    init = (
        jnp.int32(0),
        zeros,
        jnp.ones_like(g_old),
        g_old,
        g_new,
        jnp.zeros(g_old.shape, jnp.int32),
        ~cross,
    )
    _, _, b, _, _, _, _ = jax.lax.while_loop(cond, body, init)
    return jnp.where(cross, b, jnp.inf), interp(b)


def _step(state, rhs, args, settings, events, diagnostic, max_step_fn):
    """Attempt one step for every active ray; inactive rays are returned unchanged. Works in
    the component-major layout of :class:`_State`; rhs, events, the diagnostic and the step
    cap see (n, d) views (XLA fuses the transposes into them)."""
    tab = settings.tableau
    s = tab.n_stages
    d, n = state.y.shape
    active = state.active
    y, f, t = state.y, state.f, state.t

    remaining = state.t_end - t
    # a span of N fixed steps ends after N steps despite the rounding accumulated in t
    slack = 64 * np.finfo(np.float64).eps if settings.adaptive else 1e-6
    reaches_end = jnp.abs(state.h) * (1.0 + slack) >= jnp.abs(remaining)
    h = jnp.where(reaches_end, remaining, state.h)

    # the stages of the integrated components only; the constants ride along unchanged
    rows = _varying_rows(settings, d)
    y_var = y if len(rows) == d else y[rows]
    ks = [f]
    y_new_var = y_var
    for i in range(1, s):
        stage_var = y_var + h[None] * _lincomb(tab.a[i][:i], ks)
        if i == s - 1:
            y_new_var = stage_var  # FSAL: the last row of a is b
        k = rhs(_with_rows(stage_var, rows, y).T, args).T
        ks.append(k if len(rows) == d else k[rows])
    f_new = ks[-1]
    y_new = _with_rows(y_new_var, rows, y)

    scale = settings.atol + settings.rtol * jnp.maximum(jnp.abs(y_var), jnp.abs(y_new_var))
    w = settings.error_weights
    if w is not None and len(rows) < d:
        if len(w) != d:
            raise ValueError(f"error_weights has {len(w)} entries for {d} components")
        w = tuple(w[i] for i in rows)
    if tab.error_weights_low is None:
        err = _rms(h[None] * _lincomb(tab.error_weights, ks) / scale, w, axis=0)
    else:
        err5 = _lincomb(tab.error_weights, ks) / scale
        err3 = _lincomb(tab.error_weights_low, ks) / scale
        n5 = _weighted_sum(err5 * err5, w, axis=0)
        denom = n5 + 0.01 * _weighted_sum(err3 * err3, w, axis=0)
        safe = jnp.where(denom > 0, denom, 1.0)
        size = len(rows) if w is None else sum(w)
        err = jnp.where(denom > 0, jnp.abs(h) * n5 / jnp.sqrt(safe * size), 0.0)

    finite_new = (
        jnp.all(jnp.isfinite(y_new_var), axis=0)
        & jnp.all(jnp.isfinite(f_new), axis=0)
        & jnp.isfinite(err)
    )
    accept = active & finite_new
    if settings.adaptive:
        accept = accept & (err <= 1.0)

    # PI step-size controller (Hairer's dopri5.f); non-finite trials shrink by min_factor
    beta = tab.pi_beta if settings.pi_beta is None else settings.pi_beta
    alpha = 1.0 / (tab.error_order + 1) - 0.75 * beta
    err_safe = jnp.where(finite_new, err, jnp.inf)
    grow = settings.safety * err_safe ** (-alpha) * state.err_prev**beta
    grow = jnp.clip(grow, settings.min_factor, settings.max_factor)
    grow = jnp.where(state.rejected_last, jnp.minimum(grow, 1.0), grow)
    shrink = jnp.clip(settings.safety * err_safe ** (-alpha), settings.min_factor, 1.0)
    factor = jnp.where(accept, grow, shrink) if settings.adaptive else jnp.ones_like(h)
    err_prev = jnp.where(accept, jnp.maximum(err, 1e-4), state.err_prev)

    t_new = jnp.where(accept, jnp.where(reaches_end, state.t_end, t + h), t)
    y_out = _select(accept, y_new, y)
    g = state.g
    event_count, event_t, event_y = state.event_count, state.event_t, state.event_y
    event_index = state.event_index
    status = state.status
    hit = jnp.zeros((n,), bool)

    if events:
        g_new = _eval_events(events, y_new.T, args)
        cross = (
            jnp.stack([crossed(ev, g[j], g_new[j]) for j, ev in enumerate(events)], axis=0)
            & accept[None]
        )

        # the root search runs only for the events that locate their crossings, and only in
        # steps where one of them was crossed; the others stop at the end of the step
        located = [j for j, ev in enumerate(events) if ev.locate]
        theta_rows = [jnp.where(cross[j], 1.0, jnp.inf) for j in range(len(events))]
        y_at_rows = [y_new for _ in events]
        if located:
            sub_events = tuple(events[j] for j in located)
            sub_cross = cross[np.asarray(located)]

            def search():
                # the dense output and the root search work in the (n, ...) layout
                zero = jnp.zeros_like(y)
                ks_full = [_with_rows(k, rows, zero).T for k in ks]  # constants: zero slope
                interp = _dense_interpolant(tab, rhs, args, y.T, y_new.T, ks_full, h)
                theta_at, y_at_rays = _locate(
                    sub_events,
                    args,
                    interp,
                    g[np.asarray(located)].T,
                    g_new[np.asarray(located)].T,
                    sub_cross.T,
                    settings,
                )
                return theta_at.T, jnp.moveaxis(y_at_rays, 0, -1)

            def skip():
                return (
                    jnp.full(sub_cross.shape, jnp.inf, y.dtype),
                    jnp.zeros((len(located), d, n), y.dtype),
                )

            sub_theta, sub_y_at = jax.lax.cond(jnp.any(sub_cross), search, skip)
            for k, j in enumerate(located):
                theta_rows[j] = sub_theta[k]
                y_at_rows[j] = sub_y_at[k]
        theta = jnp.stack(theta_rows, axis=0)  # (m, n)
        y_at = jnp.stack(y_at_rows, axis=0)  # (m, d, n)
        if any(ev.where is not None for ev in events):
            # crossings outside an event's region of validity never happened
            valid = jnp.stack(
                [
                    jnp.ones((n,), bool) if ev.where is None else ev.where(y_at[j].T, args)
                    for j, ev in enumerate(events)
                ],
                axis=0,
            )
            cross = cross & valid
            theta = jnp.where(cross, theta, jnp.inf)
        terminal = jnp.asarray([ev.terminal for ev in events])[:, None]
        codes = jnp.asarray([ev.status for ev in events], jnp.int32)
        theta_term = jnp.where(cross & terminal, theta, jnp.inf)
        j_first = jnp.argmin(theta_term, axis=0).astype(jnp.int32)
        theta_first = jnp.min(theta_term, axis=0)
        hit = jnp.isfinite(theta_first)
        # the earliest terminal crossing wins; crossings after it in the same step never happened
        recorded = cross & (theta <= theta_first[None])
        first = recorded & (event_count == 0)
        t_cross = t[None] + jnp.where(cross, theta, 0.0) * h[None]
        event_count = event_count + recorded.astype(jnp.int32)
        event_t = jnp.where(first, t_cross, event_t)
        event_y = jnp.where(first[:, None, :], y_at, event_y)
        y_hit = jnp.take_along_axis(y_at, j_first[None, None, :], axis=0)[0]
        y_out = _select(hit, y_hit, y_out)
        t_new = jnp.where(hit, t + jnp.where(hit, theta_first, 0.0) * h, t_new)
        event_index = jnp.where(hit, j_first, event_index)
        status = jnp.where(hit, codes[j_first], status)
        g = _select(accept, g_new, g)

    h_next = h * factor
    h_cap = jnp.full_like(h, settings.max_step)
    if max_step_fn is not None:
        h_cap = jnp.minimum(h_cap, jnp.abs(max_step_fn(y_out.T, args)))
    h_next = jnp.sign(h_next) * jnp.minimum(jnp.abs(h_next), h_cap)

    rejected = active & ~accept
    rejects_in_row = jnp.where(accept, 0, state.rejects_in_row + rejected.astype(jnp.int32))
    n_accepted = state.n_accepted + accept.astype(jnp.int32)
    n_rejected = state.n_rejected + rejected.astype(jnp.int32)
    diag_max = jnp.where(
        accept, jnp.maximum(state.diag_max, _abs_diag(diagnostic, y_out.T, args)), state.diag_max
    )

    done_end = accept & reaches_end & ~hit
    underflow = rejected & (
        (jnp.abs(h_next) <= settings.min_step)
        | (t + h_next == t)
        | (rejects_in_row >= settings.max_rejects_in_row)
    )
    if not settings.adaptive:
        underflow = rejected  # a fixed step cannot shrink past a non-finite trial
    out_of_steps = active & (n_accepted + n_rejected >= settings.max_steps)
    out_of_steps = out_of_steps & ~hit & ~done_end & ~underflow
    status = jnp.where(done_end, settings.t_end_status, status)
    status = jnp.where(underflow, int(Status.FAILED), status)
    status = jnp.where(out_of_steps, int(Status.MAX_STEPS), status).astype(jnp.int32)

    return _State(
        y=y_out,
        f=_select(accept, f_new, f),
        t=t_new,
        t_end=state.t_end,
        h=jnp.where(active, h_next, state.h),
        err_prev=err_prev,
        rejects_in_row=rejects_in_row,
        rejected_last=jnp.where(active, rejected, state.rejected_last),
        active=active & ~(hit | done_end | underflow | out_of_steps),
        status=status,
        event_index=event_index,
        n_accepted=n_accepted,
        n_rejected=n_rejected,
        diag_max=diag_max,
        g=g,
        event_count=event_count,
        event_t=event_t,
        event_y=event_y,
    )


def _result(state: _State) -> IntegrationResult:
    """The API's (n, ...) layout of a working batch."""
    return IntegrationResult(
        y=state.y.T,
        t=state.t,
        h=state.h,
        status=state.status,
        event_index=state.event_index,
        n_accepted=state.n_accepted,
        n_rejected=state.n_rejected,
        diag_max=state.diag_max,
        event_count=state.event_count.T,
        event_t=state.event_t.T,
        event_y=jnp.moveaxis(state.event_y, -1, 0),
    )
