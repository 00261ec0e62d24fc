"""The two-point problem: the null geodesic from a surface point x to a point y on the disk.

Conventions: G = c = M = 1, signature (-, +, +, +), spherical-type charts (t, r, theta, phi)
with the disk in the plane theta = pi/2 (Boyer-Lindquist, Schwarzschild); ``p_down``
covariant and future-directed; rays are traced backward from x (the light travels from y to
x). Directions at x are unit vectors ``w`` in the spatial legs of the surface's rest-frame
tetrad (:func:`geodesic.rendering._surfaces.observer_tetrad`), pointing toward the light, exactly as
:func:`geodesic.rendering._surfaces.leave_surface` launches a BSDF-sampled ray: the same launch, so
a connection found here is the ray a BSDF sample of that direction would trace.

**The connection class** (``first crossing``): the geodesic leaves x and meets the plane
theta = pi/2 for the first time at y, without reaching the horizon or the escape sphere
before. The trace that decides it stops on the *whole* plane (``connection_stops``: a
terminal disk stop from r = 0 to the escape radius), so "first crossing" is read off the
trace's status alone; a ray in the class ends with ``Status.DISK`` at its first crossing.
This is the class the renderer's next-event estimation samples; every other geodesic from
x to y (crossing the plane before, e.g. under the inner edge, or around the hole) is left to
BSDF sampling (``geodesic.rendering._light_sampling``).

The class holds one geodesic per y in Schwarzschild: the orbit lies in the plane through
the hole, x and y; a first crossing at y sweeps the angle between them the short way
(< pi: the long way crosses the plane at the antipode of y first), and along the rays from x
the swept angle grows monotonically with the launch angle toward the critical one, so each
winding has one image (the primary here; the secondary images sweep 2 pi minus it). In Kerr
this is assumed, not proven (the test scenes are Schwarzschild).

**Newton** on the launch direction: w(a, b) = normalize(w_k + a t_1 + b t_2) (t_1, t_2 an
orthonormal pair perpendicular to w_k: (a, b) are orthonormal angles, so da db is the solid
angle at x), traced as a beam whose deviation vectors are d(x, p)/d(a, b) (``jax.jvp`` of
the launch, :func:`launch_beams`). At the hit the deviations are slid along the ray onto the
plane, dq_hit = dq - (dtheta / k^theta) k^q (k^mu = g^{mu nu} p_nu the ray's tangent): the
Jacobian J = d(r, phi)_hit / d(a, b) (:func:`plane_jacobian`), the Jacobi map of
Schneider, Ehlers & Falco 1992 (ch. 3-4) / Perlick 2004 (Living Rev. Rel. 7, 9, sec. 4)
projected on the disk's coordinates. The step solves J delta = -(r - r_y, phi - phi_y),
limited to ``MAX_STEP`` radians and halved back toward the last good iterate when a trial ray
leaves the class. The initial guess is the straight line from x to y in the world frame
(:func:`geodesic.rays._stops.world_position`), expressed in the tetrad.

The solid angle at x of a disk element dr dphi around y along the connection is
dOmega = dr dphi / |det J|; with the area element r dr dphi / cos(theta_y) ... of a flat
plane this is Kajiya's cos(theta_y) dA / D_A^2, D_A the angular-diameter distance *seen from
x* (Etherington 1933: the one seen from y differs by (1 + z)^2; it is not used here).
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from ..ode._status import Status
from ..rays._backend import to_numpy
from ..rays._backend import trace as trace_on
from ..rays._beams import Beams
from ..rays._stops import DiskStop, Stops, world_position
from ..runtime._padding import padded_call
from ._surfaces import _world_jacobian, leave_surface
from ._vec import normalize, orthonormal_basis

#: most Newton iterations per connection
MAX_ITERATIONS = 16
#: the largest Newton step (radians of launch angle); larger steps are scaled down to it
MAX_STEP = 0.25
#: converged: |r - r_y| <= R_TOLERANCE (1 + r_y) and |phi - phi_y| <= PHI_TOLERANCE (rad).
#: The trace itself is accurate to its rtol (2e-8 in the renderer), so this is a statement
#: about the traced map, whose own smoothness lets Newton go far below its truncation error
R_TOLERANCE = 1e-10
PHI_TOLERANCE = 1e-10
#: the angular radius given to the Newton beams (rad): only the polar-axis treatment of the
#: engine reads it, as its finite-difference step (:mod:`geodesic.rays._axis_beams`)
BEAM_RADIUS = 1e-7


def connection_stops(stops: Stops) -> Stops:
    """``stops`` with the disk made the whole equatorial plane (terminal, r from 0 to the
    escape radius) and no shapes: a ray stops at its first crossing of theta = pi/2."""
    return dataclasses.replace(
        stops, disk=DiskStop(0.0, float(stops.r_escape), terminal=True), shapes=()
    )


def plane_stops(stops: Stops) -> Stops:
    """``stops`` (shapes kept) with the disk made the whole plane: the visibility trace of a
    connection, and the first segment after a vertex whose class is tested."""
    return dataclasses.replace(stops, disk=DiskStop(0.0, float(stops.r_escape), terminal=True))


@jax.jit
def launch_beams(metric, x_up, tetrad, normal, level, omega, w):
    """The beams (x_new, p_down, dp_down (n, 2, 4)) of the rays leaving a surface at ``x_up``
    (n, 4) toward the tetrad directions ``w`` (n, 3), as
    :func:`geodesic.rendering._surfaces.leave_surface` launches them, with the deviation vectors per
    radian of the orthonormal angles (a, b) of w(a, b) = normalize(w + a t_1 + b t_2) (the
    positions do not depend on w but through the side of the surface: dx = 0). Also
    returns (t_1, t_2) (n, 3) each."""
    w = normalize(w)
    t_1, t_2 = orthonormal_basis(w)

    def p_of(v):
        return leave_surface(metric, x_up, tetrad, normal, normalize(v), level, omega)[1]

    x_new, p_new = leave_surface(metric, x_up, tetrad, normal, w, level, omega)
    dp = jnp.stack([jax.jvp(p_of, (w,), (t,))[1] for t in (t_1, t_2)], axis=1)
    return x_new, p_new, dp, t_1, t_2


@jax.jit
def plane_jacobian(metric, x_up, p_down, dx_up):
    """J (n, 2, 2) = d(r, phi)_hit / d(a, b) at rays ending on the plane theta = pi/2, from
    their deviation vectors ``dx_up`` (n, 2, 4) slid along the tangent k^mu = g^{mu nu} p_nu
    onto the plane; also the cosine (n,) between the ray and the plane's normal measured by
    the static observer there (0 where k^theta = 0)."""
    k_up = jnp.einsum("nmk,nk->nm", metric.g_uu(x_up), p_down)
    k_theta = jnp.where(k_up[:, 2] != 0, k_up[:, 2], 1.0)
    slide = dx_up[:, :, 2] / k_theta[:, None]  # (n, 2)
    dr = dx_up[:, :, 1] - slide * k_up[:, None, 1]
    dphi = dx_up[:, :, 3] - slide * k_up[:, None, 3]
    jac = jnp.stack([dr, dphi], axis=1)  # rows (r, phi), columns (a, b)
    return jnp.where((k_up[:, 2] != 0)[:, None, None], jac, jnp.nan)


@jax.jit
def straight_line_guess(metric, x_up, tetrad, r_y, phi_y):
    """The tetrad direction (n, 3) at ``x_up`` of the world-frame straight line to the disk
    point (r_y, phi_y) (world position r (cos phi, sin phi, 0)): :func:`straight_line_to`."""
    y_world = jnp.stack([r_y * jnp.cos(phi_y), r_y * jnp.sin(phi_y), jnp.zeros_like(r_y)], -1)
    return straight_line_to(metric, x_up, tetrad, y_world)


def straight_line_to(metric, x_up, tetrad, y_world):
    """The tetrad direction (n, 3) at ``x_up`` of the world-frame straight line to the world
    points ``y_world`` (n, 3): the displacement d = y - X(x) written in the tetrad's legs
    (their world images dX/dx^mu e_a^mu). Traceable (not jitted itself)."""
    x_world = world_position(metric, x_up)
    legs = jnp.einsum("nkm,nam->nak", _world_jacobian(metric, x_up), tetrad[:, 1:, :])
    w = jnp.linalg.solve(jnp.swapaxes(legs, 1, 2), (y_world - x_world)[:, :, None])[:, :, 0]
    return normalize(w)


def _wrap(angle):
    return np.mod(angle + math.pi, 2.0 * math.pi) - math.pi


@dataclasses.dataclass
class Connection:
    """Result of :func:`connect` for n (x, y) pairs (numpy).

    * ``converged`` (n,) bool: a ray in the class ends within the tolerances of y.
    * ``w`` (n, 3): the launch direction in the surface's tetrad (the last iterate).
    * ``x_up``, ``p_down`` (n, 4): the ray's state at the hit (on the plane, just past it).
    * ``jacobian`` (n, 2, 2): d(r, phi)_hit / d(a, b) there; ``det`` (n,) |det J|
      (dr dphi per steradian at x).
    * ``iterations`` (n,): traces used.
    """

    converged: np.ndarray
    w: np.ndarray
    x_up: np.ndarray
    p_down: np.ndarray
    jacobian: np.ndarray
    det: np.ndarray
    iterations: np.ndarray


def trace_launch(metric, x_up, tetrad, normal, level, omega, w, stops, settings, backend):
    """Trace the beams leaving the surface toward ``w`` (:func:`launch_beams`): the hits
    (numpy :class:`geodesic.rays._trace.GeodesicHits`)."""
    n = x_up.shape[0]
    x_new, p_new, dp, _, _ = padded_call(
        lambda *a: launch_beams(metric, *a), x_up, tetrad, normal, level, omega, w
    )
    beams = Beams(
        x_up=x_new,
        p_down=p_new,
        dx_up=np.zeros_like(dp),
        dp_down=dp,
        pixel_radius=np.full(n, BEAM_RADIUS),
    )
    hits = to_numpy(
        trace_on(metric, beams, stops, dataclasses.replace(settings, beams=True), backend=backend)
    )
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[:n], hits)


def connect(
    metric,
    x_up,
    tetrad,
    normal,
    level,
    omega,
    r_y,
    phi_y,
    stops,
    settings,
    backend,
    w_start=None,
    max_iterations=MAX_ITERATIONS,
):
    """Solve the two-point problem from the surface points ``x_up`` (n, 4) (rest-frame
    ``tetrad`` (n, 4, 4), tetrad-frame ``normal`` (n, 3), level-set value ``level`` (n,) and
    angular velocity ``omega`` (n,) of the surface, as :func:`geodesic.rendering._scatter` has them)
    to the disk points (``r_y``, ``phi_y``) (n,) in the first-crossing class (module
    docstring), by Newton from the straight line (or ``w_start`` (n, 3)). ``stops`` must be
    :func:`connection_stops`; ``settings`` a :class:`geodesic.rays._trace.TraceSettings`.
    Returns a :class:`Connection`; rows that do not converge in ``max_iterations`` traces
    have ``converged`` False (the caller counts them)."""
    r_y = np.asarray(r_y, np.float64)
    phi_y = np.asarray(phi_y, np.float64)
    w = (
        padded_call(lambda *v: straight_line_guess(metric, *v), x_up, tetrad, r_y, phi_y)
        if w_start is None
        else np.asarray(w_start, np.float64)
    )

    def evaluate(hits, a):
        in_class = np.asarray(hits.status) == int(Status.DISK)
        jac = padded_call(lambda *v: plane_jacobian(metric, *v), hits.x_up, hits.p_down, hits.dx_up)
        res = np.stack([hits.x_up[:, 1] - r_y[a], _wrap(hits.x_up[:, 3] - phi_y[a])], -1)
        done = (np.abs(res[:, 0]) <= R_TOLERANCE * (1.0 + r_y[a])) & (
            np.abs(res[:, 1]) <= PHI_TOLERANCE
        )
        return in_class, jac, res, done

    return newton(
        metric,
        x_up,
        tetrad,
        normal,
        level,
        omega,
        w,
        stops,
        settings,
        backend,
        evaluate,
        max_iterations,
    )


def newton(
    metric,
    x_up,
    tetrad,
    normal,
    level,
    omega,
    w,
    stops,
    settings,
    backend,
    evaluate,
    max_iterations=MAX_ITERATIONS,
):
    """Newton on the launch direction ``w`` (n, 3) (tetrad frame; the vertex arguments as
    :func:`connect`'s): each iteration traces the active rows as beams
    (:func:`trace_launch`, with ``stops``) and asks ``evaluate(hits, rows)`` for
    (in_class (k,) bool, jac (k, 2, 2) d(residual) / d(a, b), res (k, 2), done (k,) bool)
    of those rows; rows done and in the class are converged. A step is limited to
    ``MAX_STEP``; a trial that leaves the class (or is not finite) is replaced by half the
    last good step from the last good iterate; a row never in the class is given up.
    Deterministic given its inputs: the class of a connection may be defined by it.
    Returns a :class:`Connection` (``x_up``, ``p_down``, ``jacobian``, ``det`` of the
    converged rows' final traces)."""
    n = x_up.shape[0]
    w = np.array(w, np.float64)
    out = Connection(
        converged=np.zeros(n, bool),
        w=w.copy(),
        x_up=np.zeros((n, 4)),
        p_down=np.zeros((n, 4)),
        jacobian=np.zeros((n, 2, 2)),
        det=np.zeros(n),
        iterations=np.zeros(n, np.int64),
    )
    good_w = np.full((n, 3), np.nan)  # the last iterate in the class, and its step
    good_step = np.zeros((n, 2))
    good_basis = np.zeros((n, 2, 3))
    active = np.arange(n)
    for _ in range(max_iterations):
        if active.size == 0:
            break
        a = active
        hits = trace_launch(
            metric,
            x_up[a],
            tetrad[a],
            normal[a],
            level[a],
            omega[a],
            w[a],
            stops,
            settings,
            backend,
        )
        out.iterations[a] += 1
        in_class, jac, res, done = evaluate(hits, a)
        finite = np.all(np.isfinite(jac), axis=(1, 2)) & np.all(np.isfinite(res), axis=1)
        in_class = in_class & finite
        done = in_class & done
        rows = a[done]
        out.converged[rows] = True
        out.w[rows] = w[rows]
        out.x_up[rows] = hits.x_up[done]
        out.p_down[rows] = hits.p_down[done]
        out.jacobian[rows] = jac[done]
        out.det[rows] = np.abs(np.linalg.det(jac[done]))
        # the next iterate: a Newton step from this one, or half the last good step
        t_1, t_2 = padded_call(
            lambda *v: launch_beams(metric, *v)[3:],
            x_up[a],
            tetrad[a],
            normal[a],
            level[a],
            omega[a],
            w[a],
        )
        basis = np.stack([t_1, t_2], axis=1)
        step = np.zeros((a.size, 2))
        step_ok = in_class & (
            np.abs(np.linalg.det(np.where(in_class[:, None, None], jac, np.eye(2)))) > 1e-300
        )
        step[step_ok] = -np.linalg.solve(jac[step_ok], res[step_ok][:, :, None])[:, :, 0]
        size = np.linalg.norm(step, axis=1)
        step *= np.minimum(1.0, MAX_STEP / np.maximum(size, 1e-300))[:, None]
        good_w[a[step_ok]] = w[a[step_ok]]
        good_step[a[step_ok]] = step[step_ok]
        good_basis[a[step_ok]] = basis[step_ok]
        new_w = w[a] + np.einsum("nk,nkj->nj", step, basis)
        back = ~step_ok & np.isfinite(good_w[a, 0])  # left the class: halve the last step
        good_step[a[back]] *= 0.5
        new_w[back] = good_w[a[back]] + np.einsum(
            "nk,nkj->nj", good_step[a[back]], good_basis[a[back]]
        )
        lost = ~step_ok & ~back  # never in the class: no direction to go back to
        w[a] = new_w / np.linalg.norm(new_w, axis=1, keepdims=True)
        active = a[~done & ~lost]
    return out


def angular_diameter_distance(metric, connection):
    """D_A (n,) seen from x along the connections, from the Jacobi map: the disk element
    dr dphi is the proper area sqrt(g_rr g_phiphi) dr dphi of the static observer's plane at
    y (exact for a flat plane), seen at the solid angle dr dphi / |det J| at x, with
    dOmega = cos(theta_y) dA / D_A^2 (Schneider, Ehlers & Falco 1992 eq. 3.78; Perlick 2004
    sec. 4.4): D_A^2 = cos(theta_y) sqrt(g_rr g_phiphi) |det J|, theta_y the angle between
    the ray and the plane's normal in the static frame at y. For the flat limit test."""
    x = jnp.asarray(connection.x_up)
    p = jnp.asarray(connection.p_down)
    g_dd = np.asarray(metric.g_dd(x))
    tetrad = np.asarray(metric.static_tetrad(x))
    p_tetrad = np.einsum("nam,nm->na", tetrad, np.asarray(p))
    cos_y = np.abs(p_tetrad[:, 2]) / np.linalg.norm(p_tetrad[:, 1:], axis=1)
    area = np.sqrt(g_dd[:, 1, 1] * g_dd[:, 3, 3])
    return np.sqrt(cos_y * area * connection.det)
