"""Stop surfaces and crossing events for the batched integrator (:mod:`geodesic.ode`).

An event is a scalar level-set function g(y, args) -> (n,) of the state (a ray's chart position
and momentum, say), a crossing direction, and what a crossing means:

* ``direction = +1``: only crossings from g < 0 to g >= 0 count (e.g. ``r - r_escape`` on the
  way out); ``-1``: only g > 0 to g <= 0 (e.g. ``r - r_horizon (1 + eps)`` on the way in);
  ``0``: both. A ray that *starts* exactly on g = 0 does not trigger until it crosses again.
* ``terminal = True``: the ray stops at the crossing, with ``status`` (a
  :class:`geodesic.ode._status.Status` code, or any integer label), and its final state is the
  dense-output state *at* the crossing, never the step's overshoot.
* ``terminal = False``: the ray goes on; the integrator counts the crossings (at most one per
  accepted step: two crossings inside one step cancel in the sign test and are missed, so keep
  steps smaller than the feature, e.g. with ``max_step``) and records the first one's state.

The crossing is searched for only between the endpoints of an accepted step: a sign change of g
there is bracketed and (unless the event has ``locate=False``) located on the step's continuous
extension by the Illinois variant of regula falsi (Dowell & Jarratt, BIT 11 (1971) 168-174), to
``event_tol`` in the step fraction theta = (t - t_n)/h. The reported point is the bracket's far end,
so g has already changed sign there (a terminal state is on the far side of its surface by at most
``event_tol |h|`` in t).

Events are frozen dataclasses holding the function; they hash by the function's identity, so
they can be static arguments of jitted code. Reuse the same function objects (not fresh
lambdas) to reuse compiled code.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from ._status import Status


@dataclasses.dataclass(frozen=True)
class Event:
    """A level set g(y, args) = 0 that the integrator watches.

    **Arguments:**

    * ``fn``: g(y, args) -> (n,) for states y of shape (n, d); must be jax-traceable and
      batched (one value per ray).
    * ``direction``: +1 (rising through 0), -1 (falling), 0 (either).
    * ``status``: the status code a terminal crossing assigns (default ``Status.SURFACE``).
    * ``terminal``: stop the ray at the first crossing (True) or count/record it (False).
    * ``name``: a label for reports.
    * ``where``: optional where(y, args) -> (n,) bool, evaluated at the located crossing
      state; a crossing counts only where it is True (e.g. a plane crossed inside a disk's
      annulus). A crossing it rejects is ignored: not terminal, not counted, not recorded.
    * ``locate``: find the crossing on the step's continuous extension (True), or take the
      end of the step in which g changed sign (False: the state is then past the surface by
      up to one step). For surfaces where only the fact of the crossing matters (the horizon;
      the escape sphere, beyond which the sky map is asymptotic anyway), False saves the
      root search, which is a large part of the cost of a step in which some ray stops.
    """

    fn: Callable
    direction: int = 0
    status: int = int(Status.SURFACE)
    terminal: bool = True
    name: str = ""
    where: Callable | None = None
    locate: bool = True

    def __post_init__(self):
        if self.direction not in (-1, 0, 1):
            raise ValueError(f"event direction must be -1, 0 or +1, got {self.direction!r}")
        object.__setattr__(self, "status", int(self.status))


def crossed(event: Event, g_old, g_new):
    """Whether the level set was crossed between g_old and g_new, with the event's direction.

    Strict on the old side (a ray starting on g = 0 is not caught), inclusive on the new side
    (a step ending exactly on g = 0 is). Shapes (n,); NaNs never count as crossings.
    """
    rising = (g_old < 0) & (g_new >= 0)
    falling = (g_old > 0) & (g_new <= 0)
    if event.direction > 0:
        return rising
    if event.direction < 0:
        return falling
    return rising | falling
