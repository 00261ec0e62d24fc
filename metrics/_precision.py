"""Precision: the engine computes in float64, jax's default is float32.

jax makes float32 arrays unless its process-wide option ``jax_enable_x64`` is on. ``import
geodesic`` turns it on (it calls :func:`enable_float64`); ``import metrics`` alone does not,
so a metric evaluated on jax arrays then computes in float32, and the first such evaluation in
the process emits a :class:`PrecisionWarning`. numpy and torch inputs keep their own dtypes and
never warn. The check runs where a formula asks for its array namespace
(:func:`metrics._array.namespace`), i.e. once per call or per jit trace, not per element.
"""

from __future__ import annotations

import warnings

import array_api_compat
import jax


class PrecisionWarning(UserWarning):
    """A metric computed with jax arrays in float32 because jax's float64 is off."""


def enable_float64() -> None:
    """Turn on jax's float64 (``jax_enable_x64``) for the whole process. Call it before making
    any jax array: arrays made earlier stay float32."""
    jax.config.update("jax_enable_x64", True)


def float64_enabled() -> bool:
    """Whether jax makes float64 arrays (``jax_enable_x64`` is on)."""
    return bool(jax.config.read("jax_enable_x64"))


_warned = False


def warn_if_float32(xp) -> None:
    """Emit one :class:`PrecisionWarning` per process when ``xp`` is jax's namespace and
    float64 is off. Cheap: a flag test once warned, else a namespace test and a config read."""
    global _warned
    if _warned or not array_api_compat.is_jax_namespace(xp) or float64_enabled():
        return
    _warned = True
    warnings.warn(
        "metrics is computing with jax arrays in float32 because jax's float64 is "
        "off; call metrics.enable_float64() (import geodesic does) before making "
        "arrays",
        PrecisionWarning,
        stacklevel=4,
    )
