"""Backend parity (jax vs torch + torchdiffeq) and gradients with respect to the spin.

One test body runs on a ``backend`` fixture (docs/backends.md); references are independent
numbers: straight lines in Minkowski, conserved E, L_z, Carter's Q (Kerr) and B^2 (wormhole),
the other backend's answer, and central finite differences for the gradients.

Tolerances: both backends run dop853 / dopri8 at rtol 1e-12, atol 1e-14; their final states
then sit ~1e-11 from the exact flow (measured), so 1e-9 relative leaves a factor ~100 for
step-sequence noise. Conserved quantities are kept to ~1e-11 at these tolerances; 1e-9 again.
"""

from __future__ import annotations

import importlib.util
import pathlib

import jax.numpy as jnp
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchdiffeq")
# one intra-op thread: small batches gain nothing from more, and on shared cores torch's
# OpenMP threads wait on each other (benchmarks/bench_backends.py: 10x slower with 2)
torch_module = __import__("torch")
torch_module.set_num_threads(1)

import metrics  # noqa: E402
from geodesic.ode import IntegratorSettings  # noqa: E402
from geodesic.ode._status import Status  # noqa: E402
from geodesic.rays._backend import JaxBackend, to_numpy, trace  # noqa: E402
from geodesic.rays._backend_torch import TorchBackend, observer_beams_torch  # noqa: E402
from geodesic.rays._beams import observer_beams  # noqa: E402
from geodesic.rays._stops import Stops  # noqa: E402
from geodesic.rays._trace import TraceSettings  # noqa: E402

SETTINGS = TraceSettings(
    beams=False, integrator=IntegratorSettings(method="dop853", rtol=1e-12, atol=1e-14)
)
STOPS = Stops(r_escape=1e3)


@pytest.fixture(params=["jax", "torch"])
def backend(request):
    return request.param


def _spherical_case(metric, r_camera, psi_deg, tilt=0.3):
    psi = np.radians(psi_deg)
    view = np.stack([-np.cos(psi), np.sin(psi) * np.cos(tilt), np.sin(psi) * np.sin(tilt)], -1)
    x = np.tile([0.0, r_camera, np.pi / 2 - 0.2, 0.0], (len(psi), 1))
    tetrad = metric.zamo_tetrad(jnp.asarray(x))
    return observer_beams(metric, x, view, tetrad=tetrad)


def _cases():
    # fixed rays: for each metric some stop on the horizon, some escape, some near-critical
    kerr, schw = metrics.Kerr(spin=0.9), metrics.Schwarzschild()
    dneg = metrics.DnegWormhole.create()
    flat = metrics.Minkowski()
    x = np.tile([0.0, 5.0, 1.0, -2.0], (3, 1))
    view = np.array([[-1.0, 0.0, 0.0], [0.3, 0.5, -0.8], [0.1, -0.2, 1.0]])  # off the pole
    return {
        "kerr": (kerr, _spherical_case(kerr, 10.0, [15.0, 26.0, 60.0])),
        "schwarzschild": (schw, _spherical_case(schw, 10.0, [20.0, 28.5, 90.0])),
        "dneg": (dneg, _spherical_case(dneg, 4.0, [10.0, 40.0, 120.0])),
        "minkowski": (flat, observer_beams(flat, x, view, tetrad=flat.static_tetrad(x))),
    }


CASES = _cases()
_CACHE = {}


def _hits(name, backend):
    if (name, backend) not in _CACHE:
        metric, beams = CASES[name]
        _CACHE[name, backend] = to_numpy(trace(metric, beams, STOPS, SETTINGS, backend=backend))
    return _CACHE[name, backend]


@pytest.mark.parametrize("name", ["kerr", "schwarzschild", "dneg"])
def test_conserved_quantities(backend, name):
    metric, beams = CASES[name]
    hits = _hits(name, backend)
    assert np.all(np.isin(hits.status, [Status.SKY, Status.HORIZON]))
    start = {k: np.asarray(v) for k, v in metric.conserved(beams.x_up, beams.p_down).items()}
    end = {
        k: np.asarray(v)
        for k, v in metric.conserved(jnp.asarray(hits.x_up), jnp.asarray(hits.p_down)).items()
    }
    for key in start:
        # E, L_z exact by symmetry of the flow; Q, B^2 by integration: ~1e-11 measured
        np.testing.assert_allclose(end[key], start[key], rtol=1e-9, atol=1e-9, err_msg=key)
    # |H| along the ray (null: 0). Near the horizon p_r ~ 1/Delta ~ 1e3 and H's rounding
    # and truncation scale with p^2, so those rays get 1e-7 (1e-13 of p_r^2); the others 1e-9
    sky = hits.status == Status.SKY
    assert np.all(hits.constraint[sky] < 1e-9)
    assert np.all(hits.constraint[~sky] < 1e-7)


def test_minkowski_straight_lines(backend):
    metric, beams = CASES["minkowski"]
    hits = _hits("minkowski", backend)
    assert np.all(hits.status == Status.SKY)
    x0, p0 = np.asarray(beams.x_up), np.asarray(beams.p_down)
    dx = p0 * np.array([-1.0, 1.0, 1.0, 1.0])  # g^{mu nu} p_nu
    # closed form: x(lambda) = x0 + lambda dx, with |x(lambda)| = r_escape at lambda < 0
    b = np.sum(x0[:, 1:] * dx[:, 1:], -1)
    a = np.sum(dx[:, 1:] ** 2, -1)
    c = np.sum(x0[:, 1:] ** 2, -1) - STOPS.r_escape**2
    lam = (-b - np.sqrt(b * b - a * c)) / a
    np.testing.assert_allclose(hits.affine, lam, rtol=1e-11)
    np.testing.assert_allclose(hits.x_up, x0 + lam[:, None] * dx, rtol=1e-11, atol=1e-9)
    direction = -dx[:, 1:] / np.linalg.norm(dx[:, 1:], axis=-1, keepdims=True)
    # the sky point is where the backward ray goes: minus the photon's direction
    np.testing.assert_allclose(np.cos(hits.sky_theta), direction[:, 2], atol=1e-12)


@pytest.mark.parametrize("name", list(CASES))
def test_parity_final_states_and_sky(name):
    jax_hits, torch_hits = _hits(name, "jax"), _hits(name, "torch")
    np.testing.assert_array_equal(torch_hits.status, jax_hits.status)
    # 1e-9 relative per component; the 1e-9 floor is for components that pass through 0
    for field in ("x_up", "p_down", "affine"):
        np.testing.assert_allclose(
            getattr(torch_hits, field),
            getattr(jax_hits, field),
            rtol=1e-9,
            atol=1e-9,
            err_msg=field,
        )
    # sky angles in radians: 1e-9 absolute (1e-11 measured)
    np.testing.assert_allclose(torch_hits.sky_theta, jax_hits.sky_theta, atol=1e-9)
    np.testing.assert_allclose(torch_hits.sky_phi, jax_hits.sky_phi, atol=1e-9)


# ------------------------------------------------------------------------------- gradients
_X = np.array([[0.0, 10.0, np.pi / 2, 0.0]])
_VIEW = np.array([[-np.cos(0.6), np.sin(0.6) * 0.6, np.sin(0.6) * 0.8]])


def _sky_phi(spin, backend):
    """sky phi (rad) of one fixed pixel of a ZAMO camera at r = 10, as a function of spin."""
    metric = metrics.Kerr(spin=spin)
    if backend == "torch":
        beams = observer_beams_torch(metric, _X, _VIEW)
        return trace(metric, beams, STOPS, SETTINGS, backend=TorchBackend()).sky_phi[0]
    beams = observer_beams(metric, _X, _VIEW, tetrad=metric.zamo_tetrad(jnp.asarray(_X)))
    return trace(metric, beams, STOPS, SETTINGS, backend=JaxBackend(differentiable=True)).sky_phi[0]


def _autodiff(spin, backend):
    if backend == "torch":
        s = torch.tensor(spin, dtype=torch.float64, requires_grad=True)
        _sky_phi(s, "torch").backward()
        return float(s.grad)
    import jax

    return float(jax.jvp(lambda s: _sky_phi(s, "jax"), (spin,), (1.0,))[1])


@pytest.mark.parametrize(
    "grad_backend",
    [
        "torch",
        # forward mode through the whole compiled loop: ~100 s to compile on a 2-core machine
        pytest.param("jax", marks=pytest.mark.slow),
    ],
)
def test_sky_angle_gradient_wrt_spin(grad_backend):
    spin, h = 0.6, 1e-4
    derivative = _autodiff(spin, grad_backend)
    with torch.no_grad():
        values = [
            float(
                _sky_phi(
                    torch.tensor(spin + d, dtype=torch.float64)
                    if grad_backend == "torch"
                    else spin + d,
                    grad_backend,
                )
            )
            for d in (h, -h)
        ]
    finite_difference = (values[0] - values[1]) / (2 * h)
    # FD truncation ~h^2 phi''' ~ 1e-8 and integration noise ~1e-12 / h ~ 1e-8: 1e-6 relative
    assert derivative == pytest.approx(finite_difference, rel=1e-6)
    assert abs(derivative) > 0.1  # frame dragging moves this pixel's sky point


def _fit_example():
    path = pathlib.Path(__file__).parents[2] / "validation" / "fit_spin_example.py"
    spec = importlib.util.spec_from_file_location("fit_spin_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_smoothed_shadow_objective_gradient():
    example = _fit_example()
    target = example.soft_shadow(torch.tensor(0.9, dtype=torch.float64)).detach()
    spin = torch.tensor(0.5, dtype=torch.float64, requires_grad=True)
    loss = example.objective(spin, target)
    loss.backward()
    h = 1e-5
    with torch.no_grad():
        up = example.objective(torch.tensor(0.5 + h, dtype=torch.float64), target)
        down = example.objective(torch.tensor(0.5 - h, dtype=torch.float64), target)
    # smooth in spin (closed-form margin, soft-min, sigmoid): FD error ~h^2 ~ 1e-10 relative
    assert float(spin.grad) == pytest.approx(float((up - down) / (2 * h)), rel=1e-6)
    assert float(spin.grad) < 0  # the loss falls toward the target spin 0.9


# --------------------------------------------------------- one physics source: the sky map
def _through_throat_beams(metric, l_camera, psi):
    """Rays in the equatorial plane from a static camera at l_camera, psi (rad) from the
    throat's direction toward +phi-hat: impact parameter b = r(l_c) sin psi."""
    x = np.tile([0.0, l_camera, np.pi / 2, 0.0], (len(psi), 1))
    view = np.stack([-np.cos(psi), 0.0 * psi, np.sin(psi)], axis=-1)
    return observer_beams(metric, x, view, tetrad=metric.static_tetrad(jnp.asarray(x)))


def _ellis_sweep(b, l_camera, rho=1.0):
    """Polar angle swept from l_camera to l -> -inf by an Ellis ray of impact parameter
    b < rho (r^2 = l^2 + rho^2, dphi/dl = b / (r sqrt(r^2 - b^2)); quadrature)."""
    from scipy.integrate import quad

    def rate(l):
        r2 = l * l + rho * rho
        return b / np.sqrt(r2 * (r2 - b * b))

    parts = [
        quad(rate, -np.inf, 0.0, epsabs=1e-14, epsrel=1e-13),
        quad(rate, 0.0, l_camera, epsabs=1e-14, epsrel=1e-13),
    ]
    return sum(value for value, _ in parts)


def test_sky_point_in_the_lower_universe_matches_quadrature(backend):
    # the sky map's asymptotic correction must turn the right way on the far side of the
    # throat (it took the sign of p_l, which is the inward sense there: off by ~2 b / r_escape,
    # 1e-3 rad at r_escape = 1e3)
    metric, l_camera = metrics.EllisWormhole.create(), 3.0
    psi = np.radians([4.0, 9.0, 14.0])
    b = np.sqrt(l_camera**2 + 1.0) * np.sin(psi)
    assert np.all(b < 1.0)  # all through the throat
    beams = _through_throat_beams(metric, l_camera, psi)
    hits = to_numpy(trace(metric, beams, STOPS, SETTINGS, backend=backend))
    assert np.all(hits.status == Status.SKY)
    assert np.all(hits.x_up[:, 1] < 0)  # ended in the lower universe
    expected = np.mod([_ellis_sweep(bi, l_camera) for bi in b], 2 * np.pi)
    # quadrature 1e-13; dop853 at rtol 1e-12; bending left beyond r_escape = 1e3 that the
    # straight-line correction misses ~ b rho^2 / (6 r^3) ~ 1e-10: 1e-8 rad
    np.testing.assert_allclose(hits.sky_phi, expected, atol=1e-8)
    np.testing.assert_allclose(hits.sky_theta, np.pi / 2, atol=1e-8)


def test_autodiff_defaults_dispatch_torch_tensors():
    # Kerr-Schild has no closed-form derivatives: dg_dd, hamiltonian_rhs and radial_velocity
    # come from metrics._autodiff, which must hand tensors to torch.func (jax cannot take
    # them); two independent autodiff stacks agree to rounding (1e-12 relative)
    from metrics.autodiff_torch import to_torch

    metric = metrics.KerrSchild(spin=0.7)
    rng = np.random.default_rng(3)
    x = np.concatenate([np.zeros((5, 1)), rng.uniform(-6.0, 6.0, (5, 3))], axis=-1)
    p = np.concatenate([-np.ones((5, 1)), rng.uniform(-0.5, 0.5, (5, 3))], axis=-1)
    tmetric = to_torch(metric)
    xt, pt = torch.as_tensor(x), torch.as_tensor(p)
    pairs = [
        (metric.dg_dd(jnp.asarray(x)), tmetric.dg_dd(xt)),
        (metric.radial_velocity(jnp.asarray(x), jnp.asarray(p)), tmetric.radial_velocity(xt, pt)),
    ]
    pairs += list(
        zip(metric.hamiltonian_rhs(jnp.asarray(x), jnp.asarray(p)), tmetric.hamiltonian_rhs(xt, pt))
    )
    for jax_value, torch_value in pairs:
        assert isinstance(torch_value, torch.Tensor)
        np.testing.assert_allclose(
            torch_value.numpy(), np.asarray(jax_value), rtol=1e-12, atol=1e-12
        )


def test_restart_from_a_disk_stop_does_not_stop_again(backend):
    # the renderer continues the light a semi-transparent disk transmits from the crossing:
    # the stop must be reported on the far side of the plane, or the restarted ray meets
    # the same crossing in its first step (|affine| ~ 1e-12 instead of a path's length)
    from geodesic.rays._beams import Beams
    from geodesic.rays._stops import DiskStop

    metric = metrics.Schwarzschild()
    psi = np.radians([10.0, 15.0, 20.0, 25.0])  # crossing the plane at r ~ 15 to 22
    x = np.tile([0.0, 30.0, np.radians(80.0), 0.0], (len(psi), 1))
    # looking down toward the disk plane (theta-hat points down at the equator's north side)
    view = np.stack([-np.cos(psi), np.sin(psi), 0.0 * psi], axis=-1)
    beams = observer_beams(metric, x, view, tetrad=metric.static_tetrad(jnp.asarray(x)))
    stops = Stops(r_escape=1e3, disk=DiskStop(6.0, 25.0, terminal=True))
    first = to_numpy(trace(metric, beams, stops, SETTINGS, backend=backend))
    assert np.all(first.status == Status.DISK)
    # the plane cos(theta) = 0 to the located accuracy
    np.testing.assert_allclose(np.cos(first.x_up[:, 2]), 0.0, atol=1e-9)
    again = Beams(
        x_up=first.x_up,
        p_down=first.p_down,
        dx_up=np.zeros((len(psi), 2, 4)),
        dp_down=np.zeros((len(psi), 2, 4)),
        pixel_radius=np.zeros(len(psi)),
    )
    second = to_numpy(trace(metric, again, stops, SETTINGS, backend=backend))
    # a real second leg is at least ~r long (it falls in, or escapes, or loops round)
    assert np.all(np.abs(second.affine) > 1.0), second.affine


# ------------------------------------------------- gradient of a pixel w.r.t. the throat
_L_CAMERA = 3.0
_PSI, _TILT = np.radians(9.0), 0.5  # b = r_c sin psi = 0.49 rho: through the throat


def _smooth_sky(theta, phi):
    """A smooth test sky on the array namespace: 1 + 0.3 n_z + 0.2 n_x n_y (n the unit
    direction of (theta, phi)); radiance of a pixel = this at its sky point (static camera,
    g = 1)."""
    from metrics._array import namespace

    xp = namespace(theta, phi)
    st = xp.sin(theta)
    return 1.0 + 0.3 * xp.cos(theta) + 0.2 * st * st * xp.cos(phi) * xp.sin(phi)


def _throat_pixel(rho, backend):
    """Radiance of one pixel of a static camera at l = 3 looking 9 deg off the throat, seen
    through it (lower sky), as a function of the Ellis throat radius rho."""
    metric = metrics.EllisWormhole(throat_radius=rho)
    x = np.array([[0.0, _L_CAMERA, np.pi / 2, 0.0]])
    view = np.array([[-np.cos(_PSI), np.sin(_PSI) * np.sin(_TILT), np.sin(_PSI) * np.cos(_TILT)]])
    if backend == "torch":
        beams = observer_beams_torch(metric, x, view)
        hits = trace(metric, beams, STOPS, SETTINGS, backend=TorchBackend())
    else:
        beams = observer_beams(metric, x, view, tetrad=metric.static_tetrad(jnp.asarray(x)))
        hits = trace(metric, beams, STOPS, SETTINGS, backend=JaxBackend(differentiable=True))
    assert int(hits.status[0]) == Status.SKY
    return _smooth_sky(hits.sky_theta, hits.sky_phi)[0]


@pytest.mark.parametrize(
    "grad_backend",
    [
        "torch",
        # forward mode through the whole compiled loop: a long compile on a 2-core machine
        pytest.param("jax", marks=pytest.mark.slow),
    ],
)
def test_pixel_gradient_wrt_throat_radius(grad_backend):
    rho, h = 1.0, 1e-5
    if grad_backend == "torch":
        r = torch.tensor(rho, dtype=torch.float64, requires_grad=True)
        _throat_pixel(r, "torch").backward()
        derivative = float(r.grad)
        with torch.no_grad():
            values = [
                float(_throat_pixel(torch.tensor(rho + d, dtype=torch.float64), "torch"))
                for d in (h, -h)
            ]
    else:
        import jax

        derivative = float(jax.jvp(lambda r: _throat_pixel(r, "jax"), (rho,), (1.0,))[1])
        values = [float(_throat_pixel(rho + d, "jax")) for d in (h, -h)]
    finite_difference = (values[0] - values[1]) / (2 * h)
    # FD truncation ~h^2 I''' ~ 1e-10, integration noise ~1e-12 / h ~ 1e-7: 1e-6 relative
    assert derivative == pytest.approx(finite_difference, rel=1e-6)
    assert abs(derivative) > 0.01  # the far sky's image moves with the throat


@pytest.mark.slow
def test_spin_fit_example_converges():
    # the docs example (docs/backends.md, validation/fit_spin_example.py) end to end, its
    # target the soft shadow's own hard image at a = 0.9: 60 Adam steps from a = 0.3 end at
    # 0.904 (measured); a 24 x 24 pixel target pins the spin to ~1e-2, so 0.02
    example = _fit_example()
    target = (example.soft_shadow(torch.tensor(0.9, dtype=torch.float64)) > 0.5).double()
    history = example.fit(target)
    assert history[-1][0] == pytest.approx(0.9, abs=0.02)
    assert history[-1][1] < history[0][1]


def test_beams_over_the_pole_agree_on_both_backends():
    # Both backends send beams near the polar axis through the one splitter
    # (geodesic.rays._trace.trace_with_axis_beams): 3 Schwarzschild beams straight over the pole
    # (L = 0, traced as five offset rays) and 2 equatorial beams, mixed. Sky points agree to
    # 1e-8 relative (two integrators at rtol 1e-10); the over-pole ellipses are central
    # differences of such sky directions over 2 eps = 2e-3 rad, which multiplies their
    # disagreement by ~1e3: 1e-5 relative (1.4e-6 seen).
    from geodesic.rays._axis_beams import near_axis

    metric = metrics.Schwarzschild()
    psi = np.radians([35.0, 50.0, 65.0, 40.0, 60.0])
    over = np.array([True, True, True, False, False])
    view = np.stack(
        [-np.cos(psi), np.where(over, -np.sin(psi), 0.0), np.where(over, 0.0, np.sin(psi))], axis=-1
    )
    x = np.tile([0.0, 10.0, np.pi / 2, 0.0], (5, 1))
    beams = observer_beams(metric, x, view, pixel_radius=1e-3)
    np.testing.assert_array_equal(near_axis(beams.p_down, beams.dp_down, beams.pixel_radius), over)
    settings = TraceSettings(integrator=IntegratorSettings(rtol=1e-10, atol=1e-12))
    stops = Stops(r_escape=1e3)
    on_jax = to_numpy(trace(metric, beams, stops, settings, backend="jax"))
    on_torch = to_numpy(trace(metric, beams, stops, settings, backend="torch"))
    np.testing.assert_array_equal(on_jax.status, Status.SKY)
    np.testing.assert_array_equal(on_torch.status, Status.SKY)
    for name in ("sky_theta", "sky_phi"):
        np.testing.assert_allclose(
            getattr(on_torch, name), getattr(on_jax, name), rtol=1e-8, err_msg=name
        )
    for name in ("beam_major", "beam_minor", "magnification"):
        np.testing.assert_allclose(
            getattr(on_torch, name), getattr(on_jax, name), rtol=1e-5, err_msg=name
        )
