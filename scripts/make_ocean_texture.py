"""Generate scenes/data/ocean_planet.png: a procedural ocean planet for the showcase scenes.

A 512 x 256 equirectangular map (the sphere's uv, scenes/textures: row 0 the +z pole, u = 0
the meridian through +x, longitude increasing to the right): deep-blue oceans, green-brown
continents and white polar caps, from a few octaves of smooth value noise evaluated on the
unit sphere itself (3-D lattice noise at each texel's direction, so the map has no seam at
u = 0 = 1 and no pinching at the poles). numpy only for the noise; Pillow writes the PNG.

The colours are posterised into a small fixed palette (an 8-bit palette PNG, sRGB), which
keeps the file small (about 40 kB). Deterministic: a fixed seed, so running it again
rewrites the same bytes.

Usage::

    .venv/bin/python scripts/make_ocean_texture.py            # writes scenes/data/ocean_planet.png
    .venv/bin/python scripts/make_ocean_texture.py -o map.png --seed 7

In a scene (Lambertian reflectance in linear RGB; the loader decodes the sRGB PNG)::

    [bsdfs.planet]
    type = "lambertian"
    reflectance = { type = "bitmap", file = "../data/ocean_planet.png" }   # from scenes/presets/
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

WIDTH, HEIGHT = 512, 256
SEED = 20240611
#: the share of the surface that is land
LAND_FRACTION = 0.3
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "scenes" / "data" / "ocean_planet.png"

#: sRGB palette ramps (8-bit): ocean from deep to shallow, land from lowland to highland
OCEAN = np.array(
    [
        [5, 14, 52],
        [7, 20, 66],
        [9, 27, 80],
        [12, 35, 95],
        [16, 45, 112],
        [21, 57, 128],
        [28, 71, 144],
        [38, 88, 160],
    ]
)
LAND = np.array(
    [
        [52, 98, 42],
        [64, 108, 46],
        [78, 116, 50],
        [96, 120, 56],
        [114, 118, 62],
        [128, 112, 70],
        [140, 118, 86],
        [156, 146, 130],
    ]
)
ICE = np.array([[236, 240, 244], [210, 222, 232]])


def directions(width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """Unit vectors (H, W, 3) at the texel centres: theta = (j + 1/2) pi / H from +z (row j),
    phi = (i + 1/2) 2 pi / W from +x (column i), the sphere's uv."""
    theta = (np.arange(height) + 0.5) * np.pi / height
    phi = (np.arange(width) + 0.5) * 2.0 * np.pi / width
    theta, phi = np.meshgrid(theta, phi, indexing="ij")
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


def value_noise(points: np.ndarray, frequency: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth 3-D value noise in [0, 1] at ``points`` (..., 3) in [-1, 1]^3: random values on
    a lattice of ``frequency`` cells per unit, blended with the quintic fade 6t^5 - 15t^4 +
    10t^3 (C2-smooth)."""
    cells = 2 * frequency + 2
    lattice = rng.random((cells, cells, cells))
    p = (points + 1.0) * frequency
    base = np.floor(p).astype(np.int64)
    t = p - base
    fade = t * t * t * (t * (6.0 * t - 15.0) + 10.0)
    out = np.zeros(points.shape[:-1])
    for corner in np.ndindex(2, 2, 2):
        offset = np.array(corner)
        index = np.clip(base + offset, 0, cells - 1)
        weight = np.prod(np.where(offset == 1, fade, 1.0 - fade), axis=-1)
        out += weight * lattice[index[..., 0], index[..., 1], index[..., 2]]
    return out


def fractal_noise(points, rng, octaves=(2, 4, 8, 16, 32, 64)) -> np.ndarray:
    """Octaves of :func:`value_noise`, amplitude halving per octave, normalised to [0, 1]."""
    total = np.zeros(points.shape[:-1])
    amplitude, norm = 1.0, 0.0
    for frequency in octaves:
        total += amplitude * value_noise(points, frequency, rng)
        norm += amplitude
        amplitude *= 0.5
    return total / norm


def _ramp(palette, x):
    """Palette index into ``palette`` for x in [0, 1] (posterised)."""
    return np.clip((x * len(palette)).astype(np.int64), 0, len(palette) - 1)


def make_texture(seed: int = SEED, width: int = WIDTH, height: int = HEIGHT):
    """(indices (H, W) uint8, palette (K, 3) uint8) of the planet map."""
    rng = np.random.default_rng(seed)
    d = directions(width, height)
    elevation = fractal_noise(d, rng)
    moisture = fractal_noise(d, rng, octaves=(3, 6, 12))
    ice_noise = fractal_noise(d, rng, octaves=(4, 8, 16))
    sea_level = np.quantile(elevation, 1.0 - LAND_FRACTION)
    land = elevation >= sea_level
    depth = np.clip((sea_level - elevation) / (sea_level - elevation.min()), 0.0, 1.0)
    height_above = np.clip((elevation - sea_level) / (elevation.max() - sea_level), 0.0, 1.0)
    # ocean: shallow near the coasts (the square root widens the shelves), deep far out
    ocean_index = len(OCEAN) - 1 - _ramp(OCEAN, np.sqrt(depth))
    # land: wetter lowlands green, dry or high ground brown, the highest peaks grey
    dryness = np.clip(0.65 * height_above**0.7 + 0.6 * (0.5 - moisture), 0.0, 0.999)
    land_index = _ramp(LAND, dryness)
    # polar caps above |latitude| ~ 68-78 deg, ragged edges; sea ice a shade darker
    polar = np.abs(d[..., 2]) > 0.95 + 0.12 * (ice_noise - 0.5)
    ice_index = np.where(land, 0, 1)
    palette = np.concatenate([OCEAN, LAND, ICE]).astype(np.uint8)
    indices = np.where(land, len(OCEAN) + land_index, ocean_index)
    indices = np.where(polar, len(OCEAN) + len(LAND) + ice_index, indices)
    return indices.astype(np.uint8), palette


def write_png(path, indices, palette) -> None:
    """An 8-bit palette PNG (deterministic bytes: no timestamps, fixed compression)."""
    from PIL import Image

    image = Image.fromarray(indices, mode="P")
    flat = palette.reshape(-1).tolist()
    image.putpalette(flat + [0] * (768 - len(flat)))
    image.save(path, format="PNG", optimize=True)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    indices, palette = make_texture(args.seed)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    write_png(args.output, indices, palette)
    land = np.isin(indices, np.arange(len(OCEAN), len(OCEAN) + len(LAND))).mean()
    print(
        f"wrote {args.output} ({args.output.stat().st_size} bytes, {WIDTH} x {HEIGHT}, "
        f"land {land:.0%})"
    )


if __name__ == "__main__":
    main()
