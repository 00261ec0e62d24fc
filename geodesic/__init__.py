"""The engine: ray and beam transport, stop surfaces, ray status, the rendering-equation
estimator and the film. Imports ``metrics``, never ``scenes``.

Conventions: G = c = M = 1 in curved scenes, signature (-, +, +, +), covariant momenta.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)

from ._base import AbstractBSDF as AbstractBSDF
from ._base import AbstractCamera as AbstractCamera
from ._base import AbstractEmitter as AbstractEmitter
from ._base import AbstractShape as AbstractShape
from ._base import AbstractSky as AbstractSky
from ._base import BSDFSample as BSDFSample
from ._base import SceneObject as SceneObject
from ._base import SurfaceHit as SurfaceHit
from ._scene import RenderSettings as RenderSettings
from ._scene import Scene as Scene
from ._status import Status as Status
from ._progress import AbstractProgressMeter as AbstractProgressMeter
from ._progress import NoProgress as NoProgress
from ._render import Image as Image
from ._render import render as render
from ._transport import AbstractTransport as AbstractTransport
from ._transport import Hits as Hits
from ._transport import StraightLines as StraightLines
from ._beams import Beams as Beams
from ._beams import observer_beams as observer_beams
from ._stops import DiskStop as DiskStop
from ._stops import LevelSet as LevelSet
from ._stops import Stops as Stops
from ._trace import GeodesicHits as GeodesicHits
from ._trace import TraceSettings as TraceSettings
from ._trace import trace as trace
from ._film import read_exr as read_exr
from ._film import write_exr as write_exr
from ._backend import JaxBackend as JaxBackend
from ._backend import BACKEND_NAMES as BACKEND_NAMES
from ._backend import BackendUnavailableError as BackendUnavailableError
from ._backend import require_backend as require_backend
from ._null_rhs import Flow as Flow
from ._null_rhs import flow_for as flow_for
from ._trace import RENDER_TRACE_SETTINGS as RENDER_TRACE_SETTINGS
