"""Tracing on several CPU cores: equal parts of a batch of rays, one host thread each.

XLA's CPU backend runs a compiled program on its own thread pool (one worker per core, or
``NPROC``), but the integrator's loop (element-wise work on a working batch of ~1024 rays) keeps
only about one core busy: measured on 2 cores, one program uses 1.75 cores of CPU time for 1.2x
the speed of one pinned core, the rest is the second worker waiting. Two independent parts of
the same batch, dispatched from two Python threads, run at the same time (jax releases the GIL
while a compiled program runs): 1.6-1.7x the rays per second of one thread on a 2-core machine,
at about the CPU time of one pinned core per ray. The parts have equal sizes (the last padded
with rays whose span is empty, which are never integrated), so they share one compiled program;
every ray's result is bitwise what one thread gives (the integrator's results do not depend on a
ray's neighbours or position in the queue, tests/unit/test_integrate.py).
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import jax
import numpy as np

from ._padding import pad_with_first_row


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
    size = -(-n // parts)
    pad = parts * size - n
    y0 = pad_with_first_row(y0, parts * size)
    span = np.concatenate([np.broadcast_to(np.asarray(span, np.float64), (n,)), np.zeros(pad)])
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

    with ThreadPoolExecutor(max_workers=parts) as pool:
        futures = [pool.submit(run, y0[k * size:(k + 1) * size], span[k * size:(k + 1) * size],
                               part_progress(k)) for k in range(parts)]
        results = [future.result() for future in futures]
    return jax.tree_util.tree_map(lambda *a: np.concatenate(a)[:n], *results)
