"""The second pass for wide beams (TraceSettings.refine_footprint,
geodesic.rays._trace.refine_wide_beams).

40 equatorial Schwarzschild beams from a static camera at r = 10, psi 27-29 deg from the hole:
the shadow's edge is at 27.69 deg (Synge), so 14 fall in and the rest skim the photon orbit
with footprints from 2.4 rad down to 0.04 rad (pixel radius 1e-3). The reference is the same
trace at rtol 1e-12.
"""

import dataclasses
import sys
from pathlib import Path

import jax
import numpy as np
import pytest

from geodesic import TraceSettings, trace
from geodesic.ode import IntegratorSettings
from geodesic.ode._status import Status
from geodesic.rays._backend import JaxBackend
from geodesic.rays._backend import trace as trace_on
from geodesic.rays._stops import Stops

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ holds the helper
from _equatorial import equatorial_beams  # noqa: E402

STOPS = Stops(r_escape=1e3)
LOOSE = TraceSettings(
    slots=8, integrator=IntegratorSettings(rtol=2e-8, atol=2e-10), deviation_error_weight=0.0
)
REFINED = dataclasses.replace(LOOSE, refine_footprint=0.05)
FIELDS = (
    "status",
    "x_up",
    "p_down",
    "dx_up",
    "dp_down",
    "affine",
    "sky_theta",
    "sky_phi",
    "beam_major",
    "beam_minor",
    "beam_angle",
    "magnification",
    "constraint",
    "event_count",
    "event_affine",
)


@pytest.fixture(scope="module")
def traced():
    metric, beams = equatorial_beams(27.0, 29.0)
    loose = trace(metric, beams, STOPS, LOOSE)
    refined = trace(metric, beams, STOPS, REFINED)
    ref = trace(
        metric,
        beams,
        STOPS,
        TraceSettings(slots=8, integrator=IntegratorSettings(rtol=1e-12, atol=1e-14)),
    )
    return metric, beams, loose, refined, ref


def wide_rows(hits):
    return np.flatnonzero(
        (np.asarray(hits.status) == int(Status.SKY))
        & (np.asarray(hits.beam_major) > REFINED.refine_footprint)
    )


def sky_error(hits, ref):
    """Angle between the sky points (rad): equatorial rays, so theta stays pi / 2."""
    dphi = (np.asarray(hits.sky_phi) - np.asarray(ref.sky_phi) + np.pi) % (2 * np.pi) - np.pi
    return np.hypot(dphi, np.asarray(hits.sky_theta) - np.asarray(ref.sky_theta))


@pytest.mark.parametrize(
    "changes",
    [
        dict(refine_footprint=0.0),
        dict(refine_footprint=-1.0),
        dict(refine_tolerance_factor=1.0),
        dict(refine_tolerance_factor=0.0),
    ],
)
def test_bad_refine_settings_raise(changes):
    with pytest.raises(ValueError, match="refine_"):
        TraceSettings(**changes)


def test_wide_beams_are_retraced_at_the_tighter_tolerance_and_the_others_kept(traced):
    metric, beams, loose, refined, _ = traced
    rows = wide_rows(loose)
    assert 10 < rows.size < 40 - 14  # some, not all, of the sky beams
    others = np.setdiff1d(np.arange(40), rows)
    factor = REFINED.refine_tolerance_factor
    tight = dataclasses.replace(
        LOOSE.integrator, rtol=LOOSE.integrator.rtol * factor, atol=LOOSE.integrator.atol * factor
    )
    subset = trace(
        metric,
        jax.tree_util.tree_map(lambda a: np.asarray(a)[rows], beams),
        STOPS,
        dataclasses.replace(LOOSE, integrator=tight),
    )
    for name in FIELDS:
        got = np.asarray(getattr(refined, name))
        np.testing.assert_array_equal(got[rows], np.asarray(getattr(subset, name)), err_msg=name)
        np.testing.assert_array_equal(
            got[others], np.asarray(getattr(loose, name))[others], err_msg=name
        )
    for name in ("steps", "rejected"):  # both traces' work
        np.testing.assert_array_equal(
            np.asarray(getattr(refined, name))[rows],
            np.asarray(getattr(loose, name))[rows] + np.asarray(getattr(subset, name)),
        )


def test_refining_cuts_the_sky_error_of_the_wide_beams(traced):
    # dopri5's global error scales about linearly with the tolerance (error per unit step
    # ~ tol): 0.1 x rtol should cut it ~10x (measured 7.5x on the largest); 0.3 leaves room
    # for the step sequence's own noise
    _, _, loose, refined, ref = traced
    rows = wide_rows(loose)
    before, after = sky_error(loose, ref)[rows], sky_error(refined, ref)[rows]
    assert before.max() > 1e-7  # the loose trace does show the skimmers' error
    assert after.max() < 0.3 * before.max()
    assert np.all(np.asarray(refined.status) == np.asarray(ref.status))


def test_rays_have_no_footprint_and_are_not_refined(traced):
    # no special case for rays: their beam_major is 0, so no ray is ever wide
    metric, beams, _, _, _ = traced
    rays = dataclasses.replace(LOOSE, beams=False)
    a = trace(metric, beams, STOPS, rays)
    b = trace(metric, beams, STOPS, dataclasses.replace(rays, refine_footprint=0.05))
    assert np.all(np.asarray(b.beam_major) == 0)
    for name in ("steps", "sky_phi"):
        np.testing.assert_array_equal(
            np.asarray(getattr(a, name)), np.asarray(getattr(b, name)), err_msg=name
        )


def test_the_differentiable_trace_refuses_a_second_pass(traced):
    metric, beams, _, _, _ = traced
    with pytest.raises(ValueError, match="differentiable"):
        trace_on(metric, beams, STOPS, REFINED, backend=JaxBackend(differentiable=True))


def test_the_torch_backend_refines_the_same_beams(traced):
    # the second pass is backend-independent code; torch's steps differ from jax's (its own
    # controller), so compare what the pass decides and what it buys, not bits
    pytest.importorskip("torchdiffeq")
    from geodesic.rays._backend_torch import TorchBackend

    metric, beams, loose, refined, ref = traced
    torch_loose = trace_on(metric, beams, STOPS, LOOSE, backend=TorchBackend())
    torch_refined = trace_on(metric, beams, STOPS, REFINED, backend=TorchBackend())
    rows = wide_rows(torch_loose)
    np.testing.assert_array_equal(rows, wide_rows(loose))
    before = sky_error(torch_loose, ref)[rows]
    after = sky_error(torch_refined, ref)[rows]
    assert after.max() < 0.3 * before.max()
    extra = np.asarray(torch_refined.steps) - np.asarray(torch_loose.steps)
    assert np.all(extra[rows] > 0) and np.all(np.delete(extra, rows) == 0)
