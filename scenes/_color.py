"""Colour: blackbody spectra to linear Rec.709 RGB, luminance, and the ``radiance`` parameter kind.

Colour space: linear ITU-R BT.709 primaries with the D65 white (``colour.RGB_COLOURSPACES
["ITU-R BT.709"]``, no chromatic adaptation), the space the renderer works and the EXR is
written in. A spectrum goes to CIE XYZ with the CIE 1931 2-degree colour-matching functions
(360-830 nm, 1 nm; ``colour.sd_to_XYZ``, integration method, self-luminous: equal-energy
illuminant) and then to RGB with the BT.709 XYZ-to-RGB matrix (``colour.XYZ_to_RGB``).

Blackbody colours are **luminance normalised**: scaled so that :func:`luminance` (the Rec.709
weights 0.2126, 0.7152, 0.0722) of the result is 1. Because these weights are rounded, CIE Y
of the result differs from 1 by less than 3e-4.

Below about 1900 K the Planckian locus leaves the Rec.709 gamut and the colorimetric green or
blue channel is negative (-0.63 in G at 500 K). ``clip_negative=True`` clips such channels to
0 (and renormalises), which is what a renderer needs for emitted radiance.

**White balance** (DNGR: O. James, E. von Tunzelmann, P. Franklin and K. S. Thorne,
"Gravitational lensing by spinning black holes in astrophysics, and in the movie
Interstellar", Class. Quantum Grav. 32, 065001, 2015): per-channel gains that make the
blackbody of the white-balance temperature (6500 K by default) neutral, R = G = B. Without
it a 6500 K blackbody is only close to neutral (within about 5 %), since the D65 white is not
a blackbody (its correlated colour temperature is about 6504 K and it lies above the
Planckian locus).

For many temperatures at once (stars, disks), :func:`blackbody_rgb_fast` interpolates a table
of the exact path over log T (see there for its accuracy).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence

import jax.numpy as jnp
import numpy as np

from ._units import UnitError, parse_quantity

#: Rec.709 luminance weights (ITU-R BT.709-6, item 3.2): Y = 0.2126 R + 0.7152 G + 0.0722 B
LUMINANCE_WEIGHTS = (0.2126, 0.7152, 0.0722)

#: Default white-balance temperature (K): the blackbody that maps to R = G = B.
WHITE_BALANCE_K = 6500.0

#: Temperature range (K) of the fast table; :func:`blackbody_rgb_fast` clamps to it.
TABLE_MIN_K = 500.0
TABLE_MAX_K = 100000.0
#: Table nodes, uniform in log T: linear interpolation error ~ (Delta log T)^2 / 8 * |d2 rgb|.
TABLE_SIZE = 2048
#: Documented accuracy of the fast table: max_c |fast_c - exact_c| <= this * max_c |exact_c|
#: (measured 8e-7 at the worst points, the midpoints between nodes, over 500 K - 100000 K).
TABLE_RELATIVE_ACCURACY = 2e-6


def luminance(rgb):
    """Rec.709 luminance of linear RGB (*b, 3) -> (*b,) (numpy or jax arrays)."""
    return (
        LUMINANCE_WEIGHTS[0] * rgb[..., 0]
        + LUMINANCE_WEIGHTS[1] * rgb[..., 1]
        + LUMINANCE_WEIGHTS[2] * rgb[..., 2]
    )


@functools.lru_cache(maxsize=1)
def _colour_tables():
    """(colour module, CMFs, BT.709 colourspace); imported lazily (colour is slow to import)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # colour warns that matplotlib is absent
        import colour
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    return colour, cmfs, colour.RGB_COLOURSPACES["ITU-R BT.709"]


def _blackbody_rgb_unnormalised(temperature_k: float) -> np.ndarray:
    """The exact path: colour.sd_blackbody -> sd_to_XYZ -> XYZ_to_RGB (arbitrary scale)."""
    colour, cmfs, rec709 = _colour_tables()
    spectrum = colour.sd_blackbody(temperature_k, cmfs.shape)
    xyz = colour.sd_to_XYZ(spectrum, cmfs, colour.sd_ones(cmfs.shape), method="Integration")
    return np.asarray(
        colour.XYZ_to_RGB(xyz, rec709, illuminant=None, chromatic_adaptation_transform=None),
        dtype=np.float64,
    )


def _white_balance_temperature(white_balance) -> float | None:
    if white_balance is None or white_balance is False:
        return None
    if white_balance is True:
        return WHITE_BALANCE_K
    return parse_temperature(white_balance, what="white_balance")


@functools.lru_cache(maxsize=16)
def _white_balance_gains(white_balance_k: float | None) -> np.ndarray:
    """Per-channel gains making the (unclipped) blackbody at ``white_balance_k`` neutral."""
    if white_balance_k is None:
        return np.ones(3)
    rgb = _blackbody_rgb_unnormalised(white_balance_k)
    rgb = rgb / luminance(rgb)
    return 1.0 / rgb


def _finish(rgb, gains, clip_negative: bool, xp):
    """Apply gains, optional clipping, and luminance normalisation (numpy or jax)."""
    rgb = rgb * xp.reshape(gains, (1,) * (rgb.ndim - 1) + (3,))  # explicit rank for jax
    if clip_negative:
        rgb = xp.maximum(rgb, 0.0)
    return rgb / luminance(rgb)[..., None]


def blackbody_rgb(
    temperature_k, normalize: str = "luminance", *, white_balance=None, clip_negative: bool = False
) -> np.ndarray:
    """Linear Rec.709 colour of a blackbody at ``temperature_k`` (K), exact, shape (3,).

    **Arguments:**

    * ``temperature_k``: the temperature in kelvin (> 0), a number or a string "4500 K".
    * ``normalize``: ``"luminance"`` (the only option): scaled so that ``luminance = 1``.
    * ``white_balance``: ``None`` / ``False`` (colorimetric), ``True`` (a 6500 K blackbody is
      R = G = B) or a temperature (K) whose blackbody is made neutral (DNGR, James et al. 2015).
    * ``clip_negative``: clip the out-of-gamut negative channels of cool (< ~1900 K)
      blackbodies to 0 before normalising.

    Slow (a spectral integration per call); use :func:`blackbody_rgb_fast` for arrays.
    """
    if normalize != "luminance":
        raise ValueError(f"normalize must be 'luminance'; got {normalize!r}")
    temperature_k = parse_temperature(temperature_k)
    gains = _white_balance_gains(_white_balance_temperature(white_balance))
    rgb = _blackbody_rgb_unnormalised(temperature_k)
    return _finish(rgb / luminance(rgb), gains, clip_negative, np)


@functools.lru_cache(maxsize=1)
def _blackbody_table() -> tuple[np.ndarray, np.ndarray]:
    """(log T nodes, luminance-normalised rgb (TABLE_SIZE, 3)), the exact path vectorised.

    Same spectral data and sums as :func:`_blackbody_rgb_unnormalised` (colour's Planck law
    on the CMF wavelengths, 1 nm rectangle rule, BT.709 matrix), for all nodes at once.
    """
    log_t, rgb, _ = _blackbody_tables()
    return log_t, rgb


@functools.lru_cache(maxsize=1)
def _blackbody_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(log T nodes, luminance-normalised rgb (TABLE_SIZE, 3), log of the absolute
    luminance (TABLE_SIZE,), W sr^-1 m^-2 times the CMF's lumen factor left out)."""
    colour, cmfs, rec709 = _colour_tables()
    log_t = np.linspace(math.log(TABLE_MIN_K), math.log(TABLE_MAX_K), TABLE_SIZE)
    wavelengths_m = cmfs.wavelengths * 1e-9
    spectral_radiance = colour.colorimetry.planck_law(wavelengths_m, np.exp(log_t))  # (nwl, nT)
    xyz = spectral_radiance.T @ cmfs.values
    rgb = xyz @ np.asarray(rec709.matrix_XYZ_to_RGB).T
    y = luminance(rgb)
    return log_t, rgb / y[:, None], np.log(y)


def blackbody_rgb_shifted_fast(temperature_k, g, *, clip_negative: bool = True):
    """The colour (*b, 3) of a blackbody at ``temperature_k`` (K) of luminance 1 seen with
    frequency shift ``g`` = nu_obs / nu_em (*b,): exactly a blackbody at g T (I_nu / nu^3 is
    invariant, so g^3 B_nu(nu / g; T) = B_nu(nu; g T)), scaled by the ratio of the absolute
    luminances Y(g T) / Y(T) (about g^4 where the visible band sits on the Planck peak).
    Tables of :func:`blackbody_rgb_fast` (temperatures clamped to 500-100000 K); g <= 0 or
    non-finite gives 0, never NaN."""
    log_t_nodes, rgb_nodes, log_y_nodes = _blackbody_tables()
    temperature_k = jnp.asarray(temperature_k, dtype=jnp.float64)
    g = jnp.asarray(g, dtype=jnp.float64)
    ok = jnp.isfinite(g) & (g > 0)
    shifted = temperature_k * jnp.where(ok, g, 1.0)
    rgb = blackbody_rgb_fast(shifted, clip_negative=clip_negative)

    def log_y(t):
        log_t = jnp.clip(jnp.log(jnp.maximum(t, TABLE_MIN_K)), log_t_nodes[0], log_t_nodes[-1])
        return jnp.interp(log_t, log_t_nodes, log_y_nodes)

    ratio = jnp.exp(log_y(shifted) - log_y(temperature_k))
    return jnp.where(ok[..., None], rgb * ratio[..., None], 0.0)


def blackbody_rgb_fast(temperature_k, *, white_balance=None, clip_negative: bool = False):
    """Vectorised, jit-friendly :func:`blackbody_rgb` (luminance 1) for temperatures (*b,) K.

    Returns (*b, 3). Linear interpolation in log T of a table of the exact path with
    ``TABLE_SIZE`` nodes from 500 K to 100000 K; accurate to ``TABLE_RELATIVE_ACCURACY``
    (2e-6) of the largest channel against :func:`blackbody_rgb`. Temperatures outside the
    table are clamped to it; non-finite or non-positive ones give the 500 K colour (finite,
    never NaN). ``white_balance`` and ``clip_negative`` as in :func:`blackbody_rgb` (Python
    values, fixed at trace time).
    """
    log_t_nodes, rgb_nodes = _blackbody_table()
    gains = jnp.asarray(_white_balance_gains(_white_balance_temperature(white_balance)))
    temperature_k = jnp.asarray(temperature_k, dtype=jnp.float64)
    valid = jnp.isfinite(temperature_k) & (temperature_k > 0)
    log_t = jnp.log(jnp.where(valid, temperature_k, TABLE_MIN_K))
    log_t = jnp.clip(log_t, log_t_nodes[0], log_t_nodes[-1])
    rgb = jnp.stack([jnp.interp(log_t, log_t_nodes, rgb_nodes[:, c]) for c in range(3)], axis=-1)
    return _finish(rgb, gains, clip_negative, jnp)


def parse_temperature(value, *, what: str = "temperature") -> float:
    """A temperature in kelvin, read by :func:`scenes._units.parse_quantity` (the scene
    files' one rule set): a number of kelvin, a string such as "4500 K" or a table {value,
    unit}; finite and above 0 K.

    Raises ``ValueError`` naming ``what`` (the key path), what was expected and what was found.
    """
    try:
        return parse_quantity(value, "temperature")
    except UnitError as error:
        raise ValueError(
            f'{what}: expected a positive number of kelvin (4500) or a string such '
            f'as "4500 K"; got {value!r} ({error.reason})'
        ) from None


_RADIANCE_EXPECTED = (
    'expected three non-negative numbers [r, g, b], one non-negative number '
    '(grey), or a table {type = "blackbody", temperature = 4500 (K, or '
    '"4500 K"), scale = 1.0}'
)
_BLACKBODY_KEYS = ("type", "temperature", "scale", "white_balance")


def _non_negative_number(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise ValueError(
            f"{what}: expected a non-negative number; got {type(value).__name__} {value!r}"
        )
    number = float(value)
    if not (math.isfinite(number) and number >= 0):
        raise ValueError(f"{what}: expected a non-negative finite number; got {value!r}")
    return number


def radiance_from_spec(value, *, what: str = "radiance") -> np.ndarray:
    """The ``radiance`` parameter kind: an rgb or a blackbody table -> linear Rec.709 (3,).

    Accepted:

    * ``[r, g, b]``: three non-negative finite numbers (a list, tuple or array);
    * ``x``: one non-negative number, grey ``[x, x, x]``;
    * ``{type = "blackbody", temperature = 4500 | "4500 K", scale = 1.0, white_balance =
      false | true | 6500}``: ``scale`` times :func:`blackbody_rgb` (luminance 1, negative
      out-of-gamut channels clipped), so ``scale`` is the luminance.

    ``what`` names the value in error messages (e.g. the key path). Raises ``ValueError``
    saying what was expected and what was found.
    """
    if isinstance(value, Mapping):
        kind = value.get("type")
        if kind != "blackbody":
            raise ValueError(
                f'{what}: a radiance table must have type = "blackbody"; got type = {kind!r}'
            )
        unknown = sorted(set(value) - set(_BLACKBODY_KEYS))
        if unknown:
            raise ValueError(
                f"{what}: unknown key(s) {unknown} in a blackbody table; "
                f"expected only {list(_BLACKBODY_KEYS)}"
            )
        if "temperature" not in value:
            raise ValueError(
                f'{what}: a blackbody table needs temperature = 4500 (K, or '
                f'"4500 K"); got keys {sorted(value)}'
            )
        temperature_k = parse_temperature(value["temperature"], what=f"{what}.temperature")
        scale = _non_negative_number(value.get("scale", 1.0), f"{what}.scale")
        rgb = blackbody_rgb(
            temperature_k, white_balance=value.get("white_balance"), clip_negative=True
        )
        return scale * rgb
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{what}: {_RADIANCE_EXPECTED}; got the boolean {value!r}")
    if isinstance(value, (int, float, np.integer, np.floating)):
        return np.full(3, _non_negative_number(value, what))
    if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes)):
        items = (
            list(np.asarray(value, dtype=object).reshape(-1))
            if isinstance(value, np.ndarray)
            else list(value)
        )
        if len(items) != 3 or (isinstance(value, np.ndarray) and value.ndim != 1):
            raise ValueError(f"{what}: {_RADIANCE_EXPECTED}; got {len(items)} values {value!r}")
        return np.array(
            [_non_negative_number(item, f"{what}[{index}]") for index, item in enumerate(items)]
        )
    raise ValueError(f"{what}: {_RADIANCE_EXPECTED}; got {type(value).__name__} {value!r}")
