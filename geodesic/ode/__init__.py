"""The ODE engine: per-ray adaptive Runge-Kutta with dense output, stop events and the refill
scheduler. It knows states and right-hand sides, not spacetimes. Imports ``runtime`` only.

* :mod:`._step`: one step for every ray of a batch (the kernel, and its design notes);
* :mod:`._solve`: :func:`integrate`, one compiled loop over a batch;
* :mod:`._scheduler`: :func:`trace_batched`, N rays on a working batch refilled on the device;
* :mod:`._settings`: :class:`IntegratorSettings`, :class:`IntegrationResult`;
* :mod:`._events`, :mod:`._rk_tableaus`, :mod:`._status`: stop events, Butcher tableaus, ray
  status codes.
"""

from ._events import Event as Event
from ._scheduler import trace_batched as trace_batched
from ._settings import IntegrationResult as IntegrationResult
from ._settings import IntegratorSettings as IntegratorSettings
from ._solve import integrate as integrate
from ._status import Status as Status
