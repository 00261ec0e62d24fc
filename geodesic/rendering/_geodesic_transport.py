"""Transport along numerically integrated null geodesics, behind the path tracer's interface.

``Geodesics(metric, objects)`` implements :class:`AbstractTransport` for any metric, so the
estimator of ``geodesic.rendering._estimator`` renders curved scenes with no change: nothing above
the transport knows whether rays are straight. In Minkowski space it must reproduce
``StraightLines`` (tested per pixel, in the Cartesian and the spherical chart).

World frame: the Cartesian frame (x, y, z) of flat space; for a spherical-type chart
(r, theta, phi) the world position is (r sin theta cos phi, r sin theta sin phi, r cos theta)
and a world direction is read in the local static observer's frame, whose spatial legs are
(r-hat, theta-hat, phi-hat). A ray leaving ``origin`` along unit ``direction`` is the null
geodesic with p^mu = e_0^mu + n^a e_a^mu (energy 1 for the static observer) in the static
tetrad e_a of :meth:`AbstractMetric.static_tetrad`; it is integrated forward in its affine
parameter, which traces the backward ray (H is even in p).

Surfaces: the geodesic is integrated in segments of affine length max(``segment_length``,
``segment_fraction`` r), r the chart radius (so far rays reach the escape radius in a few
dozen segments); after each
segment the chord between its end points (in the world frame) is intersected with the scene's
shapes by their own ``intersect``. In flat space the chord *is* the ray, so hits are exact to
the integration tolerance; in curved space the chord departs from the ray by O(segment^2 /
curvature radius): choose ``segment_length`` small against the curvature radius (about r^1.5 /
sqrt(M) near a mass; 0.05 r is a safe start). Rays stop at a horizon (status HORIZON), beyond
``escape_radius`` while moving outward (escaped: object index -1, direction = the last chord's
direction), or after ``max_segments`` (treated as escaped and counted in ``steps``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from metrics import SPHERICAL_CHARTS, AbstractMetric, pytree_dataclass, static_field

from ..ode import IntegratorSettings, integrate
from ..ode._events import Event
from ..ode._status import Status
from ._base import SceneObject
from ._transport import AbstractTransport, Hits, nearest_hit
from ._vec import dot, normalize


def _spherical_basis(position):
    """Unit (r-hat, theta-hat, phi-hat) at world positions (n, 3), each (n, 3)."""
    x, y, z = position[:, 0], position[:, 1], position[:, 2]
    rho = jnp.sqrt(x * x + y * y)
    r = jnp.sqrt(rho * rho + z * z)
    safe_rho = jnp.where(rho > 0, rho, 1.0)
    cos_phi = jnp.where(rho > 0, x / safe_rho, 1.0)
    sin_phi = jnp.where(rho > 0, y / safe_rho, 0.0)
    cos_theta = jnp.where(r > 0, z / jnp.where(r > 0, r, 1.0), 1.0)
    sin_theta = rho / jnp.where(r > 0, r, 1.0)
    r_hat = jnp.stack([sin_theta * cos_phi, sin_theta * sin_phi, cos_theta], axis=-1)
    theta_hat = jnp.stack([cos_theta * cos_phi, cos_theta * sin_phi, -sin_theta], axis=-1)
    phi_hat = jnp.stack([-sin_phi, cos_phi, jnp.zeros_like(x)], axis=-1)
    return r_hat, theta_hat, phi_hat


def _hamilton(y, metric):
    dx, dp = metric.hamiltonian_rhs(y[:, :4], y[:, 4:])
    return jnp.concatenate([dx, dp], axis=-1)


def _horizon_level(y, metric):
    return metric.radius(y[:, :4]) - metric.horizon_radius() * (1.0 + 1e-3)


_HORIZON = Event(_horizon_level, direction=-1, status=int(Status.HORIZON), name="horizon")


@pytree_dataclass
class Geodesics(AbstractTransport):
    """Null-geodesic transport in ``metric`` with ``objects`` as stop surfaces (see module doc).

    Lengths in the metric's units (M for black holes; scene units in flat space).
    ``chart_origin`` (world position of the chart's spatial origin) and ``chart_axes`` (rows:
    the chart's x, y, z axes in world components, orthonormal) place the chart in the world:
    a black hole sits at the origin; a flat scene in a spherical chart can be kept away from
    the chart's singular centre and polar axis.
    """

    metric: AbstractMetric
    objects: tuple[SceneObject, ...]
    segment_length: float = 0.5
    segment_fraction: float = 0.05
    escape_radius: float = 1e3
    chart_origin: object = (0.0, 0.0, 0.0)
    chart_axes: object = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    max_segments: int = static_field(default=4096)
    settings: IntegratorSettings = static_field(default=IntegratorSettings(rtol=1e-10, atol=1e-12))

    # ------------------------------------------------------------------ world <-> chart
    def _spherical(self) -> bool:
        return self.metric.chart in SPHERICAL_CHARTS

    def _local(self, v):
        """World components -> chart-aligned Cartesian components (rotation only)."""
        return v @ jnp.asarray(self.chart_axes, dtype=jnp.float64).T

    def _chart_position(self, position):
        position = self._local(
            position - jnp.asarray(self.chart_origin, dtype=jnp.float64)[None, :]
        )
        t = jnp.zeros(position.shape[:1])
        if not self._spherical():
            return jnp.concatenate([t[:, None], position], axis=-1)
        x, y, z = position[:, 0], position[:, 1], position[:, 2]
        r = jnp.sqrt(x * x + y * y + z * z)
        return jnp.stack(
            [t, r, jnp.arctan2(jnp.sqrt(x * x + y * y), z), jnp.arctan2(y, x)], axis=-1
        )

    def _world_position(self, x_up):
        if self._spherical():
            r, theta, phi = x_up[:, 1], x_up[:, 2], x_up[:, 3]
            local = jnp.stack(
                [
                    r * jnp.sin(theta) * jnp.cos(phi),
                    r * jnp.sin(theta) * jnp.sin(phi),
                    r * jnp.cos(theta),
                ],
                axis=-1,
            )
        else:
            local = x_up[:, 1:4]
        axes = jnp.asarray(self.chart_axes, dtype=jnp.float64)
        return local @ axes + jnp.asarray(self.chart_origin, dtype=jnp.float64)[None, :]

    def _initial_state(self, origin, direction):
        x_up = self._chart_position(origin)
        direction = self._local(direction)
        if self._spherical():
            chart_cartesian = self._local(
                origin - jnp.asarray(self.chart_origin, dtype=jnp.float64)[None, :]
            )
            basis = _spherical_basis(chart_cartesian)
            n_local = jnp.stack([dot(direction, e) for e in basis], axis=-1)
        else:
            n_local = direction
        tetrad = self.metric.static_tetrad(x_up)  # row a: leg a in coordinates
        p_up = tetrad[:, 0, :] + jnp.einsum("na,nam->nm", n_local, tetrad[:, 1:, :])
        p_down = jnp.einsum("nmk,nk->nm", self.metric.g_dd(x_up), p_up)
        return jnp.concatenate([x_up, p_down], axis=-1)

    # ------------------------------------------------------------------------- tracing
    def trace(self, origin, direction, t_min):
        n = origin.shape[0]
        events = (_HORIZON,) if float(self.metric.horizon_radius()) > 0 else ()
        y0 = self._initial_state(origin, direction)

        def body(carry):
            (
                k,
                y,
                position,
                travelled,
                done,
                t_hit,
                index,
                normal,
                uv,
                last_dir,
                first,
                status,
                hit_position,
            ) = carry
            span = jnp.where(
                done,
                0.0,
                jnp.maximum(
                    self.segment_length, self.segment_fraction * self.metric.radius(y[:, :4])
                ),
            )
            # first step = the whole segment: exact in flat space, and the controller
            # shrinks it where curvature needs it
            result = integrate(
                _hamilton,
                y,
                span,
                self.settings,
                events=events,
                args=self.metric,
                h0=jnp.maximum(span, 1e-3),
            )
            new_position = self._world_position(result.y[:, :4])
            chord = new_position - position
            length = jnp.sqrt(dot(chord, chord))
            unit = normalize(chord)
            seg_t, seg_index, seg_normal, seg_uv = nearest_hit(
                self.objects, position, unit, jnp.where(first, t_min, 0.0), length
            )
            hit_now = ~done & (seg_index >= 0)
            horizon = ~done & ~hit_now & (result.status == int(Status.HORIZON))
            r_new = self.metric.radius(result.y[:, :4])
            outward = self.metric.radial_velocity(result.y[:, :4], result.y[:, 4:]) > 0
            escaped = (
                ~done
                & ~hit_now
                & ~horizon
                & ((r_new > self.escape_radius) & outward | (result.status == int(Status.FAILED)))
            )
            t_hit = jnp.where(hit_now, travelled + seg_t, t_hit)
            hit_position = jnp.where(
                hit_now[:, None], position + seg_t[:, None] * unit, hit_position
            )
            failed = result.status == int(Status.FAILED)
            status = jnp.where(hit_now, int(Status.SURFACE), status)
            status = jnp.where(horizon, int(Status.HORIZON), status)
            status = jnp.where(escaped & failed, int(Status.FAILED), status)
            status = jnp.where(escaped & ~failed, int(Status.SKY), status)
            index = jnp.where(hit_now, seg_index, index)
            normal = jnp.where(hit_now[:, None], seg_normal, normal)
            uv = jnp.where(hit_now[:, None], seg_uv, uv)
            moving = ~done & (length > 0)
            last_dir = jnp.where((moving | hit_now)[:, None], unit, last_dir)
            done = done | hit_now | horizon | escaped
            y = jnp.where(done[:, None], y, result.y)
            position = jnp.where(done[:, None], position, new_position)
            travelled = travelled + jnp.where(done, 0.0, length)
            return (
                k + 1,
                y,
                position,
                travelled,
                done,
                t_hit,
                index,
                normal,
                uv,
                last_dir,
                jnp.zeros_like(first),
                status,
                hit_position,
            )

        def cond(carry):
            return (carry[0] < self.max_segments) & ~jnp.all(carry[4])

        carry = (
            jnp.int32(0),
            y0,
            origin,
            jnp.zeros((n,)),
            jnp.zeros((n,), dtype=bool),
            jnp.full((n,), jnp.inf),
            jnp.full((n,), -1, dtype=jnp.int32),
            jnp.zeros((n, 3)),
            jnp.zeros((n, 2)),
            direction,
            jnp.ones((n,), dtype=bool),
            jnp.full((n,), int(Status.MAX_STEPS), dtype=jnp.int32),
            origin,
        )
        final = jax.lax.while_loop(cond, body, carry)
        t_hit, index, normal, uv, last_dir, status, hit_position = (
            final[5],
            final[6],
            final[7],
            final[8],
            final[9],
            final[11],
            final[12],
        )
        # rays still running after max_segments count as escaped with MAX_STEPS status
        return Hits(
            t=t_hit,
            object_index=index,
            position=hit_position,
            normal=normal,
            uv=uv,
            direction=last_dir,
            status=status,
        )

    def occluded(self, origin, direction, distance, t_min):
        hits = self.trace(origin, direction, t_min)
        return hits.t < distance
