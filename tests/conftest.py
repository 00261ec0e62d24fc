import atexit
import gc
import os
import shutil
import tempfile

# One on-disk program cache for the whole test run, empty when the run starts (as in CI) and
# removed when it ends: the test modules compile many of the same programs (jax's in-memory
# caches are dropped after each module, below), and the command-line subprocesses and
# tracing workers the tests start read it too (they inherit $BEAMTRACER_CACHE_DIR). A run
# may name its own place, or "off", in $BEAMTRACER_CACHE_DIR.
if "BEAMTRACER_CACHE_DIR" not in os.environ:
    _RUN_CACHE = tempfile.mkdtemp(prefix="beamtracer-test-xla-")
    os.environ["BEAMTRACER_CACHE_DIR"] = _RUN_CACHE
    atexit.register(shutil.rmtree, _RUN_CACHE, ignore_errors=True)

import jax
import pytest

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

from geodesic.runtime._compile_cache import enable_compile_cache  # noqa: E402

enable_compile_cache()


@pytest.fixture(autouse=True, scope="module")
def _free_compiled_programs():
    """Drop jax's compiled programs after each test module. Every XLA CPU executable keeps
    its own memory mappings: the whole suite in one process reached the kernel's limit of
    65530 mappings (vm.max_map_count) and XLA segfaulted while compiling (a module's tests
    share their programs; other modules rarely do). Three modules left 7948 mappings without
    this, 1114 with it, in the same time."""
    yield
    jax.clear_caches()
    gc.collect()


@pytest.fixture
def empty_compile_cache(tmp_path):
    """Point this process's on-disk program cache at an empty folder for one test (one that
    measures compiling: the run's shared cache would turn its compiles into loads)."""
    from jax._src import compilation_cache

    before = jax.config.jax_compilation_cache_dir
    compilation_cache.reset_cache()
    jax.config.update("jax_compilation_cache_dir", str(tmp_path))
    yield tmp_path
    compilation_cache.reset_cache()
    jax.config.update("jax_compilation_cache_dir", before)
