"""The engine: ray and beam transport, stop surfaces, ray status, the rendering-equation
estimator and the film. Imports ``metrics``, never ``scenes``.

Conventions: G = c = M = 1 in curved scenes, signature (-, +, +, +), covariant momenta.
"""

import metrics as _metrics

# the engine works in float64: turned on here, before any array is made (docs/architecture.md,
# "Precision"); metrics used alone asks for it with metrics.enable_float64()
_metrics.enable_float64()

from .render._base import AbstractBSDF as AbstractBSDF
from .render._base import AbstractCamera as AbstractCamera
from .render._base import AbstractEmitter as AbstractEmitter
from .render._base import AbstractShape as AbstractShape
from .render._base import AbstractSky as AbstractSky
from .render._base import BSDFSample as BSDFSample
from .render._base import SceneObject as SceneObject
from .render._base import SurfaceHit as SurfaceHit
from .render._scene import RenderSettings as RenderSettings
from .render._scene import Scene as Scene
from .ode._status import Status as Status
from .render._progress import AbstractProgressMeter as AbstractProgressMeter
from .render._progress import NoProgress as NoProgress
from .render._render import Image as Image
from .render._render import render as render
from .render._transport import AbstractTransport as AbstractTransport
from .render._transport import Hits as Hits
from .render._transport import StraightLines as StraightLines
from .rays._beams import Beams as Beams
from .rays._beams import observer_beams as observer_beams
from .rays._stops import DiskStop as DiskStop
from .rays._stops import LevelSet as LevelSet
from .rays._stops import Stops as Stops
from .rays._trace import GeodesicHits as GeodesicHits
from .rays._trace import TraceSettings as TraceSettings
from .rays._trace import trace as trace
from .render._film import read_exr as read_exr
from .render._film import write_exr as write_exr
from .rays._backend import JaxBackend as JaxBackend
from .rays._backend import BACKEND_NAMES as BACKEND_NAMES
from .rays._backend import BackendUnavailableError as BackendUnavailableError
from .rays._backend import require_backend as require_backend
from .rays._null_rhs import Flow as Flow
from .rays._null_rhs import flow_for as flow_for
from .rays._trace import RENDER_TRACE_SETTINGS as RENDER_TRACE_SETTINGS
