"""A counter-based random number generator: the same seed gives the same image, bit for bit.

Every random number is a pure hash of (seed, pixel index, sample index, dimension), so a
pixel's samples do not depend on which tiles ran, in which order, or on the batch size.
The hash is the PCG-RXS-M-XS 32-bit output permutation (Jarzynski & Olano, "Hash functions
for GPU rendering", JCGT 9(3), 2020), chained over the four counters into one 32-bit word h.

What :func:`uniform` draws: a float64 in (0, 1) that is a function of h alone, so at most
2^32 distinct values, not 2^53. The top 27 bits of h pick one of 2^27 cells of width 2^-27, and
the top 26 bits of a second hash of h place the value within the cell, on the grid of multiples
of 2^-53 (32 values per cell, at hashed places, so the spacing is irregular, 2^-32 on average).
Each step of the hash is a bijection of 32-bit words, so as one counter runs over 2^32 values h
takes every value once and every cell is drawn with probability exactly 2^-27. The largest
value is 1 - 1377287 * 2^-53 (about 1 - 1.5e-10), the smallest 3781935 * 2^-53 (about
4.2e-10): neither 0 nor 1 is drawn. 32 bits suffice for a renderer: the discreteness moves the
distribution function by less than 2^-27 (7.5e-9), far below the Monte Carlo noise of any
image; pbrt-v4 also draws its sample floats from one 32-bit word (``RNG::Uniform<float>``,
a uint32 times 2^-32, clamped below 1).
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
    """Uniform float64 in (0, 1) (one 32-bit hash: see the module doc), broadcast over the
    shapes of the integer counters.

    ``dim`` numbers the random dimensions of one path (camera jitter, then per bounce).
    """
    return _unit_float(_hash4(seed, pixel, sample, dim))


def _unit_float(hi):
    """The float in (0, 1) of the 32-bit hash ``hi`` (see the module doc: 2^32 values at most)."""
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
