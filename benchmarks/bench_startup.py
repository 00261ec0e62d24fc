"""Benchmark: time to the first picture, whole processes (issue 14).

Measures, each in a fresh process of this interpreter: ``import jax`` (the floor under any
engine import), ``import scenes, geodesic``, ``beamtracer --help`` and ``presets``, and
``beamtracer render`` of ``benchmarks/kerr_disk_256.toml`` (Kerr a = 0.9, disk, beams,
256x256) with an empty compile cache (cold) and again with the cache it left (warm). Prints
wall seconds and each figure as a ratio to ``import jax`` measured in the same run (the machine
is shared and noisy: compare ratios, not seconds).

    python benchmarks/bench_startup.py [--repeat N] [--size N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENE = Path(__file__).resolve().parent / "kerr_disk_256.toml"
CLI = [sys.executable, "-c", "import sys; from scenes.cli import main; sys.exit(main())"]


def _wall(command, env=None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, env=env, capture_output=True, text=True)
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each short command")
    parser.add_argument("--size", type=int, default=256, help="image width and height")
    args = parser.parse_args(argv)
    short = {
        "import jax": [sys.executable, "-c", "import jax"],
        "import scenes, geodesic": [sys.executable, "-c", "import scenes, geodesic"],
        "beamtracer --help": CLI + ["--help"],
        "beamtracer presets": CLI + ["presets"],
    }
    rows = {name: min(_wall(cmd) for _ in range(args.repeat)) for name, cmd in short.items()}
    with tempfile.TemporaryDirectory() as folder:
        env = dict(os.environ, BEAMTRACER_CACHE_DIR=str(Path(folder) / "cache"))
        size = [f"--width={args.size}", f"--height={args.size}"]
        render = CLI + ["render", str(SCENE), "-o", str(Path(folder) / "out.exr"), "-q", *size]
        rows[f"render {args.size}x{args.size}, cold cache"] = _wall(render, env)
        rows[f"render {args.size}x{args.size}, warm cache"] = _wall(render, env)
    floor = rows["import jax"]
    print(f"{'what':<36} {'seconds':>8} {'/ import jax':>13}")
    for name, seconds in rows.items():
        print(f"{name:<36} {seconds:8.2f} {seconds / floor:13.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
