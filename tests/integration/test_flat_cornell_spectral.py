"""Spectral mode against mitsuba 3 scalar_spectral: the Cornell box's image means and blocks.

The reference (validation/data/flat_cornell_spectral.npz, mitsuba 3.9.1, 8 x 1024 spp at
64 x 64, scalar_spectral and scalar_rgb) is stored, so mitsuba is not needed. Bounds as the
issue sets them: image means within 1 % per channel, each 16 x 16 block within 3 sigma (sigma^2
the sum of the renders' variances of the block mean). The seed is fixed, so each run is
deterministic. The default run: 256 spp, spectral against spectral directly (image-mean sigma
~0.3-0.45 %, block sigma 0.2-1.5 %). The slow one: 1024 spp, where the RGB modes of the two
renderers already differ by up to 1.9 % in a block (beyond 3 sigma there; see
validation/flat_cornell_spectral.py), so the blocks test the spectral transport itself: (ours
spectral - mitsuba spectral) - (ours rgb - mitsuba rgb).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _check():
    spec = importlib.util.spec_from_file_location(
        "_flat_cornell_spectral_under_test", ROOT / "validation" / "flat_cornell_spectral.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _assert_agrees(result, z):
    assert np.all(np.abs(result["relative"]) <= 0.01), result["relative"]
    assert np.all(np.abs(z) <= 3), np.abs(z).max()
    # the reference is what the script says it is
    assert result["mitsuba_version"] == "3.9.1" and z.shape == (3, 4, 4)


def test_spectral_cornell_box_matches_mitsuba_scalar_spectral():
    check = _check()
    result = check.compare(check.QUICK_SPP)
    _assert_agrees(result, result["z"])


@pytest.mark.slow
def test_spectral_cornell_box_matches_mitsuba_scalar_spectral_at_1024_spp():
    check = _check()
    result = check.compare(check.SPP, seed=1, with_rgb=True)
    _assert_agrees(result, result["z_transport"])
