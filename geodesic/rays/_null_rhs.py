"""Right-hand sides of the null-geodesic flow and of its linearisation (the beam).

State layout, per ray (G = c = M = 1, signature -+++, the metric's chart):

* rays: ``y = (x_up, p_down)``, 8 components;
* beams: ``y = (x_up, p_down, dx_up[0], dp_down[0], dx_up[1], dp_down[1])``, 24 components.

Hamilton's equations for H = 1/2 g^{mu nu} p_mu p_nu (MTW 25.2; DNGR A.15) come from
``metric.hamiltonian_rhs`` (autodiff by default; a metric's closed form, e.g. Kerr's, or a
faster right-hand side such as a Carter/Mino form, is used simply by overriding that method).
The deviation vectors obey the linearised flow d(delta y)/dlambda = (D rhs)(y) delta y, taken
as a ``jax.linearize`` of the same right-hand side, so beam and ray can never disagree about the
metric (this is the geodesic-deviation equation in Hamiltonian form; cf. DNGR A.2, whose optical
scalars it replaces).

The functions take ``args`` with a ``metric`` attribute (a pytree: the metric's parameters are
traced, so changing the spin does not recompile).
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp

import metrics
from metrics import sincos
from metrics.kerr_mino import (
    AFFINE,
    MINO_SIZE,
    E,
    K,
    L,
    mino_hamiltonian,
    mino_position,
    mino_rhs,
    mino_rhs_with_tangents,
    mino_state_from_ray,
    ray_from_mino_state,
)

RAY_SIZE = 8


def _flow(metric, x_up, p_down):
    dx_up, dp_down = metric.hamiltonian_rhs(x_up, p_down)
    return jnp.asarray(dx_up, x_up.dtype), jnp.asarray(dp_down, x_up.dtype)


def ray_rhs(y, args):
    """d(x_up, p_down)/dlambda for states y (n, 8)."""
    dx_up, dp_down = _flow(args.metric, y[:, :4], y[:, 4:8])
    return jnp.concatenate([dx_up, dp_down], axis=-1)


def beam_rhs(y, args):
    """d y / dlambda for beam states y (n, 24): the ray and its two deviation vectors."""
    x_up, p_down = y[:, :4], y[:, 4:8]
    (dx_up, dp_down), linear = jax.linearize(lambda x, p: _flow(args.metric, x, p), x_up, p_down)
    deviations = jnp.reshape(y[:, 8:], (-1, 2, 8))
    # one vmapped copy of the tangent map for both deviations (smaller program, faster compile)
    ddx, ddp = jax.vmap(linear, in_axes=1, out_axes=1)(deviations[..., :4], deviations[..., 4:])
    tangent = jnp.reshape(jnp.concatenate([ddx, ddp], axis=-1), (-1, 16))
    return jnp.concatenate([dx_up, dp_down, tangent], axis=-1)


def hamiltonian_diagnostic(y, args):
    """H(x, p) of the central ray, (n,): 0 on an exact null geodesic."""
    return args.metric.hamiltonian(y[:, :4], y[:, 4:8])


def pack(x_up, p_down, dx_up=None, dp_down=None):
    """The integrator state from rays (n, 4) and optional deviations (n, 2, 4)."""
    parts = [x_up, p_down]
    if dx_up is not None:
        for k in range(2):
            parts += [dx_up[:, k], dp_down[:, k]]
    return jnp.concatenate(parts, axis=-1)


def unpack(y):
    """(x_up, p_down, dx_up, dp_down) from states (n, 8) or (n, 24); deviations None for rays."""
    x_up, p_down = y[..., :4], y[..., 4:8]
    if y.shape[-1] == RAY_SIZE:
        return x_up, p_down, None, None
    dx_up = jnp.stack([y[..., 8:12], y[..., 16:20]], axis=-2)
    dp_down = jnp.stack([y[..., 12:16], y[..., 20:24]], axis=-2)
    return x_up, p_down, dx_up, dp_down


# ------------------------------------------------------------------------------------ flows
# A flow is the state layout a ray is integrated in, with its right-hand sides and the maps
# to and from (x_up, p_down). Beam states are the ray state followed by two deviation
# vectors of the same layout: (ray, deviation 0, deviation 1), 3 * size components.


@dataclasses.dataclass(frozen=True)
class Flow:
    """How rays are integrated (static, hashable; one object per kind: compile-cache reuse).

    * ``name``; ``size``: components of a ray state.
    * ``ray_rhs``, ``beam_rhs``: (y, args) -> dy/dt for ray states (n, size) and beam states
      (n, 3 size); t is the affine parameter lambda or the flow's own time.
    * ``diagnostic``: (y, args) -> H (n,) of the central ray (0 on a null ray).
    * ``state_from_ray``: (metric, x_up, p_down) -> ray state (n, size).
    * ``ray_from_state``: (metric, y) -> (x_up, p_down) of ray states (n, size).
    * ``position``: (y, args) -> x_up (n, 4) of ray states (what stop surfaces read); None:
      the state's first four components are x_up.
    * ``affine_of_state``: (y, t) -> lambda at the end (t: the integrator's time).
    * ``max_step``: (y, args) -> cap on |h| that keeps |d lambda| <= step_fraction r.
    * ``error_weights``: weights of the ray components in the error norm (None: all 1).
    * ``affine_index``: component holding lambda when the flow's time is not lambda (the
      deviations are then moved along the ray to equal lambda before they are reported).
    * ``constant_indices``: components of a ray state whose derivative is identically zero
      (constants of motion; in a beam state their deviations are constant too): the
      integrator carries them without integrating them.
    """

    name: str
    size: int
    ray_rhs: Callable
    beam_rhs: Callable
    diagnostic: Callable
    state_from_ray: Callable
    ray_from_state: Callable
    affine_of_state: Callable
    max_step: Callable
    position: Callable | None = None
    error_weights: tuple | None = None
    affine_index: int | None = None
    constant_indices: tuple = ()

    def constant_components(self, with_beams: bool) -> tuple:
        """:attr:`constant_indices` in a ray state, or in a beam state (ray, deviation 0,
        deviation 1)."""
        copies = 3 if with_beams else 1
        return tuple(k * self.size + i for k in range(copies) for i in self.constant_indices)

    def beam_state(self, metric, x_up, p_down, dx_up, dp_down):
        """Beam state (n, 3 size): the ray's state and the deviations pushed through
        ``state_from_ray`` by jvp (exact linear map)."""
        parts = [self.state_from_ray(metric, x_up, p_down)]
        for k in range(2):
            parts.append(
                jax.jvp(
                    lambda x, p: self.state_from_ray(metric, x, p),
                    (x_up, p_down),
                    (dx_up[:, k], dp_down[:, k]),
                )[1]
            )
        return jnp.concatenate(parts, axis=-1)

    def unpack(self, metric, y):
        """(x_up, p_down, dx_up, dp_down) of ray (n, size) or beam (n, 3 size) states;
        deviations (n, 2, 4), None for ray states."""
        size = self.size
        ray = y[:, :size]
        x_up, p_down = self.ray_from_state(metric, ray)
        if y.shape[-1] == size:
            return x_up, p_down, None, None
        dx, dp = [], []
        flow_dir = None
        if self.affine_index is not None:
            # deviations at equal flow time -> at equal affine parameter: d y_lambda =
            # d y_tau - (d lambda / (d lambda / d tau)) dy/dtau (the neighbour is moved along
            # its ray to the central ray's lambda, as in Hamilton's equations)
            flow_dir = self.ray_rhs(ray, _MetricArgs(metric))
        for k in range(2):
            tangent = y[:, size * (k + 1) : size * (k + 2)]
            if flow_dir is not None:
                i = self.affine_index
                tangent = tangent - (tangent[:, i] / flow_dir[:, i])[:, None] * flow_dir
            _, (ddx, ddp) = jax.jvp(lambda s: self.ray_from_state(metric, s), (ray,), (tangent,))
            dx.append(ddx)
            dp.append(ddp)
        return x_up, p_down, jnp.stack(dx, axis=1), jnp.stack(dp, axis=1)


@dataclasses.dataclass(frozen=True)
class _MetricArgs:
    """The part of the traced args that a right-hand side reads."""

    metric: object


def _hamiltonian_state(metric, x_up, p_down):
    return pack(x_up, p_down)


def _hamiltonian_ray(metric, y):
    return y[:, :4], y[:, 4:8]


def _hamiltonian_max_step(y, args):
    return args.step_fraction * args.metric.radius(y[:, :4])


#: Hamilton's equations in the affine parameter (any metric): y = (x_up, p_down)
HAMILTONIAN_FLOW = Flow(
    name="hamiltonian",
    size=RAY_SIZE,
    ray_rhs=ray_rhs,
    beam_rhs=beam_rhs,
    diagnostic=hamiltonian_diagnostic,
    state_from_ray=_hamiltonian_state,
    ray_from_state=_hamiltonian_ray,
    affine_of_state=lambda y, t: t,
    max_step=_hamiltonian_max_step,
)


def _kerr_parameters(metric):
    """(M, a) of a Kerr or Schwarzschild metric (a = 0)."""
    return metric.mass, (metric.a if isinstance(metric, metrics.Kerr) else 0.0)


def _mino_ray_rhs(y, args):
    mass, a = _kerr_parameters(args.metric)
    return mino_rhs(y, mass, a)


def _mino_beam_rhs(y, args):
    # the written-out Jacobian of metrics.kerr_mino (1.5x cheaper than a jax.linearize jvp)
    mass, a = _kerr_parameters(args.metric)
    size = MINO_SIZE
    f, tangents = mino_rhs_with_tangents(
        y[:, :size], (y[:, size : 2 * size], y[:, 2 * size :]), mass, a
    )
    return jnp.concatenate([f] + tangents, axis=-1)


def _mino_diagnostic(y, args):
    mass, a = _kerr_parameters(args.metric)
    return mino_hamiltonian(y, mass, a)


def _mino_state(metric, x_up, p_down):
    mass, a = _kerr_parameters(metric)
    return mino_state_from_ray(x_up, p_down, mass, a)


def _mino_ray(metric, y):
    mass, a = _kerr_parameters(metric)
    return ray_from_mino_state(y, mass, a)


def _mino_position(y, args):
    mass, a = _kerr_parameters(args.metric)
    return mino_position(y, mass, a)


def _mino_max_step(y, args):
    # d lambda = Sigma d tau: |d tau| <= fraction r / Sigma = fraction u / (1 + a^2 cos^2 u^2)
    # keeps |d lambda| <= fraction r
    mass, a = _kerr_parameters(args.metric)
    u = jnp.abs(y[:, 1])
    return args.step_fraction * u / (1.0 + (a * sincos(y[:, 2])[1] * u) ** 2)


#: Carter's separated equations in Mino time and u = 1/r (Kerr and Schwarzschild in their
#: BL-type chart; :mod:`metrics.kerr_mino`). t and lambda are quadratures nothing feeds back
#: from, and E, L, K have no error: only u, theta, phi, u', theta' enter the error norm.
MINO_FLOW = Flow(
    name="mino",
    size=MINO_SIZE,
    ray_rhs=_mino_ray_rhs,
    beam_rhs=_mino_beam_rhs,
    diagnostic=_mino_diagnostic,
    state_from_ray=_mino_state,
    ray_from_state=_mino_ray,
    affine_of_state=lambda y, t: y[:, AFFINE],
    max_step=_mino_max_step,
    position=_mino_position,
    affine_index=AFFINE,
    constant_indices=(E, L, K),
    error_weights=(0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0),
)

#: metric classes (by chart) that have the Mino-time flow
_MINO_CHARTS = frozenset({"boyer_lindquist", "schwarzschild"})


def flow_for(metric, kind: str = "auto") -> Flow:
    """The flow ``kind`` ("hamiltonian", "mino" or "auto") for ``metric``: "auto" is the Mino
    form for Kerr (Boyer-Lindquist) and Schwarzschild, Hamilton's equations otherwise."""
    has_mino = (
        isinstance(metric, (metrics.Kerr, metrics.Schwarzschild)) and metric.chart in _MINO_CHARTS
    )
    if kind == "hamiltonian":
        return HAMILTONIAN_FLOW
    if kind == "mino":
        if not has_mino:
            raise ValueError(
                f"the Mino-time flow needs Kerr or Schwarzschild, got {type(metric).__name__}"
            )
        return MINO_FLOW
    if kind != "auto":
        raise ValueError(f"flow must be 'auto', 'hamiltonian' or 'mino', got {kind!r}")
    return MINO_FLOW if has_mino else HAMILTONIAN_FLOW
