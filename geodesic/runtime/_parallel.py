"""Tracing on several CPU cores: equal parts of a batch of rays, in host threads or in
worker processes pinned to one core each.

XLA's CPU backend runs a compiled program on its own thread pool (one worker per core, or
``NPROC``), but the integrator's loop (element-wise work on a working batch of ~1024 rays) keeps
only about one core busy: measured on 2 cores, one program uses 1.75 cores of CPU time for 1.2x
the speed of one pinned core, the rest is the second worker waiting. Two independent parts of
the same batch, dispatched from two Python threads, run at the same time (jax releases the GIL
while a compiled program runs): 1.6-1.7x the rays per second of one thread on a 2-core machine.
They still share the process's one intra-op pool and contend on it: bench_kerr 512x512 beams in
2 threads, 83-88 us per beam wall (shared 2-core machine, two runs); the same frame in two
worker processes, each pinned to one core with an XLA pool of one thread, 49-58 us per beam
(rays: 27-34 -> 18-20 us). :func:`run_in_processes` does the latter with the persistent
workers of :mod:`geodesic.runtime._workers`; ``geodesic.rays._trace`` hands each worker a part of
the beams whole (start states, integration, sky map: nothing serial is left in the parent but
the split and the merge) where at least two parts of ``slots`` beams result, and the beams
are dealt out in turn (:func:`balanced_rows`) so the parts finish together. The price is the
first call: each worker compiles the loop itself, on its one core (bench_kerr's first beam
call 43-50 s in threads, 63-77 s in processes; a 160x90 gargantua render 38 -> 43 s).

The parts have equal sizes (filled up with rays whose span is empty, which are never
integrated), so they share one compiled program; every ray's result is bitwise what one
thread gives (the integrator's results do not depend on a ray's neighbours or position in the
queue, tests/unit/test_integrate.py), in threads or in processes (tests/unit/test_workers.py).
"""

from __future__ import annotations

import os
import pickle
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor

import jax
import numpy as np

from . import _compile_clock, _workers
from ._padding import pad_with_first_row

#: the values of ``TraceSettings.parallel``: how the parts of a trace run
PARALLEL_MODES = ("threads", "processes")


def default_threads() -> int:
    """Threads for tracing: the CPU cores this process may use, at most 8."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, 8))


def run_in_threads(run, y0, span, threads: int, min_part: int, progress=None):
    """``run(y_part, span_part, progress_part)`` on equal parts of the rays ``y0`` (N, d) with
    spans ``span`` (N,), in ``threads`` threads; the results (pytrees of arrays with a leading
    ray axis) concatenated back in input order, cut to N rows. Parts are at least ``min_part``
    rays (fewer threads otherwise). ``progress(n_finished, n_total)`` sees the sum over parts.
    """
    n = int(np.shape(y0)[0])
    parts = max(1, min(int(threads), n // max(int(min_part), 1)))
    if parts == 1:
        return run(y0, span, progress)
    # contiguous parts: dealing the rays out in turn, as run_in_processes does, measured
    # slower here (bench_kerr 256x256 rays, 2 threads: 11.6-12.7 -> 14.0-14.6 us per ray),
    # probably because a part that finishes first leaves the shared XLA pool to the other
    size = -(-n // parts)
    pad = parts * size - n
    y0 = pad_with_first_row(y0, parts * size)
    span = np.concatenate([np.broadcast_to(np.asarray(span, np.float64), (n,)), np.zeros(pad)])

    part_progress = _summed_progress(progress, parts, n)
    with ThreadPoolExecutor(max_workers=parts) as pool:
        futures = [
            pool.submit(
                run,
                y0[k * size : (k + 1) * size],
                span[k * size : (k + 1) * size],
                part_progress(k),
            )
            for k in range(parts)
        ]
        results = [future.result() for future in futures]
    return jax.tree_util.tree_map(lambda *a: np.concatenate(a)[:n], *results)


def _summed_progress(progress, parts: int, n: int):
    """``part_progress(k)``: a ``progress(finished, total)`` for part k that reports the sum
    of the parts' finished rays (at most n) to ``progress`` (None: None)."""
    done = [0] * parts
    lock = threading.Lock()

    def part_progress(k):
        if progress is None:
            return None

        def report(finished, _total):
            with lock:
                done[k] = finished
                progress(min(sum(done), n), n)

        return report

    return part_progress


def balanced_rows(span, parts: int) -> list[np.ndarray]:
    """Row indices of ``parts`` parts of the rays with spans ``span`` (N,): the rays with work
    (span != 0) dealt out in turn (ray i to part i mod parts: neighbouring pixels cost alike,
    so every part gets the same mix of cheap and costly rays; contiguous runs, e.g. the upper
    and lower halves of a frame, differed by 20 % in time on bench_kerr), each part then
    filled up with the idle rays (span 0, e.g. the padding of a small render) to at most
    ceil(N / parts) rows, so that the parts' work is even and their sizes nearly equal."""
    span = np.asarray(span)
    size = -(-span.shape[0] // parts)
    work = np.flatnonzero(span != 0)
    idle = np.flatnonzero(span == 0)
    rows, used = [], 0
    for run in (work[k::parts] for k in range(parts)):
        fill = idle[used : used + size - run.size]
        used += fill.size
        rows.append(np.concatenate([run, fill]))
    return rows


def run_in_processes(job, run, y0, span, workers: int, progress=None):
    """The results of ``run`` on ``workers`` parts of the rays (:func:`balanced_rows`,
    padded to one size), each traced in a worker process of :mod:`geodesic.runtime._workers`, which
    calls ``function(*args, y_part, span_part, progress_part)`` for ``job = (function,
    args)`` (picklable, ``function`` at module level; it must compute what ``run`` does).

    Never fails for an infrastructure reason: a job that does not pickle, or a pool that
    cannot start, runs in threads (with a warning); a pool held by another caller, in threads
    (silently); a part whose worker is dead, dies or cannot load the job is traced here by
    ``run`` (in a thread, beside the others; one warning per call). An
    exception raised by ``function`` in a worker is raised here as
    :class:`geodesic.runtime._workers.WorkerError` with the worker's traceback. On KeyboardInterrupt
    (or any other exception here) the workers are killed, to be restarted on the next call.
    """
    n = int(np.shape(y0)[0])
    y0 = np.asarray(y0)
    span = np.broadcast_to(np.asarray(span, np.float64), (n,))
    function, args = job
    try:
        pickle.dumps((function, args), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # e.g. a LevelSet whose fn is a lambda
        warnings.warn(
            f"tracing in threads, not processes: the job does not pickle ({exc})",
            RuntimeWarning,
            stacklevel=3,
        )
        return run_in_threads(run, y0, span, workers, 1, progress)
    rows = balanced_rows(span, workers)
    size = max(r.size for r in rows)
    inputs = []
    for r in rows:
        span_part = np.zeros(size)
        span_part[: r.size] = span[r]
        inputs.append((pad_with_first_row(y0[r], size), span_part))
    pool = _workers.shared_pool()
    try:
        handed = pool.acquire(workers)
    except OSError as exc:  # no process could be started
        handed, busy = None, f"no worker process could start ({exc})"
    else:
        busy = None if handed is not None else "busy"
    if handed is None:
        if busy != "busy":
            warnings.warn(f"tracing in threads: {busy}", RuntimeWarning, stacklevel=3)
        return run_in_threads(run, y0, span, workers, 1, progress)
    part_progress = _summed_progress(progress, workers, n)
    problems = []
    cancelled = threading.Event()

    def part_in_worker(k):
        """(part k's result, seconds the worker spent compiling it: 0 where the part is
        traced here, whose compiles this process counts itself)"""
        y_part, span_part = inputs[k]
        try:
            payload = pickle.dumps(
                (function, args, y_part, span_part), protocol=pickle.HIGHEST_PROTOCOL
            )
            return handed[k].run(payload, part_progress(k))
        except _workers.WorkerLost as exc:
            if cancelled.is_set():
                return None, 0.0
            lines = str(exc).strip().splitlines()
            problems.append(lines[0] + (f" {lines[-1]}" if len(lines) > 1 else ""))
            return run(y_part, span_part, part_progress(k)), 0.0

    executor = ThreadPoolExecutor(max_workers=workers)
    try:
        futures = [executor.submit(part_in_worker, k) for k in range(workers)]
        outcomes = []
        for future in futures:
            try:
                outcomes.append((future.result(), None))
            except _workers.WorkerError as exc:
                outcomes.append((None, exc))
    except BaseException:
        cancelled.set()
        pool.abort()
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        pool.release()
    executor.shutdown(wait=True)
    if problems:
        warnings.warn(
            "traced a part here instead of in a worker process: " + "; ".join(problems),
            RuntimeWarning,
            stacklevel=3,
        )
    for _, error in outcomes:
        if error is not None:
            raise error
    # the parts compiled at the same time, each on its own core: the longest is what the
    # caller waited for
    _compile_clock.add(max(compiled for (_, compiled), _ in outcomes))
    results = [result for (result, _), _ in outcomes]

    def merge(*parts):
        first = np.asarray(parts[0])
        out = np.empty((n,) + first.shape[1:], first.dtype)
        for r, part in zip(rows, parts):
            out[r] = np.asarray(part)[: r.size]
        return out

    return jax.tree_util.tree_map(merge, *results)
