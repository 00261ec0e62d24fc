"""The same small Kerr frame on the jax and torch backends: wall time ratio torch / jax.

Run: ``.venv/bin/python benchmarks/bench_backends.py [--size 64] [--spin 0.9]``.

A ZAMO pinhole camera at r = 15 M (Boyer-Lindquist, equator, 50 deg field of view) traces
size x size rays (no beams) to the horizon or the escape sphere (r = 1e3 M) with the default
settings (dopri5, rtol 1e-10, atol 1e-12) on both backends, in one run. jax is timed twice
(the first run includes compilation); torch has no compilation.

Why they differ: the jax backend steps every ray with its own step size in one compiled
loop, and refills finished slots with waiting rays, so a ray costs its own number of steps;
torchdiffeq steps the batch with one shared step size (the hardest active ray's), and every
step is dispatched from Python op by op, so the frame costs (steps of its hardest ray) x
(batch evaluation + Python overhead). See ``geodesic/rays/_backend_torch.py``.

Threads: torch runs with ``--torch-threads 1`` by default. Its elementwise ops on a few
thousand rays gain little from intra-op threads, and on a machine whose cores are shared its
OpenMP threads wait on each other: on this 2-core box under load, 2 threads made the 16 x 16
frame 10 s -> 94-127 s and the 64 x 64 one 82 s -> 738 s (torch / jax 237).

Measured (2-core CPU shared with other jobs, load ~3, 64 x 64, a/M = 0.9, rerun with
the torch backend's render support): jax 8.5 s with compile, 2.3 s compiled (558 us/ray,
310 steps/ray mean, 900 max); torch 82 s with 1 thread (20 ms/ray, 3006 shared steps per
ray mean, 4110 max); statuses agree on 100% of rays; ratio torch / jax = 36 (was 40).
The ratio is ~10x the steps (3006 shared vs 310 own per ray) times ~4x the cost of a
Python-dispatched step over a compiled one.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import torch  # noqa: E402

import metrics  # noqa: E402
from geodesic import (  # noqa: E402
    Stops,  # noqa: E402
    TraceSettings,  # noqa: E402
    observer_beams,  # noqa: E402
    to_numpy,
    trace,
)


def frame_beams(metric, size, r_camera=15.0, fov=math.radians(50.0)):
    half = math.tan(0.5 * fov)
    u = np.linspace(-half, half, size)
    uu, vv = np.meshgrid(u, u, indexing="xy")
    view = np.stack([-np.ones_like(uu), -vv, uu], -1).reshape(-1, 3)
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    x = jnp.asarray(np.tile([0.0, r_camera, 0.5 * math.pi, 0.0], (len(view), 1)))
    return observer_beams(metric, x, jnp.asarray(view), tetrad=metric.zamo_tetrad(x))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--spin", type=float, default=0.9)
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="torch intra-op threads (default 1: see the module docstring)",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(args.torch_threads)
    metric = metrics.Kerr(spin=args.spin)
    beams = frame_beams(metric, args.size)
    stops, settings = Stops(r_escape=1e3), TraceSettings(beams=False)
    timings, hits = {}, {}
    for label, backend in (("jax (with compile)", "jax"), ("jax", "jax"), ("torch", "torch")):
        start = time.perf_counter()
        hits[backend] = to_numpy(trace(metric, beams, stops, settings, backend=backend))
        timings[label] = time.perf_counter() - start
    n = args.size**2
    for label, seconds in timings.items():
        print(f"{label:20s} {seconds:8.2f} s  {1e6 * seconds / n:9.1f} us/ray")
    steps_jax = hits["jax"].steps.astype(float)
    steps_torch = hits["torch"].steps.astype(float)
    print(
        f"steps per ray: jax mean {steps_jax.mean():.0f} max {steps_jax.max():.0f}; "
        f"torch (shared) mean {steps_torch.mean():.0f} max {steps_torch.max():.0f}"
    )
    same = np.mean(hits["jax"].status == hits["torch"].status)
    print(f"statuses agree on {100 * same:.2f}% of rays")
    print(f"ratio torch / jax (compiled): {timings['torch'] / timings['jax']:.1f}")


if __name__ == "__main__":
    main()
