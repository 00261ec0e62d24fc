"""A scene's colours as spectra (``[render] color = "spectral"``): built at load, resolved per
batch.

At load (:func:`build_spectral_scene`) every colour of the scene is turned into a spectrum
once, on the host (``scenes/_spectrum.py``):

* each BSDF parameter of kind ``rgb`` / ``rgb_or_texture`` (an RGB reflectance in [0, 1]) into
  Jakob & Hanika (2019) sigmoid-polynomial coefficients; textured parameters are refused
  (exit 2, the key path): a texture would need its texels upsampled, which is not built;
* an ``area`` emitter's RGB ``radiance`` into Mitsuba's ``srgb_d65`` spectrum (the upsampled
  colour at half its maximum, times 2 max(rgb) and the film-normalised D65); a ``radiance =
  {type = "blackbody", ...}`` table into Planck's law at its temperature (exact), its
  ``scale`` the luminance as in RGB mode; a ``blackbody`` emitter likewise;
* a ``constant`` sky's radiance as an emitter's; other sky types are refused (their colours
  vary per direction and are not upsampled).

Per batch (:meth:`SpectralScene.resolve`, inside the compiled estimator) the BSDFs' colour
parameters are replaced by their spectra at each path's N wavelengths, (n, N) rows (the
BSDFs evaluate per-row parameters as they do textured ones), the emitters and the sky by
:class:`SampledEmitter` / :class:`SampledSky` holding (n, N) radiances. A BSDF without colour
parameters (a dielectric: one real index of refraction, no dispersion) is the same at every
wavelength: :class:`GreyBSDF` gives its first channel to all N.

Outside 360-830 nm (reached only after a frequency shift, in curved space): reflectances stay
the sigmoid polynomial, defined everywhere and in [0, 1]; RGB emitters and constant skies are
0 outside D65's table (300-830 nm); blackbodies are Planck's law at any wavelength.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping

import jax.numpy as jnp
import numpy as np

from geodesic import AbstractBSDF, AbstractEmitter, AbstractSky, BSDFSample
from geodesic.rendering import AbstractSpectralScene
from metrics import pytree_dataclass, static_field

from . import _spectrum
from ._color import radiance_from_spec

_COLOUR_KINDS = ("rgb", "rgb_or_texture")


@pytree_dataclass
class RadianceSpectrum:
    """An emitted spectrum: ``kind`` "rgb" (``params`` = sigmoid coefficients (3,), scale s:
    s S(poly) D65) or "blackbody" (``params`` = T (K), luminance scale, the luminance of
    B_lambda(T) on the film)."""

    params: tuple
    kind: str = static_field(default="rgb")

    def at(self, wavelengths):
        """Spectral radiance (*b,) at ``wavelengths`` (*b,) nm (the scene's units per nm)."""
        if self.kind == "rgb":
            coefficients, scale = self.params
            return _spectrum.emitter_spectrum(coefficients, scale, wavelengths)
        temperature, scale, luminance_t = self.params
        return _spectrum.blackbody_spectrum(wavelengths, temperature, scale, luminance_t)


def radiance_spectrum(value, *, what: str) -> RadianceSpectrum:
    """The spectrum of a ``radiance`` value as the scene file gave it (an rgb, a grey, or a
    blackbody table: resolved source data). ValueError for a white-balanced blackbody (a
    per-channel gain of the RGB film, which has no spectrum)."""
    if isinstance(value, Mapping):
        balance = value.get("white_balance")
        if balance not in (None, False):
            raise ValueError(
                f"{what}: a white-balanced blackbody is an RGB gain with no "
                "spectrum; spectral mode needs white_balance = false"
            )
        temperature = _spectrum_temperature(value["temperature"], what)
        return blackbody_spectrum(temperature, float(value.get("scale", 1.0)))
    rgb = radiance_from_spec(value, what=what)
    coefficients, scale = _spectrum.emitter_coefficients(rgb)
    return RadianceSpectrum((jnp.asarray(coefficients), jnp.asarray(scale)), "rgb")


def blackbody_spectrum(temperature_k: float, scale: float) -> RadianceSpectrum:
    """Planck's law at ``temperature_k`` with Rec.709 luminance ``scale`` at rest."""
    return RadianceSpectrum(
        (
            jnp.asarray(temperature_k),
            jnp.asarray(scale),
            jnp.asarray(_spectrum.blackbody_luminance(temperature_k)),
        ),
        "blackbody",
    )


def _spectrum_temperature(value, what):
    from ._color import parse_temperature

    return parse_temperature(value, what=f"{what}.temperature")


@pytree_dataclass
class SampledEmitter(AbstractEmitter):
    """An emitter resolved at the paths' wavelengths: ``radiance`` (n, N), Lambertian from the
    front side (and the back if ``two_sided``) as the emitter it stands for."""

    radiance: object
    two_sided: bool = static_field(default=False)

    def emitted(self, cos_theta_out):
        cos_theta_out = jnp.asarray(cos_theta_out, dtype=jnp.float64)
        emits = cos_theta_out > 0
        if self.two_sided:
            emits = emits | (cos_theta_out < 0)
        return jnp.where(emits[..., None], self.radiance, 0.0)


@pytree_dataclass
class SampledSky(AbstractSky):
    """A constant sky resolved at the paths' wavelengths: ``radiance`` (n, N) per row."""

    radiance: object

    def incoming(self, direction):
        return jnp.broadcast_to(
            self.radiance, jnp.shape(direction)[:-1] + jnp.shape(self.radiance)[-1:]
        )

    def incoming_beam(self, theta, phi, major, minor, angle, magnification=None):
        return jnp.broadcast_to(self.radiance, jnp.shape(theta) + jnp.shape(self.radiance)[-1:])


@pytree_dataclass
class GreyBSDF(AbstractBSDF):
    """A BSDF without colour parameters at N wavelengths: its value is the same in every
    channel (it has no spectrum), so channel 0 of its RGB result is given to all N."""

    inner: AbstractBSDF
    channels: int = static_field(default=4)

    @property
    def is_delta_only(self):
        return getattr(self.inner, "is_delta_only", False)

    def _spread(self, value):
        return jnp.broadcast_to(value[..., :1], value.shape[:-1] + (self.channels,))

    def eval(self, wo, wi):
        return self._spread(self.inner.eval(wo, wi))

    def pdf(self, wo, wi):
        return self.inner.pdf(wo, wi)

    def sample(self, wo, u):
        s = self.inner.sample(wo, u)
        return BSDFSample(wi=s.wi, weight=self._spread(s.weight), pdf=s.pdf, is_delta=s.is_delta)


@pytree_dataclass
class SpectralScene(AbstractSpectralScene):
    """Per object: the sigmoid coefficients of its BSDF's colour parameters (``bsdf_fields``
    names them) and its emitter's spectrum (None: no emitter); the sky's spectrum."""

    bsdf_coefficients: tuple
    emitters: tuple
    sky: RadianceSpectrum
    bsdf_fields: tuple = static_field(default=())
    wavelengths: int = static_field(default=4)

    def resolve(self, objects, sky, wavelengths):
        return self.resolve_objects(objects, wavelengths), SampledSky(self.sky.at(wavelengths))

    def resolve_objects(self, objects, wavelengths):
        """The objects alone at per-row ``wavelengths`` (n, N) (a curved vertex: the local
        wavelengths of its frame)."""
        resolved_bsdfs: dict[int, AbstractBSDF] = {}
        out = []
        for index, obj in enumerate(objects):
            key = id(obj.bsdf)
            if key not in resolved_bsdfs:
                resolved_bsdfs[key] = self._bsdf_at(obj.bsdf, index, wavelengths)
            emitter = None
            if obj.emitter is not None:
                emitter = SampledEmitter(
                    self.emitters[index].at(wavelengths),
                    bool(getattr(obj.emitter, "two_sided", False)),
                )
            out.append(dataclasses.replace(obj, bsdf=resolved_bsdfs[key], emitter=emitter))
        return tuple(out)

    def _bsdf_at(self, bsdf, index, wavelengths):
        names = self.bsdf_fields[index]
        if not names:
            return GreyBSDF(bsdf, int(wavelengths.shape[-1]))
        resolved = copy.copy(bsdf)
        for name, coefficients in zip(names, self.bsdf_coefficients[index]):
            object.__setattr__(
                resolved, name, _spectrum.sigmoid_polynomial(coefficients, wavelengths)
            )
        return resolved


class SpectralSceneError(ValueError):
    """A part of the scene spectral mode cannot render: ``key_path`` (a tuple) says where."""

    def __init__(self, key_path: tuple, reason: str, found=None):
        super().__init__(reason)
        self.key_path, self.reason, self.found = key_path, reason, found


def _bsdf_path(source_shapes, index, field):
    reference = source_shapes[index].get("bsdf") if index < len(source_shapes) else None
    if isinstance(reference, str):
        return ("bsdfs", reference, field)
    return ("shapes", index, "bsdf", field)


def build_spectral_scene(scene, wavelengths: int) -> SpectralScene:
    """The :class:`SpectralScene` of a loaded flat ``scene`` (its ``source`` tree gives the
    emitters' radiance as written: rgb or blackbody table). Raises
    :class:`SpectralSceneError` for what spectral mode does not render."""
    source_shapes = scene.source.get("shapes", [])
    coefficients, fields, emitters = [], [], []
    for index, obj in enumerate(scene.objects):
        names, values = [], []
        if dataclasses.is_dataclass(obj.bsdf):
            for field in dataclasses.fields(obj.bsdf):
                if field.metadata.get("kind") not in _COLOUR_KINDS:
                    continue
                value = getattr(obj.bsdf, field.name)
                if callable(getattr(value, "lookup", None)):
                    raise SpectralSceneError(
                        _bsdf_path(source_shapes, index, field.name),
                        "a textured reflectance is not upsampled to spectra; spectral mode "
                        'needs an rgb here (or render.color = "rgb")',
                        found="a texture",
                    )
                rgb = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,))
                names.append(field.name)
                values.append(jnp.asarray(_spectrum.reflectance_coefficients(rgb)))
        fields.append(tuple(names))
        coefficients.append(tuple(values))
        emitters.append(_emitter_spectrum(obj.emitter, source_shapes, index))
    sky_type = type(scene.sky).__name__
    if getattr(type(scene.sky), "type_name", None) != "constant":
        raise SpectralSceneError(
            ("sky", "type"),
            "spectral mode upsamples only a constant sky's radiance",
            found=getattr(scene.sky, "type_name", sky_type),
        )
    sky_source = scene.source.get("sky", {}).get("radiance", np.asarray(scene.sky.radiance))
    sky = radiance_spectrum(_plain(sky_source), what="sky.radiance")
    return SpectralScene(tuple(coefficients), tuple(emitters), sky, tuple(fields), wavelengths)


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else value


def _emitter_spectrum(emitter, source_shapes, index):
    if emitter is None:
        return None
    name = getattr(type(emitter), "type_name", type(emitter).__name__)
    path = ("shapes", index, "emitter")
    if name == "blackbody":
        return blackbody_spectrum(float(emitter.temperature), float(emitter.scale))
    if name == "area":
        written = (
            source_shapes[index].get("emitter", {}).get("radiance")
            if index < len(source_shapes)
            else None
        )
        try:
            return radiance_spectrum(
                _plain(written if written is not None else np.asarray(emitter.radiance)),
                what="radiance",
            )
        except ValueError as error:
            raise SpectralSceneError(path + ("radiance",), str(error)) from None
    raise SpectralSceneError(
        path + ("type",),
        "spectral mode knows the spectra of the area and blackbody emitters only",
        found=name,
    )
