"""The rendering equation on top of ``rays``: the interfaces of scene content, the one
path-tracing estimator with its two drivers (straight lines, geodesics), next-event estimation,
the spectral path, the film (EXR) and the preview (PNG).
"""

from ._base import AbstractBeamCamera as AbstractBeamCamera
from ._base import AbstractBSDF as AbstractBSDF
from ._base import AbstractCamera as AbstractCamera
from ._base import AbstractDisk as AbstractDisk
from ._base import AbstractEmitter as AbstractEmitter
from ._base import AbstractShape as AbstractShape
from ._base import AbstractSky as AbstractSky
from ._base import BSDFSample as BSDFSample
from ._base import SceneObject as SceneObject
from ._base import SurfaceHit as SurfaceHit
from ._film import read_exr as read_exr
from ._film import write_exr as write_exr
from ._preview import srgb_to_linear as srgb_to_linear
from ._preview import write_png as write_png
from ._progress import AbstractProgressMeter as AbstractProgressMeter
from ._progress import NoProgress as NoProgress
from ._render import Image as Image
from ._render import make_transport as make_transport
from ._render import render as render
from ._render import version as version
from ._render_wormhole import MirroredSky as MirroredSky
from ._render_wormhole import spherical_table_for as spherical_table_for
from ._scene import RenderSettings as RenderSettings
from ._scene import Scene as Scene
from ._spectral import HERO_WAVELENGTHS as HERO_WAVELENGTHS
from ._spectral import LAMBDA_MAX as LAMBDA_MAX
from ._spectral import LAMBDA_MIN as LAMBDA_MIN
from ._spectral import AbstractSpectralScene as AbstractSpectralScene
from ._spectral import cmf_table as cmf_table
from ._spectral import xyz_to_rgb_matrix as xyz_to_rgb_matrix
from ._transport import AbstractTransport as AbstractTransport
from ._transport import Hits as Hits
from ._transport import StraightLines as StraightLines

# 3-vector helpers (batch in the leading axes, components last) for content plugins
from ._vec import cross as cross
from ._vec import dot as dot
from ._vec import normalize as normalize
from ._vec import orthonormal_basis as orthonormal_basis
from ._vec import to_local as to_local
from ._vec import to_world as to_world
