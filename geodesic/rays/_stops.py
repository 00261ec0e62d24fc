"""Stop surfaces of a traced ray, as level sets for the integrator (:mod:`geodesic.ode._events`).

Conventions: G = c = M = 1; radii are the metric's ``radius`` (Boyer-Lindquist r for Kerr in
either chart). The integrator steps from affine parameter 0 toward negative values (rays are
traced backward), and a level set's crossing direction is counted in that stepping order.

* **horizon**: r - r_+ (1 + epsilon) falling through 0 -> ``Status.HORIZON`` (the same test as
  ``metric.terminal``; DNGR A.1 step (v), docs/theory/geodesics.md). Metrics without a horizon
  (r_+ = 0) never trigger it.
* **sky**: r - r_escape rising through 0 (so the ray moves outward) -> ``Status.SKY``.
* **disk**: the equatorial plane, cos(theta) = 0 in spherical-type charts (continuous when theta
  leaves [0, pi] over a pole) or z = 0 in Cartesian-type ones, counted only where
  r_inner <= r <= r_outer at the crossing; terminal (``Status.DISK``) or not (first crossing
  recorded, crossings counted: a semi-transparent disk).
* **extra**: user :class:`LevelSet` functions of (x_up, p_down, metric).
* **shapes**: the scene's surfaces (:class:`geodesic.rendering._base.AbstractShape` with ``level``,
  ``level_where`` and ``distance_bound``), placed in the chart by
  :func:`world_position`; a ray stops on the first one it meets with status
  ``SHAPE_STATUS_BASE + index``. Their parameters travel in the traced ``args`` (so the
  compiled program depends only on which kinds of shape there are), and each step is capped
  so that no ray can jump over a shape (:func:`shape_step_cap`).

The numbers (r_escape, epsilon, disk radii) travel in the traced ``args`` of the integrator,
so changing them does not recompile; the set of surfaces is static.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Callable

import jax.numpy as jnp

from metrics import CARTESIAN_CHARTS, pytree_dataclass, sincos

from ..ode._events import Event
from ..ode._status import Status


@dataclasses.dataclass(frozen=True)
class DiskStop:
    """A thin equatorial disk between ``r_inner`` and ``r_outer`` (in M).

    ``terminal=False`` lets rays continue through the disk; the trace then reports the first
    crossing (state, affine parameter) and the number of crossings.
    """

    r_inner: float
    r_outer: float
    terminal: bool = True


@dataclasses.dataclass(frozen=True)
class LevelSet:
    """A user stop surface g(x_up, p_down, metric) = 0, with g batched (n, 4) -> (n,).

    ``direction``, ``status``, ``terminal``, ``name`` as for :class:`geodesic.ode._events.Event`;
    ``where(x_up, p_down, metric) -> (n,) bool``: a crossing counts only where it is True.
    Reuse the same function object to reuse compiled code.
    """

    fn: Callable
    direction: int = 0
    status: int = int(Status.SURFACE)
    terminal: bool = True
    name: str = ""
    where: Callable | None = None


@dataclasses.dataclass(frozen=True)
class Stops:
    """Which surfaces stop a ray.

    * ``r_escape``: radius of the escape sphere (M). The sky map corrects the bending left
      beyond it to O(M b^3 / r^4) (see :mod:`geodesic.rays._sky_map`), so 1e4 M is plenty for a
      1e-7 rad map; Kerr's frame dragging adds O(a M / r^2) (1e-8 at 1e4 M).
    * ``horizon_epsilon``: stop at r_+ (1 + epsilon).
    * ``horizon``: watch the horizon at all.
    * ``disk``: a :class:`DiskStop` or None.
    * ``extra``: tuple of :class:`LevelSet`.
    * ``shapes``: tuple of shapes (world positions as :func:`world_position` gives them);
      needs a ``max_step_fraction`` in the trace settings (their step cap scales it).
    """

    r_escape: float = 1e4
    horizon_epsilon: float = 1e-3
    horizon: bool = True
    disk: DiskStop | None = None
    extra: tuple = ()
    # not compared or hashed: the shapes are traced values (jax arrays), their kinds reach
    # the compiled program through the structure of the traced args
    shapes: tuple = dataclasses.field(default=(), compare=False, hash=False)


#: the status of a ray stopped on shape k is SHAPE_STATUS_BASE + k (the renderer maps it
#: to ``Status.SURFACE`` and the object index)
SHAPE_STATUS_BASE = 100


@pytree_dataclass
class TraceArgs:
    """Traced arguments of the right-hand side and the stop functions."""

    metric: object
    r_escape: object
    horizon_epsilon: object
    disk_r_inner: object
    disk_r_outer: object
    step_fraction: object
    shapes: object = ()


def trace_args(metric, stops: Stops, step_fraction=0.0) -> TraceArgs:
    disk = stops.disk
    f64 = lambda v: jnp.asarray(v, jnp.float64)  # noqa: E731
    return TraceArgs(
        metric=metric,
        r_escape=f64(stops.r_escape),
        horizon_epsilon=f64(stops.horizon_epsilon),
        disk_r_inner=f64(disk.r_inner if disk else 0.0),
        disk_r_outer=f64(disk.r_outer if disk else 0.0),
        step_fraction=f64(step_fraction),
        shapes=tuple(stops.shapes),
    )


def horizon_level(y, args):
    metric = args.metric
    r_stop = metric.horizon_radius() * (1.0 + args.horizon_epsilon)
    return metric.radius(y[:, :4]) - r_stop


def escape_level(y, args):
    return args.metric.radius(y[:, :4]) - args.r_escape


def plane_level(y, args):
    """cos(theta) (spherical-type charts; the vectorising polynomial of
    :mod:`metrics._sincos`, evaluated every step) or z (Cartesian-type charts)."""
    if args.metric.chart in CARTESIAN_CHARTS:
        return y[:, 3]
    return sincos(y[:, 2])[1]


def in_disk(y, args):
    r = args.metric.radius(y[:, :4])
    return (r >= args.disk_r_inner) & (r <= args.disk_r_outer)


HORIZON_EVENT = Event(horizon_level, direction=-1, status=Status.HORIZON, name="horizon")
ESCAPE_EVENT = Event(escape_level, direction=+1, status=Status.SKY, name="sky")
# the same surfaces without the root search: the ray stops at the end of the step that
# crossed (inside the horizon stop radius, or beyond the escape sphere by at most the step
# cap, e.g. r < 1.5 r_escape for max_step_fraction 0.5; the sky map is asymptotic from there)
_HORIZON_UNLOCATED = dataclasses.replace(HORIZON_EVENT, locate=False)
_ESCAPE_UNLOCATED = dataclasses.replace(ESCAPE_EVENT, locate=False)
_DISK_TERMINAL = Event(
    plane_level, direction=0, status=Status.DISK, terminal=True, name="disk", where=in_disk
)
_DISK_CROSSING = Event(
    plane_level, direction=0, status=Status.DISK, terminal=False, name="disk", where=in_disk
)


@functools.lru_cache(maxsize=None)
def _level_set_event(level_set: LevelSet, flow=None) -> Event:
    # cached so the same LevelSet always gives the same Event object (compile-cache reuse)
    def fn(y, args):
        return level_set.fn(*_flow_ray(flow, y, args), args.metric)

    def where(y, args):
        return level_set.where(*_flow_ray(flow, y, args), args.metric)

    return Event(
        fn,
        direction=level_set.direction,
        status=level_set.status,
        terminal=level_set.terminal,
        name=level_set.name,
        where=None if level_set.where is None else where,
    )


def world_position(metric, x_up):
    """The world point (n, 3) of chart positions ``x_up`` (n, 4): the Cartesian components
    themselves in Cartesian-type charts, r (sin theta cos phi, sin theta sin phi, cos theta)
    with r the metric's ``radius`` in spherical-type ones (continuous where theta leaves
    [0, pi] over a pole) and in a wormhole's (t, l, theta, phi), where r is the areal radius
    r(l) and the frame covers the upper universe (l > 0; the stop surfaces of shapes count
    there only). Scene shapes near a black hole or a throat are placed in this frame."""
    if metric.chart in CARTESIAN_CHARTS:
        return x_up[:, 1:4]
    r = metric.radius(x_up)
    sin_theta, cos_theta = sincos(x_up[:, 2])
    sin_phi, cos_phi = sincos(x_up[:, 3])
    return jnp.stack([r * sin_theta * cos_phi, r * sin_theta * sin_phi, r * cos_theta], axis=-1)


def _flow_ray(flow, y, args):
    if flow is None:
        return y[:, :4], y[:, 4:8]
    return flow.ray_from_state(args.metric, y[:, : flow.size])


@functools.lru_cache(maxsize=None)
def _shape_event(index: int, flow=None) -> Event:
    """The stop surface of shape ``index`` of ``args.shapes`` (cached: one Event object per
    pair, so every trace of the same kinds of shape shares its compiled program)."""

    def fn(y, args):
        x_up, _ = _flow_ray(flow, y, args)
        return args.shapes[index].level(world_position(args.metric, x_up))

    def where(y, args):
        x_up, _ = _flow_ray(flow, y, args)
        on_surface = args.shapes[index].level_where(world_position(args.metric, x_up))
        side = getattr(args.metric, "side", None)  # a wormhole's shapes are in its upper half
        return on_surface if side is None else on_surface & (side(x_up) > 0)

    return Event(
        fn,
        direction=0,
        status=SHAPE_STATUS_BASE + index,
        terminal=True,
        name=f"shape {index}",
        where=where,
    )


#: the smallest step cap near a shape, relative to (1 + r): a ray grazing a surface without
#: meeting it takes steps of this size there, not smaller; a chord of that length can cut
#: into a surface of curvature radius R by (cap^2 / 8 R) at most, far below a pixel
SHAPE_STEP_FLOOR = 1e-4


def shape_step_cap(metric, x_up, p_down, shapes):
    """A cap on |d lambda| (n,) that keeps a ray from stepping over any of ``shapes``: half
    the distance bound to the nearest shape divided by the ray's coordinate speed bound
    |dX/d lambda| <= -p_t / sqrt(-g_tt) (the energy a static observer measures; the world
    frame's lengths are within a factor ~1 of proper lengths outside r = 2 M), floored at
    ``SHAPE_STEP_FLOOR`` (1 + r)."""
    world = world_position(metric, x_up)
    distance = shapes[0].distance_bound(world)
    for shape in shapes[1:]:
        distance = jnp.minimum(distance, shape.distance_bound(world))
    g_tt = metric.g_dd(x_up)[:, 0, 0]
    speed = jnp.abs(p_down[:, 0]) / jnp.sqrt(jnp.maximum(-g_tt, 1e-12))
    r = metric.radius(x_up)
    cap = 0.5 * distance / jnp.maximum(speed, 1e-300)
    return jnp.maximum(cap, SHAPE_STEP_FLOOR * (1.0 + r))


@functools.lru_cache(maxsize=None)
def shape_capped_max_step(flow):
    """``flow.max_step`` (which keeps |d lambda| <= step_fraction r, in the flow's own time)
    scaled down where :func:`shape_step_cap` is tighter: the ratio of the two caps in
    lambda is the ratio in any time along the ray."""

    def fn(y, args):
        x_up, p_down = flow.ray_from_state(args.metric, y[:, : flow.size])
        base = args.step_fraction * args.metric.radius(x_up)
        cap = shape_step_cap(args.metric, x_up, p_down, args.shapes)
        return flow.max_step(y, args) * jnp.minimum(1.0, cap / jnp.maximum(base, 1e-300))

    return fn


@functools.lru_cache(maxsize=None)
def _in_flow(event: Event, flow) -> Event:
    """``event`` (which reads x_up = y[:, :4]) on the states of ``flow``, through its
    ``position``; cached: one Event object per pair (compile-cache reuse)."""
    if flow is None or flow.position is None:
        return event
    position = flow.position

    def fn(y, args):
        return event.fn(position(y, args), args)

    def where(y, args):
        return event.where(position(y, args), args)

    return dataclasses.replace(event, fn=fn, where=None if event.where is None else where)


def build_events(stops: Stops, flow=None, locate_sky_and_horizon: bool = True) -> tuple[Event, ...]:
    """The integrator events for ``stops``, in a fixed order: horizon, sky, disk, extra,
    shapes.

    The built-in surfaces read x_up, through ``flow.position`` where a flow's state does not
    start with it; user level sets get (x_up, p_down) through ``flow.ray_from_state``
    (``flow`` None: the (x_up, p_down) layout of Hamilton's equations).
    ``locate_sky_and_horizon=False`` stops rays at the end of the step that crossed the
    horizon or the escape sphere instead of at the located crossing (cheaper; see
    :class:`geodesic.ode._events.Event` ``locate``).
    """
    if flow is not None and flow.name == "hamiltonian":
        flow = None  # its state is (x_up, p_down) already
    horizon, escape = (
        (HORIZON_EVENT, ESCAPE_EVENT)
        if locate_sky_and_horizon
        else (_HORIZON_UNLOCATED, _ESCAPE_UNLOCATED)
    )
    events = []
    if stops.horizon:
        events.append(_in_flow(horizon, flow))
    events.append(_in_flow(escape, flow))
    if stops.disk is not None:
        events.append(_in_flow(_DISK_TERMINAL if stops.disk.terminal else _DISK_CROSSING, flow))
    events += [_level_set_event(ls, flow) for ls in stops.extra]
    events += [_shape_event(k, flow) for k in range(len(stops.shapes))]
    return tuple(events)
