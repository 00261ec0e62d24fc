"""Thin accretion disk: Keplerian kinematics, redshift, Page-Thorne flux, emission transfer.

Reference numbers: BPT72 (eq. 2.21, the ISCO), DNGR (James et al. 2015, CQG 32 065001, Fig. 15,
eq. A.7) and Page & Thorne 1974. G = c = M = 1.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate

import metrics
from scenes._color import TABLE_RELATIVE_ACCURACY, blackbody_rgb, luminance
from scenes._registry import lookup, parameters
from scenes.disks import (
    BlackbodyDisk,
    PageThorneDisk,
    TextureDisk,
    keplerian_four_velocity,
    keplerian_orbit,
    page_thorne_flux,
    page_thorne_peak_radius,
    redshift,
    swatch_texels,
    zamo_relative_speed,
    zero_angular_momentum_redshift,
)
from scenes.disks._base import parse_inner_radius

ISCO = {0.0: 6.0, 0.6: 3.829069418813151, 0.999: 1.181765}  # BPT72 2.21 (0.6 to full precision)


def _isco(spin):
    return float(metrics.isco_radius(jnp.asarray(spin)))


# --- kinematics ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "spin, r, expected",
    [
        (0.0, None, 0.500),
        (0.6, None, 0.577),
        (0.999, None, 0.553),
        (0.6, 9.26, 0.349),
    ],
)
def test_zamo_relative_speed_dngr(spin, r, expected):
    # DNGR section 4.4 and eq. A.7 (Fig. 15 is a = 0.6: 0.349 at r = 9.26 holds for
    # a = 0.6; a = 0.999 gives 0.335). Three printed digits: tolerance half a unit, 5e-4.
    r = _isco(spin) if r is None else r
    assert abs(float(zamo_relative_speed(r, spin)) - expected) < 5e-4


def test_zamo_speed_schwarzschild_closed_form():
    # a = 0: the ZAMO is static and v = sqrt(M / (r - 2M)) (circular orbit seen by a static
    # observer); the two formulas agree to rounding, 1e-13.
    r = jnp.array([3.5, 6.0, 10.0, 100.0])
    np.testing.assert_allclose(zamo_relative_speed(r, 0.0), np.sqrt(1.0 / (r - 2.0)), rtol=1e-13)


@pytest.mark.parametrize("spin", [0.0, 0.6, 0.999])
def test_four_velocity_is_unit_timelike_geodesic(spin):
    # Independent of the BPT72 closed forms: the Kerr metric of metrics.Kerr must give
    # u.u = -1, E = -u_t, L = u_phi, and the radial geodesic condition of a circular orbit
    # d_r g_tt + 2 Omega d_r g_tphi + Omega^2 d_r g_phiphi = 0. Rounding of O(1) sums: 1e-11.
    metric = metrics.Kerr(spin=spin)
    r = jnp.array([_isco(spin), 8.0, 30.0])
    x_up = jnp.stack([jnp.zeros_like(r), r, jnp.full_like(r, math.pi / 2), jnp.zeros_like(r)], -1)
    g_dd = metric.g_dd(x_up)
    u_up = keplerian_four_velocity(r, spin)
    u_down = jnp.einsum("...ij,...j->...i", g_dd, u_up)
    orbit = keplerian_orbit(r, spin)
    np.testing.assert_allclose(jnp.einsum("...i,...i->...", u_down, u_up), -1.0, atol=1e-11)
    np.testing.assert_allclose(-u_down[:, 0], orbit.energy, rtol=1e-11)
    np.testing.assert_allclose(u_down[:, 3], orbit.angular_momentum, rtol=1e-11)
    dg_dr = jax.jit(
        jax.vmap(jax.jacfwd(lambda rr: metric.g_dd(jnp.array([0.0, rr, math.pi / 2, 0.0]))))
    )(r)
    om = orbit.omega
    radial = dg_dr[:, 0, 0] + 2 * om * dg_dr[:, 0, 3] + om**2 * dg_dr[:, 3, 3]
    np.testing.assert_allclose(radial, 0.0, atol=1e-12)


# --- redshift --------------------------------------------------------------------------------


def _hit(r, b, p_r=0.3):
    """Equatorial hit at r with p_t = -1, p_phi = b (p_r arbitrary: g does not use it)."""
    r = jnp.asarray(r, dtype=jnp.float64)
    x_up = jnp.stack([jnp.zeros_like(r), r, jnp.full_like(r, math.pi / 2), jnp.zeros_like(r)], -1)
    p_down = jnp.stack(
        [
            -jnp.ones_like(r),
            jnp.full_like(r, p_r),
            jnp.zeros_like(r),
            jnp.broadcast_to(jnp.asarray(b, dtype=jnp.float64), r.shape),
        ],
        -1,
    )
    return x_up, p_down


def test_redshift_schwarzschild_zero_b():
    # g(b = 0) = sqrt(1 - 3/r) (docs/theory/redshift.md): 0.707107 at r = 6, 0.836660 at
    # r = 10 (six printed digits, 5e-7), and the closed form itself to rounding (1e-14).
    x_up, p_down = _hit(jnp.array([6.0, 10.0, 37.0]), 0.0)
    g = redshift(
        metrics.Schwarzschild() if hasattr(metrics, "Schwarzschild") else 0.0, x_up, p_down, 1.0
    )
    np.testing.assert_allclose(g[:2], [0.707107, 0.836660], atol=5e-7)
    np.testing.assert_allclose(g, np.sqrt(1 - 3 / x_up[:, 1]), rtol=1e-14)
    np.testing.assert_allclose(zero_angular_momentum_redshift(x_up[:, 1], 0.0), g, rtol=1e-14)


@pytest.mark.parametrize("spin, expected", [(0.6, 0.568236), (0.999, 0.072630)])
def test_redshift_kerr_isco(spin, expected):
    # g(b = 0) = 1 / u^t (BPT72 2.12-2.13) at the prograde ISCO; six printed decimals -> 5e-7.
    x_up, p_down = _hit(jnp.array([_isco(spin)]), 0.0)
    assert abs(float(redshift(metrics.Kerr(spin=spin), x_up, p_down)[0]) - expected) < 5e-7


@pytest.mark.parametrize("spin", [0.0, 0.6, 0.9])
def test_redshift_against_zamo_frame_doppler(spin):
    # Independent route (DNGR A.3, A.7): in the ZAMO frame the photon has energy
    # E_z = (E - omega L) / alpha and phi-component L / varpi; the emitter moves at v along
    # e_phi, so -p.u_em = gamma (E_z - v L / varpi). With a camera factor f, g = f / that.
    # Also the closed form g = f / (u^t (1 - Omega b)) of docs/theory/redshift.md. Rounding: 1e-12.
    r = jnp.array([_isco(spin) + 0.1, 7.0, 15.0, 40.0])
    b = jnp.array([-4.0, 0.0, 3.0, 6.5])
    camera_energy = jnp.array([1.0, 1.28, 0.9, 1.6])
    x_up, p_down = _hit(r, b)
    g = redshift(metrics.Kerr(spin=spin), x_up, p_down, camera_energy)
    ls = metrics.kerr_lapse_shift(r, jnp.full_like(r, math.pi / 2), spin)
    v = zamo_relative_speed(r, spin)
    gamma = 1 / jnp.sqrt(1 - v**2)
    e_zamo = (1.0 - ls.omega * b) / ls.alpha
    np.testing.assert_allclose(g, camera_energy / (gamma * (e_zamo - v * b / ls.varpi)), rtol=1e-12)
    orbit = keplerian_orbit(r, spin)
    np.testing.assert_allclose(
        g, camera_energy / (orbit.u_t_up * (1 - orbit.omega * b)), rtol=1e-13
    )
    # the ratio does not depend on the sign convention of p (same p at both ends)
    np.testing.assert_allclose(redshift(spin, x_up, -p_down, -camera_energy), g, rtol=1e-15)


def test_redshift_never_nan():
    # Inside the horizon, inside the photon orbit, r = 0, r < 0, non-finite r and p, -p.u = 0:
    # all undefined -> exactly 0; at the ISCO exactly: finite and positive.
    spin = 0.9
    r = jnp.array([0.5, 1.2, 1.5, 0.0, -3.0, jnp.nan, jnp.inf, _isco(spin), 10.0, 10.0])
    x_up, p_down = _hit(r, 0.0)
    p_down = p_down.at[8, 0].set(jnp.nan)
    orbit = keplerian_orbit(10.0, spin)
    p_down = p_down.at[9, 3].set(1.0 / orbit.omega)  # p_t + Omega p_phi = 0
    g = redshift(metrics.Kerr(spin=spin), x_up, p_down)
    assert np.all(np.isfinite(g))
    np.testing.assert_array_equal(np.asarray(g)[[0, 1, 2, 3, 4, 5, 6, 8, 9]], 0.0)
    assert g[7] > 0
    for field in keplerian_orbit(r, spin):
        assert np.all(np.isfinite(np.asarray(field)))
    assert np.all(np.isfinite(zamo_relative_speed(r, spin)))
    assert np.all(np.isfinite(jax.jit(redshift)(spin, x_up, p_down, 1.0)))


# --- Page-Thorne flux ------------------------------------------------------------------------


def _pt_quadrature(r, spin):
    """F = f / (4 pi r), f = -Omega_r (E - Omega L)^-2 int_{r_isco}^r (E - Omega L) L_r dr
    (Page & Thorne 1974), with BPT72 orbits written here and derivatives by autodiff."""

    def omega(x):
        return 1.0 / (x**1.5 + spin)

    def denominator(x):
        return x**0.75 * jnp.sqrt(x**1.5 - 3 * x**0.5 + 2 * spin)

    def energy(x):
        return (x**1.5 - 2 * x**0.5 + spin) / denominator(x)

    def ang_mom(x):
        return (x**2 - 2 * spin * x**0.5 + spin**2) / denominator(x)

    d_ang_mom = jax.grad(ang_mom)
    integrand = jax.jit(lambda x: (energy(x) - omega(x) * ang_mom(x)) * d_ang_mom(x))
    integral, _ = integrate.quad(
        lambda x: float(integrand(x)), _isco(spin), r, epsabs=0.0, epsrel=1e-13, limit=200
    )
    f = -jax.grad(omega)(r) * (energy(r) - omega(r) * ang_mom(r)) ** -2 * integral
    return float(f) / (4 * math.pi * r)


@pytest.mark.parametrize("spin", [0.0, 0.6, 0.9])
def test_page_thorne_flux_against_quadrature(spin):
    # the closed form equals the PT integral (Page & Thorne 1974); here 1e-8
    # relative (quadrature at epsrel 1e-13, closed form to rounding).
    radii = [_isco(spin) * 1.05, 6.5, 12.0, 50.0]
    closed = page_thorne_flux(jnp.array(radii), spin)
    quadrature = [_pt_quadrature(r, spin) for r in radii]
    np.testing.assert_allclose(closed, quadrature, rtol=1e-8)


def test_page_thorne_flux_schwarzschild_closed_form():
    # the a = 0 limit, coefficient sqrt(3)/2 and natural log; to rounding, 1e-12.
    r = np.array([6.5, 9.55, 20.0, 400.0])
    s3, s6 = math.sqrt(3), math.sqrt(6)
    closed = (
        3
        / (8 * math.pi)
        * (
            np.sqrt(r)
            - s6
            + s3 / 2 * np.log((np.sqrt(r) + s3) * (s6 - s3) / ((np.sqrt(r) - s3) * (s6 + s3)))
        )
        / ((r - 3) * r**2.5)
    )
    np.testing.assert_allclose(page_thorne_flux(jnp.asarray(r), 0.0), closed, rtol=1e-12)


def test_page_thorne_peak_radii():
    # peaks: 9.55093, 5.94501, 3.44184, 1.58118, 1.47443 (six significant digits, 5e-6 abs;
    # the bisection itself finds the peak to ~1e-8).
    spins = jnp.array([0.0, 0.6, 0.9, 0.998, 0.999])
    expected = [9.55093, 5.94501, 3.44184, 1.58118, 1.47443]
    np.testing.assert_allclose(page_thorne_peak_radius(spins), expected, atol=5e-6)
    # and it is a maximum: F falls 1e-4 M either side (guards a sign error in the search)
    for spin, r_peak in zip(spins, page_thorne_peak_radius(spins)):
        f = page_thorne_flux(jnp.array([r_peak - 1e-2, r_peak, r_peak + 1e-2]), spin)
        assert f[1] > f[0] and f[1] > f[2]


def test_page_thorne_flux_never_nan():
    # zero at and inside the ISCO, at r = 0, negative and non-finite r; a finite gradient even
    # at a = 0, where one root of x^3 - 3x + 2a is 0 (the 0/0 the code guards).
    for spin in (0.0, 0.6, 0.999):
        r = jnp.array([_isco(spin), 0.5 * _isco(spin), 0.0, -1.0, jnp.nan, jnp.inf, 1e-300])
        f = page_thorne_flux(r, spin)
        np.testing.assert_array_equal(f, 0.0)
        grads = jax.vmap(jax.grad(page_thorne_flux), in_axes=(0, None))(
            jnp.array([_isco(spin), _isco(spin) + 1.0, 1.0]), spin
        )
        assert np.all(np.isfinite(grads))


# --- emission: transfer switches -------------------------------------------------------------

G_VALUES = jnp.array([0.4, 0.7, 1.0, 1.3, 1.9])


def _on_disk(disk, g):
    r = jnp.full(g.shape, 10.0)
    return disk.emission(r, jnp.full(g.shape, 0.3), g)


def test_blackbody_beaming_scales_luminance_as_g4_with_chromaticity_of_gT():
    # Luminance: the colour is luminance-normalised exactly, so L(g) / L(1) = g^4 to rounding
    # (1e-12). Chromaticity: against the exact (slow) colour-science path at g T, to the fast
    # table's documented accuracy.
    disk = BlackbodyDisk(temperature=4500.0, doppler_color=True, beaming=True, brightness=2.0)
    rgb, alpha = _on_disk(disk, G_VALUES)
    np.testing.assert_allclose(luminance(rgb) / 2.0, G_VALUES**4, rtol=1e-12)
    np.testing.assert_array_equal(alpha, 1.0)
    for g, colour in zip(G_VALUES, rgb):
        exact = blackbody_rgb(4500.0 * float(g), white_balance=True, clip_negative=True)
        chroma = colour / luminance(colour)
        np.testing.assert_allclose(chroma, exact, atol=TABLE_RELATIVE_ACCURACY * np.max(exact))


def test_switches_off_no_change_with_g():
    # The film's look: doppler_color = beaming = false: exactly the same radiance for every g
    # (and the 4500 K colour times brightness).
    disk = BlackbodyDisk(temperature=4500.0, brightness=0.5, opacity=0.8)
    rgb, alpha = _on_disk(disk, G_VALUES)
    np.testing.assert_array_equal(rgb, jnp.broadcast_to(rgb[2], rgb.shape))
    exact = blackbody_rgb(4500.0, white_balance=True, clip_negative=True)
    # opacity premultiplies the radiance; table accuracy again
    np.testing.assert_allclose(rgb[0], 0.5 * 0.8 * exact, atol=TABLE_RELATIVE_ACCURACY)
    np.testing.assert_array_equal(alpha, 0.8)


def test_doppler_colour_only_keeps_luminance():
    # DNGR Fig. 15(b): colour shifts, brightness does not: luminance 1 for all g (1e-12).
    rgb, _ = _on_disk(BlackbodyDisk(doppler_color=True), G_VALUES)
    np.testing.assert_allclose(luminance(rgb), 1.0, rtol=1e-12)
    assert not np.allclose(rgb[0], rgb[-1], rtol=1e-2)


def test_gravitational_shift_off_divides_by_zero_b_shift():
    # Schwarzschild, r = 10: without the gravitational part the shift is g / sqrt(1 - 3/r)
    # (the b = 0 value above), so luminance ratio (g / sqrt(0.7))^4 (rounding, 1e-12).
    disk = BlackbodyDisk(doppler_color=True, beaming=True, gravitational_shift=False)
    rgb, _ = _on_disk(disk, G_VALUES)
    np.testing.assert_allclose(luminance(rgb), (G_VALUES / math.sqrt(0.7)) ** 4, rtol=1e-12)
    # a b = 0 photon then has no shift at all: the rest-frame colour
    rgb0, _ = _on_disk(disk, jnp.array([math.sqrt(0.7)]))
    rest, _ = _on_disk(BlackbodyDisk(), jnp.array([1.0]))
    np.testing.assert_allclose(rgb0, rest, rtol=1e-12)


def test_page_thorne_temperature_and_brightness_profile():
    # At the peak radius T = peak_temperature and luminance = brightness; elsewhere luminance
    # = F(r) / F_max and T = T_peak (F / F_max)^(1/4). Checked against the Schwarzschild closed
    # form (relative 1e-9: the peak radius is known to ~1e-8, F is flat there to second order)
    # and the exact colour of that temperature (table accuracy).
    disk = PageThorneDisk(peak_temperature=6000.0, brightness=3.0, outer_radius=100.0)
    r = jnp.array([float(page_thorne_peak_radius(0.0)), 7.0, 30.0])
    rgb, _ = disk.emission(r, jnp.zeros(3), jnp.ones(3))
    s3, s6 = math.sqrt(3), math.sqrt(6)

    def closed(x):
        return (
            np.sqrt(x)
            - s6
            + s3 / 2 * np.log((np.sqrt(x) + s3) * (s6 - s3) / ((np.sqrt(x) - s3) * (s6 + s3)))
        ) / ((x - 3) * x**2.5)

    ratio = closed(np.asarray(r)) / closed(9.55092808)
    np.testing.assert_allclose(luminance(rgb) / 3.0, ratio, rtol=1e-9)
    for colour, q in zip(rgb, ratio):
        exact = blackbody_rgb(6000.0 * q**0.25, white_balance=True, clip_negative=True)
        np.testing.assert_allclose(
            colour / luminance(colour), exact, atol=TABLE_RELATIVE_ACCURACY * np.max(exact) * 2
        )


def test_texture_swatches_and_image():
    # Swatches: cell (ring, sector) of the rest frame is the palette colour exactly (g = 1, no
    # switches); with beaming the luminance scales as g^4 (rounding); an image's texel centre
    # returns that texel (bilinear filter, the sky's convention).
    disk = TextureDisk(inner_radius=9.26, outer_radius=18.70, rings=4, sectors=8)
    cells = swatch_texels(4, 8)
    ring, sector = 2, 5
    r = 9.26 + (ring + 0.5) / 4 * (18.70 - 9.26)
    phi = (sector + 0.5) / 8 * 2 * math.pi
    rgb, alpha = disk.emission(jnp.array([r]), jnp.array([phi + 4 * math.pi]), jnp.array([0.5]))
    np.testing.assert_allclose(rgb[0], cells[ring, sector], rtol=1e-12)
    beamed = TextureDisk(inner_radius=9.26, outer_radius=18.70, beaming=True)
    lum = [
        luminance(beamed.emission(jnp.array([r]), jnp.array([phi]), jnp.array([g]))[0])[0]
        for g in (1.0, 1.5)
    ]
    np.testing.assert_allclose(lum[1] / lum[0], 1.5**4, rtol=1e-12)
    texels = jnp.arange(2 * 4 * 3, dtype=jnp.float64).reshape(2, 4, 3) / 24.0
    image = TextureDisk(path="unused.exr", texels=texels, inner_radius=10.0, outer_radius=20.0)
    rgb, _ = image.emission(
        jnp.array([12.5]), jnp.array([(2.5 / 4) * 2 * math.pi]), jnp.array([1.0])
    )
    np.testing.assert_allclose(rgb[0], texels[0, 2], rtol=1e-12)


@pytest.mark.parametrize("cls", [PageThorneDisk, BlackbodyDisk, TextureDisk])
def test_emission_never_nan_and_masks_extent(cls):
    # All switches on, a = 0.999: inside the horizon, at the ISCO exactly, between the photon
    # orbit and the ISCO, beyond r_out, non-finite r or phi, and g = 0, negative, nan, inf.
    # Off the disk rgb = alpha = 0; on it with an unusable g rgb = 0 but alpha = opacity.
    disk = cls(
        doppler_color=True, beaming=True, gravitational_shift=False, opacity=0.7
    ).for_spacetime(metrics.Kerr(spin=0.999))
    r_isco = _isco(0.999)
    r = jnp.array([0.5, 1.0, 1.1, r_isco, 25.0, jnp.nan, jnp.inf, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0])
    phi = jnp.array([0.0] * 11 + [jnp.nan, 1.0])
    g = jnp.array([1.0] * 7 + [0.0, -1.0, jnp.nan, jnp.inf, 1.0, 1.2])
    rgb, alpha = jax.jit(lambda d, r, p, g: d.emission(r, p, g))(disk, r, phi, g)
    assert np.all(np.isfinite(rgb)) and np.all(np.isfinite(alpha))
    np.testing.assert_array_equal(alpha, [0, 0, 0, 0.7, 0, 0, 0, 0.7, 0.7, 0.7, 0.7, 0, 0.7])
    np.testing.assert_array_equal(rgb[:3], 0.0)
    np.testing.assert_array_equal(rgb[4:12], 0.0)
    assert np.all(rgb[12] > 0)


def test_numeric_inner_radius_inside_isco_is_cut_at_isco():
    # A disk asked to start at r = 2 around a = 0 starts at the ISCO, 6.
    disk = BlackbodyDisk.from_params(inner_radius=2.0, outer_radius=20.0)
    _, alpha = disk.emission(jnp.array([3.0, 5.999, 6.0, 8.0]), jnp.zeros(4), jnp.ones(4))
    np.testing.assert_array_equal(alpha, [0.0, 0.0, 1.0, 1.0])


def test_inner_radius_inside_isco_warns_when_placed_around_a_hole():
    import warnings

    import metrics

    disk = BlackbodyDisk.from_params(inner_radius=2.0, outer_radius=20.0)
    with pytest.warns(UserWarning, match=r"inside the ISCO \(6 M at spin 0\)"):
        disk.for_spacetime(metrics.Schwarzschild())
    # a = 0.9: ISCO 2.32 M, so r = 2.5 is fine and nothing is said
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        BlackbodyDisk.from_params(inner_radius=2.5).for_spacetime(metrics.Kerr(spin=0.9))
        BlackbodyDisk.from_params().for_spacetime(metrics.Kerr(spin=0.9))


# --- registry and parameters -----------------------------------------------------------------


def test_registered_and_parameters():
    assert lookup("disk", "page_thorne") is PageThorneDisk
    assert lookup("disk", "blackbody") is BlackbodyDisk
    assert lookup("disk", "texture") is TextureDisk
    common = {
        "inner_radius",
        "outer_radius",
        "opacity",
        "brightness",
        "doppler_color",
        "beaming",
        "gravitational_shift",
    }
    for cls in (PageThorneDisk, BlackbodyDisk, TextureDisk):
        names = {field.name for field in parameters(cls)}
        assert common <= names and "spin" not in names and "mass" not in names
    assert BlackbodyDisk().temperature == 4500.0


@pytest.mark.parametrize(
    "value, expected",
    [
        ("isco", "isco"),
        (" ISCO ", "isco"),
        (6, 6.0),
        (9.26, 9.26),
        ("6.5", 6.5),
        ("6 M", 6.0),
    ],
)
def test_inner_radius_parsing(value, expected):
    assert BlackbodyDisk.from_params(inner_radius=value).inner_radius == expected


@pytest.mark.parametrize(
    "params",
    [
        {"inner_radius": "inner"},
        {"inner_radius": -1.0},
        {"inner_radius": True},
        {"inner_radius": float("nan")},
        {"inner_radius": 30.0, "outer_radius": 20.0},
    ],
)
def test_inner_radius_errors(params):
    with pytest.raises(ValueError):
        BlackbodyDisk.from_params(**params)


def test_for_spacetime_moves_isco():
    # The "isco" inner edge follows the metric's spin (BPT72 2.21: 3.829069 at a = 0.6).
    disk = BlackbodyDisk().for_spacetime(metrics.Kerr(spin=0.6))
    assert abs(float(disk.inner_edge()) - 3.829069) < 5e-7
    assert float(BlackbodyDisk().for_spacetime(object()).inner_edge()) == 6.0


def test_loader_builds_disk_tables():
    # The loader's readers (units, kinds, from_params) accept the disk parameters: DNGR
    # Fig. 13's swatch disk and a Page-Thorne disk with a temperature string.
    from pathlib import Path

    from scenes._build import build_plugin
    from scenes._context import _Context

    ctx = _Context(file=None, base_dir=Path.cwd(), lines={}, origins={})
    disk, _ = build_plugin(
        "disk",
        {"type": "texture", "inner_radius": "9.26", "outer_radius": 18.70, "rings": 5},
        ("disk",),
        ctx,
    )
    assert isinstance(disk, TextureDisk) and disk.inner_radius == 9.26 and disk.rings == 5
    disk, _ = build_plugin(
        "disk",
        {"type": "page_thorne", "peak_temperature": "7000 K", "beaming": True},
        ("disk",),
        ctx,
    )
    assert disk.peak_temperature == 7000.0 and disk.beaming and disk.inner_radius == "isco"


@pytest.mark.parametrize("cls", [PageThorneDisk, BlackbodyDisk, TextureDisk])
def test_docstring_snippets_load_with_a_plain_number_inner_radius(cls, tmp_path):
    # Each disk's documented TOML snippet loads as written (the texture disk's has the plain
    # number inner_radius = 9.26, which the loader once refused as "not a string"), and a
    # plain number, a numeric string and "isco" all reach the disk as they should.
    import tomllib

    from scenes._build import build_plugin
    from scenes._context import _Context

    snippet = cls.__doc__.split("```toml", 1)[1].split("```", 1)[0]
    table = tomllib.loads(snippet)["disk"]
    ctx = _Context(file=None, base_dir=tmp_path, lines={}, origins={})
    disk, source = build_plugin("disk", table, ("disk",), ctx)
    assert isinstance(disk, cls) and disk.inner_radius == parse_inner_radius(table["inner_radius"])
    for value, expected in ((7, 7.0), (9.26, 9.26), ("9.26", 9.26), ("isco", "isco")):
        disk, source = build_plugin("disk", {**table, "inner_radius": value}, ("disk",), ctx)
        assert disk.inner_radius == expected and source["inner_radius"] == value


def test_loader_refuses_bad_inner_radius_with_the_key_path(tmp_path):
    # A TOML number is read as M; true, an array, a negative number or a stray word are
    # refused at load time with the file, line and key path (docs/scene-reference.md)
    from scenes._errors import SceneError
    from scenes._loader import load

    head = (
        '[spacetime]\ntype = "kerr"\nspin = 0.6\n[camera]\ntype = "pinhole"\n'
        'position = [30.0, "90 deg", "0 deg"]\n'
        '[sky]\ntype = "constant"\n[disk]\ntype = "blackbody"\nouter_radius = 20.0\n'
    )
    path = tmp_path / "scene.toml"
    path.write_text(head + "inner_radius = 8\n")
    assert load(path).disk.inner_radius == 8.0
    # the loader's own checks name the key and its line (12); the disk's parser (a word that
    # is neither "isco" nor a number) names the [disk] table and quotes the value
    for bad, where, reason in (
        ("true", "scene.toml:12: disk.inner_radius", "(a bool"),
        ("[8.0]", "scene.toml:12: disk.inner_radius", "(a list)"),
        ("-2.0", "scene.toml:12: disk.inner_radius", "below the minimum"),
        ('"inner"', "scene.toml", "'inner'"),
    ):
        path.write_text(head + f"inner_radius = {bad}\n")
        with pytest.raises(SceneError) as info:
            load(path)
        text = str(info.value)
        assert where in text and reason in text, text


def test_texture_from_png_file(tmp_path):
    # An sRGB PNG read through the sky's image loader: 0 and 255 decode to exactly 0 and 1,
    # and a texel centre returns its texel (rows from the inner edge, columns along phi).
    from PIL import Image

    pixels = np.zeros((2, 4, 3), dtype=np.uint8)
    pixels[1, 3] = (255, 0, 255)
    path = tmp_path / "disk.png"
    Image.fromarray(pixels).save(path)
    disk = TextureDisk(path=str(path), inner_radius=10.0, outer_radius=20.0)
    r = jnp.array([17.5, 12.5])
    phi = jnp.array([3.5 / 4 * 2 * math.pi, 3.5 / 4 * 2 * math.pi])
    rgb, _ = disk.emission(r, phi, jnp.ones(2))
    np.testing.assert_allclose(rgb, [[1.0, 0.0, 1.0], [0.0, 0.0, 0.0]], atol=1e-12)
