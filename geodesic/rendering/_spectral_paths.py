"""Spectral transport along curved paths: the wavelengths a path carries and what shifts them.

A path carries N hero wavelengths lambda (nm) in the **camera's frame**, drawn as in the
flat path tracer (:mod:`geodesic.rendering._spectral`, RNG dimension ``WAVELENGTH_DIMENSION``). A
segment's ``camera_energy`` is the frequency the camera measures per unit frequency of the
segment's momentum; where the segment meets something that measures frequency nu_s (a
surface's rest frame: nu_s = -p.u; the sky's static observers at infinity: nu_s = E = -p_t),
the shift is g = nu_camera / nu_s = camera_energy / nu_s, and

* the light there has the local wavelength lambda_s = c / nu_s = g lambda (g > 1: light that
  fell into the potential is blueshifted at the camera, so the camera's lambda was longer
  there);
* since I_nu / nu^3 is invariant (Misner, Thorne & Wheeler 1973, 22.6) and I_lambda = I_nu
  nu^2 / c, the camera sees I_lambda,cam(lambda) = g^5 I_lambda,s(g lambda) (a blackbody at
  T becomes exactly one at g T);
* reflectances are evaluated at lambda_s (elastic scattering in the surface's rest frame).

Path throughputs carry only BSDF factors (dimensionless, per wavelength); the g^5 belongs to
the light added at the segment's end (:func:`sky_light`, and ``geodesic.rendering._scatter`` for
emitters), so it is applied once, with the shift of the whole way from that source to the
camera.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from . import _rng, _spectral


@jax.jit
def _wavelengths(seed, pixel_index, sample_index, template):
    u = _rng.uniforms(seed, pixel_index, sample_index, _spectral.WAVELENGTH_DIMENSION, 1)
    return _spectral.hero_wavelengths(u[:, 0], template.shape[-1])


def path_wavelengths(seed, pixel_index, sample_index, count: int) -> np.ndarray:
    """Camera-frame hero wavelengths (n, ``count``) nm of the paths of pixels ``pixel_index``
    (n,), sample ``sample_index``: the flat path tracer's (same RNG dimension and map)."""
    pixel_index = np.asarray(pixel_index, dtype=np.uint32)
    sample = np.full(pixel_index.shape, sample_index, dtype=np.uint32)
    return np.asarray(_wavelengths(np.uint32(seed), pixel_index, sample, np.zeros((1, count))))


def shifted(g, wavelengths):
    """(local wavelengths g lambda (n, N), the factor g^5 (n, 1)) for shifts ``g`` (n,);
    g <= 0 or non-finite (no frame there) gives wavelength 0 and factor 0."""
    g = jnp.asarray(g, dtype=jnp.float64)
    g = jnp.where(jnp.isfinite(g) & (g > 0), g, 0.0)
    return g[:, None] * wavelengths, (g**5)[:, None]


@jax.jit
def sky_light(spectral, camera_energy, energy, wavelengths):
    """Spectral radiance (n, N) at the camera from a constant sky (static observers at
    infinity measure nu = E = -p_t of the segment, ``energy`` (n,)), for segments of
    ``camera_energy`` (n,) and camera-frame ``wavelengths`` (n, N)."""
    g = camera_energy / jnp.where(energy > 0, energy, jnp.inf)
    local, factor = shifted(g, wavelengths)
    return factor * spectral.sky.at(local)


@jax.jit
def film(wavelengths, radiance, by_bounce):
    """Rec.709 (n, 3) and (n, k, 3) of per-path spectral sums at camera-frame wavelengths."""
    return (
        _spectral.film_rgb(wavelengths, radiance),
        _spectral.film_rgb(wavelengths[:, None, :], by_bounce),
    )
