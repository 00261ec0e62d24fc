"""Render a wormhole scene (Dneg / Ellis; any ``metrics.AbstractSphericalWormhole``).

Units and chart as the metric's (G = c = 1, lengths in the throat radius rho; chart (t, l,
theta, phi), signature (-, +, +, +)). Two celestial spheres: the **upper** one (l -> +inf,
``scene.sky``) and the **lower** one (l -> -inf, ``scene.sky_lower``, or ``scene.sky`` when
that is None). Each is looked up at the chart angles (theta, phi) of the sky point.

**Status codes** (``geodesic.Status``; here as JVFT15's picture of a camera looking through the
wormhole): ``0`` (``Status.SKY``) = the sky on the camera's own side of the wormhole (the upper
sphere for a camera at l >= 0), ``1`` (``Status.FAR_SKY``) = the far-side sky, seen through the
throat (the lower sphere for l >= 0); ``8`` / ``9`` (general path only) max steps / failed.

**Fast path** (default; ``render.wormhole_fast_path = true``): the ultrastatic, spherically
symmetric metric makes the whole map a function of one angle (``geodesic.rays._spherical_table``):
the 1-D table of the static camera at (l_c, theta_c, phi_c) is built once (cached by l_c and
the metric's parameters) and every pixel is a lookup. A moving camera's pixel directions are
first aberrated into the static frame (the table's frame); aberration is conformal with linear
scale g = nu_camera / nu_static, so the pixel's cone of radius delta becomes one of radius
g delta there. Channels: ``sky.theta``, ``sky.phi`` (phi in [0, 2 pi)); ``beam.major``,
``beam.minor`` (signed: negative for a parity-flipped image, the sign of det J as in
``geodesic.rays._sky_map``), ``beam.angle`` (mod pi); ``magnification`` = Omega_camera /
Omega_sky = mu_static / g^2; ``redshift`` = g (1 for a static camera); ``steps`` and
``constraint`` 0 (no integration per pixel); ``hit.r``, ``hit.phi`` 0.

**General path** (``render.wormhole_fast_path = false``, the reference; and always with
``render.backend = "torch"``, since the table is built and looked up by jax code only): every
pixel's beam (``camera.beams``) is traced in 3-D by :func:`geodesic.rays._backend.trace` on the
scene's backend, through the metric's own Hamiltonian (JVFT15 A.7), with dop853 (torch:
dopri8) at rtol 1e-12; the sky point, the beam ellipse and the magnification are the trace's
own (:mod:`geodesic.rays._sky_map`, the asymptotic direction of the escaping ray in either
universe; the remaining bending beyond r ~ 1e4 rho is below 1e-8 rad), the same code as for
the black holes.

Shading (both paths): the sky's radiance filtered over the beam's footprint
(``sky.incoming_beam``; footprint radius ``beam_radius_pixels`` pixel pitches, DNGR A.3), or
the point lookup when ``render.beams`` is false, times g^4 (I_nu / nu^3 invariant; g_tt = -1,
so the camera's Doppler factor is the only shift: bolometric radiance scales as g^4).
With spp > 1 the colour is the mean of spp jittered sub-beams, each spp^-1/2 the pixel's size;
the lensing-map channels are those of the pixel's centre.

??? cite
    James, von Tunzelmann, Franklin & Thorne 2015, "Visualizing Interstellar's Wormhole",
    Am. J. Phys. 83, 486, arXiv:1502.03809; DNGR (CQG 32, 065001) A.2-A.3 for the beams.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass

from ..ode import IntegratorSettings
from ..ode._status import Status
from ..rays._backend import resolve_backend, to_numpy
from ..rays._backend import trace as trace_on
from ..rays._spherical_table import build_spherical_table
from ..rays._stops import Stops
from ..rays._trace import TraceSettings
from ..runtime import _compile_clock
from ._accumulator import SampleAccumulator
from ._base import AbstractSky
from ._progress import NoProgress
from ._render import Image, assemble_image, jittered_positions, render_metadata

#: pixels per batch of the fast path (and per sky-lookup chunk: one compiled shape)
BATCH_PIXELS = 1 << 15
#: beams per batch of the general path
BATCH_BEAMS = 1 << 12
#: the footprint handed to a sky filter is capped at this semi-axis (rad): a beam within a
#: small fraction of a pixel of the disc edge can cover the whole sky (the map winds without
#: bound there), and a 0.3 rad filter already averages the sky around the point
MAX_FILTER_AXIS = 0.3
#: sky-lookup chunk sizes, largest first, and the bound on size * major^2 (rad^2) that picks
#: one: a point-star sky's cost per chunk is its size times its busiest beam's stars (~ the
#: cap's area), so beams sorted by footprint go in big chunks while small, in small ones
#: near the rim (32768 beams up to 0.02 rad, 64 up to 0.45 rad)
CHUNK_SIZES = (BATCH_PIXELS, 4096, 512, 64)
CHUNK_AREA_BUDGET = BATCH_PIXELS * 0.02**2
#: the general (reference) path's integrator: 8th order, tight tolerances (|H| < 1e-9)
REFERENCE_TRACE = TraceSettings(
    integrator=IntegratorSettings(method="dop853", rtol=1e-12, atol=1e-14, max_steps=200_000),
    beams=True,
    max_step_fraction=0.5,
)


@pytree_dataclass
class MirroredSky(AbstractSky):
    """``sky`` seen in a mirror phi -> -phi (the ``mirror_lower`` scene option).

    Seen from inside the lower universe, (theta, phi) with the outward normal -e_l form a
    left-handed chart (docs/theory/wormholes.md, "Two skies"); a panorama authored for an observer
    living there appears mirrored unless its phi is reversed. The footprint's parity (the sign
    of ``minor``) and its angle from e_theta toward e_phi flip with it.
    """

    sky: AbstractSky

    def incoming(self, direction):
        return self.sky.incoming(direction * jnp.asarray([1.0, -1.0, 1.0]))

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        return self.sky.incoming_beam(
            theta,
            jnp.mod(-phi, 2.0 * math.pi),
            major,
            -minor,
            jnp.mod(-angle, math.pi),
            magnification,
        )


# ------------------------------------------------------------------------------- the table
_TABLES: dict = {}
_TABLE_CACHE_SIZE = 8


def _table_key(metric, l_camera):
    leaves = tuple(float(v) for v in jax.tree_util.tree_leaves(metric))
    return (type(metric), leaves, float(l_camera))


def spherical_table_for(metric, camera):
    """(table, seconds to build it: 0 when cached): the 1-D table of a static camera at the
    camera's (l, theta, phi), cached by l and the metric's parameters (the angles only rotate
    the map, so they are set on the cached table)."""
    key = _table_key(metric, camera.l)
    seconds = 0.0
    if key not in _TABLES:
        started = time.perf_counter()
        table = build_spherical_table(metric, float(camera.l))
        seconds = time.perf_counter() - started
        if len(_TABLES) >= _TABLE_CACHE_SIZE:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = table
    f64 = lambda v: jnp.asarray(v, jnp.float64)  # noqa: E731
    table = _TABLES[key]
    return dataclasses.replace(
        table, camera_theta=f64(camera.theta), camera_phi=f64(camera.phi)
    ), seconds


# ------------------------------------------------------------------------------ fast path
@jax.jit
def _fast_map(table, camera, pixel_xy, radius_scale):
    """Per-pixel sky map of the fast path (dict of (n,) arrays, module docstring)."""
    n_static, g, radius = camera.static_axes(pixel_xy)
    hit = table.lookup(n_static)
    _, d_chi, _, _ = table.delta_chi(hit.psi)
    # orientation of the camera-sky -> celestial-sphere map (outward normals): psi' = pi -
    # Delta chi plays the polar angle, so it preserves orientation iff -dDelta chi/dpsi and
    # sin Delta chi are both positive (flat space: Delta chi = pi - psi); the camera's
    # (right, up) tangents are left-handed about the look direction, so det J has the
    # opposite sign (flat space: det J = -1, as geodesic.rays._sky_map gives)
    orientation = jnp.sign(-d_chi) * jnp.sign(jnp.sin(hit.delta_chi))
    parity = jnp.where(orientation == 0, -1.0, -orientation)
    static_radius = g * radius * radius_scale
    status = jnp.where(hit.side == table.camera_side, float(Status.SKY), float(Status.FAR_SKY))
    return {
        "side": hit.side,
        "status": status,
        "sky.theta": hit.theta,
        "sky.phi": jnp.mod(hit.phi, 2.0 * math.pi),
        "direction": hit.direction,
        "beam.major": hit.major * static_radius,
        "beam.minor": parity * hit.minor * static_radius,
        "beam.angle": jnp.mod(hit.angle, math.pi),
        "magnification": hit.magnification / g**2,
        "redshift": g,
    }


@functools.partial(jax.jit, static_argnames=("filtered",))
def _sky_light(sky, theta, phi, major, minor, angle, magnification, direction, filtered):
    if filtered:
        return sky.incoming_beam(theta, phi, major, minor, angle, magnification)
    return sky.incoming(direction)


def _shade_side(sky, rows, maps, footprint_scale, filtered):
    """Radiance (k, 3) of the pixels ``rows`` on one sky, in chunks of one compiled shape,
    ordered by footprint size so the stars' search cost of a chunk is that of like beams."""
    out = np.zeros((rows.size, 3))
    if rows.size == 0:
        return out
    major = np.minimum(np.abs(maps["beam.major"][rows]) * footprint_scale, MAX_FILTER_AXIS)
    order = np.argsort(major, kind="stable")
    minor = maps["beam.minor"][rows] * footprint_scale
    minor = np.sign(minor) * np.minimum(np.abs(minor), major)
    fields = (
        maps["sky.theta"][rows],
        maps["sky.phi"][rows],
        major,
        minor,
        maps["beam.angle"][rows],
        maps["magnification"][rows],
        maps["direction"][rows],
    )
    major_sorted = major[order] if filtered else np.zeros(rows.size)
    first = 0
    while first < rows.size:
        for chunk in CHUNK_SIZES:
            if (
                chunk == CHUNK_SIZES[-1]
                or chunk * major_sorted[min(first + chunk, rows.size) - 1] ** 2 <= CHUNK_AREA_BUDGET
            ):
                break
        # a short tail is padded to a power of two (>= 1024): few compiled shapes
        chunk = min(chunk, max(min(1024, chunk), 1 << max(rows.size - first - 1, 0).bit_length()))
        pick = order[first : first + chunk]
        padded = np.resize(pick, chunk)
        args = [jnp.asarray(f[padded]) for f in fields]
        light = np.asarray(_sky_light(sky, *args, filtered=bool(filtered)))
        out[pick] = light[: pick.size]
        first += pick.size
    return out


def _radiance(scene, maps, footprint_scale):
    """g^4-weighted sky radiance (n, 3) for the per-pixel maps of either path."""
    upper = scene.sky
    lower = scene.sky_lower if getattr(scene, "sky_lower", None) is not None else scene.sky
    side = maps["side"]
    rgb = np.zeros((side.size, 3))
    for sky, rows in ((upper, np.flatnonzero(side > 0)), (lower, np.flatnonzero(side < 0))):
        rgb[rows] = _shade_side(sky, rows, maps, footprint_scale, scene.settings.beams)
    return rgb * maps["redshift"][:, None] ** 4


def _fast_batch(table, scene, pixel_xy, radius_scale):
    n = pixel_xy.shape[0]
    padded = np.resize(np.arange(n), max(1024, 1 << max(n - 1, 0).bit_length()))
    out = _fast_map(table, scene.camera, jnp.asarray(pixel_xy[padded]), radius_scale)
    maps = {name: np.asarray(v)[:n] for name, v in out.items()}
    maps["steps"] = np.zeros(n)
    maps["constraint"] = np.zeros(n)
    return maps


# --------------------------------------------------------------------------- general path
@jax.jit
def _camera_beams(camera, pixel_xy, radius_scale):
    beams = camera.beams(pixel_xy)
    beams = dataclasses.replace(beams, pixel_radius=beams.pixel_radius * radius_scale)
    return beams, camera.frequency_ratio(pixel_xy)


def _unit_direction(theta, phi):
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )


def _general_batch(scene, pixel_xy, radius_scale, backend, trace_settings):
    metric, settings = scene.spacetime, scene.settings
    beams, g = _camera_beams(scene.camera, jnp.asarray(pixel_xy), radius_scale)
    stops = Stops(r_escape=settings.escape_radius, horizon=False)
    hits = to_numpy(trace_on(metric, beams, stops, trace_settings, backend=backend))
    status = hits.status
    escaped = status == int(Status.SKY)
    side = np.where(escaped, np.asarray(metric.side(jnp.asarray(hits.x_up))), 0.0)
    camera_side = 1.0 if float(scene.camera.l) >= 0 else -1.0
    maps = {
        "sky.theta": hits.sky_theta,
        "sky.phi": hits.sky_phi,
        "beam.major": hits.beam_major,
        "beam.minor": hits.beam_minor,
        "beam.angle": hits.beam_angle,
        "magnification": hits.magnification,
    }
    maps = {
        name: np.where(escaped, np.asarray(v, dtype=np.float64), 0.0) for name, v in maps.items()
    }
    maps["direction"] = np.where(
        escaped[:, None], _unit_direction(maps["sky.theta"], maps["sky.phi"]), 0.0
    )
    maps["side"] = side
    maps["status"] = np.where(
        escaped,
        np.where(side == camera_side, float(Status.SKY), float(Status.FAR_SKY)),
        status.astype(float),
    )
    maps["redshift"] = np.asarray(g)
    maps["steps"] = np.asarray(hits.steps, dtype=np.float64)
    maps["constraint"] = np.asarray(hits.constraint, dtype=np.float64)
    return maps


# ------------------------------------------------------------------------------- the frame
CHANNELS = (
    "status",
    "sky.theta",
    "sky.phi",
    "beam.major",
    "beam.minor",
    "beam.angle",
    "magnification",
    "redshift",
    "hit.r",
    "hit.phi",
    "steps",
    "constraint",
)


def render_wormhole(scene, *, progress=None, trace_settings=None) -> Image:
    """Render a scene whose spacetime is a spherical wormhole (module docstring).

    ``trace_settings``: the general path's :class:`geodesic.rays._trace.TraceSettings` (None:
    :data:`REFERENCE_TRACE`). With ``render.backend = "torch"`` the general path is used
    whatever ``wormhole_fast_path`` says (the table is jax-only). Metadata as
    :func:`geodesic.rendering._render_spacetime.render_spacetime`'s, plus ``fast_path`` and
    ``table_seconds`` (time to build the 1-D table; 0 when it was cached or not used).
    """
    progress = progress or NoProgress()
    settings = scene.settings
    camera = scene.camera
    width, height, spp = int(camera.width), int(camera.height), settings.spp
    backend = resolve_backend(settings.backend)
    trace_settings = REFERENCE_TRACE if trace_settings is None else trace_settings
    fast = bool(getattr(settings, "wormhole_fast_path", True)) and backend.name == "jax"
    footprint_scale = settings.beam_radius_pixels * math.sqrt(math.pi)
    started, compiled_before = time.perf_counter(), _compile_clock.seconds()
    table, table_seconds = spherical_table_for(scene.spacetime, camera) if fast else (None, 0.0)
    batch = BATCH_PIXELS if fast else BATCH_BEAMS

    def maps_of(xy, radius_scale):
        if fast:
            return _fast_batch(table, scene, xy, radius_scale)
        return _general_batch(scene, xy, radius_scale, backend, trace_settings)

    n_pixels = width * height
    index = np.arange(n_pixels)
    centres = np.stack([index % width + 0.5, index // width + 0.5], axis=-1).astype(np.float64)
    film = SampleAccumulator(n_pixels, None)
    channels = {name: np.zeros(n_pixels) for name in CHANNELS}
    channels["redshift"][:] = 1.0
    progress.start(n_pixels * (1 if spp == 1 else spp + 1), "pixels")
    complete = True
    try:
        for first in range(0, n_pixels, batch):
            rows = index[first : first + batch]
            maps = maps_of(centres[rows], 1.0)
            for name in CHANNELS:
                if name in maps:
                    channels[name][rows] = maps[name]
            progress.update(rows.size)
            if spp == 1:
                film.add(rows, _radiance(scene, maps, footprint_scale), unique=True)
                continue
            for sample in range(spp):
                xy = jittered_positions(rows, sample, settings.seed, width, spp)
                film.add(
                    rows,
                    _radiance(scene, maps_of(xy, 1.0 / math.sqrt(spp)), footprint_scale),
                    unique=True,
                )
                progress.update(rows.size)
    except KeyboardInterrupt:
        complete = False
    finally:
        progress.close()
    rgb = film.mean()
    channels.update(film.statistics())
    seconds = (time.perf_counter() - started, _compile_clock.seconds() - compiled_before)
    meta = render_metadata(
        settings.seed,
        spp,
        settings.backend,
        seconds,
        width,
        height,
        complete,
        timing_extra={"table_seconds": table_seconds, "fast_path": fast},
    )
    return assemble_image(rgb, channels, width, height, meta)
