"""The flat-space limit as a path tracer: our Cornell box against mitsuba 3's render of the
same scene, at equal samples. Linear Rec.709 radiance, no units beyond the scene's own.

Scene: the ``cornell_box`` preset, which is mitsuba's ``mi.cornell_box()`` transcribed
(geometry, camera, reflectances, emitter); our max_depth 7 scatterings = mitsuba's
max_depth 8 path segments; mitsuba's film uses a box filter here, as ours. Both renderers run
K independent seeds of S samples per pixel, so each pixel has a mean and a sample variance
from each.

Comparisons: the mean relative error of the image's mean radiance per channel (tolerance from
the seeds' own scatter), and a per-pixel Welch t-test of the two means with a Sidak-corrected
global level alpha = 1e-3 over all tested pixels (mitsuba's own render tests use this
Z-test/Sidak scheme, src/python/python/test/render/test_render.py).

mitsuba is not a dependency: the check runs when ``import mitsuba`` works, or when the
environment variable ``BEAMTRACER_MITSUBA_PYTHON`` names a Python that has it (the render is
then done in that interpreter); otherwise it is SKIPPED with that message.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from validation import _common

NAME = "flat_cornell"
TITLE = "Flat-space Cornell box vs mitsuba 3 (equal samples, per-pixel t-test)"

_MITSUBA_SCRIPT = r"""
import json, sys
import numpy as np
import mitsuba as mi
width, height, spp, seeds, path = json.loads(sys.argv[1])
mi.set_variant("scalar_rgb")
scene_dict = mi.cornell_box()
scene_dict["integrator"] = {"type": "path", "max_depth": 8}
sensor = scene_dict["sensor"]
sensor["film"].update(width=width, height=height, rfilter={"type": "box"})
sensor["sampler"] = {"type": "independent", "sample_count": spp}
scene = mi.load_dict(scene_dict)
images = [np.array(mi.render(scene, seed=int(s)))[..., :3] for s in seeds]
np.save(path, np.stack(images))
"""


def mitsuba_renders(width, height, spp, seeds):
    """(K, H, W, 3) mitsuba renders, or a string saying why there are none."""
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "mitsuba.npy")
        argv = json.dumps([width, height, spp, list(seeds), path])
        try:
            import mitsuba  # noqa: F401

            python = sys.executable
        except ImportError:
            python = os.environ.get("BEAMTRACER_MITSUBA_PYTHON")
            if not python:
                return (
                    "mitsuba is not installed (not a dependency); set "
                    "BEAMTRACER_MITSUBA_PYTHON to a Python that has it to run this check"
                )
        done = subprocess.run(
            [python, "-c", _MITSUBA_SCRIPT, argv], capture_output=True, text=True, timeout=1800
        )
        if done.returncode != 0:
            return f"mitsuba render failed: {done.stderr.strip().splitlines()[-1:]}"
        return np.load(path)


def our_renders(width, height, spp, seeds):
    import geodesic
    import scenes

    images = []
    for seed in seeds:
        scene = scenes.load(
            "cornell_box",
            overrides=[
                f"camera.width={width}",
                f"camera.height={height}",
                f"render.spp={spp}",
                f"render.seed={seed}",
            ],
        )
        images.append(np.asarray(geodesic.render(scene).rgb)[..., :3])
    return np.stack(images)


def run(quick=False, out=_common.DEFAULT_OUT):
    from scipy import stats

    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    width, height, spp, k = (16, 16, 16, 6) if quick else (64, 64, 16, 8)
    theirs = mitsuba_renders(width, height, spp, range(100, 100 + k))
    if isinstance(theirs, str):
        rows = [_common.skip_row("Cornell box vs mitsuba 3", theirs)]
        return check.finish(rows)
    ours = our_renders(width, height, spp, range(k))
    rows = []
    mean_o, mean_m = ours.mean(axis=(0, 1, 2)), theirs.mean(axis=(0, 1, 2))
    # the scatter of the image mean between seeds sets the tolerance: 4 sigma of the difference
    sigma = np.sqrt(
        ours.mean(axis=(1, 2)).var(axis=0, ddof=1) / k
        + theirs.mean(axis=(1, 2)).var(axis=0, ddof=1) / k
    )
    for c, name in enumerate("RGB"):
        rows.append(
            _common.row(
                f"image mean {name}, relative to mitsuba",
                0.0,
                (mean_o[c] - mean_m[c]) / mean_m[c],
                max(4 * sigma[c] / mean_m[c], 1e-3),
                source="mitsuba 3 path tracer, same scene and samples",
                why="4 sigma of the seeds' scatter of the image mean",
            )
        )
    # per-pixel Welch t-test, pixels x channels with non-zero variance
    m_o, m_m = ours.mean(axis=0), theirs.mean(axis=0)
    v_o, v_m = ours.var(axis=0, ddof=1) / k, theirs.var(axis=0, ddof=1) / k
    tested = (v_o + v_m) > 0
    t = (m_o - m_m)[tested] / np.sqrt((v_o + v_m)[tested])
    dof = (v_o + v_m)[tested] ** 2 / ((v_o[tested] ** 2 + v_m[tested] ** 2) / (k - 1) + 1e-300)
    p_values = 2 * stats.t.sf(np.abs(t), np.maximum(dof, 1.0))
    alpha = 1e-3
    sidak = 1 - (1 - alpha) ** (1 / max(int(tested.sum()), 1))
    rows.append(
        _common.row(
            "pixel tests rejected at the Sidak-corrected level",
            0.0,
            float(np.sum(p_values < sidak)),
            0,
            source=f"Welch t per pixel and channel, Sidak level {alpha:g} "
            f"over {int(tested.sum())} tests",
            why="under equal images the chance of any rejection is alpha",
        )
    )
    rows.append(
        _common.row(
            "fraction of pixel tests with |t| > 4",
            0.0,
            float(np.mean(np.abs(t) > 4)),
            0.01,
            source="Welch t-test per pixel and channel",
            why=f"t with ~{2 * (k - 1)} dof exceeds 4 in ~0.1% of pixels",
        )
    )
    notes = [f"{width}x{height}, {spp} spp, {k} seeds per renderer"]

    def draw(plt):
        fig, axes = plt.subplots(1, 3, figsize=(9, 3))
        show = lambda img: np.clip(img / (1 + img), 0, 1) ** (1 / 2.2)  # noqa: E731
        axes[0].imshow(show(m_o))
        axes[0].set_title("beamtracer")
        axes[1].imshow(show(m_m))
        axes[1].set_title("mitsuba 3")
        zmap = np.zeros(m_o.shape[:2])
        zfull = np.zeros(m_o.shape)
        zfull[tested] = t
        zmap = np.abs(zfull).max(axis=-1)
        im = axes[2].imshow(zmap, vmin=0, vmax=5)
        axes[2].set_title("max |t| per pixel")
        return _common.image_panels(fig, axes, im)

    return check.finish(rows, draw=draw, notes=notes)


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
