import gc
import os

# the tests compile in memory only: the command line's on-disk program cache
# (geodesic._compile_cache) stays off unless a run asks for it
os.environ.setdefault("BEAMTRACER_CACHE_DIR", "off")

import jax
import pytest

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")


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
