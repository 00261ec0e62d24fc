"""Render a scene: tiles of pixels, batches of samples, the estimator, the film channels.

The image is cut into square tiles (``settings.tile_size``); each batch holds the pixels of one
tile times a chunk of their samples, so every batch has the same shape and the estimator
compiles once. Random numbers are keyed by (seed, global pixel index, sample index), so a
pixel's value does not depend on the tiling or on which tiles ran first.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from importlib import metadata as _metadata

import jax
import jax.numpy as jnp
import numpy as np

from metrics import AbstractSphericalWormhole, Minkowski

from . import _rng, _spectral
from ._accumulator import SampleAccumulator
from ._base import AbstractBeamCamera
from ._estimator import LightTable, trace_paths
from ._geodesic_transport import Geodesics
from ._progress import AbstractProgressMeter, NoProgress
from ._scene import Scene
from ._transport import StraightLines

#: paths traced together in one batch (memory is bounded by this, not by the image size)
DEFAULT_BATCH_PATHS = 1 << 16


@dataclasses.dataclass
class Image:
    """A rendered image: named float channels of shape (height, width), and run metadata."""

    channels: dict[str, np.ndarray]
    metadata: dict[str, object]

    @property
    def rgb(self) -> np.ndarray:
        return np.stack([self.channels["R"], self.channels["G"], self.channels["B"]], axis=-1)


def version() -> str:
    try:
        return _metadata.version("beamtracer")
    except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


def render_metadata(
    seed, spp, backend, seconds, width, height, complete, *, settings_extra=None, timing_extra=None
) -> dict:
    """The run metadata of a render, keys in the order every renderer writes them: ``seed``,
    ``spp``, the renderer's own settings (``settings_extra``), ``backend``,
    ``render_seconds`` and ``compile_seconds`` (the pair ``seconds``), the renderer's own
    timings (``timing_extra``), ``paths`` (pixels x spp), ``version``, ``width``, ``height``
    and ``complete``."""
    render_seconds, compile_seconds = seconds
    return {
        "seed": seed,
        "spp": spp,
        **(settings_extra or {}),
        "backend": backend,
        "render_seconds": render_seconds,
        "compile_seconds": compile_seconds,
        **(timing_extra or {}),
        "paths": width * height * spp,
        "version": version(),
        "width": width,
        "height": height,
        "complete": complete,
    }


def pixel_sample_positions(pixel_index, sample_index, seed, width, spp):
    """Film positions (n, 2) in pixels of the samples: stratified jitter.

    A perfect-square ``spp`` = k^2 puts one jittered sample in each cell of a k x k grid;
    otherwise x is stratified into ``spp`` strips and y is uniform (every sample is still
    uniform over the pixel, so the estimate is unbiased). ``width`` and ``spp`` may be traced.
    """
    jitter = _rng.uniforms(seed, pixel_index, sample_index, 0, 2)
    spp = jnp.asarray(spp, dtype=jnp.int64)
    k = jnp.floor(jnp.sqrt(spp.astype(jnp.float64)) + 0.5).astype(jnp.int64)
    square = k * k == spp
    sample = sample_index.astype(jnp.int64)
    fx = jnp.where(square, ((sample % k) + jitter[:, 0]) / k, (sample + jitter[:, 0]) / spp)
    fy = jnp.where(square, ((sample // k) + jitter[:, 1]) / k, jitter[:, 1])
    pixel = pixel_index.astype(jnp.int64)
    px = (pixel % width).astype(jnp.float64) + fx
    py = (pixel // width).astype(jnp.float64) + fy
    return jnp.stack([px, py], axis=-1)


def jittered_positions(pixels, sample, seed: int, width: int, spp: int) -> np.ndarray:
    """Film positions (n, 2) of sample number ``sample`` (an int, or one per pixel) of each
    pixel in ``pixels`` (host arrays): :func:`pixel_sample_positions`."""
    return np.asarray(
        _pixel_sample_positions_jit(
            np.asarray(pixels, dtype=np.uint32),
            np.broadcast_to(np.asarray(sample, dtype=np.uint32), (np.size(pixels),)),
            np.uint32(seed),
            width,
            spp,
        )
    )


# one compiled program per batch size (eager, its dozen operations compiled one by one)
_pixel_sample_positions_jit = jax.jit(pixel_sample_positions)


def assemble_image(rgb, maps: dict, width: int, height: int, metadata: dict) -> Image:
    """An :class:`Image` from per-pixel rgb (width * height, 3) and named per-pixel maps."""
    image = np.asarray(rgb).reshape(height, width, 3)
    channels = {name: image[..., c] for c, name in enumerate("RGB")}
    for name, values in maps.items():
        channels[name] = np.asarray(values).reshape(height, width)
    return Image(channels=channels, metadata=metadata)


def _tile_order(width: int, height: int, tile: int) -> np.ndarray:
    """All pixel indices, tile by tile (row-major tiles, row-major inside a tile)."""
    order = []
    for y0 in range(0, height, tile):
        for x0 in range(0, width, tile):
            ys, xs = np.mgrid[y0 : min(y0 + tile, height), x0 : min(x0 + tile, width)]
            order.append((ys * width + xs).ravel())
    return np.concatenate(order)


def make_transport(scene: Scene):
    """The transport of the scene's spacetime (straight lines when flat)."""
    if scene.spacetime is None or isinstance(scene.spacetime, Minkowski):
        return StraightLines(scene.objects)  # the exact geodesics of Cartesian Minkowski
    return Geodesics(scene.spacetime, scene.objects)


@dataclasses.dataclass(frozen=True)
class _Static:
    """What the compiled batch function is specialised on (the rest are traced inputs)."""

    max_depth: int
    rr_depth: int
    bounce_channels: bool
    lights: LightTable
    color: str = "rgb"


def _run_batch(content, pixel_index, sample_index, weight, seed, spp, *, static: _Static):
    """Radiance (and per-bounce radiance) of one batch of pixel samples; jit-compiled.

    ``content`` is (camera, objects, sky, transport), and in spectral mode also the scene's
    :class:`~geodesic.rendering._spectral.AbstractSpectralScene`: each path then draws its hero
    wavelengths (RNG dimension ``WAVELENGTH_DIMENSION``), the estimator carries N channels,
    and the film turns them into linear Rec.709 before the weights (``_spectral.film_rgb``).
    """
    camera, objects, sky, transport = content[:4]
    film_xy = pixel_sample_positions(pixel_index, sample_index, seed, camera.width, spp)
    lens_rays = getattr(camera, "generate_lens_rays", None)
    if lens_rays is None:
        origin, direction = camera.generate_rays(film_xy)
    else:  # a lens (depth of field): two more numbers, at dimensions the paths never use
        lens_u = _rng.uniforms(seed, pixel_index, sample_index, camera.lens_dimension, 2)
        origin, direction = lens_rays(film_xy, lens_u)
    if static.color == "spectral":
        radiance, by_bounce = _trace_spectral(
            content[4],
            objects,
            sky,
            transport,
            static,
            origin,
            direction,
            pixel_index,
            sample_index,
            seed,
        )
    else:
        radiance, by_bounce = trace_paths(
            objects,
            sky,
            transport,
            static.lights,
            origin,
            direction,
            pixel_index,
            sample_index,
            seed,
            max_depth=static.max_depth,
            rr_depth=static.rr_depth,
        )
    radiance = radiance * weight[:, None]
    if not static.bounce_channels:
        return radiance, None
    return radiance, by_bounce * weight[:, None, None]


def _trace_spectral(
    spectral, objects, sky, transport, static, origin, direction, pixel_index, sample_index, seed
):
    """:func:`trace_paths` at each path's hero wavelengths, filmed to RGB: (n, 3) and
    (n, max_depth + 1, 3)."""
    u = _rng.uniforms(seed, pixel_index, sample_index, _spectral.WAVELENGTH_DIMENSION, 1)
    wavelengths = _spectral.hero_wavelengths(u[:, 0], spectral.wavelengths)
    objects, sky = spectral.resolve(objects, sky, wavelengths)
    radiance, by_bounce = trace_paths(
        objects,
        sky,
        transport,
        static.lights,
        origin,
        direction,
        pixel_index,
        sample_index,
        seed,
        max_depth=static.max_depth,
        rr_depth=static.rr_depth,
        channels=spectral.wavelengths,
    )
    return (
        _spectral.film_rgb(wavelengths, radiance),
        _spectral.film_rgb(wavelengths[:, None, :], by_bounce),
    )


_COMPILED: dict = {}


def _compiled_batch(content, args, static: _Static):
    """The compiled batch function, cached by the structure and shapes of its inputs, so
    renders of the same scene structure with other sizes, seeds, spp or parameter values
    compile only once. Returns (executable, compile seconds: 0 when cached)."""
    leaves, treedef = jax.tree_util.tree_flatten((content, args))
    key = (treedef, tuple((np.shape(x), np.asarray(x).dtype.str) for x in leaves), static)
    if key in _COMPILED:
        return _COMPILED[key], 0.0
    started = time.perf_counter()
    function = jax.jit(functools.partial(_run_batch, static=static))
    _COMPILED[key] = function.lower(content, *args).compile()
    return _COMPILED[key], time.perf_counter() - started


def _batch_size(jobs: int, batch_paths: int) -> int:
    """A power of two (at least 4096, at most ``batch_paths``): few distinct compiled shapes."""
    return int(min(batch_paths, max(4096, 1 << max(jobs - 1, 1).bit_length())))


def render(
    scene: Scene,
    *,
    progress: AbstractProgressMeter | None = None,
    batch_paths: int = DEFAULT_BATCH_PATHS,
    transport=None,
) -> Image:
    """Render ``scene`` to an :class:`Image` with channels R, G, B (and bounce.k.{R,G,B}).

    Work is a list of (pixel, sample) jobs in tile order, cut into batches of a fixed size
    (memory is bounded by ``batch_paths``, not by the image). Same scene and seed give the
    same image bit for bit. ``progress`` receives the number of finished samples. Compile
    time is reported apart in the metadata (``compile_seconds``, 0 when a compiled function
    was reused) from the whole ``render_seconds``. On KeyboardInterrupt the finished samples
    are kept, each pixel averaged over the samples it got, and ``metadata["complete"]`` is
    False. ``transport`` replaces the scene's own (``make_transport(scene)``), e.g. geodesics
    in a chart placed away from the scene.
    """
    if scene.settings.color == "spectral" and scene.spectral is None:
        raise ValueError(
            'render.color = "spectral" needs the scene\'s spectra '
            "(Scene.spectral): load the scene with scenes.load"
        )
    if isinstance(scene.spacetime, AbstractSphericalWormhole) and not scene.objects:
        # nothing but the two skies: every pixel is a lookup in the 1-D table
        from ._render_wormhole import render_wormhole

        return render_wormhole(scene, progress=progress)
    if isinstance(scene.camera, AbstractBeamCamera):  # curved spacetime: beams, not paths
        from ._render_spacetime import render_spacetime

        return render_spacetime(scene, progress=progress)
    progress = progress or NoProgress()
    settings = scene.settings
    width, height, spp = int(scene.camera.width), int(scene.camera.height), settings.spp
    order = _tile_order(width, height, settings.tile_size)
    job_pixel = np.repeat(order, spp)  # the samples of a pixel are consecutive jobs
    job_sample = np.tile(np.arange(spp), order.size)
    n = _batch_size(job_pixel.size, batch_paths)
    transport = make_transport(scene) if transport is None else transport
    content: tuple = (scene.camera, scene.objects, scene.sky, transport)
    static = _Static(
        settings.max_depth,
        settings.rr_depth,
        settings.bounce_channels,
        LightTable.build(scene.objects),
    )
    if settings.color == "spectral":
        content = content + (scene.spectral,)
        static = dataclasses.replace(static, color="spectral")
    seed = jnp.asarray(settings.seed, dtype=jnp.uint32)

    def batch(first):
        pixel = np.resize(job_pixel[first : first + n], n)  # pad by repeating; weight 0
        sample = np.resize(job_sample[first : first + n], n)
        weight = (np.arange(n) < min(n, job_pixel.size - first)).astype(np.float64)
        return (
            jnp.asarray(pixel, dtype=jnp.uint32),
            jnp.asarray(sample, dtype=jnp.uint32),
            jnp.asarray(weight),
            seed,
            jnp.asarray(spp, dtype=jnp.int64),
        )

    # per pixel: an interrupted render stays unbiased
    film = SampleAccumulator(
        width * height, settings.max_depth if settings.bounce_channels else None
    )
    started = time.perf_counter()
    compiled, compile_seconds = _compiled_batch(content, batch(0), static)
    complete = True
    progress.start(job_pixel.size, "samples")
    try:
        for first in range(0, job_pixel.size, n):
            count = min(n, job_pixel.size - first)
            pixels = job_pixel[first : first + count]
            radiance, by_bounce = compiled(content, *batch(first))
            film.add(
                pixels,
                np.asarray(radiance)[:count],
                None if by_bounce is None else np.asarray(by_bounce)[:count],
            )
            progress.update(count)
    except KeyboardInterrupt:  # keep what is finished: the caller decides what to write
        complete = False
    finally:
        progress.close()
    elapsed = time.perf_counter() - started

    channels = {}
    rgb = film.mean().reshape(height, width, 3)
    for c, name in enumerate("RGB"):
        channels[name] = rgb[..., c]
    for name, values in {**film.bounce_channels(), **film.statistics()}.items():
        channels[name] = values.reshape(height, width)
    # straight lines integrate no ODE: the flat path tracer runs on jax whatever
    # render.backend says (docs/backends.md)
    meta = render_metadata(
        settings.seed,
        spp,
        "jax (flat path tracer: straight lines, no ODE)",
        (elapsed, compile_seconds),
        width,
        height,
        complete,
        settings_extra={"max_depth": settings.max_depth, "color": settings.color},
    )
    return Image(channels=channels, metadata=meta)
