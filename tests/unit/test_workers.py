"""Tracing in worker processes (geodesic.runtime._workers, geodesic.runtime._parallel.run_in_processes).

The reference everywhere is the same trace in one thread of this process: a ray's result does
not depend on the other rays or its position in the queue (tests/unit/test_integrate.py), so
the parts traced in workers must give it bitwise (tolerance 0), whatever happens to a worker.
Rays (not beams) keep the compiles short: each new worker compiles the loop anew (~10 s).
"""

import functools
import os
import signal
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pytest

from geodesic import TraceSettings, trace
from geodesic.rays._stops import LevelSet, Stops
from geodesic.rays._trace import trace_part
from geodesic.runtime import _compile_clock, _parallel, _workers

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ holds the helper
from _equatorial import equatorial_beams  # noqa: E402

FIELDS = (
    "status",
    "x_up",
    "p_down",
    "affine",
    "sky_theta",
    "sky_phi",
    "steps",
    "rejected",
    "constraint",
    "event_count",
    "event_affine",
    "event_x_up",
)
ONE = TraceSettings(slots=8, beams=False)
PROCESSES = TraceSettings(slots=8, beams=False, threads=2, parallel="processes")
STOPS = Stops(r_escape=1e3)


def assert_same(hits, ref):
    for name in FIELDS:
        np.testing.assert_array_equal(
            np.asarray(getattr(hits, name)), np.asarray(getattr(ref, name)), err_msg=name
        )


@pytest.fixture(scope="module")
def rays():
    """40 equatorial Schwarzschild rays from r = 10 (psi 20-40 deg around the shadow's edge
    at 27.69 deg: sky and horizon) and their trace in one thread here."""
    metric, beams = equatorial_beams(20.0, 40.0)
    one = trace(metric, beams, STOPS, ONE)
    assert set(np.asarray(one.status).tolist()) == {0, 2}
    return metric, beams, one


def test_bad_parallel_value_raises():
    with pytest.raises(ValueError, match="parallel"):
        TraceSettings(parallel="gpu")
    assert TraceSettings().parallel == "threads"


def test_balanced_rows_spread_the_work_and_cover_every_row_once():
    # 10 rays with work, then 22 padding rays (span 0), in 3 parts: work 4/3/3, every row
    # exactly once, no part longer than ceil(32 / 3) = 11
    span = np.concatenate([-np.ones(10), np.zeros(22)])
    rows = _parallel.balanced_rows(span, 3)
    assert [int(np.count_nonzero(span[r])) for r in rows] == [4, 3, 3]
    assert sorted(np.concatenate(rows).tolist()) == list(range(32))
    assert max(r.size for r in rows) <= 11


def test_small_traces_start_no_workers(rays, monkeypatch):
    # 12 rays padded to 64 (min_rays): 12 with work < 2 parts of 8 slots -> threads, and
    # the pool is never touched
    metric, beams, one = rays
    monkeypatch.setattr(_workers, "shared_pool", lambda: pytest.fail("pool started"))
    few = jax.tree_util.tree_map(lambda a: np.asarray(a)[:12] if np.ndim(a) else a, beams)
    hits = trace(
        metric,
        few,
        STOPS,
        TraceSettings(slots=8, beams=False, threads=2, parallel="processes", min_rays=64),
    )
    np.testing.assert_array_equal(np.asarray(hits.x_up), np.asarray(one.x_up)[:12])


def test_processes_give_bitwise_the_results_of_threads_and_reuse_their_workers(rays):
    metric, beams, one = rays
    threads = trace(metric, beams, STOPS, TraceSettings(slots=8, beams=False, threads=2))
    seen = []
    first = trace(
        metric, beams, STOPS, PROCESSES, progress=lambda done, total: seen.append((done, total))
    )
    pids = _workers.worker_pids()
    assert len(pids) >= 2 and os.getpid() not in pids
    # worker k runs on the k-th CPU this process may use
    cpus = sorted(os.sched_getaffinity(0))
    assert [os.sched_getaffinity(pid) for pid in pids[:2]] == [
        {cpus[k % len(cpus)]} for k in range(2)
    ]
    assert_same(first, one)
    assert_same(first, threads)
    assert seen and seen[-1] == (40, 40)
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    again = trace(metric, beams, STOPS, PROCESSES)
    assert _workers.worker_pids() == pids  # the same processes, with their compiled loop
    assert_same(again, one)


def test_the_workers_compile_time_is_counted_once_per_program(rays):
    # a chunk length no other test uses (it is compiled into the loop): the workers compile
    # its programs on the first call and reuse them on the second; the parts compile at the
    # same time, so what is counted (the longest part's, plus this process's) is within the
    # call's wall time
    metric, beams, _ = rays
    settings = TraceSettings(slots=8, chunk=23, beams=False, threads=2, parallel="processes")
    counted = _compile_clock.seconds()
    started = time.perf_counter()
    trace(metric, beams, STOPS, settings)
    wall = time.perf_counter() - started
    first = _compile_clock.seconds() - counted
    assert len(_workers.worker_pids()) >= 2
    assert 0.05 < first <= wall
    counted = _compile_clock.seconds()
    trace(metric, beams, STOPS, settings)
    assert _compile_clock.seconds() - counted < 0.1 * first


def test_unpicklable_level_set_falls_back_to_threads(rays):
    # a lambda does not pickle: the trace runs in threads (one warning) and gives what
    # threads give; the sphere r = 5 stops the rays that head for the hole (code 7)
    metric, beams, _ = rays
    stops = Stops(r_escape=1e3, extra=(LevelSet(lambda x, p, m: x[:, 1] - 5.0, status=7),))
    ref = trace(metric, beams, stops, TraceSettings(slots=8, beams=False, threads=2))
    pids = _workers.worker_pids()
    with pytest.warns(RuntimeWarning, match="does not pickle"):
        hits = trace(metric, beams, stops, PROCESSES)
    assert set(np.asarray(ref.status).tolist()) == {0, 7}
    assert_same(hits, ref)
    assert _workers.worker_pids() == pids


def test_a_busy_pool_sends_a_second_caller_to_threads(rays):
    # while another caller holds the workers (here: this test), a trace runs in threads
    # (no waiting, no interleaved messages) and gives the same results, without warning
    import warnings

    metric, beams, one = rays
    pool = _workers.shared_pool()
    assert pool.lock.acquire(blocking=False)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            hits = trace(metric, beams, STOPS, PROCESSES)
    finally:
        pool.release()
    assert_same(hits, one)


def trace_part_or_die(victim_pid, *args):
    """``trace_part``, except in the worker ``victim_pid``, which reports some progress and
    then kills itself (a crash in the middle of a job)."""
    if os.getpid() == victim_pid:
        args[-1](1, 2)
        os.kill(os.getpid(), signal.SIGKILL)
    return trace_part(*args)


def test_dead_workers_and_interrupts_leave_right_results_and_no_orphans(rays, monkeypatch):
    metric, beams, one = rays
    trace(metric, beams, STOPS, PROCESSES)  # two warm workers
    pool = _workers.shared_pool()
    # 1. worker 0 killed before a call: its part is traced here, with a warning
    victim = pool.workers[0]
    os.kill(victim.pid, signal.SIGKILL)
    victim.process.wait(timeout=10)
    with pytest.warns(RuntimeWarning, match="traced a part here"):
        hits = trace(metric, beams, STOPS, PROCESSES)
    assert_same(hits, one)
    # 2. worker 1 dies in the middle of its job (worker 0 is replaced first)
    import geodesic.rays._trace as trace_module

    monkeypatch.setattr(
        trace_module, "trace_part", functools.partial(trace_part_or_die, pool.workers[1].pid)
    )
    with pytest.warns(RuntimeWarning, match="traced a part here"):
        hits = trace(metric, beams, STOPS, PROCESSES)
    assert_same(hits, one)
    assert pool.workers[0].pid != victim.pid
    monkeypatch.undo()
    # 3. ^C while the workers trace: every worker is gone when the interrupt arrives here.
    # Python's own SIGINT handler, whatever this run inherited: a shell starts background
    # jobs with SIGINT ignored, and Python then never installs it (the signal would be lost).
    interrupted = []

    def interrupt(done, total):
        if not interrupted:
            interrupted.append(_workers.worker_pids())
            os.kill(os.getpid(), signal.SIGINT)

    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            trace(metric, beams, STOPS, PROCESSES, progress=interrupt)
    finally:
        signal.signal(signal.SIGINT, inherited)
    for worker in pool.workers:
        assert worker.process.poll() is not None, "orphan worker"
    # 4. the next call starts fresh workers and gives the right results, without warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hits = trace(metric, beams, STOPS, PROCESSES)
    assert_same(hits, one)
    assert not set(_workers.worker_pids()) & set(interrupted[0])


def raise_in_worker(*args):
    raise ArithmeticError("boom in the worker")


def test_an_exception_in_a_worker_is_raised_here_with_its_traceback(rays, monkeypatch):
    import geodesic.rays._trace as trace_module

    metric, beams, one = rays
    monkeypatch.setattr(trace_module, "trace_part", raise_in_worker)
    with pytest.raises(_workers.WorkerError, match="boom in the worker") as info:
        trace(metric, beams, STOPS, PROCESSES)
    assert "raise_in_worker" in str(info.value)  # the worker's traceback
    assert isinstance(info.value.__cause__, ArithmeticError)
    monkeypatch.undo()
    assert_same(trace(metric, beams, STOPS, PROCESSES), one)  # the workers still serve


@pytest.mark.slow
def test_processes_give_bitwise_the_beams_of_one_thread():
    # the renderer's case: 40 Schwarzschild beams (24 components), as the ray tests (~60 s)
    metric, beams = equatorial_beams(20.0, 40.0)
    one = trace(metric, beams, STOPS, TraceSettings(slots=8))
    hits = trace(metric, beams, STOPS, TraceSettings(slots=8, threads=2, parallel="processes"))
    for name in FIELDS + ("beam_major", "beam_minor", "beam_angle", "magnification"):
        np.testing.assert_array_equal(
            np.asarray(getattr(hits, name)), np.asarray(getattr(one, name)), err_msg=name
        )
