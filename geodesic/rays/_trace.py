"""``geodesic.trace``: rays and beams through any metric, to their stops, with the sky map.

Conventions: G = c = M = 1, signature (-, +, +, +), the metric's chart; ``p_down`` future-
directed, integrated backward in the affine parameter lambda (from 0 to negative values, so
``affine`` at the end is negative); angles in radians.

Pipeline: pack (x, p[, deviations]) -> :func:`geodesic.ode._scheduler.trace_batched` (adaptive
Dormand-Prince with per-ray steps and refill) with the stops of :mod:`geodesic.rays._stops` and the
Hamiltonian as diagnostic -> fold theta over the poles -> sky map and beam ellipse
(:mod:`geodesic.rays._sky_map`) for rays that reached the sky.

Example: the Schwarzschild shadow seen from r = 10 (Synge: psi = 27.6946 deg):

>>> import jax.numpy as jnp, numpy as np, metrics
>>> from geodesic.rays._beams import observer_beams
>>> from geodesic import trace
>>> psi = np.radians([27.0, 28.5])          # angles from the hole's direction
>>> view = np.stack([-np.cos(psi), np.sin(psi), 0 * psi], axis=-1)
>>> x = np.tile([0.0, 10.0, np.pi / 2, 0.0], (2, 1))
>>> hits = trace(metrics.Schwarzschild(), observer_beams(metrics.Schwarzschild(), x, view,
...                                                      pixel_radius=1e-3))
>>> [int(s) for s in hits.status]             # 2 horizon, 0 sky
[2, 0]
>>> bool(hits.beam_major[1] > 0 and hits.magnification[1] > 0)
True
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from metrics import SPHERICAL_CHARTS, pytree_dataclass

from ..ode import IntegratorSettings, trace_batched
from ..ode._status import Status
from ..runtime._padding import pad_with_first_row
from ..runtime._parallel import PARALLEL_MODES, default_threads, run_in_processes, run_in_threads
from ._axis_beams import beams_from_offsets, near_axis, offset_rays
from ._beams import Beams
from ._null_rhs import Flow, flow_for
from ._sky_map import (
    ellipse_from_jacobian,
    fold_poles,
    magnification_from_jacobian,
    sky_angles,
    sky_jacobian,
)
from ._stops import Stops, build_events, shape_capped_max_step, trace_args

#: rays queued on the device per call of the integrator's refill driver (a longer input is
#: traced in parts of this size)
QUEUE_RAYS = 1 << 16


@dataclasses.dataclass(frozen=True)
class TraceSettings:
    """Settings of :func:`trace` (static, hashable).

    * ``integrator``: :class:`IntegratorSettings`; the defaults (dopri5, rtol 1e-10, atol
      1e-12) keep H, E, L_z and Carter's Q to ~1e-10 (tests/unit/test_geodesics.py).
    * ``beams``: integrate the deviation vectors (24 components) or rays only (8); None:
      whenever the input carries non-zero deviations.
    * ``affine_max``: |lambda| budget per ray (a ray reaching it gets ``Status.MAX_STEPS``).
    * ``slots``, ``chunk``: working-batch size and steps per compiled chunk of the refill
      driver (see :func:`trace_batched`).
    * ``max_step_fraction``: cap |d lambda| <= fraction * r per step (the affine parameter is
      ~ a distance for E ~ 1), so a step cannot jump over the disk plane and back; None for
      no cap.
    * ``flow``: the equations integrated (:func:`geodesic.rays._null_rhs.flow_for`): "hamiltonian"
      (Hamilton's equations in lambda, any metric), "mino" (Carter's separated equations in
      Mino time, Kerr and Schwarzschild: about 5x cheaper per step, :mod:`metrics.kerr_mino`)
      or "auto" (Mino where the metric has it).
    * ``deviation_error_weight``: weight of the deviation vectors' components in the error
      norm relative to the ray's (1: all alike; 0: steps are chosen for the central ray
      alone, DNGR's choice, and the deviations ride along). Ignored when
      ``integrator.error_weights`` is given.
    * ``min_rays``: pad every call to at least this many rays (padding rays finish at once),
      so that all calls up to that size share one compiled program (the compiled shapes
      depend on the queue's length and the working batch's). The renderer traces batches of
      up to 16384 beams, then smaller and smaller sets of rays continuing through the disk:
      without a floor each size would compile anew (~20 s for beams).
    * ``threads``: trace the rays in this many equal parts at once, one host thread each
      (one compiled loop keeps about one core busy; see :mod:`geodesic.runtime._parallel`). Results
      are bitwise those of one thread. Parts smaller than ``slots`` rays are not split off.
    * ``parallel``: how the ``threads`` parts run: "threads" (host threads of this process,
      sharing its one XLA thread pool) or "processes" (persistent worker processes, each
      pinned to one CPU core with an XLA pool of one thread, :mod:`geodesic.runtime._workers`:
      1.5-1.7x the beams per second of threads on 2 cores, bench_kerr 512x512; each worker
      compiles the loop anew, on its one core). A worker traces its part of the beams whole
      (start states, integration, sky map). Processes are used only where at least two
      parts of ``slots`` beams result (else threads, so small traces start no process); the
      inputs must pickle (else threads, with a warning). Results are bitwise those of
      threads.
    * ``locate_sky_and_horizon``: stop a ray exactly on the horizon stop radius or the escape
      sphere (True), or at the end of the step that crossed it (False: no root search, and
      the sky map is asymptotic beyond r_escape anyway; the renderer's choice). The disk and
      user level sets are always located.
    * ``refine_footprint``: None, or a sky footprint (radians of beam semi-major axis):
      beams that reach the sky with a wider footprint are traced again, whole, at
      ``refine_tolerance_factor`` times rtol and atol (:func:`refine_wide_beams`). Such beams
      skim the photon orbit, whose lensing amplifies the integration error as it widens the
      pixel; this brings them to the accuracy of the others at the cost of a few rays (and,
      the first time, one more compile). Rays carry no footprint (beam_major 0): never refined.
    """

    integrator: IntegratorSettings = IntegratorSettings()
    beams: bool | None = None
    affine_max: float = 1e12
    slots: int = 1024
    chunk: int = 64
    max_step_fraction: float | None = 0.5
    flow: str = "hamiltonian"
    deviation_error_weight: float = 1.0
    min_rays: int = 0
    threads: int = 1
    locate_sky_and_horizon: bool = True
    parallel: str = "threads"
    refine_footprint: float | None = None
    refine_tolerance_factor: float = 0.1

    def __post_init__(self):
        if self.parallel not in PARALLEL_MODES:
            raise ValueError(
                f"TraceSettings.parallel must be one of {PARALLEL_MODES}, not {self.parallel!r}"
            )
        if self.refine_footprint is not None and not self.refine_footprint > 0:
            raise ValueError(
                "TraceSettings.refine_footprint must be a positive angle "
                f"(radians) or None, not {self.refine_footprint!r}"
            )
        if not 0 < self.refine_tolerance_factor < 1:
            raise ValueError(
                "TraceSettings.refine_tolerance_factor must lie in (0, 1), not "
                f"{self.refine_tolerance_factor!r}"
            )


#: fast settings for rendering: the Carter/Mino flow where the metric has it, steps chosen for
#: the central ray alone, and the loosest tolerance that keeps Kerr sky directions within
#: 1e-6 rad of an rtol 1e-12 reference (benchmarks/bench_kerr.py: a = 0.9, r = 30, 80 deg;
#: 512x512 on 8192 pixels: p99.9 8.2e-7 rad, beam axes 1.8e-4) but for rays that skim the
#: photon orbit (4 of 5727 sky rays, up to 4.6e-6 rad), whose pixels cover radians of sky:
#: relative to the pixel's footprint on the sky no error exceeds 5e-4, and no fixed
#: tolerance gives them 1e-6 (rtol 5e-9: 25 % more steps, 1.4e-6); ``refine_footprint=1``
#: does (0 over 1e-6, max 8.1e-7, for a second pass of ~3 % of the frame's time), but costs
#: one more compile (~24 s) on first use, so it is left to the caller. Tests of invariants
#: keep the tight defaults.
RENDER_TRACE_SETTINGS = TraceSettings(
    integrator=IntegratorSettings(rtol=2e-8, atol=2e-10),
    beams=True,
    flow="auto",
    deviation_error_weight=0.0,
    locate_sky_and_horizon=False,
    min_rays=1 << 14,
    threads=default_threads(),
    parallel="processes",
)


@pytree_dataclass
class GeodesicHits:
    """Per-ray result of :func:`trace` (n rays, m stop surfaces).

    * ``x_up``, ``p_down`` (n, 4): final state (at the stop surface; theta folded into
      [0, pi], phi into [0, 2 pi) in spherical-type charts).
    * ``status`` (n,): :class:`Status` code (SKY, HORIZON, DISK, SURFACE or a level set's
      code, MAX_STEPS, FAILED).
    * ``affine`` (n,): final affine parameter (negative: traced backward).
    * ``steps`` (n,), ``rejected`` (n,): accepted and rejected integrator steps.
    * ``constraint`` (n,): max |H| along the ray (0 for an exact null geodesic).
    * ``dx_up``, ``dp_down`` (n, 2, 4): deviation vectors at the end (zeros without beams).
    * ``sky_theta``, ``sky_phi`` (n,): the sky point (radians; 0 where status is not SKY).
    * ``beam_major``, ``beam_minor`` (n,): semi-axes of the beam's ellipse on the sky,
      radians (times the beam's ``pixel_radius``; ``beam_minor`` < 0: parity flip);
      ``beam_angle`` (n,): the major axis's angle from e_theta toward e_phi, mod pi;
      ``magnification`` (n,): 1 / |det J|, the flux gain of a point source. All 0 where the
      status is not SKY or without beams.
    * ``event_count`` (n, m), ``event_affine`` (n, m), ``event_x_up``, ``event_p_down``
      (n, m, 4): crossings of each stop surface and the first one's state (NaN: none);
      ``event_names`` (static): the surfaces' names, e.g. ("horizon", "sky", "disk").
    """

    x_up: object
    p_down: object
    status: object
    affine: object
    steps: object
    rejected: object
    constraint: object
    dx_up: object
    dp_down: object
    sky_theta: object
    sky_phi: object
    beam_major: object
    beam_minor: object
    beam_angle: object
    magnification: object
    event_count: object
    event_affine: object
    event_x_up: object
    event_p_down: object
    event_names: tuple = dataclasses.field(default=(), metadata={"static": True})

    def event(self, name):
        """Index of the stop surface called ``name`` in the event arrays."""
        return self.event_names.index(name)


@functools.partial(jax.jit, static_argnames=("with_beams", "flow"))
def _finish(metric, y, status, with_beams, pixel_radius, flow):
    x_up, p_down, dx_up, dp_down = flow.unpack(metric, y)
    if metric.chart in SPHERICAL_CHARTS:
        x_up, p_down, dx_up, dp_down = fold_poles(x_up, p_down, dx_up, dp_down)
    sky = status == int(Status.SKY)
    theta, phi = sky_angles(metric, x_up, p_down)
    zero = jnp.zeros_like(theta)
    out = dict(
        x_up=x_up,
        p_down=p_down,
        sky_theta=jnp.where(sky, theta, zero),
        sky_phi=jnp.where(sky, phi, zero),
    )
    if with_beams:
        jac = sky_jacobian(metric, x_up, p_down, dx_up, dp_down)
        s1, s2, angle = ellipse_from_jacobian(jac)
        magnification = magnification_from_jacobian(jac)
        finite = sky & jnp.isfinite(s1) & jnp.isfinite(s2) & jnp.isfinite(angle)
        out.update(
            dx_up=dx_up,
            dp_down=dp_down,
            beam_major=jnp.where(finite, s1 * pixel_radius, zero),
            beam_minor=jnp.where(finite, s2 * pixel_radius, zero),
            beam_angle=jnp.where(finite, angle, zero),
            magnification=jnp.where(finite, magnification, zero),
        )
    else:
        shape = x_up.shape[:1] + (2, 4)
        out.update(
            dx_up=jnp.zeros(shape),
            dp_down=jnp.zeros(shape),
            beam_major=zero,
            beam_minor=zero,
            beam_angle=zero,
            magnification=zero,
        )
    return out


@functools.partial(jax.jit, static_argnames=("flow",))
def _event_rays(metric, event_y, flow):
    """(x_up, p_down), each (n, m, 4), at the recorded crossings (NaN where none); theta
    folded in spherical-type charts."""
    n, m = event_y.shape[:2]
    states = event_y[..., : flow.size].reshape(n * m, flow.size)
    seen = jnp.all(jnp.isfinite(states), axis=-1)
    x, p = flow.ray_from_state(metric, jnp.nan_to_num(states))
    if metric.chart in SPHERICAL_CHARTS:
        x, p, _, _ = fold_poles(x, p)
    x = jnp.where(seen[:, None], x, jnp.nan)
    p = jnp.where(seen[:, None], p, jnp.nan)
    return x.reshape(n, m, 4), p.reshape(n, m, 4)


def _integrator_settings(settings: TraceSettings, flow: Flow, with_beams: bool):
    """The integrator settings with the error weights of ``flow`` and the deviations, and
    the flow's constants of motion carried, not integrated."""
    integrator = settings.integrator
    if not integrator.constant_components:
        integrator = dataclasses.replace(
            integrator, constant_components=flow.constant_components(with_beams)
        )
    w_dev = float(settings.deviation_error_weight)
    if integrator.error_weights is not None or (
        flow.error_weights is None and (w_dev == 1.0 or not with_beams)
    ):
        return integrator
    ray = flow.error_weights or (1.0,) * flow.size
    weights = tuple(ray) + (tuple(w_dev * w for w in ray) * 2 if with_beams else ())
    return dataclasses.replace(integrator, error_weights=weights)


def trace_jax(
    metric,
    beams,
    stops: Stops = Stops(),
    settings: TraceSettings = TraceSettings(),
    *,
    progress=None,
) -> GeodesicHits:
    """Trace beams backward through ``metric`` until each meets a stop surface.

    **Arguments:**

    * ``metric``: an :class:`metrics.AbstractMetric` (its ``hamiltonian_rhs`` is the flow;
      override it in the metric for a faster closed form).
    * ``beams``: :class:`geodesic.rays._beams.Beams` (n rays, in ``metric``'s chart).
    * ``stops``: :class:`geodesic.rays._stops.Stops` (escape radius, horizon, disk, level sets).
    * ``settings``: :class:`TraceSettings`.
    * ``progress``: optional ``progress(n_finished, n_total)`` callback.

    **Returns:** :class:`GeodesicHits` (jax arrays).
    """
    return trace_axis_and_refine(
        metric,
        beams,
        settings,
        jax.device_put,
        progress,
        lambda part, part_settings, part_progress: _trace_core(
            metric, part, stops, part_settings, part_settings.beams, part_progress
        ),
        lambda with_beams: _trace_core(metric, beams, stops, settings, with_beams, progress),
        lambda part, part_settings: trace_jax(metric, part, stops, part_settings),
    )


def _host(value):
    """A numpy array of a jax array, numpy array or (detached) torch tensor."""
    return value.detach().cpu().numpy() if hasattr(value, "detach") else np.asarray(value)


def _rows(tree, rows):
    return jax.tree_util.tree_map(lambda a: _host(a)[rows], tree)


def beams_requested(beams, settings: TraceSettings) -> bool:
    """``settings.beams``, or (None) whether the input carries non-zero deviations."""
    if settings.beams is not None:
        return bool(settings.beams)
    return bool(np.any(_host(beams.dp_down) != 0) or np.any(_host(beams.dx_up) != 0))


def axis_beam_rows(metric, beams, with_beams: bool):
    """(n,) bool of the beams near the polar axis of a spherical-type chart
    (:func:`geodesic.rays._axis_beams.near_axis`), or None when there are none."""
    if not with_beams or metric.chart not in SPHERICAL_CHARTS:
        return None
    axis = near_axis(_host(beams.p_down), _host(beams.dp_down), _host(beams.pixel_radius))
    return axis if np.any(axis) else None


def trace_with_axis_beams(beams, settings, axis, to_array, progress, trace_part):
    """A trace in which the beams near the polar axis (:mod:`geodesic.rays._axis_beams`) are
    traced as five rays each and the others as beams, the results merged in order (both
    backends). ``trace_part(beams, settings, progress)`` traces a subset (``settings.beams``
    says rays or beams) and returns hits of arrays numpy can read; ``to_array`` turns the
    merged numpy fields into the backend's arrays."""
    n = int(np.shape(_host(beams.x_up))[0])
    axis_rows = np.flatnonzero(axis)
    beam_rows = np.flatnonzero(~axis)
    near = _rows(beams, axis_rows)
    hits5 = trace_part(offset_rays(near), dataclasses.replace(settings, beams=False), None)
    centres = _rows(hits5, np.arange(0, 5 * axis_rows.size, 5))
    centres = dataclasses.replace(centres, **beams_from_offsets(hits5, near.pixel_radius))
    if progress is not None:
        progress(axis_rows.size, n)
    if beam_rows.size == 0:
        return jax.tree_util.tree_map(to_array, centres)
    others = trace_part(
        _rows(beams, beam_rows),
        dataclasses.replace(settings, beams=True),
        None if progress is None else lambda done, _total: progress(axis_rows.size + done, n),
    )

    def merge(a, b):
        a, b = _host(a), _host(b)
        out = np.empty((n,) + a.shape[1:], np.result_type(a, b))
        out[beam_rows] = a
        out[axis_rows] = b
        return to_array(out)

    return jax.tree_util.tree_map(merge, others, centres)


def refine_wide_beams(hits, beams, settings, to_array, trace_part):
    """``hits`` with the sky beams wider than ``settings.refine_footprint`` traced again at
    ``settings.refine_tolerance_factor`` times the tolerances (both backends).

    A refined beam's hits are those of the second trace, but for ``steps`` and ``rejected``,
    which add both traces' (the work done for that pixel). ``trace_part(beams, settings)``
    traces a subset and returns hits numpy can read; ``to_array`` turns the merged numpy
    fields into the backend's arrays. Measured on bench_kerr (a = 0.9, 512x512; reference
    rtol 1e-12 on 8192 pixels, itself converged to 1e-10 rad there): the 4 sky rays over
    1e-6 rad (up to 4.6e-6) all have footprints > 16 rad; with ``refine_footprint=1`` 661
    beams (0.25 %) are traced again at 0.1 x rtol, in 0.3 s of an 11 s frame, and every
    sampled sky ray is within 8.1e-7 rad."""
    wide = (_host(hits.status) == int(Status.SKY)) & (
        _host(hits.beam_major) > settings.refine_footprint
    )
    rows = np.flatnonzero(wide)
    if rows.size == 0:
        return hits
    factor = settings.refine_tolerance_factor
    integrator = dataclasses.replace(
        settings.integrator,
        rtol=settings.integrator.rtol * factor,
        atol=settings.integrator.atol * factor,
    )
    again = trace_part(
        _rows(beams, rows),
        dataclasses.replace(settings, integrator=integrator, refine_footprint=None),
    )

    def merge(first, second, add=False):
        out = np.array(_host(first))
        out[rows] = _host(second) + (out[rows] if add else 0)
        return to_array(out)

    fields = {
        f.name: merge(
            getattr(hits, f.name), getattr(again, f.name), add=f.name in ("steps", "rejected")
        )
        for f in dataclasses.fields(hits)
        if f.name != "event_names"
    }
    return dataclasses.replace(hits, **fields)


def trace_axis_and_refine(
    metric, beams, settings, to_array, progress, trace_part, trace_all, retrace
):
    """The trace sequence of both backends: the beams near the polar axis as rays
    (:func:`trace_with_axis_beams`, ``trace_part``) when there are any, else
    ``trace_all(with_beams)`` for the whole set, then the wide sky beams traced again
    (:func:`refine_wide_beams`, ``retrace``) when ``settings.refine_footprint`` is set."""
    with_beams = beams_requested(beams, settings)
    axis = axis_beam_rows(metric, beams, with_beams)
    if axis is not None:
        hits = trace_with_axis_beams(beams, settings, axis, to_array, progress, trace_part)
    else:
        hits = trace_all(with_beams)
    if settings.refine_footprint is None:
        return hits
    return refine_wide_beams(hits, beams, settings, to_array, retrace)


@functools.partial(jax.jit, static_argnames=("flow", "with_beams"))
def _start_states(metric, x_up, p_down, dx_up, dp_down, flow, with_beams):
    """The flow's initial states (n, size or 3 size) of rays (n, 4) and deviations (n, 2, 4)
    (one compiled program per padded batch size, not one per eager operation and size)."""
    if with_beams:
        return flow.beam_state(metric, x_up, p_down, dx_up, dp_down)
    return flow.state_from_ray(metric, x_up, p_down)


def _integrate_part(metric, stops, settings, with_beams, y_part, span_part, progress=None):
    """:func:`trace_batched` of the flow's start states ``y_part`` (n, size or 3 size) with
    spans ``span_part`` (n,), queued in pieces of at most ``QUEUE_RAYS`` rays."""
    flow = flow_for(metric, settings.flow)
    rhs = flow.beam_rhs if with_beams else flow.ray_rhs
    events = build_events(stops, flow, settings.locate_sky_and_horizon)
    fraction = settings.max_step_fraction
    args = trace_args(metric, stops, step_fraction=0.0 if fraction is None else fraction)
    max_step_fn = None if fraction is None else flow.max_step
    if stops.shapes:
        if fraction is None:
            raise ValueError(
                "a trace with shape stops needs TraceSettings.max_step_fraction "
                "(the shapes' step cap scales it)"
            )
        max_step_fn = shape_capped_max_step(flow)
    integrator = _integrator_settings(settings, flow, with_beams)
    # at most QUEUE_RAYS rays wait on the device at a time (memory bounded by that, not by
    # the number of rays); the results come back to the host after each piece
    n_part = int(np.shape(y_part)[0])
    pieces = []
    for first in range(0, max(n_part, 1), QUEUE_RAYS):
        last = min(first + QUEUE_RAYS, n_part)
        piece_progress = (
            None
            if progress is None
            else (lambda done, _total, first=first: progress(first + done, n_part))
        )
        pieces.append(
            trace_batched(
                rhs,
                y_part[first:last],
                span_part[first:last],
                integrator,
                events=events,
                args=args,
                diagnostic=flow.diagnostic,
                max_step_fn=max_step_fn,
                slots=settings.slots,
                chunk=settings.chunk,
                progress=piece_progress,
            )
        )
    if len(pieces) == 1:
        return pieces[0]
    return jax.tree_util.tree_map(lambda *a: np.concatenate(a), *pieces)


#: columns of a packed beam row (:func:`trace_part`): x_up, p_down, dx_up, dp_down, radius
_PACKED = (4, 4, 8, 8, 1)


def _packed(beams, n_rays: int) -> np.ndarray:
    """The beams as one (n, 25) float64 array (what a worker process is sent)."""
    columns = [
        np.broadcast_to(
            np.asarray(_host(getattr(beams, name)), np.float64), (n_rays,) + shape
        ).reshape(n_rays, -1)
        for name, shape in (
            ("x_up", (4,)),
            ("p_down", (4,)),
            ("dx_up", (2, 4)),
            ("dp_down", (2, 4)),
            ("pixel_radius", ()),
        )
    ]
    return np.concatenate(columns, axis=1)


def trace_part(metric, stops, settings, with_beams, packed, real, progress=None):
    """The hits (numpy arrays) of the packed beams ``packed`` (n, 25) (:func:`_packed`) as
    :func:`trace` gives them in one thread: start states, integration and sky map; rows with
    ``real`` == 0 (padding) are never integrated. The one code path of a part of the beams
    traced in a worker process (:mod:`geodesic.runtime._workers`) or, as its fallback, here."""
    x_up, p_down, dx_up, dp_down, radius = np.split(packed, np.cumsum(_PACKED)[:-1], axis=1)
    n = packed.shape[0]
    beams = Beams(
        x_up=x_up,
        p_down=p_down,
        dx_up=dx_up.reshape(n, 2, 4),
        dp_down=dp_down.reshape(n, 2, 4),
        pixel_radius=radius[:, 0],
    )
    hits = _trace_core(
        metric, beams, stops, settings, with_beams, progress, idle=np.asarray(real) == 0
    )
    return jax.tree_util.tree_map(np.asarray, hits)


def _trace_in_workers(metric, beams, stops, settings, with_beams, progress, n_rays):
    """:func:`trace_part` on ``settings.threads`` parts of the beams in worker processes
    (:func:`geodesic.runtime._parallel.run_in_processes`: each part's start states, integration and
    sky map run there, in parallel), or None where that does not pay: fewer than two parts
    of ``slots`` beams. The parts' ``min_rays`` is the trace's over the parts, so the
    renderer's batches still share one compiled program per worker."""
    workers = min(int(settings.threads), n_rays // max(int(settings.slots), 1))
    if workers < 2:
        return None
    part_settings = dataclasses.replace(
        settings, threads=1, parallel="threads", min_rays=-(-settings.min_rays // workers)
    )
    job = (trace_part, (metric, stops, part_settings, bool(with_beams)))
    hits = run_in_processes(
        job,
        functools.partial(trace_part, *job[1]),
        _packed(beams, n_rays),
        np.ones(n_rays),
        workers,
        progress,
    )
    return jax.tree_util.tree_map(jax.device_put, hits)


def _trace_core(metric, beams, stops, settings, with_beams, progress, idle=None):
    """:func:`trace` without the near-axis split; ``idle`` (n,) bool: rows never integrated
    (padding of a part; their hits are those of the start state)."""
    n_rays = int(np.shape(beams.x_up)[0])
    if settings.parallel == "processes" and idle is None:
        hits = _trace_in_workers(metric, beams, stops, settings, with_beams, progress, n_rays)
        if hits is not None:
            return hits
    flow = flow_for(metric, settings.flow)
    # pad small batches to a power of two (>= 16) so that traces of a few rays share one
    # compiled program; padding rays (copies of ray 0) get an empty span: never integrated
    n_shape = min(max(settings.slots, 1), max(16, 1 << max(n_rays - 1, 0).bit_length()))
    n_shape = max(n_shape, settings.min_rays)
    n_pad = max(n_shape - n_rays, 0)

    def padded(a, shape):
        a = np.broadcast_to(np.asarray(a, np.float64), (n_rays,) + shape)
        return jnp.asarray(pad_with_first_row(a, n_rays + n_pad))

    y0 = _start_states(
        metric,
        padded(beams.x_up, (4,)),
        padded(beams.p_down, (4,)),
        padded(beams.dx_up, (2, 4)),
        padded(beams.dp_down, (2, 4)),
        flow=flow,
        with_beams=bool(with_beams),
    )
    events = build_events(stops, flow, settings.locate_sky_and_horizon)
    span = np.full(n_rays + n_pad, -abs(settings.affine_max))
    span[n_rays:] = 0.0
    if idle is not None:
        span[:n_rays][np.asarray(idle, bool)] = 0.0
    y0 = np.asarray(y0)
    run = functools.partial(_integrate_part, metric, stops, settings, bool(with_beams))
    # one split for the whole input (each part is queued in pieces by _integrate_part), so
    # the parts finish together once, not once per queue piece
    result = run_in_threads(
        run,
        y0,
        span,
        settings.threads,
        settings.slots,
        None if progress is None else lambda done, _total: progress(min(done, n_rays), n_rays),
    )
    # the sky map runs on the padded batch too (one compiled program per padded size), and
    # everything is cut to the n_rays real rays at the end
    status = jnp.asarray(result.status)
    # host-side (numpy) work for the shapes that vary from call to call: an eager jax
    # operation compiles once per shape (tens of ms each, every batch of a render)
    pixel_radius = np.broadcast_to(np.asarray(_host(beams.pixel_radius), np.float64), (n_rays,))
    pixel_radius = jnp.asarray(np.concatenate([pixel_radius, np.ones(n_pad)]))
    y_end = jnp.asarray(result.y)
    out = _finish(metric, y_end, status, with_beams, pixel_radius, flow)
    event_y = jnp.asarray(result.event_y)
    if event_y.shape[1] > 0:
        event_x, event_p = _event_rays(metric, event_y, flow)
    else:
        event_x = event_p = jnp.zeros(event_y.shape[:2] + (4,))
    affine = flow.affine_of_state(y_end, jnp.asarray(result.t))
    n_events = event_y.shape[1]
    event_affine = jnp.reshape(
        flow.affine_of_state(
            jnp.reshape(event_y, (-1, event_y.shape[-1])), jnp.reshape(result.event_t, (-1,))
        ),
        (-1, n_events),
    )
    hits = GeodesicHits(
        status=status,
        affine=affine,
        steps=jnp.asarray(result.n_accepted),
        rejected=jnp.asarray(result.n_rejected),
        constraint=jnp.asarray(result.diag_max),
        event_count=jnp.asarray(result.event_count),
        event_affine=event_affine,
        event_x_up=event_x,
        event_p_down=event_p,
        event_names=tuple(ev.name for ev in events),
        **out,
    )
    # device_put, not jnp.asarray: that compiles a copy program per shape (jax 0.10)
    return jax.tree_util.tree_map(lambda a: jax.device_put(np.asarray(a)[:n_rays]), hits)
