"""The grid sky: point lookup, analytic beam coverage against Monte Carlo and its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenes._registry import lookup
from scenes.skies import GridSky
from scenes.skies._ewa import direction_from_angles
from scenes.skies._grid import box_train_coverage

DEG = math.pi / 180
LINE = np.array([1.0, 1.0, 1.0])


def _point(sky, theta, phi):
    return np.asarray(sky.incoming(direction_from_angles(np.asarray(theta), np.asarray(phi))))


def test_point_lookup_lines_and_quadrants():
    sky = GridSky(spacing=10 * DEG, line_width=1 * DEG)
    assert lookup("sky", "grid") is GridSky
    # on a parallel, on a meridian (either side of the seam), and in each quadrant
    on = _point(
        sky,
        np.array([20.4, 45.0, 45.0, 45.0]) * DEG,
        np.array([5.0, 0.3 / math.sin(math.radians(45)), 359.7, 120.0]) * DEG,
    )
    np.testing.assert_allclose(on[:3], [LINE] * 3)
    np.testing.assert_allclose(on[3], LINE)  # 120 deg is a meridian
    off = _point(
        sky, np.array([45.0, 45.0, 135.0, 135.0]) * DEG, np.array([5.0, 185.0, 5.0, 185.0]) * DEG
    )
    np.testing.assert_allclose(off, [sky.quadrant1, sky.quadrant2, sky.quadrant3, sky.quadrant4])


def test_tiny_footprint_is_the_point_lookup():
    sky = GridSky()
    rng = np.random.default_rng(0)
    theta = rng.uniform(0.1, math.pi - 0.1, 200)
    phi = rng.uniform(0, 2 * math.pi, 200)
    tiny = np.full(200, 1e-12)
    beam = np.asarray(sky.incoming_beam(theta, phi, tiny, tiny, np.zeros(200)))
    # a footprint of 1e-12 rad differs from the point only within 1e-11 rad of an edge
    np.testing.assert_allclose(beam, _point(sky, theta, phi), atol=1e-12)


@pytest.mark.parametrize(
    "theta, phi, major, minor, angle",
    [
        (1.0, 0.02, 0.03, 0.01, 0.0),  # across the phi = 0 meridian and seam
        (0.5, 2.0, 0.05, -0.02, math.pi / 2),  # major along e_phi, parity flipped
        (1.3, 4.0, 0.2, 0.1, 0.0),  # several lines inside
    ],
)
def test_beam_coverage_matches_monte_carlo(theta, phi, major, minor, angle):
    # uniform quadrants, so the mix is the line coverage alone; the footprint is aligned with
    # e_theta / e_phi, where the analytic separable form is exact in the linearised plane
    grey = (0.2, 0.2, 0.2)
    sky = GridSky(
        spacing=5 * DEG,
        line_width=0.8 * DEG,
        quadrant1=grey,
        quadrant2=grey,
        quadrant3=grey,
        quadrant4=grey,
    )
    rng = np.random.default_rng(1)
    n = 200_000
    s = 0.3
    sa, sb = s * major, s * abs(minor)
    xp, yp = rng.normal(0, sa, n), rng.normal(0, sb, n)
    x = xp * math.cos(angle) - yp * math.sin(angle)  # along e_theta
    y = xp * math.sin(angle) + yp * math.cos(angle)  # along e_phi
    mc = _point(sky, theta + x, phi + y / math.sin(theta))[:, 0].mean()
    beam = np.asarray(
        sky.incoming_beam(
            np.array([theta]),
            np.array([phi]),
            np.array([major]),
            np.array([minor]),
            np.array([angle]),
        )
    )[0, 0]
    # the value is 0.2 + 0.8 c: MC standard error <= 0.8 x 0.5 / sqrt(2e5) = 9e-4; 4 sigma,
    # plus the linearisation (curvature of the parallels over 3 sigma: ~1e-3)
    assert beam == pytest.approx(mc, abs=0.005)


def test_huge_footprint_gives_the_area_fractions():
    sky = GridSky(
        spacing=10 * DEG,
        line_width=1 * DEG,
        line_color=(1, 1, 1),
        quadrant1=(0, 0, 0),
        quadrant2=(0, 0, 0),
        quadrant3=(0, 0, 0),
        quadrant4=(0, 0, 0),
    )
    theta = 1.2
    beam = np.asarray(
        sky.incoming_beam(
            np.array([theta]), np.array([1.0]), np.array([2.0]), np.array([2.0]), np.array([0.0])
        )
    )[0, 0]
    # sigma = 0.6 rad >> spacing: c_theta = w/T, c_phi = w/(T sin theta), c = 1-(1-a)(1-b)
    a, b = 0.1, 0.1 / math.sin(theta)
    assert beam == pytest.approx(1 - (1 - a) * (1 - b), rel=1e-9)


def test_box_train_coverage_branches_agree():
    # direct sum (sigma < 0.3 T) and Fourier series (sigma >= 0.3 T) meet continuously, and
    # sigma -> 0 is the indicator
    for offset in (0.0, 0.13, 0.45, -0.3):
        lo = float(box_train_coverage(offset, 0.3 - 1e-13, 1.0, 0.1))
        hi = float(box_train_coverage(offset, 0.3, 1.0, 0.1))
        assert lo == pytest.approx(hi, abs=1e-12)
    assert float(box_train_coverage(0.049, 0.0, 1.0, 0.1)) == 1.0
    assert float(box_train_coverage(0.051, 0.0, 1.0, 0.1)) == 0.0
    # width >= period covers all; a huge sigma gives the duty cycle
    assert float(box_train_coverage(0.3, 0.1, 1.0, 1.5)) == 1.0
    assert float(box_train_coverage(0.3, 50.0, 1.0, 0.25)) == pytest.approx(0.25, abs=1e-12)
