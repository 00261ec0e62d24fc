"""Emitters: light leaving surfaces (``geodesic.AbstractEmitter``).

Importing this package registers the emitter ``type`` names "area" and "blackbody" with the
scene loader.
"""

from ._area import AreaEmitter as AreaEmitter
from ._blackbody import BlackbodyEmitter as BlackbodyEmitter
