"""What happens at a scattering vertex, shared by every driver of the estimator.

One set of functions for the flat path tracer's compiled bounce loop
(:mod:`geodesic.rendering._estimator`) and the curved renderer's host-side path loop
(:mod:`geodesic.rendering._render_spacetime`): the emission of the object hit, the BSDF sample for
the next direction, and Russian roulette. All in the local shading frame (z = the geometric
normal; ``wo`` toward the camera, ``wi`` toward the light, both away from the surface).
"""

from __future__ import annotations

import jax.numpy as jnp


def materials(objects):
    """Distinct BSDF instances and, per object, the index of its BSDF among them."""
    bsdfs, index_of, material_index = [], {}, []
    for obj in objects:
        key = id(obj.bsdf)
        if key not in index_of:
            index_of[key] = len(bsdfs)
            bsdfs.append(obj.bsdf)
        material_index.append(index_of[key])
    return bsdfs, material_index


def select_rows(index, options):
    """out[i] = options[index[i]][i] for a list of same-shaped batched arrays."""
    out = options[0]
    for k in range(1, len(options)):
        mask = index == k
        out = jnp.where(mask.reshape(mask.shape + (1,) * (out.ndim - 1)), options[k], out)
    return out


def emitted(objects, object_index, cos_out, g=None, *, channels: int = 3):
    """Radiance (n, 3) that object ``object_index`` (n,) (-1: none) emits at cosine
    ``cos_out`` (n,) to its normal; zero for objects without an emitter. With a frequency
    shift ``g`` (n,) (nu_obs / nu_em) the emitters' ``emitted_shifted`` light. ``channels``:
    N in spectral mode (the emitters then give their spectra at the path's N wavelengths)."""
    le = jnp.zeros((object_index.shape[0], channels))
    for i, obj in enumerate(objects):
        if obj.emitter is not None:
            light = (
                obj.emitter.emitted(cos_out)
                if g is None
                else obj.emitter.emitted_shifted(cos_out, g)
            )
            le = jnp.where((object_index == i)[:, None], light, le)
    return le


def sample_bsdf(bsdfs, material, wo, u):
    """The next direction from the BSDF of each row's ``material`` (n,), given ``wo`` (n, 3)
    and uniforms ``u`` (n, 3): (wi (n, 3), weight f |cos| / pdf (n, 3), pdf (n,), is_delta
    (n,) bool)."""
    n = wo.shape[0]
    samples = [b.sample(wo, u) for b in bsdfs]
    wi = select_rows(material, [s.wi for s in samples])
    weight = select_rows(material, [s.weight for s in samples])
    pdf = select_rows(material, [s.pdf for s in samples])
    delta = select_rows(
        material, [jnp.broadcast_to(jnp.asarray(s.is_delta, bool), (n,)) for s in samples]
    )
    return wi, weight, pdf, delta


def russian_roulette(throughput, scatterings, rr_depth, u):
    """Russian roulette (unbiased) once ``scatterings`` (the path's count including this
    vertex) reaches ``rr_depth``: survival probability min(1, max channel of
    ``throughput``). Returns (the reweighted throughput, survives (n,) bool)."""
    survive_p = jnp.where(
        scatterings >= rr_depth, jnp.minimum(1.0, jnp.max(throughput, axis=-1)), 1.0
    )
    survives = u < survive_p
    return throughput / jnp.where(survive_p > 0, survive_p, 1.0)[:, None], survives
