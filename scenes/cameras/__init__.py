"""Cameras: turn pixel samples into primary rays (flat space) or beams (curved spacetimes).

The ``[camera]`` types of scene files are the projections (``_camera.py``: ``pinhole``,
``equirectangular``, ``thin_lens``); each builds the concrete camera of the scene's spacetime
below (not registered themselves)."""

from ._camera import CameraSettingError as CameraSettingError
from ._camera import CameraSpec as CameraSpec
from ._camera import EquirectangularSpec as EquirectangularSpec
from ._camera import PinholeSpec as PinholeSpec
from ._camera import ThinLensSpec as ThinLensSpec
from ._camera_frames import relative_speed as relative_speed
from ._equirectangular import FlatEquirectangularCamera as FlatEquirectangularCamera
from ._kerr_camera import KerrCamera as KerrCamera
from ._pinhole import PinholeCamera as PinholeCamera
from ._thin_lens import ThinLensCamera as ThinLensCamera
from ._wormhole_camera import WormholeCamera as WormholeCamera
