"""The polynomial sin/cos of metrics._sincos against numpy's libm (independent values)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from metrics._sincos import sincos


def _ulps(value, reference):
    return np.abs(value - reference) / np.spacing(np.maximum(np.abs(reference), 1e-300))


@pytest.mark.parametrize("half_range", [1e-3, 1.0, 10.0, 1e3, 1e5])
def test_within_two_ulp_of_libm(half_range):
    # 2 ulp: the module's claim; the reduction is exact to ~1e-21 rad for |k| < 2^20 and the
    # Taylor tails are below 1e-19, so what is left is the Horner rounding (numpy's own sin
    # and cos are within 1 ulp of the correctly rounded value)
    x = np.random.default_rng(7).uniform(-half_range, half_range, 200_000)
    x = np.concatenate([x, np.arange(-64, 65) * (np.pi / 2), [0.0, np.pi / 4, -np.pi / 4]])
    sin_x, cos_x = (np.asarray(v) for v in jax.jit(sincos)(jnp.asarray(x)))
    assert _ulps(sin_x, np.sin(x)).max() <= 2.0
    assert _ulps(cos_x, np.cos(x)).max() <= 2.0
    # near the zeros the relative error may be large, the absolute one may not
    assert np.abs(sin_x - np.sin(x)).max() <= 2.3e-16 * max(1.0, half_range * 1e-5)
    assert np.abs(cos_x - np.cos(x)).max() <= 2.3e-16 * max(1.0, half_range * 1e-5)


def test_derivatives_are_cos_and_minus_sin():
    # autodiff through the polynomials (the Mino flow's tangents are held to jvps of it):
    # d sin = cos, d cos = -sin, to 4e-16 absolute (the derivative polynomials are the
    # Taylor series one term shorter, still below 1e-17 at |r| = pi/4)
    x = jnp.linspace(-20.0, 20.0, 4001)
    d_sin = jax.vmap(jax.grad(lambda v: sincos(v)[0]))(x)
    d_cos = jax.vmap(jax.grad(lambda v: sincos(v)[1]))(x)
    np.testing.assert_allclose(np.asarray(d_sin), np.cos(np.asarray(x)), rtol=0, atol=4e-16)
    np.testing.assert_allclose(np.asarray(d_cos), -np.sin(np.asarray(x)), rtol=0, atol=4e-16)


def test_torch_tensors_give_the_same_values():
    # backend-neutral (array-API calls only): torch float64 within 2 ulp of numpy too
    torch = pytest.importorskip("torch")
    x = np.random.default_rng(8).uniform(-50.0, 50.0, 10_000)
    sin_x, cos_x = sincos(torch.as_tensor(x, dtype=torch.float64))
    assert _ulps(sin_x.numpy(), np.sin(x)).max() <= 2.0
    assert _ulps(cos_x.numpy(), np.cos(x)).max() <= 2.0
