"""Spectral mode against mitsuba 3's ``scalar_spectral``: the Cornell box, block by block.
Linear Rec.709 radiance, the scene's own units.

Reference: ``validation/data/flat_cornell_spectral.npz``, made by
``validation/make_spectral_reference.py`` (mitsuba 3.9.1, ``mi.cornell_box()``, path
integrator max_depth 8, box filter, 64 x 64, 8 seeds x 1024 spp, in ``scalar_spectral`` and in
``scalar_rgb``), stored as the mean and the variance of the mean of each 16 x 16 block and of
the whole image, per channel. mitsuba is not needed to run this check.

Ours: the ``cornell_box`` preset (mitsuba's scene transcribed; max_depth 7 scatterings =
mitsuba's 8 segments) with ``render.color = "spectral"`` (and, for the block test, also
``"rgb"``), 64 x 64, one render each; the variance of a block's mean is the sum of its
pixels' variance channels over 256^2 (pixels are independent). Both renderers upsample the
same RGB reflectances by Jakob & Hanika 2019 (ours by colour-science's solver per colour,
round trip <= 3e-4; mitsuba's by its coefficient table, round trip up to 7e-3 for the red
wall's green) and the emitter by the srgb_d65 rule, and integrate the CIE 1931 functions to
Rec.709; they differ in the wavelength pdfs (both unbiased).

Comparisons: the image mean per channel within 1 % of mitsuba's scalar_spectral (``--quick``:
within 4 combined sigma where that is wider, the quick render being noisier); and each 16 x 16
block per channel within 3 sigma, tested on the spectral transport itself: (ours spectral -
mitsuba spectral) - (ours rgb - mitsuba rgb), sigma^2 the sum of the four variances (our two
renders share their random numbers, so this sigma is conservative). Why the difference: at
8 x 1024 spp the RGB modes already differ by a pattern of up to 1.9 % (the top-left block)
and 0.25 % in the image mean (ours darker; measured, z to -3.9), which the per-pixel test of
``flat_cornell`` at 8 x 16 spp cannot see and which both of our modes share; the direct
spectral-vs-spectral block z-scores are in the notes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from validation import _common

NAME = "flat_cornell_spectral"
TITLE = "Spectral Cornell box vs mitsuba 3 scalar_spectral (image means, 16x16 blocks)"
REFERENCE = Path(__file__).resolve().parent / "data" / "flat_cornell_spectral.npz"
#: the full check's and the quick check's samples per pixel (64 x 64 pixels)
SPP, QUICK_SPP = 1024, 256


def reference():
    """The stored mitsuba statistics as a dict of arrays and settings."""
    with np.load(REFERENCE) as data:
        return {key: data[key] for key in data.files}


def block_statistics(image, block):
    """(block means (3, B, B), variances of the block means (3, B, B), image mean (3,),
    variance of the image mean (3,)) from an Image's R, G, B and variance channels."""

    def blocks(channel):
        h, w = channel.shape
        return channel.reshape(h // block, block, w // block, block)

    means = np.stack([blocks(image.channels[c]).mean(axis=(1, 3)) for c in "RGB"])
    variances = np.stack(
        [blocks(image.channels[f"variance.{c}"]).sum(axis=(1, 3)) / block**4 for c in "RGB"]
    )
    image_mean = np.array([image.channels[c].mean() for c in "RGB"])
    pixels = image.channels["R"].size
    image_var = np.array([image.channels[f"variance.{c}"].sum() for c in "RGB"]) / pixels**2
    return means, variances, image_mean, image_var


def _render(color, spp, seed, ref):
    import geodesic
    import scenes

    scene = scenes.load(
        "cornell_box",
        overrides=[
            f"camera.width={int(ref['width'])}",
            f"camera.height={int(ref['height'])}",
            f"render.spp={spp}",
            f"render.seed={seed}",
            f"render.color={color}",
        ],
    )
    return geodesic.render(scene)


def compare(spp, seed=0, *, with_rgb=False):
    """Our spectral render (and with ``with_rgb`` our RGB render) against the reference: a dict
    with the relative differences of the spectral image means (``relative``, (3,)), their
    combined sigma (``relative_sigma``), the direct block z-scores (``z``, (3, B, B)) and,
    with ``with_rgb``, the z-scores of the difference of differences (``z_transport``) and
    the RGB mode's own block z-scores (``z_rgb``)."""
    ref = reference()
    block = int(ref["block"])
    image = _render("spectral", spp, seed, ref)
    means, variances, image_mean, image_var = block_statistics(image, block)
    result = {
        "relative": (image_mean - ref["spectral_image_mean"]) / ref["spectral_image_mean"],
        "relative_sigma": np.sqrt(image_var + ref["spectral_image_var"])
        / ref["spectral_image_mean"],
        "z": (means - ref["spectral_block_mean"]) / np.sqrt(variances + ref["spectral_block_var"]),
        "seconds": image.metadata["render_seconds"],
        "spp": spp,
        "mitsuba_version": str(ref["mitsuba_version"]),
        "image": image,
    }
    if with_rgb:
        rgb = _render("rgb", spp, seed, ref)
        means_r, variances_r, image_mean_r, _ = block_statistics(rgb, block)
        difference = (means - ref["spectral_block_mean"]) - (means_r - ref["rgb_block_mean"])
        result["z_transport"] = difference / np.sqrt(
            variances + ref["spectral_block_var"] + variances_r + ref["rgb_block_var"]
        )
        result["z_rgb"] = (means_r - ref["rgb_block_mean"]) / np.sqrt(
            variances_r + ref["rgb_block_var"]
        )
        result["relative_rgb"] = (image_mean_r - ref["rgb_image_mean"]) / ref["rgb_image_mean"]
        result["seconds"] += rgb.metadata["render_seconds"]
    return result


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    spp = QUICK_SPP if quick else SPP
    result = compare(spp, with_rgb=True)
    rows = []
    source = (
        f"mitsuba {result['mitsuba_version']} scalar_spectral (and scalar_rgb), 8 x 1024 "
        "spp (validation/data/flat_cornell_spectral.npz)"
    )
    for c, name in enumerate("RGB"):
        tolerance = 0.01
        why = "the issue's bound: image means within 1 %"
        if quick and 4 * result["relative_sigma"][c] > tolerance:
            tolerance = 4 * result["relative_sigma"][c]
            why = "4 combined sigma of the quick render (wider than 1 %)"
        rows.append(
            _common.row(
                f"image mean {name}, relative to mitsuba",
                0.0,
                result["relative"][c],
                tolerance,
                source=source,
                why=why,
            )
        )
    z = result["z_transport"]
    rows.append(
        _common.row(
            "16x16 blocks x channels beyond 3 sigma (spectral transport)",
            0.0,
            float(np.sum(np.abs(z) > 3)),
            0,
            source=source,
            why="the issue's bound: each block within 3 sigma, on (spectral - "
            f"mitsuba spectral) - (rgb - mitsuba rgb); {z.size} tests",
        )
    )
    notes = [
        (
            f"64x64, ours {spp} spp per mode ({result['seconds']:.1f} s for both), mitsuba "
            f"8 x 1024 spp; spectral image mean relative sigma "
            f"{np.round(result['relative_sigma'], 5)}"
        ),
        (
            f"max |z| of the spectral transport test {np.abs(z).max():.2f}; direct spectral vs "
            f"mitsuba spectral: max |z| {np.abs(result['z']).max():.2f}, "
            f"{int(np.sum(np.abs(result['z']) > 3))} beyond 3; RGB vs mitsuba scalar_rgb (the "
            f"shared offset): max |z| {np.abs(result['z_rgb']).max():.2f}, image means "
            f"{np.round(result['relative_rgb'], 5)}"
        ),
    ]

    def draw(plt):
        fig, axes = plt.subplots(1, 3, figsize=(9.5, 3))
        rgb = result["image"].rgb
        axes[0].imshow(np.clip(rgb / (1 + rgb), 0, 1) ** (1 / 2.2))
        axes[0].set_title("beamtracer, spectral")
        for ax, values, title in (
            (axes[1], result["z"], "spectral vs mitsuba"),
            (axes[2], z, "transport test"),
        ):
            im = ax.imshow(np.abs(values).max(axis=0), vmin=0, vmax=4)
            ax.set_title(f"max |z|: {title}")
        return _common.image_panels(fig, axes, im)

    return check.finish(rows, draw=draw, notes=notes)


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
