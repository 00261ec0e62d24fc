"""Per-ray status codes (the EXR ``status`` channel; docs/architecture.md, "EXR channels").

A ray that fails gets a status, never an exception and never a NaN in the image.
"""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    SKY = 0  #: escaped to the celestial sphere (the only one, or a wormhole's on the camera's side)
    FAR_SKY = 1  #: escaped to the far-side celestial sphere of a wormhole (through the throat)
    HORIZON = 2  #: fell into a horizon
    DISK = 3  #: hit an accretion disk
    SURFACE = 4  #: hit a scene surface
    MAX_STEPS = 8  #: the integrator ran out of steps
    FAILED = 9  #: non-finite state or step-size underflow

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    Status.SKY: "escaped to the sky",
    Status.FAR_SKY: "escaped to the far-side sky",
    Status.HORIZON: "fell into the horizon",
    Status.DISK: "hit the accretion disk",
    Status.SURFACE: "hit a surface",
    Status.MAX_STEPS: "ran out of integrator steps",
    Status.FAILED: "failed (non-finite state or step underflow)",
}
