"""Regenerate ``validation/data/flat_cornell_spectral.npz``: mitsuba 3's ``scalar_spectral``
and ``scalar_rgb`` renders of ``mi.cornell_box()``, reduced to per-block statistics (a few kB).

Run it with a Python that has mitsuba (not a dependency of beamtracer), e.g.::

    python3.11 -m venv /tmp/mitsuba-venv && /tmp/mitsuba-venv/bin/pip install mitsuba numpy
    /tmp/mitsuba-venv/bin/python validation/make_spectral_reference.py

The stored reference was made with mitsuba 3.9.1 (``mitsuba.__version__`` is written into
the file), numpy only besides. Scene: ``mi.cornell_box()`` as shipped (its reflectances and
emitter are RGB: in the spectral variants mitsuba upsamples reflectances with its Jakob &
Hanika 2019 table and RGB emitters as ``srgb_d65``, the upsampled colour times D65), the
``path`` integrator with max_depth 8 (path segments: our max_depth 7 scatterings), a box
reconstruction filter, the independent sampler, ``SEEDS`` renders of ``SPP`` samples per
pixel at ``WIDTH`` x ``HEIGHT``, film in linear Rec.709 (mitsuba's hdrfilm, rgb). The
``scalar_rgb`` render of the same scene and seeds comes along, so that the check can tell a
difference of the spectral transport from one both of our modes share (the scene, geometry,
camera: ``validation/flat_cornell_spectral.py``).

Stored (float64), for each variant V in ``spectral``, ``rgb``: ``V_block_mean`` (3, B, B): the
mean over the seeds of each BLOCK x BLOCK block's mean radiance, per channel;
``V_block_var``: the variance of that mean (the seeds' sample variance of the block means
over their count); ``V_image_mean`` (3,) and ``V_image_var`` likewise for the whole image;
and the settings (``width``, ``height``, ``block``, ``spp``, ``seeds``, ``max_depth``,
``mitsuba_version``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

WIDTH = HEIGHT = 64
BLOCK = 16
SPP = 1024
SEEDS = 8
MAX_DEPTH = 8
VARIANTS = {"spectral": "scalar_spectral", "rgb": "scalar_rgb"}
OUT = Path(__file__).resolve().parent / "data" / "flat_cornell_spectral.npz"


def block_means(image, block):
    """(3, H / block, W / block) block means of an (H, W, 3) image."""
    h, w, _ = image.shape
    return (
        image.reshape(h // block, block, w // block, block, 3).mean(axis=(1, 3)).transpose(2, 0, 1)
    )


def render_statistics(mi, variant):
    """{block_mean, block_var, image_mean, image_var} of SEEDS renders in ``variant``."""
    mi.set_variant(variant)
    scene_dict = mi.cornell_box()
    scene_dict["integrator"] = {"type": "path", "max_depth": MAX_DEPTH}
    sensor = scene_dict["sensor"]
    sensor["film"].update(width=WIDTH, height=HEIGHT, rfilter={"type": "box"})
    sensor["sampler"] = {"type": "independent", "sample_count": SPP}
    scene = mi.load_dict(scene_dict)
    images = np.stack([np.array(mi.render(scene, seed=1000 + s))[..., :3] for s in range(SEEDS)])
    blocks = np.stack([block_means(image, BLOCK) for image in images])  # (K, 3, B, B)
    means = images.mean(axis=(1, 2))  # (K, 3)
    return {
        "block_mean": blocks.mean(axis=0),
        "block_var": blocks.var(axis=0, ddof=1) / SEEDS,
        "image_mean": means.mean(axis=0),
        "image_var": means.var(axis=0, ddof=1) / SEEDS,
    }


def main() -> int:
    import mitsuba as mi

    stored = {}
    for key, variant in VARIANTS.items():
        statistics = render_statistics(mi, variant)
        stored.update({f"{key}_{name}": value for name, value in statistics.items()})
        print(
            f"{variant}: image mean {statistics['image_mean']}, relative sigma "
            f"{np.sqrt(statistics['image_var']) / statistics['image_mean']}"
        )
    np.savez_compressed(
        OUT,
        width=WIDTH,
        height=HEIGHT,
        block=BLOCK,
        spp=SPP,
        seeds=SEEDS,
        max_depth=MAX_DEPTH,
        mitsuba_version=mi.__version__,
        **stored,
    )
    print(f"wrote {OUT} (mitsuba {mi.__version__})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
