"""What the engine renders: a resolved scene (built by ``scenes.load``, never by hand-parsing).

Lengths are in scene units (flat scenes) or M (curved; G = c = M = 1).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ._base import AbstractCamera, AbstractSky, SceneObject


@dataclasses.dataclass(frozen=True)
class RenderSettings:
    """Estimator settings.

    * ``spp``: samples per pixel (stratified jitter when a perfect square, else Latin-style
      1-D strata in x and y).
    * ``max_depth``: the most scattering events a path may have (0: emission seen directly).
    * ``rr_depth``: Russian roulette starts after this many scatterings.
    * ``seed``: the RNG seed; the same seed gives the same image bit for bit.
    * ``tile_size``: pixels per tile edge; tiles are the unit of progress and of compilation.
    * ``bounce_channels``: also write ``bounce.k``, the light that scattered exactly k times.
    * ``backend``: "jax" or "torch" (:mod:`geodesic.rays._backend`): the integrator of curved
      renders (black holes; wormholes, where torch uses the general 3-D path, not the jax
      table). The flat path tracer integrates no ODE (straight lines, jax), so there the
      choice changes nothing.
    * ``beams`` (curved scenes): filter sky lookups over each beam's footprint (else point
      lookups); ``beam_radius_pixels``: the footprint's radius in pixel pitches (DNGR: 2);
      ``escape_radius``: where rays join the celestial sphere (M); ``max_crossings``: how many
      times a ray may pass through a semi-transparent disk.
    * ``light_sampling`` (curved scenes): "bsdf" (lights are found by BSDF sampling alone)
      or "nee" (also next-event estimation toward the accretion disk from every non-delta
      vertex, combined by MIS: ``geodesic.rendering._light_sampling``); the flat path tracer always
      combines next-event estimation with BSDF sampling, whatever the setting.
    * ``wormhole_fast_path`` (wormhole scenes): map every pixel through the 1-D table of the
      spherically symmetric sky map (``geodesic.rendering._render_wormhole``); false traces every
      beam in 3-D through the metric's Hamiltonian (the reference, much slower).
    * ``color``: "rgb" (the default: three channels, nothing shifts; faster) or "spectral"
      (each path carries 4 hero wavelengths, the scene's colours upsampled to spectra, the
      film integrating CIE 1931 to linear Rec.709: ``geodesic.rendering._spectral``; flat scenes).
    """

    spp: int = 16
    max_depth: int = 8
    rr_depth: int = 5
    seed: int = 0
    tile_size: int = 64
    bounce_channels: bool = False
    backend: str = "jax"
    beams: bool = True
    beam_radius_pixels: float = 2.0
    escape_radius: float = 1e4
    max_crossings: int = 4
    light_sampling: str = "bsdf"
    wormhole_fast_path: bool = True
    color: str = "rgb"


@dataclasses.dataclass(frozen=True)
class Scene:
    """A resolved scene.

    ``objects`` are the shapes with materials and emitters; ``sky`` lights rays that escape;
    ``spacetime`` is the metric (``None`` or Cartesian Minkowski: straight-line transport);
    ``disk`` an optional accretion disk (:class:`geodesic.rendering._base.AbstractDisk`);
    ``sky_lower`` the lower celestial sphere (l -> -inf) of a wormhole spacetime, ``sky``
    then being the upper one (l -> +inf); None: ``sky`` serves both;
    ``source`` is the resolved scene tree (plain TOML-able data) written into the EXR header;
    ``path`` the file it came from, if any; ``spectral`` the scene's colours as spectra
    (:class:`geodesic.rendering._spectral.AbstractSpectralScene`) when ``settings.color`` is
    "spectral", else None.
    """

    camera: AbstractCamera
    objects: tuple[SceneObject, ...]
    sky: AbstractSky
    settings: RenderSettings = RenderSettings()
    spacetime: Any = None
    disk: Any = None
    sky_lower: AbstractSky | None = None
    source: dict = dataclasses.field(default_factory=dict)
    path: str | None = None
    spectral: Any = None
