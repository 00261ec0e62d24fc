"""Render a curved-spacetime scene: beams from the camera, traced to their stops, shaded.

For every pixel the camera's beam (the pixel's disc, DNGR = James et al. 2015 CQG 32 065001,
A.2) is traced backward with :func:`geodesic.rays._trace.trace` to the horizon, the celestial
sphere, or the accretion disk. Shading (the rendering equation without scattering: emission
along the ray, I_nu / nu^3 invariant):

* a disk hit adds the disk's redshifted emission (premultiplied by its opacity alpha), and the
  ray continues through the disk with the transmitted fraction (1 - alpha), up to
  ``settings.max_crossings`` crossings, so the disk's secondary and tertiary images appear;
* a ray that escapes adds the sky's radiance filtered over the beam's footprint on the
  celestial sphere (``sky.incoming_beam``; the footprint radius is ``beam_radius_pixels``
  pixel pitches at the camera, DNGR A.3: "twice the pixel separation"), or the point lookup
  ``sky.incoming`` when ``settings.beams`` is false;
* the horizon adds nothing.

The lensing-map channels (docs/architecture.md) come from the ray through each pixel's
exact centre: ``status`` (first stop), ``sky.theta``, ``sky.phi`` (where the ray finally meets
the sky), ``beam.major``, ``beam.minor``, ``beam.angle`` (the footprint's ellipse, radians,
for a beam of the pixel's own size), ``magnification``, ``redshift`` (g at the first disk hit,
1 elsewhere), ``hit.r``, ``hit.phi`` (first disk hit), ``steps`` and ``constraint`` (summed and
maximal over the ray's segments). With spp > 1 the colour is the mean of spp jittered
sub-beams, each spp^-1/2 the size of the pixel's beam.

**Backends.** ``scene.settings.backend`` ("jax" or "torch", :mod:`geodesic.rays._backend`) picks
the integrator of every trace; the camera's beams, the sky and disk shading stay jax (they do
not integrate anything). Trace settings default to
:data:`geodesic.rays._trace.RENDER_TRACE_SETTINGS`; the torch backend has no Mino-time flow and
integrates Hamilton's equations at the same tolerances (``flow`` is ignored there), and
honours ``deviation_error_weight``. The disk is a terminal stop; the transmitted part of a ray
restarts from the crossing, which both backends report just past the plane, so the restart
does not meet the same crossing again.
"""

from __future__ import annotations

import dataclasses
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from ..ode._status import Status
from ..rays._backend import resolve_backend, to_numpy
from ..rays._backend import trace as trace_on
from ..rays._beams import Beams
from ..rays._stops import SHAPE_STATUS_BASE, DiskStop, Stops
from ..rays._trace import RENDER_TRACE_SETTINGS
from ..runtime import _compile_clock
from ..runtime._padding import padded_call
from . import _spectral_paths
from ._accumulator import SampleAccumulator
from ._connect import BEAM_RADIUS, launch_beams, plane_stops
from ._emitter_next_event import EmitterLights, emitter_hit_weight, emitter_next_event
from ._light_sampling import nee_capable, on_disk
from ._next_event import NeeStats, bsdf_hit_weight, disk_next_event, side_normal
from ._progress import NoProgress
from ._render import Image, _tile_order, assemble_image, jittered_positions, render_metadata
from ._scatter import scatter

#: a texture seen by a camera beam is filtered over an ellipse of semi-axes this many times
#: the beam's radius (the equal-area radius of a pixel, pitch / sqrt(pi)): one pixel pitch,
#: pbrt's ray-differential footprint
TEXTURE_FOOTPRINT_SCALE = math.sqrt(math.pi)

#: beams traced per batch: bounds memory (the engine's own working batch is smaller)
BATCH_BEAMS = 1 << 14


def _direction(theta, phi):
    return jnp.stack(
        [jnp.sin(theta) * jnp.cos(phi), jnp.sin(theta) * jnp.sin(phi), jnp.cos(theta)], axis=-1
    )


@jax.jit
def _sky_light(sky, hits_sky, filtered):
    """The beam-filtered sky where ``filtered`` (n,) is True, the point lookup elsewhere."""
    theta, phi, major, minor, angle, magnification = hits_sky
    beam = sky.incoming_beam(theta, phi, major, minor, angle, magnification)
    point = sky.incoming(_direction(theta, phi))
    return jnp.where(filtered[:, None], beam, point)


@jax.jit
def _disk_light(disk, x_up, p_down, camera_energy):
    return disk.shade(x_up, p_down, camera_energy)


@jax.jit
def _camera_beams(camera, pixel_xy, radius_scale):
    beams = camera.beams(pixel_xy)
    energy = camera.frequency_ratio(pixel_xy)
    return Beams(
        x_up=beams.x_up,
        p_down=beams.p_down,
        dx_up=beams.dx_up,
        dp_down=beams.dp_down,
        pixel_radius=beams.pixel_radius * radius_scale,
    ), energy


_CHANNELS = ("sky.theta", "sky.phi", "beam.major", "beam.minor", "beam.angle", "magnification")


class _Paths:
    """Host-side state of the paths of one batch (numpy; sizes vary from segment to segment).

    Row i of every array belongs to path ``path[i]``: its next segment starts at (``x_up``,
    ``p_down``) with weight ``throughput`` (3,), ``camera_energy`` (the frequency the camera
    measures per unit frequency of this segment's momentum), ``depth`` scatterings so far and
    ``crossings`` of the disk; ``beam`` rows are the camera's own beams (deviation vectors
    ``dx_up``, ``dp_down``: their sky lookups are filtered over the beam's footprint).
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def take(self, rows):
        return _Paths(**{k: v[rows] for k, v in self.__dict__.items()})

    @staticmethod
    def concat(parts):
        parts = [p for p in parts if p.path.size]
        if not parts:
            return None
        return _Paths(
            **{k: np.concatenate([getattr(p, k) for p in parts]) for k in parts[0].__dict__}
        )


def _trace_paths(scene, paths, stops, trace_settings, backend, nee=False):
    """Hits (numpy) of every row of ``paths``: the camera's beams as beams, the scattered
    rays as rays (no deviation vectors), each group in one trace. With ``nee``, the rays
    that leave a next-event vertex (``paths.mis``) are traced as beams (their deviation
    vectors give the NEE density of their direction) and stop on the whole equatorial plane
    (:func:`geodesic.rendering._connect.plane_stops`: their first crossing decides their class)."""
    fields = (
        "x_up",
        "p_down",
        "status",
        "steps",
        "constraint",
        "dx_up",
        "dp_down",
        "sky_theta",
        "sky_phi",
        "beam_major",
        "beam_minor",
        "beam_angle",
        "magnification",
    )
    out = {}
    groups = [(paths.beam, stops, True), (~paths.beam & ~paths.mis, stops, False)]
    if nee:
        groups.append((~paths.beam & paths.mis, plane_stops(stops), True))
    for chosen, group_stops, is_beam in groups:
        rows = np.flatnonzero(chosen)
        if rows.size == 0:
            continue
        part = paths.take(rows)
        beams = Beams(
            x_up=part.x_up,
            p_down=part.p_down,
            dx_up=part.dx_up,
            dp_down=part.dp_down,
            pixel_radius=part.pixel_radius,
        )
        settings = dataclasses.replace(trace_settings, beams=is_beam)
        if (
            backend.name == "jax"
            and rows.size < trace_settings.slots
            and trace_settings.min_rays < trace_settings.slots
        ):
            # jax compiles one program per padded batch shape below ``slots``: re-tracing
            # the few rays that go on padded (by repeats) to ``slots`` reuses one program
            # (not needed when the trace pads to ``min_rays`` itself: its padding rays cost
            # nothing, these repeats are traced in full)
            traced = np.resize(np.arange(rows.size), trace_settings.slots)
            beams = jax.tree_util.tree_map(lambda a: np.asarray(a)[traced], beams)
        hits = to_numpy(trace_on(scene.spacetime, beams, group_stops, settings, backend=backend))
        for name in fields:
            value = np.asarray(getattr(hits, name))[: rows.size]
            if name not in out:
                out[name] = np.zeros((paths.path.size,) + value.shape[1:], value.dtype)
            out[name][rows] = value
    return out


def _shade_batch(
    scene,
    pixel_xy,
    radius_scale,
    footprint_scale,
    stops,
    trace_settings,
    backend,
    pixel_index=None,
    sample_index=0,
    nee=None,
    emitters=None,
):
    """Radiance (n, 3), the light per number of scatterings (n, max_depth + 1, 3), and the
    lensing-map channels (dict of (n,)) of the paths through ``pixel_xy``.

    One estimator for every scene: each segment of every path is traced through the
    spacetime (:func:`geodesic.rays._backend.trace`), and what it meets decides what happens
    next: the sky adds its light (filtered over the beam's footprint for the camera's own
    beams), the horizon ends the path, the disk adds its redshifted emission and lets the
    transmitted part go on, and a shape adds its emission and scatters the path by its BSDF
    (:func:`geodesic.rendering._scatter.scatter`) into a new segment, traced along geodesics again.
    ``footprint_scale`` widens the sky filter relative to the traced beam; ``backend`` traces;
    ``pixel_index`` (n,) and ``sample_index`` key the random numbers of the scatterings.
    ``nee``: a :class:`geodesic.rendering._next_event.NeeStats` to sample the disk (if any) by
    next-event estimation at every non-delta vertex, combined with BSDF sampling by MIS
    (:mod:`geodesic.rendering._light_sampling`), and the area emitters ``emitters`` (an
    :class:`geodesic.rendering._emitter_next_event.EmitterLights`, or None) likewise
    (:mod:`geodesic.rendering._emitter_next_event`), counting the connections there; None: BSDF
    sampling only.
    """
    settings = scene.settings
    beams, camera_energy = _camera_beams(scene.camera, jnp.asarray(pixel_xy), radius_scale)
    beams = jax.tree_util.tree_map(np.asarray, beams)
    n = beams.x_up.shape[0]
    pixel_index = np.arange(n) if pixel_index is None else np.asarray(pixel_index)
    sample_index = np.broadcast_to(np.asarray(sample_index, np.uint32), (n,))
    max_depth = settings.max_depth if scene.objects else 0
    # spectral mode: each path carries camera-frame hero wavelengths
    # (geodesic.rendering._spectral_paths)
    spectral = scene.spectral if settings.color == "spectral" else None
    n_channels = 3 if spectral is None else spectral.wavelengths
    wavelengths = (
        np.zeros((n, 0))
        if spectral is None
        else _spectral_paths.path_wavelengths(settings.seed, pixel_index, sample_index, n_channels)
    )
    radiance = np.zeros((n, n_channels))
    by_bounce = np.zeros((n, max_depth + 1, n_channels))
    channels = {
        "status": np.full(n, float(Status.FAILED)),
        "redshift": np.ones(n),
        "hit.r": np.zeros(n),
        "hit.phi": np.zeros(n),
        "hit.object": np.full(n, -1.0),
        "steps": np.zeros(n),
        "constraint": np.zeros(n),
    }
    channels.update({name: np.zeros(n) for name in _CHANNELS})
    paths = _Paths(
        path=np.arange(n),
        x_up=beams.x_up,
        p_down=beams.p_down,
        dx_up=beams.dx_up,
        dp_down=beams.dp_down,
        pixel_radius=np.broadcast_to(beams.pixel_radius, (n,)).copy(),
        throughput=np.ones((n, n_channels)),
        camera_energy=np.asarray(camera_energy),
        wavelengths=wavelengths,
        depth=np.zeros(n, np.int64),
        crossings=np.zeros(n, np.int64),
        beam=np.ones(n, bool),
        mis=np.zeros(n, bool),
        bsdf_pdf=np.zeros(n),
        vertex_world=np.zeros((n, 3)),
        vertex_side=np.zeros((n, 3)),
        mis_emitter=np.zeros(n, bool),
        vertex_x=np.zeros((n, 4)),
        vertex_tetrad=np.zeros((n, 4, 4)),
        vertex_normal=np.zeros((n, 3)),
        vertex_frame_side=np.zeros((n, 3)),
        vertex_level=np.zeros(n),
        vertex_omega=np.zeros(n),
        vertex_wi=np.zeros((n, 3)),
    )
    first_emission = np.ones(n, bool)

    def add(rows, light):
        # a path has one row per segment: plain indexed sums (np.add.at is slow)
        radiance[paths.path[rows]] += light
        by_bounce[paths.path[rows], paths.depth[rows]] += light

    def add_next(rows, light):  # light reaching the vertex of these rows: one bounce more
        radiance[paths.path[rows]] += light
        by_bounce[paths.path[rows], paths.depth[rows] + 1] += light

    first_segment = True  # the camera's beams: their first stop is the status channel
    while paths is not None:
        hits = _trace_paths(
            scene, paths, stops, trace_settings, backend, nee is not None and scene.disk is not None
        )
        status = hits["status"]
        if first_segment:
            channels["status"][paths.path] = np.where(
                status >= SHAPE_STATUS_BASE, float(Status.SURFACE), status
            )
        channels["steps"][paths.path] += hits["steps"]
        channels["constraint"][paths.path] = np.maximum(
            channels["constraint"][paths.path], hits["constraint"]
        )
        going_on = []

        sky = np.flatnonzero(status == int(Status.SKY))
        if sky.size:
            filtered = paths.beam[sky] & bool(settings.beams)
            footprint = (
                hits["sky_theta"][sky],
                hits["sky_phi"][sky],
                hits["beam_major"][sky] * footprint_scale,
                hits["beam_minor"][sky] * footprint_scale,
                hits["beam_angle"][sky],
                hits["magnification"][sky],
            )
            side_of = getattr(scene.spacetime, "side", None)  # a wormhole: two skies
            lower = (
                np.zeros(sky.size, bool)
                if side_of is None
                else np.asarray(side_of(hits["x_up"][sky])) < 0
            )
            light = np.zeros((sky.size, 3))
            lower_sky = scene.sky if scene.sky_lower is None else scene.sky_lower
            for rows, sky_there in ((~lower, scene.sky), (lower, lower_sky)):
                if np.any(rows):
                    light[rows] = padded_call(
                        lambda f, *fp, s=sky_there: _sky_light(s, fp, f),
                        filtered[rows],
                        *(a[rows] for a in footprint),
                    )
            if spectral is not None:  # the sky's spectrum, shifted from infinity
                light = np.asarray(
                    _spectral_paths.sky_light(
                        spectral,
                        paths.camera_energy[sky],
                        -hits["p_down"][sky, 0],
                        paths.wavelengths[sky],
                    )
                )
            if side_of is not None:  # and the camera's Doppler boost, as the table path
                light = light * (paths.camera_energy[sky] ** 4)[:, None]
                camera_lower = float(scene.camera.l) < 0
                far = first_segment & (lower != camera_lower)  # seen through the throat
                channels["status"][paths.path[sky[far]]] = float(Status.FAR_SKY)
            add(sky, paths.throughput[sky] * light)
            camera = sky[paths.beam[sky]]  # the lensing map: the camera's own beams
            for name, key in zip(
                _CHANNELS,
                ("sky_theta", "sky_phi", "beam_major", "beam_minor", "beam_angle", "magnification"),
            ):
                channels[name][paths.path[camera]] = hits[key][camera]

        disk = np.flatnonzero(status == int(Status.DISK))
        if disk.size and scene.disk is not None:
            rgb, alpha, g = padded_call(
                lambda *a: _disk_light(scene.disk, *a),
                hits["x_up"][disk],
                hits["p_down"][disk],
                paths.camera_energy[disk],
            )
            mis = disk[paths.mis[disk]]  # first crossings after an NEE vertex
            if mis.size:
                on = on_disk(scene.disk, hits["x_up"][mis, 1])
                weight = bsdf_hit_weight(
                    scene,
                    hits["x_up"][mis],
                    hits["p_down"][mis],
                    hits["dx_up"][mis],
                    paths.vertex_world[mis],
                    paths.vertex_side[mis],
                    paths.bsdf_pdf[mis],
                )
                factor = np.ones(disk.size)
                factor[paths.mis[disk]] = np.where(on, weight, 1.0)
                rgb = rgb * factor[:, None]
            add(disk, paths.throughput[disk] * rgb)
            on = on_disk(scene.disk, hits["x_up"][disk, 1])
            seen = disk[on]  # (NEE's whole-plane stops also report crossings off it)
            _first_emission(
                channels,
                first_emission,
                paths.path[seen],
                g[on],
                hits["x_up"][seen, 1],
                hits["x_up"][seen, 3],
                -1,
            )
            # the transmitted part goes on from the crossing (just past the plane)
            through = paths.take(disk)
            through.throughput = through.throughput * (1.0 - alpha)[:, None]
            # (a crossing of the plane off the disk, seen by the whole-plane stop of an NEE
            # vertex's first segment, is no crossing of the disk)
            through.crossings = through.crossings + on.astype(np.int64)
            for name in ("x_up", "p_down", "dx_up", "dp_down"):
                setattr(through, name, hits[name][disk])
            camera_rows = through.beam[:, None, None]
            through.dx_up = np.where(camera_rows, through.dx_up, 0.0)
            through.dp_down = np.where(camera_rows, through.dp_down, 0.0)
            through.mis = np.zeros(disk.size, bool)
            # past a crossing of the plane off the disk the ray is still the vertex's
            # BSDF sample (the emitter class's trace crosses there too), not past the disk
            through.mis_emitter = through.mis_emitter & ~on
            keep = (through.throughput.max(axis=1) > 1e-4) & (
                through.crossings <= settings.max_crossings
            )
            going_on.append(through.take(np.flatnonzero(keep)))

        shape = np.flatnonzero(status >= SHAPE_STATUS_BASE)
        if shape.size:
            going_on.append(
                _scatter_paths(
                    scene,
                    paths,
                    hits,
                    shape,
                    max_depth,
                    add,
                    channels,
                    first_emission,
                    pixel_index,
                    sample_index,
                    nee,
                    add_next,
                    stops,
                    trace_settings,
                    backend,
                    emitters,
                )
            )
        paths = _Paths.concat(going_on)
        first_segment = False
    if spectral is not None:  # the film: camera-frame spectra to Rec.709
        radiance, by_bounce = (
            np.asarray(a) for a in _spectral_paths.film(wavelengths, radiance, by_bounce)
        )
    return radiance, by_bounce, channels


def _first_emission(channels, first_emission, path, g, r, phi, obj):
    """Record the redshift and hit coordinates of each path's first emitting hit."""
    new = first_emission[path]
    rows = path[new]
    channels["redshift"][rows] = g[new]
    channels["hit.r"][rows] = r[new]
    channels["hit.phi"][rows] = phi[new]
    channels["hit.object"][rows] = np.broadcast_to(obj, path.shape)[new]
    first_emission[rows] = False


def _scatter_paths(
    scene,
    paths,
    hits,
    rows,
    max_depth,
    add,
    channels,
    first_emission,
    pixel_index,
    sample_index,
    nee=None,
    add_next=None,
    stops=None,
    trace_settings=None,
    backend=None,
    emitters=None,
):
    """The vertex of the rows ``rows`` that stopped on a shape: add their emission (and, with
    ``nee``, the disk light found by next-event estimation through ``add_next``), and the
    scattered paths that go on (a :class:`_Paths`)."""
    settings = scene.settings
    object_index = hits["status"][rows] - SHAPE_STATUS_BASE
    # textures are filtered over the camera's beams only (scattered rays: point lookups)
    dx_vertex = np.where(paths.beam[rows][:, None, None], hits["dx_up"][rows], 0.0)
    spectral = scene.spectral if settings.color == "spectral" else None
    extra = () if spectral is None else (paths.wavelengths[rows],)  # camera-frame nm
    out = padded_call(
        lambda *a: scatter(
            scene.spacetime,
            scene.objects,
            np.uint32(settings.seed),
            *a[:10],
            max_depth=max_depth,
            rr_depth=settings.rr_depth,
            spectral=spectral,
            wavelengths=a[10] if extra else None,
        ),
        hits["x_up"][rows],
        hits["p_down"][rows],
        object_index.astype(np.int32),
        paths.throughput[rows],
        paths.camera_energy[rows],
        paths.depth[rows],
        pixel_index[paths.path[rows]].astype(np.uint32),
        sample_index[paths.path[rows]].astype(np.uint32),
        dx_vertex,
        paths.pixel_radius[rows] * TEXTURE_FOOTPRINT_SCALE,
        *extra,
    )
    if emitters is not None:  # MIS of BSDF samples that met an emitter in NEE's class
        met = np.flatnonzero(paths.mis_emitter[rows] & (emitters.select[object_index] > 0))
        if met.size:
            at = rows[met]
            vertex = {
                "x_up": paths.vertex_x[at],
                "tetrad": paths.vertex_tetrad[at],
                "normal": paths.vertex_normal[at],
                "side": paths.vertex_frame_side[at],
                "level": paths.vertex_level[at],
                "omega": paths.vertex_omega[at],
            }
            weight = emitter_hit_weight(
                scene,
                emitters,
                stops,
                trace_settings,
                backend,
                vertex,
                paths.vertex_wi[at],
                paths.bsdf_pdf[at],
                object_index[met],
                out["world"][met],
                out["world_normal"][met],
            )
            out["emitted"][met] *= weight[:, None]
    add(rows, out["emitted"])
    _first_emission(
        channels,
        first_emission,
        paths.path[rows],
        out["redshift"],
        hits["x_up"][rows, 1],
        hits["x_up"][rows, 3],
        object_index,
    )
    eligible = np.zeros(rows.size, bool)
    if nee is not None:
        eligible = (
            nee_capable(scene.objects)[object_index]
            & (paths.depth[rows] < max_depth)
            & (out["redshift"] > 0)
        )
        at = np.flatnonzero(eligible)
        if at.size:
            vertex = {
                name: out[name][at]
                for name in (
                    "tetrad",
                    "normal",
                    "wo",
                    "level",
                    "omega",
                    "world",
                    "world_normal",
                    "redshift",
                )
            }
            vertex.update(
                x_up=hits["x_up"][rows[at]],
                p_down=hits["p_down"][rows[at]],
                object_index=object_index[at],
                dx_up=dx_vertex[at],
                footprint_radius=paths.pixel_radius[rows[at]] * TEXTURE_FOOTPRINT_SCALE,
                throughput=paths.throughput[rows[at]],
                depth=paths.depth[rows[at]],
                pixel_index=pixel_index[paths.path[rows[at]]],
                sample_index=sample_index[paths.path[rows[at]]],
            )
            if scene.disk is not None:
                add_next(
                    rows[at], disk_next_event(scene, stops, trace_settings, backend, vertex, nee)
                )
            if emitters is not None:
                add_next(
                    rows[at],
                    emitter_next_event(
                        scene, emitters, stops, trace_settings, backend, vertex, nee
                    ),
                )
    alive = np.flatnonzero(out["alive"])
    scattered = paths.take(rows[alive])
    scattered.x_up = out["x_up"][alive]
    scattered.p_down = out["p_down"][alive]
    scattered.throughput = out["throughput"][alive]
    scattered.camera_energy = out["redshift"][alive]
    scattered.depth = scattered.depth + 1
    scattered.beam = np.zeros(alive.size, bool)
    scattered.dx_up = np.zeros_like(scattered.dx_up)
    scattered.dp_down = np.zeros_like(scattered.dp_down)
    # a BSDF sample from a next-event vertex (not from a delta lobe): MIS at its disk hit,
    # with the deviation vectors of its launch (the same launch as the scatter's)
    sampled = eligible[alive] & ~out["delta"][alive]
    scattered.mis = sampled & (scene.disk is not None)
    scattered.mis_emitter = sampled & (emitters is not None)
    scattered.vertex_x = hits["x_up"][rows[alive]]
    for name in ("tetrad", "normal", "level", "omega", "wi"):
        setattr(scattered, "vertex_" + name, out[name][alive])
    scattered.vertex_frame_side = side_normal(
        out["normal"][alive], out["normal"][alive], out["wo"][alive]
    )
    scattered.bsdf_pdf = out["pdf"][alive]
    scattered.vertex_world = out["world"][alive]
    scattered.vertex_side = side_normal(
        out["world_normal"][alive], out["normal"][alive], out["wo"][alive]
    )
    mis = np.flatnonzero(scattered.mis)
    if mis.size:
        at = alive[mis]
        x_new, p_new, dp, _, _ = padded_call(
            lambda *a: launch_beams(scene.spacetime, *a),
            hits["x_up"][rows[at]],
            out["tetrad"][at],
            out["normal"][at],
            out["level"][at],
            out["omega"][at],
            out["wi"][at],
        )
        scattered.x_up[mis], scattered.p_down[mis], scattered.dp_down[mis] = x_new, p_new, dp
        scattered.pixel_radius[mis] = BEAM_RADIUS  # the polar-axis treatment's offset
    return scattered


def render_spacetime(scene, *, progress=None, trace_settings=None) -> Image:
    """Render a scene whose camera is an :class:`geodesic.rendering._base.AbstractBeamCamera`.

    ``trace_settings``: a :class:`geodesic.rays._trace.TraceSettings` for every trace (None:
    :data:`geodesic.rays._trace.RENDER_TRACE_SETTINGS`), e.g. tight tolerances to compare the
    backends. Raises :class:`geodesic.rays._backend.BackendUnavailableError` when the scene's
    backend is not installed."""
    progress = progress or NoProgress()
    settings = scene.settings
    backend = resolve_backend(settings.backend)
    camera = scene.camera
    width, height, spp = int(camera.width), int(camera.height), settings.spp
    disk = scene.disk
    stops = Stops(
        r_escape=settings.escape_radius,
        disk=None
        if disk is None
        else DiskStop(float(disk.inner_edge()), float(disk.outer_radius), terminal=True),
        shapes=tuple(obj.shape for obj in scene.objects),
    )
    # Mino-time Kerr flow at the tolerance that keeps sky directions within 1e-6 rad of a
    # tight reference, rays skimming the photon orbit aside (RENDER_TRACE_SETTINGS)
    trace_settings = RENDER_TRACE_SETTINGS if trace_settings is None else trace_settings
    # the camera's pixel_radius is the equal-area disc of one pixel, pitch / sqrt(pi);
    # the sky filter spans beam_radius_pixels pitches (DNGR A.3)
    footprint_scale = settings.beam_radius_pixels * math.sqrt(math.pi)
    order = _tile_order(width, height, settings.tile_size)
    centres = np.stack([order % width + 0.5, order // width + 0.5], axis=-1).astype(np.float64)
    film = SampleAccumulator(width * height, settings.max_depth if scene.objects else 0)
    lights = EmitterLights.build(scene.objects) if scene.objects else None
    emissive = lights is not None and bool(lights.emissive)
    nee = (
        NeeStats()
        if getattr(settings, "light_sampling", "bsdf") == "nee"
        and (disk is not None or emissive)
        and scene.objects
        else None
    )
    emitters = lights if nee is not None and emissive else None
    maps: dict[str, np.ndarray] = {}
    started, compiled_before = time.perf_counter(), _compile_clock.seconds()
    progress.start(width * height * (1 if spp == 1 else spp + 1), "beams")
    complete = True
    try:
        for first in range(0, order.size, BATCH_BEAMS):
            pixels = order[first : first + BATCH_BEAMS]
            radiance, by_bounce, channels = _shade_batch(
                scene,
                centres[first : first + BATCH_BEAMS],
                1.0,
                footprint_scale,
                stops,
                trace_settings,
                backend,
                pixel_index=pixels,
                sample_index=0,
                nee=nee,
                emitters=emitters,
            )
            for name, values in channels.items():
                maps.setdefault(name, np.zeros(width * height))[pixels] = values
            progress.update(pixels.size)
            if spp == 1:
                film.add(pixels, radiance, by_bounce, unique=True)
                continue
            # several samples of a small frame's pixels per traced batch, up to the trace's
            # working batch (``slots``): fewer calls, each of the same compiled shapes (a
            # larger batch would go to the worker processes: their start and compiles cost
            # more than the calls they save on a small frame)
            group = max(1, min(BATCH_BEAMS, trace_settings.slots) // pixels.size)
            for first_sample in range(0, spp, group):
                samples = np.arange(first_sample, min(spp, first_sample + group))
                rows_pixel = np.tile(pixels, samples.size)
                rows_sample = np.repeat(samples, pixels.size)
                xy = jittered_positions(rows_pixel, rows_sample, settings.seed, width, spp)
                radiance, by_bounce, _ = _shade_batch(
                    scene,
                    xy,
                    1.0 / math.sqrt(spp),
                    footprint_scale,
                    stops,
                    trace_settings,
                    backend,
                    pixel_index=rows_pixel,
                    sample_index=rows_sample,
                    nee=nee,
                    emitters=emitters,
                )
                for k in range(samples.size):  # sample by sample: the film's sum order
                    part = slice(k * pixels.size, (k + 1) * pixels.size)
                    film.add(pixels, radiance[part], by_bounce[part], unique=True)
                progress.update(rows_pixel.size)
    except KeyboardInterrupt:
        complete = False
    finally:
        progress.close()
    rgb = film.mean()
    maps.update(film.statistics())
    if settings.bounce_channels:
        maps.update(film.bounce_channels())
    seconds = (time.perf_counter() - started, _compile_clock.seconds() - compiled_before)
    meta = render_metadata(settings.seed, spp, settings.backend, seconds, width, height, complete)
    if nee is not None:
        meta.update(
            nee_connections=nee.connections,
            nee_failures=nee.failures,
            nee_unconverged=nee.unconverged,
            nee_occluded=nee.occluded,
            nee_newton_traces=nee.iterations,
            nee_emitter_connections=nee.emitter_connections,
            nee_emitter_found=nee.emitter_found,
        )
    return assemble_image(rgb, maps, width, height, meta)
