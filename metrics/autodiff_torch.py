"""The autodiff defaults of :class:`metrics.AbstractMetric`, torch backend (torch.func).

The same three functions as :mod:`metrics._autodiff` (jax), with the same shapes and meaning,
for float64 torch tensors (:mod:`metrics._autodiff` dispatches torch tensors here, so the
metric defaults and the sky map run on tensors unchanged); plus :func:`hamiltonian_rhs` and
:func:`to_torch`, which turns a metric's float leaves into tensors. Conventions as in
:mod:`metrics._base` (G = c = M = 1, signature -+++, ``x_up`` in the metric's chart, covariant
``p_down``).

Forward-mode ``torch.func.jvp`` along the coordinate basis gives per-ray partials for any
batch shape (rays are independent, so one jvp per coordinate serves the whole batch); the
gradient of a per-ray scalar is the gradient of its sum over the batch. Both compose with
ordinary autograd outside (``torch.autograd.grad`` of a traced quantity with respect to, say,
a tensor-valued spin), which the torch integrator relies on.
"""

from __future__ import annotations

import dataclasses

import torch
import torch.func


def coordinate_partials(fn, x_up):
    """d fn / d x^lambda for lambda = 0..3, stacked on a new leading axis.

    ``fn`` maps (*b, 4) -> (*b, *out) ray by ray. Returns shape (4, *b, *out).
    """
    basis = torch.eye(4, dtype=x_up.dtype, device=x_up.device)
    partials = []
    for k in range(4):
        tangent = torch.broadcast_to(basis[k], x_up.shape)
        partials.append(torch.func.jvp(fn, (x_up,), (tangent,))[1])
    return torch.stack(partials, dim=0)


def gradient_of_sum(fn, x):
    """Per-ray gradient d fn / d x of a per-ray scalar ``fn`` (*b, n) -> (*b,), shape (*b, n).

    Rays are independent, so the gradient of the batch sum is the per-ray gradient. Taken as
    one jvp per component of x (n forward passes): exact, and differentiable again by
    autograd (the outer gradient with respect to metric parameters)."""
    n = x.shape[-1]
    eye = torch.eye(n, dtype=x.dtype, device=x.device)
    columns = [
        torch.func.jvp(fn, (x,), (torch.broadcast_to(eye[k], x.shape),))[1] for k in range(n)
    ]
    return torch.stack(columns, dim=-1)


def directional_derivative(fn, x, direction):
    """d/ds fn(x + s direction) at s = 0, ray by ray (one jvp)."""
    return torch.func.jvp(fn, (x,), (direction,))[1]


def hamiltonian_rhs(metric, x_up, p_down):
    """Hamilton's equations (dx^mu/dlambda, dp_mu/dlambda) = (g^{mu nu} p_nu, -dH/dx^mu) on torch
    tensors, each (*b, 4): ``metric.hamiltonian_rhs`` itself. A closed form (Kerr,
    Schwarzschild, the wormholes, Minkowski) runs on the array namespace; the default of
    :class:`metrics.AbstractMetric` takes dH/dx through :mod:`metrics._autodiff`, which
    hands torch tensors to :func:`gradient_of_sum` here."""
    return metric.hamiltonian_rhs(x_up, p_down)


def to_torch(metric, dtype=torch.float64, device=None):
    """A copy of ``metric`` whose numeric fields are torch tensors (float64 by default).

    Tensors already there are kept as they are (so a spin with ``requires_grad`` stays the
    leaf that autograd differentiates); Python and jax/numpy scalars become tensors. Static
    fields (names, flags) are left alone.
    """
    changes = {}
    for field in dataclasses.fields(metric):
        if field.metadata.get("static", False):
            continue
        value = getattr(metric, field.name)
        if isinstance(value, torch.Tensor):
            continue
        if isinstance(value, (bool, str)) or value is None:
            continue
        changes[field.name] = torch.as_tensor(float(value), dtype=dtype, device=device)
    if not changes:
        return metric
    return dataclasses.replace(metric, **changes)
