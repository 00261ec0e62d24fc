"""Rendered black-hole images against independent numbers (Synge 1966; DNGR Figs. 4, 15; BPT72).

G = c = M = 1, Boyer-Lindquist (t, r, theta, phi). Frames are tiny (the engine costs 2-10 ms
per beam on a laptop core): every check here reads the lensing-map channels or the colour of a
frame of at most a few hundred pixels. Pinhole film geometry (scenes/cameras/_kerr_camera.py):
pixel (i, j) has its centre at film (i + 1/2, j + 1/2), X = (2 x / W - 1) tan(fov / 2) to the
right, Y = (1 - 2 y / H) tan(fov / 2) H / W up, so with odd W and H the central row and column
look exactly along the camera's horizontal and vertical planes through the hole.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import metrics
from geodesic.ode._status import Status
from geodesic.rendering._film import read_exr
from geodesic.rendering._render import render
from scenes._loader import load
from scenes.cli import main
from scenes.skies._constant import ConstantSky
from scenes.skies._stars import StarSky, build_star_index

#: the lensing-map channels (docs/architecture.md, "EXR channels"), beside R, G, B
LENSING_CHANNELS = (
    "status",
    "sky.theta",
    "sky.phi",
    "beam.major",
    "beam.minor",
    "beam.angle",
    "magnification",
    "redshift",
    "hit.r",
    "hit.phi",
    "steps",
    "constraint",
)
PRESETS = ("gargantua", "gargantua_physical", "dngr_fig4", "dngr_fig13", "schwarzschild_disk")


def _scene(
    spin,
    *,
    r=10.0,
    theta="90 deg",
    frame="zamo",
    fov="90 deg",
    width=31,
    height=31,
    sky=None,
    disk=None,
    render_table=None,
):
    tree = {
        "spacetime": {"type": "kerr", "spin": spin},
        "camera": {
            "type": "pinhole",
            "position": [r, theta, "0 deg"],
            "frame": frame,
            "fov": fov,
            "width": width,
            "height": height,
        },
        "sky": sky or {"type": "constant", "radiance": [1.0, 1.0, 1.0]},
        "render": {"spp": 1, **(render_table or {})},
    }
    if disk is not None:
        tree["disk"] = disk
    return load(tree)


def _channels(scene):
    return {name: np.asarray(values) for name, values in render(scene).channels.items()}


def _pixel_centres(width, height):
    x, y = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    return np.stack([x, y], axis=-1)


def _edges(horizon, angles):
    """(left, right) edges of the single run of horizon pixels along a line: the midpoints
    between the outermost horizon centres and their sky neighbours, and the local pitches."""
    inside = np.flatnonzero(horizon)
    assert inside.size and np.all(np.diff(inside) == 1), horizon  # one connected run
    lo, hi = inside[0], inside[-1]
    assert 0 < lo and hi < horizon.size - 1, "the shadow must fit in the frame"
    left = 0.5 * (angles[lo] + angles[lo - 1])
    right = 0.5 * (angles[hi] + angles[hi + 1])
    return (left, angles[lo] - angles[lo - 1]), (right, angles[hi + 1] - angles[hi])


def _equatorial_edge_angle(b, r, a):
    """Angle (rad, signed: + to the image's right, +e_phi) from the hole's direction at which a
    ZAMO camera at (r, 90 deg) sees the equatorial photon of axial momentum b (p_t = -1):
    DNGR (A.11) with n_theta = 0, b = E_F varpi n_phi, E_F = 1 / (alpha + omega varpi n_phi),
    solved for n_phi = b alpha / (varpi (1 - b omega)); the look direction is -n."""
    q = metrics.kerr_lapse_shift(np.asarray(r, dtype=np.float64), np.asarray(math.pi / 2), a)
    n_phi = b * float(q.alpha) / (float(q.varpi) * (1.0 - b * float(q.omega)))
    return math.asin(-n_phi)


# ------------------------------------------------------------------------------ the shadow


def _strip(spin, frame, n, along, r_c=10.0, view_deg=90.0):
    """(status, angular distance of the pixel centres from the hole's direction, signed by
    the film coordinate along the strip) of the central row (``along = "row"``: an n x 1
    frame) or of the two central columns (``"column"``: 2 x n, X = +-1/2 pitch) of an n x n
    (n odd) frame with a ``view_deg`` field of view: the same pixel centres at 1/n of the
    cost (pixels are independent). The column is taken half a pixel off the meridian plane
    because rays exactly in it cross the axis theta = 0, where their beams are singular in
    Boyer-Lindquist (see test_beams_exactly_through_the_axis_match_their_neighbours)."""
    half = math.tan(math.radians(view_deg) / 2)
    width, height = (n, 1) if along == "row" else (2, n)
    fov = 2.0 * math.atan(half * width / n)  # the horizontal field of the strip
    status = _channels(
        _scene(spin, r=r_c, frame=frame, fov=f"{fov!r} rad", width=width, height=height)
    )["status"]
    film = (2.0 * (np.arange(n) + 0.5) / n - 1.0) * half
    offset = 0.0 if along == "row" else half / n
    distance = np.sign(film) * np.arctan(np.hypot(film, offset))
    if along == "row":
        return status[0], distance
    # bottom up, so that the distance grows towards +Y (up); both columns
    return status[::-1].T, distance


def test_shadow_has_synge_radius_at_a0_and_a_flat_left_edge_at_a0999():
    n = 31
    r_c = 10.0

    # a = 0, static camera (= ZAMO at a = 0): Synge, sin psi = (3 sqrt 3 / r) sqrt(1 - 2 / r)
    psi = math.asin(3.0 * math.sqrt(3.0) / r_c * math.sqrt(1.0 - 2.0 / r_c))
    assert math.isclose(math.degrees(psi), 27.694561, abs_tol=1e-6)  # synge_shadow.csv
    row, angles = _strip(0.0, "static", n, "row", r_c)
    columns, column_angles = _strip(0.0, "static", n, "column", r_c)
    for line, along in ((row, angles), (columns[0], column_angles), (columns[1], column_angles)):
        (left, pitch_l), (right, pitch_r) = _edges(line == int(Status.HORIZON), along)
        # within a pixel: the edge estimate (midpoint of the last horizon and first sky
        # centres) is within one local pixel pitch of Synge's radius on both sides
        assert abs(-left - psi) <= pitch_l, (math.degrees(left), math.degrees(psi))
        assert abs(right - psi) <= pitch_r, (math.degrees(right), math.degrees(psi))

    # a = 0.999, ZAMO camera: along the central (equatorial) row the edges are the prograde
    # and retrograde circular photon orbits, b = b_o(r_1) = +2.078 (flat edge) and
    # b = b_o(r_2) = -6.998 (round edge), DNGR (A.5, A.6)
    a = 0.999
    r1 = 2.0 * (1.0 + math.cos(2.0 / 3.0 * math.acos(-a)))
    r2 = 2.0 * (1.0 + math.cos(2.0 / 3.0 * math.acos(a)))
    b_pro = float(metrics.spherical_photon_orbit(np.asarray(r1), a)[0])
    b_retro = float(metrics.spherical_photon_orbit(np.asarray(r2), a)[0])
    assert math.isclose(b_pro, 2.0781, abs_tol=1e-3) and math.isclose(
        b_retro, -6.9982, abs_tol=1e-3
    )
    expected_left = _equatorial_edge_angle(b_pro, r_c, a)
    expected_right = _equatorial_edge_angle(b_retro, r_c, a)
    row, angles = _strip(a, "zamo", n, "row", r_c)
    (left, pitch_l), (right, pitch_r) = _edges(row == int(Status.HORIZON), angles)
    assert expected_left < 0 < expected_right  # the flat (prograde) edge is on the left
    assert abs(left - expected_left) <= pitch_l, (math.degrees(left), math.degrees(expected_left))
    assert abs(right - expected_right) <= pitch_r, (
        math.degrees(right),
        math.degrees(expected_right),
    )
    # the left edge is much nearer the hole's direction than the right one (the D shape)
    assert -left < 0.5 * right


# ------------------------------------------------------------------------------ redshift


def _keplerian_g(r, b, camera_ratio, a):
    """Closed form (docs/theory/redshift.md; BPT72 2.12-2.16):
    g = (f_c / f') / (u^t (1 - Omega b))."""
    r32 = r**1.5
    omega = 1.0 / (r32 + a)
    u_t = (r32 + a) / (r**0.75 * np.sqrt(r32 - 3.0 * np.sqrt(r) + 2.0 * a))
    return camera_ratio / (u_t * (1.0 - omega * b))


def test_a_render_reports_the_compiling_it_waited_for(empty_compile_cache):
    # compile_seconds comes from jax's compile events, its tracing workers' included; the
    # caches are dropped first (the on-disk one is empty), so this render compiles at least its
    # shading here: more than nothing, never more than the render took; the same frame again
    # compiles nothing new
    jax.clear_caches()
    scene = load("schwarzschild_disk", overrides=["camera.width=16", "camera.height=9"])
    first = render(scene).metadata
    assert 0.1 < first["compile_seconds"] <= first["render_seconds"]
    second = render(scene).metadata
    assert second["compile_seconds"] < 0.1 * first["compile_seconds"]


@pytest.mark.slow
def test_redshift_channel_is_keplerian_g_and_dngr_factors_at_a06():
    # the gargantua preset's geometry (DNGR Fig. 15: a = 0.6, camera r_c = 74.1 at 86.57 deg)
    width, height = 24, 13
    scene = load("gargantua", overrides=[f"camera.width={width}", f"camera.height={height}"])
    scene = dataclasses.replace(scene, sky=ConstantSky(radiance=(0.0, 0.0, 0.0)))
    channels = _channels(scene)
    disk = channels["status"] == int(Status.DISK)
    assert disk.sum() > 30
    xy = jnp.asarray(_pixel_centres(width, height)[disk])
    b, _ = scene.camera.constants(xy)
    camera_ratio = np.asarray(scene.camera.frequency_ratio(xy))
    expected = _keplerian_g(channels["hit.r"][disk], np.asarray(b), camera_ratio, 0.6)
    # 1e-6: b and p_t are conserved exactly by the Hamiltonian flow (no phi, t dependence);
    # what is left is the hit radius, located to ~1e-10 M
    np.testing.assert_allclose(channels["redshift"][disk], expected, rtol=1e-6)
    assert np.all(channels["redshift"][~disk] == 1.0)  # no emission hit: g = 1

    # DNGR section 4.2 (Fig. 15): "frequency factors ~1.5 (left) and ~0.4 (right)". The
    # factors of the two sides are the extremes of g over the disk's primary image (the
    # approaching side is on the left, where +e_phi of the hole's rotation comes from).
    g = np.where(disk, channels["redshift"], np.nan)
    left, right = np.nanmax(g[:, : width // 2]), np.nanmin(g[:, width // 2 :])
    assert np.unravel_index(np.nanargmax(g), g.shape)[1] < width // 2
    # 1.5 and 0.4 are quoted to one digit: +-0.15 and +-0.1, and the frame samples the disk
    # at 24 pixels, so its extreme pixels lie near but not exactly at the extreme radius
    assert abs(left - 1.5) < 0.15, left
    assert abs(right - 0.4) < 0.1, right


# ------------------------------------------------------------------------------ star flux


@pytest.mark.slow
def test_star_flux_is_kept_by_a_far_schwarzschild_lens():
    """a = 0, camera at r = 1e4 looking at the hole; stars 5.5-9 pixel pitches away from it
    (>= 5 Einstein radii, theta_E = sqrt(4 M / r_c) = 1.15 deg) in a 40 deg frame: their
    point-lens magnification is 1 + 2 / u^4 < 1.003. The image's total flux, sum over pixels
    of L Omega_pixel, must equal sum F mu (stars module docstring (a)) to 2 %."""
    # even width: no pixel column lies exactly in the meridian plane (axis beams: xfail)
    width, height = 24, 17
    r_c = 1e4
    scene = _scene(
        0.0,
        r=r_c,
        theta="90 deg",
        frame="static",
        fov="40 deg",
        width=width,
        height=height,
        render_table={"escape_radius": 1e6},
    )
    camera = scene.camera
    # star positions: off-centre film points (fractional pixels, deliberately not centred)
    film = np.array(
        [
            [5.3, 4.7],
            [19.8, 5.2],
            [6.6, 12.1],
            [18.2, 12.9],
            [12.4, 2.9],
            [12.9, 14.3],
            [3.7, 8.6],
            [20.6, 8.1],
        ]
    )
    look, _, _ = camera.camera_direction(jnp.asarray(film))
    # flat map camera legs (r, theta, phi)-hat at (r_c, 90 deg, 0) -> Cartesian (x, -z, y);
    # the backward ray leaves along the look direction, bent by < 4 M / b = 4e-3 rad
    look = np.asarray(look)
    cartesian = np.stack([look[:, 0], look[:, 2], -look[:, 1]], axis=-1)
    theta = np.arccos(np.clip(cartesian[:, 2], -1, 1))
    phi = np.mod(np.arctan2(cartesian[:, 1], cartesian[:, 0]), 2 * math.pi)
    rng = np.random.default_rng(3)
    flux = rng.uniform(0.5, 2.0, (len(film), 3)) * 1e-3
    sky = StarSky(count=len(film), index=build_star_index(theta, phi, flux))
    channels = _channels(dataclasses.replace(scene, sky=sky))
    omega_pixel = np.asarray(camera.pixel_solid_angle(jnp.asarray(_pixel_centres(width, height))))
    total = np.stack([(channels[c] * omega_pixel).sum() for c in "RGB"])
    # each star's magnification from the channel at its pixel (~1 here)
    pixel = np.floor(film).astype(int)
    mu = channels["magnification"][pixel[:, 1], pixel[:, 0]]
    assert np.all(np.abs(mu - 1.0) < 3e-3), mu  # point lens, u >= 5: 1 + 2/u^4
    expected = (flux * mu[:, None]).sum(axis=0)
    # 2 %: DNGR A.3's design goal for a star's summed brightness (grid ripple 0.7 % at
    # sigma = 0.6 px, plus the pinhole's varying pixel size across a filter)
    np.testing.assert_allclose(total, expected, rtol=0.02)
    assert np.all(channels["status"] == int(Status.SKY))  # the shadow is 0.03 deg: unseen


# ------------------------------------------------------------------------------ the poles


def test_camera_near_the_axis_has_no_nan_and_no_seam():
    """theta_c = 1 deg, a = 0.9, ZAMO at r = 12 looking at the hole: the rays of the two
    central columns pass over the axis above the hole, on either side of it (the even width
    puts the camera's meridian plane between them; rays exactly in it: the axis tests
    below). The frame is the 6 central columns of a 22 x 21, 90 deg view. All channels must
    be finite, every ray must end on the sky or the horizon, and the maps must be smooth
    across the axis: no fold of theta, no jump of phi, no kink in the beam."""
    width, height = 6, 21
    fov = 2.0 * math.atan(math.tan(math.radians(45.0)) * width / 22)
    scene = _scene(
        0.9, r=12.0, theta="1 deg", frame="zamo", fov=f"{fov!r} rad", width=width, height=height
    )
    channels = _channels(scene)
    for name in LENSING_CHANNELS + ("R", "G", "B"):
        assert np.all(np.isfinite(channels[name])), name
    status = channels["status"]
    assert set(np.unique(status)) <= {int(Status.SKY), int(Status.HORIZON)}, status
    theta, phi = channels["sky.theta"], channels["sky.phi"]
    direction = np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )
    step = np.linalg.norm(np.diff(direction, axis=1), axis=-1)  # (rows, 5) along each row
    rows = np.all(status == int(Status.SKY), axis=1)
    assert rows.sum() >= 8  # sky rows above and below the shadow
    across = step[rows, 2]  # between the two columns either side of the meridian plane
    beside = np.minimum(step[rows, 1], step[rows, 3])  # the next pairs out
    # a seam (theta folded the wrong way, phi off by pi) would be a step of order 1 rad; a
    # smooth map has equal steps to first order: a factor 1.5 leaves room for its curvature
    assert np.all(across <= 1.5 * beside + 1e-9), np.stack([across, beside])
    # mirror symmetry about the meridian plane fails only by frame dragging (a = 0.9 at r =
    # 12 and 1 deg from the axis: omega varpi ~ 2e-4), amplified next to the shadow's edge
    # where the map is steep (1.1e-2 rad seen there, 1e-3 elsewhere): the two columns next to
    # the axis see sky points at the same theta to 3e-2 rad, 1/100 of a fold (pi)
    np.testing.assert_allclose(theta[rows, 2], theta[rows, 3], atol=3e-2)
    for name in ("beam.major", "magnification"):
        values = channels[name][rows]
        # the beam is mirror-symmetric across the axis (to frame dragging): a seam (one side
        # folded or its deviation vectors flipped) breaks that. Not a second difference:
        # rays over the axis image the near-caustic around the opposite pole, so the beam
        # really peaks there (x1.4 from one column to the next beside the shadow). 5 % for the
        # beam; 15 % for the magnification, which is ~15 beside a critical curve, where the
        # frame-dragging asymmetry is amplified (11 % seen there, < 1 % elsewhere)
        rtol = 0.05 if name == "beam.major" else 0.15
        np.testing.assert_allclose(values[:, 2], values[:, 3], rtol=rtol, err_msg=name)
        np.testing.assert_allclose(values[:, 1], values[:, 4], rtol=rtol, err_msg=name)


@functools.cache
def _axis_strip():
    """The 3 central columns (1 pixel pitch apart) of a 31 x 31, 90 deg frame, a = 0, static
    camera at r = 10: the middle column lies exactly in the meridian plane phi = 0, pi, so
    its sky rays pass over the poles; its neighbours are mirror images of each other."""
    n = 31
    fov = 2.0 * math.atan(3.0 / n)
    channels = _channels(_scene(0.0, r=10.0, frame="static", fov=f"{fov!r} rad", width=3, height=n))
    film = 2.0 * (np.arange(n) + 0.5) / n - 1.0  # tan(45 deg) = 1: film Y of each row
    return {name: values[::-1].T for name, values in channels.items()}, np.arctan(film)


@pytest.mark.slow
def test_rays_exactly_through_the_axis_end_where_their_neighbours_do():
    """The middle column's rays cross the axis (the renderer's Mino flow carries them over
    it). They end on the sky or the horizon like their neighbours, with Synge's edge, in the
    meridian plane, and where the central row's rays (which never near the axis) end, turned
    by 90 deg about the camera's radial direction (a = 0: spherical symmetry), to 1e-6 rad."""
    channels, angles = _axis_strip()
    status = channels["status"]
    assert set(np.unique(status)) <= {int(Status.SKY), int(Status.HORIZON)}, status
    np.testing.assert_array_equal(status[1], status[0])  # same statuses as the neighbours
    np.testing.assert_array_equal(status[1], status[2])
    # Synge: sin psi = (3 sqrt 3 / r) sqrt(1 - 2 / r), edge within one local pixel pitch
    psi = math.asin(3.0 * math.sqrt(3.0) / 10.0 * math.sqrt(1.0 - 2.0 / 10.0))
    (left, pitch_l), (right, pitch_r) = _edges(status[1] == int(Status.HORIZON), angles)
    assert abs(-left - psi) <= pitch_l and abs(right - psi) <= pitch_r, (left, right, psi)

    sky = status[1] == int(Status.SKY)
    theta, phi = channels["sky.theta"], channels["sky.phi"]
    direction = np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
    )  # (3, rows, 3)
    middle = direction[1, sky]
    # in the meridian plane: y = 0 to rounding (phi is 0 or pi)
    np.testing.assert_allclose(middle[:, 1], 0.0, atol=1e-9)
    # the neighbours are mirror images (y -> -y) of each other at a = 0, to rounding
    mirrored = direction[2, sky] * np.array([1.0, -1.0, 1.0])
    np.testing.assert_allclose(direction[0, sky], mirrored, atol=1e-9)
    # the independent number: at a = 0 the middle column is the central row turned by 90 deg
    # about the camera's radial direction (spherical symmetry), and the central row's rays
    # stay in the equatorial plane, far from the axis. Pixel j of the column (film Y) and
    # pixel j of the row (film X) look at the same angle from the hole; the turn is +-90 deg
    # (the film's handedness), one sign for all rows. 1e-6 rad: the renderer's tolerances
    # keep sky directions within 3e-7 rad of a tight reference (geodesic/rays/_trace.py)
    n = status.shape[1]
    fov = 2.0 * math.atan(1.0)
    row = _channels(_scene(0.0, r=10.0, frame="static", fov=f"{fov!r} rad", width=n, height=1))
    assert np.array_equal(row["status"][0], status[1])
    row_direction = np.stack(
        [
            np.sin(row["sky.theta"][0]) * np.cos(row["sky.phi"][0]),
            np.sin(row["sky.theta"][0]) * np.sin(row["sky.phi"][0]),
            np.cos(row["sky.theta"][0]),
        ],
        axis=-1,
    )[sky]
    errors = []
    for sign in (1.0, -1.0):
        for order in (slice(None), slice(None, None, -1)):  # film Y up vs X right
            candidate = row_direction[order]
            turned = np.stack(
                [candidate[:, 0], sign * candidate[:, 2], -sign * candidate[:, 1]], axis=-1
            )
            errors.append(np.max(np.linalg.norm(middle - turned, axis=-1)))
    assert min(errors) < 1e-6, errors


@pytest.mark.slow
def test_beams_exactly_through_the_axis_match_their_neighbours():
    """The middle column's beam (ellipse, magnification) equals its neighbours' to first
    order: they are mirror images, and the map is smooth across the meridian plane. (The
    deviation vectors of a ray exactly through the axis are singular in Boyer-Lindquist;
    such beams are traced as offset rays, geodesic.rays._axis_beams; before that this column had
    beam.major up to 7e2 rad and magnification 1e-5.)"""
    channels, _ = _axis_strip()
    sky = channels["status"][1] == int(Status.SKY)
    for name in ("beam.major", "magnification"):
        values = channels[name][:, sky]
        # 30 %: the neighbours are a pixel away where the map is steep (the near-pole
        # caustic), so first-order equality is loose; a garbage beam is off by 1e2-1e5
        np.testing.assert_allclose(values[1], 0.5 * (values[0] + values[2]), rtol=0.3, err_msg=name)


# ------------------------------------------------------------------------------ filtering


def _psnr(image, reference):
    mse = np.mean((image - reference) ** 2)
    return 10.0 * math.log10(np.max(reference) ** 2 / mse)


@pytest.mark.slow
def test_beams_at_1spp_beat_point_sampling_on_dngr_fig4():
    """dngr_fig4 at 32 x 16, the issue's numbers: 1 spp beams against a 256 spp point-sampled
    reference (131 k rays; ~4 min of the test's ~9 on the shared 2-core machine, most of the
    rest compilation), rivals 1 spp and 16 spp point-sampled. The beam image must be nearer
    the reference (PSNR) than 1 spp point sampling, and no worse than 16 spp.

    Measured (this machine): beams 23.4 dB, point 1 spp 9.0 dB, point 16 spp 22.6 dB (16 spp
    against a reference of the same seed; the reference here has its own seed, so its 256
    samples are independent of the rivals')."""
    width, height = 32, 16
    size = [f"camera.width={width}", f"camera.height={height}"]

    def rgb(spp, beams, seed=0):
        scene = load(
            "dngr_fig4",
            overrides=size
            + [f"render.spp={spp}", f"render.seed={seed}", f"render.beams={str(beams).lower()}"],
        )
        c = _channels(scene)
        return np.stack([c["R"], c["G"], c["B"]], axis=-1)

    # the reference's noise: its PSNR against the rivals must not be limited by it. A 256 spp
    # mean has 1/16 of the 16 spp image's noise variance, so it caps the 16 spp score ~0.3 dB
    # below its true value: small beside the margins measured above
    reference = rgb(256, False, seed=1)
    psnr_beam = _psnr(rgb(1, True), reference)
    psnr_point_1 = _psnr(rgb(1, False), reference)
    psnr_point_16 = _psnr(rgb(16, False), reference)
    assert psnr_beam > psnr_point_1, (psnr_beam, psnr_point_1)
    assert psnr_beam >= psnr_point_16, (psnr_beam, psnr_point_16)


# ------------------------------------------------------------------------------ the CLI


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS)
def test_cli_renders_each_preset_with_all_lensing_channels(tmp_path, preset):
    out = tmp_path / f"{preset}.exr"
    code = main(
        ["render", preset, "-o", str(out), "--width", "16", "--height", "9", "-q", "--no-preview"]
    )
    assert code == 0
    channels, header = read_exr(out)
    assert set(LENSING_CHANNELS + ("R", "G", "B")) <= set(channels), sorted(channels)
    for name in LENSING_CHANNELS + ("R", "G", "B"):
        assert channels[name].shape == (9, 16)
        assert np.all(np.isfinite(channels[name])), name
    status = channels["status"]
    # every preset looks at its hole: the shadow is in the frame, and the disk where there is one
    assert np.any(status == int(Status.HORIZON))
    has_disk = preset != "dngr_fig4"
    assert np.any(status == int(Status.DISK)) == has_disk
    assert "scene" in header
