"""A persistent pool of worker processes for tracing, each pinned to one CPU core.

Why processes (measurements in :mod:`geodesic.runtime._parallel`): XLA's CPU backend runs every
compiled program of a process on one shared intra-op pool, so two parts traced in two host
threads contend on it; one process per core, each with an XLA pool of one thread, does not.

A worker is ``python -c <bootstrap>`` (not ``multiprocessing``: spawn re-imports the user's
``__main__`` script, and fork after jax has started its threads is unsafe). The bootstrap
ignores SIGINT (the parent handles ^C and kills its workers), pins itself to one CPU with
``os.sched_setaffinity`` before jax is imported, takes the parent's ``sys.path`` and runs
:func:`geodesic.runtime._worker_main.serve`. Measured with jax 0.10: the affinity mask alone sizes
XLA's Eigen pool to one thread; ``NPROC=1`` is set as well so that a failed pin (a CPU the
parent may not use) still gives a pool of one. The environment is the parent's plus
``NPROC=1``, ``JAX_PLATFORMS=cpu``, ``JAX_ENABLE_X64=1``.

Messages are length-prefixed pickles (:func:`write_message`, :func:`read_message`) on two
dedicated pipes per worker (``pass_fds``), never the worker's stdout, which goes to the
parent's stderr, as its stderr does. A worker exits at EOF of its input pipe, so it does not
outlive its parent; the pool is closed at exit (``atexit``).

Parent to worker: ``("job", payload)`` with ``payload = pickle.dumps((function, args,
y_part, span_part))``; the worker calls ``function(*args, y_part, span_part, progress)`` and
answers ``("progress", finished, total)`` per chunk, then one of ``("done", result,
compile seconds)`` (what the job spent compiling there, :mod:`geodesic.runtime._compile_clock`),
``("error", pickled exception or None, traceback text)`` (the function raised) or
``("unusable", traceback text)`` (the payload did not unpickle there, e.g. a class defined in
the parent's ``__main__``).
"""

from __future__ import annotations

import atexit
import json
import os
import pickle
import struct
import subprocess
import sys
import threading

from ._compile_cache import worker_environment

_LENGTH = struct.Struct("<Q")

#: seconds a closing worker gets to exit after EOF before it is killed
CLOSE_TIMEOUT = 2.0

_BOOTSTRAP = """\
import json, os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_IGN)
try:
    os.sched_setaffinity(0, {{{cpu}}})
except (OSError, AttributeError):
    pass
sys.path[:] = json.loads(sys.argv[1])
from geodesic.runtime._worker_main import serve
serve({read_fd}, {write_fd})
"""


class WorkerLost(Exception):
    """A worker died, or its pipes broke: the part it had is to be traced elsewhere."""


class WorkerError(RuntimeError):
    """The traced function raised in a worker; the message carries the worker's traceback."""


def write_message(stream, message) -> None:
    """Write ``message`` to the binary ``stream`` as an 8-byte length and a pickle."""
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)))
    stream.write(data)
    stream.flush()


def read_message(stream):
    """The next message on the binary ``stream``; EOFError at its end (or a cut message)."""
    header = stream.read(_LENGTH.size)
    if len(header) < _LENGTH.size:
        raise EOFError("worker pipe closed")
    (length,) = _LENGTH.unpack(header)
    data = stream.read(length)
    if len(data) < length:
        raise EOFError("worker pipe closed mid-message")
    return pickle.loads(data)


class Worker:
    """One worker process pinned to CPU ``cpu``, with its two pipes."""

    def __init__(self, cpu: int):
        self.cpu = int(cpu)
        to_worker_read, to_worker_write = os.pipe()
        from_worker_read, from_worker_write = os.pipe()
        env = dict(
            os.environ, NPROC="1", JAX_PLATFORMS="cpu", JAX_ENABLE_X64="1", **worker_environment()
        )  # the parent's on-disk program cache, if any
        code = _BOOTSTRAP.format(cpu=self.cpu, read_fd=to_worker_read, write_fd=from_worker_write)
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-c", code, json.dumps(sys.path)],
                env=env,
                pass_fds=(to_worker_read, from_worker_write),
                stdin=subprocess.DEVNULL,
                stdout=sys.__stderr__.fileno() if sys.__stderr__ else subprocess.DEVNULL,
            )
        except BaseException:
            for fd in (to_worker_read, to_worker_write, from_worker_read, from_worker_write):
                os.close(fd)
            raise
        os.close(to_worker_read)
        os.close(from_worker_write)
        self.inbox = os.fdopen(to_worker_write, "wb")  # the worker's input
        self.outbox = os.fdopen(from_worker_read, "rb")  # what the worker says
        self.broken = False

    @property
    def pid(self) -> int:
        return self.process.pid

    def run(self, payload: bytes, progress=None):
        """Send one job (a pickled payload), relay its progress, return (its result, the
        seconds the job spent compiling there).

        Raises :class:`WorkerLost` if the worker is dead or dies (it is then marked broken)
        or could not load the payload (it stays usable), :class:`WorkerError` if the
        function raised there."""
        if self.broken or self.process.poll() is not None:
            self.broken = True
            raise WorkerLost(f"worker {self.pid} had exited (code {self.process.poll()})")
        self._io(write_message, self.inbox, ("job", payload))
        while True:
            message = self._io(read_message, self.outbox)
            kind = message[0]
            if kind == "progress":
                if progress is not None:  # its exceptions (^C included) are the caller's
                    progress(message[1], message[2])
            elif kind == "done":
                return message[1], float(message[2])
            elif kind == "error":
                cause = _loads_or_none(message[1])
                raise WorkerError(f"in worker process {self.pid}:\n{message[2]}") from cause
            elif kind == "unusable":
                raise WorkerLost(f"worker {self.pid} could not load the job:\n{message[1]}")
            else:
                self.broken = True
                raise WorkerLost(f"worker {self.pid}: unexpected message {kind!r}")

    def _io(self, function, *args):
        """``function(*args)`` on a pipe; a broken pipe or cut message marks the worker broken
        (the protocol is out of step) and raises :class:`WorkerLost`."""
        try:
            return function(*args)
        except (OSError, EOFError, ValueError, pickle.UnpicklingError, struct.error) as exc:
            # ValueError: a stream closed under us
            self.broken = True
            raise WorkerLost(
                f"worker {self.pid} lost ({type(exc).__name__}: {exc}; exit "
                f"code {self.process.poll()})"
            ) from exc

    def close(self, kill: bool = False) -> None:
        """EOF to the worker (it exits), or SIGKILL; reap it and close the pipes."""
        if kill:
            self.process.kill()
        try:
            self.inbox.close()
        except OSError:
            pass
        try:
            self.process.wait(timeout=CLOSE_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        try:
            self.outbox.close()
        except OSError:
            pass


def _loads_or_none(data):
    try:
        return None if data is None else pickle.loads(data)
    except Exception:  # the exception's class may not exist here
        return None


class WorkerPool:
    """Workers started on demand and kept (with their compiled programs) across calls.

    Worker k is pinned to the k-th CPU of the parent's affinity mask (wrapping around).
    :meth:`acquire` hands the first ``count`` workers to one caller at a time; a second
    caller meanwhile gets None (and traces in threads) instead of interleaving messages.
    """

    def __init__(self):
        self.workers: list[Worker] = []
        self.lock = threading.Lock()
        self.owner = os.getpid()
        try:
            self.cpus = sorted(os.sched_getaffinity(0))
        except AttributeError:  # not on Linux
            self.cpus = list(range(os.cpu_count() or 1))

    def acquire(self, count: int):
        """``count`` workers (replacing those found broken in an earlier call, starting
        missing ones), with the pool locked until :meth:`release`; None if another caller
        holds the pool. A worker that died since is found by :meth:`Worker.run` (its part is
        then traced in the parent, with a warning) and replaced on the next call."""
        if not self.lock.acquire(blocking=False):
            return None
        try:
            for k, worker in enumerate(self.workers):
                if worker.broken:
                    worker.close(kill=True)
                    self.workers[k] = Worker(self.cpus[k % len(self.cpus)])
            while len(self.workers) < count:
                self.workers.append(Worker(self.cpus[len(self.workers) % len(self.cpus)]))
        except BaseException:
            self.lock.release()
            raise
        return self.workers[:count]

    def release(self) -> None:
        self.lock.release()

    def abort(self) -> None:
        """Kill every worker now (an interrupted call): they are restarted on the next."""
        for worker in self.workers:
            worker.broken = True
            try:
                worker.process.kill()
            except OSError:
                pass
        for worker in self.workers:
            worker.process.wait()

    def close(self) -> None:
        """Stop all workers (EOF, then SIGKILL after ``CLOSE_TIMEOUT`` s)."""
        workers, self.workers = self.workers, []
        for worker in workers:
            try:
                worker.inbox.close()
            except OSError:
                pass
        for worker in workers:
            worker.close()

    def pids(self) -> list[int]:
        """Process ids of the workers started so far (live or not)."""
        return [worker.pid for worker in self.workers]


_POOL: WorkerPool | None = None
_POOL_LOCK = threading.Lock()


def shared_pool() -> WorkerPool:
    """This process's pool (a forked child gets a fresh one, not its parent's pipes)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None or _POOL.owner != os.getpid():
            _POOL = WorkerPool()
        return _POOL


def worker_pids() -> list[int]:
    """Process ids of this process's tracing workers (empty when none was started)."""
    return [] if _POOL is None or _POOL.owner != os.getpid() else _POOL.pids()


def shutdown_workers() -> None:
    """Stop this process's tracing workers (they restart on the next call that needs them)."""
    if _POOL is not None and _POOL.owner == os.getpid():
        _POOL.close()


atexit.register(shutdown_workers)
