"""The Novikov-Thorne / Page-Thorne disk: blackbody at the local effective temperature."""

from __future__ import annotations

import jax.numpy as jnp

from metrics import pytree_dataclass

from .._registry import param, register
from . import _base
from ._page_thorne_flux import page_thorne_flux, page_thorne_peak_radius


@register("disk", "page_thorne")
@pytree_dataclass
@_base.disk_fields
class PageThorneDisk(_base.AbstractDisk):
    """A thin disk radiating the Page-Thorne flux F(r) as a blackbody at T_eff = (F/sigma)^(1/4).

    The temperature scale is a parameter: T(r) = peak_temperature (F(r) / F_max)^(1/4), with
    F_max the flux at its peak radius (9.55 M for a = 0; :func:`page_thorne_peak_radius`), and
    the rest-frame radiance is ``brightness * F(r) / F_max`` (luminance; I = F / pi up to the
    constant), coloured by the blackbody at T(r). The flux has zero torque at the ISCO whatever
    ``inner_radius`` is (a larger inner radius only truncates the disk). The default peak
    temperature, 6000 K, renders a warm white centre fading to orange (a white-balanced
    astrophysical 10^7 K would be uniformly blue-white).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | ``peak_temperature`` | temperature | 6000 K | T at the flux maximum |
    (shared disk parameters: _base.SHARED_PARAMETER_ROWS)
    | ``brightness`` | float | 1.0 | luminance at the flux maximum (rest frame) |

    ```toml
    [disk]
    type = "page_thorne"
    peak_temperature = "6000 K"
    inner_radius = "isco"
    outer_radius = 20.0
    doppler_color = true
    beaming = true
    ```
    """

    peak_temperature: object = param(
        6000.0, kind="temperature", min=0.0, doc="effective temperature at the flux maximum (K)"
    )

    def peak_flux(self):
        """F_max, the flux at its peak radius (units of Mdot / M^2)."""
        r_peak = page_thorne_peak_radius(self.spin, self.mass)
        return page_thorne_flux(r_peak, self.spin, self.mass)

    def relative_flux(self, r):
        """F(r) / F_max (*b,), 0 inside the ISCO."""
        return page_thorne_flux(r, self.spin, self.mass) / self.peak_flux()

    def rest_frame(self, r, phi):
        relative = self.relative_flux(r)
        temperature_k = self.peak_temperature * jnp.maximum(relative, 0.0) ** 0.25
        tint = jnp.broadcast_to(relative[..., None], relative.shape + (3,))
        return tint, temperature_k
