"""Spectral rendering, the render side: hero wavelengths and the film that turns spectra into RGB.

**Hero wavelengths** (Wilkie, Nawaz, Droske, Weidlich & Hanika, "Hero Wavelength Spectral
Sampling", EGSR 2014, section 3): each path carries N wavelengths (nm) in [LAMBDA_MIN,
LAMBDA_MAX) = [360, 830) nm: a hero and N - 1 more at equal rotations of it, the rotations
taken in the space of the sampling CDF F (as Mitsuba 3 does with ``sample_shifted`` and
``sample_rgb_spectrum``),

    lambda_j = F^-1((u + j / N) mod 1),   j = 0 .. N-1,   u uniform in [0, 1),

so each lambda_j alone has the pdf p = F' and the N of a path are stratified over it. p is
piecewise constant on the 1 nm bins of the CIE table, proportional to xbar + ybar + zbar
(the bin's mean of its two nodes): the film's weights xbar_c / p are then bounded by the
normalisation constant (no wavelength the observer barely sees gets a large weight), and
few samples fall at the ends of the band where the eye sees nothing. Nothing in this
renderer makes the sampling of a direction depend on the wavelength (no dispersion), so a
path's throughput is the same sampled estimator for all N and the plain average over them is
the one-sample MIS combination of the paper's eq. 6 with equal weights (the balance
heuristic over N equal pdfs).

**The film**: a path's N spectral radiances L(lambda_j) (the scene's relative units per nm)
go to CIE 1931 2-degree XYZ as the Monte Carlo estimate of X = int L(lambda) xbar(lambda)
dlambda (and Y, Z),

    XYZ = 1/N sum_j L(lambda_j) (xbar, ybar, zbar)(lambda_j) / p(lambda_j),

with the colour-matching functions tabulated at 1 nm on 360-830 nm (colour-science's "CIE
1931 2 Degree Standard Observer") and interpolated linearly, and then to linear Rec.709 by
the BT.709 XYZ-to-RGB matrix (D65 white, no chromatic adaptation: the space of
``scenes/_color.py``). No further normalisation: the illuminant that RGB emitters are
upsampled with (``scenes/_spectrum.py``) is scaled so that its ybar integral is 1, so an
RGB white emitter films as white, as Mitsuba 3's spectral variants do (their D65 is scaled
by 1/10568 for the same purpose). Wavelengths given to the film are camera-frame wavelengths,
always inside [360, 830) nm, where the table is defined.
"""

from __future__ import annotations

import abc
import functools

import jax.numpy as jnp
import numpy as np

#: the sampled band (nm): the CIE 1931 table's range, as Mitsuba's MI_CIE_MIN / MI_CIE_MAX
LAMBDA_MIN = 360.0
LAMBDA_MAX = 830.0
#: default number of wavelengths per path (Wilkie et al. use 4: one SIMD register)
HERO_WAVELENGTHS = 4
#: the RNG dimension of the hero wavelength's uniform (beside the thin lens's 2^20, 2^20 + 1;
#: paths use 2 .. 2 + 8 max_depth)
WAVELENGTH_DIMENSION = (1 << 20) + 2


@functools.lru_cache(maxsize=1)
def cmf_table() -> tuple[np.ndarray, np.ndarray]:
    """(wavelengths (471,) nm, xbar ybar zbar (471, 3)): CIE 1931 2-degree, 360-830 nm by 1 nm."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # colour warns that matplotlib is absent
        import colour
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    wavelengths = np.asarray(cmfs.wavelengths, dtype=np.float64)
    assert wavelengths[0] == LAMBDA_MIN and wavelengths[-1] == LAMBDA_MAX
    return wavelengths, np.asarray(cmfs.values, dtype=np.float64)


@functools.lru_cache(maxsize=1)
def xyz_to_rgb_matrix() -> np.ndarray:
    """The BT.709 XYZ -> linear RGB matrix (3, 3) (colour's ``ITU-R BT.709`` colourspace)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
    return np.asarray(colour.RGB_COLOURSPACES["ITU-R BT.709"].matrix_XYZ_to_RGB, dtype=np.float64)


@functools.lru_cache(maxsize=1)
def _sampling_table() -> tuple[np.ndarray, np.ndarray]:
    """(CDF at the 471 nodes (0 .. 1), pdf of the 470 bins (nm^-1)) of the wavelength pdf."""
    _, values = cmf_table()
    total = values.sum(axis=1)
    mass = 0.5 * (total[:-1] + total[1:])  # per 1 nm bin
    pdf = mass / mass.sum()
    return np.concatenate([[0.0], np.cumsum(pdf)]), pdf


def hero_wavelengths(u, count: int = HERO_WAVELENGTHS):
    """Wavelengths (*b, count) nm from uniforms ``u`` (*b,) in [0, 1): F^-1 of u and of its
    ``count`` - 1 equal rotations (u + j / count) mod 1 (Wilkie et al. 2014)."""
    u = jnp.asarray(u, dtype=jnp.float64)
    offsets = (jnp.arange(count, dtype=jnp.float64) / count).reshape((1,) * u.ndim + (count,))
    v = jnp.mod(u[..., None] + offsets, 1.0)
    cdf, pdf = _sampling_table()
    cdf, pdf = jnp.asarray(cdf), jnp.asarray(pdf)
    bin_index = jnp.clip(jnp.searchsorted(cdf, v, side="right") - 1, 0, pdf.size - 1)
    offset = (v - cdf[bin_index]) / pdf[bin_index]
    return jnp.minimum(
        LAMBDA_MIN + bin_index + jnp.clip(offset, 0.0, 1.0), jnp.nextafter(LAMBDA_MAX, LAMBDA_MIN)
    )


def wavelength_pdf(wavelengths):
    """The pdf (nm^-1) of each hero wavelength at ``wavelengths`` (*b,) nm (0 outside the
    band)."""
    _, pdf = _sampling_table()
    lam = jnp.asarray(wavelengths, dtype=jnp.float64)
    bin_index = jnp.clip(jnp.floor(lam - LAMBDA_MIN).astype(jnp.int32), 0, pdf.size - 1)
    inside = (lam >= LAMBDA_MIN) & (lam < LAMBDA_MAX)
    return jnp.where(inside, jnp.asarray(pdf)[bin_index], 0.0)


def cmf(wavelengths):
    """xbar, ybar, zbar (*b, 3) at ``wavelengths`` (*b,) nm, linear between the 1 nm nodes,
    0 outside 360-830 nm."""
    nodes, values = cmf_table()
    wavelengths = jnp.asarray(wavelengths, dtype=jnp.float64)
    return jnp.stack(
        [jnp.interp(wavelengths, nodes, values[:, c], left=0.0, right=0.0) for c in range(3)],
        axis=-1,
    )


def film_rgb(wavelengths, radiance):
    """Linear Rec.709 (*b, 3) of spectral samples: ``radiance`` (*b, N) at ``wavelengths``
    (*b, N) nm (the path's hero wavelengths, camera frame) -> the one-sample estimate of XYZ
    (mean over the N of L xbar / p) -> RGB. ``radiance`` may carry extra axes before the last
    (e.g. (n, bounces, N)) when ``wavelengths`` broadcasts against it."""
    radiance = jnp.asarray(radiance, dtype=jnp.float64)
    pdf = wavelength_pdf(wavelengths)
    weights = cmf(wavelengths) / jnp.where(pdf > 0, pdf, 1.0)[..., None]  # (*b, N, 3)
    weights = jnp.broadcast_to(weights, radiance.shape + (3,))
    xyz = jnp.mean(radiance[..., None] * weights, axis=-2)
    return xyz @ jnp.asarray(xyz_to_rgb_matrix()).T


class AbstractSpectralScene(abc.ABC):
    """The spectral content of a scene (built by ``scenes.load`` when ``render.color =
    "spectral"``): its colours as spectra, resolved per batch at the paths' wavelengths."""

    @abc.abstractmethod
    def resolve(self, objects, sky, wavelengths):
        """(objects, sky) whose BSDFs, emitters and sky give their values at each path's
        ``wavelengths`` (n, N) nm: (n, N) per row instead of RGB (n, 3). Used inside the
        compiled batch; rows are the batch's paths."""
