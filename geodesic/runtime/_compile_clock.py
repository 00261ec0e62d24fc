"""Seconds spent compiling jax programs, for a render's ``compile_seconds``.

jax reports every XLA compile (or load from the on-disk cache) of this process as a
``/jax/core/compile/backend_compile_duration`` event; :func:`seconds` is their running sum
since the listener was installed. A tracing worker process (:mod:`geodesic.runtime._workers`) sums
its own and sends, with each job's result, what the job spent compiling; the parent adds the
longest of a parallel trace's parts (:func:`add`), since the parts compile at the same time on
their own cores. What a render reports is the difference of :func:`seconds` over the render:
the compile time on its critical path, give or take compiles that overlap in the parent's
threads (they add up here).

Tracing to a jaxpr and lowering to MLIR are left out: their events nest (a jitted function
traced inside another records its own) and they are small beside XLA's compile.
"""

from __future__ import annotations

import threading

import jax.monitoring

#: jax's event for one backend compile (jax._src.dispatch.BACKEND_COMPILE_EVENT)
BACKEND_COMPILE_EVENT = "/jax/core/compile/backend_compile_duration"

_lock = threading.Lock()
_seconds = 0.0
_installed = False


def _listener(event: str, duration: float, **_metadata) -> None:
    if event == BACKEND_COMPILE_EVENT:
        add(duration)


def install() -> None:
    """Start summing this process's compile events (idempotent)."""
    global _installed
    with _lock:
        if _installed:
            return
        _installed = True
    jax.monitoring.register_event_duration_secs_listener(_listener)


def add(duration: float) -> None:
    """Count ``duration`` seconds of compiling (e.g. a worker's, reported with its part)."""
    global _seconds
    with _lock:
        _seconds += float(duration)


def seconds() -> float:
    """Seconds of compiling counted so far in this process (installs the listener)."""
    install()
    with _lock:
        return _seconds
