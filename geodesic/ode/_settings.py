"""Settings and results of the batched integrator (:mod:`geodesic.ode._solve`,
:mod:`geodesic.ode._scheduler`); the step kernel that reads them is :mod:`geodesic.ode._step`."""

from __future__ import annotations

import dataclasses
import math

from metrics import pytree_dataclass

from ._rk_tableaus import ButcherTableau, get_tableau
from ._status import Status

#: status of a ray that is still being integrated
RUNNING = -1


@dataclasses.dataclass(frozen=True)
class IntegratorSettings:
    """Numerical settings of :func:`integrate` and :func:`trace_batched` (static, hashable).

    * ``method``: ``"dopri5"`` (default) or ``"dop853"`` (8th order, for reference runs), or a
      :class:`ButcherTableau`.
    * ``rtol``, ``atol``: relative and absolute tolerances of the mixed error norm. Check a
      choice by halving both: the answer should change by much less than it needs to be right.
    * ``max_steps``: attempts (accepted + rejected) per ray before ``Status.MAX_STEPS``.
    * ``adaptive``: False gives fixed steps of size ``h0`` (convergence-order tests).
    * ``safety``, ``min_factor``, ``max_factor``, ``pi_beta``: step-size controller (see the
      module docstring); ``pi_beta=None`` takes the tableau's default.
    * ``max_step``: cap on |h| (in units of t); ``min_step``: |h| at or below which a ray fails.
    * ``max_rejects_in_row``: consecutive rejections after which a ray fails (step underflow).
    * ``event_tol``: tolerance of the event root search, as a fraction of the step (so the
      crossing time is located to ``event_tol |h|``); ``event_max_iter`` caps its iterations.
    * ``t_end_status``: status of a ray that reaches ``t_span_max`` without a terminal event.
    * ``error_weights``: None (every component counts alike) or one weight w_i >= 0 per state
      component: the error norm is then the weighted mean sqrt(sum w_i (e_i / s_i)^2 / sum w_i)
      (w_i = 0 leaves a component out: a quadrature nothing depends on, a constant, or a
      deviation vector that only needs the accuracy of the ray it rides on).
    * ``constant_components``: indices of state components whose derivative is identically
      zero (a flow's constants of motion, e.g. E, L and K of the Mino form): they are carried,
      not integrated (no stage arithmetic, no error norm; the right-hand side still sees
      them). Their values are then exactly those of the start, as they would be anyway; the
      results are bitwise those of integrating them (tested).
    """

    method: str | ButcherTableau = "dopri5"
    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 100_000
    adaptive: bool = True
    safety: float = 0.9
    min_factor: float = 0.2
    max_factor: float = 10.0
    pi_beta: float | None = None
    max_step: float = math.inf
    min_step: float = 0.0
    max_rejects_in_row: int = 40
    event_tol: float = 1e-12
    event_max_iter: int = 64
    t_end_status: int = int(Status.MAX_STEPS)
    error_weights: tuple | None = None
    constant_components: tuple = ()

    @property
    def tableau(self) -> ButcherTableau:
        return get_tableau(self.method)


@pytree_dataclass
class IntegrationResult:
    """Per-ray outcome of an integration (n rays, d components, m events).

    * ``y`` (n, d): final state (at the terminal crossing for event stops).
    * ``t`` (n,): final value of the independent variable (affine parameter).
    * ``h`` (n,): the step size the ray would have tried next.
    * ``status`` (n,) int: a ``Status`` code, an event's code, or ``RUNNING``.
    * ``event_index`` (n,) int: index of the terminal event that stopped the ray, or -1.
    * ``n_accepted``, ``n_rejected`` (n,) int: steps taken and steps rejected.
    * ``diag_max`` (n,): max |diagnostic(y)| over the initial and all accepted states (0 if no
      diagnostic was given; +inf if the diagnostic was ever non-finite).
    * ``event_count`` (n, m) int: crossings of each event (terminal ones: 0 or 1).
    * ``event_t`` (n, m), ``event_y`` (n, m, d): t and state at each event's first crossing
      (NaN where there was none).
    """

    y: object
    t: object
    h: object
    status: object
    event_index: object
    n_accepted: object
    n_rejected: object
    diag_max: object
    event_count: object
    event_t: object
    event_y: object
