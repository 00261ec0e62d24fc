"""Render a curved-spacetime scene: beams from the camera, traced to their stops, shaded.

For every pixel the camera's beam (the pixel's disc, DNGR = James et al. 2015 CQG 32 065001,
A.2) is traced backward with :func:`geodesic._trace.trace` to the horizon, the celestial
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

The lensing-map channels of DESIGN.md ("Contracts") come from the ray through each pixel's
exact centre: ``status`` (first stop), ``sky.theta``, ``sky.phi`` (where the ray finally meets
the sky), ``beam.major``, ``beam.minor``, ``beam.angle`` (the footprint's ellipse, radians,
for a beam of the pixel's own size), ``magnification``, ``redshift`` (g at the first disk hit,
1 elsewhere), ``hit.r``, ``hit.phi`` (first disk hit), ``steps`` and ``constraint`` (summed and
maximal over the ray's segments). With spp > 1 the colour is the mean of spp jittered
sub-beams, each spp^-1/2 the size of the pixel's beam.

**Backends.** ``scene.settings.backend`` ("jax" or "torch", :mod:`geodesic._backend`) picks
the integrator of every trace; the camera's beams, the sky and disk shading stay jax (they do
not integrate anything). Trace settings default to
:data:`geodesic._trace.RENDER_TRACE_SETTINGS`; the torch backend has no Mino-time flow and
integrates Hamilton's equations at the same tolerances (``flow`` is ignored there), and
honours ``deviation_error_weight``. The disk is a terminal stop; the transmitted part of a ray
restarts from the crossing, which both backends report just past the plane, so the restart
does not meet the same crossing again.
"""

from __future__ import annotations

import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from . import _compile_clock
from ._backend import resolve_backend, to_numpy
from ._backend import trace as trace_on
from ._beams import Beams
from ._progress import NoProgress
from ._render import Image, _tile_order, assemble_image, jittered_positions, version
from ._padding import pad_with_first_row
from ._status import Status
from ._stops import DiskStop, Stops
from ._trace import RENDER_TRACE_SETTINGS

#: beams traced per batch: bounds memory (the engine's own working batch is smaller)
BATCH_BEAMS = 1 << 14


#: shading calls are padded to a power of two of at least this many rows: their inputs
#: (the beams that reached the sky, or the disk) have a different count in every batch, and
#: jax compiles one program per shape (about 1 s each for a star sky, measured: most of a
#: small frame's time went into such compiles)
MIN_SHADE_ROWS = 1 << 10


def _bucketed(fn, *arrays):
    """``fn(*arrays)`` on arrays (n, ...) padded by repeats of row 0 to a power of two
    (>= ``MIN_SHADE_ROWS``), cut back to n rows: a few shapes serve every batch."""
    n = int(np.shape(arrays[0])[0])
    size = max(MIN_SHADE_ROWS, 1 << max(n - 1, 0).bit_length())
    out = fn(*(jnp.asarray(pad_with_first_row(a, size)) for a in arrays))
    return jax.tree_util.tree_map(lambda v: np.asarray(v)[:n], out)


def _direction(theta, phi):
    return jnp.stack([jnp.sin(theta) * jnp.cos(phi), jnp.sin(theta) * jnp.sin(phi),
                      jnp.cos(theta)], axis=-1)


@jax.jit
def _sky_light(sky, hits_sky, filtered):
    theta, phi, major, minor, angle, magnification = hits_sky
    beam = sky.incoming_beam(theta, phi, major, minor, angle, magnification)
    point = sky.incoming(_direction(theta, phi))
    return jnp.where(filtered, beam, point)


@jax.jit
def _disk_light(disk, x_up, p_down, camera_energy):
    return disk.shade(x_up, p_down, camera_energy)


@jax.jit
def _camera_beams(camera, pixel_xy, radius_scale):
    beams = camera.beams(pixel_xy)
    energy = camera.frequency_ratio(pixel_xy)
    return Beams(x_up=beams.x_up, p_down=beams.p_down, dx_up=beams.dx_up,
                 dp_down=beams.dp_down, pixel_radius=beams.pixel_radius * radius_scale), energy


def _shade_batch(scene, pixel_xy, radius_scale, footprint_scale, stops, trace_settings,
                 backend):
    """Radiance (n, 3) and the lensing-map channels (dict of (n,)) of beams through
    ``pixel_xy``; ``footprint_scale`` widens the sky filter relative to the traced beam;
    ``backend`` traces (a backend object of :func:`geodesic._backend.resolve_backend`)."""
    settings = scene.settings
    beams, camera_energy = _camera_beams(scene.camera, jnp.asarray(pixel_xy), radius_scale)
    n = beams.x_up.shape[0]
    radiance = np.zeros((n, 3))
    transmittance = np.ones(n)
    channels = {"status": None, "sky.theta": np.zeros(n), "sky.phi": np.zeros(n),
                "beam.major": np.zeros(n), "beam.minor": np.zeros(n), "beam.angle": np.zeros(n),
                "magnification": np.zeros(n), "redshift": np.ones(n), "hit.r": np.zeros(n),
                "hit.phi": np.zeros(n), "steps": np.zeros(n), "constraint": np.zeros(n)}
    active = np.arange(n)
    first_disk = np.ones(n, dtype=bool)
    for crossing in range(settings.max_crossings + 1):
        rows = active
        if backend.name == "jax" and active.size < min(n, trace_settings.slots) and \
                trace_settings.min_rays < min(n, trace_settings.slots):
            # jax compiles one program per padded batch shape below ``slots``: re-tracing
            # the few rays that go on through the disk padded (by repeats) to the first
            # pass's size reuses its program instead of compiling a new one per crossing
            # (not needed when the trace pads to ``min_rays`` itself: its padding rays cost
            # nothing, these repeats are traced in full)
            rows = np.resize(active, min(n, trace_settings.slots))
        hits = to_numpy(trace_on(scene.spacetime,
                                 jax.tree_util.tree_map(lambda a: np.asarray(a)[rows], beams),
                                 stops, trace_settings, backend=backend))
        hits = jax.tree_util.tree_map(lambda a: a[:active.size], hits)
        status = np.asarray(hits.status)
        if channels["status"] is None:
            channels["status"] = status.astype(np.float64)
        channels["steps"][active] += np.asarray(hits.steps)
        channels["constraint"][active] = np.maximum(channels["constraint"][active],
                                                    np.asarray(hits.constraint))
        sky = status == int(Status.SKY)
        if np.any(sky):
            rows = active[sky]
            footprint = tuple(np.asarray(a)[sky] for a in (
                hits.sky_theta, hits.sky_phi, np.asarray(hits.beam_major) * footprint_scale,
                np.asarray(hits.beam_minor) * footprint_scale, hits.beam_angle,
                hits.magnification))
            light = _bucketed(lambda *f: _sky_light(scene.sky, f, jnp.asarray(settings.beams)),
                              *footprint)
            radiance[rows] += transmittance[rows, None] * light
            for name, values in (("sky.theta", hits.sky_theta), ("sky.phi", hits.sky_phi),
                                 ("beam.major", hits.beam_major),
                                 ("beam.minor", hits.beam_minor),
                                 ("beam.angle", hits.beam_angle),
                                 ("magnification", hits.magnification)):
                channels[name][rows] = np.asarray(values)[sky]
        disk = status == int(Status.DISK)
        if scene.disk is None or not np.any(disk):
            break
        rows = active[disk]
        x_up = np.asarray(hits.x_up)[disk]
        p_down = np.asarray(hits.p_down)[disk]
        rgb, alpha, g = _bucketed(lambda *a: _disk_light(scene.disk, *a), x_up, p_down,
                                  np.asarray(camera_energy)[rows])
        radiance[rows] += transmittance[rows, None] * rgb
        transmittance[rows] *= 1.0 - alpha
        first = first_disk[rows]
        channels["redshift"][rows[first]] = g[first]
        channels["hit.r"][rows[first]] = x_up[first, 1]
        channels["hit.phi"][rows[first]] = x_up[first, 3]
        first_disk[rows] = False
        # continue the transmitted part from the crossing (just past the plane)
        go_on = transmittance[rows] > 1e-4
        active = rows[go_on]
        if active.size == 0:
            break
        keep = np.flatnonzero(disk)[go_on]
        # host arrays: their sizes vary from crossing to crossing (no per-shape programs)
        beams_after = Beams(x_up=np.asarray(hits.x_up)[keep],
                            p_down=np.asarray(hits.p_down)[keep],
                            dx_up=np.asarray(hits.dx_up)[keep],
                            dp_down=np.asarray(hits.dp_down)[keep],
                            pixel_radius=np.broadcast_to(np.asarray(beams.pixel_radius),
                                                         (n,))[active])
        beams = _scatter_beams(beams, active, beams_after, n)
    return radiance, channels


def _scatter_beams(beams, rows, new, n):
    """``beams`` with rows ``rows`` replaced by ``new`` (host-side bookkeeping)."""
    fields = {}
    for name in ("x_up", "p_down", "dx_up", "dp_down"):
        values = np.array(np.asarray(getattr(beams, name)))
        values[rows] = np.asarray(getattr(new, name))
        fields[name] = jax.device_put(values)
    radius = np.array(np.broadcast_to(np.asarray(beams.pixel_radius), (n,)))
    return Beams(pixel_radius=jax.device_put(radius), **fields)


def render_spacetime(scene, *, progress=None, trace_settings=None) -> Image:
    """Render a scene whose camera is an :class:`geodesic._base.AbstractBeamCamera`.

    ``trace_settings``: a :class:`geodesic._trace.TraceSettings` for every trace (None:
    :data:`geodesic._trace.RENDER_TRACE_SETTINGS`), e.g. tight tolerances to compare the
    backends. Raises :class:`geodesic._backend.BackendUnavailableError` when the scene's
    backend is not installed."""
    progress = progress or NoProgress()
    settings = scene.settings
    backend = resolve_backend(settings.backend)
    camera = scene.camera
    width, height, spp = int(camera.width), int(camera.height), settings.spp
    disk = scene.disk
    stops = Stops(r_escape=settings.escape_radius,
                  disk=None if disk is None else DiskStop(float(disk.inner_edge()),
                                                          float(disk.outer_radius),
                                                          terminal=True))
    # Mino-time Kerr flow at the tolerance that keeps sky directions within 1e-6 rad of a
    # tight reference, rays skimming the photon orbit aside (RENDER_TRACE_SETTINGS)
    trace_settings = RENDER_TRACE_SETTINGS if trace_settings is None else trace_settings
    # the camera's pixel_radius is the equal-area disc of one pixel, pitch / sqrt(pi);
    # the sky filter spans beam_radius_pixels pitches (DNGR A.3)
    footprint_scale = settings.beam_radius_pixels * math.sqrt(math.pi)
    order = _tile_order(width, height, settings.tile_size)
    centres = np.stack([order % width + 0.5, order // width + 0.5], axis=-1).astype(np.float64)
    rgb = np.zeros((width * height, 3))
    maps: dict[str, np.ndarray] = {}
    started, compiled_before = time.perf_counter(), _compile_clock.seconds()
    progress.start(width * height * (1 if spp == 1 else spp + 1), "beams")
    complete = True
    try:
        for first in range(0, order.size, BATCH_BEAMS):
            pixels = order[first:first + BATCH_BEAMS]
            radiance, channels = _shade_batch(scene, centres[first:first + BATCH_BEAMS], 1.0,
                                              footprint_scale, stops, trace_settings,
                                              backend)
            for name, values in channels.items():
                maps.setdefault(name, np.zeros(width * height))[pixels] = values
            progress.update(pixels.size)
            if spp == 1:
                rgb[pixels] = radiance
                continue
            total = np.zeros((pixels.size, 3))
            for sample in range(spp):
                xy = jittered_positions(pixels, sample, settings.seed, width, spp)
                sub, _ = _shade_batch(scene, xy, 1.0 / math.sqrt(spp), footprint_scale, stops,
                                      trace_settings, backend)
                total += sub
                progress.update(pixels.size)
            rgb[pixels] = total / spp
    except KeyboardInterrupt:
        complete = False
    finally:
        progress.close()
    elapsed = time.perf_counter() - started
    compile_seconds = _compile_clock.seconds() - compiled_before
    meta = {"seed": settings.seed, "spp": spp, "backend": settings.backend,
            "render_seconds": elapsed, "compile_seconds": compile_seconds,
            "paths": width * height * spp, "version": version(), "width": width,
            "height": height, "complete": complete}
    return assemble_image(rgb, maps, width, height, meta)

