"""One scattering vertex of a curved-space path: emission, the BSDF sample, the next ray.

The vertex itself is :mod:`geodesic.rendering._vertex`'s (the flat path tracer's code); what is
curved is only the frame it happens in (:mod:`geodesic.rendering._surfaces`: the static observer at
the hit) and the ray it hands back to the transport (a chart position and a covariant momentum).

Frequencies (RGB mode; G = c = M = 1): every path segment carries ``camera_energy``, the
frequency the camera measures for light of unit frequency in the segment's momentum units
(for the camera's own beams p_t = -1 and this is the camera's ``frequency_ratio``). At a hit
the surface measures nu_s = -p . u_static, so light leaving the surface reaches the camera
shifted by g = camera_energy / nu_s (the ``redshift`` channel); the scattered segment
starts with frequency 1 in the surface's frame, so its ``camera_energy`` is that g. In RGB
mode an RGB emitter is not shifted (its colour has no spectrum to shift), a blackbody emitter
is (exactly: it is a blackbody at g T); the disk's emission is evaluated at the whole path's
shift (exact for grey reflectances), the sky is not shifted (as for the camera's own rays).
In spectral mode (``render.color = "spectral"``) nothing is approximate: the path carries
camera-frame wavelengths, reflectance and emission are evaluated at g lambda and the light
scaled by g^5 (:mod:`geodesic.rendering._spectral_paths`).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from ..rays._stops import world_position
from . import _rng
from ._spectral_paths import shifted
from ._surfaces import footprint_on_surface, leave_surface, surface_frame
from ._vec import dot, normalize, orthonormal_basis, to_local, to_world
from ._vertex import emitted, materials, russian_roulette, sample_bsdf, select_rows

#: random dimensions of the path: 0-1 jitter the pixel sample, each scattering d uses the 8
#: starting at 2 + 8 d (the flat estimator's layout, :mod:`geodesic.rendering._estimator`)
FIRST_BOUNCE_DIM = 2
DIMS_PER_BOUNCE = 8


def vertex_setup(metric, objects, x_up, p_down, object_index, dx_up, footprint_radius):
    """The vertex's frame and materials for n rays that stopped on shape ``object_index``
    (n,) at (``x_up``, ``p_down``) (n, 4) (arguments as :func:`scatter`): a dict with the
    rest-frame ``tetrad`` (n, 4, 4), the tetrad-frame unit ``normal`` and ``wo`` (n, 3), the
    photon's ``energy`` there (n,), the shape's ``level`` value (n,) and frame's ``omega``
    (n,), the per-hit ``bsdfs`` (list, textures filtered over the footprint) and each row's
    ``material`` (n,), and ``uv`` (n, 2), ``world`` (n, 3), ``world_normal`` (n, 3) of the
    hit. Shared by :func:`scatter` and next-event estimation
    (:mod:`geodesic.rendering._light_sampling`), so both see one BSDF."""
    n = x_up.shape[0]
    bsdfs, material_of_object = materials(objects)
    material = jnp.asarray(material_of_object, dtype=jnp.int32)[object_index]
    world = world_position(metric, x_up)
    surface = [obj.shape.surface_at(world) for obj in objects]
    world_normal = normalize(select_rows(object_index, [s.normal for s in surface]))
    uv = select_rows(object_index, [s.uv for s in surface])
    level = select_rows(object_index, [obj.shape.level(world) for obj in objects])
    omega = select_rows(
        object_index,
        [jnp.broadcast_to(jnp.asarray(obj.angular_velocity, jnp.float64), (n,)) for obj in objects],
    )
    tetrad, normal, wo_frame, energy = surface_frame(metric, x_up, p_down, world_normal, omega)
    footprint = (
        footprint_on_surface(metric, x_up, p_down, dx_up, world_normal)
        * footprint_radius[:, None, None]
    )

    def uv_at(world_point):
        return select_rows(object_index, [obj.shape.surface_at(world_point).uv for obj in objects])

    duv = jnp.stack([jax.jvp(uv_at, (world,), (footprint[:, k],))[1] for k in range(2)], axis=1)
    bsdfs = [bsdf.at_surface(uv, duv) for bsdf in bsdfs]
    return {
        "tetrad": tetrad,
        "normal": normal,
        "wo": wo_frame,
        "energy": energy,
        "level": level,
        "omega": omega,
        "bsdfs": bsdfs,
        "material": material,
        "uv": uv,
        "world": world,
        "world_normal": world_normal,
    }


def vertex_redshift(v, camera_energy):
    """g = nu_camera / nu_surface (n,) of the light leaving the surfaces of
    :func:`vertex_setup`'s ``v`` back along the arriving rays, whose frequency the camera
    measures as ``camera_energy`` (n,) per unit; 0 where the photon's energy in the
    surface's frame is not positive (no light reaches the camera from there)."""
    energy = v["energy"]
    return camera_energy / jnp.where(energy > 0, energy, jnp.inf)


@functools.partial(jax.jit, static_argnames=("max_depth", "rr_depth"))
def scatter(
    metric,
    objects,
    seed,
    x_up,
    p_down,
    object_index,
    throughput,
    camera_energy,
    depth,
    pixel_index,
    sample_index,
    dx_up,
    footprint_radius,
    *,
    max_depth: int,
    rr_depth: int,
    spectral=None,
    wavelengths=None,
):
    """One vertex for n rays that stopped on shape ``object_index`` (n,) at (``x_up``,
    ``p_down``) (n, 4) with path ``throughput`` (n, 3), ``camera_energy`` (n,) and
    ``depth`` (n,) scatterings so far; ``dx_up`` (n, 2, 4) the beam's deviation vectors at
    the hit (zeros for scattered rays) and ``footprint_radius`` (n,) the angle at the camera
    they are scaled by: textures are filtered over that footprint
    (:func:`geodesic.rendering._surfaces.footprint_on_surface`; a point lookup for rays).

    Returns a dict: ``emitted`` (n, 3) the light the surface sends along the path (throughput
    applied), ``redshift`` (n,) g = nu_camera / nu_surface, ``x_up``, ``p_down`` (n, 4) the
    next ray, ``throughput`` (n, 3) its weight (Russian roulette applied), ``alive`` (n,)
    whether the path goes on, ``uv`` (n, 2) and ``world`` (n, 3) of the hit; for next-event
    estimation and MIS (:mod:`geodesic.rendering._light_sampling`) also the sampled tetrad-frame
    direction ``wi`` (n, 3), its solid-angle ``pdf`` (n,) and ``delta`` (n,) flag, and the
    frame of :func:`vertex_setup` (``tetrad``, ``normal``, ``wo``, ``level``, ``omega``,
    ``world_normal``).

    Spectral mode: ``spectral`` (the scene's
    :class:`geodesic.rendering._spectral.AbstractSpectralScene`) and the path's camera-frame
    ``wavelengths`` (n, N); the throughputs are then (n, N), the BSDF and the emitter are evaluated
    at the local wavelengths g lambda and the emission is scaled by g^5
    (:mod:`geodesic.rendering._spectral_paths`).
    """
    v = vertex_setup(metric, objects, x_up, p_down, object_index, dx_up, footprint_radius)
    tetrad, normal, wo_frame, energy = v["tetrad"], v["normal"], v["wo"], v["energy"]
    bsdfs, material, level, omega = v["bsdfs"], v["material"], v["level"], v["omega"]
    uv, world = v["uv"], v["world"]
    redshift = vertex_redshift(v, camera_energy)

    if spectral is None:
        light = throughput * emitted(objects, object_index, dot(normal, wo_frame), redshift)
    else:
        local, factor = shifted(redshift, wavelengths)
        objects_here = spectral.resolve_objects(objects, local)
        bsdfs, _ = materials(objects_here)
        light = (
            throughput
            * factor
            * emitted(
                objects_here, object_index, dot(normal, wo_frame), channels=wavelengths.shape[-1]
            )
        )

    dims = (FIRST_BOUNCE_DIM + DIMS_PER_BOUNCE * depth)[:, None].astype(jnp.uint32) + jnp.arange(
        DIMS_PER_BOUNCE, dtype=jnp.uint32
    )[None, :]
    u = _rng.uniform(seed, pixel_index[:, None], sample_index[:, None], dims)
    s_axis, t_axis = orthonormal_basis(normal)
    wo = to_local(wo_frame, s_axis, t_axis, normal)
    wi, weight, pdf, delta = sample_bsdf(bsdfs, material, wo, u[:, 3:6])
    wi_frame = normalize(to_world(wi, s_axis, t_axis, normal))
    new_throughput, survives = russian_roulette(throughput * weight, depth + 1, rr_depth, u[:, 6])
    alive = (
        (depth < max_depth)
        & survives
        & (energy > 0)
        & jnp.all(jnp.isfinite(new_throughput), axis=-1)
        & jnp.any(new_throughput > 0, axis=-1)
    )
    x_next, p_next = leave_surface(metric, x_up, tetrad, normal, wi_frame, level, omega)
    alive = alive & jnp.all(jnp.isfinite(p_next), axis=-1)
    return {
        "emitted": jnp.where(jnp.isfinite(light), light, 0.0),
        "redshift": jnp.where(jnp.isfinite(redshift), redshift, 0.0),
        "x_up": x_next,
        "p_down": p_next,
        "throughput": jnp.where(alive[:, None], new_throughput, 0.0),
        "alive": alive,
        "uv": uv,
        "world": world,
        "wi": wi_frame,
        "pdf": pdf,
        "delta": delta,
        "tetrad": tetrad,
        "normal": normal,
        "wo": wo_frame,
        "level": level,
        "omega": omega,
        "world_normal": v["world_normal"],
    }
