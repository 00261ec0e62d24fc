"""The fast path for a static camera in an ultrastatic, spherically symmetric spacetime.

Units as the metric's (G = c = 1, lengths in the throat radius rho); camera frame as JVFT15
(A.9): Cartesian axes e_x = e_l-hat, e_y = e_phi-hat, e_z = -e_theta-hat at the camera (l_c,
theta_c, phi_c); a camera-frame direction N points from the camera *toward* the sky point it sees
(the photon moves along -N).

Why it is exact: with ds^2 = -dt^2 + dl^2 + r(l)^2 dOmega^2, every ray stays in the plane through
the camera's radial direction e_r and N, and with energy 1 its path in that plane obeys
(docs/theory/wormholes.md, "Rays in one plane"; JVFT15 A.7 reduced to the equator)

    dl/ds = p_l,   dchi/ds = b / r^2,   dp_l/ds = b^2 r'(l) / r^3,

s the path length, chi the angle swept around the centre, b = r(l_c) sin psi the (total) impact
parameter, psi the angle between N and the throat direction -sgn(l_c) e_l-hat. So the whole map
from the camera sky to the two celestial spheres is (side, Delta chi) as functions of psi alone:
the sky point is e_r rotated by Delta chi toward t = (N_y e_phi - N_z e_theta) / sin psi.

The beam footprint follows from the same 1-D function: a pixel cone of angular radius delta
maps to an ellipse on the celestial sphere with semi-axes |dDelta chi/dpsi| delta along the ray
plane (radial) and |sin Delta chi / sin psi| delta across it (same page); the point-source
magnification is mu = sin psi / |sin Delta chi dDelta chi/dpsi|. dDelta chi/dpsi comes from the
variational (tangent-linear) equations integrated with the ray, not from differences.

Numerics:

* The rays are integrated forward along N (the time reverse of the photon, the same curve) by
  :func:`geodesic.ode._scheduler.trace_batched` with terminal events on the metric's seams (l = +-a,
  where r'' or, for M = 0, r' jumps). Between seams the right-hand side uses the smooth piece of
  r the ray is in, continued past its end, so no step ever sees the jump (its dense output and
  the event location stay high order); at a seam the ray is restarted in the next piece, and where
  r' jumps the variational state gets the saltation jump dp_l+ = dp_l- + (f_p- - f_p+) (-du / p_l)
  (the crossing time depends on the initial data). A ray ends where |l| reaches ``escape_distance``
  moving outward; Delta chi is the angle of its momentum there, chi + arcsin(b / r) (the position
  alone leaves an O(b / l_max) error).
* The table variable is s = ln|psi - psi_edge| on each side of the disc edge
  psi_edge = arcsin(rho / r(l_c)) (the metric's ``apparent_disc_radius``), where Delta chi
  diverges logarithmically (the photons wind around the throat, r = rho is an unstable circular
  orbit); in s, Delta chi is smooth. Delta chi and dDelta chi/ds are interpolated by cubic
  Hermite polynomials (the exact node derivatives make the value 4th and the slope 3rd order).
* Error control: every interval of the table is checked at its midpoint against a freshly
  integrated ray and split until |Delta chi error| <= ``tolerance`` (1 + |Delta chi|) + noise and
  |slope error| <= ``slope_rtol`` |slope| + noise, where noise = 10 rtol (1 + |dDelta chi/dpsi|) is
  the integration's own conditioning floor (a relative perturbation rtol of the initial data moves
  Delta chi by rtol |dDelta chi/dpsi|); at most ``max_rounds`` halvings.
  Directions closer than ``edge_gap_min`` to the edge are clamped to it (``clamped``).

Generic: any metric object with ``radius_and_slope_piece(l, piece)`` (even r, odd r'), ``seams()``,
``half_length`` and ``apparent_disc_radius(l_c)`` works (metrics._wormhole). Schwarzschild fits
after the optical metric reduction (null rays of -f dt^2 + dr^2/f + r^2 dOmega^2 are those of
dl = dr / f, R(l) = r / sqrt f), with the horizon as the "other side".
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from metrics import pytree_dataclass

from ..ode import IntegratorSettings, trace_batched
from ..ode._events import Event
from ..runtime._padding import pad_with_first_row

#: event labels of the plane integration (statuses of the integrator's terminal events)
_SEAM_UPPER, _SEAM_LOWER, _ESCAPED = 100, 101, 102


@dataclasses.dataclass(frozen=True)
class SphericalTableSettings:
    """Settings of :func:`trace_plane` and :func:`build_spherical_table` (static, hashable).

    * ``escape_distance``: |l| at which a ray counts as escaped (2e4 rho matches the exact map
      to 1e-8 rad); the camera must sit well inside, |l_c| < escape_distance / 10.
    * ``tolerance``: allowed interpolation error of Delta chi, rad (plus the noise floor).
    * ``slope_rtol``: allowed relative interpolation error of dDelta chi/ds (beam footprints).
    * ``edge_gap_min``: closest approach of the table to the disc edge, rad.
    * ``initial_nodes``: nodes per side of the edge before refinement; ``max_rounds``: halvings;
      ``max_nodes``: cap on the nodes per side (refinement stops before exceeding it).
    * ``max_seam_crossings``: restarts at seams per ray (a ray crosses at most two).
    * ``integrator``: the ODE settings; ``slots``: working batch of the integrator.
    """

    escape_distance: float = 2e4
    tolerance: float = 1e-9
    slope_rtol: float = 1e-7
    edge_gap_min: float = 1e-8
    initial_nodes: int = 64
    max_rounds: int = 12
    max_nodes: int = 8192
    max_seam_crossings: int = 3
    integrator: IntegratorSettings = IntegratorSettings(
        method="dop853", rtol=1e-12, atol=1e-14, max_steps=100_000
    )
    slots: int = 256


# ------------------------------------------------------------------------ plane integration
# state y = (u, chi, p, b, du, dchi, dp, db, piece): u = sgn(l_c) l (r is even, so the camera
# sits at u >= 0 and r'(u) is the metric's odd slope at u); d* = derivatives w.r.t. psi; piece =
# the smooth piece of r the ray is in (+1, 0, -1), constant between seam events


def _radius_slope_curvature(metric, u, piece):
    slope_fn = lambda v: metric.radius_and_slope_piece(v, piece)[1]  # noqa: E731
    r, slope = metric.radius_and_slope_piece(u, piece)
    _, curvature = jax.jvp(slope_fn, (u,), (jnp.ones_like(u),))
    return r, slope, curvature


def _plane_rhs(y, args):
    metric, _ = args
    u, p, b, du, dp, db = y[:, 0], y[:, 2], y[:, 3], y[:, 4], y[:, 6], y[:, 7]
    r, r1, r2 = _radius_slope_curvature(metric, u, y[:, 8])
    r3 = r**3
    zero = jnp.zeros_like(u)
    return jnp.stack(
        [
            p,
            b / r**2,
            b**2 * r1 / r3,
            zero,
            dp,
            db / r**2 - 2.0 * b * r1 * du / r3,
            2.0 * b * db * r1 / r3 + b**2 * (r2 / r3 - 3.0 * r1**2 / r**4) * du,
            zero,
            zero,
        ],
        axis=-1,
    )


def _seam_upper(y, args):
    metric, _ = args
    return y[:, 0] - metric.seams()[1]


def _seam_lower(y, args):
    metric, _ = args
    return y[:, 0] - metric.seams()[0]


def _escape(y, args):
    _, escape_distance = args
    return jnp.abs(y[:, 0]) - escape_distance


def _seam_step_cap(y, args):
    """Cap on |h| so that a step cannot cross a seam and come back within the step (the
    continued piece can turn a grazing ray around just past the seam, and two crossings in one
    step cancel): time to the seam plus half the time the ray would spend past it, with the
    seam momentum p_s^2 = p^2 - 2 A |g| (A = |dp/ds| now)."""
    metric, _ = args
    u, p, b = y[:, 0], y[:, 2], y[:, 3]
    r, r1 = metric.radius_and_slope_piece(u, y[:, 8])
    accel = jnp.maximum(jnp.abs(b**2 * r1 / r**3), 1e-300)
    speed = jnp.maximum(jnp.abs(p), 1e-300)
    cap = jnp.full_like(u, 1e300)
    for seam in metric.seams():
        g = u - seam
        p_seam = jnp.sqrt(jnp.maximum(p**2 - 2.0 * accel * jnp.abs(g), 0.0))
        t = jnp.abs(g) / speed + 0.5 * p_seam / accel
        cap = jnp.where(g * p < 0, jnp.minimum(cap, jnp.maximum(t, 1e-12)), cap)
    return cap


_EVENTS = (
    Event(_seam_upper, 0, _SEAM_UPPER, True, "seam l = +a"),
    Event(_seam_lower, 0, _SEAM_LOWER, True, "seam l = -a"),
    Event(_escape, +1, _ESCAPED, True, "escaped"),
)


def _saltation(y, seam, metric):
    """Restart states (numpy, (k, 9)) after crossing the seam u = ``seam``: the ray enters the
    next piece of r (the one its p points into), and where r' jumps (M = 0) the variational dp
    jumps by (f_p- - f_p+)(-du / p) (the crossing time depends on the initial data; the
    saltation matrix, e.g. Leine & Nijmeijer 2004, ch. 7)."""
    y = np.array(y)
    p, b, du, dp, piece_old = y[:, 2], y[:, 3], y[:, 4], y[:, 6], y[:, 8]
    a = abs(float(metric.half_length))
    up = p >= 0
    if seam >= 0:  # u = +a: outward into +1, inward into the cylinder (or -1 when a = 0)
        piece_new = np.where(up, 1.0, 0.0 if a > 0 else -1.0)
    else:
        piece_new = np.where(up, 0.0 if a > 0 else 1.0, -1.0)
    at = np.full_like(p, seam)
    r, slope_before = (np.asarray(v) for v in metric.radius_and_slope_piece(at, piece_old))
    slope_after = np.asarray(metric.radius_and_slope_piece(at, piece_new)[1])
    p_safe = np.where(np.abs(p) > 1e-300, p, 1e-300)
    y[:, 6] = dp + b**2 * (slope_before - slope_after) / r**3 * (-du / p_safe)
    y[:, 8] = piece_new
    return y


class PlaneRays(NamedTuple):
    """Outcome of :func:`trace_plane` (numpy arrays, shape of psi).

    ``side`` +1/-1 (upper/lower universe; 0 where the ray failed), ``delta_chi`` the swept
    angle of the asymptotic direction from the camera's e_r (rad), ``ddelta_chi_dpsi`` its
    derivative, ``ok`` whether the ray escaped (otherwise the other fields are finite
    placeholders), ``n_steps`` integrator steps.
    """

    side: np.ndarray
    delta_chi: np.ndarray
    ddelta_chi_dpsi: np.ndarray
    ok: np.ndarray
    n_steps: np.ndarray


def trace_plane(metric, l_camera, psi, settings: SphericalTableSettings = SphericalTableSettings()):
    """Integrate the plane-reduced rays of a static camera at l_c for angles psi (rad) from
    the throat direction. Host function (numpy in, numpy out); see the module docstring."""
    psi = np.asarray(psi, np.float64)
    shape = psi.shape
    psi = psi.reshape(-1)
    n = psi.size
    sigma = 1.0 if float(l_camera) >= 0 else -1.0
    u_c = abs(float(l_camera))
    if not u_c < settings.escape_distance / 10:
        raise ValueError(f"camera |l| = {u_c:g} must be below escape_distance / 10")
    args = (metric, jnp.float64(settings.escape_distance))
    r_c = float(metric.radius_and_slope(np.float64(u_c))[0])
    a = abs(float(metric.half_length))
    # the piece the ray starts in (on a seam: the one it moves into)
    piece = np.where(u_c > a, 1.0, np.where((u_c == a) & (psi > 0.5 * math.pi), 1.0, 0.0))
    if a == 0.0:
        piece = np.where((u_c > 0) | (psi > 0.5 * math.pi), 1.0, -1.0)
    y = np.stack(
        [
            np.full(n, u_c),
            np.zeros(n),
            -np.cos(psi),
            r_c * np.sin(psi),
            np.zeros(n),
            np.zeros(n),
            np.sin(psi),
            r_c * np.cos(psi),
            piece,
        ],
        axis=-1,
    )
    seams = tuple(float(s) for s in metric.seams())
    done = np.zeros(n, bool)
    n_steps = np.zeros(n, np.int64)
    pending = np.arange(n)
    for _ in range(settings.max_seam_crossings + 1):
        if pending.size == 0:
            break
        # pad to at least `slots` rays (empty spans) so one compiled chunk serves every call
        n_pad = max(settings.slots - pending.size, 0)
        y_in = pad_with_first_row(y[pending], pending.size + n_pad)
        t_in = np.concatenate([np.full(pending.size, 1e9), np.zeros(n_pad)])
        res = trace_batched(
            _plane_rhs,
            y_in,
            t_in,
            settings.integrator,
            events=_EVENTS,
            args=args,
            slots=settings.slots,
            chunk=128,
            max_step_fn=_seam_step_cap,
        )
        status = res.status[: pending.size]
        y_out = res.y[: pending.size]
        n_steps[pending] += res.n_accepted[: pending.size] + res.n_rejected[: pending.size]
        y[pending] = y_out
        escaped = status == _ESCAPED
        done[pending[escaped]] = True
        restart = []
        for code, seam in ((_SEAM_UPPER, seams[1]), (_SEAM_LOWER, seams[0])):
            hit = status == code
            if hit.any():
                idx = pending[hit]
                y[idx] = _saltation(y[idx], seam, metric)
                restart.append(idx)
        pending = np.sort(np.concatenate(restart)) if restart else np.zeros(0, np.int64)
    u, chi, p, b, du, dchi, dp, db, piece = y.T
    r, r1 = (np.asarray(v) for v in metric.radius_and_slope_piece(u, piece))
    ratio = np.clip(b / r, -1.0, 1.0)
    delta_chi = chi + np.arcsin(ratio)
    d_delta = dchi + (db / r - b * r1 * du / r**2) / np.sqrt(np.maximum(1.0 - ratio**2, 1e-300))
    side = np.where(done, sigma * np.where(u >= 0, 1.0, -1.0), 0.0)
    finite = np.isfinite(delta_chi) & np.isfinite(d_delta)
    ok = done & finite
    return PlaneRays(
        side.reshape(shape),
        np.where(ok, delta_chi, 0.0).reshape(shape),
        np.where(ok, d_delta, 0.0).reshape(shape),
        ok.reshape(shape),
        n_steps.reshape(shape),
    )


def disc_side(metric, l_camera, psi):
    """The exact "which side" predicate (docs/theory/wormholes.md), numpy: the universe (+1/-1)
    a ray seen at angle psi from the throat direction ends in. The ray reaches the other
    universe iff psi < pi/2 and b = r(l_c) sin psi < rho (inside a cylinder: iff psi < pi/2)."""
    psi = np.asarray(psi, np.float64)
    sigma = 1.0 if float(l_camera) >= 0 else -1.0
    r_c = float(metric.radius_and_slope(np.float64(l_camera))[0])
    through = (psi < 0.5 * math.pi) & (r_c * np.sin(psi) < float(metric.throat_radius))
    return np.where(through, -sigma, sigma)


# ----------------------------------------------------------------------------------- table
def _hermite(s, s0, s1, f0, f1, d0, d1):
    """Cubic Hermite value and slope on [s0, s1] from values f and slopes d (any xp arrays)."""
    h = s1 - s0
    t = (s - s0) / h
    t2, t3 = t * t, t * t * t
    value = (
        (2 * t3 - 3 * t2 + 1) * f0
        + (t3 - 2 * t2 + t) * h * d0
        + (-2 * t3 + 3 * t2) * f1
        + (t3 - t2) * h * d1
    )
    slope = (
        (6 * t2 - 6 * t) * f0 / h
        + (3 * t2 - 4 * t + 1) * d0
        + (-6 * t2 + 6 * t) * f1 / h
        + (3 * t2 - 2 * t) * d1
    )
    return value, slope


@pytree_dataclass
class SphericalTable:
    """The 1-D map psi -> (side, Delta chi, dDelta chi/dpsi) of a static camera, in two
    segments: ``inner`` (psi < psi_edge, s = ln(psi_edge - psi)) and ``outer`` (psi > psi_edge,
    s = ln(psi - psi_edge)); per segment the node arrays s (ascending), Delta chi, dDelta chi/ds
    and side. Built by :func:`build_spherical_table`; looked up by :meth:`lookup`.
    ``camera_theta``, ``camera_phi``: the camera's angular position; ``camera_side`` sgn(l_c).
    """

    psi_edge: object
    camera_side: object
    camera_theta: object
    camera_phi: object
    inner_s: object
    inner_chi: object
    inner_slope: object
    inner_side: object
    outer_s: object
    outer_chi: object
    outer_slope: object
    outer_side: object

    @property
    def n_nodes(self):
        return int(self.inner_s.shape[0] + self.outer_s.shape[0])

    def delta_chi(self, psi):
        """(Delta chi, dDelta chi/dpsi, side, clamped) at angles psi (rad), jnp, shape of psi."""
        psi = jnp.asarray(psi, jnp.float64)
        inner = psi < self.psi_edge
        gap = jnp.abs(psi - self.psi_edge)
        out = []
        for s_n, chi_n, slope_n, side_n in (
            (self.inner_s, self.inner_chi, self.inner_slope, self.inner_side),
            (self.outer_s, self.outer_chi, self.outer_slope, self.outer_side),
        ):
            s = jnp.log(jnp.maximum(gap, 1e-300))
            s_clamped = jnp.clip(s, s_n[0], s_n[-1])
            i = jnp.clip(jnp.searchsorted(s_n, s_clamped) - 1, 0, s_n.shape[0] - 2)
            value, slope_s = _hermite(
                s_clamped, s_n[i], s_n[i + 1], chi_n[i], chi_n[i + 1], slope_n[i], slope_n[i + 1]
            )
            out.append((value, slope_s, side_n[i], s < s_n[0]))
        value = jnp.where(inner, out[0][0], out[1][0])
        slope_s = jnp.where(inner, out[0][1], out[1][1])
        side = jnp.where(inner, out[0][2], out[1][2])
        clamped = jnp.where(inner, out[0][3], out[1][3])
        # d/dpsi = (d/ds) / (psi - psi_edge), at the clamped gap where the table is clamped
        gap_used = jnp.where(inner, -1.0, 1.0) * jnp.exp(
            jnp.where(
                inner,
                jnp.clip(jnp.log(jnp.maximum(gap, 1e-300)), self.inner_s[0], self.inner_s[-1]),
                jnp.clip(jnp.log(jnp.maximum(gap, 1e-300)), self.outer_s[0], self.outer_s[-1]),
            )
        )
        return value, slope_s / gap_used, side, clamped

    def lookup(self, directions):
        """Map camera-frame unit directions N (*b, 3) (JVFT15 A.9 axes; N toward the sky
        point) to a :class:`SkyLookup`, by one table lookup and a rotation per direction."""
        return _lookup(self, jnp.asarray(directions, jnp.float64))


class SkyLookup(NamedTuple):
    """Per-direction result of :meth:`SphericalTable.lookup` (jnp arrays, batch shape *b).

    * ``side``: +1 upper / -1 lower celestial sphere; ``theta``, ``phi``: the sky point's polar
      angles in the wormhole chart (phi in (-pi, pi]); ``direction`` (*b, 3) its unit vector.
    * ``psi``: angle from the throat direction; ``delta_chi``: swept angle; ``clamped``: within
      ``edge_gap_min`` of the disc edge (values at the clamp).
    * ``radial_scale`` = |dDelta chi/dpsi|, ``tangential_scale`` = |sin Delta chi / sin psi|:
      sky-ellipse semi-axes per radian of pixel-cone radius, along / across the ray plane;
      ``major``, ``minor``: the larger and smaller; ``angle``: the major axis' direction on the
      sky, rad from e_theta toward e_phi, in (-pi/2, pi/2].
    * ``magnification``: mu = 1 / (radial_scale tangential_scale) = sin psi /
      |sin Delta chi dDelta chi/dpsi| (docs/theory/wormholes.md), capped at 1e300 on caustics.
    """

    side: object
    theta: object
    phi: object
    direction: object
    psi: object
    delta_chi: object
    clamped: object
    radial_scale: object
    tangential_scale: object
    major: object
    minor: object
    angle: object
    magnification: object


def _frame(theta, phi):
    """Chart-Cartesian unit vectors (e_r, e_theta, e_phi) at (theta, phi), each (*b, 3)."""
    st, ct, sp, cp = jnp.sin(theta), jnp.cos(theta), jnp.sin(phi), jnp.cos(phi)
    e_r = jnp.stack([st * cp, st * sp, ct], axis=-1)
    e_theta = jnp.stack([ct * cp, ct * sp, -st], axis=-1)
    e_phi = jnp.stack([-sp, cp, jnp.zeros_like(st)], axis=-1)
    return e_r, e_theta, e_phi


@jax.jit
def _lookup(table, n_cam):
    n_cam = n_cam / jnp.linalg.norm(n_cam, axis=-1, keepdims=True)
    sigma = table.camera_side
    sin_psi = jnp.hypot(n_cam[..., 1], n_cam[..., 2])
    psi = jnp.arctan2(sin_psi, -sigma * n_cam[..., 0])
    delta_chi, d_chi, side, clamped = table.delta_chi(psi)
    e_r, e_theta, e_phi = (
        jnp.broadcast_to(e, n_cam.shape) for e in _frame(table.camera_theta, table.camera_phi)
    )
    safe = sin_psi > 0
    inv_sin = jnp.where(safe, 1.0 / jnp.where(safe, sin_psi, 1.0), 0.0)
    # the camera's (e_y, e_z) = (e_phi, -e_theta): the ray plane's tangent direction t
    t_hat = (n_cam[..., 1:2] * e_phi - n_cam[..., 2:3] * e_theta) * inv_sin[..., None]
    # psi = 0 or pi: b = 0, the sky point is +-e_r and any t would do; take e_phi
    t_hat = jnp.where(safe[..., None], t_hat, e_phi)
    c, s = jnp.cos(delta_chi)[..., None], jnp.sin(delta_chi)[..., None]
    direction = c * e_r + s * t_hat
    theta = jnp.arccos(jnp.clip(direction[..., 2], -1.0, 1.0))
    phi = jnp.arctan2(direction[..., 1], direction[..., 0])
    radial = jnp.abs(d_chi)
    # sin Delta chi / sin psi -> |dDelta chi/dpsi| as psi -> 0 or pi (l'Hopital)
    tangential = jnp.where(sin_psi > 1e-12, jnp.abs(jnp.sin(delta_chi)) * inv_sin, radial)
    radial_axis = -s * e_r + c * t_hat  # dD / dDelta chi, in the ray plane
    across_axis = jnp.cross(direction, radial_axis)
    major_axis = jnp.where((radial >= tangential)[..., None], radial_axis, across_axis)
    _, sky_theta, sky_phi = _frame(theta, phi)
    angle = jnp.arctan2(jnp.sum(major_axis * sky_phi, -1), jnp.sum(major_axis * sky_theta, -1))
    angle = jnp.where(angle > 0.5 * jnp.pi, angle - jnp.pi, angle)
    angle = jnp.where(angle <= -0.5 * jnp.pi, angle + jnp.pi, angle)
    area = radial * tangential
    return SkyLookup(
        side=side,
        theta=theta,
        phi=phi,
        direction=direction,
        psi=psi,
        delta_chi=delta_chi,
        clamped=clamped,
        radial_scale=radial,
        tangential_scale=tangential,
        major=jnp.maximum(radial, tangential),
        minor=jnp.minimum(radial, tangential),
        angle=angle,
        magnification=1.0 / jnp.maximum(area, 1e-300),
    )


def _segment_psi(psi_edge, s, inner):
    return psi_edge - np.exp(s) if inner else psi_edge + np.exp(s)


def _build_segment(metric, l_camera, psi_edge, s_lo, s_hi, inner, settings):
    """Adaptive node set of one segment: (s, chi, dchi/ds, side) numpy arrays, ascending s."""
    rtol = settings.integrator.rtol

    def evaluate(s):
        psi = _segment_psi(psi_edge, s, inner)
        rays = trace_plane(metric, l_camera, psi, settings)
        slope_s = rays.ddelta_chi_dpsi * (psi - psi_edge)  # d/ds = (psi - psi_edge) d/dpsi
        noise = 10.0 * rtol * (1.0 + np.abs(rays.ddelta_chi_dpsi))
        return rays.delta_chi, slope_s, rays.side, noise

    s = np.linspace(s_lo, s_hi, settings.initial_nodes)
    chi, slope, side, _ = evaluate(s)
    todo = np.ones(s.size - 1, bool)  # intervals still to be checked
    for _ in range(settings.max_rounds):
        if not todo.any() or s.size + todo.sum() > settings.max_nodes:
            break
        idx = np.nonzero(todo)[0]
        s_mid = 0.5 * (s[idx] + s[idx + 1])
        chi_mid, slope_mid, side_mid, noise = evaluate(s_mid)
        chi_h, slope_h = _hermite(
            s_mid, s[idx], s[idx + 1], chi[idx], chi[idx + 1], slope[idx], slope[idx + 1]
        )
        bad = (
            (np.abs(chi_h - chi_mid) > settings.tolerance * (1.0 + np.abs(chi_mid)) + noise)
            | (
                np.abs(slope_h - slope_mid)
                > settings.slope_rtol * np.abs(slope_mid) + noise * np.abs(slope_mid) + 1e-12
            )
            | (side_mid != side[idx])
            | (side_mid != side[idx + 1])
        )
        # insert every midpoint (already computed); only the halves of failed intervals are
        # checked again
        order = np.argsort(np.concatenate([s, s_mid]), kind="stable")
        s = np.concatenate([s, s_mid])[order]
        chi = np.concatenate([chi, chi_mid])[order]
        slope = np.concatenate([slope, slope_mid])[order]
        side = np.concatenate([side, side_mid])[order]
        todo_new = np.zeros(s.size - 1, bool)
        # interval k (left node k) of the old grid became intervals 2k'... map via positions
        left = np.searchsorted(s, s_mid) - 1  # interval [left, left+1] ends at the midpoint
        todo_new[left[bad]] = True
        todo_new[left[bad] + 1] = True
        todo = todo_new
    return s, chi, slope, side


def build_spherical_table(
    metric,
    l_camera,
    *,
    camera_theta=0.5 * math.pi,
    camera_phi=0.0,
    settings: SphericalTableSettings = SphericalTableSettings(),
):
    """Tabulate the sky map of a static camera at (l_camera, camera_theta, camera_phi).

    Host function: integrates a few thousand plane-reduced rays (seconds), returns a
    :class:`SphericalTable` of jnp arrays whose :meth:`~SphericalTable.lookup` is jit-compiled.
    """
    psi_edge = float(metric.apparent_disc_radius(np.float64(l_camera)))
    s_lo = math.log(settings.edge_gap_min)
    inner = _build_segment(metric, l_camera, psi_edge, s_lo, math.log(psi_edge), True, settings)
    outer = _build_segment(
        metric, l_camera, psi_edge, s_lo, math.log(math.pi - psi_edge), False, settings
    )
    f = lambda a: jnp.asarray(a, jnp.float64)  # noqa: E731
    return SphericalTable(
        psi_edge=f(psi_edge),
        camera_side=f(1.0 if float(l_camera) >= 0 else -1.0),
        camera_theta=f(camera_theta),
        camera_phi=f(camera_phi),
        inner_s=f(inner[0]),
        inner_chi=f(inner[1]),
        inner_slope=f(inner[2]),
        inner_side=f(inner[3]),
        outer_s=f(outer[0]),
        outer_chi=f(outer[1]),
        outer_slope=f(outer[2]),
        outer_side=f(outer[3]),
    )
