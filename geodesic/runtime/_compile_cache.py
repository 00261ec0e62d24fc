"""An on-disk cache of compiled XLA programs, for the command line and its worker processes.

A curved render compiles about a dozen programs, 20-40 s on a 2-core machine, and every
tracing worker process (:mod:`geodesic.runtime._workers`) compiles its own copies on its one core.
jax's persistent compilation cache keeps them on disk, keyed by the program, the compile
options and the jax/XLA version (so a code change can never load a stale program). Measured:
the first trace of a 64x64 Kerr frame of beams, 29.6 s in a fresh process, 9.1 s with the
cache filled by an earlier process (what is left is jax's tracing and lowering, which is not
cached); the programs take about 2 MB.

The command line turns it on (``beamtracer render``/``validate``); a library user may call
:func:`enable_compile_cache`. Workers follow their parent: they are started with the parent's
cache settings. The place is ``$BEAMTRACER_CACHE_DIR``, else ``$XDG_CACHE_HOME/beamtracer/xla``,
else ``~/.cache/beamtracer/xla``; ``BEAMTRACER_CACHE_DIR=off`` turns it off.
"""

from __future__ import annotations

import os
from pathlib import Path

import jax

#: compiles shorter than this (seconds) are not written to the cache (not worth a file)
MIN_COMPILE_SECONDS = 0.5


def default_cache_dir() -> Path | None:
    """The cache directory the environment asks for, or None (``BEAMTRACER_CACHE_DIR=off``)."""
    chosen = os.environ.get("BEAMTRACER_CACHE_DIR")
    if chosen is not None:
        return None if chosen.strip().lower() in ("", "off", "0", "none") else Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "beamtracer" / "xla"


def enable_compile_cache(path: str | os.PathLike | None = None) -> Path | None:
    """Keep this process's compiled programs (and its workers') in ``path`` (default:
    :func:`default_cache_dir`); returns the directory, or None if caching is off or the
    directory cannot be made (then nothing changes: compiling still works)."""
    directory = Path(path) if path is not None else default_cache_dir()
    if directory is None:
        return None
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    jax.config.update("jax_compilation_cache_dir", str(directory))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_SECONDS)
    return directory


def worker_environment() -> dict[str, str]:
    """Environment variables that give a worker process this process's cache settings (jax
    reads its options from ``JAX_*`` variables at import); empty when caching is off."""
    directory = jax.config.jax_compilation_cache_dir
    if not directory:
        return {}
    return {
        "JAX_COMPILATION_CACHE_DIR": str(directory),
        "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": str(
            jax.config.jax_persistent_cache_min_compile_time_secs
        ),
    }
