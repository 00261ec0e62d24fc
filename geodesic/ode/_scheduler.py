"""The refill scheduler: N rays on a working batch of slots, refilled on the device between
compiled chunks of steps, with a shrinking tail (:func:`trace_batched`).

Design choices, and why (the per-ray step itself: :mod:`geodesic.ode._step`):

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
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..runtime._padding import pad_with_first_row
from ._events import Event
from ._settings import IntegrationResult, IntegratorSettings
from ._solve import _STATIC, _padded
from ._step import _init, _result, _select, _State, _step

#: fields of a ray's initial state that are the same for every ray (kept once, not per ray)
_CONSTANT_AT_START = (
    "t",
    "err_prev",
    "rejects_in_row",
    "rejected_last",
    "event_index",
    "n_accepted",
    "n_rejected",
    "event_count",
    "event_t",
    "event_y",
)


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
    out = jax.tree_util.tree_map(
        lambda o, v: o.at[rows].set(v, mode="drop"), queue.out, _result(state)
    )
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
        rays = (
            initial[..., index]
            if initial.shape[-1] == n_rays
            else jnp.broadcast_to(initial, current.shape)
        )
        return _select(take, rays, current)

    fresh = {
        name: gather(getattr(queue.start, name), getattr(state, name)) for name in _State._fields
    }
    queue = queue._replace(
        next_ray=queue.next_ray + jnp.sum(take, dtype=jnp.int32),
        slot_ray=jnp.where(take, index, queue.slot_ray),
    )
    return queue, _State(**fresh)


def _refill_threshold(n_slots: int) -> int:
    # loading is a gather over the whole working batch, so it waits until 1/16 of the slots
    # are free: a slot then idles a few iterations per ray (a ray takes ~100)
    return max(1, n_slots // 16)


@functools.partial(jax.jit, static_argnames=_STATIC + ("chunk",), donate_argnames=("state",))
def _step_chunk(state, waiting, args, rhs, settings, events, diagnostic, max_step_fn, chunk):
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
def _refill_slots(queue, state):
    """Finished rays written out and waiting rays loaded into the free slots (in place: the
    queue is donated), with what the host loop needs: (waiting, running, n_done)."""
    queue, state = _load(queue, state)
    waiting = queue.next_ray < queue.n_work
    running = jnp.sum(state.active, dtype=jnp.int32)
    # rays integrated to their end (the ones never loaded are counted by the host at the end)
    n_done = queue.next_ray - jnp.sum(queue.slot_ray >= 0, dtype=jnp.int32)
    return queue, state, (waiting, running, n_done)


@functools.partial(jax.jit, static_argnames=("n_slots",))
def _shrink_batch(slot_ray, state, n_slots):
    """(slot_ray, state) of the working batch cut to its first ``n_slots`` slots after
    moving the running rays there (stable: they keep their order). The caller guarantees at
    most ``n_slots`` rays run, none waits and the finished ones are written out (as
    :func:`_refill_slots` leaves them)."""
    order = jnp.argsort(~state.active, stable=True)[:n_slots]
    return slot_ray[order], jax.tree_util.tree_map(lambda a: a[..., order], state)


#: the tail of a batch (no ray waiting) moves to a working batch this many times smaller once
#: it fits, down to ``MIN_TAIL_SLOTS``: the slowest rays (a few times the mean steps, beside
#: critical curves) then no longer keep every slot of the full batch busy with frozen states
TAIL_SHRINK = 4
MIN_TAIL_SLOTS = 64


@functools.partial(jax.jit, static_argnames=_STATIC + ("n_slots",))
def _start_queue(y0, t_end, h0, args, rhs, settings, events, diagnostic, max_step_fn, n_slots):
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
    queue = _Queue(
        start=start,
        order=order,
        n_work=n_work,
        next_ray=jnp.int32(0),
        slot_ray=jnp.full((n_slots,), -1, jnp.int32),
        out=out,
    )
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
        empty = _init(
            rhs, args, jnp.zeros((0, d)), jnp.zeros((0,)), None, settings, events, diagnostic
        )
        return jax.device_get(_result(empty))
    n_slots = _padded(min(int(slots), n_rays))
    n_queue = _queue_length(n_rays, n_slots)
    pad = n_queue - n_rays
    t_end = np.broadcast_to(np.asarray(t_span_max, np.float64), (n_rays,))
    h_first = (
        np.full(n_rays, np.nan)
        if h0 is None
        else np.broadcast_to(np.asarray(h0, np.float64), (n_rays,))
    )
    carry = _start_queue(
        jnp.asarray(pad_with_first_row(y0, n_queue)),
        jnp.asarray(np.concatenate([t_end, np.zeros(pad)])),
        jnp.asarray(np.concatenate([h_first, np.full(pad, np.nan)])),
        args,
        n_slots=n_slots,
        **static,
    )
    queue, state = carry
    waiting = jnp.asarray(True)
    while True:
        state = _step_chunk(state, waiting, args, chunk=int(chunk), **static)
        queue, state, flags = _refill_slots(queue, state)
        waiting, running, n_done = (int(v) for v in jax.device_get(flags))
        more = waiting or running > 0
        if progress is not None:
            progress(n_rays if not more else min(n_done, n_rays), n_rays)
        if not more:
            break
        smaller = n_slots // TAIL_SHRINK
        if not waiting and smaller >= MIN_TAIL_SLOTS and running <= smaller:
            n_slots = _padded(smaller)
            slot_ray, state = _shrink_batch(queue.slot_ray, state, n_slots=n_slots)
            queue = queue._replace(slot_ray=slot_ray)
        waiting = jnp.asarray(bool(waiting))
    out = jax.device_get(queue.out)
    return jax.tree_util.tree_map(lambda a: a[:n_rays], out)
