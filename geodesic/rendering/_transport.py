"""Light transport between scattering events: ``transport.trace(rays) -> hits``.

The estimator talks to this interface only, so flat and curved rendering are one code path.
``StraightLines`` is the exact geodesic flow of Minkowski space (docs/theory/flat-limit.md); the
numerical geodesic transport of curved spacetimes implements the same two methods.
"""

from __future__ import annotations

import abc

import jax.numpy as jnp

from metrics import pytree_dataclass

from ..ode._status import Status
from ._base import SceneObject


@pytree_dataclass
class Hits:
    """Where a batch of rays ended.

    * ``t`` (n,): path length to the hit (+inf for rays that escaped);
    * ``object_index`` (n,): index into the scene's objects, -1 for escaped rays;
    * ``position`` (n, 3), ``normal`` (n, 3) (unit geometric normal of the hit shape),
      ``uv`` (n, 2);
    * ``direction`` (n, 3): unit direction of travel at the end (at the hit, or at escape:
      the direction on the sky);
    * ``status`` (n,): a :class:`geodesic.ode._status.Status` code: SURFACE for a hit, SKY for an
      escape (the only ones of straight lines), HORIZON, MAX_STEPS or FAILED for curved
      transport. Only SKY rays see the sky; HORIZON, MAX_STEPS and FAILED rays carry no light.
    """

    t: object
    object_index: object
    position: object
    normal: object
    uv: object
    direction: object
    status: object


class AbstractTransport(abc.ABC):
    """Carries rays to the next thing they meet."""

    @abc.abstractmethod
    def trace(self, origin, direction, t_min) -> Hits:
        """Follow rays from ``origin`` (n, 3) along unit ``direction`` (n, 3)."""

    @abc.abstractmethod
    def occluded(self, origin, direction, distance, t_min):
        """True where something blocks the segment [t_min, distance) of each ray (shadow rays)."""


def nearest_hit(objects, origin, direction, t_min, t_max=jnp.inf):
    """The nearest intersection with t_min < t <= t_max along the straight rays ``origin +
    t direction`` over all ``objects``: (t (+inf: none), object index (-1), normal, uv)."""
    n = origin.shape[0]
    best_t = jnp.full((n,), jnp.inf)
    best_index = jnp.full((n,), -1, dtype=jnp.int32)
    best_normal = jnp.zeros((n, 3))
    best_uv = jnp.zeros((n, 2))
    for index, obj in enumerate(objects):
        hit = obj.shape.intersect(origin, direction, t_min)
        closer = (hit.t < best_t) & (hit.t <= t_max)
        best_t = jnp.where(closer, hit.t, best_t)
        best_index = jnp.where(closer, index, best_index)
        best_normal = jnp.where(closer[:, None], hit.normal, best_normal)
        best_uv = jnp.where(closer[:, None], hit.uv, best_uv)
    return best_t, best_index, best_normal, best_uv


@pytree_dataclass
class StraightLines(AbstractTransport):
    """Rays are straight lines (Minkowski space); the nearest hit over all objects wins."""

    objects: tuple[SceneObject, ...]

    def trace(self, origin, direction, t_min):
        best_t, best_index, best_normal, best_uv = nearest_hit(
            self.objects, origin, direction, t_min
        )
        found = jnp.isfinite(best_t)
        position = origin + jnp.where(found, best_t, 0.0)[:, None] * direction
        status = jnp.where(found, int(Status.SURFACE), int(Status.SKY)).astype(jnp.int32)
        return Hits(
            t=best_t,
            object_index=best_index,
            position=position,
            normal=best_normal,
            uv=best_uv,
            direction=direction,
            status=status,
        )

    def occluded(self, origin, direction, distance, t_min):
        blocked = jnp.zeros(origin.shape[:1], dtype=bool)
        for obj in self.objects:
            hit = obj.shape.intersect(origin, direction, t_min)
            blocked = blocked | (hit.t < distance)
        return blocked
