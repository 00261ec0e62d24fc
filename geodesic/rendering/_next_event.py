"""The curved renderer's next-event estimation step: for a batch of scattering vertices, the
disk light reached by one sampled connection each, MIS-weighted (host side).

The estimator, its class of connections, its support and the MIS weights are those of
:mod:`geodesic.rendering._light_sampling`; the two-point solve is
:func:`geodesic.rendering._connect.connect`. Conventions: G = c = M = 1, signature (-, +, +, +),
Boyer-Lindquist-type charts.

Random numbers: the vertex's dimensions 2 + 8 d + (1, 2) (d its scattering index) pick the
disk point, the slots the flat estimator uses for its light sample
(:mod:`geodesic.rendering._estimator`); :func:`geodesic.rendering._scatter.scatter` uses
2 + 8 d + (3 ... 6).
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from ..ode._status import Status
from ..rays._stops import SHAPE_STATUS_BASE
from ..runtime._padding import padded_call
from . import _rng
from ._connect import _wrap, connect, connection_stops, plane_jacobian, plane_stops, trace_launch
from ._light_sampling import (
    disk_density,
    in_support,
    power_heuristic,
    sample_disk,
    vertex_bsdf_toward,
)
from ._scatter import DIMS_PER_BOUNCE, FIRST_BOUNCE_DIM

#: a visibility trace counts as reaching y when it ends on the plane this close to the
#: converged connection (its own trace with the shapes as stops: the step caps near shapes
#: change its steps, so it lands within the integrator's tolerance, not Newton's)
VISIBILITY_R_TOLERANCE = 1e-6
VISIBILITY_PHI_TOLERANCE = 1e-6


@dataclasses.dataclass
class NeeStats:
    """Counts over a render: ``connections`` (disk samples in the support, Newton solves
    started) and ``failures`` (solves that did not converge, or whose visibility trace
    ended neither at y nor on a shape); ``emitter_connections`` and ``emitter_found`` the
    same for area emitters (whose class includes visibility: no failure count)."""

    connections: int = 0
    failures: int = 0
    occluded: int = 0
    unconverged: int = 0  # of the failures: Newton did not converge
    iterations: int = 0  # traces spent by Newton, summed over the connections
    emitter_connections: int = 0  # emitter points sampled (geodesic.rendering._emitter_next_event)
    emitter_found: int = 0  # of those: connections in the class (converged, unoccluded)


@jax.jit
def _uniforms(seed, pixel_index, sample_index, dims):
    """The uniforms (n, k) of dimensions ``dims`` (n, k) of each row's (pixel, sample)."""
    return _rng.uniform(seed, pixel_index[:, None], sample_index[:, None], dims)


def side_normal(world_normal, normal, wo):
    """The world normal (n, 3) turned to the side of the surface that ``wo`` leaves from
    (tetrad-frame ``normal``, ``wo``); ``side_normal(normal, normal, wo)`` turns the
    tetrad-frame normal itself."""
    sign = np.where(np.sum(normal * wo, axis=-1) >= 0, 1.0, -1.0)
    return world_normal * sign[:, None]


def disk_next_event(scene, stops, trace_settings, backend, vertex, stats: NeeStats):
    """The MIS-weighted disk light (m, 3) reaching m vertices by next-event estimation
    (throughput applied).

    ``vertex``: a dict of numpy arrays (m rows): ``x_up``, ``p_down`` (the arriving ray at the
    hit), ``object_index``, ``dx_up``, ``footprint_radius`` (as given to
    :func:`geodesic.rendering._scatter.scatter`), and its outputs ``tetrad``, ``normal``, ``wo``,
    ``level``, ``omega``, ``world``, ``world_normal``, ``redshift`` (the camera_energy of
    the light leaving the vertex), the path's ``throughput`` (before Russian roulette),
    ``depth`` (scatterings before this vertex), ``pixel_index``, ``sample_index``.
    """
    settings = scene.settings
    disk, metric = scene.disk, scene.spacetime
    m = vertex["x_up"].shape[0]
    light = np.zeros((m, 3))
    dims = (FIRST_BOUNCE_DIM + DIMS_PER_BOUNCE * vertex["depth"])[:, None].astype(
        np.uint32
    ) + np.array([1, 2], np.uint32)[None, :]
    u = padded_call(
        lambda *a: _uniforms(np.uint32(settings.seed), *a),
        vertex["pixel_index"].astype(np.uint32),
        vertex["sample_index"].astype(np.uint32),
        dims,
    )
    r_y, phi_y, p_y = sample_disk(disk, u)
    sides = side_normal(vertex["world_normal"], vertex["normal"], vertex["wo"])
    mass = float(getattr(metric, "mass", 1.0))
    rows = np.flatnonzero(in_support(vertex["world"], sides, r_y, phi_y, mass))
    if rows.size == 0:
        return light
    stats.connections += int(rows.size)
    take = {k: np.asarray(v)[rows] for k, v in vertex.items()}
    found = connect(
        metric,
        take["x_up"],
        take["tetrad"],
        take["normal"],
        take["level"],
        take["omega"],
        r_y[rows],
        phi_y[rows],
        connection_stops(stops),
        trace_settings,
        backend,
    )
    ok = np.flatnonzero(found.converged)
    stats.failures += int(rows.size - ok.size)
    stats.unconverged += int(rows.size - ok.size)
    stats.iterations += int(found.iterations.sum())
    if ok.size == 0:
        return light
    sub = {k: v[ok] for k, v in take.items()}
    hits = trace_launch(
        metric,
        sub["x_up"],
        sub["tetrad"],
        sub["normal"],
        sub["level"],
        sub["omega"],
        found.w[ok],
        plane_stops(stops),
        trace_settings,
        backend,
    )
    status = np.asarray(hits.status)
    reached = (
        (status == int(Status.DISK))
        & (
            np.abs(hits.x_up[:, 1] - found.x_up[ok, 1])
            <= VISIBILITY_R_TOLERANCE * (1.0 + found.x_up[ok, 1])
        )
        & (np.abs(_wrap(hits.x_up[:, 3] - found.x_up[ok, 3])) <= VISIBILITY_PHI_TOLERANCE)
    )
    blocked = status >= SHAPE_STATUS_BASE  # a shape is in the way
    stats.occluded += int(blocked.sum())
    stats.failures += int((~reached & ~blocked).sum())
    seen = np.flatnonzero(reached)
    if seen.size == 0:
        return light
    v = {k: a[seen] for k, a in sub.items()}
    from ._render_spacetime import _disk_light  # the same disk shading as the BSDF path

    rgb, _, _ = padded_call(
        lambda *a: _disk_light(disk, *a),
        found.x_up[ok][seen],
        found.p_down[ok][seen],
        v["redshift"],
    )
    f_cos, p_bsdf = padded_call(
        lambda *a: vertex_bsdf_toward(metric, scene.objects, *a),
        v["x_up"],
        v["p_down"],
        v["object_index"].astype(np.int32),
        v["dx_up"],
        v["footprint_radius"],
        found.w[ok][seen],
    )
    r_hit = found.x_up[ok][seen, 1]
    p_nee = disk_density(disk, r_hit) * found.det[ok][seen]
    weight = power_heuristic(p_nee, p_bsdf) / np.where(p_nee > 0, p_nee, np.inf)
    contribution = v["throughput"] * f_cos * rgb * weight[:, None]
    contribution = np.where(np.isfinite(contribution), contribution, 0.0)
    light[rows[ok[seen]]] = contribution
    return light


def bsdf_hit_weight(scene, hits_x_up, hits_p_down, hits_dx_up, vertex_world, sides, bsdf_pdf):
    """The MIS weight (n,) of BSDF-sampled rays that ended on the plane at their first
    crossing after an NEE vertex (``hits_*``: their end states and deviation vectors per
    orthonormal launch angle), with the vertex's world position and side normal (n, 3) and
    the BSDF's density ``bsdf_pdf`` (n,) of the sampled direction: the power heuristic
    against p_nee of the same direction (0 off the disk or outside the support)."""
    disk, metric = scene.disk, scene.spacetime
    jac = padded_call(lambda *a: plane_jacobian(metric, *a), hits_x_up, hits_p_down, hits_dx_up)
    det = np.abs(np.linalg.det(np.where(np.isfinite(jac), jac, 0.0)))
    r, phi = hits_x_up[:, 1], hits_x_up[:, 3]
    mass = float(getattr(metric, "mass", 1.0))
    p_nee = disk_density(disk, r) * det * in_support(vertex_world, sides, r, phi, mass)
    return power_heuristic(bsdf_pdf, p_nee)
