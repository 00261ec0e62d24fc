"""Array-namespace helpers shared by the metric formulas (backend-neutral: array-API calls only).

Every metric formula is written against ``xp = namespace(x_up)`` so that the same code runs on
jax arrays and torch tensors (docs/backends.md, "One physics source").
"""

from __future__ import annotations

import array_api_compat

from ._precision import warn_if_float32

#: floor on |sin theta| in Boyer-Lindquist-type formulas: the chart is singular on the axis; this
#: keeps the formulas finite there (1/s^4 stays below 1e240) without changing any value for
#: |theta| > 1e-60 rad
SIN_FLOOR = 1e-60
#: floor on |Delta| and other denominators that vanish only on a singularity (its square and
#: cube stay representable, so derivatives stay finite too)
DENOMINATOR_FLOOR = 1e-100


def namespace(*arrays):
    """The array-API namespace of the inputs (jax.numpy for jax arrays and tracers); the first
    jax one while jax's float64 is off emits a ``metrics.PrecisionWarning``."""
    xp = array_api_compat.array_namespace(*arrays)
    warn_if_float32(xp)
    return xp


def away_from_zero(xp, value, floor):
    """``value`` with |value| raised to at least ``floor``, sign kept (0 counts as positive).

    Used on denominators that vanish only on a coordinate singularity, so the formulas give a
    large finite number there instead of inf or NaN.
    """
    return xp.where(value >= 0, xp.maximum(value, floor), xp.minimum(value, -floor))


def matrix(xp, rows):
    """Stack a 4x4 nested list of (*b,)-shaped arrays into one (*b, 4, 4) array."""
    return xp.stack([xp.stack(list(row), axis=-1) for row in rows], axis=-2)


def vector(xp, components):
    """Stack a list of (*b,)-shaped arrays into a (*b, n) array."""
    return xp.stack(list(components), axis=-1)


def mat_vec(m, v):
    """m^{mu nu} v_nu over the last axes: (*b, 4, 4) x (*b, 4) -> (*b, 4)."""
    return (m @ v[..., None])[..., 0]


def quadratic_form(m, u, v):
    """u_mu m^{mu nu} v_nu, shape (*b,)."""
    return (u[..., None, :] @ m @ v[..., :, None])[..., 0, 0]
