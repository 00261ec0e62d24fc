"""Benchmark: one frame of the ``gargantua`` preset through ``geodesic.render`` (beams on).

Kerr a = 0.6, ZAMO camera at r = 74.1, theta = 86.57 deg, 40 deg pinhole, 16:9; a thin
blackbody disk (ISCO to 18.7 M, up to ``render.max_crossings`` crossings) and a 20 000-star
field filtered over every beam (scenes/presets/gargantua.toml). Default 1280 x 720, 1 spp.

Reports: the full frame rendered twice in one process: the first render compiles (a frame
builds programs for its batch sizes, its tail batch and its worker processes, so no smaller
warm-up frame builds them all) and the second does not, so the compile time is their
difference (beside it, the first frame's ``compile_seconds``: jax's compile events, the
workers' included); the second frame's wall time, microseconds per beam (pixels x spp; the extra
trace segments of rays that cross the disk are included in the time, not in the count); the
status histogram and mean integrator steps per pixel; peak memory (ru_maxrss, and each
tracing worker's VmHWM). Target: under
2 minutes per 1280 x 720 frame.

    .venv/bin/python benchmarks/bench_gargantua.py --size 160x90
    .venv/bin/python benchmarks/bench_gargantua.py --preset gargantua_physical
"""

from __future__ import annotations

import argparse
import resource
import time

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

from geodesic import render  # noqa: E402
from scenes import load  # noqa: E402

try:
    from geodesic.runtime import worker_pids  # noqa: E402
except ImportError:  # an engine without worker processes (a same-run baseline)

    def worker_pids():
        return []


from _proc import proc_field  # noqa: E402  (benchmarks/ is the script's folder)


def parse_size(text):
    """'WxH' -> (W, H)."""
    width, _, height = text.lower().partition("x")
    return int(width), int(height)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--size",
        type=parse_size,
        default=(1280, 720),
        metavar="WxH",
        help="frame size (default 1280x720)",
    )
    parser.add_argument("--spp", type=int, default=1)
    parser.add_argument("--preset", default="gargantua")
    parser.add_argument("--no-beams", action="store_true", help="point-sampled sky instead")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="extra scene overrides",
    )
    opts = parser.parse_args()
    width, height = opts.size
    common = [f"render.spp={opts.spp}", f"render.beams={str(not opts.no_beams).lower()}"]
    common += opts.overrides

    scene = load(
        opts.preset, overrides=common + [f"camera.width={width}", f"camera.height={height}"]
    )
    t0 = time.perf_counter()
    first = render(scene)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    image = render(scene)
    t_run = time.perf_counter() - t0
    t_compile = t_first - t_run
    n = width * height * opts.spp
    status, counts = np.unique(image.channels["status"].astype(int), return_counts=True)
    hist = ", ".join(f"{s}:{c}" for s, c in zip(status, counts))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    workers = [proc_field(pid, "VmHWM") for pid in worker_pids()]
    print(
        f"{opts.preset}: {width}x{height}, {opts.spp} spp, beams {not opts.no_beams}, "
        f"{jax.device_count()} {jax.default_backend()} device(s)"
    )
    print(
        f"first frame (compile + frame): {t_first:6.2f} s -> compile {t_compile:.2f} s "
        f"(jax's compile events: {first.metadata.get('compile_seconds', float('nan')):.2f} s)"
    )
    print(f"frame wall time:              {t_run:8.2f} s  ({t_run / 60:.2f} min; target < 2 min)")
    print(f"per beam:                     {1e6 * t_run / n:8.1f} us  ({n} beams)")
    print(
        f"steps per pixel (mean, all segments): {image.channels['steps'].mean():.0f}; status {hist}"
    )
    print(
        f"peak memory (maxrss):         {rss:8.0f} MiB"
        + (
            ", workers' " + " + ".join(f"{w:.0f}" for w in workers if w is not None) + " MiB"
            if workers
            else ""
        )
    )


if __name__ == "__main__":
    main()
