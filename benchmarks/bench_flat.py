"""Benchmark: the flat path tracer on the Cornell box (issue 2).

    python benchmarks/bench_flat.py [--size 256] [--spp 64]

Prints wall time, paths per second and the JIT compile time apart, and as a same-run
baseline the time of the straight-line intersection of one batch of primary rays
(the cost floor of a path), so the figures can be compared across noisy machines as ratios.
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

import scenes
from geodesic import render
from geodesic.rendering import make_transport


def _primary_ray_baseline(scene, n: int = 1 << 16, repeats: int = 5) -> float:
    """Seconds per ray of one nearest-hit query of primary rays (same machine, same run)."""
    transport = make_transport(scene)
    rng = np.random.default_rng(0)
    xy = jnp.asarray(rng.uniform(0, 1, (n, 2)) * [scene.camera.width, scene.camera.height])
    trace = jax.jit(lambda c, t, xy: t.trace(*c.generate_rays(xy), 0.0).t)
    trace(scene.camera, transport, xy).block_until_ready()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        trace(scene.camera, transport, xy).block_until_ready()
        best = min(best, time.perf_counter() - t0)
    return best / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    args = parser.parse_args()
    scene = scenes.load(
        "cornell_box",
        overrides=[
            f"camera.width={args.size}",
            f"camera.height={args.size}",
            f"render.spp={args.spp}",
        ],
    )
    baseline = _primary_ray_baseline(scene)
    image = render(scene)
    meta = image.metadata
    trace_seconds = meta["render_seconds"] - meta["compile_seconds"]
    result = {
        "scene": "cornell_box",
        "size": args.size,
        "spp": args.spp,
        "paths": meta["paths"],
        "compile_seconds": round(meta["compile_seconds"], 2),
        "render_seconds_without_compile": round(trace_seconds, 2),
        "paths_per_second": round(meta["paths"] / trace_seconds),
        "primary_ray_query_us": round(baseline * 1e6, 4),
        "path_cost_in_primary_queries": round(trace_seconds / meta["paths"] / baseline, 1),
        "mean_rgb": [round(float(v), 5) for v in image.rgb.reshape(-1, 3).mean(axis=0)],
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
