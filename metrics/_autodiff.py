"""The autodiff defaults of :class:`metrics.AbstractMetric`: jax, and torch tensors dispatched.

Each ray is independent, so batched derivatives are taken with forward-mode jvps along the
coordinate basis (no reshaping, any batch shape) or as the gradient of a sum over the batch.
The three functions here are jax's; an input that is a torch tensor is handed to the same
function of :mod:`metrics.autodiff_torch` (torch.func), so the metric defaults
(``dg_dd``, ``hamiltonian_rhs``, ``radial_velocity``) and the sky map's jvps
(``geodesic.rays._sky_map``) are one source for both backends. torch is never imported here:
``array_api_compat.is_torch_array`` looks only at already-imported modules.
"""

from __future__ import annotations

import array_api_compat
import jax
import jax.numpy as jnp


def _torch_twin(x):
    """:mod:`metrics.autodiff_torch` when ``x`` is a torch tensor, else None."""
    if array_api_compat.is_torch_array(x):
        from . import autodiff_torch

        return autodiff_torch
    return None


def coordinate_partials(fn, x_up):
    """d fn / d x^lambda for lambda = 0..3, stacked on a new leading axis.

    ``fn`` maps (*b, 4) -> (*b, *out) ray by ray. Returns shape (4, *b, *out).
    """
    twin = _torch_twin(x_up)
    if twin is not None:
        return twin.coordinate_partials(fn, x_up)
    basis = jnp.eye(4, dtype=x_up.dtype)
    tangents = jnp.broadcast_to(
        jnp.reshape(basis, (4,) + (1,) * (x_up.ndim - 1) + (4,)), (4,) + x_up.shape
    )
    return jax.vmap(lambda tangent: jax.jvp(fn, (x_up,), (tangent,))[1])(tangents)


def gradient_of_sum(fn, x):
    """Per-ray gradient d fn / d x of a per-ray scalar ``fn`` (*b, n) -> (*b,), shape (*b, n)."""
    twin = _torch_twin(x)
    if twin is not None:
        return twin.gradient_of_sum(fn, x)
    return jax.grad(lambda y: jnp.sum(fn(y)))(x)


def directional_derivative(fn, x, direction):
    """d/ds fn(x + s direction) at s = 0, ray by ray (one jvp)."""
    twin = _torch_twin(x)
    if twin is not None:
        return twin.directional_derivative(fn, x, direction)
    return jax.jvp(fn, (x,), (direction,))[1]
