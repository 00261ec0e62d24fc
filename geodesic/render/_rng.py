"""A counter-based random number generator: the same seed gives the same image, bit for bit.

Every random number is a pure hash of (seed, pixel index, sample index, dimension), so a
pixel's samples do not depend on which tiles ran, in which order, or on the batch size.
The hash is the PCG-RXS-M-XS 32-bit output permutation (Jarzynski & Olano, "Hash functions
for GPU rendering", JCGT 9(3), 2020), chained over the four counters; two 32-bit words are
combined into a 53-bit float in [0, 1).
"""

from __future__ import annotations

import jax.numpy as jnp


def _pcg(v):
    v = v.astype(jnp.uint32)
    state = v * jnp.uint32(747796405) + jnp.uint32(2891336453)
    word = ((state >> ((state >> jnp.uint32(28)) + jnp.uint32(4))) ^ state) * jnp.uint32(277803737)
    return (word >> jnp.uint32(22)) ^ word


def _hash4(seed, pixel, sample, dim):
    h = _pcg(jnp.asarray(seed, dtype=jnp.uint32))
    h = _pcg(h ^ jnp.asarray(pixel).astype(jnp.uint32))
    h = _pcg(h ^ jnp.asarray(sample).astype(jnp.uint32))
    return _pcg(h ^ jnp.asarray(dim).astype(jnp.uint32))


def uniform(seed, pixel, sample, dim):
    """Uniform float64 in [0, 1), broadcast over the shapes of the integer counters.

    ``dim`` numbers the random dimensions of one path (camera jitter, then per bounce).
    """
    hi = _hash4(seed, pixel, sample, dim)
    lo = _pcg(hi ^ jnp.uint32(0x9E3779B9))
    hi53 = (hi >> jnp.uint32(5)).astype(jnp.float64)  # 27 bits
    lo53 = (lo >> jnp.uint32(6)).astype(jnp.float64)  # 26 bits
    return (hi53 * 67108864.0 + lo53) / 9007199254740992.0


def uniforms(seed, pixel, sample, first_dim, count):
    """``count`` consecutive dimensions starting at ``first_dim``, stacked on a new last axis."""
    pixel, sample = jnp.broadcast_arrays(jnp.asarray(pixel), jnp.asarray(sample))
    pixel, sample = pixel[..., None], sample[..., None]
    dims = jnp.asarray(first_dim).astype(jnp.uint32) + jnp.arange(count, dtype=jnp.uint32)
    dims = dims.reshape((1,) * (pixel.ndim - 1) + (count,))
    return uniform(seed, pixel, sample, dims)
