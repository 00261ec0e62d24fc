"""Identities, limits, chart maps, observers and orbits of the metrics/ package.

Every check compares against an independent number: autodiff or finite differences of g_dd for
the closed-form derivatives, the Schwarzschild and Minkowski formulas (written separately) for
the limits, the pull-back through the chart Jacobian for Kerr-Schild, DNGR (A.2) for the
observers, BPT72 and Bardeen 1973 (DNGR A.6) for the radii, and conserved quantities /
straight lines for integrated rays. Units G = c = M = 1 unless a test sets the mass.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

import metrics
from metrics import (
    AbstractMetric,
    Kerr,
    KerrSchild,
    Minkowski,
    MinkowskiSpherical,
    Schwarzschild,
    _autodiff,
)


@functools.partial(jax.jit, static_argnums=(1, 2, 3))
def _jitted_method(metric, name, default, static_kwargs, *args):
    owner = AbstractMetric if default else type(metric)
    return getattr(owner, name)(metric, *args, **dict(static_kwargs))


class fast:  # noqa: N801 (reads as a function)
    """``fast(metric).g_dd(x)``: the method, jitted (eager jax autodiff is slow to dispatch);
    ``default=True`` calls the AbstractMetric default instead of the metric's override; keyword
    arguments are static (flags, chart names)."""

    def __init__(self, metric, default=False):
        self.metric, self.default = metric, default

    def __getattr__(self, name):
        def method(*args, **kwargs):
            return _jitted_method(
                self.metric, name, self.default, tuple(sorted(kwargs.items())), *args
            )

        return method


ETA = np.diag([-1.0, 1.0, 1.0, 1.0])

METRICS = {
    "minkowski": Minkowski(),
    "minkowski_spherical": MinkowskiSpherical(),
    "schwarzschild_m2.5": Schwarzschild(mass=2.5),
    "kerr_a0.6": Kerr(mass=1.0, spin=0.6),
    "kerr_a0.999": Kerr(mass=1.0, spin=0.999),
    "kerr_m2_a0.9": Kerr(mass=2.0, spin=0.9),
    "kerr_schild_a0": KerrSchild(mass=1.0, spin=0.0),
    "kerr_schild_a0.6": KerrSchild(mass=1.0, spin=0.6),
    "kerr_schild_out_a0.999": KerrSchild(mass=1.0, spin=0.999, ingoing=False),
    "kerr_schild_m2_a0.9": KerrSchild(mass=2.0, spin=0.9),
}
CLOSED_FORM_METRICS = [
    "minkowski",
    "minkowski_spherical",
    "schwarzschild_m2.5",
    "kerr_a0.6",
    "kerr_a0.999",
    "kerr_m2_a0.9",
]


def mass_of(metric):
    return float(getattr(metric, "mass", 0.0))


def spin_of(metric):
    return float(getattr(metric, "spin", 0.0))


def bl_points(rng, n, mass, spin, r_min_over_horizon=1.0):
    """Random (t, r, theta, phi) off the axis (theta in [0.15, pi - 0.15]) and outside
    r_+ + 1 M (also outside the ergoregion, r_E <= 2 M)."""
    r_plus = mass * (1.0 + math.sqrt(1.0 - spin**2)) if mass > 0 else 0.0
    r = rng.uniform(r_plus + max(mass, 0.5) * r_min_over_horizon, 40.0 * max(mass, 1.0), n)
    theta = rng.uniform(0.15, np.pi - 0.15, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    t = rng.normal(0.0, 10.0, n)
    return jnp.asarray(np.stack([t, r, theta, phi], axis=-1))


def sample_points(metric, rng, n=48):
    """Random events in the metric's chart, away from its coordinate singularities."""
    if isinstance(metric, Minkowski):
        x = rng.uniform(-20.0, 20.0, (n, 3))
        x = x[np.linalg.norm(x, axis=-1) > 0.5]
        return jnp.asarray(np.concatenate([rng.normal(0, 10, (len(x), 1)), x], axis=-1))
    x_bl = bl_points(rng, n, mass_of(metric), spin_of(metric))
    if isinstance(metric, KerrSchild):
        return metrics.kerr_schild_from_boyer_lindquist(
            x_bl, metric.mass, metric.spin, metric.ingoing
        )
    return x_bl


def ks_interior_and_axis_points(metric):
    """Kerr-Schild events where Boyer-Lindquist fails: on the axis, inside the horizon."""
    r_plus = metric.horizon_radius()
    pts = [
        [0.0, 0.0, 0.0, 5.0],
        [1.0, 0.0, 0.0, -7.0],
        [2.0, 1e-9, -1e-9, 3.0],
        [0.0, 0.0, 0.0, 0.7 * r_plus],
        [0.0, 0.3, 0.2, 0.5 * r_plus],
        [0.0, 0.5 * r_plus, 0.1, 0.9],
        [0.0, 0.0, 0.0, 1.01 * r_plus],
    ]
    return jnp.asarray(pts)


def null_momenta(metric, x_up, rng):
    """Null covectors: p^a = (1, n) in the ZAMO frame (random unit n), lowered with g."""
    n = rng.normal(size=(x_up.shape[0], 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    p_tetrad = jnp.asarray(np.concatenate([np.ones((len(n), 1)), n], axis=-1))
    e = fast(metric).zamo_tetrad(x_up)
    p_up = jnp.einsum("...a,...am->...m", p_tetrad, e)
    return jnp.einsum("...mn,...n->...m", fast(metric).g_dd(x_up), p_up)


def scaled_allclose(actual, expected, rel, axes=None):
    """|actual - expected| <= rel * max |expected| per point (over the component axes)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    if axes is None:
        axes = tuple(range(1, expected.ndim))
    scale = (
        np.maximum(np.max(np.abs(expected), axis=axes, keepdims=True), 1.0)
        if axes
        else np.maximum(np.abs(expected), 1.0)
    )
    error = np.max(np.abs(actual - expected) / scale)
    assert error <= rel, f"max scaled error {error:.3e} > {rel:.1e}"


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


# --------------------------------------------------------------------------------- identities
@pytest.mark.parametrize("name", list(METRICS))
def test_inverse_and_symmetry(name, rng):
    metric = METRICS[name]
    x_up = sample_points(metric, rng)
    if isinstance(metric, KerrSchild):
        x_up = jnp.concatenate([x_up, ks_interior_and_axis_points(metric)], axis=0)
    g_dd, g_uu = np.asarray(fast(metric).g_dd(x_up)), np.asarray(fast(metric).g_uu(x_up))
    assert g_dd.shape == x_up.shape + (4,) and np.all(np.isfinite(g_uu))
    # symmetric: each component is computed once (XLA may round the two copies apart by 1 ulp)
    np.testing.assert_allclose(g_dd, np.swapaxes(g_dd, -1, -2), rtol=4e-16, atol=1e-300)
    np.testing.assert_allclose(g_uu, np.swapaxes(g_uu, -1, -2), rtol=4e-16, atol=1e-300)
    # g_dd g^uu = 1: rounding of O(10) terms of size |g||g^-1| <= ~40, so ~1e-14; 1e-12 bound
    np.testing.assert_allclose(g_dd @ g_uu, np.broadcast_to(np.eye(4), g_dd.shape), atol=1e-12)


@pytest.mark.parametrize("name", list(METRICS))
def test_dg_dd_default_matches_finite_differences(name, rng):
    """The autodiff default (index order [lambda, mu, nu]) against central differences of
    g_dd: step 1e-5 M gives truncation ~1e-10 |g'''| and rounding ~1e-11 |g|; bound 1e-7."""
    metric = METRICS[name]
    x_up = sample_points(metric, rng, n=8)
    dg = np.asarray(fast(metric, default=True).dg_dd(x_up))
    h = 1e-5
    for lam in range(4):
        step = jnp.zeros((1, 4)).at[0, lam].set(h)
        fd = (fast(metric).g_dd(x_up + step) - fast(metric).g_dd(x_up - step)) / (2 * h)
        scaled_allclose(dg[:, lam], fd, 1e-7)


@pytest.mark.parametrize("name", CLOSED_FORM_METRICS)
def test_closed_form_derivatives_match_autodiff(name, rng):
    """Closed-form dg_dd and Hamilton's equations against the autodiff defaults (1e-10
    relative: both are exact up to rounding of ~20 terms)."""
    metric = METRICS[name]
    x_up = sample_points(metric, rng)
    p_down = jnp.asarray(rng.normal(size=x_up.shape))  # Hamilton's equations hold off shell too
    scaled_allclose(fast(metric).dg_dd(x_up), fast(metric, default=True).dg_dd(x_up), 1e-10)
    # d g^uu = -g^uu (d g_dd) g^uu against autodiff of the closed-form g^uu
    dg_uu_auto = jnp.moveaxis(
        jax.jit(lambda x: _autodiff.coordinate_partials(metric.g_uu, x))(x_up), 0, -3
    )
    scaled_allclose(fast(metric).dg_uu(x_up), dg_uu_auto, 1e-10)
    dx, dp = fast(metric).hamiltonian_rhs(x_up, p_down)
    dx_auto, dp_auto = fast(metric, default=True).hamiltonian_rhs(x_up, p_down)
    scaled_allclose(dx, dx_auto, 1e-10)
    scaled_allclose(dp, dp_auto, 1e-10)


@pytest.mark.parametrize("name", list(METRICS))
def test_closed_form_inverse_matches_linear_algebra(name, rng):
    metric = METRICS[name]
    x_up = sample_points(metric, rng)
    # closed-form g^uu against LU inversion; condition number <= ~1e4 here, so 1e-11
    scaled_allclose(fast(metric).g_uu(x_up), jnp.linalg.inv(fast(metric).g_dd(x_up)), 1e-11)


def test_batch_shapes_and_jit(rng):
    metric = Kerr(mass=1.0, spin=0.7)
    x_up = bl_points(rng, 6, 1.0, 0.7).reshape(2, 3, 4)
    p_down = jnp.asarray(rng.normal(size=(2, 3, 4)))
    assert fast(metric).g_dd(x_up).shape == (2, 3, 4, 4)
    assert fast(metric).dg_dd(x_up).shape == (2, 3, 4, 4, 4)
    assert fast(metric).hamiltonian(x_up, p_down).shape == (2, 3)
    assert fast(metric).zamo_tetrad(x_up).shape == (2, 3, 4, 4)
    assert fast(metric).g_dd(x_up[0, 0]).shape == (4, 4)  # one unbatched event
    # eager and jitted agree (XLA may reorder the arithmetic: a few ulps)
    for got, want in zip(
        fast(metric).hamiltonian_rhs(x_up, p_down), metric.hamiltonian_rhs(x_up, p_down)
    ):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-14)


# --------------------------------------------------------------------------------- parameters
def test_parameters_are_pytree_leaves_and_differentiable():
    kerr = Kerr(mass=1.0, spin=0.5)
    assert jax.tree_util.tree_leaves(kerr) == [1.0, 0.5]
    # the Kerr-Schild direction is a static (compile-time) field, not a leaf
    assert jax.tree_util.tree_leaves(KerrSchild(mass=1.0, spin=0.5, ingoing=False)) == [1.0, 0.5]
    x_up = jnp.asarray([0.0, 5.0, 1.1, 0.3])

    def g_tphi(spin):
        return Kerr(mass=1.0, spin=spin).g_dd(x_up)[0, 3]

    # d/d chi of -2 chi r sin^2 / (r^2 + chi^2 cos^2) = -2 r s^2 (r^2 - chi^2 c^2) / rho^4
    r, theta, chi = 5.0, 1.1, 0.5
    rho2 = r**2 + (chi * math.cos(theta)) ** 2
    expected = -2 * r * math.sin(theta) ** 2 * (r**2 - (chi * math.cos(theta)) ** 2) / rho2**2
    np.testing.assert_allclose(jax.jit(jax.grad(g_tphi))(0.5), expected, rtol=1e-13)
    # vmap over the spin: one metric per batch element
    spins = jnp.asarray([0.0, 0.3, 0.9])
    batched = jax.jit(jax.vmap(lambda s: Kerr(mass=1.0, spin=s).g_dd(x_up)))(spins)
    for i, s in enumerate([0.0, 0.3, 0.9]):
        np.testing.assert_allclose(batched[i], fast(Kerr(mass=1.0, spin=s)).g_dd(x_up), rtol=1e-15)
    # dr_+/d chi = -chi / sqrt(1 - chi^2)
    grad_r_plus = jax.grad(lambda s: Kerr(mass=1.0, spin=s).horizon_radius())(0.6)
    np.testing.assert_allclose(grad_r_plus, -0.6 / 0.8, rtol=1e-14)


@pytest.mark.parametrize("cls", [Kerr, KerrSchild])
@pytest.mark.parametrize("spin", [1.2, 1.0, -0.1, float("nan")])
def test_spin_outside_range_is_rejected(cls, spin):
    with pytest.raises(ValueError, match=r"spin a/M = .* is outside \[0, 1\).*naked singularity"):
        cls.create(mass=1.0, spin=spin)


def test_spin_error_message_and_mass_checks():
    with pytest.raises(ValueError, match=r"^spin a/M = 1\.2 is outside \[0, 1\): "):
        Kerr.create(mass=1, spin=1.2)
    for bad_mass in [0.0, -1.0, float("inf")]:
        with pytest.raises(ValueError, match=r"mass M = .* must be a finite number > 0"):
            Kerr.create(mass=bad_mass, spin=0.5)
        with pytest.raises(ValueError, match=r"mass M"):
            Schwarzschild.create(mass=bad_mass)
        with pytest.raises(ValueError, match=r"mass M"):
            KerrSchild.create(mass=bad_mass, spin=0.1)
    assert Kerr.create(mass=1, spin=0.999).spin == 0.999
    assert KerrSchild.create(spin=0.0).mass == 1.0


# -------------------------------------------------------------------------------------- limits
def test_kerr_with_zero_spin_is_schwarzschild(rng):
    kerr, schw = Kerr(mass=1.3, spin=0.0), Schwarzschild(mass=1.3)
    x_up = bl_points(rng, 48, 1.3, 0.0)
    p_down = jnp.asarray(rng.normal(size=x_up.shape))
    # same components from different formulas: a few ulps, hence 1e-14 relative
    for method in ("g_dd", "g_uu", "dg_dd"):
        np.testing.assert_allclose(
            getattr(fast(kerr), method)(x_up),
            getattr(fast(schw), method)(x_up),
            rtol=1e-14,
            atol=1e-14,
        )
    for got, want in zip(
        fast(kerr).hamiltonian_rhs(x_up, p_down), fast(schw).hamiltonian_rhs(x_up, p_down)
    ):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(
        fast(kerr).zamo_tetrad(x_up), fast(schw).static_tetrad(x_up), rtol=1e-14, atol=1e-14
    )


def test_zero_mass_is_minkowski(rng):
    flat_sph, flat = MinkowskiSpherical(), Minkowski()
    x_sph = bl_points(rng, 48, 0.0, 0.0)
    x_cart = metrics.cartesian_from_spherical(x_sph)
    # M = 0 exactly (a = spin M = 0 too): exactly flat
    for metric in (Kerr(mass=0.0, spin=0.9), Schwarzschild(mass=0.0)):
        np.testing.assert_allclose(fast(metric).g_dd(x_sph), fast(flat_sph).g_dd(x_sph), atol=1e-15)
    np.testing.assert_allclose(
        KerrSchild(mass=0.0, spin=0.9).g_dd(x_cart), fast(flat).g_dd(x_cart), atol=1e-15
    )
    # M -> 0: the deviation is O(M / r) with r >= 0.5 here, so below 1e-8 for M = 1e-9
    for metric, x, ref in (
        (Kerr(mass=1e-9, spin=0.9), x_sph, flat_sph),
        (Schwarzschild(mass=1e-9), x_sph, flat_sph),
        (KerrSchild(mass=1e-9, spin=0.9), x_cart, flat),
    ):
        scaled_allclose(fast(metric).g_dd(x), fast(ref).g_dd(x), 1e-8)


# ------------------------------------------------------------------------------------ charts
@pytest.mark.parametrize("spin", [0.0, 0.6, 0.999])
@pytest.mark.parametrize("ingoing", [True, False])
def test_kerr_schild_pulls_back_to_boyer_lindquist(spin, ingoing, rng):
    kerr, ks = Kerr(mass=1.0, spin=spin), KerrSchild(mass=1.0, spin=spin, ingoing=ingoing)
    x_bl = bl_points(rng, 48, 1.0, spin)
    x_ks = metrics.kerr_schild_from_boyer_lindquist(x_bl, 1.0, spin, ingoing)
    jac = metrics.kerr_schild_from_boyer_lindquist_jacobian(x_bl, 1.0, spin, ingoing)
    # the closed-form Jacobian against autodiff of the chart map (exact up to rounding)
    jac_auto = jax.jit(
        jax.vmap(
            jax.jacfwd(lambda x: metrics.kerr_schild_from_boyer_lindquist(x, 1.0, spin, ingoing))
        )
    )(x_bl)
    scaled_allclose(jac, jac_auto, 1e-12)
    # g_BL = J^T g_KS J (a tensor pulled back through the chart map)
    pulled = jnp.swapaxes(jac, -1, -2) @ fast(ks).g_dd(x_ks) @ jac
    scaled_allclose(pulled, fast(kerr).g_dd(x_bl), 1e-10)
    # the null condition (any H, in fact) is chart independent: H_BL(x, p) = H_KS(x', J^-T p)
    p_bl = null_momenta(kerr, x_bl, rng)
    x2, p_ks = (
        fast(kerr).to_chart(x_bl, p_bl, chart="kerr_schild")
        if ingoing
        else fast(kerr).to_kerr_schild(x_bl, p_bl, ingoing=False)
    )
    np.testing.assert_allclose(x2, x_ks, rtol=1e-15, atol=1e-13)
    np.testing.assert_allclose(
        fast(ks).hamiltonian(x_ks, p_ks), fast(kerr).hamiltonian(x_bl, p_bl), atol=1e-12
    )
    p_generic = jnp.asarray(rng.normal(size=x_bl.shape))
    _, p_generic_ks = fast(kerr).to_kerr_schild(x_bl, p_generic, ingoing=ingoing)
    scaled_allclose(
        fast(ks).hamiltonian(x_ks, p_generic_ks),
        fast(kerr).hamiltonian(x_bl, p_generic),
        1e-12,
        axes=(),
    )
    # and back: positions (phi mod 2 pi) and covectors round-trip
    x_back, p_back = fast(ks).to_chart(x_ks, p_ks, chart="boyer_lindquist")
    np.testing.assert_allclose(x_back[:, :3], x_bl[:, :3], atol=1e-11)
    np.testing.assert_allclose(np.angle(np.exp(1j * (x_back[:, 3] - x_bl[:, 3]))), 0, atol=1e-12)
    scaled_allclose(p_back, p_bl, 1e-11)
    # the constants of motion agree between the charts
    c_bl, c_ks = fast(kerr).conserved(x_bl, p_bl), fast(ks).conserved(x_ks, p_ks)
    for key in ("E", "L_z", "Q"):
        scaled_allclose(c_ks[key], c_bl[key], 1e-10, axes=())
    # radial velocity (default jvp of the quartic root in KS) equals dr/dlambda in BL
    scaled_allclose(
        fast(ks).radial_velocity(x_ks, p_ks), fast(kerr).radial_velocity(x_bl, p_bl), 1e-11, axes=()
    )


def test_flat_and_schwarzschild_chart_maps(rng):
    x_sph = bl_points(rng, 48, 0.0, 0.0)
    p_sph = jnp.asarray(rng.normal(size=x_sph.shape))
    flat_sph, flat = MinkowskiSpherical(), Minkowski()
    x_cart, p_cart = flat_sph.to_chart(x_sph, p_sph, "cartesian")
    np.testing.assert_allclose(
        fast(flat).hamiltonian(x_cart, p_cart),
        fast(flat_sph).hamiltonian(x_sph, p_sph),
        rtol=1e-12,
        atol=1e-12,
    )
    x_back, p_back = flat.to_chart(x_cart, p_cart, "spherical")
    np.testing.assert_allclose(x_back[:, :3], x_sph[:, :3], atol=1e-12)
    scaled_allclose(p_back, p_sph, 1e-12)
    # E, L_z = (x cross p)_z and Q = |x cross p|^2 - L_z^2 against p_phi and p_theta^2 + ...
    c_cart, c_sph = fast(flat).conserved(x_cart, p_cart), fast(flat_sph).conserved(x_sph, p_sph)
    for key in ("E", "L_z", "Q"):
        scaled_allclose(c_cart[key], c_sph[key], 1e-11, axes=())
    schw, ks0 = Schwarzschild(mass=1.0), KerrSchild(mass=1.0, spin=0.0)
    x_s = bl_points(rng, 48, 1.0, 0.0)
    p_s = null_momenta(schw, x_s, rng)
    x_k, p_k = schw.to_chart(x_s, p_s, "kerr_schild")
    np.testing.assert_allclose(fast(ks0).hamiltonian(x_k, p_k), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="no map to chart 'kerr_schild'"):
        flat.to_chart(x_cart, p_cart, "kerr_schild")
    same_x, same_p = flat.to_chart(x_cart, p_cart, "cartesian")
    assert same_x is x_cart and same_p is p_cart


@jax.jit
def _rk4(metric, x_up, p_down, step, n_steps):
    """Classical RK4 on Hamilton's equations (a test oracle, fixed step; step and n_steps are
    traced, so one compile serves every call with the same metric class and batch shape)."""

    def rhs(state):
        return metric.hamiltonian_rhs(*state)

    def body(_, state):
        k1 = rhs(state)
        k2 = rhs(jax.tree_util.tree_map(lambda s, k: s + 0.5 * step * k, state, k1))
        k3 = rhs(jax.tree_util.tree_map(lambda s, k: s + 0.5 * step * k, state, k2))
        k4 = rhs(jax.tree_util.tree_map(lambda s, k: s + step * k, state, k3))
        return jax.tree_util.tree_map(
            lambda s, a, b, c, d: s + step / 6.0 * (a + 2 * b + 2 * c + d), state, k1, k2, k3, k4
        )

    return jax.lax.fori_loop(0, n_steps, body, (x_up, p_down))


@pytest.mark.parametrize("ingoing", [True, False])
def test_boyer_lindquist_and_kerr_schild_give_the_same_rays(ingoing, rng):
    """Integrate the same rays in both charts and map the end points: with RK4 at step 0.02 M
    the truncation error is ~1e-8 (checked against step 0.01 below), so 1e-6."""
    spin = 0.9
    kerr, ks = Kerr(mass=1.0, spin=spin), KerrSchild(mass=1.0, spin=spin, ingoing=ingoing)
    x_bl = jnp.asarray([[0.0, 12.0, 1.2, 0.3], [0.0, 8.0, 1.9, -2.0], [0.0, 20.0, 0.6, 1.0]])
    p_bl = null_momenta(kerr, x_bl, rng)
    x_ks, p_ks = fast(kerr).to_kerr_schild(x_bl, p_bl, ingoing=ingoing)
    step, n_steps = -0.02, 1000  # backward in lambda, as the tracer does
    end_bl = _rk4(kerr, x_bl, p_bl, step, n_steps)
    end_ks = _rk4(ks, x_ks, p_ks, step, n_steps)
    assert np.all(np.asarray(end_bl[0][:, 1]) > kerr.horizon_radius() + 0.5)  # stayed outside
    mapped_x, mapped_p = fast(kerr).to_kerr_schild(*end_bl, ingoing=ingoing)
    np.testing.assert_allclose(mapped_x, end_ks[0], atol=1e-6)
    np.testing.assert_allclose(mapped_p, end_ks[1], atol=1e-6)
    # invariants along the rays: H = 0, E, L_z, Q (RK4 drift ~1e-9 at this step)
    for metric, (x0, p0), (x1, p1) in ((kerr, (x_bl, p_bl), end_bl), (ks, (x_ks, p_ks), end_ks)):
        np.testing.assert_allclose(fast(metric).hamiltonian(x1, p1), 0.0, atol=1e-8)
        c0, c1 = fast(metric).conserved(x0, p0), fast(metric).conserved(x1, p1)
        for key in ("E", "L_z", "Q"):
            np.testing.assert_allclose(c1[key], c0[key], rtol=1e-8, atol=1e-8)


def test_rk4_step_oracle_converges(rng):
    """The RK4 helper itself: halving the step shrinks the end-point error ~16x (order 4), so
    the 1e-6 tolerance above is set by the chart maps, not by the oracle."""
    kerr = Kerr(mass=1.0, spin=0.9)
    x_bl = jnp.asarray([[0.0, 12.0, 1.2, 0.3], [0.0, 8.0, 1.9, -2.0], [0.0, 20.0, 0.6, 1.0]])
    p_bl = null_momenta(kerr, x_bl, rng)
    coarse = _rk4(kerr, x_bl, p_bl, -0.04, 500)[0]
    fine = _rk4(kerr, x_bl, p_bl, -0.02, 1000)[0]
    finest = _rk4(kerr, x_bl, p_bl, -0.01, 2000)[0]
    ratio = np.max(np.abs(coarse - fine)) / np.max(np.abs(fine - finest))
    assert 10.0 < ratio < 22.0  # 2^4 = 16 for a fourth-order method
    assert np.max(np.abs(fine - finest)) < 1e-7


def test_kerr_schild_carries_rays_over_the_pole(rng):
    """A ray with L_z = 0 through the axis (where Boyer-Lindquist is singular) stays null and
    keeps E, L_z = 0 and Q in Kerr-Schild (RK4 drift bound 1e-8)."""
    ks = KerrSchild(mass=1.0, spin=0.9, ingoing=False)
    x_up = jnp.asarray([[0.0, 6.0, 0.0, 2.0]])
    # covariant spatial part along -x and +z with p_y = 0, so L_z = x p_y - y p_x = 0
    spatial = np.asarray([-0.8, 0.0, 0.6])
    # make it null by solving for p_t at fixed spatial part (quadratic in p_t, pick p^t > 0)
    g_uu = np.asarray(fast(ks).g_uu(x_up))[0]
    qa, qb, qc = g_uu[0, 0], 2 * g_uu[0, 1:] @ spatial, spatial @ g_uu[1:, 1:] @ spatial
    roots = np.real(np.roots([qa, qb, qc]))
    # future directed: p^t = g^tt p_t + g^ti p_i > 0
    p_t = [root for root in roots if g_uu[0, 0] * root + g_uu[0, 1:] @ spatial > 0][0]
    p_down = jnp.asarray([[p_t, *spatial]])
    end = _rk4(ks, x_up, p_down, 0.02, 600)
    xs = np.asarray(end[0])
    assert xs[0, 1] < -1.0  # went through x = 0
    np.testing.assert_allclose(fast(ks).hamiltonian(*end), 0.0, atol=1e-8)
    c0, c1 = fast(ks).conserved(x_up, p_down), fast(ks).conserved(*end)
    np.testing.assert_allclose(c1["L_z"], 0.0, atol=1e-12)
    for key in ("E", "Q"):
        np.testing.assert_allclose(c1[key], c0[key], rtol=1e-8, atol=1e-8)


def test_minkowski_spherical_rays_are_straight_lines(rng):
    """The spherical chart's geodesics, mapped to Cartesian, are x0 + lambda p^up (closed form);
    RK4 at step 0.01 gives ~1e-10."""
    flat_sph = MinkowskiSpherical()
    x_sph = jnp.asarray([[0.0, 10.0, 1.0, 0.5], [3.0, 7.0, 2.0, -1.0]])
    p_sph = null_momenta(flat_sph, x_sph, rng)
    end = _rk4(flat_sph, x_sph, p_sph, 0.01, 500)
    x_cart, p_cart = flat_sph.to_chart(x_sph, p_sph, "cartesian")
    p_up = p_cart * jnp.asarray([[-1.0, 1.0, 1.0, 1.0]])
    expected = x_cart + 5.0 * p_up
    np.testing.assert_allclose(metrics.cartesian_from_spherical(end[0]), expected, atol=1e-8)
    # Cartesian Minkowski: dp/dlambda is exactly zero
    dx, dp = Minkowski().hamiltonian_rhs(x_cart, p_cart)
    assert np.all(np.asarray(dp) == 0.0)
    np.testing.assert_array_equal(dx, p_up)


# ---------------------------------------------------------------------------------- observers
@pytest.mark.parametrize("name", list(METRICS))
@pytest.mark.parametrize("observer", ["static_tetrad", "zamo_tetrad"])
def test_tetrads_are_orthonormal(name, observer, rng):
    metric = METRICS[name]
    x_up = sample_points(metric, rng)  # outside the ergoregion, so the static observer exists
    e = getattr(fast(metric), observer)(x_up)
    gram = e @ fast(metric).g_dd(x_up) @ jnp.swapaxes(e, -1, -2)
    np.testing.assert_allclose(gram, np.broadcast_to(ETA, gram.shape), atol=1e-12)
    assert np.all(np.asarray(e[..., 0, 0]) > 0)  # leg 0 future directed


@pytest.mark.parametrize("name", list(METRICS))
def test_zamo_has_zero_angular_momentum(name, rng):
    metric = METRICS[name]
    x_up = sample_points(metric, rng)
    u_up = fast(metric).zamo_tetrad(x_up)[..., 0, :]
    u_down = jnp.einsum("...mn,...n->...m", fast(metric).g_dd(x_up), u_up)
    # L_z = u . d_phi; scale |u| |d_phi| <= ~100 here, so 1e-12 absolute is ~1e-14 relative
    np.testing.assert_allclose(fast(metric).axial_angular_momentum(x_up, u_down), 0.0, atol=1e-12)
    # and the ZAMO 4-velocity is the same vector field in both Kerr charts
    if isinstance(metric, KerrSchild):
        x_bl = metrics.boyer_lindquist_from_kerr_schild(
            x_up, metric.mass, metric.spin, metric.ingoing
        )
        jac = metrics.kerr_schild_from_boyer_lindquist_jacobian(
            x_bl, metric.mass, metric.spin, metric.ingoing
        )
        u_bl = metric.boyer_lindquist().zamo_tetrad(x_bl)[..., 0, :]
        scaled_allclose(u_up, metrics.push_vector(jac, u_bl), 1e-12)


@pytest.mark.parametrize("spin", [0.0, 0.6, 0.999])
def test_dngr_lapse_shift_against_metric_and_tetrad(spin, rng):
    """DNGR (A.1)-(A.3): the 3+1 quantities rebuild g_dd, and the ZAMO tetrad (built by
    Gram-Schmidt from g_dd alone) is u = (d_t + omega d_phi)/alpha, e_r = sqrt(Delta)/rho d_r,
    e_theta = d_theta/rho, e_phi = d_phi/varpi."""
    kerr = Kerr(mass=1.0, spin=spin)
    x_up = bl_points(rng, 48, 1.0, spin)
    r, theta = x_up[:, 1], x_up[:, 2]
    q = metrics.kerr_lapse_shift(r, theta, spin)
    g = np.asarray(fast(kerr).g_dd(x_up))
    scaled_allclose(-(q.alpha**2) + q.varpi**2 * q.omega**2, g[:, 0, 0], 1e-13, axes=())
    scaled_allclose(-(q.varpi**2) * q.omega, g[:, 0, 3], 1e-13, axes=())
    scaled_allclose(q.varpi**2, g[:, 3, 3], 1e-13, axes=())
    scaled_allclose(q.rho**2 / q.delta, g[:, 1, 1], 1e-13, axes=())
    e = np.asarray(fast(kerr).zamo_tetrad(x_up))
    expected = np.zeros_like(e)
    expected[:, 0, 0], expected[:, 0, 3] = 1 / q.alpha, q.omega / q.alpha
    expected[:, 1, 1] = np.sqrt(q.delta) / q.rho
    expected[:, 2, 2] = 1 / q.rho
    expected[:, 3, 3] = 1 / q.varpi
    scaled_allclose(e, expected, 1e-12)


# ------------------------------------------------------------------------ stop tests, NaN-free
def test_terminal_and_escaped():
    kerr = Kerr(mass=1.0, spin=0.6)  # r_+ = 1.8
    x = jnp.asarray(
        [[0.0, 1.8 * (1 + 1e-4), 1.0, 0.0], [0.0, 1.8 * 1.01, 1.0, 0.0], [0.0, 1.5, 1.0, 0.0]]
    )
    np.testing.assert_array_equal(kerr.terminal(x), [True, False, True])
    ks = KerrSchild(mass=1.0, spin=0.6)
    inside = jnp.asarray([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 3.0]])
    np.testing.assert_array_equal(ks.terminal(inside), [True, False])
    assert not np.any(np.asarray(Minkowski().terminal(jnp.zeros((3, 4)))))
    far = jnp.asarray([[0.0, 200.0, 1.0, 0.0]] * 2)
    p = jnp.asarray([[-1.0, 0.5, 0.1, 0.2], [-1.0, -0.5, 0.1, 0.2]])
    np.testing.assert_array_equal(kerr.escaped(far, p, 100.0), [True, False])
    np.testing.assert_array_equal(kerr.escaped(far, p, 300.0), [False, False])
    flat_x = jnp.asarray([[0.0, 100.0, 0.0, 0.0]] * 2)
    flat_p = jnp.asarray([[-1.0, 1.0, 0.0, 0.0], [-1.0, -1.0, 0.0, 0.0]])
    np.testing.assert_array_equal(Minkowski().escaped(flat_x, flat_p, 50.0), [True, False])


def test_singular_points_give_finite_values():
    """Boyer-Lindquist on the axis and on the horizon, Kerr-Schild on the ring: finite, no NaN
    (a ray there gets a status, never a NaN)."""
    kerr = Kerr(mass=1.0, spin=0.9)
    r_plus = kerr.horizon_radius()
    x = jnp.asarray([[0.0, 5.0, 0.0, 0.0], [0.0, 5.0, np.pi, 1.0], [0.0, r_plus, 1.0, 0.0]])
    p = jnp.asarray([[-1.0, 0.3, 0.2, 0.0]] * 3)
    bl, ks_fast = fast(kerr), fast(KerrSchild(mass=1.0, spin=0.9))
    outputs = [
        bl.g_dd(x),
        bl.g_uu(x),
        bl.dg_dd(x),
        *bl.hamiltonian_rhs(x, p),
        bl.zamo_tetrad(x),
        bl.static_tetrad(x),
        *bl.conserved(x, p).values(),
    ]
    ring = jnp.asarray([[0.0, 0.9, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]])
    outputs += [
        ks_fast.g_dd(ring),
        ks_fast.g_uu(ring),
        ks_fast.dg_dd(ring),
        *ks_fast.hamiltonian_rhs(ring, p),
        *ks_fast.conserved(ring, p).values(),
    ]
    for out in outputs:
        assert np.all(np.isfinite(np.asarray(out)))


def test_kerr_schild_is_regular_on_the_axis():
    """On the axis Kerr-Schild needs no floor: its derivatives there match finite differences
    (BL's would diverge), to the 1e-7 of the central-difference oracle."""
    ks = KerrSchild(mass=1.0, spin=0.9)
    x = jnp.asarray([[0.0, 0.0, 0.0, 4.0], [0.0, 0.0, 0.0, -6.0]])
    dg = np.asarray(fast(ks).dg_dd(x))
    h = 1e-5
    for lam in range(4):
        step = jnp.zeros((1, 4)).at[0, lam].set(h)
        fd = (fast(ks).g_dd(x + step) - fast(ks).g_dd(x - step)) / (2 * h)
        scaled_allclose(dg[:, lam], fd, 1e-7)


# ---------------------------------------------------------------------------- orbits (BPT72)
# BPT72, DNGR A.6: a, r_+, r_ph pro, r_ph retro, r_isco pro, r_isco retro, eta (6 decimals)
REFS_TABLE_4_1 = [
    (0.0, 2.0, 3.0, 3.0, 6.0, 6.0, 0.057191),
    (0.5, 1.866025, 2.347296, 3.532089, 4.233003, 7.554585, 0.082118),
    (0.6, 1.800000, 2.188914, 3.629850, 3.829069, 7.850686, 0.091213),
    (0.9, 1.435890, 1.557855, 3.910268, 2.320883, 8.717352, 0.155753),
    (0.99, 1.141067, 1.167642, 3.991103, 1.454498, 8.971861, 0.264030),
    (0.998, 1.063214, 1.073909, 3.998222, 1.236971, 8.994374, 0.320994),
    (0.999, 1.044710, 1.052081, 3.999111, 1.181765, 8.997187, 0.339794),
]


@pytest.mark.parametrize("row", REFS_TABLE_4_1, ids=lambda row: f"a={row[0]}")
def test_refs_table_radii_and_efficiency(row):
    a, r_plus, r_ph_pro, r_ph_retro, r_isco_pro, r_isco_retro, eta = row
    got = [
        metrics.horizon_radius(a),
        metrics.photon_orbit_radius(a, prograde=True),
        metrics.photon_orbit_radius(a, prograde=False),
        metrics.isco_radius(a, prograde=True),
        metrics.isco_radius(a, prograde=False),
        metrics.radiative_efficiency(a),
    ]
    # the table has 6 decimals: rounding error <= 5e-7, so 1e-6
    np.testing.assert_allclose(
        got, [r_plus, r_ph_pro, r_ph_retro, r_isco_pro, r_isco_retro, eta], atol=1e-6
    )
    np.testing.assert_allclose(Kerr(mass=1.0, spin=a).horizon_radius(), r_plus, atol=1e-6)
    np.testing.assert_allclose(metrics.horizon_radius(a, mass=2.0), 2 * r_plus, atol=2e-6)


@pytest.mark.parametrize("spin", [0.0, 0.5, 0.9, 0.999])
@pytest.mark.parametrize("prograde", [True, False])
def test_circular_orbits_are_geodesics_of_the_metric(spin, prograde):
    """BPT72 circular orbits against Kerr.g_dd: u = u^t (1, 0, 0, Omega) is unit timelike and
    lowers to (-E, 0, 0, L); the radial force vanishes (dg/dr contracted with u u = 0); and
    E(r) is stationary at the ISCO (autodiff dE/dr)."""
    kerr = Kerr(mass=1.0, spin=spin)
    r_isco = float(metrics.isco_radius(spin, prograde))
    r = jnp.asarray([r_isco, r_isco + 0.5, 10.0, 30.0])
    orbit = metrics.circular_orbit(r, spin, prograde)
    zero = jnp.zeros_like(r)
    x_up = jnp.stack([zero, r, zero + np.pi / 2, zero], axis=-1)
    u_up = jnp.stack([orbit.u_t_up, zero, zero, orbit.u_t_up * orbit.omega], axis=-1)
    g = fast(kerr).g_dd(x_up)
    u_down = jnp.einsum("...mn,...n->...m", g, u_up)
    np.testing.assert_allclose(jnp.einsum("...m,...m->...", u_down, u_up), -1.0, atol=1e-12)
    np.testing.assert_allclose(u_down[:, 0], -orbit.energy, rtol=1e-12)
    np.testing.assert_allclose(u_down[:, 3], orbit.angular_momentum, rtol=1e-12)
    radial_force = jnp.einsum("...mn,...m,...n->...", fast(kerr).dg_dd(x_up)[:, 1], u_up, u_up)
    np.testing.assert_allclose(radial_force, 0.0, atol=1e-12)
    de_dr = jax.grad(lambda rr: metrics.circular_orbit(rr, spin, prograde).energy)(r_isco)
    assert abs(float(de_dr)) < 1e-7  # analytic zero; the ISCO formula is exact to rounding


# Bardeen 1973 critical curve at theta_o = 90 deg: alpha = -b_o(r) at r_ph,pro/retro
REFS_TABLE_4_2_EDGE_ON = [
    (0.5, -4.09622, 6.13816),
    (0.9, -2.84439, 6.83224),
    (0.99, -2.25170, 6.98324),
    (0.999, -2.07813, 6.99824),
]
# Bardeen 1973, face on: r_polar (b_o = 0) and the ring radius sqrt(q_o + a^2)
REFS_TABLE_4_2_FACE_ON = [
    (0.5, 2.883218, 5.120531),
    (0.9, 2.559997, 4.916063),
    (0.99, 2.430983, 4.838284),
    (0.999, 2.415918, 4.829426),
]


@pytest.mark.parametrize("row", REFS_TABLE_4_2_EDGE_ON, ids=lambda row: f"a={row[0]}")
def test_spherical_photon_orbits_edge_on_critical_curve(row):
    a, alpha_min, alpha_max = row
    b_pro, q_pro = metrics.spherical_photon_orbit(metrics.photon_orbit_radius(a, True), a)
    b_retro, q_retro = metrics.spherical_photon_orbit(metrics.photon_orbit_radius(a, False), a)
    # the table's extremes come from a sampled r grid: they sit up to 9e-5 inside the exact
    # end points -b_o(r_ph) (the face-on table, from a root find, agrees to 1e-6), hence 1.5e-4
    np.testing.assert_allclose([-b_pro, -b_retro], [alpha_min, alpha_max], atol=1.5e-4)
    # equatorial circular photon orbits have Q = 0 (closed form, rounding only)
    np.testing.assert_allclose([q_pro, q_retro], 0.0, atol=1e-9)


@pytest.mark.parametrize("row", REFS_TABLE_4_2_FACE_ON, ids=lambda row: f"a={row[0]}")
def test_spherical_photon_orbits_face_on_ring(row):
    a, r_polar_ref, radius_ref = row
    r_lo, r_hi = (
        float(metrics.photon_orbit_radius(a, True)),
        float(metrics.photon_orbit_radius(a, False)),
    )
    r_polar = scipy.optimize.brentq(
        lambda r: float(metrics.spherical_photon_orbit(r, a)[0]),
        r_lo + 1e-9,
        r_hi - 1e-9,
        xtol=1e-13,
    )
    _, q = metrics.spherical_photon_orbit(r_polar, a)
    np.testing.assert_allclose([r_polar, math.sqrt(q + a**2)], [r_polar_ref, radius_ref], atol=1e-6)
