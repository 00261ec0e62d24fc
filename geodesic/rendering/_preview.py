"""The display-referred preview: exposure, a filmic tone curve, the sRGB transfer function, PNG.

This is the only lossy, display-referred output (docs/architecture.md); the EXR stays linear.
The pipeline, per channel of linear Rec.709 radiance ``x``:

1. exposure: ``x * 2**exposure_stops``;
2. tone curve: ``"filmic"``, the ACES filmic fit of K. Narkowicz, "ACES Filmic Tone Mapping
   Curve" (blog post, 2015)::

       f(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14),   clamped to [0, 1]

   (monotone increasing for x >= 0: the numerator of f' has only positive coefficients;
   f(0) = 0, f -> 2.51 / 2.43 > 1 as x -> inf, hence the clamp), or ``"linear"``: clamp to
   [0, 1];
3. the sRGB transfer function (IEC 61966-2-1:1999, the exact piecewise form, not gamma 2.2)::

       V = 12.92 L                      for L <= 0.0031308
       V = 1.055 L**(1/2.4) - 0.055     otherwise

Arrays are numpy (this runs once per image, after the render); negative and non-finite
inputs are mapped to finite values (negative and NaN to 0, +inf to 1), never NaN.
"""

from __future__ import annotations

import os

import numpy as np

from ._film import atomic_output

CURVES = ("filmic", "linear")


def linear_to_srgb(linear):
    """sRGB encoding (IEC 61966-2-1) of linear values in [0, 1]; inputs are clamped first."""
    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    encoded = np.where(
        linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1.0 / 2.4) - 0.055
    )
    return np.where(linear >= 1.0, 1.0, encoded)  # exactly 1 (the formula gives 1 - 1e-16)


def srgb_to_linear(encoded):
    """The inverse of :func:`linear_to_srgb` (sRGB decoding), for values in [0, 1]."""
    encoded = np.clip(np.asarray(encoded, dtype=np.float64), 0.0, 1.0)
    return np.where(encoded <= 0.04045, encoded / 12.92, np.power((encoded + 0.055) / 1.055, 2.4))


def aces_filmic(x):
    """Narkowicz's (2015) fit of the ACES filmic curve, clamped to [0, 1]; ``x >= 0``."""
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    return np.clip(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)


def tonemap(rgb, exposure_stops: float = 0.0, curve: str = "filmic") -> np.ndarray:
    """Linear radiance (H, W, 3) (any shape works) -> display-referred sRGB values in [0, 1].

    ``exposure_stops``: multiply by ``2**exposure_stops`` before the curve. ``curve``:
    ``"filmic"`` (ACES fit, Narkowicz 2015) or ``"linear"`` (clamp). See the module docstring.
    """
    if curve not in CURVES:
        raise ValueError(f"unknown tone curve {curve!r}; expected one of {CURVES}")
    rgb = np.nan_to_num(
        np.asarray(rgb, dtype=np.float64), nan=0.0, posinf=np.finfo(float).max, neginf=0.0
    )
    # Capped so that the exposure and the rational curve never overflow (f = 1 there anyway).
    exposed = np.minimum(
        np.minimum(np.maximum(rgb, 0.0), 1e150) * 2.0 ** float(exposure_stops), 1e150
    )
    display_linear = aces_filmic(exposed) if curve == "filmic" else np.clip(exposed, 0.0, 1.0)
    return linear_to_srgb(display_linear)


def write_png(
    path: str | os.PathLike, rgb_linear, exposure_stops: float = 0.0, curve: str = "filmic"
) -> None:
    """Tone-map linear radiance (H, W, 3) and write an 8-bit sRGB PNG (Pillow), atomically.

    Quantisation rounds to the nearest of 256 levels. The write goes to a temporary file in
    the same directory, then ``os.replace`` (see :func:`geodesic.rendering._film.atomic_output`).
    """
    from PIL import Image

    rgb_linear = np.asarray(rgb_linear)
    if rgb_linear.ndim != 3 or rgb_linear.shape[-1] != 3:
        raise ValueError(f"write_png: expected an (H, W, 3) array; got shape {rgb_linear.shape}")
    encoded = tonemap(rgb_linear, exposure_stops=exposure_stops, curve=curve)
    pixels = np.round(encoded * 255.0).astype(np.uint8)
    with atomic_output(path) as temp_path:
        Image.fromarray(pixels).save(temp_path, format="PNG")
