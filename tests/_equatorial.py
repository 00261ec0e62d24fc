"""Equatorial Schwarzschild beams from a static camera, aimed around the shadow's edge."""

from __future__ import annotations

import numpy as np

import metrics
from geodesic.rays._beams import observer_beams


def equatorial_beams(psi_from_deg, psi_to_deg, n=40, r_camera=10.0, pixel_radius=1e-3):
    """(Schwarzschild(), n beams): static camera at Boyer-Lindquist r = ``r_camera`` in the
    equatorial plane, view directions psi (deg) from the hole evenly from ``psi_from_deg``
    to ``psi_to_deg``, in the plane. At r = 10 the shadow's edge is at psi = 27.69 deg
    (Synge: sin psi = sqrt(27) (1 - 2/r)^(1/2) / r)."""
    metric = metrics.Schwarzschild()
    psi = np.radians(np.linspace(psi_from_deg, psi_to_deg, n))
    view = np.stack([-np.cos(psi), 0 * psi, np.sin(psi)], axis=-1)
    x = np.tile([0.0, r_camera, np.pi / 2, 0.0], (n, 1))
    return metric, observer_beams(metric, x, view, pixel_radius=pixel_radius)
