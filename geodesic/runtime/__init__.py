"""How work runs: padded batches, threads, worker processes, the on-disk compile cache and the
compile clock. Imports no other layer of ``geodesic``.
"""

from ._compile_cache import enable_compile_cache as enable_compile_cache
from ._workers import shutdown_workers as shutdown_workers
from ._workers import worker_pids as worker_pids
