"""Spacetimes: metric components in named charts, horizons and observers.

Conventions: G = c = M = 1, signature (-, +, +, +), coordinates ``x_up = (t, x1, x2, x3)``,
covariant momenta ``p_down``. This package imports nothing else of ours.

Precision: the engine works in float64, but jax computes in float32 unless its float64 is on.
``import geodesic`` turns it on; using ``metrics`` alone, call :func:`enable_float64` first
(:func:`float64_enabled` tells), else the first metric evaluated on jax arrays emits a
:class:`PrecisionWarning`. numpy and torch inputs keep their own dtypes.
"""

# the seams the engine (geodesic) builds on: chart families, the array namespace of an input,
# the fast polar sin/cos, tetrads and the jvp that dispatches torch tensors
from ._array import SIN_FLOOR as SIN_FLOOR
from ._array import away_from_zero as away_from_zero
from ._array import namespace as array_namespace
from ._array import vector as vector
from ._autodiff import directional_derivative as directional_derivative
from ._base import CARTESIAN_CHARTS as CARTESIAN_CHARTS
from ._base import SPHERICAL_CHARTS as SPHERICAL_CHARTS
from ._base import AbstractMetric as AbstractMetric
from ._charts import boyer_lindquist_from_kerr_schild as boyer_lindquist_from_kerr_schild
from ._charts import carry_covector as carry_covector
from ._charts import cartesian_from_spherical as cartesian_from_spherical
from ._charts import cartesian_from_spherical_jacobian as cartesian_from_spherical_jacobian
from ._charts import kerr_schild_from_boyer_lindquist as kerr_schild_from_boyer_lindquist
from ._charts import (
    kerr_schild_from_boyer_lindquist_jacobian as kerr_schild_from_boyer_lindquist_jacobian,
)
from ._charts import kerr_schild_radius as kerr_schild_radius
from ._charts import pull_covector as pull_covector
from ._charts import push_vector as push_vector
from ._charts import spherical_from_cartesian as spherical_from_cartesian
from ._kerr import Kerr as Kerr
from ._kerr import KerrLapseShift as KerrLapseShift
from ._kerr import kerr_lapse_shift as kerr_lapse_shift
from ._kerr_orbits import CircularOrbit as CircularOrbit
from ._kerr_orbits import circular_orbit as circular_orbit
from ._kerr_orbits import horizon_radius as horizon_radius
from ._kerr_orbits import inner_horizon_radius as inner_horizon_radius
from ._kerr_orbits import isco_radius as isco_radius
from ._kerr_orbits import photon_orbit_radius as photon_orbit_radius
from ._kerr_orbits import radiative_efficiency as radiative_efficiency
from ._kerr_orbits import spherical_photon_orbit as spherical_photon_orbit
from ._kerr_schild import KerrSchild as KerrSchild
from ._minkowski import Minkowski as Minkowski
from ._minkowski import MinkowskiSpherical as MinkowskiSpherical
from ._precision import PrecisionWarning as PrecisionWarning
from ._precision import enable_float64 as enable_float64
from ._precision import float64_enabled as float64_enabled
from ._pytree import pytree_dataclass as pytree_dataclass
from ._pytree import static_field as static_field
from ._schwarzschild import Schwarzschild as Schwarzschild
from ._sincos import sincos as sincos
from ._tetrad import gram_schmidt_tetrad as gram_schmidt_tetrad
from ._wormhole import LENSING_WIDTH_PER_MASS as LENSING_WIDTH_PER_MASS
from ._wormhole import AbstractSphericalWormhole as AbstractSphericalWormhole
from ._wormhole import DnegWormhole as DnegWormhole
from ._wormhole import EllisWormhole as EllisWormhole
