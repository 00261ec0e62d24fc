"""A checkerboard of two colours, box-filtered analytically (for tests and test scenes)."""

from __future__ import annotations

from typing import final

import jax
import jax.numpy as jnp

from metrics import pytree_dataclass
from scenes._registry import param

from ._base import AbstractTexture, texture_type
from ._filter import clean, gaussian_axes, grid_cell_half_widths, map_rows, quadrature

#: box half-widths (in squares) below which a box-filtered lookup is the point value
_MIN_HALF_WIDTH = 1e-7


def _sign(x):
    """+1 on squares [2k, 2k + 1), -1 on [2k + 1, 2k + 2): the 1-D square wave."""
    return 1.0 - 2.0 * jnp.mod(jnp.floor(x), 2.0)


def _wave_integral(x):
    """The integral of :func:`_sign` from 0 to x: the triangle wave 1 - |(x mod 2) - 1|."""
    return 1.0 - jnp.abs(jnp.mod(x, 2.0) - 1.0)


def _wrapped(x, period):
    """(point value, integral from 0) of the square wave on [0, period) repeated with
    ``period`` (the u direction: the pattern wraps at u = 1)."""

    def integral(t):
        return jnp.floor(t / period) * _wave_integral(period) + _wave_integral(jnp.mod(t, period))

    return _sign(jnp.mod(x, period)), integral


def _clamped(x, period):
    """(point value, integral from 0) of the square wave on [0, period] continued by its end
    values beyond it (the v direction: clamped at v = 0 and v = 1)."""
    last = _sign(jnp.ceil(period) - 1.0)  # the last square's sign

    def integral(t):
        return (
            _wave_integral(jnp.clip(t, 0.0, period))
            + jnp.minimum(t, 0.0)
            + last * jnp.maximum(t - period, 0.0)
        )

    value = jnp.where(x >= period, last, _sign(jnp.maximum(x, 0.0)))
    return value, integral


def _box(x, half_width, wave):
    """The mean of the wave over [x - h, x + h] (its point value where h is ~0)."""
    value, integral = wave
    wide = half_width > _MIN_HALF_WIDTH
    h = jnp.where(wide, half_width, 1.0)
    return jnp.where(wide, (integral(x + h) - integral(x - h)) / (2.0 * h), value)


@texture_type("checkerboard")
@pytree_dataclass
@final
class Checkerboard(AbstractTexture):
    """Squares of ``color0`` and ``color1``, ``frequency`` of them per unit of u and of v.

    | key | kind | default | meaning |
    |---|---|---|---|
    | ``color0`` | rgb | 0.8 | the square at uv (0, 0) and every other one |
    | ``color1`` | rgb | 0.2 | the squares between |
    | ``frequency`` | float > 0 | 8 | squares per unit uv (an integer: seamless at u = 1) |

    ```toml
    reflectance = { type = "checkerboard", color0 = [0.8, 0.8, 0.8], color1 = [0.1, 0.1, 0.1], frequency = 8 }
    ```

    In square units (x, y) = f (u, v) the point value is color0 where floor(x) + floor(y) is
    even, else color1; it wraps in u (period 1) and is clamped in v (the first and last rows
    of squares continue beyond v = 0 and v = 1). So c = m + d s(x) s(y) with m, d the half
    sum and half difference of the colours and s the square wave, whose box filter is exact:
    the mean of s over [x - h, x + h] is (S(x + h) - S(x - h)) / 2h, S the triangle wave.

    **Filtered lookups**: the beam filter's Gaussian over the footprint ellipse, by the image
    sky's quadrature grid (``_filter``), each point the exact box-filtered checker over its
    grid cell (so squares far smaller than the grid spacing average out instead of
    aliasing). A footprint covering many squares gives the mean colour (color0 + color1) / 2.
    """

    color0: object = param(
        (0.8, 0.8, 0.8),
        kind="rgb",
        doc="colour of the square at uv (0, 0) and of every other square",
        min=0.0,
    )
    color1: object = param((0.2, 0.2, 0.2), kind="rgb", doc="colour of the other squares", min=0.0)
    frequency: object = param(
        8.0,
        kind="float",
        doc="squares per unit of u and of v (an integer tiles seamlessly at u = 1)",
        min=0.0,
    )

    @classmethod
    def from_params(
        cls, color0=(0.8, 0.8, 0.8), color1=(0.2, 0.2, 0.2), frequency: float = 8.0
    ) -> Checkerboard:
        if not float(frequency) > 0.0:
            raise ValueError(f"frequency must be > 0, not {frequency}")
        return cls(
            color0=jnp.asarray(color0, dtype=jnp.float64),
            color1=jnp.asarray(color1, dtype=jnp.float64),
            frequency=float(frequency),
        )

    def value_range(self) -> tuple[float, float]:
        values = jnp.stack(
            [
                jnp.broadcast_to(jnp.asarray(c, dtype=jnp.float64), (3,))
                for c in (self.color0, self.color1)
            ]
        )
        return float(jnp.min(values)), float(jnp.max(values))

    def lookup(self, uv, duv):
        return _lookup(self.color0, self.color1, self.frequency, uv, duv)


@jax.jit
def _lookup(color0, color1, frequency, uv, duv):
    """:meth:`Checkerboard.lookup` (one compiled program per batch shape)."""
    uv, duv = clean(uv, duv)
    batch = uv.shape[:-1]
    uv, duv = uv.reshape(-1, 2), duv.reshape(-1, 2, 2)
    f = jnp.asarray(frequency, dtype=jnp.float64)
    c0 = jnp.broadcast_to(jnp.asarray(color0, dtype=jnp.float64), (3,))
    c1 = jnp.broadcast_to(jnp.asarray(color1, dtype=jnp.float64), (3,))
    mean, half_difference = 0.5 * (c0 + c1), 0.5 * (c0 - c1)

    def point(uv, duv):
        del duv
        return _wrapped(f * uv[:, 0], f)[0] * _clamped(f * uv[:, 1], f)[0]

    def filtered_rows(uv, duv):
        axes = gaussian_axes(duv, f, f)
        dx, dy, weights = quadrature(*axes)
        h_x, h_y = grid_cell_half_widths(*axes)
        xs, ys = (f * uv[:, 0])[:, None] + dx, (f * uv[:, 1])[:, None] + dy
        product = _box(xs, h_x[:, None], _wrapped(xs, f)) * _box(ys, h_y[:, None], _clamped(ys, f))
        return jnp.sum(product * weights[None, :], axis=-1)

    def filtered(uv, duv):
        return map_rows(filtered_rows, uv, duv)

    pattern = jax.lax.cond(jnp.any(duv != 0.0), filtered, point, uv, duv)
    pattern = jnp.clip(pattern, -1.0, 1.0)  # a mean of +-1 values (rounding)
    return (mean[None, :] + half_difference[None, :] * pattern[:, None]).reshape(batch + (3,))
