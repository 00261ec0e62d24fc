"""The counter-based RNG: deterministic, uniform, and independent across its counters."""

import numpy as np
import scipy.stats

from geodesic.rendering import _rng


def test_same_counters_same_bits():
    pixel = np.arange(1000, dtype=np.uint32)
    a = np.asarray(_rng.uniform(7, pixel, 3, 5))
    b = np.asarray(_rng.uniform(7, pixel, 3, 5))
    assert a.tobytes() == b.tobytes()


def test_range_and_uniformity():
    u = np.asarray(_rng.uniform(0, np.arange(200_000, dtype=np.uint32), 0, 0))
    assert u.min() >= 0.0 and u.max() < 1.0
    # Kolmogorov-Smirnov against U(0, 1): a p-value below 1e-4 would mean a broken hash
    assert scipy.stats.kstest(u, "uniform").pvalue > 1e-4


def test_counters_decorrelate():
    pixel = np.arange(100_000, dtype=np.uint32)
    base = np.asarray(_rng.uniform(0, pixel, 0, 0))
    for other in (
        _rng.uniform(1, pixel, 0, 0),
        _rng.uniform(0, pixel, 1, 0),
        _rng.uniform(0, pixel, 0, 1),
        _rng.uniform(0, pixel + 1, 0, 0),
    ):
        r = np.corrcoef(base, np.asarray(other))[0, 1]
        # independent streams: |r| ~ N(0, 1/sqrt(n)) = 0.003; 0.02 is about 6 sigma
        assert abs(r) < 0.02


def test_uniforms_stacks_consecutive_dims():
    pixel = np.arange(10, dtype=np.uint32)
    block = np.asarray(_rng.uniforms(3, pixel, 2, 4, 3))
    assert block.shape == (10, 3)
    for k in range(3):
        np.testing.assert_array_equal(block[:, k], np.asarray(_rng.uniform(3, pixel, 2, 4 + k)))


def test_draws_are_one_32_bit_hash_on_the_2_to_minus_53_grid():
    """The module doc's claims: a value is a multiple of 2^-53 whose 2^-27 cell is the top 27
    bits of the counters' 32-bit hash and whose rest is a function of that hash (so at most
    2^32 values); the extreme values over all 2^32 hashes (the 32 of the top and of the bottom
    cell) are 1 - 1377287 * 2^-53 and 3781935 * 2^-53, so 0 < u < 1."""
    pixel = np.arange(100_000, dtype=np.uint32)
    u = np.asarray(_rng.uniform(5, pixel, 2, 9))
    k = u * 2.0**53
    np.testing.assert_array_equal(k, np.floor(k))
    h = np.asarray(_rng._hash4(5, pixel, 2, 9))
    np.testing.assert_array_equal(np.floor(u * 2.0**27), h >> 5)
    np.testing.assert_array_equal(u, np.asarray(_rng._unit_float(h)))
    top_cell = np.arange(2**32 - 32, 2**32, dtype=np.uint64).astype(np.uint32)
    top = np.asarray(_rng._unit_float(top_cell))
    bottom = np.asarray(_rng._unit_float(np.arange(32, dtype=np.uint32)))
    assert top.max() == 1.0 - 1377287 * 2.0**-53 < 1.0
    assert bottom.min() == 3781935 * 2.0**-53 > 0.0
    assert bottom.min() <= u.min() and u.max() <= top.max()
