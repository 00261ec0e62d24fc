"""The front: scene files, the registry of ``type`` names, presets, the CLI, and the concrete
content (cameras, shapes, BSDFs, emitters, skies)."""

import geodesic as _geodesic  # noqa: F401  (enables float64 in jax before anything else)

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
