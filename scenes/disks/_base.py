"""The thin equatorial disk's shared machinery: extent, frequency shifts, beaming, colour.

Every disk model (``type = "page_thorne" | "blackbody" | "texture"``) describes its emission in
the disk's rest frame as a tint (*b, 3) and a colour temperature T (*b,) (K): the rest-frame
radiance is ``tint * blackbody_rgb_fast(T)`` (linear Rec.709, white-balanced so a 6500 K
blackbody is R = G = B, luminance-normalised, negative out-of-gamut channels clipped;
scenes/_color.py). :meth:`AbstractDisk.emission` turns that into what the camera sees:

* ``shift`` g_s = g (``gravitational_shift = true``) or g u^t(r) = g / g_0(r) (false), where
  g_0 = 1/u^t is the shift of a photon of zero angular momentum (gravitational plus transverse
  Doppler, the part of g independent of the photon's direction), so what is left is the
  direction-dependent Doppler factor (f_c/f') / (1 - Omega b);
* ``doppler_color``: colour temperature T -> g_s T (a blackbody at T seen with shift g is a
  blackbody at g T, since I_nu / nu^3 is invariant: DNGR section 4.1; Gyoto);
* ``beaming``: radiance times g_s^4, the bolometric intensity's law (I = int I_nu dnu scales
  as g^4; Gyoto ``processHitQuantities``). So the luminance scales exactly as g_s^4 while the
  chromaticity is that of g_s T.

The film's look (DNGR Fig. 14/15a) is both off. ``opacity`` is alpha in [0, 1]; the returned
radiance is the disk's own contribution (already multiplied by alpha), so the engine composites
L = rgb + (1 - alpha) L_behind.

Extent: r from the inner radius (``"isco"`` or a number in M; never inside the prograde ISCO:
no stable orbits there) to ``outer_radius``. Outside it, and for non-finite input, the result
is rgb = 0 and alpha = 0. Where a switch that uses g is on and g <= 0 or is not finite (the
"undefined" of :func:`redshift`), rgb = 0 but alpha stays (the disk is there, but dark).

The spacetime's ``spin`` and ``mass`` are fields set by :meth:`AbstractDisk.for_spacetime`
(not read from the ``[disk]`` table): the scene builder calls ``disk.for_spacetime(metric)``.
"""

from __future__ import annotations

import abc
import dataclasses
import math
import warnings

import jax
import jax.numpy as jnp

import geodesic as geodesic_base
from metrics import isco_radius

from .._color import blackbody_rgb_fast
from .._registry import param
from ._kinematics import keplerian_orbit
from ._redshift import redshift

#: the temperature whose (white-balanced) blackbody is neutral: a texture's texels are tints
#: of it, so Doppler colour shifts them as a 6500 K blackbody's colour shifts
NEUTRAL_TEMPERATURE_K = 6500.0
#: relative tolerance of the inner edge (rounding of the ISCO)
_EDGE_TOLERANCE = 1e-12


def inner_radius_param():
    # number_or_choice: a plain TOML number (as the texture disk's docstring shows) or a
    # string; parse_inner_radius reads the strings ("isco", "6.5", "6 M") in from_params
    return param(
        "isco",
        kind="number_or_choice",
        choices=("isco",),
        min=0.0,
        static=True,
        doc='inner edge: "isco" (the prograde ISCO of the spacetime) or a number (M), '
        'never inside the ISCO',
    )


def outer_radius_param(default=20.0):
    return param(default, kind="float", min=0.0, doc="outer edge, BL radius (M)")


def opacity_param():
    return param(
        1.0,
        kind="float",
        min=0.0,
        max=1.0,
        doc="alpha: 0 transparent ... 1 opaque (rays continue through the rest)",
    )


def brightness_param():
    return param(
        1.0,
        kind="float",
        min=0.0,
        doc="radiance scale (luminance of the rest-frame emission at its brightest)",
    )


def doppler_color_param():
    return param(False, kind="bool", static=True, doc="shift the colour temperature T -> g T")


def beaming_param():
    return param(
        False,
        kind="bool",
        static=True,
        doc="scale the radiance by g^4 (bolometric intensity, I_nu/nu^3 invariant)",
    )


def gravitational_shift_param():
    return param(
        True,
        kind="bool",
        static=True,
        doc="include the direction-independent part 1/u^t of g in the shifts",
    )


#: the parameter rows every disk shares, for the plugins' docstring tables
SHARED_PARAMETER_ROWS = """\
    | ``inner_radius`` | number or str (static) | "isco" | "isco" or a number (M), never inside the ISCO |
    | ``outer_radius`` | float | 20.0 | outer edge (M) |
    | ``opacity`` | float | 1.0 | alpha in [0, 1] |
    | ``doppler_color`` | bool (static) | false | T -> g T |
    | ``beaming`` | bool (static) | false | radiance times g^4 |
    | ``gravitational_shift`` | bool (static) | true | include 1/u^t in g for the above |"""


#: the line of a plugin's docstring table that :func:`disk_fields` replaces by the shared rows
_SHARED_ROWS_MARKER = "    (shared disk parameters: _base.SHARED_PARAMETER_ROWS)"


def _shared_fields():
    """(name, annotation, field) of the parameters and hole fields every disk has."""
    return (
        ("inner_radius", "object", inner_radius_param()),
        ("outer_radius", "object", outer_radius_param()),
        ("opacity", "object", opacity_param()),
        ("brightness", "object", brightness_param()),
        ("doppler_color", "bool", doppler_color_param()),
        ("beaming", "bool", beaming_param()),
        ("gravitational_shift", "bool", gravitational_shift_param()),
        # the hole's a/M and M (set by ``for_spacetime``; not scene-file parameters)
        ("spin", "object", 0.0),
        ("mass", "object", 1.0),
    )


def disk_fields(cls):
    """Class decorator, under ``@pytree_dataclass``: append the fields every disk shares
    (``inner_radius``, ``outer_radius``, ``opacity``, ``brightness``, ``doppler_color``,
    ``beaming``, ``gravitational_shift``, and the hole's ``spin`` and ``mass``) after the
    class's own, so each plugin declares only its emission parameters. The abstract class
    keeps no fields (equinox's abstract/final pattern)."""
    annotations = dict(cls.__dict__.get("__annotations__", {}))
    for name, annotation, default in _shared_fields():
        if name in annotations:
            raise TypeError(f"{cls.__name__} declares the shared disk field {name!r}")
        annotations[name] = annotation
        setattr(cls, name, default)
    cls.__annotations__ = annotations
    if cls.__doc__:
        cls.__doc__ = cls.__doc__.replace(_SHARED_ROWS_MARKER, SHARED_PARAMETER_ROWS)
    return cls


def parse_inner_radius(value):
    """``"isco"`` or a non-negative float from "isco", a number or a numeric string such as
    "6" or "6.0 M"; ValueError otherwise."""
    if isinstance(value, str):
        text = value.strip()
        if text.lower() == "isco":
            return "isco"
        if text[-1:].upper() == "M":
            text = text[:-1].strip()
        try:
            number = float(text)
        except ValueError:
            raise ValueError(
                f'inner_radius: expected "isco" or a number of M; got {value!r}'
            ) from None
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'inner_radius: expected "isco" or a number of M; got {value!r}')
    else:
        number = float(value)
    if not (math.isfinite(number) and number >= 0):
        raise ValueError(f"inner_radius: expected a non-negative finite number; got {value!r}")
    return number


class AbstractDisk(geodesic_base.AbstractDisk):
    """A thin disk in the equatorial plane, in Keplerian prograde rotation (module docstring).

    Concrete disks have the fields ``inner_radius``, ``outer_radius``, ``opacity``,
    ``brightness``, ``doppler_color``, ``beaming``, ``gravitational_shift``, ``spin``, ``mass``.
    """

    @abc.abstractmethod
    def rest_frame(self, r, phi):
        """(tint (*b, 3), colour temperature (*b,) K) of the emission in the disk's rest frame,
        for r inside the disk (the caller masks the rest)."""

    @classmethod
    def from_params(cls, **params):
        """The loader's constructor: checks ``inner_radius`` and the radii's order."""
        if "inner_radius" in params:
            params["inner_radius"] = parse_inner_radius(params["inner_radius"])
        disk = cls(**params)
        inner = disk.inner_radius
        if inner != "isco" and not float(disk.outer_radius) > float(inner):
            raise ValueError(
                f"outer_radius ({disk.outer_radius}) must exceed inner_radius ({inner})"
            )
        return disk

    def for_spacetime(self, metric):
        """This disk around ``metric``'s hole: a copy with its ``spin`` (0 if it has none) and
        ``mass`` (1 if none). A numeric ``inner_radius`` inside that hole's ISCO is cut at
        the ISCO (no stable circular orbits inside it), with a warning saying so."""
        disk = dataclasses.replace(
            self, spin=getattr(metric, "spin", 0.0), mass=getattr(metric, "mass", 1.0)
        )
        if disk.inner_radius != "isco":
            r_isco = float(isco_radius(float(disk.spin))) * float(disk.mass)
            if float(disk.inner_radius) < r_isco * (1.0 - _EDGE_TOLERANCE):
                warnings.warn(
                    f"disk inner_radius {float(disk.inner_radius):g} M is inside the "
                    f"ISCO ({r_isco:.4g} M at spin {float(disk.spin):g}): the disk "
                    f"starts at the ISCO",
                    stacklevel=2,
                )
        return disk

    def inner_edge(self):
        """The BL radius where emission starts: max(inner_radius, r_isco), units of length."""
        r_isco = isco_radius(jnp.asarray(self.spin, dtype=jnp.float64)) * self.mass
        if self.inner_radius == "isco":
            return r_isco
        return jnp.maximum(float(self.inner_radius), r_isco)

    def contains(self, r):
        """True (*b,) where BL radius ``r`` is on the disk (finite, inner_edge <= r <= outer)."""
        r = jnp.asarray(r, dtype=jnp.float64)
        # 1e-12: the ISCO computed under jit and eagerly differ in the last bits; a hit at
        # the ISCO must be on the disk either way
        inner = self.inner_edge() * (1.0 - _EDGE_TOLERANCE)
        return jnp.isfinite(r) & (r >= inner) & (r <= self.outer_radius)

    def shade(self, x_up, p_down, camera_energy):
        """(rgb premultiplied by opacity (n, 3), alpha (n,), g (n,)) at the disk hits
        ``x_up`` (n, 4, Boyer-Lindquist) of rays with momentum ``p_down``; g by
        :func:`redshift` for a camera measuring ``camera_energy`` (f_c / f_infinity)."""
        g = redshift(self, x_up, p_down, camera_energy)
        rgb, alpha = self.emission(x_up[..., 1], x_up[..., 3], g)
        return rgb, alpha, g

    @jax.jit
    def emission(self, r, phi, g):
        """(rgb radiance (*b, 3), alpha (*b,)) seen at the camera from the disk point (r, phi)
        (BL radius, units of length; azimuth, rad) with frequency shift g = nu_obs / nu_em
        (*b,) (:func:`redshift`). See the module docstring for the switches; never NaN."""
        r = jnp.asarray(r, dtype=jnp.float64)
        phi = jnp.asarray(phi, dtype=jnp.float64)
        g = jnp.asarray(g, dtype=jnp.float64)
        on_disk = self.contains(r) & jnp.isfinite(phi)
        r_safe = jnp.where(on_disk, r, self.inner_edge() + 1.0)
        phi_safe = jnp.where(on_disk, phi, 0.0)
        tint, temperature_k = self.rest_frame(r_safe, phi_safe)

        uses_g = self.doppler_color or self.beaming
        g_ok = jnp.isfinite(g) & (g > 0)
        shift = jnp.where(g_ok, g, 1.0)
        if not self.gravitational_shift:
            shift = shift * keplerian_orbit(r_safe, self.spin, self.mass).u_t_up
        if self.doppler_color:
            temperature_k = shift * temperature_k
        rgb = tint * blackbody_rgb_fast(temperature_k, white_balance=True, clip_negative=True)
        if self.beaming:
            rgb = rgb * (shift**4)[..., None]
        alpha = jnp.where(on_disk, jnp.asarray(self.opacity, dtype=jnp.float64), 0.0)
        lit = on_disk & g_ok if uses_g else on_disk
        rgb = jnp.where(lit[..., None], rgb * (alpha * self.brightness)[..., None], 0.0)
        return rgb, alpha
