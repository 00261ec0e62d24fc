"""The CLI's progress meter: a tqdm bar on stderr with ETA and samples per second."""

from __future__ import annotations

import sys

from tqdm import tqdm

from geodesic import AbstractProgressMeter


class TqdmProgress(AbstractProgressMeter):
    def __init__(self, description: str = "render"):
        self._description = description
        self._bar = None

    def start(self, total, unit):
        self._bar = tqdm(
            total=total,
            unit=unit.rstrip("s"),
            unit_scale=True,
            file=sys.stderr,
            desc=self._description,
            dynamic_ncols=True,
            smoothing=0.1,
        )

    def update(self, done):
        if self._bar is not None:
            self._bar.update(done)

    def close(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None
