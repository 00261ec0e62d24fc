"""The abstract interfaces that scene content implements (geodesic defines them, scenes
implements them; docs/architecture.md). All arrays are jax arrays with a leading batch shape ``*b``.

Frames and units
----------------
* World space is the Minkowski Cartesian frame (flat scenes) or the local orthonormal frame of
  the static observer at the hit (curved scenes). Lengths in scene units (flat) or M (curved).
* BSDFs work in the **local shading frame**: z is the surface's geometric normal as the shape
  reports it (outward, or inward where the shape has ``flip_normals``); ``wo`` (towards the
  camera, i.e. minus the direction the backward ray travelled) and ``wi`` (towards the light)
  are unit vectors pointing away from the surface.
* Radiance is linear Rec.709 RGB (W sr^-1 m^-2 per channel, in relative units).
"""

from __future__ import annotations

import abc
from typing import ClassVar

from metrics import pytree_dataclass, static_field


@pytree_dataclass
class BSDFSample:
    """The result of :meth:`AbstractBSDF.sample`.

    * ``wi`` (*b, 3): sampled incident direction, local frame.
    * ``weight`` (*b, 3): f_r(wo, wi) |cos theta_i| / pdf (for delta lobes, the lobe's
      reflectance or transmittance); zero where sampling failed.
    * ``pdf`` (*b,): solid-angle density of ``wi``; for delta lobes a nominal 1.
    * ``is_delta`` (*b,): the sample came from a Dirac lobe (mirror, glass): no MIS, no NEE.
    """

    wi: object
    weight: object
    pdf: object
    is_delta: object


class AbstractBSDF(abc.ABC):
    """A bidirectional scattering distribution function with mitsuba/pbrt's eval/sample/pdf.

    Opaque BSDFs are two-sided: they treat the side of ``wo`` as the front, and scatter only
    into that hemisphere. Dielectrics use the sign of ``wo.z`` to tell entering from leaving.
    """

    #: True if the BSDF has only Dirac lobes (eval and pdf are identically 0)
    is_delta_only: ClassVar[bool] = False

    @abc.abstractmethod
    def eval(self, wo, wi):
        """f_r(wo, wi) in 1/sr (no cosine factor), shape (*b, 3); zero for Dirac lobes."""

    @abc.abstractmethod
    def pdf(self, wo, wi):
        """Solid-angle density with which :meth:`sample` returns ``wi``, shape (*b,)."""

    @abc.abstractmethod
    def sample(self, wo, u) -> BSDFSample:
        """Sample wi given wo and uniforms ``u`` of shape (*b, 3) in [0, 1)."""

    def at_surface(self, uv, duv) -> "AbstractBSDF":
        """The BSDF to use at each of n hits with surface parameters ``uv`` (n, 2) in [0, 1]^2
        (as the shape reports them), filtered over the beam's footprint ellipse there:
        ``duv`` (n, 2, 2), ``duv[:, k]`` = (du, dv) the image in uv space of the footprint's
        k-th semi-axis (the ellipse is {uv + a duv[:, 0] + b duv[:, 1] : a^2 + b^2 <= 1});
        zeros give point lookups.

        A parameter holding a texture (any value with a ``lookup(uv, duv) -> (n, 3)`` method,
        scenes/textures) is replaced by its n filtered rows (n, 3); eval / pdf / sample of the
        copy then work per row on batches (n,). Untextured parameters are left as they are,
        and a BSDF with none is returned itself. Works on jax tracers (the copy bypasses
        ``__init__``, as pytree unflattening does)."""
        import copy
        import dataclasses

        if not dataclasses.is_dataclass(self):
            return self
        textured = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name, None)
            if callable(getattr(value, "lookup", None)):
                textured[field.name] = value
        if not textured:
            return self
        out = copy.copy(self)
        for name, texture in textured.items():
            object.__setattr__(out, name, texture.lookup(uv, duv))
        return out


@pytree_dataclass
class SurfaceHit:
    """Where a ray meets a shape.

    ``t`` (*b,) distance along the unit direction (+inf on a miss), ``normal`` (*b, 3) unit
    geometric normal (outward, flipped if the shape flips normals), ``uv`` (*b, 2) surface
    parameters in [0, 1]^2.
    """

    t: object
    normal: object
    uv: object


class AbstractShape(abc.ABC):
    """Geometry: ray intersection and uniform area sampling (for next-event estimation)."""

    @abc.abstractmethod
    def intersect(self, origin, direction, t_min) -> SurfaceHit:
        """Nearest hit with t > t_min along rays ``origin + t direction`` (unit direction)."""

    @abc.abstractmethod
    def sample_area(self, u):
        """Uniform point on the surface from ``u`` (*b, 2): (position, normal, pdf_area)."""

    @abc.abstractmethod
    def area(self):
        """Total surface area (a scalar); +inf for unbounded shapes, which cannot emit."""

    # ---- level-set interface: what a numerically integrated (curved) ray needs to stop on
    # the shape. Concrete defaults that refuse, so that a shape without it (a test plugin)
    # still works in flat scenes and fails clearly only when placed in a curved spacetime.

    def _no_level_function(self):
        return TypeError(
            f"shape {type(self).__name__} has no level function: it cannot be "
            "placed in a curved spacetime"
        )

    def bounding_sphere(self):
        """A sphere containing the whole shape: (center (3,) float64, radius scalar), world
        space (scene units, or M in curved scenes). Not necessarily the tightest, but within
        a factor ~2 of it; radius +inf for unbounded shapes."""
        raise self._no_level_function()

    def level(self, position):
        """Level function g(position) (*b,) of world points ``position`` (*b, 3), continuous,
        with the surface in its zero set (0 there to rounding). Closed shapes: negative inside,
        positive outside. Open shapes: the signed distance-like value to the supporting plane,
        positive on the side of the geometric normal *before* ``flip_normals`` (flipping the
        reported normal never changes g). Units: world lengths (scene units, or M)."""
        raise self._no_level_function()

    def level_where(self, position):
        """(*b,) bool: True where a zero of :meth:`level` at ``position`` (*b, 3) lies on the
        actual surface (a bounded open shape: within its extent, with a relative tolerance of
        about 1e-9 of it so that roots located on an edge count); True everywhere for shapes
        whose whole zero set is the surface."""
        raise self._no_level_function()

    def distance_bound(self, position):
        """A lower bound (*b,), 0 <= d <= the world Euclidean distance from ``position``
        (*b, 3) to the nearest point of the actual surface (not of its supporting plane);
        0 on the surface. World lengths (scene units, or M). An integrator caps its steps by
        it so that a ray cannot jump over the shape: it must never exceed the distance."""
        raise self._no_level_function()

    def surface_at(self, position) -> SurfaceHit:
        """The :class:`SurfaceHit` at a surface point ``position`` (*b, 3) (e.g. a located
        root of :meth:`level`): t = 0, and ``normal`` and ``uv`` as :meth:`intersect` reports
        them there (``flip_normals`` included). Off the surface, those of a nearby point."""
        raise self._no_level_function()


class AbstractEmitter(abc.ABC):
    """Light emitted by a surface."""

    @abc.abstractmethod
    def emitted(self, cos_theta_out):
        """Emitted radiance (*b, 3) leaving at cos(angle to the normal) = ``cos_theta_out``."""

    def emitted_shifted(self, cos_theta_out, g):
        """The radiance (*b, 3) seen with frequency shift ``g`` = nu_obs / nu_em (*b,). An RGB
        colour has no spectrum to shift: by default the light is :meth:`emitted` unchanged
        (RGB mode, "nothing shifts"); emitters that know their spectrum (a blackbody) give
        the shifted one."""
        del g
        return self.emitted(cos_theta_out)


class AbstractSky(abc.ABC):
    """The environment (celestial sphere) seen by rays that escape."""

    @abc.abstractmethod
    def incoming(self, direction):
        """Radiance (*b, 3) arriving from ``direction`` (*b, 3), the unit direction in which the
        backward ray escaped (world frame: for a flat scene the ray's own direction)."""

    @abc.abstractmethod
    def incoming_beam(self, theta, phi, major, minor, angle, magnification):
        """Mean radiance (*b, 3) over a beam's footprint on the celestial sphere.

        The footprint is an ellipse centred on the sky point (theta, phi) (polar angles about
        the chart's +z axis), with semi-axes ``major`` >= |``minor``| (radians; a negative minor
        marks a parity-flipped image) and ``angle`` of the major axis measured from e_theta
        toward e_phi; ``magnification`` is the flux gain of a point source. A sky of constant
        radiance L returns L for any footprint; point stars add their flux spread over it.
        """


class AbstractCamera(abc.ABC):
    """Turns pixel samples into primary rays."""

    width: int
    height: int

    @abc.abstractmethod
    def generate_rays(self, pixel_xy):
        """Rays through film positions ``pixel_xy`` (*b, 2), in pixels from the top-left corner
        (x right, y down; pixel (i, j) covers [i, i+1] x [j, j+1]). Returns (origin, direction),
        each (*b, 3), direction unit, in world space."""

    @abc.abstractmethod
    def pixel_solid_angle(self, pixel_xy):
        """Solid angle (sr) of the pixel around ``pixel_xy`` as seen from the camera, (*b,)."""


class AbstractBeamCamera(abc.ABC):
    """A camera in curved spacetime: turns pixel samples into beams in the metric's chart."""

    width: int
    height: int

    @abc.abstractmethod
    def with_spacetime(self, metric) -> "AbstractBeamCamera":
        """This camera placed in ``metric`` (it takes the parameters it needs, e.g. the spin)."""

    @abc.abstractmethod
    def beams(self, pixel_xy):
        """:class:`geodesic.rays._beams.Beams` through film positions ``pixel_xy`` (*b, 2) (pixels
        from the top-left corner, x right, y down)."""

    @abc.abstractmethod
    def frequency_ratio(self, pixel_xy):
        """f_camera / f_infinity of light arriving along each pixel's central ray, (*b,):
        the factor by which the camera sees light emitted at rest at infinity blueshifted."""


class AbstractDisk(abc.ABC):
    """A thin emitting disk in the equatorial plane of a black hole, between ``inner_edge()``
    and ``outer_radius`` (M)."""

    outer_radius: float

    @abc.abstractmethod
    def for_spacetime(self, metric) -> "AbstractDisk":
        """This disk around ``metric``'s hole (it takes the spin and mass it needs)."""

    @abc.abstractmethod
    def inner_edge(self):
        """Inner radius (M) of the emitting disk."""

    @abc.abstractmethod
    def shade(self, x_up, p_down, camera_energy):
        """Light leaving the disk toward the camera at the hit ``x_up`` (n, 4, Boyer-Lindquist)
        along the ray with covariant momentum ``p_down`` (n, 4), for a camera that measures
        frequency ``camera_energy`` (n,) = f_c/f_infinity of that ray. Returns (rgb (n, 3),
        the radiance premultiplied by opacity; alpha (n,); redshift g = nu_obs/nu_em (n,))."""


@pytree_dataclass
class SceneObject:
    """A shape with its material, optional emitter and rest frame (pbrt's primitive)."""

    shape: AbstractShape
    bsdf: AbstractBSDF
    emitter: AbstractEmitter | None = None
    name: str = static_field(default="")
    #: curved space: the surface's rest frame rotates rigidly about the polar axis with this
    #: d phi / d t (0: the static observer; a planet in orbit, tidally locked: its Keplerian
    #: angular velocity). Flat scenes are at rest (0).
    angular_velocity: object = 0.0
