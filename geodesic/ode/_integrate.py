"""Batched adaptive Runge-Kutta integration with per-ray steps, stop surfaces and refill.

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
* **Refill between chunks** (:func:`trace_batched`). The working batch has a fixed number of
  slots and runs ``lax.while_loop`` chunks of at most K steps; between chunks a compiled call
  moves finished rays out to their original indices and puts waiting rays into the freed
  slots, on the device (the host only reads whether to go on). So
  the batch no longer runs as long as its slowest ray, while one compiled chunk function
  (fixed shapes) serves all chunks; at most K iterations of a slot are idle per finished ray.
* **A shrinking tail.** Once no ray waits and at most a quarter of the slots still run, the
  running rays move to a batch a quarter the size (its own compiled chunk program), down to
  ``MIN_TAIL_SLOTS``: the last rays (beside a critical curve they take several times the mean
  number of steps) stop paying for the whole batch of frozen slots. On a 128x128 Kerr frame
  of beams this cut the wall time by 1.3x; results are bitwise unchanged (tested).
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

import dataclasses
import functools
import math
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass

from ._events import Event, crossed
from ..runtime._padding import pad_with_first_row
from ._rk_tableaus import ButcherTableau, get_tableau
from ._status import Status

#: status of a ray that is still being integrated
RUNNING = -1


@dataclasses.dataclass(frozen=True)
class IntegratorSettings:
    """Numerical settings of :func:`integrate` and :func:`trace_batched` (static, hashable).

    * ``method``: ``"dopri5"`` (default) or ``"dop853"`` (8th order, for reference runs), or a
      :class:`ButcherTableau`.
    * ``rtol``, ``atol``: relative and absolute tolerances of the mixed error norm. Check a
      choice by halving both: the answer should change by much less than it needs to be right.
    * ``max_steps``: attempts (accepted + rejected) per ray before ``Status.MAX_STEPS``.
    * ``adaptive``: False gives fixed steps of size ``h0`` (convergence-order tests).
    * ``safety``, ``min_factor``, ``max_factor``, ``pi_beta``: step-size controller (see the
      module docstring); ``pi_beta=None`` takes the tableau's default.
    * ``max_step``: cap on |h| (in units of t); ``min_step``: |h| at or below which a ray fails.
    * ``max_rejects_in_row``: consecutive rejections after which a ray fails (step underflow).
    * ``event_tol``: tolerance of the event root search, as a fraction of the step (so the
      crossing time is located to ``event_tol |h|``); ``event_max_iter`` caps its iterations.
    * ``t_end_status``: status of a ray that reaches ``t_span_max`` without a terminal event.
    * ``error_weights``: None (every component counts alike) or one weight w_i >= 0 per state
      component: the error norm is then the weighted mean sqrt(sum w_i (e_i / s_i)^2 / sum w_i)
      (w_i = 0 leaves a component out: a quadrature nothing depends on, a constant, or a
      deviation vector that only needs the accuracy of the ray it rides on).
    * ``constant_components``: indices of state components whose derivative is identically
      zero (a flow's constants of motion, e.g. E, L and K of the Mino form): they are carried,
      not integrated (no stage arithmetic, no error norm; the right-hand side still sees
      them). Their values are then exactly those of the start, as they would be anyway; the
      results are bitwise those of integrating them (tested).
    """

    method: str | ButcherTableau = "dopri5"
    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 100_000
    adaptive: bool = True
    safety: float = 0.9
    min_factor: float = 0.2
    max_factor: float = 10.0
    pi_beta: float | None = None
    max_step: float = math.inf
    min_step: float = 0.0
    max_rejects_in_row: int = 40
    event_tol: float = 1e-12
    event_max_iter: int = 64
    t_end_status: int = int(Status.MAX_STEPS)
    error_weights: tuple | None = None
    constant_components: tuple = ()

    @property
    def tableau(self) -> ButcherTableau:
        return get_tableau(self.method)


@pytree_dataclass
class IntegrationResult:
    """Per-ray outcome of an integration (n rays, d components, m events).

    * ``y`` (n, d): final state (at the terminal crossing for event stops).
    * ``t`` (n,): final value of the independent variable (affine parameter).
    * ``h`` (n,): the step size the ray would have tried next.
    * ``status`` (n,) int: a ``Status`` code, an event's code, or ``RUNNING``.
    * ``event_index`` (n,) int: index of the terminal event that stopped the ray, or -1.
    * ``n_accepted``, ``n_rejected`` (n,) int: steps taken and steps rejected.
    * ``diag_max`` (n,): max |diagnostic(y)| over the initial and all accepted states (0 if no
      diagnostic was given; +inf if the diagnostic was ever non-finite).
    * ``event_count`` (n, m) int: crossings of each event (terminal ones: 0 or 1).
    * ``event_t`` (n, m), ``event_y`` (n, m, d): t and state at each event's first crossing
      (NaN where there was none).
    """

    y: object
    t: object
    h: object
    status: object
    event_index: object
    n_accepted: object
    n_rejected: object
    diag_max: object
    event_count: object
    event_t: object
    event_y: object


def _varying_rows(settings: IntegratorSettings, d: int):
    """Static indices of the integrated components (all but ``constant_components``)."""
    constant = set(settings.constant_components)
    if any(not 0 <= i < d for i in constant):
        raise ValueError(f"constant_components {sorted(constant)} out of range for {d} "
                         f"components")
    return np.asarray([i for i in range(d) if i not in constant], np.int64)


def _with_rows(varying, rows, full):
    """The (d, n) state with the ``rows`` components taken from ``varying`` (len(rows), n)
    and the others from ``full`` (d, n)."""
    if len(rows) == full.shape[0]:
        return varying
    position = {int(r): k for k, r in enumerate(rows)}
    return jnp.stack([varying[position[i]] if i in position else full[i]
                      for i in range(full.shape[0])], axis=0)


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
    init = (jnp.int32(0), zeros, jnp.ones_like(g_old), g_old, g_new, jnp.zeros(g_old.shape, jnp.int32), ~cross)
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

    finite_new = (jnp.all(jnp.isfinite(y_new_var), axis=0)
                  & jnp.all(jnp.isfinite(f_new), axis=0) & jnp.isfinite(err))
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
        cross = jnp.stack(
            [crossed(ev, g[j], g_new[j]) for j, ev in enumerate(events)], axis=0
        ) & accept[None]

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
                theta_at, y_at_rays = _locate(sub_events, args, interp, g[np.asarray(located)].T,
                                              g_new[np.asarray(located)].T, sub_cross.T,
                                              settings)
                return theta_at.T, jnp.moveaxis(y_at_rays, 0, -1)

            def skip():
                return (jnp.full(sub_cross.shape, jnp.inf, y.dtype),
                        jnp.zeros((len(located), d, n), y.dtype))

            sub_theta, sub_y_at = jax.lax.cond(jnp.any(sub_cross), search, skip)
            for k, j in enumerate(located):
                theta_rows[j] = sub_theta[k]
                y_at_rows[j] = sub_y_at[k]
        theta = jnp.stack(theta_rows, axis=0)  # (m, n)
        y_at = jnp.stack(y_at_rows, axis=0)  # (m, d, n)
        if any(ev.where is not None for ev in events):
            # crossings outside an event's region of validity never happened
            valid = jnp.stack([
                jnp.ones((n,), bool) if ev.where is None else ev.where(y_at[j].T, args)
                for j, ev in enumerate(events)
            ], axis=0)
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


#: batch sizes are padded to a multiple of this. XLA's CPU code computes the elements of a
#: vector-width block and of the scalar remainder loop with different instruction sequences
#: (FMA contraction), which differ in the last ulp; with every slot inside full vector blocks
#: a ray's arithmetic, hence its result, is bitwise the same whatever its slot and neighbours.
BATCH_MULTIPLE = 16


def _padded(n: int) -> int:
    return max(1, -(-n // BATCH_MULTIPLE)) * BATCH_MULTIPLE


_STATIC = ("rhs", "settings", "events", "diagnostic", "max_step_fn")


def _run(state, rhs, args, settings, events, diagnostic, max_step_fn, max_iterations):
    """At most ``max_iterations`` step attempts (None: until every ray has finished)."""

    def cond(c):
        k, st = c
        more = jnp.any(st.active)
        return more if max_iterations is None else more & (k < max_iterations)

    def body(c):
        k, st = c
        return k + 1, _step(st, rhs, args, settings, events, diagnostic, max_step_fn)

    _, state = jax.lax.while_loop(cond, body, (jnp.int32(0), state))
    return state


@functools.partial(jax.jit, static_argnames=_STATIC)
def _integrate_jit(y0, t_span_max, h0, args, rhs, settings, events, diagnostic, max_step_fn):
    state = _init(rhs, args, y0, t_span_max, h0, settings, events, diagnostic)
    # every iteration costs each active ray one attempt, so max_steps bounds the loop
    return _result(_run(state, rhs, args, settings, events, diagnostic, max_step_fn, None))


def integrate(
    rhs: Callable,
    y0,
    t_span_max,
    settings: IntegratorSettings = IntegratorSettings(),
    *,
    events: tuple[Event, ...] = (),
    args=None,
    diagnostic: Callable | None = None,
    h0=None,
    max_step_fn: Callable | None = None,
) -> IntegrationResult:
    """Integrate dy/dt = rhs(y, args) for a batch of rays in one compiled loop (no refill).

    **Arguments:**

    * ``rhs``: rhs(y, args) -> dy/dt, batched: (n, d) -> (n, d), autonomous.
    * ``y0`` (n, d): initial states at t = 0.
    * ``t_span_max``: scalar or (n,): integrate from t = 0 towards this value (negative:
      backward); reaching it ends the ray with ``settings.t_end_status``.
    * ``settings``: :class:`IntegratorSettings`.
    * ``events``: tuple of :class:`geodesic.ode._events.Event` (stop surfaces, crossings).
    * ``args``: a pytree passed to ``rhs``, events and the diagnostic (traced: changing its
      values does not recompile, e.g. a metric's spin).
    * ``diagnostic``: diagnostic(y, args) -> (n,); its max |.| along each ray is reported
      (e.g. the Hamiltonian, whose null constraint H = 0 measures integration error).
    * ``h0``: scalar or (n,) first step magnitude (default: Hairer's estimate); the fixed step
      when ``settings.adaptive`` is False.
    * ``max_step_fn``: max_step_fn(y, args) -> (n,) cap on |h| at state y (e.g. 0.1 r).

    ``rhs``, events, ``diagnostic`` and ``max_step_fn`` are compile-time constants: pass the
    same function objects again to reuse the compiled code.

    **Returns:** an :class:`IntegrationResult` of jax arrays.
    """
    y0 = jnp.asarray(y0, jnp.float64)
    n = y0.shape[0]
    n_pad = _padded(n)
    # padding rays: copies of ray 0 with an empty span, inactive from the start
    y0 = jnp.concatenate([y0, jnp.broadcast_to(y0[:1], (n_pad - n,) + y0.shape[1:])])
    t_end = jnp.broadcast_to(jnp.asarray(t_span_max, jnp.float64), (n,))
    t_end = jnp.concatenate([t_end, jnp.zeros((n_pad - n,), jnp.float64)])
    if h0 is not None:
        h0 = jnp.broadcast_to(jnp.asarray(h0, jnp.float64), (n,))
        h0 = jnp.concatenate([h0, jnp.ones((n_pad - n,), jnp.float64)])
    res = _integrate_jit(y0, t_end, h0, args, rhs, settings, tuple(events), diagnostic, max_step_fn)
    return jax.tree_util.tree_map(lambda a: a[:n], res)


#: fields of a ray's initial state that are the same for every ray (kept once, not per ray)
_CONSTANT_AT_START = ("t", "err_prev", "rejects_in_row", "rejected_last", "event_index",
                      "n_accepted", "n_rejected", "event_count", "event_t", "event_y")


class _Queue(NamedTuple):
    """The on-device work list of :func:`trace_batched`: every ray's initial state, the order
    the rays with work are loaded in, the slot each ray sits in, and the results (all rays,
    padded). Rays with nothing to do (padding: an empty span; a non-finite start) have their
    final result from the start and are never loaded."""

    start: _State  # (..., N) initial states; the _CONSTANT_AT_START fields (..., 1)
    order: jax.Array  # (N,) int32: the rays to integrate first (input order), then the others
    n_work: jax.Array  # () int32: rays to integrate (active at the start)
    next_ray: jax.Array  # () int32: position in ``order`` of the first ray not yet loaded
    slot_ray: jax.Array  # (S,) int32: ray in each slot, -1 for none
    out: IntegrationResult  # (N, ...) results, written when a ray leaves its slot


def _write_finished(queue: _Queue, state: _State) -> _Queue:
    """Copy the results of finished rays to their rows of ``queue.out``; free their slots."""
    n_rays = queue.start.t_end.shape[-1]
    finished = ~state.active & (queue.slot_ray >= 0)
    rows = jnp.where(finished, queue.slot_ray, n_rays)  # n_rays: out of bounds, dropped
    out = jax.tree_util.tree_map(lambda o, v: o.at[rows].set(v, mode="drop"), queue.out,
                                 _result(state))
    return queue._replace(out=out, slot_ray=jnp.where(finished, -1, queue.slot_ray))


def _load(queue: _Queue, state: _State) -> tuple[_Queue, _State]:
    """Write the finished rays out, then put the next waiting rays into the free slots."""
    queue = _write_finished(queue, state)
    n_rays = queue.start.t_end.shape[0]
    free = queue.slot_ray < 0
    rank = jnp.cumsum(free.astype(jnp.int32), dtype=jnp.int32) - 1
    position = queue.next_ray + rank
    take = free & (position < queue.n_work)
    index = queue.order[jnp.where(take, position, 0)]

    def gather(initial, current):
        rays = initial[..., index] if initial.shape[-1] == n_rays else \
            jnp.broadcast_to(initial, current.shape)
        return _select(take, rays, current)

    fresh = {name: gather(getattr(queue.start, name), getattr(state, name))
             for name in _State._fields}
    queue = queue._replace(next_ray=queue.next_ray + jnp.sum(take, dtype=jnp.int32),
                           slot_ray=jnp.where(take, index, queue.slot_ray))
    return queue, _State(**fresh)


def _refill_threshold(n_slots: int) -> int:
    # loading is a gather over the whole working batch, so it waits until 1/16 of the slots
    # are free: a slot then idles a few iterations per ray (a ray takes ~100)
    return max(1, n_slots // 16)


@functools.partial(jax.jit, static_argnames=_STATIC + ("chunk",), donate_argnames=("state",))
def _stepped(state, waiting, args, rhs, settings, events, diagnostic, max_step_fn, chunk):
    """At most ``chunk`` step attempts of the working batch; it returns early once rays wait
    (``waiting``) and a refill is due (1/16 of the slots free, or none running).

    The loop carries the working batch only: the queue's arrays (every ray's start and result,
    sized by the queue) stay out of it, because XLA copied them on every iteration, a cost
    that grew with the queue (measured 1.2 / 1.7 / 2.2 us per slot and step for queues of
    4096 / 16384 / 65536 Kerr beams, against 0.9 us for the step alone)."""
    threshold = _refill_threshold(state.t.shape[0])

    def cond(c):
        k, st = c
        n_free = jnp.sum(~st.active, dtype=jnp.int32)
        due = waiting & (n_free >= threshold)
        return (k < chunk) & jnp.any(st.active) & ~due

    def body(c):
        k, st = c
        return k + 1, _step(st, rhs, args, settings, events, diagnostic, max_step_fn)

    _, state = jax.lax.while_loop(cond, body, (jnp.int32(0), state))
    return state


@functools.partial(jax.jit, donate_argnames=("queue", "state"))
def _refilled(queue, state):
    """Finished rays written out and waiting rays loaded into the free slots (in place: the
    queue is donated), with what the host loop needs: (waiting, running, n_done)."""
    queue, state = _load(queue, state)
    waiting = queue.next_ray < queue.n_work
    running = jnp.sum(state.active, dtype=jnp.int32)
    # rays integrated to their end (the ones never loaded are counted by the host at the end)
    n_done = queue.next_ray - jnp.sum(queue.slot_ray >= 0, dtype=jnp.int32)
    return queue, state, (waiting, running, n_done)


@functools.partial(jax.jit, static_argnames=("n_slots",))
def _shrunk(slot_ray, state, n_slots):
    """(slot_ray, state) of the working batch cut to its first ``n_slots`` slots after
    moving the running rays there (stable: they keep their order). The caller guarantees at
    most ``n_slots`` rays run, none waits and the finished ones are written out (as
    :func:`_refilled` leaves them)."""
    order = jnp.argsort(~state.active, stable=True)[:n_slots]
    return slot_ray[order], jax.tree_util.tree_map(lambda a: a[..., order], state)


#: the tail of a batch (no ray waiting) moves to a working batch this many times smaller once
#: it fits, down to ``MIN_TAIL_SLOTS``: the slowest rays (a few times the mean steps, beside
#: critical curves) then no longer keep every slot of the full batch busy with frozen states
TAIL_SHRINK = 4
MIN_TAIL_SLOTS = 64


@functools.partial(jax.jit, static_argnames=_STATIC + ("n_slots",))
def _queued_start(y0, t_end, h0, args, rhs, settings, events, diagnostic, max_step_fn, n_slots):
    """The queue of all rays (their initial states, computed here at once) and the working
    batch, loaded with the first rays."""
    start = _init(rhs, args, y0, t_end, None, settings, events, diagnostic)
    given = jnp.isfinite(h0)
    h_given = jnp.minimum(jnp.abs(h0), settings.max_step)
    start = start._replace(h=jnp.where(given, jnp.sign(start.h) * h_given, start.h))
    out = _result(start)  # final for the rays that never run
    order = jnp.argsort(~start.active, stable=True).astype(jnp.int32)
    n_work = jnp.sum(start.active, dtype=jnp.int32)
    slots = jax.tree_util.tree_map(lambda a: a[..., :n_slots], start)
    slots = slots._replace(active=jnp.zeros((n_slots,), bool))
    start = start._replace(**{name: getattr(start, name)[..., :1] for name in _CONSTANT_AT_START})
    queue = _Queue(start=start, order=order, n_work=n_work, next_ray=jnp.int32(0),
                   slot_ray=jnp.full((n_slots,), -1, jnp.int32), out=out)
    return _load(queue, slots)


def _queue_length(n_rays: int, n_slots: int) -> int:
    # the compiled loop's shapes depend on the queue length: a power of two (at least the
    # working batch) lets batches of similar sizes share one program; padding rays have an
    # empty span and finish at once
    return max(n_slots, 1 << max(n_rays - 1, 0).bit_length())


def trace_batched(
    rhs: Callable,
    y0,
    t_span_max,
    settings: IntegratorSettings = IntegratorSettings(),
    *,
    events: tuple[Event, ...] = (),
    args=None,
    diagnostic: Callable | None = None,
    h0=None,
    max_step_fn: Callable | None = None,
    slots: int = 1024,
    chunk: int = 64,
    progress: Callable[[int, int], None] | None = None,
) -> IntegrationResult:
    """Integrate N rays on a working batch of ``slots`` rays, refilled on the device.

    Same arguments as :func:`integrate`, for N rays (``y0`` of shape (N, d), ``t_span_max``
    and ``h0`` scalar or (N,)), plus:

    * ``slots``: rays stepped together (the working batch; min(slots, N), rounded up to a
      multiple of ``BATCH_MULTIPLE``, is used).
    * ``chunk``: at most this many step attempts per compiled call of the step loop; between
      calls the waiting rays are loaded, the host reads four numbers and calls ``progress``.
    * ``progress``: optional ``progress(n_finished, n_total)`` callback, called by the host
      between chunks (the library itself never prints).

    All N inputs wait in an on-device queue. The step loop returns as soon as 1/16 of the
    slots are free while rays wait; a second compiled call then writes the finished rays'
    results to their rows of the output and loads the next waiting rays into the freed slots,
    in place (no copy of the queue), so no slot idles for more than a few iterations and
    batches of similar size share one compiled program (the queue is padded to a power of
    two). When no ray waits any more, the running ones move to smaller
    and smaller batches (``TAIL_SHRINK``, ``MIN_TAIL_SLOTS``).

    One ray's result does not depend on ``chunk``, its slot, the order of the input or the
    other rays, bitwise, for a given padded slot count (tested); see ``BATCH_MULTIPLE``.

    **Returns:** an :class:`IntegrationResult` of numpy arrays, rays in input order.
    """
    events = tuple(events)
    y0 = np.asarray(y0, np.float64)
    n_rays, d = y0.shape
    static = dict(
        rhs=rhs, settings=settings, events=events, diagnostic=diagnostic, max_step_fn=max_step_fn
    )
    if n_rays == 0:
        empty = _init(rhs, args, jnp.zeros((0, d)), jnp.zeros((0,)), None, settings, events,
                      diagnostic)
        return jax.device_get(_result(empty))
    n_slots = _padded(min(int(slots), n_rays))
    n_queue = _queue_length(n_rays, n_slots)
    pad = n_queue - n_rays
    t_end = np.broadcast_to(np.asarray(t_span_max, np.float64), (n_rays,))
    h_first = np.full(n_rays, np.nan) if h0 is None else \
        np.broadcast_to(np.asarray(h0, np.float64), (n_rays,))
    carry = _queued_start(
        jnp.asarray(pad_with_first_row(y0, n_queue)),
        jnp.asarray(np.concatenate([t_end, np.zeros(pad)])),
        jnp.asarray(np.concatenate([h_first, np.full(pad, np.nan)])),
        args, n_slots=n_slots, **static)
    queue, state = carry
    waiting = jnp.asarray(True)
    while True:
        state = _stepped(state, waiting, args, chunk=int(chunk), **static)
        queue, state, flags = _refilled(queue, state)
        waiting, running, n_done = (int(v) for v in jax.device_get(flags))
        more = waiting or running > 0
        if progress is not None:
            progress(n_rays if not more else min(n_done, n_rays), n_rays)
        if not more:
            break
        smaller = n_slots // TAIL_SHRINK
        if not waiting and smaller >= MIN_TAIL_SLOTS and running <= smaller:
            n_slots = _padded(smaller)
            slot_ray, state = _shrunk(queue.slot_ray, state, n_slots=n_slots)
            queue = queue._replace(slot_ray=slot_ray)
        waiting = jnp.asarray(bool(waiting))
    out = jax.device_get(queue.out)
    return jax.tree_util.tree_map(lambda a: a[:n_rays], out)
