"""Skies: the radiance arriving along rays that escape (``geodesic.AbstractSky``).

Importing this package registers the sky ``type`` names "constant", "image", "stars",
"catalog" and "grid" with the scene loader. Radiance is linear Rec.709 RGB (relative units).

Every sky also has ``incoming_beam(theta, phi, major, minor, angle, magnification)``: the
filtered mean radiance over a beam's footprint on the celestial sphere (the footprint
convention and filter are in ``_ewa``).
"""

from ._catalog import CatalogSky as CatalogSky
from ._catalog import ballesteros_temperature as ballesteros_temperature
from ._catalog import read_bsc5 as read_bsc5
from ._constant import ConstantSky as ConstantSky
from ._ewa import BEAM_FILTER_SIGMA as BEAM_FILTER_SIGMA
from ._ewa import beam_radiance as beam_radiance
from ._ewa import build_mip_pyramid as build_mip_pyramid
from ._ewa import ewa_lookup as ewa_lookup
from ._ewa import footprint_from_jacobian as footprint_from_jacobian
from ._grid import GridSky as GridSky
from ._image import ImageSky as ImageSky
from ._image import equirectangular_uv as equirectangular_uv
from ._image_io import load_environment_image as load_environment_image
from ._stars import StarSky as StarSky
from ._stars import star_beam_radiance as star_beam_radiance
