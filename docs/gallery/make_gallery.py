"""Render the gallery's showcase previews: docs/gallery/<preset>.png (small, committed).

    .venv/bin/python docs/gallery/make_gallery.py [NAME ...]

Each preset is rendered at a preview size and sample count (the shipped presets are larger),
tone-mapped to an sRGB PNG with the exposure given below, and its render time printed. The
compile cache of the command line is used, so a second run compiles little.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import geodesic
import scenes
from geodesic import write_png
from geodesic.runtime import enable_compile_cache

#: preset -> (width, height, spp, exposure in stops)
SHOWCASES = {
    "cornell_black_hole": (96, 96, 16, 0.0),
    "miller_planet": (320, 180, 4, 2.0),
    "saturn_wormhole": (128, 72, 16, 1.0),
}


def main(names) -> None:
    enable_compile_cache()
    out = Path(__file__).resolve().parent
    for name in names or SHOWCASES:
        width, height, spp, exposure = SHOWCASES[name]
        scene = scenes.load(
            name,
            overrides=[f"camera.width={width}", f"camera.height={height}", f"render.spp={spp}"],
        )
        started = time.perf_counter()
        image = geodesic.render(scene)
        seconds = time.perf_counter() - started
        write_png(out / f"{name}.png", image.rgb, exposure_stops=exposure)
        print(
            f"{name}: {width}x{height}, {spp} spp, {seconds:.1f} s "
            f"({image.metadata['compile_seconds']:.1f} s compiling)",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:])
