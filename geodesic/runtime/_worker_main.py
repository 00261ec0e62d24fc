"""The loop of a tracing worker process (started by :mod:`geodesic.runtime._workers`).

Reads jobs from the pipe ``read_fd`` until EOF (the parent closed it or died) and answers on
``write_fd``; the protocol is in :mod:`geodesic.runtime._workers`. A job's function runs here
exactly as it would in the parent (``function(*args, y_part, span_part, progress)``), so a part's
results are those of a thread of the parent, bitwise. Compiled programs stay in this process
between jobs.
"""

from __future__ import annotations

import os
import pickle
import traceback

import jax

from . import _compile_clock
from ._workers import read_message, write_message

jax.config.update("jax_enable_x64", True)


def _pickled_or_none(exc):
    try:
        return pickle.dumps(exc, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # an exception with unpicklable state: the traceback text remains
        return None


def serve(read_fd: int, write_fd: int) -> None:
    """Answer jobs until EOF on ``read_fd`` (or a broken ``write_fd``: the parent is gone)."""
    inbox = os.fdopen(read_fd, "rb")
    outbox = os.fdopen(write_fd, "wb")

    def report(finished, total):
        write_message(outbox, ("progress", int(finished), int(total)))

    try:
        while True:
            try:
                kind, payload = read_message(inbox)
            except EOFError:
                return
            if kind != "job":
                continue
            try:
                function, args, y_part, span_part = pickle.loads(payload)
            except Exception:
                write_message(outbox, ("unusable", traceback.format_exc()))
                continue
            compiled_before = _compile_clock.seconds()
            try:
                result = function(*args, y_part, span_part, report)
            except Exception as exc:
                write_message(outbox, ("error", _pickled_or_none(exc), traceback.format_exc()))
                continue
            write_message(outbox, ("done", result, _compile_clock.seconds() - compiled_before))
    except BrokenPipeError:
        return
