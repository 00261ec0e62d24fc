"""Progress reporting, injected by the caller (diffrax's AbstractProgressMeter idea).

The library never prints: ``render`` reports finished work to a meter; the CLI passes a tqdm
meter, library users get ``NoProgress`` unless they pass their own.
"""

from __future__ import annotations

import abc


class AbstractProgressMeter(abc.ABC):
    @abc.abstractmethod
    def start(self, total: int, unit: str) -> None:
        """Work of ``total`` units (e.g. samples) is about to start."""

    @abc.abstractmethod
    def update(self, done: int) -> None:
        """``done`` more units are finished."""

    @abc.abstractmethod
    def close(self) -> None:
        """All work is finished (or was interrupted)."""


class NoProgress(AbstractProgressMeter):
    def start(self, total, unit):
        pass

    def update(self, done):
        pass

    def close(self):
        pass
