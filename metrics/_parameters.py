"""Metric parameters: field declarations the scene loader can read, and their load-time checks.

The field metadata uses the keys of ``scenes._registry.param`` (kind, doc, unit, min, max,
choices, static) without importing it (``metrics`` imports nothing else of ours), so a metric
class can be registered as a ``spacetime`` plugin as it is. The checks run on concrete Python
numbers, before any jit: inside jit/vmap/grad the fields are tracers and are not checked.
"""

from __future__ import annotations

import dataclasses
import math


def metric_param(default, *, doc, min=None, max=None):
    """A float metric parameter (a pytree leaf) with loader metadata."""
    metadata = {
        "kind": "float",
        "doc": doc,
        "unit": None,
        "min": min,
        "max": max,
        "choices": None,
        "static": False,
    }
    return dataclasses.field(default=default, metadata=metadata)


def check_mass(mass):
    """ValueError unless the mass M is a finite number > 0."""
    value = float(mass)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(
            f"mass M = {value:g} must be a finite number > 0 (it is the unit of length and time; "
            "use a Minkowski spacetime for flat space)"
        )


def check_spin(spin):
    """ValueError unless the dimensionless spin a/M is in [0, 1)."""
    value = float(spin)
    if not (math.isfinite(value) and 0.0 <= value < 1.0):
        raise ValueError(
            f"spin a/M = {value:g} is outside [0, 1): a/M >= 1 has no horizon (a naked "
            "singularity, which is not rendered), and a negative spin is the same hole with "
            "phi -> -phi (turn the camera instead)"
        )
