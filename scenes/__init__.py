"""The front: scene files, the registry of ``type`` names, presets, the CLI, and the concrete
content (cameras, shapes, BSDFs, emitters, skies).

The names below load on first use (PEP 562), so ``beamtracer --help`` and ``beamtracer
presets`` start without jax; ``scenes.load`` and every plugin module import ``geodesic``,
which turns float64 on before any array is made (docs/architecture.md, "Precision").
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: public name -> the module that defines it
_HOMES = {
    "SceneError": "._errors",
    "dump_scene": "._loader",
    "load": "._loader",
    "load_plugins": "._plugins",
    "list_presets": "._presets",
    "presets_dir": "._presets",
    "KINDS": "._registry",
    "lookup": "._registry",
    "names": "._registry",
    "param": "._registry",
    "parameters": "._registry",
    "register": "._registry",
    "UnitError": "._units",
    "parse_quantity": "._units",
}

#: subpackages reachable as attributes of ``scenes`` without their own import
_SUBPACKAGES = (
    "bsdfs",
    "cameras",
    "cli",
    "disks",
    "emitters",
    "presets",
    "shapes",
    "skies",
    "textures",
)

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'scenes' has no attribute {name!r}")
    value = getattr(importlib.import_module(home, __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))


if TYPE_CHECKING:  # what type checkers and editors see
    from ._errors import SceneError as SceneError
    from ._loader import dump_scene as dump_scene
    from ._loader import load as load
    from ._plugins import load_plugins as load_plugins
    from ._presets import list_presets as list_presets
    from ._presets import presets_dir as presets_dir
    from ._registry import KINDS as KINDS
    from ._registry import lookup as lookup
    from ._registry import names as names
    from ._registry import param as param
    from ._registry import parameters as parameters
    from ._registry import register as register
    from ._units import UnitError as UnitError
    from ._units import parse_quantity as parse_quantity
