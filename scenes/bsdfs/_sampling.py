"""Warps from the unit square to directions, their densities, and reflection/refraction.

All directions are unit 3-vectors in the local shading frame (z = geometric normal), batched
over the leading axes; densities are per unit solid angle (1/sr). Uniforms ``u`` have shape
(*b, 2) in [0, 1).
"""

from __future__ import annotations

import jax.numpy as jnp

from geodesic.rendering import dot, orthonormal_basis, to_world

INV_PI = 1.0 / jnp.pi


def square_to_concentric_disk(u):
    """Shirley & Chiu's area-preserving concentric map of [0,1)^2 onto the unit disc, (*b, 2).

    Shirley & Chiu, "A low distortion map between disk and square", JGT 2(3), 1997.
    """
    a = 2.0 * u[..., 0] - 1.0
    b = 2.0 * u[..., 1] - 1.0
    use_a = jnp.abs(a) > jnp.abs(b)
    # the larger of |a|, |b| is the radius; guard the centre (0/0) with a dummy denominator
    a_safe = jnp.where(a == 0.0, 1.0, a)
    b_safe = jnp.where(b == 0.0, 1.0, b)
    r = jnp.where(use_a, a, b)
    theta = jnp.where(
        use_a, (jnp.pi / 4.0) * (b / a_safe), jnp.pi / 2.0 - (jnp.pi / 4.0) * (a / b_safe)
    )
    return jnp.stack([r * jnp.cos(theta), r * jnp.sin(theta)], axis=-1)


def square_to_cosine_hemisphere(u):
    """Cosine-weighted direction on the upper hemisphere (z >= 0) by Malley's method: a uniform
    point of the disc (concentric map) lifted onto the hemisphere. Density cos(theta)/pi."""
    d = square_to_concentric_disk(u)
    z = jnp.sqrt(jnp.maximum(0.0, 1.0 - jnp.sum(d * d, axis=-1)))
    return jnp.concatenate([d, z[..., None]], axis=-1)


def square_to_cosine_power(u, exponent):
    """Direction about +z with density (n+1)/(2 pi) cos^n(theta) on the upper hemisphere, n =
    ``exponent`` >= 0 (the Phong lobe sampler of Lafortune & Willems 1994, sec. 3):
    cos theta = u0^(1/(n+1)), phi = 2 pi u1."""
    cos_theta = jnp.power(u[..., 0], 1.0 / (exponent + 1.0))
    sin_theta = jnp.sqrt(jnp.maximum(0.0, 1.0 - cos_theta * cos_theta))
    phi = 2.0 * jnp.pi * u[..., 1]
    return jnp.stack([sin_theta * jnp.cos(phi), sin_theta * jnp.sin(phi), cos_theta], axis=-1)


def cosine_power(cos_theta, exponent):
    """cos^n(theta) on the lobe's hemisphere (cos theta > 0) and 0 elsewhere, also for n = 0
    (where max(0, cos)^0 would wrongly be 1 on the back hemisphere)."""
    positive = cos_theta > 0.0
    return jnp.where(positive, jnp.power(jnp.where(positive, cos_theta, 1.0), exponent), 0.0)


def cosine_power_pdf(cos_theta, exponent):
    """Density (n+1)/(2 pi) cos^n(theta) (0 for cos theta <= 0) of
    :func:`square_to_cosine_power` (1/sr)."""
    return (exponent + 1.0) / (2.0 * jnp.pi) * cosine_power(cos_theta, exponent)


def rotate_to_axis(v_local, axis):
    """Express ``v_local`` (given in a frame whose z is ``axis``) in the shading frame."""
    s, t = orthonormal_basis(axis)
    return to_world(v_local, s, t, axis)


def reflect_about_normal(w):
    """Mirror direction of ``w`` about the shading normal z: (-x, -y, z)."""
    return jnp.concatenate([-w[..., :2], w[..., 2:]], axis=-1)


def reflect(w, h):
    """Mirror direction of ``w`` about the unit vector ``h``: 2 (w.h) h - w."""
    return 2.0 * dot(w, h)[..., None] * h - w


def side_sign(w):
    """+1 where w.z >= 0 and -1 below: two-sided BSDFs treat wo's side as the front."""
    return jnp.where(w[..., 2] >= 0.0, 1.0, -1.0)


def flip_z(w, sign):
    """Multiply the z component of ``w`` (*b, 3) by ``sign`` (*b,)."""
    return jnp.concatenate([w[..., :2], (w[..., 2] * sign)[..., None]], axis=-1)


def rgb(value, batch_shape):
    """An rgb parameter (a scalar grey, three values, or per-row values (n, 3) of a textured
    parameter after :meth:`geodesic.AbstractBSDF.at_surface`) broadcast to
    (*batch_shape, 3). In spectral mode (scenes/_spectral_scene.py) the parameter holds its
    spectrum at each path's N wavelengths, (n, N), and keeps its N channels."""
    if callable(getattr(value, "lookup", None)):
        raise TypeError(
            f"a textured parameter ({type(value).__name__}) has no value without "
            "a surface point: evaluate bsdf.at_surface(uv, duv) instead"
        )
    value = jnp.asarray(value, dtype=jnp.float64)
    return jnp.broadcast_to(value, tuple(batch_shape) + (channels(value),))


def channels(value) -> int:
    """The colour channels of an rgb parameter: 3 for a grey scalar, else its last axis."""
    if isinstance(value, (tuple, list)):  # three numbers (or tracers, inside jit)
        return len(value)
    shape = getattr(value, "shape", ())  # arrays and tracers; a Python number has none
    return 3 if len(shape) == 0 else int(shape[-1])


def channel_mean(value):
    """The mean over the colour channels of an rgb parameter: a scalar for a grey or an
    (3,) colour, (n,) for per-row colours (n, 3) (textured parameters at n hits)."""
    value = jnp.asarray(value, dtype=jnp.float64)
    return value if value.ndim == 0 else jnp.mean(value, axis=-1)


def safe_divide(a, b):
    """a / b where b > 0, else 0 (never NaN or inf)."""
    ok = b > 0.0
    return jnp.where(ok, a / jnp.where(ok, b, 1.0), 0.0)


def same_side(wo, wi):
    """True where wo and wi lie strictly in the same hemisphere (a reflection); a direction in
    the tangent plane (z == 0) belongs to neither, so grazing light scatters nothing."""
    return wo[..., 2] * wi[..., 2] > 0.0


def finish_sample(bsdf, wo, wi):
    """A :class:`BSDFSample` for a sampled non-delta ``wi``: weight f |cos theta_i| / pdf with
    f and pdf from ``bsdf.eval`` / ``bsdf.pdf`` (so they agree exactly), zero where pdf = 0."""
    from geodesic import BSDFSample

    pdf = bsdf.pdf(wo, wi)
    f = bsdf.eval(wo, wi)
    weight = f * safe_divide(jnp.abs(wi[..., 2]), pdf)[..., None]
    return BSDFSample(wi=wi, weight=weight, pdf=pdf, is_delta=jnp.zeros(wo.shape[:-1], dtype=bool))
