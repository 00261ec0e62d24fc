"""The ``[spacetime]`` types of scene files: the metrics of ``metrics`` registered as plugins.

The metric classes declare their parameters with the loader's metadata keys
(``metrics._parameters``), so they register as they are; ``from_params`` runs their
load-time checks (mass > 0, spin a/M in [0, 1): a naked singularity is never rendered by
accident). Masses are the unit of length: leave ``mass`` at 1 unless a scene needs otherwise.

```toml
[spacetime]
type = "kerr"
spin = 0.6
```

The wormholes (``metrics._wormhole``; G = c = 1, every length in the same unit as the throat
radius, normally rho = 1) are read through small parameter tables whose ``from_params`` builds
the metric, so the file says ``length`` (a, the cylinder's half-length) and either
``lensing_mass`` (M) or ``lensing_width`` (W = 1.42953 M, JVFT15 Eq. 7):

```toml
[spacetime]
type = "dneg_wormhole"   # Interstellar's wormhole (JVFT15 Eqs. 5a-c)
throat_radius = 1.0      # rho
length = 0.005           # a: the cylinder is 2a long
lensing_width = 0.05     # W; or lensing_mass = 0.0349766 (not both)

[spacetime]
type = "ellis_wormhole"  # r^2 = rho^2 + max(|l| - a, 0)^2
throat_radius = 1.0
length = 0.0             # optional cylinder half-length (default 0: Ellis-Bronnikov)
```
"""

from __future__ import annotations

import dataclasses

import metrics

from ._registry import param, register

register("spacetime", "minkowski")(metrics.Minkowski)
register("spacetime", "schwarzschild")(metrics.Schwarzschild)
register("spacetime", "kerr")(metrics.Kerr)

#: Interstellar's final wormhole, a = 0.005 rho, W = 0.05 rho (docs/theory/wormholes.md)
_FILM_LENGTH, _FILM_WIDTH = 0.005, 0.05


@register("spacetime", "dneg_wormhole")
@dataclasses.dataclass(frozen=True)
class DnegWormholeParameters:
    """The ``dneg_wormhole`` table: builds :class:`metrics.DnegWormhole` (JVFT15 Eqs. 5a-c).

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | throat_radius | float > 0 | 1 | rho, the unit of length of the scene |
    | length | float >= 0 | 0.005 | a, the half-length of the cylindrical interior |
    | lensing_mass | float >= 0 | (from W) | M (0: the thin-shell limit) |
    | lensing_width | float >= 0 | 0.05 | W = 1.42953 M; give M or W, not both |
    """

    throat_radius: float = param(1.0, kind="float", doc="throat radius rho", min=0.0)
    length: float = param(
        _FILM_LENGTH, kind="float", doc="a, the half-length of the cylindrical interior", min=0.0
    )
    lensing_mass: float = param(None, kind="float", doc="lensing mass M (or give W)", min=0.0)
    lensing_width: float = param(
        None, kind="float", doc="lensing width W = 1.42953 M (default 0.05)", min=0.0
    )

    @classmethod
    def from_params(
        cls, throat_radius=1.0, length=_FILM_LENGTH, lensing_mass=None, lensing_width=None
    ):
        if lensing_mass is not None and lensing_width is not None:
            raise ValueError("give lensing_mass or lensing_width, not both")
        if lensing_mass is not None:
            return metrics.DnegWormhole.create(throat_radius, length, lensing_mass)
        width = _FILM_WIDTH if lensing_width is None else lensing_width
        return metrics.DnegWormhole.from_lensing_width(throat_radius, length, width)


@register("spacetime", "ellis_wormhole")
@dataclasses.dataclass(frozen=True)
class EllisWormholeParameters:
    """The ``ellis_wormhole`` table: builds :class:`metrics.EllisWormhole`.

    | parameter | kind | default | meaning |
    |---|---|---|---|
    | throat_radius | float > 0 | 1 | rho, the unit of length of the scene |
    | length | float >= 0 | 0 | a, the half-length of an optional flat cylinder |
    """

    throat_radius: float = param(1.0, kind="float", doc="throat radius rho", min=0.0)
    length: float = param(0.0, kind="float", doc="a, half-length of an optional cylinder", min=0.0)

    @classmethod
    def from_params(cls, throat_radius=1.0, length=0.0):
        return metrics.EllisWormhole.create(throat_radius, length)
