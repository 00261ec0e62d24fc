"""Geodesic physics on top of ``ode``: the null flows (affine and Mino time, with the beam's
deviation vectors), beams from observers, stop surfaces, the sky map and beam ellipse, the
spherical (1-D) table of wormholes, and the backends (jax, torch).

Conventions: G = c = M = 1, signature (-, +, +, +), covariant momenta ``p_down``, traced backward
in the affine parameter.
"""

from ._backend import BACKEND_NAMES as BACKEND_NAMES
from ._backend import BackendUnavailableError as BackendUnavailableError
from ._backend import JaxBackend as JaxBackend
from ._backend import require_backend as require_backend
from ._backend import to_numpy as to_numpy
from ._backend import trace as trace
from ._beams import Beams as Beams
from ._beams import observer_beams as observer_beams
from ._null_rhs import Flow as Flow
from ._null_rhs import flow_for as flow_for
from ._sky_map import sky_angles as sky_angles
from ._spherical_table import trace_plane as trace_plane
from ._stops import DiskStop as DiskStop
from ._stops import LevelSet as LevelSet
from ._stops import Stops as Stops
from ._trace import RENDER_TRACE_SETTINGS as RENDER_TRACE_SETTINGS
from ._trace import GeodesicHits as GeodesicHits
from ._trace import TraceSettings as TraceSettings

_TORCH_NAMES = ("TorchBackend", "observer_beams_torch")


def __getattr__(name):
    # the torch backend imports torch: only when asked for
    if name in _TORCH_NAMES:
        from . import _backend_torch

        return getattr(_backend_torch, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
