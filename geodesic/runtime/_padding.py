"""Padding batches to a shared compiled shape (host side, numpy)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def pad_with_first_row(rows, size: int) -> np.ndarray:
    """``rows`` (n, ...) followed by copies of its first row up to ``size`` rows (n >= 1):
    padding that is a valid input, so it computes harmlessly where jax needs a fixed shape
    (callers drop those rows afterwards or give them nothing to do)."""
    rows = np.asarray(rows)
    return np.concatenate([rows, np.repeat(rows[:1], max(size - rows.shape[0], 0), axis=0)])


#: a shaped call is padded to a power of two of at least ``MIN_ROWS`` rows, and longer inputs
#: are cut into pieces of ``MAX_ROWS``: three compiled shapes (1024, 2048, 4096) serve every
#: batch size (jax compiles one program per shape, seconds each for the shading functions;
#: measured on the curved Cornell box: most of a small frame's first-render time went into
#: such compiles when every power of two up to 16384 occurred)
MIN_ROWS = 1 << 10
MAX_ROWS = 1 << 12


def padded_call(fn, *arrays):
    """``fn(*arrays)`` (numpy in, a pytree of arrays out) on arrays (n, ...) in pieces of at
    most ``MAX_ROWS`` rows, each padded by repeats of its row 0 to a power of two
    >= ``MIN_ROWS``; the outputs (numpy) are cut back to n rows. ``fn`` must treat rows
    independently."""
    n = int(np.shape(arrays[0])[0])
    pieces = []
    for start in range(0, max(n, 1), MAX_ROWS):
        part = [np.asarray(a)[start : start + MAX_ROWS] for a in arrays]
        rows = int(part[0].shape[0])
        size = max(MIN_ROWS, 1 << max(rows - 1, 0).bit_length())
        out = fn(*(jnp.asarray(pad_with_first_row(a, size)) for a in part))
        # cut on the host: slicing the jax array would compile one program per row count
        pieces.append(jax.tree_util.tree_map(lambda v, k=rows: np.array(np.asarray(v)[:k]), out))
    if len(pieces) == 1:
        return pieces[0]
    return jax.tree_util.tree_map(lambda *v: np.concatenate(v), *pieces)
