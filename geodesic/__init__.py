"""The engine: ray and beam transport, stop surfaces, ray status, the rendering-equation
estimator and the film. Imports ``metrics``, never ``scenes``.

Conventions: G = c = M = 1 in curved scenes, signature (-, +, +, +), covariant momenta.
"""

import metrics as _metrics

# the engine works in float64: turned on here, before any array is made (docs/architecture.md,
# "Precision"); metrics used alone asks for it with metrics.enable_float64()
_metrics.enable_float64()

from .ode import IntegratorSettings as IntegratorSettings
from .ode import Status as Status
from .rays import BACKEND_NAMES as BACKEND_NAMES
from .rays import RENDER_TRACE_SETTINGS as RENDER_TRACE_SETTINGS
from .rays import BackendUnavailableError as BackendUnavailableError
from .rays import Beams as Beams
from .rays import DiskStop as DiskStop
from .rays import Flow as Flow
from .rays import GeodesicHits as GeodesicHits
from .rays import JaxBackend as JaxBackend
from .rays import LevelSet as LevelSet
from .rays import Stops as Stops
from .rays import TraceSettings as TraceSettings
from .rays import flow_for as flow_for
from .rays import observer_beams as observer_beams
from .rays import require_backend as require_backend
from .rays import to_numpy as to_numpy
from .rays import trace as trace
from .rendering import AbstractBeamCamera as AbstractBeamCamera
from .rendering import AbstractBSDF as AbstractBSDF
from .rendering import AbstractCamera as AbstractCamera
from .rendering import AbstractDisk as AbstractDisk
from .rendering import AbstractEmitter as AbstractEmitter
from .rendering import AbstractProgressMeter as AbstractProgressMeter
from .rendering import AbstractShape as AbstractShape
from .rendering import AbstractSky as AbstractSky
from .rendering import AbstractTransport as AbstractTransport
from .rendering import BSDFSample as BSDFSample
from .rendering import Hits as Hits
from .rendering import Image as Image
from .rendering import NoProgress as NoProgress
from .rendering import RenderSettings as RenderSettings
from .rendering import Scene as Scene
from .rendering import SceneObject as SceneObject
from .rendering import StraightLines as StraightLines
from .rendering import SurfaceHit as SurfaceHit
from .rendering import read_exr as read_exr
from .rendering import render as render
from .rendering import write_exr as write_exr
from .rendering import write_png as write_png
