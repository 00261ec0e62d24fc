"""Beams exactly through and near the polar axis (geodesic.rays._axis_beams): by spherical symmetry
a Schwarzschild beam in a meridian plane is an equatorial beam turned by 90 deg about the
camera's radial direction, so its ellipse must be the same."""

from __future__ import annotations

import numpy as np
import pytest

import metrics
from geodesic import RENDER_TRACE_SETTINGS, TraceSettings, trace
from geodesic.rays._axis_beams import near_axis
from geodesic.rays._beams import observer_beams
from geodesic.rays._stops import Stops

PSI = np.radians(np.linspace(32.0, 70.0, 12))  # sky rays (Synge: shadow edge 27.69 deg at r = 10)


def _pair(offset=0.0):
    """Beams from a static camera at r = 10 on the equator: views at angle PSI from the hole,
    in the meridian plane (over the north pole; ``offset`` rad toward +phi) and, turned by
    90 deg, in the equatorial plane (frame: r-hat, theta-hat, phi-hat)."""
    metric = metrics.Schwarzschild()
    c, s = np.cos(PSI), np.sin(PSI)
    meridian = np.stack([-c, -s * np.cos(offset), s * np.sin(offset)], axis=-1)
    equatorial = np.stack([-c, -s * np.sin(offset), s * np.cos(offset)], axis=-1)
    x = np.tile([0.0, 10.0, np.pi / 2, 0.0], (len(PSI), 1))
    return (
        metric,
        observer_beams(metric, x, meridian, pixel_radius=1e-3),
        observer_beams(metric, x, equatorial, pixel_radius=1e-3),
    )


@pytest.mark.parametrize(
    "settings", [TraceSettings(), RENDER_TRACE_SETTINGS], ids=["hamiltonian-tight", "render"]
)
@pytest.mark.parametrize("offset", [0.0, 2e-3])
def test_beams_over_the_pole_match_the_turned_equatorial_beams(settings, offset):
    # offset 0: L = 0 exactly (the rays cross the pole); 2e-3 rad: the rays pass the pole at
    # ~2e-3 rad, inside the margin, so they are also traced as offset rays. Before
    # geodesic.rays._axis_beams the first case FAILED (status 9) with the deviations in the error
    # norm and gave beams of ~700 rad with the render settings.
    metric, over_pole, equator = _pair(offset)
    assert np.all(near_axis(over_pole.p_down, over_pole.dp_down, over_pole.pixel_radius))
    stops = Stops(r_escape=1e3)
    a = trace(metric, over_pole, stops, settings)
    b = trace(metric, equator, stops, settings)
    np.testing.assert_array_equal(np.asarray(a.status), 0)
    np.testing.assert_array_equal(np.asarray(b.status), 0)
    # the finite-difference secant over the beam's disc against the linearised beam: they
    # differ at O(eps^2) = 1e-6 relative times the lens map's curvature (largest near the
    # shadow: 4e-5 seen at 32 deg, 4 deg from the edge, at the tight default settings); the
    # render settings (rtol 2e-8) add their own beam error, 1.7e-4 seen at magnification 6
    rtol = 1e-4 if settings is not RENDER_TRACE_SETTINGS else 1e-3
    for name in ("beam_major", "magnification"):
        np.testing.assert_allclose(
            np.asarray(getattr(a, name)), np.asarray(getattr(b, name)), rtol=rtol, err_msg=name
        )
    np.testing.assert_allclose(
        np.abs(np.asarray(a.beam_minor)), np.abs(np.asarray(b.beam_minor)), rtol=rtol
    )

    # the sky points are the same up to the 90 deg turn: equal angle from the hole's antipode
    # (the camera sits at theta = pi/2, phi = 0; the hole's far side is -x)
    def unit(h):
        t, p = np.asarray(h.sky_theta), np.asarray(h.sky_phi)
        return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)

    np.testing.assert_allclose(unit(a)[:, 0], unit(b)[:, 0], atol=1e-6)


def test_far_from_the_axis_nothing_changes():
    # an equatorial frame is not near the axis: the criterion selects none of its beams
    _, _, equator = _pair()
    assert not np.any(near_axis(equator.p_down, equator.dp_down, equator.pixel_radius))
