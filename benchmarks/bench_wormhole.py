"""Benchmark: Interstellar's wormhole (the ``interstellar_wormhole`` preset) on the fast path.

1920 x 1080 by default, beams on, two skies: the preset's procedural ones (stars above, grid
below) or, with ``--image-skies``, two generated equirectangular textures (EWA-filtered image
skies). Reports apart: the 1-D table (built once per camera distance and metric, then
cached), the first frame (jit compilation of the lookup and the sky filters), and the
per-frame time once both are warm (the target: under 10 s a frame after the table is built),
with the status histogram and peak memory (ru_maxrss).

    .venv/bin/python benchmarks/bench_wormhole.py --width 480 --height 270
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import geodesic  # noqa: E402
import scenes  # noqa: E402
from geodesic import write_exr  # noqa: E402
from geodesic.rendering import spherical_table_for  # noqa: E402


def texture(width, height, hue):
    """A test panorama (height, width, 3): a 16 x 8 checkerboard over a hue gradient."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    uu, vv = np.meshgrid(u, v)
    check = ((np.floor(uu * 16) + np.floor(vv * 8)) % 2)[..., None]
    base = np.stack([0.5 + 0.5 * np.cos(2 * np.pi * (uu + hue + k / 3)) for k in range(3)], -1)
    return base * (0.3 + 0.7 * check) * (0.2 + 0.8 * np.sin(np.pi * vv))[..., None]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--frames", type=int, default=2, help="warm frames to time")
    parser.add_argument(
        "--image-skies",
        action="store_true",
        help="two generated 2048 x 1024 EXR panoramas instead of the procedural skies",
    )
    opts = parser.parse_args()
    overrides = [f"camera.width={opts.width}", f"camera.height={opts.height}", "render.beams=true"]
    with tempfile.TemporaryDirectory() as folder:
        tree = None
        if opts.image_skies:
            paths = []
            for name, hue in (("upper", 0.0), ("lower", 0.5)):
                path = Path(folder) / f"{name}.exr"
                rgb = texture(2048, 1024, hue)
                write_exr(path, {c: rgb[..., i] for i, c in enumerate("RGB")}, {})
                paths.append(str(path))
            tree = scenes.load("interstellar_wormhole").source
            tree["sky"] = {
                "upper": {"type": "image", "path": paths[0]},
                "lower": {"type": "image", "path": paths[1]},
            }
        scene = scenes.load(tree or "interstellar_wormhole", overrides=overrides)
        sky_kind = "image" if opts.image_skies else "procedural (stars / grid)"
        print(
            f"interstellar_wormhole {opts.width}x{opts.height}, beams, {sky_kind} skies, "
            f"{jax.device_count()} {jax.devices()[0].platform} device(s)"
        )
        t0 = time.perf_counter()
        table, table_seconds = spherical_table_for(scene.spacetime, scene.camera)
        print(
            f"table: {table_seconds:.2f} s ({table.n_nodes} nodes); "
            f"{time.perf_counter() - t0:.2f} s with the call"
        )
        t0 = time.perf_counter()
        image = geodesic.render(scene)
        print(f"first frame (compile + render): {time.perf_counter() - t0:.2f} s")
        times = []
        for _ in range(opts.frames):
            t0 = time.perf_counter()
            image = geodesic.render(scene)
            times.append(time.perf_counter() - t0)
        status, counts = np.unique(image.channels["status"], return_counts=True)
        hist = ", ".join(f"{int(s)}:{int(c)}" for s, c in zip(status, counts))
        n = opts.width * opts.height
        best = min(times)
        print(
            f"per frame (table cached, compiled): best {best:.2f} s, mean "
            f"{np.mean(times):.2f} s over {len(times)} -> {1e6 * best / n:.2f} us per pixel; "
            f"status {hist}"
        )
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory (maxrss) {rss:.0f} MiB")


if __name__ == "__main__":
    main()
