"""Next-event estimation toward the accretion disk in curved space, combined with BSDF
sampling by multiple importance sampling.

Conventions: G = c = M = 1, signature (-, +, +, +), Boyer-Lindquist-type charts with the thin
disk in theta = pi/2 between r_in (``disk.inner_edge()``) and r_out; directions at a vertex
in the spatial legs of the surface's rest-frame tetrad (:mod:`geodesic.rendering._surfaces`); solid
angles measured there.

**The estimator** (Kajiya 1986; Veach 1997, thesis ch. 9). At a vertex x with a non-delta
BSDF the light reflected toward the camera is L_o = int f(wo, w) L_i(w) |cos| dOmega. Next-event
estimation samples a disk point y with density p(y) per dr dphi (uniform in the flat area
r dr dphi: :func:`sample_disk`), finds the null geodesic x -> y of the *first-crossing class*
(:mod:`geodesic.rendering._connect`: the ray from x meets theta = pi/2 first at y) by Newton, and
counts it as the direction w it leaves x with. The density of w is the change of variables
p_nee(w) = p(y) |det d(r, phi)_hit / d(a, b)| (a, b orthonormal angles at x), i.e.
p(y) cos(theta_y) dA_y / (dA_y ... ) = Kajiya's cos(theta_y) / D_A^2 with D_A seen from x
(Schneider, Ehlers & Falco 1992 ch. 3; Perlick 2004; Etherington 1933: the D_A seen from y
differs by (1 + z)^2 and is not what enters). The sample adds
throughput f |cos| L_disk / p_nee times the power-heuristic weight
p_nee^2 / (p_nee^2 + p_bsdf^2), L_disk the disk's light along that geodesic exactly as a
BSDF-sampled ray that hit y would get it (``disk.shade`` with the vertex's camera_energy,
premultiplied by the disk's opacity; what lies behind a semi-transparent disk is left to the
BSDF path, which continues through it), if the geodesic reaches y without meeting a shape
(the visibility trace, the scene's shapes as stops).

**MIS on the BSDF side.** A BSDF-sampled ray from the same vertex that hits the disk in the
same class (its first crossing of the plane is on the disk, and y is in the sampler's
support, :func:`in_support`) gets weight p_bsdf^2 / (p_bsdf^2 + p_nee^2), with p_nee(w) from
that ray's own deviation vectors (the ray is traced as a beam). Hits in any other class, the
light behind the disk, the sky, and paths from delta lobes keep weight 1.

**Support.** NEE samples only disk points y on the reflecting side of x's tangent plane in
the world frame, (Y - X) . N > 0 (N the world normal on the side of wo), whose straight
segment from X keeps ``HOLE_CLEARANCE`` M from the hole: a rule computable from (x, y)
alone, so the BSDF side applies the same rule (p_nee = 0 outside it) and the combination
stays unbiased. The first part saves the connections toward points the surface hides; the
second leaves to BSDF sampling the points behind the hole, where the straight-line start of
Newton runs into the horizon.

**Failures.** A sample whose Newton solve does not converge (or whose visibility trace does
not end at y) adds nothing; the sampler's true density is then p_nee times the probability of
success, which the MIS weight does not know: the renderer counts them
(``meta["nee_failures"]``, against ``meta["nee_connections"]``), and the test scene keeps
the rate below 1e-3.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ._scatter import vertex_setup
from ._vec import dot, orthonormal_basis, to_local
from ._vertex import select_rows


def disk_radii(disk):
    """(r_in, r_out) of the disk's emitting annulus (floats, M)."""
    return float(disk.inner_edge()), float(disk.outer_radius)


def sample_disk(disk, u):
    """Disk points from uniforms ``u`` (n, 2): (r, phi, p) (n,) each, uniform in the flat
    area r dr dphi over the annulus: r = sqrt(r_in^2 + u_0 (r_out^2 - r_in^2)),
    phi = 2 pi u_1, p = r / (pi (r_out^2 - r_in^2)) per dr dphi."""
    r_in, r_out = disk_radii(disk)
    r = np.sqrt(r_in**2 + u[:, 0] * (r_out**2 - r_in**2))
    return r, 2.0 * math.pi * u[:, 1], r / (math.pi * (r_out**2 - r_in**2))


#: relative tolerance of the inner edge, as the disk's own ``contains`` (scenes/disks/_base.py)
EDGE_TOLERANCE = 1e-12


def on_disk(disk, r):
    """(n,) bool: BL radius ``r`` (numpy) is on the emitting annulus, as ``disk.contains``
    decides it (host side: no compiled program per batch size)."""
    r = np.asarray(r, np.float64)
    r_in, r_out = disk_radii(disk)
    return np.isfinite(r) & (r >= r_in * (1.0 - EDGE_TOLERANCE)) & (r <= r_out)


def disk_density(disk, r):
    """The density per dr dphi (n,) of :func:`sample_disk` at radius ``r`` (0 off the disk)."""
    r_in, r_out = disk_radii(disk)
    return np.where(on_disk(disk, r), r / (math.pi * (r_out**2 - r_in**2)), 0.0)


#: NEE leaves to BSDF sampling the disk points whose straight segment from the vertex passes
#: within this many M of the hole: there the straight-line start of Newton aims into the
#: horizon, or past the photon orbit (measured: 2 of 150 connections in the test scene failed
#: so before this rule, none after it)
HOLE_CLEARANCE = 4.0


def in_support(vertex_world, side_normal, r, phi, mass=1.0):
    """(n,) bool: the disk point (r, phi) is in next-event estimation's support from the
    vertex at ``vertex_world`` (n, 3, world frame): strictly on the side ``side_normal``
    (n, 3) of its tangent plane, and the straight segment from the vertex to it keeps at
    least ``HOLE_CLEARANCE`` ``mass`` from the hole (the world origin). A rule of (x, y)
    alone: the BSDF side applies it to its own hits (p_nee = 0 outside)."""
    y = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros_like(r)], axis=-1)
    d = y - vertex_world
    t = np.clip(
        -np.sum(vertex_world * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0.0, 1.0
    )
    closest = np.linalg.norm(vertex_world + t[:, None] * d, axis=-1)
    return (np.sum(d * side_normal, axis=-1) > 0.0) & (closest >= HOLE_CLEARANCE * mass)


def power_heuristic(pdf_a, pdf_b):
    """Veach's power heuristic (beta = 2) for strategy a: a^2 / (a^2 + b^2), 0 where both are
    0 (Veach 1997 eq. 9.13)."""
    pdf_a, pdf_b = np.asarray(pdf_a, np.float64), np.asarray(pdf_b, np.float64)
    scale = np.maximum(pdf_a, pdf_b)  # scaled first: densities ~1e-200 square to 0
    safe = np.where(scale > 0, scale, 1.0)
    a2, b2 = np.square(pdf_a / safe), np.square(pdf_b / safe)
    return np.where(scale > 0, a2 / np.where(scale > 0, a2 + b2, 1.0), 0.0)


def bsdf_toward(bsdfs, material, normal, wo, wi):
    """f(wo, wi) |cos theta_i| (n, 3) and the BSDF's sampling density of ``wi`` (n,) per
    solid angle, for the per-hit ``bsdfs`` and ``material`` of
    :func:`geodesic.rendering._scatter.vertex_setup` and tetrad-frame ``normal``, ``wo``, ``wi``
    (n, 3): the same BSDF that :func:`geodesic.rendering._scatter.scatter` samples."""
    s_axis, t_axis = orthonormal_basis(normal)
    wo_local = to_local(wo, s_axis, t_axis, normal)
    wi_local = to_local(wi, s_axis, t_axis, normal)
    f = select_rows(material, [b.eval(wo_local, wi_local) for b in bsdfs])
    pdf = select_rows(material, [b.pdf(wo_local, wi_local) for b in bsdfs])
    cos = jnp.abs(dot(wi, normal))
    f_cos = f * cos[:, None]
    return jnp.where(jnp.isfinite(f_cos), f_cos, 0.0), jnp.where(jnp.isfinite(pdf), pdf, 0.0)


def nee_capable(objects):
    """(k,) bool per object: its BSDF has a non-delta part (next-event estimation applies)."""
    return np.array([not getattr(obj.bsdf, "is_delta_only", False) for obj in objects], bool)


@jax.jit
def vertex_bsdf_toward(metric, objects, x_up, p_down, object_index, dx_up, footprint_radius, wi):
    """:func:`bsdf_toward` at the vertices of :func:`geodesic.rendering._scatter.scatter` (same
    arguments), toward the tetrad directions ``wi`` (n, 3)."""
    v = vertex_setup(metric, objects, x_up, p_down, object_index, dx_up, footprint_radius)
    return bsdf_toward(v["bsdfs"], v["material"], v["normal"], v["wo"], wi)
