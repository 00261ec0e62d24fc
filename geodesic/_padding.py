"""Padding batches to a shared compiled shape (host side, numpy)."""

from __future__ import annotations

import numpy as np


def pad_with_first_row(rows, size: int) -> np.ndarray:
    """``rows`` (n, ...) followed by copies of its first row up to ``size`` rows (n >= 1):
    padding that is a valid input, so it computes harmlessly where jax needs a fixed shape
    (callers drop those rows afterwards or give them nothing to do)."""
    rows = np.asarray(rows)
    return np.concatenate([rows, np.repeat(rows[:1], max(size - rows.shape[0], 0), axis=0)])
