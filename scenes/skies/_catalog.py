"""The Yale Bright Star Catalogue (BSC5) as a celestial sphere of point stars.

Data: ``scenes/data/bsc5.dat``, the Bright Star Catalogue, 5th revised edition (D. Hoffleit and
W. H. Warren Jr. 1991; astronomical data centre catalogue V/50), fixed-width, one star a line
(the columns: CDS catalogue V/50 ReadMe, and :func:`read_bsc5`).

**Frame**: equatorial J2000. The catalogue's +z is the north celestial pole and phi is the
right ascension: theta = pi/2 - declination, phi = RA (so phi = 0 is the vernal equinox, +x).
Rotate the scene, not the catalogue, to put the galactic plane elsewhere.

**Flux**: 10^(-0.4 V) times ``scale`` (Pogson), coloured as a blackbody of the temperature
from B-V by Ballesteros (2012, EPL 97, 34008, eq. 14):
T = 4600 K (1 / (0.92 (B-V) + 1.7) + 1 / (0.92 (B-V) + 0.62)). Stars without B-V get
``DEFAULT_B_V`` = 0.65 (about solar, 5800 K). Filtering over beams as for the procedural
field (``_stars`` module docstring).
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from geodesic import AbstractSky
from metrics import pytree_dataclass

from .._registry import param, register
from ._stars import _background, build_star_index, star_beam_radiance, star_flux_rgb

#: The bundled catalogue.
BSC5_PATH = Path(__file__).resolve().parent.parent / "data" / "bsc5.dat"
#: B-V given to stars whose colour index is blank (about the Sun's, 0.65: T ~ 5800 K).
DEFAULT_B_V = 0.65


def ballesteros_temperature(b_minus_v):
    """Blackbody temperature (K) of a star of colour index B-V (Ballesteros 2012, eq. 14)."""
    bv = np.asarray(b_minus_v, dtype=np.float64)
    return 4600.0 * (1.0 / (0.92 * bv + 1.7) + 1.0 / (0.92 * bv + 0.62))


def _field(line: str, first: int, last: int) -> str:
    """Bytes first..last (1-based, inclusive) of a fixed-width line, stripped."""
    return line[first - 1 : last].strip()


@functools.lru_cache(maxsize=4)
def read_bsc5(path: str | os.PathLike = BSC5_PATH) -> dict[str, np.ndarray]:
    """The catalogue's stars with a position and a V magnitude, as arrays (N,).

    Keys: ``hr`` (int), ``name`` (str), ``ra`` and ``dec`` (J2000, radians), ``v`` (V
    magnitude), ``b_v`` (B-V, NaN where blank). Columns (1-based bytes): HR 1-4, name 5-14,
    RA h m s 76-77, 78-79, 80-83; Dec sign, d, m, s 84, 85-86, 87-88, 89-90; V 103-107; B-V
    110-114. Lines without a J2000 position or a V magnitude are skipped.
    Raises ``FileNotFoundError`` naming the path if it is missing.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"star catalogue not found: {path}")
    hr, name, ra, dec, v, b_v = [], [], [], [], [], []
    with open(path, encoding="ascii", errors="replace") as file:
        for line in file:
            line = line.rstrip("\n").ljust(114)
            ra_h, ra_m, ra_s = _field(line, 76, 77), _field(line, 78, 79), _field(line, 80, 83)
            sign = _field(line, 84, 84)
            dec_d, dec_m, dec_s = (_field(line, 85, 86), _field(line, 87, 88), _field(line, 89, 90))
            magnitude = _field(line, 103, 107)
            if not (ra_h and ra_m and ra_s and dec_d and dec_m and dec_s and magnitude):
                continue
            hr.append(int(_field(line, 1, 4)))
            name.append(_field(line, 5, 14))
            ra.append((int(ra_h) + int(ra_m) / 60.0 + float(ra_s) / 3600.0) * math.pi / 12.0)
            declination = int(dec_d) + int(dec_m) / 60.0 + int(dec_s) / 3600.0
            dec.append(math.radians(-declination if sign == "-" else declination))
            v.append(float(magnitude))
            colour = _field(line, 110, 114)
            b_v.append(float(colour) if colour else math.nan)
    return {
        "hr": np.asarray(hr, dtype=np.int64),
        "name": np.asarray(name),
        "ra": np.asarray(ra),
        "dec": np.asarray(dec),
        "v": np.asarray(v),
        "b_v": np.asarray(b_v),
    }


@register("sky", "catalog")
@pytree_dataclass
class CatalogSky(AbstractSky):
    """The naked-eye night sky of the Bright Star Catalogue, filtered over each beam.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``path`` | path (static) | the bundled bsc5.dat | a BSC5-format catalogue |
    | ``magnitude_limit`` | float | 99 | keep stars with V <= this |
    | ``scale`` | float >= 0 | 1 | luminance flux (radiance x sr) of a V = 0 star |
    | ``background`` | radiance | 0 | radiance between the stars |
    | ``n_bands`` | int (static) | 180 | theta bands of the search index |

    ```toml
    [sky]
    type = "catalog"
    magnitude_limit = 6.0
    scale = 1e-3
    ```

    Frame and photometry as in the module docstring (theta = pi/2 - Dec, phi = RA, J2000).
    ``incoming(direction)`` is the background; ``incoming_beam`` adds the stars.
    """

    path: str = param(
        "", kind="path", doc="BSC5-format star catalogue (default: bundled)", static=True
    )
    magnitude_limit: float = param(99.0, kind="float", doc="faintest V magnitude kept")
    scale: float = param(1.0, kind="float", doc="luminance flux of a V = 0 star", min=0.0)
    background: object = param(0.0, kind="radiance", doc="radiance between the stars")
    n_bands: int = param(
        180, kind="int", doc="theta bands of the star search index", min=1, static=True
    )
    #: the stars, sorted for lookup; read from ``path`` if not given
    index: object = None

    def __post_init__(self):
        if self.index is None:
            stars = read_bsc5(self.path or BSC5_PATH)
            keep = stars["v"] <= float(self.magnitude_limit)
            b_v = np.where(np.isfinite(stars["b_v"]), stars["b_v"], DEFAULT_B_V)[keep]
            flux = star_flux_rgb(stars["v"][keep], ballesteros_temperature(b_v), float(self.scale))
            theta = 0.5 * math.pi - stars["dec"][keep]
            index = build_star_index(theta, stars["ra"][keep], flux, self.n_bands)
            object.__setattr__(self, "index", index)

    def incoming(self, direction):
        """The background radiance (*b, 3) (point stars have no solid angle)."""
        return _background(self.background, jnp.shape(direction)[:-1])

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        """Background + stars filtered over beam footprints (*b, 3); magnification ignored
        (``_stars`` module docstring)."""
        stars = star_beam_radiance(self.index, theta, phi, major, minor, angle)
        return _background(self.background, jnp.shape(theta)) + stars
