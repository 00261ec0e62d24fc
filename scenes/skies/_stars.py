"""Point stars on the celestial sphere, filtered over beam footprints; the procedural star field.

**Normalisation** (DNGR A.3, made exact here). A star of flux F (radiance x sr, per channel)
at tangent offset y* from a beam's centre adds to that beam the radiance

    L = F w(y*) / Z,      Z = integral of w over the tangent plane = 2 pi s^2 (1 - e^{-1/(2 s^2)})
                                                                       x major |minor|,

with w the truncated Gaussian of ``_ewa`` (s = 0.3 semi-axes). This is the filter-weighted
mean radiance of a delta source, the same definition that makes a constant sky return its
constant, so stars, grid and image skies are filtered alike.

(a) *Total image brightness = F x magnification.* Let the beam of a pixel be the image, under
the lens map's Jacobian J (camera plane -> sky tangent plane), of the camera-side disc of
radius R (DNGR: two pixel pitches), so major |minor| = R^2 |det J| and the magnification is
mu = 1 / |det J|. Summing the pixels' flux L_j Omega_pix over the image, with x_j the pixel
offsets on the camera plane and y* - y_j = J (x* - x_j):

    sum_j L_j Omega_pix = F sum_j w(J^-1 (y* - y_j)) Omega_pix / (c R^2 |det J|)
                        ~ F mu (integral of w d^2x) / (c R^2) = F mu,

because the camera-side weight is the same truncated Gaussian of the disc, whose integral is
c R^2 (c = 2 pi s^2 (1 - e^{-1/(2 s^2)})). So the ``magnification`` argument is not needed for
stars: dividing by the filter's integral over the *sky* ellipse already carries mu (it is
accepted for the common interface and ignored). (b) *Sub-pixel invariance*: the sum over the
pixel grid approximates the integral up to the Poisson-summation ripple ~ 8 exp(-2 pi^2
sigma^2) of the camera-side Gaussian, sigma = s R = 0.6 pixel for R = 2 pixels: 0.7 %, within
DNGR's 2 % (appendix A.3). A beam narrower than 2 pixels in radius raises the ripple.

A degenerate beam (a caustic: minor -> 0) is floored at |minor| >= 1e-9 major, so a star
inside it is very bright but finite; a zero-size or non-finite footprint gets no stars (0).

**Finding the stars of a beam** (no all-pairs). Stars are sorted by the key band * 8 + phi,
with ``n_bands`` equal bands in theta. A beam's candidates are the stars of the bands its
spherical cap (radius asin(major), the largest angle a point inside the ellipse can have under
the orthographic tangent projection) overlaps, and within each band the phi window of the cap,
asin(sin rho / sin theta) (the whole band when the cap holds a pole): one or two
``searchsorted`` ranges per band (two when the window crosses phi = 0). The candidates are
then visited in chunks of ``chunk`` stars in a ``while_loop`` that runs until the busiest beam
of a group has seen all its candidates: **nothing is dropped**. The beams are sorted by their
candidate count and summed in groups of similar cost, so a beam covering half the sky (beside a
critical curve) sets the cost of its own group only. ``candidate_counts`` gives the per-beam
count for diagnostics.

Directions are world-frame / chart angles as for every sky (``_image`` module docstring).
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from geodesic import AbstractSky
from metrics import pytree_dataclass, static_field

from .._color import blackbody_rgb_fast
from .._registry import param, register
from ._ewa import BEAM_FILTER_SIGMA, direction_from_angles, filter_integral, tangent_basis

_KEY_STRIDE = 8.0  # > 2 pi: key = band * 8 + phi keeps bands apart and phi sorted in each
_TWO_PI = 2.0 * math.pi


@pytree_dataclass
class StarIndex:
    """Stars sorted for beam lookup: unit directions (N, 3), flux rgb (N, 3), sort keys (N,).

    Build with :func:`build_star_index`.
    """

    direction: object
    flux_rgb: object
    key: object
    n_bands: int = static_field(default=180)


def build_star_index(theta, phi, flux_rgb, n_bands: int = 180) -> StarIndex:
    """Sort stars at (theta, phi) (N,) with fluxes (N, 3) into ``n_bands`` theta bands (numpy)."""
    theta = np.clip(np.asarray(theta, dtype=np.float64), 0.0, math.pi)
    phi = np.mod(np.asarray(phi, dtype=np.float64), _TWO_PI)
    flux_rgb = np.asarray(flux_rgb, dtype=np.float64).reshape(-1, 3)
    band = np.minimum(np.floor(theta / math.pi * n_bands), n_bands - 1)
    key = band * _KEY_STRIDE + phi
    order = np.argsort(key, kind="stable")
    direction = np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )
    return StarIndex(
        direction=jnp.asarray(direction[order]),
        flux_rgb=jnp.asarray(flux_rgb[order]),
        key=jnp.asarray(key[order]),
        n_bands=int(n_bands),
    )


def _beam_frame(theta, phi, major, minor, angle):
    """Sanitised footprint: centre, rotated axes scaled by 1 / semi-axis, cap radius."""
    ok = (
        jnp.isfinite(theta)
        & jnp.isfinite(phi)
        & jnp.isfinite(major)
        & jnp.isfinite(minor)
        & jnp.isfinite(angle)
    )
    theta = jnp.where(ok, theta, 0.0)
    phi = jnp.where(ok, phi, 0.0)
    major = jnp.where(ok, jnp.abs(major), 0.0)
    minor = jnp.where(ok, jnp.abs(minor), 0.0)
    minor = jnp.maximum(minor, 1e-9 * major + 1e-150)
    major = jnp.maximum(major, minor)
    angle = jnp.where(ok, angle, 0.0)
    e_theta, e_phi = tangent_basis(theta, phi)
    cos_a, sin_a = jnp.cos(angle)[..., None], jnp.sin(angle)[..., None]
    axis_major = (cos_a * e_theta + sin_a * e_phi) / major[..., None]
    axis_minor = (-sin_a * e_theta + cos_a * e_phi) / minor[..., None]
    centre = direction_from_angles(theta, phi)
    return ok, theta, phi, major, minor, centre, axis_major, axis_minor


def _segments(index: StarIndex, theta, phi, major):
    """Per beam and visited band: up to two [start, stop) ranges of the sorted stars.

    Returns (band_lo (*b,), n_visit (*b,), ranges(i) -> ((start, stop), (start, stop)))."""
    n_bands = index.n_bands
    band_width = math.pi / n_bands
    rho = jnp.arcsin(jnp.minimum(major, 1.0)) * (1.0 + 1e-9) + 1e-12
    rho = jnp.where(major >= 1.0, 0.5 * math.pi + 1e-9, rho)
    band_lo = jnp.clip(jnp.floor((theta - rho) / band_width), 0, n_bands - 1).astype(jnp.int64)
    band_hi = jnp.clip(jnp.floor((theta + rho) / band_width), 0, n_bands - 1).astype(jnp.int64)
    n_visit = band_hi - band_lo + 1
    holds_pole = (theta - rho <= 0.0) | (theta + rho >= math.pi)
    ratio = jnp.sin(rho) / jnp.maximum(jnp.sin(theta), 1e-300)
    half_width = jnp.where(
        holds_pole | (ratio >= 1.0),
        math.pi,
        jnp.arcsin(jnp.minimum(ratio, 1.0)) * (1.0 + 1e-9) + 1e-12,
    )
    full = half_width >= math.pi
    phi = jnp.mod(phi, _TWO_PI)
    phi_lo = jnp.where(full, 0.0, phi - half_width)
    phi_hi = jnp.where(full, _TWO_PI, phi + half_width)
    # the main range clipped to [0, 2 pi], and the wrapped-around remainder (maybe empty)
    main_lo, main_hi = jnp.maximum(phi_lo, 0.0), jnp.minimum(phi_hi, _TWO_PI)
    wrap_lo = jnp.where(phi_lo < 0.0, phi_lo + _TWO_PI, 0.0)
    wrap_hi = jnp.where(phi_lo < 0.0, _TWO_PI, jnp.where(phi_hi > _TWO_PI, phi_hi - _TWO_PI, 0.0))

    def ranges(i):
        band = (band_lo + i).astype(jnp.float64) * _KEY_STRIDE
        visit = i < n_visit

        def search(lo, hi):
            start = jnp.searchsorted(index.key, band + lo, side="left")
            stop = jnp.searchsorted(index.key, band + hi, side="right")
            return start, jnp.where(visit, jnp.maximum(stop, start), start)

        return search(main_lo, main_hi), search(wrap_lo, wrap_hi)

    return n_visit, ranges


def _weights(index: StarIndex, star, centre, axis_major, axis_minor, valid):
    """Filter weights (*b, k) of candidate stars ``star`` (*b, k) (indices, masked by valid)."""
    s = index.direction[star]  # (*b, k, 3)
    xp = jnp.einsum("...kc,...c->...k", s, axis_major)
    yp = jnp.einsum("...kc,...c->...k", s, axis_minor)
    front = jnp.einsum("...kc,...c->...k", s, centre) > 0.0
    q = xp**2 + yp**2
    inside = valid & front & (q <= 1.0)
    return jnp.where(inside, jnp.exp(-0.5 / BEAM_FILTER_SIGMA**2 * jnp.where(inside, q, 0.0)), 0.0)


def _visit_counts(n_visit, ranges):
    """Candidate stars per beam (*b,) int: the summed lengths of its band ranges."""

    def body(i, count):
        (start_a, stop_a), (start_b, stop_b) = ranges(i)
        return count + (stop_a - start_a) + (stop_b - start_b)

    return jax.lax.fori_loop(0, jnp.max(n_visit), body, jnp.zeros(n_visit.shape, jnp.int64))


def _star_sums(index: StarIndex, theta, phi, major, centre, axis_major, axis_minor, chunk):
    """Unnormalised filter-weighted star flux (n, 3) of n beams: every candidate is visited,
    in chunks of ``chunk`` stars, until the busiest beam of these n has seen all of its."""
    n_visit, ranges = _segments(index, theta, phi, major)
    offsets = jnp.arange(chunk)

    def visit_range(total, start, stop):
        def cond(carry):
            position, _ = carry
            return jnp.any(position < stop)

        def body(carry):
            position, acc = carry
            star = position[:, None] + offsets[None, :]
            valid = star < stop[:, None]
            star = jnp.where(valid, star, 0)
            w = _weights(index, star, centre, axis_major, axis_minor, valid)
            acc = acc + jnp.einsum("bk,bkc->bc", w, index.flux_rgb[star])
            return position + chunk, acc

        _, total = jax.lax.while_loop(cond, body, (start, total))
        return total

    def band_body(carry):
        i, total = carry
        (start_a, stop_a), (start_b, stop_b) = ranges(i)
        total = visit_range(total, start_a, stop_a)
        total = visit_range(total, start_b, stop_b)
        return i + 1, total

    _, total = jax.lax.while_loop(
        lambda carry: carry[0] < jnp.max(n_visit),
        band_body,
        (jnp.asarray(0, dtype=jnp.int64), jnp.zeros((theta.shape[0], 3))),
    )
    return total


#: beams per group of :func:`star_beam_radiance` (groups of similar cost run one by one)
GROUP_BEAMS = 256


@functools.partial(jax.jit, static_argnames=("chunk", "group"))
def star_beam_radiance(
    index: StarIndex, theta, phi, major, minor, angle, *, chunk: int = 16, group: int = GROUP_BEAMS
):
    """Filtered radiance (*b, 3) of the stars of ``index`` over beam footprints (*b,).

    See the module docstring (normalisation, candidate search, no drops). Beams with a
    non-finite footprint get 0. The beams are sorted by their number of candidate stars and
    summed in groups of ``group`` (one after the other, ``lax.map``): a group's loops run as
    long as its busiest beam needs, so the few huge footprints beside a critical curve (a
    whole hemisphere of stars) cost their own group, not every beam of the batch.
    """
    theta = jnp.asarray(theta, dtype=jnp.float64)
    batch_shape = theta.shape
    args = [
        jnp.reshape(jnp.asarray(a, dtype=jnp.float64), (-1,))
        for a in (theta, phi, major, minor, angle)
    ]
    ok, theta, phi, major, minor, centre, axis_major, axis_minor = _beam_frame(*args)
    n_beams = theta.shape[0]
    count = _visit_counts(*_segments(index, theta, phi, major))
    order = jnp.argsort(-count)
    n_groups = max(1, -(-n_beams // group))
    pad = n_groups * group - n_beams

    def grouped(a):
        a = a[order]
        # padding beams: copies of the cheapest beam (the last after sorting)
        a = jnp.concatenate([a, jnp.broadcast_to(a[-1:], (pad,) + a.shape[1:])])
        return jnp.reshape(a, (n_groups, group) + a.shape[1:])

    inputs = tuple(grouped(a) for a in (theta, phi, major, centre, axis_major, axis_minor))
    sums = jax.lax.map(lambda g: _star_sums(index, *g, chunk), inputs)
    total = jnp.zeros((n_beams, 3)).at[order].set(jnp.reshape(sums, (-1, 3))[:n_beams])
    # a zero-size footprint (major = 0) holds no star: 0, not 0 / 0
    ok = ok & (major > 1e-150)
    rgb = total / jnp.where(ok, filter_integral(major, minor), 1.0)[:, None]
    rgb = jnp.where(ok[:, None], rgb, 0.0)
    return jnp.reshape(rgb, batch_shape + (3,))


def candidate_counts(index: StarIndex, theta, phi, major):
    """Number of stars each beam visits (*b,) int (the cost; every one of them is visited)."""
    theta = jnp.asarray(theta, dtype=jnp.float64)
    shape = theta.shape
    theta, phi, major = (
        jnp.reshape(jnp.asarray(a, dtype=jnp.float64), (-1,)) for a in (theta, phi, major)
    )
    n_visit, ranges = _segments(
        index,
        jnp.where(jnp.isfinite(theta), theta, 0.0),
        jnp.where(jnp.isfinite(phi), phi, 0.0),
        jnp.where(jnp.isfinite(major), jnp.abs(major), 0.0),
    )
    count = jnp.zeros(theta.shape, dtype=jnp.int64)
    for i in range(index.n_bands):  # Python loop: a diagnostic, not for the render path
        (start_a, stop_a), (start_b, stop_b) = ranges(i)
        count = count + (stop_a - start_a) + (stop_b - start_b)
    return jnp.reshape(count, shape)


def star_flux_rgb(magnitude, temperature_k, scale=1.0, *, white_balance=False):
    """Flux (N, 3) of stars of V magnitudes and temperatures: scale 10^(-0.4 V) x colour.

    The colour is the luminance-normalised blackbody (``_color.blackbody_rgb_fast``, negative
    out-of-gamut channels clipped), so the flux's Rec.709 luminance is scale 10^(-0.4 V):
    a V = 0 star has luminance flux ``scale`` (radiance x sr). (Pogson's magnitude scale; V
    is treated as the luminance band, which it approximates.)
    """
    magnitude = np.asarray(magnitude, dtype=np.float64)
    colour = np.asarray(
        blackbody_rgb_fast(
            np.asarray(temperature_k, dtype=np.float64),
            white_balance=white_balance,
            clip_negative=True,
        )
    )
    return scale * 10.0 ** (-0.4 * magnitude)[:, None] * colour


def euclidean_magnitudes(rng, count: int, m_min: float, m_max: float):
    """``count`` magnitudes in [m_min, m_max] with cumulative count N(< m) ~ 10^(0.6 m).

    The count of a homogeneous, transparent, infinite population of identical sources
    (Seares; e.g. Binney & Merrifield 1998, "Galactic Astronomy", eq. 3.34): N(< m) ~ d^3 with
    flux ~ d^-2 = 10^(-0.4 m). Drawn by inverting the truncated CDF.
    """
    lo, hi = 10.0 ** (0.6 * m_min), 10.0 ** (0.6 * m_max)
    u = rng.random(count)
    return np.log10(lo + u * (hi - lo)) / 0.6


@register("sky", "stars")
@pytree_dataclass
class StarSky(AbstractSky):
    """A procedural star field: point stars over a background, filtered over each beam.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``count`` | int (static) | 5000 | number of stars |
    | ``seed`` | int (static) | 0 | the field's random seed (numpy PCG64) |
    | ``magnitude_min`` | float | -1.5 | brightest V magnitude |
    | ``magnitude_max`` | float | 6.5 | faintest V magnitude |
    | ``temperature_min`` | temperature | 3000 K | coolest star |
    | ``temperature_max`` | temperature | 20000 K | hottest star |
    | ``scale`` | float >= 0 | 1 | luminance flux (radiance x sr) of a V = 0 star |
    | ``background`` | radiance | 0 | radiance between the stars |
    | ``n_bands`` | int (static) | 180 | theta bands of the search index |

    ```toml
    [sky]
    type = "stars"
    count = 5000
    seed = 7
    scale = 1e-3
    background = 0.0
    ```

    Positions are uniform on the sphere (z = cos theta and phi uniform); magnitudes follow the
    Euclidean count N(< m) ~ 10^(0.6 m) (:func:`euclidean_magnitudes`); temperatures are
    log-uniform in [temperature_min, temperature_max] with blackbody colours
    (:func:`star_flux_rgb`). ``incoming(direction)`` is the background (a point star has no
    solid angle); ``incoming_beam`` adds the stars (module docstring).
    """

    count: int = param(5000, kind="int", doc="number of stars", min=0, static=True)
    seed: int = param(0, kind="int", doc="random seed of the star field", min=0, static=True)
    magnitude_min: float = param(-1.5, kind="float", doc="brightest V magnitude")
    magnitude_max: float = param(6.5, kind="float", doc="faintest V magnitude")
    temperature_min: float = param(3000.0, kind="temperature", doc="coolest star (K)")
    temperature_max: float = param(20000.0, kind="temperature", doc="hottest star (K)")
    scale: float = param(1.0, kind="float", doc="luminance flux of a V = 0 star", min=0.0)
    background: object = param(0.0, kind="radiance", doc="radiance between the stars")
    n_bands: int = param(
        180, kind="int", doc="theta bands of the star search index", min=1, static=True
    )
    #: the stars, sorted for lookup; generated from the parameters if not given
    index: object = None

    def __post_init__(self):
        if self.index is None:
            if self.magnitude_max < self.magnitude_min:
                raise ValueError("magnitude_max must be >= magnitude_min")
            if not 0 < self.temperature_min <= self.temperature_max:
                raise ValueError("need 0 < temperature_min <= temperature_max")
            rng = np.random.default_rng(self.seed)
            z = rng.uniform(-1.0, 1.0, self.count)
            phi = rng.uniform(0.0, _TWO_PI, self.count)
            magnitude = euclidean_magnitudes(
                rng, self.count, self.magnitude_min, self.magnitude_max
            )
            log_t = rng.uniform(
                math.log(self.temperature_min), math.log(self.temperature_max), self.count
            )
            flux = star_flux_rgb(magnitude, np.exp(log_t), float(self.scale))
            object.__setattr__(
                self, "index", build_star_index(np.arccos(z), phi, flux, self.n_bands)
            )

    def incoming(self, direction):
        """The background radiance (*b, 3) (point stars have no solid angle)."""
        return _background(self.background, jnp.shape(direction)[:-1])

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        """Filtered radiance (*b, 3) over beam footprints (``_ewa`` docstring): background +
        stars. ``magnification`` is not needed (module docstring) and ignored."""
        stars = star_beam_radiance(self.index, theta, phi, major, minor, angle)
        return _background(self.background, jnp.shape(theta)) + stars


def _background(value, batch_shape):
    rgb = jnp.asarray(value, dtype=jnp.float64)
    rgb = jnp.broadcast_to(rgb, (3,)) if rgb.ndim == 0 else rgb
    return jnp.broadcast_to(rgb, tuple(batch_shape) + (3,))
