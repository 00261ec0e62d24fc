"""Spectra of the scene's colours: RGB reflectances and emitters upsampled, blackbodies by Planck.

Wavelengths are in nm, spectral radiance in the scene's relative units per nm (the film,
``geodesic/rendering/_spectral.py``, integrates it against the CIE 1931 colour-matching functions with
no further constant, so an emitter's spectrum here is what makes its RGB come back).

* **Reflectances** (an RGB in [0, 1]^3, linear Rec.709) become smooth spectra in the
  sigmoid-polynomial space of Jakob & Hanika, "A Low-Dimensional Function Space for
  Efficient Spectral Upsampling", Computer Graphics Forum 38(2), 2019, section 3:
  rho(lambda) = S(c0 lambda^2 + c1 lambda + c2), S(x) = 1/2 + x / (2 sqrt(1 + x^2)),
  lambda in nm. The coefficients are solved once per colour on the host at scene load
  (colour-science's ``find_coefficients_Jakob2019``: L-BFGS-B on the CIE Lab error
  under D65, from grey by continuation, stopping below Delta E_76 =
  ``MAX_DELTA_E``) and cached per process. Greys (r = g = b) take the closed form c0 = c1 =
  0, c2 = S^-1(r), whose spectrum is the constant r. S is defined for every real
  wavelength and lies in [0, 1], so **a reflectance stays defined and physical outside
  360-830 nm** (after a frequency shift): the polynomial continues, and the sigmoid saturates
  toward 0 or 1 far out.
* **RGB emitters** follow Mitsuba 3's spectral variants (``src/spectra/srgb_d65.cpp``): the
  colour c is divided by s = 2 max(c) (a reflectance-like colour whose largest channel is
  1/2, smooth in the sigmoid space), upsampled, and multiplied by s and by the D65
  illuminant: L(lambda) = s S(poly(lambda)) D65(lambda). D65 is CIE's table (300-830 nm by
  5 nm: colour-science's ``SDS_ILLUMINANTS["D65"]`` to 780 nm and CIE 15:2004 Table T.1 for
  785-830 nm), interpolated linearly, scaled so that int_360^830 D65 ybar dlambda = 1 (the
  film's 1 nm rule), and **0 outside 300-830 nm**: a shifted RGB emitter is dark beyond the
  table.
* **Blackbodies** are Planck's law at the wavelength, B_lambda(T) = 2 h c^2 lambda^-5 /
  (exp(h c / (lambda k T)) - 1), scaled to the scene's luminance convention (``scale`` is
  the Rec.709 luminance of the film of the spectrum, as ``scenes/_color.py``'s blackbody RGB
  has luminance 1): exact at every wavelength, and exact under a frequency shift g (seen at
  lambda, the light left at g lambda: I_lambda,obs(lambda) = g^5 I_lambda,em(g lambda), a
  blackbody at g T).

The jnp functions here are evaluated inside the compiled estimator; the solvers and tables
are host-side numpy.
"""

from __future__ import annotations

import functools
import math

import jax.numpy as jnp
import numpy as np

from geodesic.rendering import LAMBDA_MAX, LAMBDA_MIN, cmf_table, xyz_to_rgb_matrix

from ._color import luminance

#: stopping error (CIE Delta E_76) of the Jakob 2019 solve; colour-science's default is 0.023.
#: Measured round trip under D65 through the film: <= 1.5e-4 in each RGB channel for the Cornell
#: box's colours and a saturated magenta (the stopping error and the solver's own 5 nm rule).
MAX_DELTA_E = 1e-3

#: Planck's law constants (CODATA 2018, exact in the SI): h (J s), c (m/s), k_B (J/K)
_H = 6.62607015e-34
_C = 299792458.0
_K = 1.380649e-23

#: CIE D65 relative spectral power, 785-830 nm by 5 nm (CIE 15:2004 Table T.1), beyond the
#: 300-780 nm of colour-science's table.
_D65_785_830 = (
    63.8434,
    64.3040,
    61.8779,
    59.4519,
    55.7054,
    51.9590,
    54.6998,
    57.4406,
    58.8765,
    60.3125,
)


def _colour():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # colour warns that matplotlib is absent
        import colour
    return colour


@functools.lru_cache(maxsize=1)
def d65_table() -> tuple[np.ndarray, np.ndarray]:
    """(wavelengths 300-830 nm by 5 nm, D65 scaled so int_360^830 D65 ybar = 1 on the film's
    1 nm grid with linear interpolation)."""
    colour = _colour()
    d65 = colour.SDS_ILLUMINANTS["D65"]
    nodes = np.arange(300.0, 831.0, 5.0)
    values = np.concatenate(
        [np.asarray(d65[np.arange(300.0, 781.0, 5.0)], dtype=np.float64), np.asarray(_D65_785_830)]
    )
    wavelengths, xyz = cmf_table()
    norm = np.interp(wavelengths, nodes, values) @ xyz[:, 1]
    return nodes, values / norm


def d65(wavelengths):
    """The film-normalised D65 (nm^-1) at ``wavelengths`` (*b,) nm, 0 outside 300-830 nm."""
    nodes, values = d65_table()
    return jnp.interp(
        jnp.asarray(wavelengths, dtype=jnp.float64), nodes, values, left=0.0, right=0.0
    )


def sigmoid_polynomial(coefficients, wavelengths):
    """Jakob & Hanika 2019's S(c0 lambda^2 + c1 lambda + c2) at ``wavelengths`` nm: one set of
    ``coefficients`` (3,) for wavelengths of any shape, or per-row coefficients (*b, 3) for
    wavelengths (*b, k). Values in [0, 1]; an infinite c2 (black, white) gives exactly 0 or 1."""
    c = jnp.asarray(coefficients, dtype=jnp.float64)
    lam = jnp.asarray(wavelengths, dtype=jnp.float64)
    c0, c1, c2 = (c[..., k] if c.ndim == 1 else c[..., k][..., None] for k in range(3))
    x = (c0 * lam + c1) * lam + c2
    finite = jnp.isfinite(x)
    safe = jnp.where(finite, x, 0.0)
    return jnp.where(
        finite, 0.5 + safe / (2.0 * jnp.sqrt(1.0 + safe * safe)), jnp.where(x > 0, 1.0, 0.0)
    )


def _inverse_sigmoid(y: float) -> float:
    """x with S(x) = y for y in [0, 1] (+-inf at the ends)."""
    if y <= 0.0:
        return -math.inf
    if y >= 1.0:
        return math.inf
    t = 2.0 * y - 1.0
    return t / math.sqrt(1.0 - t * t)


@functools.lru_cache(maxsize=4096)
def _coefficients_cached(rgb: tuple[float, float, float]) -> tuple[float, float, float]:
    r, g, b = rgb
    if r == g == b:  # grey: the constant spectrum, exactly
        return 0.0, 0.0, _inverse_sigmoid(r)
    colour = _colour()
    from colour.recovery import find_coefficients_Jakob2019

    shape = colour.SpectralShape(LAMBDA_MIN, LAMBDA_MAX, 5)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    nodes, values = d65_table()
    illuminant = colour.SpectralDistribution(values, nodes).align(shape)
    xyz = np.linalg.solve(xyz_to_rgb_matrix(), np.asarray(rgb, dtype=np.float64))
    coefficients, _ = find_coefficients_Jakob2019(xyz, cmfs, illuminant, max_error=MAX_DELTA_E)
    return tuple(float(c) for c in coefficients)


def reflectance_coefficients(rgb) -> np.ndarray:
    """Sigmoid-polynomial coefficients (3,) (lambda in nm) of a reflectance ``rgb`` (3,) or grey
    scalar in [0, 1] (linear Rec.709), solved under D65 (host, cached)."""
    rgb = np.broadcast_to(np.asarray(rgb, dtype=np.float64), (3,))
    if np.any(rgb < 0) or np.any(rgb > 1) or not np.all(np.isfinite(rgb)):
        raise ValueError(f"a reflectance must lie in [0, 1]^3; got {rgb.tolist()}")
    return np.asarray(_coefficients_cached(tuple(float(v) for v in rgb)))


def emitter_coefficients(rgb) -> tuple[np.ndarray, float]:
    """(sigmoid coefficients (3,), scale s) of an RGB emitter (Mitsuba 3's ``srgb_d65``):
    L(lambda) = s S(poly(lambda)) D65(lambda), s = 2 max(rgb); black gives s = 0."""
    rgb = np.broadcast_to(np.asarray(rgb, dtype=np.float64), (3,))
    if np.any(rgb < 0) or not np.all(np.isfinite(rgb)):
        raise ValueError(f"an emitter's radiance must be finite and >= 0; got {rgb.tolist()}")
    scale = 2.0 * float(np.max(rgb))
    if scale == 0.0:
        return np.array([0.0, 0.0, -math.inf]), 0.0
    return reflectance_coefficients(rgb / scale), scale


def emitter_spectrum(coefficients, scale, wavelengths):
    """An upsampled RGB emitter's spectral radiance (*b,) at ``wavelengths`` nm."""
    return scale * sigmoid_polynomial(coefficients, wavelengths) * d65(wavelengths)


def planck(wavelengths, temperature_k):
    """B_lambda(T) in W sr^-1 m^-2 nm^-1 at ``wavelengths`` nm (broadcasting); 0 for
    lambda <= 0 or T <= 0 (never NaN)."""
    lam = jnp.asarray(wavelengths, dtype=jnp.float64)
    t = jnp.asarray(temperature_k, dtype=jnp.float64)
    ok = (lam > 0) & (t > 0)
    lam_m = jnp.where(ok, lam, 1.0) * 1e-9
    x = _H * _C / (lam_m * _K * jnp.where(ok, t, 1.0))
    b = 2.0 * _H * _C**2 / lam_m**5 / jnp.expm1(jnp.minimum(x, 700.0)) * 1e-9
    return jnp.where(ok & (x < 700.0), b, 0.0)


def film_rgb_of_spectrum(spectrum_at) -> np.ndarray:
    """Linear Rec.709 (3,) of a spectrum (a function of wavelengths (471,) nm) by the film's
    rule: the 1 nm sum over 360-830 nm against the CIE 1931 functions, then BT.709 (host)."""
    wavelengths, xyz = cmf_table()
    values = np.asarray(spectrum_at(jnp.asarray(wavelengths)), dtype=np.float64)
    return xyz_to_rgb_matrix() @ (values @ xyz)


@functools.lru_cache(maxsize=1024)
def blackbody_luminance(temperature_k: float) -> float:
    """Rec.709 luminance (W sr^-1 m^-2 times the CMF's lumen factor left out) of the film of
    B_lambda(T): the constant that makes ``scale`` the luminance of a blackbody emitter."""
    return float(luminance(film_rgb_of_spectrum(lambda lam: planck(lam, temperature_k))))


def blackbody_spectrum(wavelengths, temperature_k, scale, luminance_t):
    """Spectral radiance (*b,) of a blackbody at ``temperature_k`` of Rec.709 luminance
    ``scale`` at rest (``luminance_t`` = :func:`blackbody_luminance` of the rest-frame T)."""
    return scale * planck(wavelengths, temperature_k) / luminance_t
