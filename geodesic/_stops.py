"""Stop surfaces of a traced ray, as level sets for the integrator (:mod:`geodesic._events`).

Conventions: G = c = M = 1; radii are the metric's ``radius`` (Boyer-Lindquist r for Kerr in
either chart). The integrator steps from affine parameter 0 toward negative values (rays are
traced backward), and a level set's crossing direction is counted in that stepping order.

* **horizon**: r - r_+ (1 + epsilon) falling through 0 -> ``Status.HORIZON`` (the same test as
  ``metric.terminal``; DNGR step (v), kerr-dngr.md section 1 note 2). Metrics without a horizon
  (r_+ = 0) never trigger it.
* **sky**: r - r_escape rising through 0 (so the ray moves outward) -> ``Status.SKY``.
* **disk**: the equatorial plane, cos(theta) = 0 in spherical-type charts (continuous when theta
  leaves [0, pi] over a pole) or z = 0 in Cartesian-type ones, counted only where
  r_inner <= r <= r_outer at the crossing; terminal (``Status.DISK``) or not (first crossing
  recorded, crossings counted: a semi-transparent disk).
* **extra**: user :class:`LevelSet` functions of (x_up, p_down, metric).

The numbers (r_escape, epsilon, disk radii) travel in the traced ``args`` of the integrator,
so changing them does not recompile; the set of surfaces is static.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Callable

import jax.numpy as jnp

from metrics import pytree_dataclass
from metrics._base import CARTESIAN_CHARTS
from metrics._sincos import sincos

from ._events import Event
from ._status import Status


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

    ``direction``, ``status``, ``terminal``, ``name`` as for :class:`geodesic._events.Event`.
    Reuse the same function object to reuse compiled code.
    """

    fn: Callable
    direction: int = 0
    status: int = int(Status.SURFACE)
    terminal: bool = True
    name: str = ""


@dataclasses.dataclass(frozen=True)
class Stops:
    """Which surfaces stop a ray.

    * ``r_escape``: radius of the escape sphere (M). The sky map corrects the bending left
      beyond it to O(M b^3 / r^4) (see :mod:`geodesic._sky_map`), so 1e4 M is plenty for a
      1e-7 rad map; Kerr's frame dragging adds O(a M / r^2) (1e-8 at 1e4 M).
    * ``horizon_epsilon``: stop at r_+ (1 + epsilon).
    * ``horizon``: watch the horizon at all.
    * ``disk``: a :class:`DiskStop` or None.
    * ``extra``: tuple of :class:`LevelSet`.
    """

    r_escape: float = 1e4
    horizon_epsilon: float = 1e-3
    horizon: bool = True
    disk: DiskStop | None = None
    extra: tuple = ()


@pytree_dataclass
class TraceArgs:
    """Traced arguments of the right-hand side and the stop functions."""

    metric: object
    r_escape: object
    horizon_epsilon: object
    disk_r_inner: object
    disk_r_outer: object
    step_fraction: object


def trace_args(metric, stops: Stops, step_fraction=0.0) -> TraceArgs:
    disk = stops.disk
    f64 = lambda v: jnp.asarray(v, jnp.float64)  # noqa: E731
    return TraceArgs(metric=metric, r_escape=f64(stops.r_escape),
                     horizon_epsilon=f64(stops.horizon_epsilon),
                     disk_r_inner=f64(disk.r_inner if disk else 0.0),
                     disk_r_outer=f64(disk.r_outer if disk else 0.0),
                     step_fraction=f64(step_fraction))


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
_DISK_TERMINAL = Event(plane_level, direction=0, status=Status.DISK, terminal=True,
                       name="disk", where=in_disk)
_DISK_CROSSING = Event(plane_level, direction=0, status=Status.DISK, terminal=False,
                       name="disk", where=in_disk)


@functools.lru_cache(maxsize=None)
def _level_set_event(level_set: LevelSet, flow=None) -> Event:
    # cached so the same LevelSet always gives the same Event object (compile-cache reuse)
    def fn(y, args):
        if flow is None:
            return level_set.fn(y[:, :4], y[:, 4:8], args.metric)
        x_up, p_down = flow.ray_from_state(args.metric, y[:, :flow.size])
        return level_set.fn(x_up, p_down, args.metric)

    return Event(fn, direction=level_set.direction, status=level_set.status,
                 terminal=level_set.terminal, name=level_set.name)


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


def build_events(stops: Stops, flow=None, locate_sky_and_horizon: bool = True
                 ) -> tuple[Event, ...]:
    """The integrator events for ``stops``, in a fixed order: horizon, sky, disk, extra.

    The built-in surfaces read x_up, through ``flow.position`` where a flow's state does not
    start with it; user level sets get (x_up, p_down) through ``flow.ray_from_state``
    (``flow`` None: the (x_up, p_down) layout of Hamilton's equations).
    ``locate_sky_and_horizon=False`` stops rays at the end of the step that crossed the
    horizon or the escape sphere instead of at the located crossing (cheaper; see
    :class:`geodesic._events.Event` ``locate``).
    """
    if flow is not None and flow.name == "hamiltonian":
        flow = None  # its state is (x_up, p_down) already
    horizon, escape = ((HORIZON_EVENT, ESCAPE_EVENT) if locate_sky_and_horizon
                       else (_HORIZON_UNLOCATED, _ESCAPE_UNLOCATED))
    events = []
    if stops.horizon:
        events.append(_in_flow(horizon, flow))
    events.append(_in_flow(escape, flow))
    if stops.disk is not None:
        events.append(_in_flow(_DISK_TERMINAL if stops.disk.terminal else _DISK_CROSSING, flow))
    events += [_level_set_event(ls, flow) for ls in stops.extra]
    return tuple(events)
