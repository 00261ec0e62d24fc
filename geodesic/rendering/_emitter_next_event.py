"""Next-event estimation toward area emitters in curved space, combined with BSDF sampling by
multiple importance sampling (host side).

The estimator is the flat path tracer's (:mod:`geodesic.rendering._estimator`: Kajiya 1986,
Veach 1997 ch. 9): at a vertex x with a non-delta BSDF an emitter is chosen with the flat tracer's
probabilities (:class:`geodesic.rendering._estimator.LightTable`: area times mean radiance), a point
y uniform in its world area (density p_A = 1 / area), and the light arriving along the
connection of :mod:`geodesic.rendering._emitter_connect` is added with weight
f |cos| L_e / p_nee times the power heuristic p_nee^2 / (p_nee^2 + p_bsdf^2), where
p_nee = p_select p_A |det J| per solid angle at x. L_e is the emitter's light along that
geodesic exactly as a BSDF-sampled ray that hit y gets it (its rest frame, the path's
frequency shift). A BSDF-sampled ray from the same vertex that meets an emitter is weighted
p_bsdf^2 / (p_bsdf^2 + p_nee^2) when its direction is in the class (P re-run from the vertex
toward its hit, :func:`emitter_hit_weight`), 1 otherwise.

Random numbers: the vertex's dimensions 2 + 8 d + (0, 1, 2) (d its scattering index) choose
the emitter and the point, the flat estimator's slots for its light sample; the disk's
next-event step (:mod:`geodesic.rendering._next_event`) reads (1, 2) too: the two estimators are
then correlated, which biases neither. Conventions: G = c = M = 1, signature (-, +, +, +).
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from ..rays._stops import SHAPE_STATUS_BASE
from ..runtime._padding import padded_call
from ._emitter_connect import CLASS_TOLERANCE, connect_to_emitter
from ._estimator import LightTable
from ._light_sampling import power_heuristic, vertex_bsdf_toward
from ._next_event import _uniforms, side_normal
from ._scatter import DIMS_PER_BOUNCE, FIRST_BOUNCE_DIM, vertex_redshift, vertex_setup
from ._vec import dot
from ._vertex import emitted, select_rows


@dataclasses.dataclass(frozen=True)
class EmitterLights:
    """The scene's area emitters as next-event estimation samples them (host side):
    ``emissive`` object indices, ``select`` (k,) the probability of choosing each object
    (0 for the others) and ``area`` (k,) its world area (inf for non-emitters)."""

    emissive: tuple[int, ...]
    select: np.ndarray
    area: np.ndarray

    @staticmethod
    def build(objects) -> "EmitterLights":
        table = LightTable.build(objects)
        select = np.zeros(len(objects))
        area = np.full(len(objects), np.inf)
        for index, pdf in zip(table.emissive, table.select_pdf):
            select[index] = pdf
            area[index] = float(objects[index].shape.area())
        return EmitterLights(table.emissive, select, area)

    def density(self, object_index, det):
        """p_nee per steradian (n,) of connections to objects ``object_index`` (n,) whose
        Jacobians have |det J| = ``det`` (world area per steradian): p_select / area
        |det J|."""
        return self.select[object_index] / self.area[object_index] * det


@functools.partial(jax.jit, static_argnames=("emissive",))
def _sample_points(objects, u, cdf, *, emissive):
    """(object index (n,), world point (n, 3), world normal (n, 3)) from uniforms ``u``
    (n, 3): u_0 picks an emitter by the cumulative ``cdf`` (k,), (u_1, u_2) a point on it."""
    which = jnp.minimum(jnp.searchsorted(cdf, u[:, 0], side="right"), len(emissive) - 1)
    samples = [objects[i].shape.sample_area(u[:, 1:3]) for i in emissive]
    chosen = jnp.asarray(emissive, dtype=jnp.int32)[which]
    return (
        chosen,
        select_rows(which, [s[0] for s in samples]),
        select_rows(which, [s[1] for s in samples]),
    )


@jax.jit
def _emitter_radiance(metric, objects, x_up, p_down, object_index, camera_energy):
    """The light (n, 3) an emitter sends along the rays that hit it at (``x_up``, ``p_down``),
    as :func:`geodesic.rendering._scatter.scatter` evaluates it (RGB mode): its rest frame, the
    shift g = ``camera_energy`` / energy there."""
    n = x_up.shape[0]
    v = vertex_setup(
        metric, objects, x_up, p_down, object_index, jnp.zeros((n, 2, 4)), jnp.zeros(n)
    )
    light = emitted(
        objects, object_index, dot(v["normal"], v["wo"]), vertex_redshift(v, camera_energy)
    )
    return jnp.where(jnp.isfinite(light), light, 0.0)


def emitter_next_event(scene, lights: EmitterLights, stops, trace_settings, backend, vertex, stats):
    """The MIS-weighted emitter light (m, 3) reaching m vertices by next-event estimation
    (throughput applied); ``vertex`` as for :func:`geodesic.rendering._next_event.disk_next_event`;
    ``stats`` a :class:`geodesic.rendering._next_event.NeeStats` (its ``emitter_*`` counts)."""
    metric, objects = scene.spacetime, scene.objects
    m = vertex["x_up"].shape[0]
    light = np.zeros((m, 3))
    dims = (FIRST_BOUNCE_DIM + DIMS_PER_BOUNCE * vertex["depth"])[:, None].astype(
        np.uint32
    ) + np.array([0, 1, 2], np.uint32)[None, :]
    u = padded_call(
        lambda *a: _uniforms(np.uint32(scene.settings.seed), *a),
        vertex["pixel_index"].astype(np.uint32),
        vertex["sample_index"].astype(np.uint32),
        dims,
    )
    cdf = np.cumsum(lights.select[list(lights.emissive)])
    chosen, y_world, y_normal = padded_call(
        lambda u_rows: _sample_points(objects, u_rows, jnp.asarray(cdf), emissive=lights.emissive),
        u,
    )
    side = side_normal(vertex["normal"], vertex["normal"], vertex["wo"])
    found = connect_to_emitter(
        metric,
        vertex["x_up"],
        vertex["tetrad"],
        vertex["normal"],
        side,
        vertex["level"],
        vertex["omega"],
        y_world,
        y_normal,
        SHAPE_STATUS_BASE + chosen,
        stops,
        trace_settings,
        backend,
    )
    ok = np.flatnonzero(found.converged)
    stats.emitter_connections += m
    stats.emitter_found += int(ok.size)
    stats.iterations += int(found.iterations.sum())
    if ok.size == 0:
        return light
    v = {k: np.asarray(a)[ok] for k, a in vertex.items()}
    radiance = padded_call(
        lambda *a: _emitter_radiance(metric, objects, *a),
        found.x_up[ok],
        found.p_down[ok],
        chosen[ok].astype(np.int32),
        v["redshift"],
    )
    f_cos, p_bsdf = padded_call(
        lambda *a: vertex_bsdf_toward(metric, objects, *a),
        v["x_up"],
        v["p_down"],
        v["object_index"].astype(np.int32),
        v["dx_up"],
        v["footprint_radius"],
        found.w[ok],
    )
    p_nee = lights.density(chosen[ok], found.det[ok])
    weight = power_heuristic(p_nee, p_bsdf) / np.where(p_nee > 0, p_nee, np.inf)
    contribution = v["throughput"] * f_cos * radiance * weight[:, None]
    light[ok] = np.where(np.isfinite(contribution), contribution, 0.0)
    return light


def emitter_hit_weight(
    scene,
    lights: EmitterLights,
    stops,
    trace_settings,
    backend,
    vertex,
    wi,
    bsdf_pdf,
    object_index,
    y_world,
    y_normal,
):
    """The MIS weight (n,) of BSDF-sampled rays that met an emitter (object ``object_index``
    (n,) at world ``y_world`` with world normal ``y_normal`` (n, 3)) after leaving a
    next-event vertex (``vertex``: a dict of ``x_up``, ``tetrad``, ``normal``, ``side``,
    ``level``, ``omega``) toward the tetrad direction ``wi`` (n, 3) with BSDF density
    ``bsdf_pdf`` (n,): the power heuristic against p_nee where the direction is in the class
    (P(x, y) ends at ``wi``), 1 elsewhere."""
    found = connect_to_emitter(
        scene.spacetime,
        vertex["x_up"],
        vertex["tetrad"],
        vertex["normal"],
        vertex["side"],
        vertex["level"],
        vertex["omega"],
        y_world,
        y_normal,
        SHAPE_STATUS_BASE + object_index,
        stops,
        trace_settings,
        backend,
    )
    in_class = found.converged & (np.linalg.norm(found.w - wi, axis=1) <= CLASS_TOLERANCE)
    p_nee = np.where(in_class, lights.density(object_index, found.det), 0.0)
    return np.where(in_class, power_heuristic(bsdf_pdf, p_nee), 1.0)
