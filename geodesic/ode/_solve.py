"""The one-shot solve: every ray of a batch integrated in one compiled loop, no refill (the
differentiable jax trace and the geodesic transport's segments use it; long batches go through
:func:`geodesic.ode._scheduler.trace_batched`)."""

from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp

from ._events import Event
from ._settings import IntegrationResult, IntegratorSettings
from ._step import _init, _result, _step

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
