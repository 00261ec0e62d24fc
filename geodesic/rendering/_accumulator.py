"""Per-pixel sums of a render's samples: the mean, its variance, the count, the light per bounce.

Both drivers of the estimator (the flat path tracer's compiled batches and the curved path
loop) add their samples here, so every image carries the same statistics channels:
``variance.{R,G,B}`` (the estimated variance of each pixel's mean: the samples' unbiased
variance over their count; 0 with fewer than two samples) and ``samples`` (how many samples
the pixel got: fewer than spp in an interrupted render), for statistical tests and, later,
adaptive sampling.
"""

from __future__ import annotations

import numpy as np


class SampleAccumulator:
    """Sums over the samples of ``pixels`` pixels, with light per scattering count
    0..``max_depth`` (None: no bounce channels)."""

    def __init__(self, pixels: int, max_depth: int | None):
        self.sum = np.zeros((pixels, 3))
        self.sum_sq = np.zeros((pixels, 3))
        self.count = np.zeros(pixels)
        self.by_bounce = None if max_depth is None else np.zeros((pixels, max_depth + 1, 3))

    def add(self, pixels, radiance, by_bounce=None, *, unique: bool = False):
        """Add one sample (n, 3) for each entry of ``pixels`` (n,): repeats allowed, or
        ``unique`` pixels (then plain indexed sums: numpy's unbuffered ``add.at`` costs tens
        of ms per batch of 16384 rows, a tenth of a second per batch in all)."""
        if unique:
            self.sum[pixels] += radiance
            self.sum_sq[pixels] += radiance * radiance
            self.count[pixels] += 1.0
            if self.by_bounce is not None and by_bounce is not None:
                self.by_bounce[pixels] += by_bounce
            return
        np.add.at(self.sum, pixels, radiance)
        np.add.at(self.sum_sq, pixels, radiance * radiance)
        np.add.at(self.count, pixels, 1.0)
        if self.by_bounce is not None and by_bounce is not None:
            np.add.at(self.by_bounce, pixels, by_bounce)

    def _per_pixel(self):
        return np.maximum(self.count, 1.0)[:, None]

    def mean(self) -> np.ndarray:
        """(pixels, 3): each pixel's mean over the samples it got (0 where none)."""
        return self.sum / self._per_pixel()

    def statistics(self) -> dict[str, np.ndarray]:
        """``variance.{R,G,B}`` and ``samples``, each (pixels,)."""
        count = self.count[:, None]
        mean = self.mean()
        spread = np.maximum(self.sum_sq - count * mean * mean, 0.0)
        variance = np.where(
            count > 1, spread / np.maximum(count - 1, 1) / np.maximum(count, 1), 0.0
        )
        out = {f"variance.{c}": variance[:, k] for k, c in enumerate("RGB")}
        out["samples"] = self.count.copy()
        return out

    def bounce_channels(self) -> dict[str, np.ndarray]:
        """``bounce.k.{R,G,B}``: the light that scattered exactly k times, per pixel."""
        if self.by_bounce is None:
            return {}
        bounce = self.by_bounce / self._per_pixel()[:, :, None]
        return {
            f"bounce.{k}.{c}": bounce[:, k, j]
            for k in range(bounce.shape[1])
            for j, c in enumerate("RGB")
        }
