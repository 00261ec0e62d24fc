"""Spectral mode through the flat path tracer: a closed form (the furnace) and RGB untouched."""

from __future__ import annotations

import numpy as np

import geodesic
import scenes
from scenes._spectrum import d65, film_rgb_of_spectrum


def test_spectral_furnace_is_the_film_of_d65():
    """Inside a closed sphere of grey albedo 1/2 that emits a grey 1/2, L = Le / (1 - rho) = 1
    in RGB. In spectral mode the grey emitter is 1/2 x 2 x S(poly of grey 1/2) x D65 = D65 / 2
    and the albedo is the constant 1/2, so every path sees L(lambda) = D65(lambda): the image
    is the film of D65, (1 + 1.6e-4, 1 - 2e-5, 1 - 2.4e-4) (the D65 table's white against
    BT.709's). Tolerance: 4 standard errors of the image mean (from the variance channels:
    the hero wavelengths and Russian roulette make each sample noisy) plus 2^-64 for the
    depth cut."""
    scene = scenes.load(
        "furnace", ["camera.width=24", "camera.height=24", "render.spp=16", "render.color=spectral"]
    )
    image = geodesic.render(scene)
    expected = film_rgb_of_spectrum(d65)
    for c, name in enumerate("RGB"):
        mean = image.channels[name].mean()
        sigma = np.sqrt(image.channels[f"variance.{name}"].sum()) / image.channels[name].size
        assert 0 < sigma < 2e-2  # measured 8e-3 at 24x24x16
        assert abs(mean - expected[c]) <= 4 * sigma + 1e-15, (name, mean, expected[c], sigma)
    assert image.metadata["color"] == "spectral"
    assert np.all(image.channels["samples"] == 16)
