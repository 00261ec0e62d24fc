"""The Kerr camera (DNGR appendix A.1): regression vectors, frames, null condition, aberration,
projections and solid angles. G = c = M = 1; DNGR = James et al. 2015, CQG 32 065001."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from metrics import Kerr, photon_orbit_radius, spherical_photon_orbit
from scenes import load
from scenes._registry import names
from scenes.cameras._camera_frames import (
    aberrate,
    dngr_camera_basis,
    doppler_factor,
    relative_speed,
    sky_direction,
)
from scenes.cameras._kerr_camera import KerrCamera

# regression rows of an independent DNGR A.1 implementation:
# (a, r_c, theta_c, frame, theta_cs, phi_cs, b, q, f_c/f', p_r, p_theta).
# Row 2's beta = 0.408196 is the circular-orbit speed (A.7) rounded to 6 digits; its 1e-8 digits
# need the unrounded speed, so it is built as the "circular-orbit" camera.
REGRESSION_ROWS = [
    (
        0.999,
        6.03,
        math.pi / 2,
        "zamo",
        1.2,
        0.9,
        -5.747223701,
        7.849580900,
        1.282237172,
        -0.890608720,
        2.801710353,
    ),
    (
        0.999,
        6.03,
        math.pi / 2,
        "circular-orbit",
        1.2,
        0.9,
        -3.543121150,
        12.789911854,
        1.636737014,
        -1.136835126,
        3.576298625,
    ),
    (
        0.6,
        10.0,
        1.2,
        "zamo",
        2.0,
        2.5,
        -5.720743971,
        26.847861375,
        1.125519265,
        0.914854285,
        -4.684919682,
    ),
    (
        0.9,
        8.0,
        1.0,
        "zamo",
        1.7,
        -0.6,
        4.315238191,
        8.817888119,
        1.136391697,
        -1.066988990,
        -1.173504390,
    ),
    (
        0.0,
        10.0,
        math.pi / 2,
        "zamo",
        1.3,
        1.0,
        -9.065089516,
        8.944452914,
        1.118033989,
        -0.650765887,
        2.990727824,
    ),
]


#: one compile per camera structure (frame, projection, look_at) instead of op-by-op dispatch
_beams = jax.jit(lambda cam, xy: cam.beams(xy))


def _jitted(method):
    """``cam.method(*args)`` compiled (the camera is a pytree argument)."""
    return jax.jit(lambda cam, *args: getattr(cam, method)(*args))


_direction, _fido, _momentum = (
    _jitted(m) for m in ("camera_direction", "_fido_direction", "momentum")
)
_solid_angle, _radius, _frequency = (
    _jitted(m) for m in ("pixel_solid_angle", "pixel_radius", "frequency_ratio")
)


def _pixels(cam, n=7):
    """An n x n grid of film positions spread over the whole image (centres and edges)."""
    xs = np.linspace(0.0, cam.width, n)
    ys = np.linspace(0.0, cam.height, n)
    return jnp.asarray(np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2))


CAMERAS = [
    KerrCamera(
        r=6.03,
        spin=0.999,
        frame="circular-orbit",
        projection="equirectangular",
        width=64,
        height=32,
    ),
    KerrCamera(r=2.6, spin=0.999, frame="static", fov=math.radians(120), width=40, height=30),
    KerrCamera(
        r=8.0,
        theta=1.0,
        spin=0.9,
        speed=0.7,
        direction=(0.3, -0.5, 0.2),
        look_at="direction",
        look_direction=(0.2, 1.0, -0.4),
        width=30,
        height=20,
    ),
    KerrCamera(
        r=10.0, theta=0.4, spin=0.0, frame="zamo", projection="equirectangular", width=20, height=10
    ),
]


# ------------------------------------------------------------------------ regression rows
@pytest.mark.parametrize("row", REGRESSION_ROWS)
def test_regression_table(row):
    a, r, theta, frame, theta_cs, phi_cs, b_ref, q_ref, f_ref, p_r_ref, p_theta_ref = row
    cam = KerrCamera(r=r, theta=theta, spin=a, frame=frame)

    @jax.jit
    def evaluate(cam, theta_cs, phi_cs):
        beams = cam.beams_from_sky_angles(theta_cs, phi_cs)
        return (
            beams,
            *cam.constants_of(beams.p_down),
            cam.frequency_ratio_from_sky_angles(theta_cs, phi_cs),
        )

    beams, b, q, f = evaluate(cam, jnp.asarray([theta_cs]), jnp.asarray([phi_cs]))
    # the table prints 9-10 significant digits: 1e-8 absolute covers the rounding (<= 5e-10)
    # plus the transcription of inputs, and fails on any formula slip
    for got, want in [
        (b, b_ref),
        (q, q_ref),
        (f, f_ref),
        (beams.p_down[:, 1], p_r_ref),
        (beams.p_down[:, 2], p_theta_ref),
    ]:
        assert abs(float(got[0]) - want) < 1e-8
    assert float(beams.p_down[0, 0]) == -1.0


def test_circular_orbit_and_fig12_speeds():
    beta_6, b_hat = KerrCamera(r=6.03, spin=0.999, frame="circular-orbit").velocity()
    assert abs(float(beta_6) - 0.408196) < 5e-7  # DNGR A.7, printed to 6 decimals
    assert np.allclose(b_hat, [0.0, 0.0, 1.0])
    beta_geo = KerrCamera(r=2.6, spin=0.999, frame="circular-orbit").velocity()[0]
    beta_static = KerrCamera(r=2.6, spin=0.999, frame="static").velocity()[0]
    # DNGR Fig. 12 quotes 4 digits (0.546c, 0.813c; a reimplementation gives 0.5464, -0.8133): 5e-5
    assert abs(float(beta_geo) - 0.5464) < 5e-5
    assert abs(float(relative_speed(beta_static, beta_geo)) + 0.8133) < 5e-5
    assert abs(float(relative_speed(0.0, beta_geo)) + 0.5464) < 5e-5  # the ZAMO camera
    # the static observer has dphi/dt = 0: its 4-velocity's u^phi vanishes (to rounding)
    u_static = KerrCamera(r=2.6, spin=0.999, frame="static").four_velocity()
    assert abs(float(u_static[3])) < 1e-12 * float(u_static[0])


# ------------------------------------------------------------------------- null condition
@pytest.mark.parametrize("cam", CAMERAS)
def test_null_condition_of_beams(cam):
    metric = Kerr(mass=1.0, spin=cam.spin)
    beams = _beams(cam, _pixels(cam))
    hamiltonian = _jitted("hamiltonian")
    h = hamiltonian(metric, beams.x_up, beams.p_down)
    assert bool(jnp.all(jnp.isfinite(beams.dp_down)))
    assert float(jnp.max(jnp.abs(h))) < 1e-12  # |p| ~ 1-10: H = 0 to rounding
    assert float(jnp.max(jnp.abs(beams.dp_down[..., 0]))) == 0.0  # p_t = -1 for every ray
    assert float(jnp.max(jnp.abs(beams.dx_up))) == 0.0

    # H(p + eps dp) = O(eps^2): halving eps must quarter it (order 2 to 2%), never halve it
    def h_at(eps):
        x_up = jnp.broadcast_to(beams.x_up[:, None, :], beams.dp_down.shape)
        return hamiltonian(metric, x_up, beams.p_down[:, None, :] + eps * beams.dp_down)

    h_1, h_2 = h_at(1e-3), h_at(5e-4)
    ratio = h_1 / h_2
    big = jnp.abs(h_1) > 1e-10  # where the O(eps^2) term is above rounding
    assert bool(jnp.all(jnp.abs(ratio[big] - 4.0) < 0.08))
    assert float(jnp.max(jnp.abs(h_1))) < 1e-4  # and it is small: |dp| eps^2 scale


def test_fido_tetrad_gives_same_momentum():
    """Independent route: p^mu = E_F (e_0 + n_F^i e_i) with the metric's Gram-Schmidt ZAMO
    tetrad, lowered with g_dd, against the closed form (A.11); also f = -p . u_camera."""
    cam = CAMERAS[2]
    metric = Kerr(mass=1.0, spin=cam.spin)

    @jax.jit
    def routes(cam, pixel_xy):
        look = cam.camera_direction(pixel_xy)[0]
        n_fido, _ = cam._fido_direction(look)
        x_up = cam.position_up()
        tetrad = metric.zamo_tetrad(x_up)  # rows: legs in coordinate components
        p_up_unnormalised = tetrad[0][None, :] + jnp.einsum("bi,ij->bj", n_fido, tetrad[1:])
        p_down = jnp.einsum("ij,bj->bi", metric.g_dd(x_up), p_up_unnormalised)
        u_up = cam.four_velocity()
        return (
            p_down / -p_down[:, :1],
            cam.momentum(look),
            u_up @ metric.g_dd(x_up) @ u_up,
            -jnp.einsum("bi,i->b", cam.momentum(look), u_up),
            cam._frequency_ratio_of(look),
        )

    p_tetrad, p_closed, u_norm, f_from_u, f_closed = routes(cam, _pixels(cam, 5))
    assert np.allclose(p_tetrad, p_closed, rtol=0, atol=1e-12)  # energy at infinity 1 both
    assert abs(float(u_norm) + 1.0) < 1e-12  # unit timelike
    assert np.allclose(f_closed, f_from_u, rtol=1e-12, atol=0)


# ------------------------------------------------------------------------------ aberration
def test_aberration_matches_dngr_a9_and_limits():
    rng = np.random.default_rng(1)
    b_hat = rng.normal(size=(50, 3))
    b_hat /= np.linalg.norm(b_hat, axis=-1, keepdims=True)
    theta_cs, phi_cs = rng.uniform(0, math.pi, 50), rng.uniform(0, 2 * math.pi, 50)
    beta = rng.uniform(-0.95, 0.95, 50)
    aberrate_jit = jax.jit(aberrate)
    big_n = np.asarray(jax.jit(sky_direction)(theta_cs, phi_cs))  # on DNGR's (e_x, e_y, e_z)
    assert np.allclose(big_n[:, 2], np.cos(theta_cs), atol=1e-15)
    # (A.9) literally (numpy), then (A.10) to the triad, against the vector form on the triad
    nx, ny, nz = big_n[:, 0], big_n[:, 1], big_n[:, 2]
    s = np.sqrt(1 - beta**2) / (1 - beta * ny)
    n_f_xyz = np.stack([-s * nx, (-ny + beta) / (1 - beta * ny), -s * nz], axis=-1)
    basis = np.asarray(jax.jit(dngr_camera_basis)(b_hat))
    want = np.einsum("bij,bj->bi", basis, n_f_xyz)
    n_cam = -np.einsum("bij,bj->bi", basis, big_n)
    got = np.asarray(aberrate_jit(n_cam, b_hat, beta))
    assert np.allclose(got, want, rtol=0, atol=1e-13)
    assert np.allclose(np.linalg.norm(got, axis=-1), 1.0, atol=1e-13)  # stays a unit vector
    # the basis is DNGR's (A.10) columns: a proper rotation with e_y = B, e_x . e_theta = 0
    kappa = np.hypot(b_hat[:, 0], b_hat[:, 2])
    assert np.allclose(
        basis[:, :, 0],
        np.stack([b_hat[:, 2] / kappa, 0 * kappa, -b_hat[:, 0] / kappa], -1),
        atol=1e-15,
    )
    assert np.allclose(
        basis[:, :, 2],
        np.stack(
            [b_hat[:, 0] * b_hat[:, 1] / kappa, -kappa, b_hat[:, 1] * b_hat[:, 2] / kappa], -1
        ),
        atol=1e-15,
    )
    assert np.allclose(np.linalg.det(basis), 1.0, atol=1e-13)
    assert np.allclose(basis[:, :, 1], b_hat, atol=1e-15)
    # beta -> 0: the FIDO sees the camera's directions, and the change is linear in beta
    assert np.allclose(aberrate_jit(n_cam, b_hat, 0.0), n_cam, atol=1e-15)
    d1 = np.asarray(aberrate_jit(n_cam, b_hat, 1e-6)) - n_cam
    d2 = np.asarray(aberrate_jit(n_cam, b_hat, 2e-6)) - n_cam
    assert np.allclose(d2, 2 * d1, atol=1e-11)  # O(beta^2) = 1e-12 remainder
    # along the motion directions are unchanged
    assert np.allclose(aberrate_jit(b_hat, b_hat, beta), b_hat, atol=1e-13)


def test_zamo_camera_sees_fido_directions():
    cam = KerrCamera(
        r=7.0,
        theta=1.1,
        spin=0.7,
        speed=0.0,
        look_at="direction",
        look_direction=(0.3, 0.4, 1.0),
        projection="equirectangular",
        width=16,
        height=8,
    )
    look = _direction(cam, _pixels(cam, 5))[0]
    n_fido, _ = _fido(cam, look)
    assert np.allclose(n_fido, -look, atol=1e-15)
    # a tiny speed moves the momenta by O(beta): continuity at beta = 0
    slow = KerrCamera(
        r=7.0,
        theta=1.1,
        spin=0.7,
        speed=1e-9,
        direction=(1.0, 2.0, 3.0),
        look_at="direction",
        look_direction=(0.3, 0.4, 1.0),
        projection="equirectangular",
        width=16,
        height=8,
    )
    assert np.allclose(_momentum(slow, look), _momentum(cam, look), atol=1e-7)


def test_forward_blueshift_in_flat_space():
    beta = 0.6
    far = 1e12  # E_F = 1/alpha = 1 + O(1/r): 1e-12
    for direction in [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)]:
        cam = KerrCamera(
            r=far,
            spin=0.0,
            speed=beta,
            direction=direction,
            look_at="direction",
            look_direction=direction,
            width=8,
            height=8,
        )
        centre = jnp.asarray([[4.0, 4.0]])
        f = float(_frequency(cam, centre)[0])
        assert abs(f - math.sqrt((1 + beta) / (1 - beta))) < 1e-10
        backward = KerrCamera(
            r=far,
            spin=0.0,
            speed=beta,
            direction=direction,
            look_at="direction",
            look_direction=tuple(-c for c in direction),
            width=8,
            height=8,
        )
        f_back = float(_frequency(backward, centre)[0])
        assert abs(f_back - math.sqrt((1 - beta) / (1 + beta))) < 1e-10
    # transverse (in the camera frame): time dilation only, f = sqrt(1 - beta^2)
    n_side = jnp.asarray([[1.0, 0.0, 0.0]])
    assert (
        abs(
            float(doppler_factor(n_side, jnp.asarray([0.0, 0.0, 1.0]), beta)[0])
            - math.sqrt(1 - beta**2)
        )
        < 1e-15
    )


# ----------------------------------------------------------------------------- projections
def test_pinhole_centre_looks_at_the_hole():
    for spin, frame in [(0.999, "zamo"), (0.0, "static"), (0.5, "zamo")]:
        cam = KerrCamera(r=6.03, theta=1.3, spin=spin, frame=frame, width=64, height=48)
        beams = _beams(cam, jnp.asarray([[32.0, 24.0]]))
        b, q = cam.constants_of(beams.p_down)
        assert abs(float(beams.p_down[0, 2])) < 1e-14 and abs(float(b[0])) < 1e-14
        assert float(beams.p_down[0, 1]) > 0  # outgoing at the camera: it came from the hole
        # q = -a^2 cos^2 theta for a purely radial photon (A.12 with b = p_theta = 0)
        assert abs(float(q[0]) + spin**2 * math.cos(1.3) ** 2) < 1e-14
    # the pinhole's half-width edge is fov/2 from the centre
    cam = KerrCamera(fov=math.radians(70), width=10, height=6)
    edge = _direction(cam, jnp.asarray([[10.0, 3.0]]))[0]
    assert abs(math.degrees(math.acos(-float(edge[0, 0]))) - 35.0) < 1e-12
    assert float(edge[0, 2]) > 0  # right edge = +e_phi (not mirrored)


def test_equirectangular_corners_and_dngr_angles():
    cam = KerrCamera(r=6.03, spin=0.999, projection="equirectangular", width=40, height=20)
    look = lambda xy: np.asarray(_direction(cam, jnp.asarray([xy]))[0][0])  # noqa: E731
    assert np.allclose(look([20.0, 10.0]), [-1, 0, 0], atol=1e-15)  # centre: the hole
    assert np.allclose(look([0.0, 0.0]), [0, -1, 0], atol=1e-15)  # top: north, -e_theta
    assert np.allclose(look([40.0, 20.0]), [0, 1, 0], atol=1e-15)  # bottom: south
    assert np.allclose(look([0.0, 10.0]), [1, 0, 0], atol=1e-15)  # left/right edges: outward
    assert np.allclose(look([40.0, 10.0]), [1, 0, 0], atol=1e-15)
    assert np.allclose(look([30.0, 10.0]), [0, 0, 1], atol=1e-15)  # right: +e_phi
    assert np.allclose(look([10.0, 10.0]), [0, 0, -1], atol=1e-15)
    # pixel (x, y) <-> DNGR (theta_cs, phi_cs) = (pi y / H, 2 pi (1 - x / W)) on DNGR's basis
    rng = np.random.default_rng(2)
    xy = jnp.asarray(rng.uniform(0, 1, (30, 2)) * [40.0, 20.0])
    got = _direction(cam, xy)[0]
    want = _jitted("camera_direction_from_sky_angles")(
        cam, math.pi * xy[:, 1] / 20.0, 2 * math.pi * (1 - xy[:, 0] / 40.0)
    )[0]
    assert np.allclose(got, want, atol=1e-14)


def test_pixel_solid_angles_sum_to_sphere_and_pyramid():
    cam = KerrCamera(projection="equirectangular", width=90, height=45)
    ii, jj = np.meshgrid(np.arange(90) + 0.5, np.arange(45) + 0.5)
    centres = jnp.asarray(np.stack([ii, jj], -1).reshape(-1, 2))
    omega = _solid_angle(cam, centres)
    assert abs(float(jnp.sum(omega)) - 4 * math.pi) < 1e-12  # exact cells: rounding only
    # midpoint rule sin(theta) dtheta dphi: error (dtheta)^2 / 24 = 2e-4 relative at H = 45
    midpoint = (2 * math.pi / 90) * (math.pi / 45) * jnp.sin(math.pi * centres[:, 1] / 45)
    assert abs(float(jnp.sum(midpoint)) / (4 * math.pi) - 1) < 3e-4
    assert np.allclose(_radius(cam, centres), jnp.sqrt(omega / math.pi))
    pin = KerrCamera(fov=math.radians(100), width=64, height=36)
    ii, jj = np.meshgrid(np.arange(64) + 0.5, np.arange(36) + 0.5)
    centres = jnp.asarray(np.stack([ii, jj], -1).reshape(-1, 2))
    omega = _solid_angle(pin, centres)
    w = math.tan(math.radians(50))
    h = w * 36 / 64
    pyramid = 4 * math.asin(w * h / math.sqrt((1 + w * w) * (1 + h * h)))
    assert abs(float(jnp.sum(omega)) - pyramid) < 1e-12
    assert bool(jnp.all(omega > 0))
    # the cos^3 midpoint density agrees to O(pixel^2): 1e-3 relative at this size
    big_x = (2 * centres[:, 0] / 64 - 1) * w
    big_y = (1 - 2 * centres[:, 1] / 36) * h
    density = (2 * w / 64) * (2 * h / 36) / (1 + big_x**2 + big_y**2) ** 1.5
    assert np.allclose(omega, density, rtol=1e-3)


# --------------------------------------------------------------------- the shadow's edges
def _edge_angle(cam, constant, target, x_lo, x_hi):
    """psi (deg, + to the image right) on the equirectangular centre row where constant(b, q)
    crosses target, by bisection on the film x."""
    f = jax.jit(lambda x: constant(*cam.constants(jnp.stack([x, cam.height / 2.0])[None]))[0])
    g_lo = float(f(x_lo)) - target
    for _ in range(60):
        x_mid = 0.5 * (x_lo + x_hi)
        g_mid = float(f(x_mid)) - target
        if (g_mid > 0) == (g_lo > 0):
            x_lo, g_lo = x_mid, g_mid
        else:
            x_hi = x_mid
    return math.degrees(2 * math.pi * 0.5 * (x_lo + x_hi) / cam.width - math.pi)


def test_flat_shadow_edge_is_on_the_left():
    """a = 0.999, FIDO at r = 6.03 (DNGR A.8-A.10): along the equator q = 0, so the shadow edges are
    where b reaches b_o(r_1) = +2.078 (flat, prograde) and b_o(r_2) = -6.998 (round)."""
    a = 0.999
    cam = KerrCamera(r=6.03, spin=a, projection="equirectangular", width=360, height=180)
    b_flat = float(spherical_photon_orbit(photon_orbit_radius(a, prograde=True), a)[0])
    b_round = float(spherical_photon_orbit(photon_orbit_radius(a, prograde=False), a)[0])
    psi_flat = _edge_angle(cam, lambda b, q: b, b_flat, 100.0, 180.0)
    psi_round = _edge_angle(cam, lambda b, q: b, b_round, 180.0, 330.0)
    # DNGR A.8-A.10 taken literally: flat edge 16.41 deg towards -e_phi, round edge 61.62 deg
    # towards +e_phi (2 decimals)
    assert abs(psi_flat + 16.41) < 0.006
    assert abs(psi_round - 61.62) < 0.006
    # and the centre pixel is in the shadow (b between the two, outgoing at the camera)
    beams = _beams(cam, jnp.asarray([[180.0, 90.0]]))
    assert b_round < float(beams.p_down[0, 3]) < b_flat and float(beams.p_down[0, 1]) > 0


def test_synge_shadow_radius():
    """a = 0: the shadow edge is at total impact parameter sqrt(b^2 + q) = 3 sqrt(3); Synge:
    sin psi = (3 sqrt 3 / r) sqrt(1 - 2 / r) (validation/data/synge_shadow.csv: 44.786210 deg
    at r = 6.03)."""
    for r, psi_table in [(6.03, 44.786210), (30.0, 9.632732)]:
        cam = KerrCamera(
            r=r,
            spin=0.0,
            frame="static",
            theta=1.0,
            projection="equirectangular",
            width=360,
            height=180,
        )
        psi = _edge_angle(cam, lambda b, q: jnp.sqrt(b * b + q), math.sqrt(27.0), 180.0, 359.0)
        closed = math.degrees(math.asin(math.sqrt(27.0) / r * math.sqrt(1 - 2 / r)))
        assert abs(psi - closed) < 1e-9  # bisection to 1e-15 px; the formulas are exact
        assert abs(psi - psi_table) < 1e-6  # the table's 6 decimals


# --------------------------------------------------------------------------- jax friendliness
def test_jit_grad_and_finite_fallbacks():
    cam = CAMERAS[0]
    xy = _pixels(cam, 4)
    # a leading batch shape of any rank: a (2, 8) grid of pixels gives the flat batch's values
    flat = _beams(cam, xy)
    grid = _beams(cam, xy.reshape(2, 8, 2))
    assert grid.p_down.shape == (2, 8, 4) and grid.dp_down.shape == (2, 8, 2, 4)
    assert np.allclose(grid.p_down.reshape(-1, 4), flat.p_down, atol=1e-15)
    assert np.allclose(grid.dp_down.reshape(-1, 2, 4), flat.dp_down, atol=1e-14)

    def mean_shift(r, spin):
        moved = KerrCamera(
            r=r,
            spin=spin,
            frame="circular-orbit",
            projection="equirectangular",
            width=64,
            height=32,
        )
        return jnp.mean(moved.frequency_ratio(xy))

    d_r, d_spin = jax.jit(jax.grad(mean_shift, argnums=(0, 1)))(6.03, 0.9)
    mean_shift = jax.jit(mean_shift)
    h = 1e-5  # central differences: O(h^2) = 1e-10 error
    fd_r = (mean_shift(6.03 + h, 0.9) - mean_shift(6.03 - h, 0.9)) / (2 * h)
    fd_spin = (mean_shift(6.03, 0.9 + h) - mean_shift(6.03, 0.9 - h)) / (2 * h)
    assert abs(float(d_r - fd_r)) < 1e-8 and abs(float(d_spin - fd_spin)) < 1e-8
    # a static camera inside the ergosphere (no static observer) and a look direction
    # parallel to up stay finite instead of NaN
    odd = [
        KerrCamera(r=1.9, spin=0.9, frame="static"),
        KerrCamera(look_at="direction", look_direction=(0.0, -1.0, 0.0)),
        KerrCamera(speed=0.5, direction=(0.0, 1.0, 0.0)),
        KerrCamera(speed=0.5, direction=(0.0, 0.0, 0.0)),
        KerrCamera(theta=0.0, spin=0.9, speed=0.3),
    ]  # on the axis: varpi = 0
    for c in odd:
        beams = _beams(c, _pixels(c, 3))
        assert bool(jnp.all(jnp.isfinite(beams.p_down)) & jnp.all(jnp.isfinite(beams.dp_down)))
        assert bool(jnp.all(jnp.isfinite(jax.jit(lambda c: c.four_velocity())(c))))


def test_built_by_the_loader_near_a_black_hole():
    # the [camera] types are projections; near a hole they build this camera (the concrete
    # class is no registered type of its own any more)
    cam = KerrCamera().with_spacetime(Kerr(mass=1.0, spin=0.6))
    assert cam.spin == 0.6
    scene = load(
        {
            "spacetime": {"type": "kerr", "spin": 0.6},
            "camera": {
                "type": "equirectangular",
                "position": [8.0, "60 deg", "10 deg"],
                "frame": "circular-orbit",
                "width": 8,
                "height": 4,
            },
        }
    )
    built = scene.camera
    assert type(built) is KerrCamera and built.spin == 0.6
    assert (built.r, built.theta, built.phi) == (8.0, math.radians(60.0), math.radians(10.0))
    assert built.frame == "circular-orbit" and built.projection == "equirectangular"
    assert "kerr" not in names("camera") and "pinhole" in names("camera")
