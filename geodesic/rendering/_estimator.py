"""The estimator of the rendering equation (Kajiya 1986), vectorised over a batch of paths.

    L(x, wo) = Le(x, wo) + integral f_r(x, wi, wo) L(x', -wi) |cos theta_i| dwi

solved by unidirectional path tracing backward from the camera: at every scattering vertex
next-event estimation samples a point on an area light and the BSDF samples the next
direction; both estimators of direct light are combined by multiple importance sampling with
the power heuristic (Veach & Guibas 1995); Russian roulette ends paths without bias after
``rr_depth`` scatterings; ``max_depth`` bounds the number of scatterings.

The light that reaches the camera after exactly k scatterings is also returned apart: these
are the terms g e, g M g e, ... of the Neumann series of Kajiya's equation, and they sum to the
beauty pass (the ``bounce.k`` channels).

Transport between vertices goes through ``AbstractTransport`` (straight lines in flat space),
so this is the one estimator for flat and curved scenes. Random numbers come from the counter
RNG keyed by (seed, pixel, sample, dimension): dimensions 0-1 jitter the pixel sample, and
each bounce d uses the 8 dimensions starting at 2 + 8 d.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from ..ode._status import Status
from . import _rng
from ._transport import AbstractTransport
from ._vec import dot, normalize, orthonormal_basis, to_local, to_world
from ._vertex import emitted as emitted_by
from ._vertex import materials, russian_roulette, sample_bsdf, select_rows

DIMS_PER_BOUNCE = 8
FIRST_BOUNCE_DIM = 2


@dataclasses.dataclass(frozen=True)
class LightTable:
    """Host-side description of the emitters, built once per scene (not traced).

    ``emissive``: object indices that carry an area emitter with finite area; ``select_pdf``:
    the probability with which NEE picks each of them (proportional to area times mean
    radiance at normal exitance, so brighter and bigger lights get more samples).
    """

    emissive: tuple[int, ...]
    select_pdf: tuple[float, ...]

    @staticmethod
    def build(objects) -> "LightTable":
        emissive, power = [], []
        for index, obj in enumerate(objects):
            if obj.emitter is None:
                continue
            area = float(obj.shape.area())
            if not np.isfinite(area) or area <= 0:
                continue
            radiance = np.asarray(obj.emitter.emitted(jnp.ones(())), dtype=np.float64)
            weight = area * float(np.mean(radiance))
            if weight > 0:
                emissive.append(index)
                power.append(weight)
        total = sum(power)
        return LightTable(tuple(emissive), tuple(p / total for p in power))


def _power_heuristic(pdf_a, pdf_b):
    a2, b2 = pdf_a * pdf_a, pdf_b * pdf_b
    return jnp.where(a2 > 0, a2 / jnp.where(a2 + b2 > 0, a2 + b2, 1.0), 0.0)


def _offset(position, normal, toward):
    """Move a vertex off its surface, to the side of ``toward``, against self-intersection."""
    scale = 1e-7 * (1.0 + jnp.max(jnp.abs(position), axis=-1, keepdims=True))
    side = jnp.where(dot(toward, normal) >= 0, 1.0, -1.0)[:, None]
    return position + side * scale * normal


def trace_paths(
    objects,
    sky,
    transport: AbstractTransport,
    lights: LightTable,
    origin,
    direction,
    pixel_index,
    sample_index,
    seed,
    *,
    max_depth: int,
    rr_depth: int,
    channels: int = 3,
):
    """Radiance along the camera rays ``(origin, direction)`` (n, 3).

    Returns ``(radiance (n, 3), by_bounce (n, max_depth + 1, 3))``, where ``by_bounce[:, k]`` is
    the light that scattered exactly k times; ``radiance == by_bounce.sum(1)`` up to rounding.
    ``channels``: 3 (RGB) or, in spectral mode, the N hero wavelengths of each path, at which
    ``objects`` and ``sky`` then give their values (n, N) (``geodesic.rendering._spectral``).
    """
    n = origin.shape[0]
    if not objects:  # nothing to scatter from: every camera ray sees the sky
        hits = transport.trace(origin, direction, 0.0)
        light = jnp.where(
            (hits.status == int(Status.SKY))[:, None], sky.incoming(hits.direction), 0.0
        )
        return light, jnp.zeros((n, max_depth + 1, channels)).at[:, 0].set(light)
    bsdfs, material_of_object = materials(objects)
    material_of_object = jnp.asarray(material_of_object, dtype=jnp.int32)
    n_objects = len(objects)
    select_pdf_of_object = np.zeros(max(n_objects, 1))
    for index, pdf in zip(lights.emissive, lights.select_pdf):
        select_pdf_of_object[index] = pdf
    select_pdf_of_object = jnp.asarray(select_pdf_of_object)
    area_of_object = jnp.stack(
        [jnp.asarray(obj.shape.area(), dtype=jnp.float64) for obj in objects] or [jnp.ones(())]
    )
    light_cdf = jnp.asarray(np.cumsum(lights.select_pdf)) if lights.emissive else None

    def emitted(object_index, cos_out):
        return emitted_by(objects, object_index, cos_out, channels=channels)

    def sample_light(u_select, u_point):
        which = jnp.minimum(
            jnp.searchsorted(light_cdf, u_select, side="right"), len(lights.emissive) - 1
        )
        positions, normals, pdfs = [], [], []
        for i in lights.emissive:
            p, nrm, pdf_area = objects[i].shape.sample_area(u_point)
            positions.append(p)
            normals.append(nrm)
            pdfs.append(pdf_area)
        chosen = jnp.asarray(lights.emissive, dtype=jnp.int32)[which]
        return (
            chosen,
            select_rows(which, positions),
            select_rows(which, normals),
            select_rows(which, pdfs),
        )

    def body(carry):
        depth, origin, direction, throughput, by_bounce, active, prev_pdf, prev_delta = carry
        u = _rng.uniforms(
            seed,
            pixel_index,
            sample_index,
            FIRST_BOUNCE_DIM + DIMS_PER_BOUNCE * depth,
            DIMS_PER_BOUNCE,
        )
        hits = transport.trace(origin, direction, 0.0)
        hit = active & (hits.object_index >= 0)
        escaped = active & (hits.object_index < 0) & (hits.status == int(Status.SKY))
        bounce_slot = jax.nn.one_hot(depth, max_depth + 1)[None, :, None]

        # light from the sky (not light-sampled, so full weight)
        contribution = jnp.where(escaped[:, None], throughput * sky.incoming(hits.direction), 0.0)

        # emission at the hit, MIS-weighted against the NEE of the previous vertex
        object_index = jnp.maximum(hits.object_index, 0)
        cos_out = dot(hits.normal, -direction)
        le = emitted(jnp.where(hit, hits.object_index, -1), cos_out)
        pdf_light = (
            select_pdf_of_object[object_index]
            / area_of_object[object_index]
            * hits.t**2
            / jnp.maximum(jnp.abs(cos_out), 1e-300)
        )
        pdf_light = jnp.where(hit & jnp.isfinite(pdf_light), pdf_light, 0.0)
        mis_hit = jnp.where((depth == 0) | prev_delta, 1.0, _power_heuristic(prev_pdf, pdf_light))
        contribution = contribution + jnp.where(
            hit[:, None], throughput * le * mis_hit[:, None], 0.0
        )
        by_bounce = by_bounce + bounce_slot * contribution[:, None, :]

        scatter = hit & (depth < max_depth)
        s_axis, t_axis = orthonormal_basis(hits.normal)
        wo = to_local(-direction, s_axis, t_axis, hits.normal)
        material = material_of_object[object_index]
        # textured parameters at the hits (point lookups: no ray differentials in flat space)
        bsdfs_here = [b.at_surface(hits.uv, jnp.zeros(hits.uv.shape[:1] + (2, 2))) for b in bsdfs]

        # next-event estimation on the area lights
        next_slot = jax.nn.one_hot(depth + 1, max_depth + 1)[None, :, None]
        if lights.emissive:
            chosen, light_pos, light_normal, light_pdf_area = sample_light(u[:, 0], u[:, 1:3])
            to_light = light_pos - hits.position
            distance = jnp.sqrt(dot(to_light, to_light))
            wi_world = normalize(to_light)
            cos_light = dot(light_normal, -wi_world)
            le_light = emitted(chosen, cos_light)
            pdf_light_sa = (
                select_pdf_of_object[chosen]
                * light_pdf_area
                * distance**2
                / jnp.maximum(jnp.abs(cos_light), 1e-300)
            )
            wi = to_local(wi_world, s_axis, t_axis, hits.normal)
            f = select_rows(material, [b.eval(wo, wi) for b in bsdfs_here])
            pdf_bsdf = select_rows(material, [b.pdf(wo, wi) for b in bsdfs_here])
            shadow_origin = _offset(hits.position, hits.normal, wi_world)
            shadow_distance = jnp.sqrt(dot(light_pos - shadow_origin, light_pos - shadow_origin))
            blocked = transport.occluded(shadow_origin, wi_world, shadow_distance * (1 - 1e-7), 0.0)
            usable = scatter & ~blocked & (pdf_light_sa > 0) & (distance > 0)
            weight = _power_heuristic(pdf_light_sa, pdf_bsdf) / jnp.where(usable, pdf_light_sa, 1.0)
            nee = throughput * f * jnp.abs(wi[:, 2:3]) * le_light * weight[:, None]
            nee = jnp.where(usable[:, None] & jnp.isfinite(nee), nee, 0.0)
            by_bounce = by_bounce + next_slot * nee[:, None, :]

        # sample the BSDF for the next direction
        wi_next, weight_next, pdf_next, delta_next = sample_bsdf(
            bsdfs_here, material, wo, u[:, 3:6]
        )
        new_direction = normalize(to_world(wi_next, s_axis, t_axis, hits.normal))
        new_throughput, survives = russian_roulette(
            throughput * weight_next, depth + 1, rr_depth, u[:, 6]
        )
        alive = (
            scatter
            & survives
            & jnp.all(jnp.isfinite(new_throughput), axis=-1)
            & jnp.any(new_throughput > 0, axis=-1)
        )

        origin = jnp.where(
            alive[:, None], _offset(hits.position, hits.normal, new_direction), origin
        )
        direction = jnp.where(alive[:, None], new_direction, direction)
        throughput = jnp.where(alive[:, None], new_throughput, 0.0)
        return (
            depth + 1,
            origin,
            direction,
            throughput,
            by_bounce,
            alive,
            jnp.where(alive, pdf_next, 0.0),
            alive & delta_next,
        )

    def cond(carry):
        depth, active = carry[0], carry[5]
        return (depth <= max_depth) & jnp.any(active)

    carry = (
        jnp.asarray(0, dtype=jnp.int32),
        origin,
        direction,
        jnp.ones((n, channels)),
        jnp.zeros((n, max_depth + 1, channels)),
        jnp.ones((n,), dtype=bool),
        jnp.zeros((n,)),
        jnp.zeros((n,), dtype=bool),
    )
    by_bounce = jax.lax.while_loop(cond, body, carry)[4]
    return by_bounce.sum(axis=1), by_bounce
