"""The torch backend of :func:`geodesic.trace`: null rays on torchdiffeq, per-ray stops, autograd.

Conventions as :mod:`geodesic.rays._trace`: G = c = M = 1, signature (-, +, +, +), the metric's
chart, future-directed ``p_down`` traced backward in the affine parameter lambda (``affine``
< 0 at the end); float64 tensors. The metric formulas are the same code as for jax (they run on
the array namespace; :func:`metrics.autodiff_torch.hamiltonian_rhs` supplies torch.func
derivatives where a metric has no closed form).

**Per-ray stops on a shared-step solver.** torchdiffeq steps the whole batch with one step
size, and its ``odeint_event`` bisects one event time for the whole state, whereas every ray
needs its own stop (docs/backends.md). The design here, in three passes:

1. *Advance with freezing masks* (no autograd). All rays run on one Sundman clock tau with
   d lambda / d tau = -s(x), s = sqrt(r^2 + 1) (1 - r_h / r) (Sundman 1912; so one tau-step
   is a fixed fraction of every ray's radius, like the jax backend's |h| <= 0.5 r cap, which
   becomes ``max_step`` in tau, and a ray falling in slows down like r - r_h instead of
   forcing tiny steps on the whole batch: see :func:`_sundman`). The state carries lambda
   as a 9th component. torchdiffeq's step
   callbacks watch each ray's level sets (horizon, escape sphere, disk, user level sets, the
   lambda budget) after every accepted step; a ray that crossed one is frozen: the RHS is
   multiplied by the ``active`` mask, evaluated on the ray's last good state, and left out
   of the error norm, so it no longer shrinks the shared step. The step-size controller's
   norm is the *max over active rays* of each ray's rms error, so every ray meets rtol/atol
   itself (torchdiffeq's default rms over the whole batch would let one ray's error hide
   among many: it can be sqrt(n) times the tolerance). A ray whose error stays non-finite
   for ``max_rejects_in_row`` rejections is frozen as FAILED; when no ray is active the
   callback ends the solve. A crossing of a level set with a ``where`` (the disk plane) is a
   stop only if ``where`` holds at the *located* crossing (pass 2), as in jax; the others
   go on from there in another round of passes 1 and 2.
2. *Locate each stop per ray* (no autograd). For the frozen rays, the crossing lies inside
   their last accepted step [tau_n, tau_n + dtau]: Newton's method on sigma in (0, dtau] with
   the bracket kept (bisection when Newton leaves it), where each iterate re-integrates the
   step from the ray's state at tau_n with the per-ray clock d y / d u = sigma_i G(y),
   u in [0, 1] (one batched odeint for all crossing rays), and dg/dsigma = grad g . G by jvp.
   So the stop is located to solver accuracy, not to the accuracy of a dense interpolant.
   The located state is then pushed (by ~1e-14 relative) onto the far side of its surface,
   as the jax integrator reports the bracket's far end: a ray restarted from a stop (the
   renderer continues the light transmitted through a disk from the crossing) does not
   meet the same surface again in its first step.
3. *Replay for gradients* (only when an input requires grad). From the initial state, each
   ray is integrated to its own stop with d y / d u = tau*_i G(y), u in [0, 1] (no events, no
   masks, a smooth problem), by ``odeint`` (autograd through the solver) or, with
   ``TorchBackend(adjoint=True)``, by ``odeint_adjoint`` (memory O(1) in the steps). The
   dependence of the stop itself on the parameters is added by one Newton correction
   y* = Y(1) - G(Y) g(Y) / (dg/du): its value is ~0, its derivative is the implicit-function
   term -G (grad g . dY/dtheta) / (grad g . G).

Cost, measured in ``benchmarks/bench_backends.py``: the shared step means every ray pays for
the hardest one in the batch until that one freezes (rays skimming the horizon or the photon
sphere set the step for all), and each step goes through Python; the jax backend steps every
ray with its own h in one compiled loop. Freezing by mask was chosen over regrouping by fate
(a restart per finished ray) and over ``odeint_event`` (one time for the whole batch).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import torch
import torchdiffeq

from metrics import CARTESIAN_CHARTS, SPHERICAL_CHARTS
from metrics.autodiff_torch import hamiltonian_rhs, to_torch

from ..ode._status import Status
from ._sky_map import (
    ellipse_from_jacobian,
    fold_poles,
    magnification_from_jacobian,
    sky_angles,
    sky_jacobian,
)

_METHODS = {"dopri5": "dopri5", "dop853": "dopri8", "dopri8": "dopri8"}
_T_END = 1e30  # the Sundman-clock span: the solve ends through the callbacks, not here
#: rounds of "crossed a level set outside its ``where`` (the disk plane beyond the annulus):
#: go on from the crossing"; a ray crossing the plane more often ends as the last round left it
_MAX_WHERE_RESTARTS = 16
#: a shared step below this fraction of the clock (|tau| + 1) counts as collapsed
_DT_COLLAPSE = 1e-11


class _float64_default:
    """Default torch dtype float64 inside (array-API rule: a Python scalar through
    ``xp.where(mask, -1.0, 1.0)`` takes the default float dtype, which is float32 in torch
    and would round the metric's constants, e.g. the wormhole's 2 / pi, to float32)."""

    def __enter__(self):
        self.saved = torch.get_default_dtype()
        torch.set_default_dtype(torch.float64)

    def __exit__(self, *exc):
        torch.set_default_dtype(self.saved)


class _AllStopped(Exception):
    """Raised by the step callback when no ray is active (ends the torchdiffeq solve)."""


@dataclasses.dataclass(frozen=True)
class TorchBackend:
    """Options of the torch backend (the numerics come from ``TraceSettings`` as for jax).

    * ``method``: torchdiffeq method; None maps the settings' ``"dopri5"`` to ``"dopri5"`` and
      ``"dop853"`` to ``"dopri8"``.
    * ``adjoint``: gradients through ``odeint_adjoint`` (memory-lean) instead of autograd
      through the solver steps.
    * ``newton_iterations``: cap on the per-ray stop location iterations.
    * ``max_rejects_in_row``: rejections in a row after which rays with a non-finite or
      too-large error are frozen as FAILED.
    """

    method: str | None = None
    adjoint: bool = False
    newton_iterations: int = 30
    max_rejects_in_row: int = 40

    name = "torch"


def as_tensor(value):
    """float64 tensor of ``value`` (jax/numpy arrays are copied; tensors are kept as they are,
    with their autograd graph)."""
    if isinstance(value, torch.Tensor):
        return value if value.dtype == torch.float64 else value.to(torch.float64)
    return torch.as_tensor(np.array(value, dtype=np.float64))  # a writable copy


# ------------------------------------------------------------------------------ the flow
def _sundman(metric, x_up):
    """d lambda / d tau = s(x) = sqrt(r^2 + 1) max(1 - r_h / r, 1e-4): a fixed fraction of
    the radius far out, and slowing like (r - r_h) near a horizon r_h, where p_r ~ 1/Delta
    blows up in Boyer-Lindquist-type charts: in tau the approach is then an exponential
    (p_r ~ e^{kappa tau}), which a fixed relative step follows, instead of a pole in lambda
    that would shrink the batch's shared step for every ray falling in."""
    r = metric.radius(x_up)
    horizon = torch.clamp(1.0 - metric.horizon_radius() / torch.clamp(r, min=1e-300), min=1e-4)
    return torch.sqrt(r**2 + 1.0) * horizon


def sundman_rhs(metric, y):
    """dy/dtau for states y (n, 9) = (x_up, p_down, lambda), or (n, 25) with two deviation
    vectors: the backward Hamiltonian flow times s(x) = sqrt(r^2 + 1) (d lambda/d tau = -s).

    With deviations, one ``torch.func.jvp`` on the batch stacked twice (2n rows, the two
    deviation vectors as tangents) gives the flow (its primal) and both linearised flows:
    each torch op costs ~the same for n or 2n rows here (Python dispatch dominates), so this
    is cheaper than a primal call and two jvps."""
    x_up, p_down = y[:, :4], y[:, 4:8]
    speed = -_sundman(metric, x_up)[:, None]
    if y.shape[1] <= 9:
        dx_up, dp_down = hamiltonian_rhs(metric, x_up, p_down)
        return speed * torch.cat([dx_up, dp_down, torch.ones_like(dx_up[:, :1])], dim=-1)
    n = y.shape[0]
    deviations = torch.cat([y[:, 9:17], y[:, 17:25]], dim=0)  # (2n, 8)
    primals = (torch.cat([x_up, x_up], dim=0), torch.cat([p_down, p_down], dim=0))
    tangents = (deviations[:, :4], deviations[:, 4:])
    # torch.func.jvp composes with an outer autograd (the replay pass of gradients) but runs
    # some ops' forward derivatives through Python decompositions; without an outer graph
    # the double-backward jvp of torch.autograd.functional is ~3x faster (measured)
    jvp = torch.func.jvp if torch.is_grad_enabled() else torch.autograd.functional.jvp
    (dx_up, dp_down), (d_dx, d_dp) = jvp(
        lambda x, p: hamiltonian_rhs(metric, x, p), primals, tangents
    )
    parts = [
        dx_up[:n],
        dp_down[:n],
        torch.ones_like(dx_up[:n, :1]),
        d_dx[:n],
        d_dp[:n],
        d_dx[n:],
        d_dp[n:],
    ]
    return speed * torch.cat(parts, dim=-1)


class _Flow(torch.nn.Module):
    """G(y), optionally times a per-ray clock factor; frozen rays (``active`` False) get 0,
    evaluated on their last good state so no garbage reaches the metric."""

    def __init__(self, metric, y0, scale=None):
        super().__init__()
        self.metric = metric
        self.active = torch.ones(y0.shape[0], dtype=torch.bool)
        self.y_safe = y0.detach().clone()
        self.scale = scale

    def forward(self, t, y):
        mask = self.active[:, None]
        g = sundman_rhs(self.metric, torch.where(mask, y, self.y_safe))
        if self.scale is not None:
            g = g * self.scale[:, None]
        return torch.where(mask, g, torch.zeros_like(g))


def _ray_norm(scaled_error, active=None):
    """Max over (active) rays of each ray's rms of the scaled error; non-finite counts as 1e10."""
    per_ray = torch.sqrt(torch.mean(scaled_error**2, dim=-1))
    per_ray = torch.where(torch.isfinite(per_ray), per_ray, torch.full_like(per_ray, 1e10))
    if active is not None:
        per_ray = torch.where(active, per_ray, torch.zeros_like(per_ray))
    return per_ray, per_ray.max() if per_ray.numel() else per_ray.sum()


# ------------------------------------------------------------------------------ the stops
@dataclasses.dataclass(frozen=True)
class _Level:
    fn: object  # y (n, d) -> (n,)
    direction: int
    status: int
    name: str
    where: object = None


def _levels(metric, stops, settings):
    out = []
    if stops.horizon:
        r_stop = metric.horizon_radius() * (1.0 + stops.horizon_epsilon)
        out.append(
            _Level(lambda y: metric.radius(y[:, :4]) - r_stop, -1, Status.HORIZON, "horizon")
        )
    out.append(_Level(lambda y: metric.radius(y[:, :4]) - stops.r_escape, 1, Status.SKY, "sky"))
    if stops.disk is not None:
        if not stops.disk.terminal:
            raise NotImplementedError(
                "torch backend: only terminal disks (counting crossings "
                "of a semi-transparent disk is jax-only)"
            )
        disk = stops.disk

        def plane(y):
            return y[:, 3] if metric.chart in CARTESIAN_CHARTS else torch.cos(y[:, 2])

        def in_disk(y):
            r = metric.radius(y[:, :4])
            return (r >= disk.r_inner) & (r <= disk.r_outer)

        out.append(_Level(plane, 0, Status.DISK, "disk", in_disk))
    for ls in stops.extra:
        if not ls.terminal:
            raise NotImplementedError("torch backend: only terminal level sets")
        out.append(
            _Level(
                lambda y, fn=ls.fn: fn(y[:, :4], y[:, 4:8], metric),
                ls.direction,
                ls.status,
                ls.name,
            )
        )
    budget = abs(settings.affine_max)
    # lambda falls from 0; reaching -affine_max ends the ray like the jax t_end_status
    out.append(
        _Level(lambda y: y[:, 8] + budget, -1, settings.integrator.t_end_status, "affine budget")
    )
    return out


def _level_values(levels, y):
    return torch.stack([lv.fn(y) for lv in levels], dim=-1)


def _crossed(levels, g_old, g_new, y_new):
    cols = []
    for j, lv in enumerate(levels):
        rising = (g_old[:, j] < 0) & (g_new[:, j] >= 0)
        falling = (g_old[:, j] > 0) & (g_new[:, j] <= 0)
        c = rising if lv.direction > 0 else falling if lv.direction < 0 else rising | falling
        cols.append(c)
    return torch.stack(cols, dim=-1)


class _Watcher(_Flow):
    """The flow of pass 1 plus torchdiffeq's step callbacks (module docstring, pass 1)."""

    def __init__(self, metric, y0, levels, settings, backend, events_g0, diag0):
        super().__init__(metric, y0)
        n = y0.shape[0]
        self.levels, self.settings, self.backend = levels, settings, backend
        self.g = events_g0
        self.pending = None
        self.rejects_in_row = 0
        self.ray_err = torch.zeros(n, dtype=y0.dtype)
        self.status = torch.full((n,), -1, dtype=torch.int64)
        self.event = torch.full((n,), -1, dtype=torch.int64)
        self.n_accepted = torch.zeros(n, dtype=torch.int64)
        self.n_rejected = torch.zeros(n, dtype=torch.int64)
        self.bracket_y = y0.clone()
        self.bracket_t = torch.zeros(n, dtype=y0.dtype)
        self.bracket_dt = torch.zeros(n, dtype=y0.dtype)
        self.g_start = events_g0.clone()
        self.t_end = torch.zeros(n, dtype=y0.dtype)
        self.diag_max = diag0

    def norm(self, scaled_error):
        if scaled_error.shape[-1] > 9 and self.settings.deviation_error_weight != 1.0:
            # TraceSettings.deviation_error_weight, as in jax: 0 chooses the steps for the
            # central ray alone (DNGR's choice) and the deviation vectors ride along
            weights = torch.ones(scaled_error.shape[-1], dtype=scaled_error.dtype)
            weights[9:] = self.settings.deviation_error_weight
            scaled_error = scaled_error * weights
        self.ray_err, value = _ray_norm(scaled_error, self.active)
        return value

    def _freeze(self, which, y, t, status):
        self.active = self.active & ~which
        self.y_safe = torch.where(which[:, None], y, self.y_safe)
        self.t_end = torch.where(which, t, self.t_end)
        self.status = torch.where(which, status, self.status)

    def _check(self, t_prev, y_prev, dt, t_new, y_new):
        g_new = _level_values(self.levels, y_new)
        cross = _crossed(self.levels, self.g, g_new, y_new) & self.active[:, None]
        hit = cross.any(dim=-1)
        if hit.any():
            # the earliest crossing by linear interpolation of g across the step
            frac = self.g / (self.g - g_new)
            frac = torch.where(cross & torch.isfinite(frac), frac, torch.full_like(frac, 2.0))
            j = torch.argmin(frac, dim=-1)
            codes = torch.tensor([int(lv.status) for lv in self.levels])
            self.event = torch.where(hit, j, self.event)
            self.bracket_y = torch.where(hit[:, None], y_prev, self.bracket_y)
            self.bracket_t = torch.where(hit, t_prev, self.bracket_t)
            self.bracket_dt = torch.where(hit, dt, self.bracket_dt)
            self.g_start = torch.where(hit[:, None], self.g, self.g_start)
            self._freeze(hit, y_new, t_new, codes[j])
        alive = self.active
        h = torch.abs(self.metric.hamiltonian(y_new[:, :4], y_new[:, 4:8]))
        h = torch.where(torch.isfinite(h), h, torch.full_like(h, math.inf))
        self.diag_max = torch.where(alive, torch.maximum(self.diag_max, h), self.diag_max)
        self.g = torch.where(alive[:, None], g_new, self.g)

    def callback_step(self, t0, y0, dt):
        if self.pending is not None:
            self._check(*self.pending, t0, y0)
            self.pending = None
        out_of_steps = self.active & (
            self.n_accepted + self.n_rejected >= self.settings.integrator.max_steps
        )
        if out_of_steps.any():
            self._freeze(out_of_steps, y0, t0, int(Status.MAX_STEPS))
        if float(dt) <= _DT_COLLAPSE * (abs(float(t0)) + 1.0):
            # the shared step has collapsed (torchdiffeq would stop the whole solve on
            # "underflow in dt" before max_rejects_in_row rejections): the rays whose error
            # failed the last attempt are frozen as FAILED, so the others' step can grow
            culprits = self.active & (self.ray_err > 1.0)
            if not culprits.any():
                culprits = self.active & (self.ray_err >= self.ray_err.max())
            self._freeze(culprits, y0, t0, int(Status.FAILED))
        if not self.active.any():
            raise _AllStopped

    def callback_accept_step(self, t0, y0, dt):
        self.pending = (t0, y0, dt)
        self.rejects_in_row = 0
        self.n_accepted += self.active.long()

    def callback_reject_step(self, t0, y0, dt):
        self.rejects_in_row += 1
        self.n_rejected += self.active.long()
        if self.rejects_in_row >= self.backend.max_rejects_in_row:
            culprits = self.active & (self.ray_err > 1.0)
            self._freeze(culprits, y0, t0, int(Status.FAILED))
            self.rejects_in_row = 0


# ------------------------------------------------------------------------------ the passes
def _solve(func, y0, rtol, atol, method, *, adjoint=False, adjoint_params=(), max_step=math.inf):
    """y at u = 1 of the per-ray-clock flow (no events), max-over-rays error norm."""
    # step_t lands a step on u = 1 exactly: the output is the step's end state, not the
    # solver's (lower-order) dense interpolant there
    t = torch.tensor([0.0, 1.0], dtype=torch.float64)
    options = dict(norm=lambda e: _ray_norm(e)[1], max_step=max_step, step_t=t[1:])
    if adjoint:
        return torchdiffeq.odeint_adjoint(
            func,
            y0,
            t,
            rtol=rtol,
            atol=atol,
            method=method,
            options=options,
            adjoint_params=tuple(adjoint_params),
            adjoint_options=dict(norm="seminorm"),
        )[-1]
    return torchdiffeq.odeint(func, y0, t, rtol=rtol, atol=atol, method=method, options=options)[-1]


def _event_rate(metric, levels, y, scale, j):
    """(g_j(y), d g_j / du) per ray along G(y) times ``scale``."""
    g_all, rate_all = torch.func.jvp(
        lambda z: _level_values(levels, z), (y,), (sundman_rhs(metric, y) * scale[:, None],)
    )
    take = j[:, None]
    return g_all.gather(1, take)[:, 0], rate_all.gather(1, take)[:, 0]


def _locate(metric, levels, watcher, rows, rtol, atol, method, iterations):
    """Pass 2: Newton with a kept bracket for sigma in (0, dtau] (module docstring)."""
    y_s = watcher.bracket_y[rows]
    span = watcher.bracket_dt[rows]
    j = watcher.event[rows]
    g_lo = watcher.g_start[rows].gather(1, j[:, None])[:, 0]
    lo, hi = torch.zeros_like(span), span.clone()
    sigma = 0.5 * span
    done = torch.zeros_like(span, dtype=torch.bool)
    ones = torch.ones_like(span)
    for _ in range(iterations):
        y = _solve(_Flow(metric, y_s, scale=sigma), y_s, rtol, atol, method)
        g, rate = _event_rate(metric, levels, y, ones, j)
        same = torch.sign(g) == torch.sign(g_lo)
        lo, hi = torch.where(same, sigma, lo), torch.where(same, hi, sigma)
        step = -g / rate
        proposal = sigma + step
        inside = torch.isfinite(proposal) & (proposal > lo) & (proposal < hi)
        proposal = torch.where(inside, proposal, 0.5 * (lo + hi))
        converged = (torch.abs(proposal - sigma) <= 1e-13 * span) | (g == 0)
        # a converged ray keeps its last Newton step as a linear correction (error O(step^2))
        y_fix = y + sundman_rhs(metric, y) * torch.where(inside, step, 0.0)[:, None]
        if _ == 0:
            y_out, sigma_out = y_fix, sigma + torch.where(inside, step, 0.0)
        newly = converged & ~done
        y_out = torch.where(newly[:, None], y_fix, y_out)
        sigma_out = torch.where(newly, sigma + torch.where(inside, step, 0.0), sigma_out)
        done = done | converged
        sigma = torch.where(done, sigma, proposal)
        if bool(done.all()):
            break
    unconverged = ~done  # keep the far end of the bracket (past the surface, as jax does)
    if unconverged.any():
        y_far = _solve(_Flow(metric, y_s, scale=hi), y_s, rtol, atol, method)
        y_out = torch.where(unconverged[:, None], y_far, y_out)
        sigma_out = torch.where(unconverged, hi, sigma_out)
    # report the stop on the far side of its surface, as the jax integrator does (the
    # bracket's far end): a ray restarted from it (the renderer's transmitted part past a
    # disk) must not cross the same surface again in its first step. Newton's root sits on
    # either side by rounding; a push of twice its remaining step (plus 1e-14 of the bracket)
    # along the flow moves the state by ~1e-14 relative
    for _ in range(4):
        g, rate = _event_rate(metric, levels, y_out, ones, j)
        near = (torch.sign(g) == torch.sign(g_lo)) & (g != 0)
        if not bool(near.any()):
            break
        ahead = -g / rate
        ahead = torch.where(
            torch.isfinite(ahead) & (ahead > 0), 2.0 * ahead, torch.zeros_like(ahead)
        )
        push = torch.where(near, ahead + 1e-14 * span, torch.zeros_like(span))
        y_out = y_out + sundman_rhs(metric, y_out) * push[:, None]
        sigma_out = sigma_out + push
    return y_out, watcher.bracket_t[rows] + sigma_out


def _params_requiring_grad(metric):
    return [
        getattr(metric, f.name)
        for f in dataclasses.fields(metric)
        if isinstance(getattr(metric, f.name), torch.Tensor)
        and getattr(metric, f.name).requires_grad
    ]


def _advance_and_locate(metric, y_start, levels, settings, backend, failed):
    """Passes 1 and 2 (module docstring) for states y_start (n, 9 or 25) under no_grad: the
    watcher (statuses, events, counts), the final states and their Sundman times. Rays
    marked ``failed`` start frozen as FAILED."""
    method = backend.method or _METHODS[settings.integrator.method]
    rtol, atol = settings.integrator.rtol, settings.integrator.atol
    fraction = settings.max_step_fraction
    h0 = torch.abs(metric.hamiltonian(y_start[:, :4], y_start[:, 4:8]))
    watcher = _Watcher(
        metric, y_start, levels, settings, backend, _level_values(levels, y_start), h0
    )
    watcher._freeze(failed, y_start, torch.zeros(()), int(Status.FAILED))
    t = torch.tensor([0.0, _T_END], dtype=torch.float64)
    options = dict(norm=watcher.norm, max_step=math.inf if fraction is None else fraction)
    try:
        if bool(watcher.active.any()):
            y_last = torchdiffeq.odeint(
                watcher, y_start, t, rtol=rtol, atol=atol, method=method, options=options
            )[-1]
            watcher._freeze(watcher.active, y_last, torch.tensor(_T_END), int(Status.MAX_STEPS))
    except _AllStopped:
        pass
    y_end, tau_end = watcher.y_safe.clone(), watcher.t_end.clone()
    rows = torch.nonzero(watcher.event >= 0)[:, 0]
    if len(rows):
        y_hit, tau_hit = _locate(
            metric, levels, watcher, rows, rtol, atol, method, backend.newton_iterations
        )
        y_end[rows], tau_end[rows] = y_hit, tau_hit
    return watcher, y_end, tau_end


def integrate_torch(metric, y0, stops, settings, backend: TorchBackend):
    """See :func:`_integrate_torch` (run with float64 as torch's default dtype)."""
    with _float64_default():
        return _integrate_torch(metric, y0, stops, settings, backend)


def _integrate_torch(metric, y0, stops, settings, backend: TorchBackend):
    """Trace states y0 (n, 8) or (n, 24) to their stops; returns a dict of per-ray tensors:
    ``y`` (n, 8 or 24: x_up, p_down[, deviations]), ``affine``, ``status``, ``event``,
    ``steps``, ``rejected``, ``constraint``. Differentiable in y0 and in the metric's tensor
    fields (pass 3) when any of them requires grad."""
    metric = to_torch(metric)
    method = backend.method or _METHODS[settings.integrator.method]
    rtol, atol = settings.integrator.rtol, settings.integrator.atol
    n = y0.shape[0]
    y0 = torch.cat([y0[:, :8], torch.zeros_like(y0[:, :1]), y0[:, 8:]], dim=-1)
    levels = _levels(metric, stops, settings)
    with torch.no_grad():
        y_start = y0.detach()
        finite = torch.isfinite(y_start).all(dim=-1)
        y_start = torch.where(finite[:, None], y_start, torch.zeros_like(y_start))
        watcher, y_end, tau_end = _advance_and_locate(
            metric, y_start, levels, settings, backend, ~finite
        )
        status, event = watcher.status.clone(), watcher.event.clone()
        n_accepted, n_rejected = watcher.n_accepted.clone(), watcher.n_rejected.clone()
        diag_max = watcher.diag_max.clone()
        # a level set's ``where`` (the disk's annulus) is judged at the located crossing, as
        # in jax; a crossing it rejects is no stop: those rays go on from there (the located
        # state is past the surface, so they do not meet it again at once)
        for _ in range(_MAX_WHERE_RESTARTS):
            rejected = torch.zeros(n, dtype=torch.bool)
            for j, lv in enumerate(levels):
                if lv.where is not None:
                    rejected = rejected | ((event == j) & ~lv.where(y_end))
            rows = torch.nonzero(rejected)[:, 0]
            if not len(rows):
                break
            again, y_again, tau_again = _advance_and_locate(
                metric,
                y_end[rows],
                levels,
                settings,
                backend,
                torch.zeros(len(rows), dtype=torch.bool),
            )
            y_end[rows], tau_end[rows] = y_again, tau_end[rows] + tau_again
            status[rows], event[rows] = again.status, again.event
            n_accepted[rows] += again.n_accepted
            n_rejected[rows] += again.n_rejected
            diag_max[rows] = torch.maximum(diag_max[rows], again.diag_max)
    params = _params_requiring_grad(metric)
    if torch.is_grad_enabled() and (y0.requires_grad or params):
        scale = tau_end.detach()
        y0 = torch.where(finite[:, None], y0, y_start)
        y1 = _solve(
            _Flow(metric, y0, scale=scale),
            y0,
            rtol,
            atol,
            method,
            adjoint=backend.adjoint,
            adjoint_params=params,
        )
        j = event.clamp(min=0)
        g, rate = _event_rate(metric, levels, y1, scale, j)
        has_event = event >= 0
        rate = torch.where(has_event, rate.detach(), torch.ones_like(rate))
        delta = torch.where(has_event, -g / rate, torch.zeros_like(g))
        y_end = y1 + (sundman_rhs(metric, y1) * scale[:, None]) * delta[:, None]
    diag = torch.abs(metric.hamiltonian(y_end[:, :4], y_end[:, 4:8])).detach()
    return dict(
        y=torch.cat([y_end[:, :8], y_end[:, 9:]], dim=-1),
        affine=y_end[:, 8],
        status=status,
        event=event,
        steps=n_accepted,
        rejected=n_rejected,
        constraint=torch.maximum(diag_max, diag),
        names=[lv.name for lv in levels],
    )


def trace_torch(metric, beams, stops, settings, backend: TorchBackend):
    """:func:`geodesic.trace` on torch (module docstring); returns
    :class:`geodesic.rays._trace.GeodesicHits` of float64/int64 tensors."""
    with _float64_default():
        return _trace_torch(metric, beams, stops, settings, backend)


def _trace_torch(metric, beams, stops, settings, backend):
    from ._trace import GeodesicHits

    x_up, p_down = as_tensor(beams.x_up), as_tensor(beams.p_down)
    dx_up, dp_down = as_tensor(beams.dx_up), as_tensor(beams.dp_down)
    with_beams = settings.beams
    if with_beams is None:
        with_beams = bool((dx_up != 0).any() or (dp_down != 0).any())
    parts = [x_up, p_down]
    if with_beams:
        parts += [dx_up[:, 0], dp_down[:, 0], dx_up[:, 1], dp_down[:, 1]]
    out = integrate_torch(metric, torch.cat(parts, dim=-1), stops, settings, backend)
    tmetric = to_torch(metric)
    y = out["y"]
    x_end, p_end = y[:, :4], y[:, 4:8]
    dx_end = dp_end = None
    if with_beams:
        dx_end = torch.stack([y[:, 8:12], y[:, 16:20]], dim=1)
        dp_end = torch.stack([y[:, 12:16], y[:, 20:24]], dim=1)
    if tmetric.chart in SPHERICAL_CHARTS:
        x_end, p_end, dx_end, dp_end = fold_poles(x_end, p_end, dx_end, dp_end)
    status = out["status"]
    sky = status == int(Status.SKY)
    theta, phi = sky_angles(tmetric, x_end, p_end)
    zero = torch.zeros_like(theta)
    fields = dict(sky_theta=torch.where(sky, theta, zero), sky_phi=torch.where(sky, phi, zero))
    if with_beams:
        jac = sky_jacobian(tmetric, x_end, p_end, dx_end, dp_end)
        s1, s2, angle = ellipse_from_jacobian(jac)
        mag = magnification_from_jacobian(jac)
        ok = sky & torch.isfinite(s1) & torch.isfinite(s2) & torch.isfinite(angle)
        radius = torch.broadcast_to(as_tensor(beams.pixel_radius), status.shape)
        fields.update(
            beam_major=torch.where(ok, s1 * radius, zero),
            beam_minor=torch.where(ok, s2 * radius, zero),
            beam_angle=torch.where(ok, angle, zero),
            magnification=torch.where(ok, mag, zero),
        )
    else:
        dx_end = dp_end = torch.zeros(x_end.shape[:1] + (2, 4), dtype=x_end.dtype)
        fields.update(beam_major=zero, beam_minor=zero, beam_angle=zero, magnification=zero)
    names = tuple(n for n in out["names"] if n != "affine budget")
    m = len(names)
    count = torch.zeros((len(status), m), dtype=torch.int64)
    event_affine = torch.full((len(status), m), math.nan, dtype=torch.float64)
    event_x = torch.full((len(status), m, 4), math.nan, dtype=torch.float64)
    event_p = torch.full((len(status), m, 4), math.nan, dtype=torch.float64)
    for j in range(m):
        rows = out["event"] == j
        count[rows, j] = 1
        event_affine[rows, j] = out["affine"].detach()[rows]
        event_x[rows, j], event_p[rows, j] = x_end.detach()[rows], p_end.detach()[rows]
    return GeodesicHits(
        x_up=x_end,
        p_down=p_end,
        status=status,
        affine=out["affine"],
        steps=out["steps"],
        rejected=out["rejected"],
        constraint=out["constraint"],
        dx_up=dx_end,
        dp_down=dp_end,
        event_count=count,
        event_affine=event_affine,
        event_x_up=event_x,
        event_p_down=event_p,
        event_names=names,
        **fields,
    )


def observer_beams_torch(metric, x_up, view_dir, tetrad=None):
    """:func:`geodesic.rays._beams.observer_beams` for rays (no deviations) on tensors: the photon
    an observer (``tetrad`` coords_from_tetrad, default the metric's ZAMO) at ``x_up`` (n, 4)
    sees arriving from the unit ``view_dir`` (n, 3, tetrad legs): p^a = (1, -view),
    p_mu = g_{mu nu} p^a e_a^nu (local energy 1). Differentiable in the metric's tensors."""
    with _float64_default():
        return _observer_beams_torch(metric, x_up, view_dir, tetrad)


def _observer_beams_torch(metric, x_up, view_dir, tetrad):
    from ._beams import Beams

    x_up, view_dir = as_tensor(x_up), as_tensor(view_dir)
    view_dir = view_dir / torch.linalg.norm(view_dir, dim=-1, keepdim=True)
    if tetrad is None:
        tetrad = metric.zamo_tetrad(x_up)
    p_tetrad = torch.cat([torch.ones_like(view_dir[:, :1]), -view_dir], dim=-1)
    p_up = torch.einsum("na,nam->nm", p_tetrad, tetrad)
    p_down = torch.einsum("nmk,nk->nm", metric.g_dd(x_up), p_up)
    zeros = torch.zeros(x_up.shape[:1] + (2, 4), dtype=torch.float64)
    return Beams(
        x_up=x_up,
        p_down=p_down,
        dx_up=zeros,
        dp_down=zeros,
        pixel_radius=torch.zeros(x_up.shape[:1], dtype=torch.float64),
    )
