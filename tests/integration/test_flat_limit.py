"""The flat-space limit: the geodesic engine in Minkowski space reproduces straight lines.

The same path tracer renders each preset twice with the same seeds, once with StraightLines
and once with numerically integrated null geodesics (``Geodesics``), per pixel. Tolerance
1e-6 relative to the image maximum (the issue's figure); in practice the Cartesian chart is
exact to rounding (Runge-Kutta integrates straight lines exactly) and the spherical chart
agrees to ~1e-10 (integration tolerance 1e-10). The spherical chart is placed away from the
scene (its origin and polar axis are coordinate singularities, not features of the space).
"""

import numpy as np
import pytest

import metrics
import scenes
from geodesic import render
from geodesic.rendering._geodesic_transport import Geodesics

CHARTS = {
    "cartesian": dict(metric=metrics.Minkowski()),
    "spherical": dict(
        metric=metrics.MinkowskiSpherical(),
        chart_origin=(-30.0, 7.0, 11.0),
        chart_axes=((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ),
}


def _compare(preset, chart):
    scene = scenes.load(
        preset,
        overrides=["camera.width=8", "camera.height=6", "render.spp=1", "render.max_depth=3"],
    )
    straight = render(scene)
    options = dict(CHARTS[chart])
    curved = render(scene, transport=Geodesics(options.pop("metric"), scene.objects, **options))
    assert np.isfinite(curved.rgb).all()
    return np.abs(curved.rgb - straight.rgb).max() / np.abs(straight.rgb).max()


@pytest.mark.parametrize("chart", sorted(CHARTS))
@pytest.mark.parametrize("preset", ["furnace", "cornell_box"])
def test_geodesics_in_minkowski_reproduce_straight_lines(preset, chart):
    assert _compare(preset, chart) < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("chart", sorted(CHARTS))
def test_materials_preset_flat_limit(chart):
    # rays escape to the sky here, so this one also checks the escape direction
    assert _compare("materials", chart) < 1e-6
