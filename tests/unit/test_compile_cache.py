"""The on-disk program cache of the command line (geodesic.runtime._compile_cache)."""

import subprocess
import sys

from geodesic.runtime import _compile_cache


def test_the_environment_chooses_the_place_or_turns_it_off(monkeypatch, tmp_path):
    monkeypatch.setenv("BEAMTRACER_CACHE_DIR", str(tmp_path / "here"))
    assert _compile_cache.default_cache_dir() == tmp_path / "here"
    for off in ("off", "OFF", "", "0", "none"):
        monkeypatch.setenv("BEAMTRACER_CACHE_DIR", off)
        assert _compile_cache.default_cache_dir() is None
        assert _compile_cache.enable_compile_cache() is None
    monkeypatch.delenv("BEAMTRACER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _compile_cache.default_cache_dir() == tmp_path / "xdg" / "beamtracer" / "xla"


def test_a_second_process_loads_what_the_first_compiled(tmp_path):
    # in fresh processes (the cache is process-wide jax state): the first compiles and writes
    # the program, the second finds it (jax's cache-hit counter), and the workers would be
    # told the same place
    code = f"""
import jax
from jax._src import monitoring
from geodesic.runtime._compile_cache import enable_compile_cache, worker_environment
hits = []
monitoring.register_event_listener(lambda name, **kw: hits.append(name))
enable_compile_cache({str(tmp_path)!r})
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
print(float(jax.jit(lambda x: jax.numpy.sin(x) * 3.0 + x ** 2)(0.5)))
print(sum(name == "/jax/compilation_cache/cache_hits" for name in hits))
print(worker_environment()["JAX_COMPILATION_CACHE_DIR"])
"""
    runs = [
        subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            timeout=120,
            env={**__import__("os").environ, "BEAMTRACER_CACHE_DIR": "off"},
        )
        for _ in range(2)
    ]
    for run in runs:
        assert run.returncode == 0, run.stderr
    first, second = (run.stdout.split() for run in runs)
    assert first[0] == second[0]  # same value either way
    assert first[1] == "0" and int(second[1]) >= 1
    assert first[2] == str(tmp_path)
    assert any(tmp_path.iterdir())
