"""Backend selection for :func:`geodesic.trace`: ``backend="jax"`` (default) or ``"torch"``.

Conventions as :mod:`geodesic.rays._trace` (G = c = M = 1, signature -+++, the metric's chart,
backward tracing in the affine parameter). Both backends take the same metric, beams, stops
and :class:`geodesic.rays._trace.TraceSettings` and return
:class:`geodesic.rays._trace.GeodesicHits` (jax arrays, or torch tensors for torch), held to the
same answers by ``tests/unit/test_backends.py`` (docs/backends.md). The sky map and beam
ellipse are one source for both (:mod:`geodesic.rays._sky_map`, on the array namespace), and beams
near the polar axis of a spherical-type chart are traced as five offset rays on both
(:mod:`geodesic.rays._axis_beams`). The
curved renderers trace with ``scene.settings.backend``; the flat path tracer integrates no ODE
(straight lines), so there the choice changes nothing (docs/backends.md).

Differentiation with respect to metric parameters (spin, ...) or the initial state:

* jax: ``JaxBackend(differentiable=True)`` traces in one compiled loop (no host-side refill
  between chunks), so ``jax.jvp`` / ``jax.jacfwd`` go through it (forward mode: the loop is a
  ``lax.while_loop``, which reverse mode cannot differentiate; one spin is one tangent).
* torch: any tensor field of the metric or of the beams with ``requires_grad`` gets gradients
  by ``torch.autograd`` (``TorchBackend(adjoint=True)``: through ``odeint_adjoint``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from ._stops import Stops
from ._trace import GeodesicHits, TraceSettings


@dataclasses.dataclass(frozen=True)
class JaxBackend:
    """The jax backend. ``differentiable=True``: one compiled loop that forward-mode autodiff
    goes through (slower for large batches: no refill); False:
    :func:`geodesic.rays._trace.trace_jax`."""

    differentiable: bool = False

    name = "jax"


#: the backends ``render.backend`` / ``--backend`` / :func:`trace` accept by name
BACKEND_NAMES = ("jax", "torch")


class BackendUnavailableError(ValueError):
    """The chosen backend's packages are not installed (bad input, not an internal error:
    the CLI exits with code 2 and this message)."""


def require_backend(name: str) -> None:
    """Raise :class:`BackendUnavailableError` (naming the pip command) when backend ``name``
    cannot be imported; ValueError for an unknown name."""
    if name not in BACKEND_NAMES:
        raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKEND_NAMES)}")
    if name == "torch":
        try:
            import torch  # noqa: F401
            import torchdiffeq  # noqa: F401
        except ImportError as error:
            raise BackendUnavailableError(
                f"backend \"torch\" needs PyTorch and torchdiffeq, which are not installed "
                f"({error}): pip install torch torchdiffeq"
            ) from error


def resolve_backend(backend):
    """A backend object from ``"jax"``, ``"torch"`` or a backend object (ValueError else;
    :class:`BackendUnavailableError` when torch is asked for but not installed)."""
    if isinstance(backend, str):
        require_backend(backend)
        if backend == "jax":
            return JaxBackend()
        from ._backend_torch import TorchBackend

        return TorchBackend()
    if getattr(backend, "name", None) in ("jax", "torch"):
        return backend
    raise ValueError(f"not a backend: {backend!r}")


def trace(
    metric,
    beams,
    stops: Stops = Stops(),
    settings: TraceSettings = TraceSettings(),
    *,
    backend="jax",
    progress=None,
) -> GeodesicHits:
    """:func:`geodesic.rays._trace.trace_jax` on the chosen backend (``"jax"``, ``"torch"``, a
    :class:`JaxBackend` or a :class:`geodesic.rays._backend_torch.TorchBackend`).

    ``progress`` is honoured by the jax refill driver only."""
    backend = resolve_backend(backend)
    if backend.name == "torch":
        import torch

        from ._backend_torch import trace_torch
        from ._trace import trace_axis_and_refine

        # the axis treatment and the refinement are numpy: their hits carry no autograd
        # history, so differentiate rays, not beams, through the axis, and unrefined
        return trace_axis_and_refine(
            metric,
            beams,
            settings,
            torch.as_tensor,
            None,
            lambda part, part_settings, _progress: to_numpy(
                trace_torch(metric, part, stops, part_settings, backend)
            ),
            lambda _with_beams: trace_torch(metric, beams, stops, settings, backend),
            lambda part, part_settings: to_numpy(
                trace(metric, part, stops, part_settings, backend=backend)
            ),
        )
    if backend.differentiable:
        if settings.refine_footprint is not None:
            raise ValueError(
                "TraceSettings.refine_footprint: the differentiable jax trace "
                "has no second pass (its hits would lose their gradients)"
            )
        return _trace_jax_differentiable(metric, beams, stops, settings)
    from ._trace import trace_jax

    return trace_jax(metric, beams, stops, settings, progress=progress)


def _max_step_jax(y, args):
    return args.step_fraction * args.metric.radius(y[:, :4])


def _trace_jax_differentiable(metric, beams, stops, settings):
    """The jax trace of Hamilton's equations through :func:`geodesic.ode._solve.integrate`
    (one compiled loop, traceable end to end), finished as
    :func:`geodesic.rays._trace.trace_jax`."""
    from metrics import SPHERICAL_CHARTS

    from ..ode import integrate
    from ..ode._status import Status
    from ._null_rhs import beam_rhs, hamiltonian_diagnostic, pack, ray_rhs
    from ._sky_map import (
        ellipse_from_jacobian,
        fold_poles,
        magnification_from_jacobian,
        sky_angles,
        sky_jacobian,
    )
    from ._stops import build_events, trace_args

    x_up = jnp.asarray(beams.x_up, jnp.float64)
    p_down = jnp.asarray(beams.p_down, jnp.float64)
    with_beams = settings.beams
    if with_beams is None:
        with_beams = bool(
            np.any(np.asarray(beams.dp_down) != 0) or np.any(np.asarray(beams.dx_up) != 0)
        )
    deviations = (
        (jnp.asarray(beams.dx_up, jnp.float64), jnp.asarray(beams.dp_down, jnp.float64))
        if with_beams
        else ()
    )
    y0 = pack(x_up, p_down, *deviations)
    events = build_events(stops)
    fraction = settings.max_step_fraction
    args = trace_args(metric, stops, step_fraction=0.0 if fraction is None else fraction)
    res = integrate(
        beam_rhs if with_beams else ray_rhs,
        y0,
        -abs(settings.affine_max),
        settings.integrator,
        events=events,
        args=args,
        diagnostic=hamiltonian_diagnostic,
        max_step_fn=None if fraction is None else _max_step_jax,
    )
    x_end, p_end = res.y[:, :4], res.y[:, 4:8]
    n = x_end.shape[0]
    dx_end = dp_end = jnp.zeros((n, 2, 4))
    if with_beams:
        dx_end = jnp.stack([res.y[:, 8:12], res.y[:, 16:20]], axis=1)
        dp_end = jnp.stack([res.y[:, 12:16], res.y[:, 20:24]], axis=1)
    if metric.chart in SPHERICAL_CHARTS:
        x_end, p_end, dx_end, dp_end = fold_poles(x_end, p_end, dx_end, dp_end)
    sky = res.status == int(Status.SKY)
    theta, phi = sky_angles(metric, x_end, p_end)
    zero = jnp.zeros_like(theta)
    beam = dict(beam_major=zero, beam_minor=zero, beam_angle=zero, magnification=zero)
    if with_beams:
        jac = sky_jacobian(metric, x_end, p_end, dx_end, dp_end)
        s1, s2, angle = ellipse_from_jacobian(jac)
        ok = sky & jnp.isfinite(s1) & jnp.isfinite(s2) & jnp.isfinite(angle)
        radius = jnp.broadcast_to(jnp.asarray(beams.pixel_radius, jnp.float64), (n,))
        beam = dict(
            beam_major=jnp.where(ok, s1 * radius, zero),
            beam_minor=jnp.where(ok, s2 * radius, zero),
            beam_angle=jnp.where(ok, angle, zero),
            magnification=jnp.where(ok, magnification_from_jacobian(jac), zero),
        )
    return GeodesicHits(
        x_up=x_end,
        p_down=p_end,
        status=res.status,
        affine=res.t,
        steps=res.n_accepted,
        rejected=res.n_rejected,
        constraint=res.diag_max,
        dx_up=dx_end,
        dp_down=dp_end,
        sky_theta=jnp.where(sky, theta, zero),
        sky_phi=jnp.where(sky, phi, zero),
        event_count=res.event_count,
        event_affine=res.event_t,
        event_x_up=res.event_y[..., :4],
        event_p_down=res.event_y[..., 4:8],
        event_names=tuple(ev.name for ev in events),
        **beam,
    )


def to_numpy(hits: GeodesicHits) -> GeodesicHits:
    """The same hits with numpy arrays (from jax arrays or torch tensors, detached)."""

    def conv(value):
        if hasattr(value, "detach"):
            return value.detach().cpu().numpy()
        return np.asarray(value)

    return jax.tree_util.tree_map(conv, hits)
