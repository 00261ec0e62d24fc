"""The two-point problem toward an area emitter: the null geodesic from a surface point x to a
point y on an emitting shape, and the class of connections next-event estimation samples.

Conventions: G = c = M = 1, signature (-, +, +, +), the metric's chart; shapes live in the
world frame of :func:`geodesic.rays._stops.world_position`; rays are traced backward from x (light
travels from y to x); directions at x are unit vectors ``w`` in the spatial legs of the
surface's rest-frame tetrad, launched as :func:`geodesic.rendering._surfaces.leave_surface` launches
a BSDF sample (:func:`geodesic.rendering._connect.launch_beams`).

**The class is the procedure.** Several geodesics may join x and y, and no rule on the path
alone names one of them for every metric and emitter shape (the disk's "first crossing of the
plane" has no analogue for a sphere). So the class is defined by a deterministic procedure
P(x, y) (:func:`connect_to_emitter`): from the world-frame straight line toward y (given up at
once when that line leaves x's surface on the other side than ``wo``), Newton on the launch
direction (:func:`geodesic.rendering._connect.newton`), each trial traced with the *scene's* stops,
a trial in the class when its ray's first stop is y's own shape; converged when that hit lies
within ``POSITION_TOLERANCE`` of y. A direction w belongs to the class when P(x, y(w)) ends at
w, y(w) the emitter point its ray meets (within ``CLASS_TOLERANCE``). Next-event estimation
produces only directions of the class (its converged ray meets the emitter at y, so
y(w*) = y), with the density of the change of variables y -> w*; the BSDF side re-runs P at
its own emitter hits to decide their class. The two MIS weights then sum to one on the class
and the BSDF weight is 1 off it: unbiased for every metric, with no claim about which
geodesic P finds (a Newton failure only shrinks the class; it is counted, not a bias). In
flat space P converges to the straight segment, the flat path tracer's NEE; occlusion is part
of P (a trial ray stopped by another shape is out of the class), so no visibility trace is
needed.

**Density.** The Newton beams carry deviation vectors per orthonormal launch angle (a, b) at
x; at the hit they are mapped to the world frame and slid along the ray onto the emitter's
tangent plane at y (dX_s = dX - (N . dX / N . K) K, K the world image of the tangent
k^mu = g^{mu nu} p_nu): J = d(t_1 . X, t_2 . X) / d(a, b) (:func:`tangent_plane_jacobian`),
|det J| the world area on the emitter per steradian at x. A point sampled with density p_A
per world area then has p(w) = p_A |det J| per solid angle: Kajiya's
cos(theta_y) / D_A^2 (D_A seen from x; Schneider, Ehlers & Falco 1992 ch. 3, Perlick 2004
sec. 4.4; the D_A seen from y differs by (1 + z)^2, Etherington 1933, and does not enter). In
flat space |det J| = D^2 / cos(theta_y).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..rays._stops import world_position
from ..runtime._padding import padded_call
from ._connect import Connection, newton, straight_line_to
from ._surfaces import _world_jacobian, leave_surface, observer_tetrad
from ._vec import dot, orthonormal_basis

#: converged: the hit lies within this fraction of the distance |y - x| of y (world frame).
#: The estimate then uses the light, BSDF and density at the hit y', which differ from
#: those at y by ~1e-8 relative; in the flat limit (bending 4 M / b < 1e-8) the straight
#: line meets it at the first trace, so next-event estimation costs one beam trace
POSITION_TOLERANCE = 1e-8
#: a BSDF-sampled direction is the class's when P(x, y(w)) ends within this angle (rad) of
#: it: the two agree to the trace's accuracy (~1e-8), distinct geodesics to one y differ by
#: far more
CLASS_TOLERANCE = 1e-6


@jax.jit
def tangent_plane_jacobian(metric, x_up, p_down, dx_up, y_normal):
    """At rays ending on an emitter: J (n, 2, 2) = d(t_1 . X, t_2 . X)_hit / d(a, b) from the
    deviation vectors ``dx_up`` (n, 2, 4), slid along the ray onto the plane through the hit
    normal to the world vector ``y_normal`` (n, 3) ((t_1, t_2) an orthonormal pair
    perpendicular to it, :func:`geodesic.rendering._vec.orthonormal_basis`), the hit's world
    position (n, 3), and (t_1, t_2) (n, 3) each. NaN where the ray runs in the plane."""
    normal = y_normal / jnp.linalg.norm(y_normal, axis=-1, keepdims=True)
    jacobian = _world_jacobian(metric, x_up)  # (n, 3, 4)
    k_up = jnp.einsum("nmk,nk->nm", metric.g_uu(x_up), p_down)
    k_world = jnp.einsum("nkm,nm->nk", jacobian, k_up)
    dx_world = jnp.einsum("nkm,nam->nak", jacobian, dx_up)  # (n, 2, 3)
    k_normal = dot(k_world, normal)
    safe = jnp.where(k_normal != 0, k_normal, 1.0)
    slide = jnp.einsum("nak,nk->na", dx_world, normal) / safe[:, None]
    dx_plane = dx_world - slide[:, :, None] * k_world[:, None, :]
    t_1, t_2 = orthonormal_basis(normal)
    jac = jnp.stack([jnp.einsum("nak,nk->na", dx_plane, t) for t in (t_1, t_2)], axis=1)
    jac = jnp.where((k_normal != 0)[:, None, None], jac, jnp.nan)
    return jac, world_position(metric, x_up), t_1, t_2


@jax.jit
def _start(metric, x_up, tetrad, normal, level, omega, y_world):
    """The straight-line guess (n, 3) toward ``y_world`` and the vertex's world position. The
    line is drawn from where the ray starts, off the surface (:func:`leave_surface`), in the
    frame there (the launch reads w in it): from x itself it would miss y by the offset,
    1e-7 of r, and Newton would need a second trace even in the flat limit."""
    w = straight_line_to(metric, x_up, tetrad, y_world)
    x_new, _ = leave_surface(metric, x_up, tetrad, normal, w, level, omega)
    w_new = straight_line_to(metric, x_new, observer_tetrad(metric, x_new, omega), y_world)
    return w_new, world_position(metric, x_up)


def connect_to_emitter(
    metric,
    x_up,
    tetrad,
    normal,
    side,
    level,
    omega,
    y_world,
    y_normal,
    status_y,
    stops,
    settings,
    backend,
) -> Connection:
    """P(x, y) of the module docstring for n (vertex, emitter point) pairs (numpy).

    The vertex: ``x_up`` (n, 4), rest-frame ``tetrad`` (n, 4, 4), tetrad-frame ``normal``
    and ``side`` (n, 3) (the normal turned to the side ``wo`` leaves from), ``level`` and
    ``omega`` (n,) (as :func:`geodesic.rendering._scatter.scatter` returns them). The emitter
    points: world ``y_world``, ``y_normal`` (n, 3) and ``status_y`` (n,) the trace status of their
    shape (``SHAPE_STATUS_BASE`` + object index). ``stops``: the scene's own. Returns a
    :class:`geodesic.rendering._connect.Connection` whose ``det`` is |det J| (world area per
    steradian at x) of the converged rows."""
    y_world = np.asarray(y_world, np.float64)
    y_normal = np.asarray(y_normal, np.float64)
    status_y = np.asarray(status_y)
    w, x_world = padded_call(
        lambda *a: _start(metric, *a), x_up, tetrad, normal, level, omega, y_world
    )
    reach = np.linalg.norm(y_world - x_world, axis=1)
    outward = np.flatnonzero(np.sum(w * side, axis=1) > 0.0)

    def evaluate(hits, a):
        rows = outward[a]
        jac, x_hit, t_1, t_2 = padded_call(
            lambda *v: tangent_plane_jacobian(metric, *v),
            hits.x_up,
            hits.p_down,
            hits.dx_up,
            y_normal[rows],
        )
        miss = x_hit - y_world[rows]
        res = np.stack([np.sum(miss * t_1, axis=1), np.sum(miss * t_2, axis=1)], axis=1)
        in_class = np.asarray(hits.status) == status_y[rows]
        done = np.linalg.norm(miss, axis=1) <= POSITION_TOLERANCE * reach[rows]
        return in_class, jac, res, done

    n = x_up.shape[0]
    out = Connection(
        converged=np.zeros(n, bool),
        w=w,
        x_up=np.zeros((n, 4)),
        p_down=np.zeros((n, 4)),
        jacobian=np.zeros((n, 2, 2)),
        det=np.zeros(n),
        iterations=np.zeros(n, np.int64),
    )
    if outward.size == 0:
        return out
    vertex = (x_up, tetrad, normal, level, omega)
    found = newton(
        metric,
        *(np.asarray(a)[outward] for a in vertex),
        w[outward],
        stops,
        settings,
        backend,
        evaluate,
    )
    for name in ("converged", "w", "x_up", "p_down", "jacobian", "det", "iterations"):
        getattr(out, name)[outward] = getattr(found, name)
    return out
