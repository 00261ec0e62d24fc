"""Luminet (1979) isoradials: where the rays of a distant observer's image points meet the
equatorial plane of a Schwarzschild hole, for the primary (direct) and secondary images.
G = c = M = 1; radii in M, image coordinates (b, alpha) with b the impact parameter and alpha
Luminet's polar angle on the plate (0 toward the projection of the disk's near side).

Closed form (Luminet 1979, A&A 75, 228, eq. 13, with the typo fixes of bgmeulem/luminet):
with periastron P of b = sqrt(P^3 / (P - 2)), Q = sqrt((P - 2)(P + 6)),
k^2 = (Q - P + 6) / (2Q), zeta = arcsin sqrt((Q - P + 2) / (Q - P + 6)),
cos gamma = cos alpha / sqrt(cos^2 alpha + cot^2 theta_0),

    1/r = [-(Q - P + 2) + (Q - P + 6) sn^2(X)] / (4P),
    X = gamma / (2 sqrt(P/Q)) + F(zeta, k)                         (n = 0, primary),
    X = (gamma' - 2 pi) / (2 sqrt(P/Q)) - F(zeta, k) + 2 K(k)       (n = 1, gamma' of alpha + pi).

Ours: the backward ray of each image point from an observer at r = 1e6 (started on the
straight line with impact parameter b, so its constants are exact), traced by
``geodesic.trace`` in Schwarzschild with a non-terminal disk stop (the first crossing of the
plane: the primary image) and a terminal level set on cos(theta) rising (the second crossing:
the secondary image).

The rendered image (issue 7): the ``schwarzschild_disk`` preset through ``scenes.load`` and
``geodesic.render``, a static camera at r = 1e6 M and theta = 80 deg, the disk from the ISCO
to 40 M. On the ``hit.r`` channel the isoradials r = 7, 10, 20, 30 are found between
neighbouring pixel centres (linear interpolation), each pixel's image order (primary or
secondary) from the side of the ray's plane its ``hit.phi`` lies on (:func:`image_order`),
and each point's b (from the pixel's angle from the hole, exact for a static camera) is
compared with Luminet's b(r, alpha) at its plate angle alpha. Where b < 3 sqrt 3 (the
primary's near side, in front of the shadow) eq. 13 has no periastron and the same orbit
equation is integrated by quadrature instead.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.special import ellipj, ellipk, ellipkinc

from validation import _common

NAME = "luminet_disk"
TITLE = "Schwarzschild disk isoradials, primary and secondary images (Luminet 1979)"
DISTANCE = 1e6
#: the critical impact parameter 3 sqrt 3 (the shadow edge of a distant observer)
B_CRIT = np.sqrt(27.0)


def periastron_of(b):
    """P > 3 with b^2 = P^3 / (P - 2), b >= 3 sqrt(3): the largest root of P^3 - b^2 P + 2 b^2,
    by the trigonometric form of the cubic, P = (2b / sqrt 3) cos(arccos(-3 sqrt(3) / b) / 3)
    (P = b for b -> infinity, P = 3 at b = 3 sqrt 3); NaN for b < 3 sqrt 3 (no periastron)."""
    b = np.atleast_1d(np.asarray(b, float))
    with np.errstate(invalid="ignore"):
        return 2 * b / np.sqrt(3) * np.cos(np.arccos(-B_CRIT / b) / 3)


def darwin_deflection(b):
    """Darwin's exact deflection angle (Darwin 1959) of the ray of impact parameter
    b > 3 sqrt 3: alpha = 4 sqrt(P / Q) [K(k) - F(zeta, k)] - pi."""
    p = periastron_of(b)
    q = np.sqrt((p - 2) * (p + 6))
    m = (q - p + 6) / (2 * q)
    zeta = np.arcsin(np.sqrt((q - p + 2) / (q - p + 6)))
    return 4 * np.sqrt(p / q) * (ellipk(m) - ellipkinc(zeta, m)) - np.pi


def luminet_radius(b, alpha, theta_0, order):
    """Disk radius of the order-n image at plate point (b, alpha) (Luminet eq. 13)."""
    p = periastron_of(b)
    q = np.sqrt((p - 2) * (p + 6))
    m = (q - p + 6) / (2 * q)
    f_inf = ellipkinc(np.arcsin(np.sqrt((q - p + 2) / (q - p + 6))), m)
    angle = np.asarray(alpha, float) + (np.pi if order % 2 else 0.0)
    gamma = np.arccos(np.cos(angle) / np.sqrt(np.cos(angle) ** 2 + 1 / np.tan(theta_0) ** 2))
    if order == 0:
        x = gamma / (2 * np.sqrt(p / q)) + f_inf
    else:
        x = (gamma - 2 * order * np.pi) / (2 * np.sqrt(p / q)) - f_inf + 2 * ellipk(m)
    sn = ellipj(x, m)[0]
    return 4 * p / (-(q - p + 2) + (q - p + 6) * sn**2)


def _second_crossing(x_up, p_down, metric):
    import jax.numpy as jnp

    return jnp.cos(x_up[:, 2])


def traced_radii(b, alpha, theta_0):
    """(first crossing r, second crossing r or NaN) of the backward rays of plate points."""
    import jax.numpy as jnp

    import metrics
    from geodesic import Beams, DiskStop, LevelSet, Status, Stops, TraceSettings, trace

    b, alpha = np.asarray(b, float), np.asarray(alpha, float)
    n = len(b)
    # observer direction o, plate axes: up = projection of +z, right = o x up ... alpha from down
    o = np.array([np.sin(theta_0), 0.0, np.cos(theta_0)])
    up = np.array([-np.cos(theta_0), 0.0, np.sin(theta_0)])
    right = np.cross(up, o)
    offset = b[:, None] * (np.sin(alpha)[:, None] * right - np.cos(alpha)[:, None] * up)
    pos = DISTANCE * o + offset  # on the straight line of impact b parallel to o
    r = np.linalg.norm(pos, axis=-1)
    th = np.arccos(pos[:, 2] / r)
    ph = np.arctan2(pos[:, 1], pos[:, 0])
    e_r = pos / r[:, None]
    e_th = np.stack([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)], -1)
    e_ph = np.stack([-np.sin(ph), np.cos(ph), 0 * ph], -1)
    # the photon travels along +o (toward the observer); flat covector, then p_r from H = 0
    p_th = r * (e_th @ o)
    p_ph = r * np.sin(th) * (e_ph @ o)
    f = 1 - 2 / r
    p_r = np.sign(e_r @ o) * np.sqrt((1 / f - (p_th**2 + p_ph**2 / np.sin(th) ** 2) / r**2) / f)
    x = np.stack([np.zeros(n), r, th, ph], -1)
    p = np.stack([-np.ones(n), p_r, p_th, p_ph], -1)
    beams = Beams(
        x_up=jnp.asarray(x),
        p_down=jnp.asarray(p),
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )
    second = LevelSet(_second_crossing, direction=+1, status=int(Status.SURFACE), name="second")
    stops = Stops(
        r_escape=2 * DISTANCE, disk=DiskStop(2.0, 10 * DISTANCE, terminal=False), extra=(second,)
    )
    hits = trace(metrics.Schwarzschild(), beams, stops, TraceSettings(beams=False))
    disk = hits.event("disk")
    first = np.asarray(hits.event_x_up)[:, disk, 1]
    status = np.asarray(hits.status)
    second_r = np.where(status == Status.SURFACE, np.asarray(hits.x_up)[:, 1], np.nan)
    return first, second_r


# ------------------------------------------------------------------ the rendered image
#: the render: a static camera at r = 1e6 M, theta = 80 deg (Luminet's distant observer: the
#: ray's asymptote and the camera's line of sight differ by b / r_c < 4e-5 rad, which moves
#: an r = 40 isoradial by < 2e-3 M, 0.005 of the full render's pixel pitch)
RENDER_DISTANCE = 1e6
RENDER_THETA_DEG = 80.0
#: the rendered disk: the preset's inner edge at the ISCO (6 M; the Page-Thorne disk clamps
#: inner_radius to the ISCO), the outer edge moved to 40 M; Luminet's r = 6 isoradial is then
#: the disk's inner edge, not a contour of hit.r, so r = 7 is the innermost compared one
RENDER_DISK = (6.0, 40.0)
ISORADIALS = (7.0, 10.0, 20.0, 30.0)
#: the compared images (order, r) of the quick and the full render; order 0 = primary,
#: 1 = secondary (seen where the primary does not cover it: below the shadow and in the thin
#: ring above it). The secondary r = 7 (full: 0.4 M pixels) and r = 7, 10 (quick: 1.25 M)
#: lie within a pixel of the shadow's edge: no pair of pixel centres brackets them there
RENDER_PAIRS = {
    True: [(0, r) for r in ISORADIALS] + [(1, 20.0), (1, 30.0)],
    False: [(0, r) for r in ISORADIALS] + [(1, 10.0), (1, 20.0), (1, 30.0)],
}


def render_disk(width, height, half_width):
    """The ``schwarzschild_disk`` preset rendered through the public API, seen from
    RENDER_DISTANCE with a horizontal field of +-``half_width`` M in impact parameter."""
    import geodesic
    import scenes

    fov = 2 * float(np.arctan(half_width * np.sqrt(1 - 2 / RENDER_DISTANCE) / RENDER_DISTANCE))
    overrides = [
        f'camera.position=[{RENDER_DISTANCE!r}, "{RENDER_THETA_DEG!r} deg", "0 deg"]',
        'camera.frame="static"',
        'camera.look_at="center"',
        'camera.type="pinhole"',
        f'camera.fov="{fov!r} rad"',
        f"camera.width={width}",
        f"camera.height={height}",
        f"render.escape_radius={2 * RENDER_DISTANCE!r}",
        # the channels come from each pixel's central ray: no beam filtering needed
        "render.beams=false",
        "render.spp=1",
        'disk.inner_radius="isco"',
        f"disk.outer_radius={RENDER_DISK[1]!r}",
        "disk.opacity=1.0",
    ]  # opaque: hit.r is the image seen, the first disk hit
    scene = scenes.load("schwarzschild_disk", overrides)
    return scene, geodesic.render(scene)


def plate_coordinates(camera, x, y):
    """(b, alpha, X, Y) of film positions (x, y) (pixels from the top-left corner) of the
    pinhole camera at rest at r_c (documented projection, scenes/cameras/_kerr_camera.py):
    N ~ forward + X right + Y up, the angle psi from the hole has tan psi = |(X, Y)|, and
    b = r_c sin(psi) / sqrt(1 - 2 / r_c) exactly (a static observer in Schwarzschild);
    alpha = atan2(X, -Y): Luminet's plate angle, 0 straight down (the disk's near side),
    90 deg to the right (+e_phi)."""
    t = np.tan(0.5 * float(camera.fov))
    width, height, r_c = int(camera.width), int(camera.height), float(camera.r)
    big_x = (2 * np.asarray(x) / width - 1) * t
    big_y = (1 - 2 * np.asarray(y) / height) * t * height / width
    b = r_c * np.sin(np.arctan(np.hypot(big_x, big_y))) / np.sqrt(1 - 2 / r_c)
    return b, np.arctan2(big_x, -big_y), big_x, big_y


def crossing_angle(alpha, theta_0):
    """Angle gamma in (0, pi) from the line of sight, in the ray's plane, at which the ray of
    plate angle alpha first meets the equatorial plane (Luminet's cos gamma)."""
    c = np.cos(alpha)
    return np.arccos(c / np.sqrt(c**2 + 1 / np.tan(theta_0) ** 2))


def image_order(b, alpha, big_x, big_y, hit_phi, theta_0):
    """0 (primary), 1 (secondary) or -1 (not told apart) of disk pixels, from the geometry of
    the ray's plane. The plane holds the line of sight and the plate direction
    d = X right + Y up; the backward ray sweeps the angle psi from the camera towards d and
    meets the equator at psi = gamma, gamma + pi, gamma + 2 pi, ... (crossings k = 1, 2, 3),
    so the sign of (hit point . d) is the parity of k. A ray of b > 3 sqrt 3 sweeps
    pi + Darwin's deflection in all, so crossing k exists only if the deflection exceeds
    gamma + (k - 2) pi: k = 1 is certain for odd parity when crossing 3 is impossible, k = 2
    for even parity when crossing 4 is; a captured ray (b < 3 sqrt 3) sweeps < 56 deg
    before r = 6 and meets the disk once."""
    right = np.sin(hit_phi)  # hit point . e_phi at the camera
    up = -np.cos(theta_0) * np.cos(hit_phi)  # hit point . (-e_theta) at the camera
    side = big_x * right + big_y * up
    gamma = crossing_angle(alpha, theta_0)
    with np.errstate(invalid="ignore"):
        deflection = np.where(b > B_CRIT, darwin_deflection(np.maximum(b, B_CRIT)), -np.inf)
    order = np.full(np.shape(b), -1)
    order[(side > 0) & (deflection < gamma + np.pi)] = 0
    order[(side < 0) & (b > B_CRIT) & (deflection < gamma + 2 * np.pi)] = 1
    return order


def _swept_angle(b, u_end, nodes=64):
    """Angle swept by a ray of impact parameter b < 3 sqrt 3 from infinity to u = 1/r = u_end
    (no turning point): integral of b du / sqrt(1 - b^2 u^2 (1 - 2u)), Gauss-Legendre (the
    integrand is analytic on [0, 1/6], its nearest singularity at u = 1/3)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    u = 0.5 * u_end * (x + 1)
    b = np.asarray(b, float)[..., None]
    return 0.5 * u_end * np.sum(w * b / np.sqrt(1 - b**2 * u**2 * (1 - 2 * u)), axis=-1)


def crossing_beyond(b, alpha, theta_0, order, radius):
    """True where the order-n image ray at plate point (b, alpha) meets the plane beyond
    ``radius`` (or not at all). b > 3 sqrt 3: Luminet eq. 13 (:func:`luminet_radius`); b below
    (primary only; eq. 13 needs a periastron): the crossing comes first if the angle swept
    down to r = radius exceeds gamma."""
    b, alpha = np.asarray(b, float), np.asarray(alpha, float)
    out = np.ones(b.shape, bool)
    scattered = b > B_CRIT
    if np.any(scattered):
        with np.errstate(invalid="ignore", divide="ignore"):
            r = luminet_radius(b[scattered], alpha[scattered], theta_0, order)
        out[scattered] = ~(np.isfinite(r) & (r > 0)) | (r > radius)
    captured = ~scattered
    if np.any(captured):
        out[captured] = (
            (_swept_angle(b[captured], 1.0 / radius) > crossing_angle(alpha[captured], theta_0))
            if order == 0
            else True
        )
    return out


def isoradial_points(camera, channels, radius, order, theta_0):
    """Sub-pixel points of the rendered isoradial hit.r = radius of one image order: on every
    horizontal or vertical pair of neighbouring pixel centres that both show that order of the
    disk, with hit.r - radius changing sign, linearly interpolated. Returns their (b, alpha)."""
    import geodesic

    status, hit_r = channels["status"], channels["hit.r"]
    height, width = hit_r.shape
    ys, xs = np.mgrid[0:height, 0:width] + 0.5
    b, alpha, big_x, big_y = plate_coordinates(camera, xs, ys)
    orders = image_order(b, alpha, big_x, big_y, channels["hit.phi"], theta_0)
    good = (status == int(geodesic.Status.DISK)) & (orders == order)
    points = []
    for axis in (0, 1):
        a = (slice(None), slice(None, -1)) if axis else (slice(None, -1), slice(None))
        c = (slice(None), slice(1, None)) if axis else (slice(1, None), slice(None))
        r0, r1 = hit_r[a], hit_r[c]
        pair = good[a] & good[c] & ((r0 - radius) * (r1 - radius) < 0)
        t = (radius - r0[pair]) / (r1[pair] - r0[pair])
        x0, y0 = xs[a][pair], ys[a][pair]
        points.append(np.stack([x0 + t * axis, y0 + t * (1 - axis)], -1))
    xy = np.concatenate(points)
    return plate_coordinates(camera, xy[:, 0], xy[:, 1])[:2]


def luminet_b(alpha, theta_0, order, radius, near, pitch):
    """Luminet's isoradial b(radius, alpha) of one order, the root within +-3 pixel pitches of
    ``near`` (the rendered point), to 1e-7 M; NaN where there is none (the row then fails)."""
    if len(near) == 0:
        return np.zeros(0)
    lo = np.maximum(near - 3 * pitch, B_CRIT * (1 + 1e-12) if order else 0.0)
    hi = near + 3 * pitch

    def beyond(values, which):
        return crossing_beyond(values, alpha[which], theta_0, order, radius)

    return _common.multisect(beyond, lo, hi, tol=1e-7, points=3)


def render_rows(quick):
    """Rows comparing the rendered isoradials with Luminet's; and the points for the figure."""
    # quick: 64 x 32 pixels of 1.25 M; full: 200 x 100 of 0.4 M; +-40 M across (the disk's
    # outer edge), +-20 M high (the far side's top at b ~ 17, the secondary below to ~ 15)
    width, height = (64, 32) if quick else (200, 100)
    scene, image = render_disk(width, height, half_width=RENDER_DISK[1])
    camera = scene.camera
    theta_0 = float(camera.theta)
    channels = {k: np.asarray(image.channels[k]) for k in ("status", "hit.r", "hit.phi")}
    # the pixel pitch in b at the film centre: d b / d X = r_c / sqrt(1 - 2 / r_c)
    pitch = (
        2
        * np.tan(0.5 * float(camera.fov))
        / width
        * float(camera.r)
        / np.sqrt(1 - 2 / float(camera.r))
    )
    rows, found, all_dev = [], [], []
    for order, radius in RENDER_PAIRS[bool(quick)]:
        b, alpha = isoradial_points(camera, channels, radius, order, theta_0)
        b_ref = luminet_b(alpha, theta_0, order, radius, b, pitch)
        dev = (b - b_ref) / pitch
        all_dev.append(dev)
        found += [(order, radius, bb, aa, rr) for bb, aa, rr in zip(b, alpha, b_ref)]
        name = "primary" if order == 0 else "secondary"
        worst = float(np.max(np.abs(dev))) if len(dev) else np.nan
        rows.append(
            _common.row(
                f"render {name} r={radius:g}: max|b-b_L| px ({len(dev)} pts)",
                0.0,
                worst,
                1.0,
                source="Luminet 1979 eq. 13 (closed form; b < 3 sqrt 3: its orbit equation)",
                why=f"contour of hit.r interpolated between neighbouring pixel centres lies within "
                f"1 pixel ({pitch:.3g} M) of the true one; closed form ~1e-7 M; camera at "
                f"1e6 M: < 0.005 px",
            )
        )
    dev = np.concatenate(all_dev)
    rms = float(np.sqrt(np.mean(dev**2))) if len(dev) else np.nan
    rows.append(
        _common.row(
            f"render isoradials: rms (b-b_L) px ({len(dev)} pts)",
            0.0,
            rms,
            1 / np.sqrt(12),
            source="Luminet 1979 eq. 13",
            why="must beat rounding to pixel centres (rms 1/sqrt(12) = 0.29 px of a uniform "
            "offset); the interpolated contour does much better",
        )
    )
    note = (
        f"render: {width} x {height} pixels of {pitch:.3g} M in b, camera at r = "
        f"{RENDER_DISTANCE:g} M, theta = {RENDER_THETA_DEG:g} deg; disk {RENDER_DISK[0]:g}-"
        f"{RENDER_DISK[1]:g} M; max |dev| {np.max(np.abs(dev)):.3f} px, rms {rms:.3f} px"
    )
    return rows, np.array(found), note


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    thetas = [80.0] if quick else [80.0, 60.0]
    alphas = np.radians([0, 90, 180] if quick else [0, 45, 90, 135, 180, 225, 300])
    b_primary = [7.0, 15.0] if quick else [6.0, 8.0, 12.0, 20.0, 30.0]
    b_secondary = [5.4, 6.0] if quick else [5.3, 5.5, 6.0, 7.0]
    rows, points = [], []
    for theta_deg in thetas:
        th = np.radians(theta_deg)
        grid = [(bb, aa, 0) for bb in b_primary for aa in alphas]
        grid += [(bb, aa, 1) for bb in b_secondary for aa in alphas]
        b = np.array([g[0] for g in grid])
        al = np.array([g[1] for g in grid])
        order = np.array([g[2] for g in grid])
        first, second = traced_radii(b, al, th)
        for bb, aa, n, r1, r2 in zip(b, al, order, first, second):
            ours = r1 if n == 0 else r2
            expected = float(luminet_radius(bb, aa, th, n)[0])
            if not np.isfinite(expected) or expected <= 0:
                continue  # no such image at this plate point
            points.append((theta_deg, bb, aa, n, expected, ours))
            rows.append(
                _common.row(
                    f"r of {'primary' if n == 0 else 'secondary'}, theta0={theta_deg:g}, "
                    f"b={bb:g}, alpha={np.degrees(aa):g}",
                    expected,
                    ours,
                    1e-6,
                    relative=True,
                    source="Luminet 1979 eq. 13 (closed form)",
                    why="observer at 1e6 M (bending left beyond ~ b/D^2); rtol 1e-10 trace",
                )
            )
    points = np.array(points)
    more, rendered, note = render_rows(quick)
    rows += more

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 5))
        th = np.radians(thetas[0])
        aa = np.linspace(0, 2 * np.pi, 361)
        for radius in ISORADIALS:
            for n, style in ((0, "-"), (1, "--")):
                bs = []
                for a in aa:
                    grid = np.linspace(5.2 if n else 3 * np.sqrt(3) + 1e-3, 60, 600)
                    rr = luminet_radius(grid, np.full_like(grid, a), th, n)
                    k = np.nonzero((rr[:-1] - radius) * (rr[1:] - radius) < 0)[0]
                    bs.append(grid[k[0]] if len(k) else np.nan)
                bs = np.array(bs)
                ax.plot(bs * np.sin(aa), -bs * np.cos(aa), style, lw=0.8)
        sel = points[:, 0] == thetas[0]
        p = points[sel]
        ax.plot(p[:, 1] * np.sin(p[:, 2]), -p[:, 1] * np.cos(p[:, 2]), "k.")
        for n, colour in ((0, "tab:red"), (1, "tab:blue")):
            q = rendered[rendered[:, 0] == n] if len(rendered) else np.zeros((0, 5))
            ax.plot(
                q[:, 2] * np.sin(q[:, 3]),
                -q[:, 2] * np.cos(q[:, 3]),
                ".",
                ms=1.5,
                color=colour,
                label=f"render, {'primary' if n == 0 else 'secondary'}",
            )
        ax.legend(fontsize=7, loc="upper right")
        ax.set_aspect("equal")
        ax.set_title(f"isoradials r = 7, 10, 20, 30 M (theta0 = {thetas[0]:g} deg)", fontsize=9)
        return fig

    return check.finish(
        rows, draw=draw, notes=[note], data={"points": points, "rendered": rendered}
    )


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
