"""BSDF tests: reciprocity, energy, chi-square of the samplers, closed forms, no NaN.

Tolerances: reciprocity and sample-weight identities are exact in the formulas, so they hold
to float64 rounding (1e-12 relative). Monte-Carlo checks use 5 standard errors of the
estimator (a false alarm about once in 1.7 million per check; seeds are fixed, so each run is
deterministic). Chi-square tests use a Sidak-corrected family significance of 1e-4.
"""

from __future__ import annotations

import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ holds the _chi2 helper
from _chi2 import chi2_test  # noqa: E402

from scenes import _registry  # noqa: E402
from scenes.bsdfs import BlinnPhong, Dichromatic, Dielectric, Lambertian, Microfacet, Mirror, Phong  # noqa: E402
from scenes.bsdfs._dichromatic import interface_albedo_table  # noqa: E402
from scenes.bsdfs._fresnel import fresnel_dielectric, fresnel_dielectric_sp  # noqa: E402

SIGMAS = 5.0


def grey(x):
    """An rgb parameter as a 3-tuple: every case of a class then has the same pytree structure
    and the jitted helpers below compile once per class, not once per case."""
    return (float(x),) * 3


SMOOTH_CASES = {
    "lambertian": Lambertian(reflectance=(0.2, 0.5, 0.9)),
    "phong-n10": Phong(
        diffuse_reflectance=(0.5, 0.4, 0.3), specular_reflectance=(0.4, 0.5, 0.6), exponent=10.0
    ),
    "phong-n80-spec": Phong(
        diffuse_reflectance=grey(0.0), specular_reflectance=grey(1.0), exponent=80.0
    ),
    "phong-n0": Phong(diffuse_reflectance=grey(0.3), specular_reflectance=grey(0.2), exponent=0.0),
    "blinn-n10": BlinnPhong(
        diffuse_reflectance=grey(0.5), specular_reflectance=grey(0.4), exponent=10.0
    ),
    "blinn-n200-spec": BlinnPhong(
        diffuse_reflectance=grey(0.0), specular_reflectance=grey(0.9), exponent=200.0
    ),
    "ggx-0.1": Microfacet(
        distribution="ggx",
        roughness=0.1,
        specular_reflectance=grey(1.0),
        diffuse_reflectance=grey(0.0),
    ),
    "ggx-0.6-diffuse": Microfacet(
        distribution="ggx",
        roughness=0.6,
        specular_reflectance=(0.5, 0.4, 0.3),
        diffuse_reflectance=(0.4, 0.5, 0.6),
    ),
    "beckmann-0.1": Microfacet(
        distribution="beckmann",
        roughness=0.1,
        specular_reflectance=grey(1.0),
        diffuse_reflectance=grey(0.0),
    ),
    "beckmann-0.7-diffuse": Microfacet(
        distribution="beckmann",
        roughness=0.7,
        specular_reflectance=grey(0.3),
        diffuse_reflectance=grey(0.6),
    ),
    "dichromatic-0.1": Dichromatic(body_reflectance=(0.8, 0.3, 0.1), roughness=0.1, ior=1.5),
    "dichromatic-0.5-white": Dichromatic(body_reflectance=grey(1.0), roughness=0.5, ior=1.5),
    "dichromatic-0.08-ior2": Dichromatic(body_reflectance=(0.2, 0.9, 0.4), roughness=0.08, ior=2.0),
}
DELTA_CASES = {
    "mirror": Mirror(reflectance=(0.9, 0.5, 0.2)),
    "dielectric": Dielectric(int_ior=1.5, ext_ior=1.0),
    "dielectric-bubble": Dielectric(int_ior=1.0, ext_ior=1.33),
}
ALL_CASES = {**SMOOTH_CASES, **DELTA_CASES}


def direction(theta, phi=0.3):
    """Unit vector at polar angle theta (radians, from +z) and azimuth phi."""
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


# wo for the chi-square tests: normal, oblique from below (two-sidedness), grazing
WO_ANGLES = {"0deg": 0.0, "below-130deg": np.radians(130.0), "85deg": np.radians(85.0)}


# every jitted call has the same batch size N (inputs padded), so each BSDF class compiles
# sample, eval and pdf once for the whole file
N = 2**18


@jax.jit
def _sample_jit(bsdf, wo, u):
    s = bsdf.sample(wo, u)
    return s.wi, s.weight, s.pdf, s.is_delta


_eval_jit = jax.jit(lambda bsdf, wo, wi: bsdf.eval(wo, wi))
_pdf_jit = jax.jit(lambda bsdf, wo, wi: bsdf.pdf(wo, wi))


def _padded(fn, bsdf, a, b):
    """fn(bsdf, a, b) on (n, 3) numpy inputs, in chunks of exactly N rows; numpy outputs."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    n = a.shape[0]
    chunks = []
    for start in range(0, n, N):
        a_c, b_c = a[start : start + N], b[start : start + N]
        m = a_c.shape[0]
        a_c = np.pad(a_c, ((0, N - m), (0, 0)), mode="edge")
        b_c = np.pad(b_c, ((0, N - m), (0, 0)), mode="edge")
        out = fn(bsdf, jnp.asarray(a_c), jnp.asarray(b_c))
        out = out if isinstance(out, tuple) else (out,)
        chunks.append([np.asarray(o)[:m] for o in out])
    result = [np.concatenate(parts) for parts in zip(*chunks)]
    return result if len(result) > 1 else result[0]


class _Sample:
    def __init__(self, wi, weight, pdf, is_delta):
        self.wi, self.weight, self.pdf, self.is_delta = wi, weight, pdf, is_delta


def _sample(bsdf, wo, u):
    return _Sample(*_padded(_sample_jit, bsdf, wo, u))


def _eval(bsdf, wo, wi):
    return _padded(_eval_jit, bsdf, wo, wi)


def _pdf(bsdf, wo, wi):
    return _padded(_pdf_jit, bsdf, wo, wi)


def _broadcast_wo(wo, n):
    return np.broadcast_to(np.asarray(wo, dtype=np.float64), (n, 3))


def _random_directions(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# ---------------------------------------------------------------- registry and interface


def test_registry_declares_every_bsdf_with_documented_params():
    names = _registry.names("bsdf")
    for name in (
        "lambertian",
        "phong",
        "blinn_phong",
        "microfacet",
        "mirror",
        "dielectric",
        "dichromatic",
    ):
        assert name in names
        cls = _registry.lookup("bsdf", name)
        params = _registry.parameters(cls)
        assert params, name
        for field in params:
            assert field.metadata["doc"], (name, field.name)
        assert cls.__doc__ and "```toml" in cls.__doc__, name
    assert Mirror.is_delta_only and Dielectric.is_delta_only
    assert not Lambertian.is_delta_only and not Dichromatic.is_delta_only


@pytest.mark.parametrize("name", list(ALL_CASES))
def test_batch_shapes(name):
    """eval/pdf/sample keep an arbitrary leading batch shape (here (2, 3))."""
    bsdf = ALL_CASES[name]
    rng = np.random.default_rng(1)
    wo = jnp.asarray(_random_directions(rng, 6).reshape(2, 3, 3))
    wi = jnp.asarray(_random_directions(rng, 6).reshape(2, 3, 3))
    u = jnp.asarray(rng.random((2, 3, 3)))
    assert bsdf.eval(wo, wi).shape == (2, 3, 3)
    assert bsdf.pdf(wo, wi).shape == (2, 3)
    s = bsdf.sample(wo, u)
    assert s.wi.shape == (2, 3, 3) and s.weight.shape == (2, 3, 3)
    assert s.pdf.shape == (2, 3) and s.is_delta.shape == (2, 3)
    assert bool(jnp.all(s.is_delta == type(bsdf).is_delta_only))


# ---------------------------------------------------------------- reciprocity


@pytest.mark.parametrize("name", list(SMOOTH_CASES))
def test_reciprocity(name):
    """f(wo, wi) == f(wi, wo), to 1e-12 relative (exact in the formulas: h, cos(alpha), G2 and
    the dichromatic (1 - E(mu_o))(1 - E(mu_i)) are symmetric), on both sides."""
    bsdf = SMOOTH_CASES[name]
    rng = np.random.default_rng(2)
    n = 4000
    wo = _random_directions(rng, n)
    wi = _random_directions(rng, n)
    wi[:, 2] = np.abs(wi[:, 2]) * np.sign(wo[:, 2])  # same side: the non-trivial case
    wo, wi = jnp.asarray(wo), jnp.asarray(wi)
    f_oi = np.asarray(_eval(bsdf, wo, wi))
    f_io = np.asarray(_eval(bsdf, wi, wo))
    assert np.all(f_oi > 0.0) or name.endswith("spec") or "ggx" in name or "beckmann" in name
    np.testing.assert_allclose(f_oi, f_io, rtol=1e-12, atol=0.0)
    # two-sided: mirroring both directions through the surface changes nothing
    flip = jnp.array([[1.0, 1.0, -1.0]])
    np.testing.assert_allclose(
        np.asarray(_eval(bsdf, wo * flip, wi * flip)), f_oi, rtol=1e-12, atol=0.0
    )


# ---------------------------------------------------------------- sample weights


@pytest.mark.parametrize("name", list(SMOOTH_CASES))
def test_sample_weight_is_eval_cos_over_pdf(name):
    """weight == f |cos theta_i| / pdf and pdf == pdf(wo, wi) for every valid sample (exact:
    1e-12 relative); failed samples have weight 0 and pdf 0."""
    bsdf = SMOOTH_CASES[name]
    rng = np.random.default_rng(3)
    n = 5000
    wo = _random_directions(rng, n)
    u = jnp.asarray(rng.random((n, 3)))
    s = _sample(bsdf, jnp.asarray(wo), u)
    f = np.asarray(_eval(bsdf, jnp.asarray(wo), s.wi))
    pdf = np.asarray(_pdf(bsdf, jnp.asarray(wo), s.wi))
    weight, s_pdf, wi = np.asarray(s.weight), np.asarray(s.pdf), np.asarray(s.wi)
    np.testing.assert_allclose(np.linalg.norm(wi, axis=-1), 1.0, atol=1e-12)
    valid = s_pdf > 0.0
    assert valid.mean() > 0.5
    np.testing.assert_allclose(s_pdf[valid], pdf[valid], rtol=1e-12)
    expected = f[valid] * (np.abs(wi[valid, 2]) / pdf[valid])[:, None]
    np.testing.assert_allclose(weight[valid], expected, rtol=1e-12, atol=1e-300)
    assert np.all(weight[~valid] == 0.0)
    assert np.all(wi[valid, 2] * wo[valid, 2] > 0.0)  # reflection only, into wo's side
    assert not np.any(np.asarray(s.is_delta))


# ---------------------------------------------------------------- chi-square

CHI2_CASES = [(name, wo) for name in SMOOTH_CASES for wo in WO_ANGLES]


@pytest.mark.parametrize("name,wo_name", CHI2_CASES)
def test_chi2_sampler_matches_pdf(name, wo_name):
    bsdf = SMOOTH_CASES[name]
    wo = direction(WO_ANGLES[wo_name])
    n = N

    def sample_fn(u):
        s = _sample(bsdf, _broadcast_wo(wo, u.shape[0]), jnp.asarray(u))
        return np.asarray(s.wi), np.asarray(s.pdf) > 0.0

    def pdf_fn(wi):
        return np.asarray(_pdf(bsdf, _broadcast_wo(wo, wi.shape[0]), jnp.asarray(wi)))

    result = chi2_test(sample_fn, pdf_fn, n_samples=n, test_count=len(CHI2_CASES), seed=4)
    assert result.passed, result.message


def test_chi2_detects_a_wrong_pdf():
    """The helper can fail: a Phong sampler tested against a pdf with the exponent off by 10 %
    must be rejected."""
    bsdf = Phong(diffuse_reflectance=grey(0.2), specular_reflectance=grey(0.8), exponent=20.0)
    wrong = Phong(diffuse_reflectance=grey(0.2), specular_reflectance=grey(0.8), exponent=22.0)
    wo = direction(np.radians(30.0))

    def sample_fn(u):
        s = _sample(bsdf, _broadcast_wo(wo, u.shape[0]), jnp.asarray(u))
        return np.asarray(s.wi), np.asarray(s.pdf) > 0.0

    def pdf_fn(wi):
        return np.asarray(_pdf(wrong, _broadcast_wo(wo, wi.shape[0]), jnp.asarray(wi)))

    assert not chi2_test(sample_fn, pdf_fn, n_samples=N, seed=5).passed


# ---------------------------------------------------------------- energy

ENERGY_WO = [0.0, np.radians(60.0), np.radians(89.0), np.radians(150.0)]


def _albedo_estimates(bsdf, theta, n, seed):
    """Directional albedo per channel and its standard error, (a) with the BSDF's sampler and
    (b) with uniform hemisphere sampling of eval (on wo's side)."""
    rng = np.random.default_rng(seed)
    wo = _broadcast_wo(direction(theta), n)
    s = _sample(bsdf, wo, jnp.asarray(rng.random((n, 3))))
    w_own = np.asarray(s.weight)
    u = rng.random((n, 2))  # uniform on wo's hemisphere: z = u0, phi = 2 pi u1
    r = np.sqrt(1.0 - u[:, 0] ** 2)
    wi = np.stack(
        [
            r * np.cos(2 * np.pi * u[:, 1]),
            r * np.sin(2 * np.pi * u[:, 1]),
            u[:, 0] * np.sign(np.cos(theta)),
        ],
        axis=-1,
    )
    f = np.asarray(_eval(bsdf, wo, jnp.asarray(wi)))
    w_uni = f * (np.abs(wi[:, 2]) * 2.0 * np.pi)[:, None]
    stats = []
    for w in (w_own, w_uni):
        stats.append((w.mean(axis=0), w.std(axis=0, ddof=1) / np.sqrt(n)))
    return stats


@pytest.mark.parametrize("name", list(SMOOTH_CASES))
def test_energy_conservation_and_estimators_agree(name):
    """For each wo: albedo <= 1 (+ 5 standard errors) by both estimators, which agree within
    5 combined standard errors."""
    bsdf = SMOOTH_CASES[name]
    for k, theta in enumerate(ENERGY_WO):
        (a_own, e_own), (a_uni, e_uni) = _albedo_estimates(bsdf, theta, N, 6 + k)
        assert np.all(a_own <= 1.0 + SIGMAS * e_own), (theta, a_own, e_own)
        assert np.all(a_uni <= 1.0 + SIGMAS * e_uni), (theta, a_uni, e_uni)
        assert np.all(np.abs(a_own - a_uni) <= SIGMAS * np.hypot(e_own, e_uni) + 1e-12), (
            theta,
            a_own,
            e_own,
            a_uni,
            e_uni,
        )


def test_phong_albedo_at_normal_incidence_is_ks():
    """The modified Phong lobe is normalised so its albedo at normal incidence is exactly ks:
    (n+2)/(2 pi) int cos^n(theta) cos(theta) d omega = 1. Checked with the sampler, 5 sigma."""
    bsdf = Phong(diffuse_reflectance=grey(0.0), specular_reflectance=grey(0.7), exponent=40.0)
    (a, e), _ = _albedo_estimates(bsdf, 0.0, N, 7)
    np.testing.assert_array_less(np.abs(a - 0.7), SIGMAS * e + 1e-12)


def test_blinn_phong_normal_incidence_albedo_closed_form():
    """Specular albedo of normalised Blinn-Phong at normal incidence, ks (n+8) int_{1/sqrt2}^1
    c^(n+1) (2c^2 - 1) dc (h at theta, wi at 2 theta, d omega_i = 4 cos(theta_h) d omega_h)."""
    n, ks = 10.0, 0.5
    c0 = 1.0 / np.sqrt(2.0)
    closed = (
        ks
        * (n + 8.0)
        * (2.0 * (1.0 - c0 ** (n + 4.0)) / (n + 4.0) - (1.0 - c0 ** (n + 2.0)) / (n + 2.0))
    )
    bsdf = BlinnPhong(diffuse_reflectance=grey(0.0), specular_reflectance=grey(ks), exponent=n)
    (a, e), _ = _albedo_estimates(bsdf, 0.0, N, 8)
    np.testing.assert_array_less(np.abs(a - closed), SIGMAS * e + 1e-12)


@pytest.mark.parametrize("roughness,ior", [(0.05, 1.5), (0.5, 1.5), (1.0, 2.0)])
def test_dichromatic_interface_albedo_table(roughness, ior):
    """The table E(mu) agrees with a Monte-Carlo estimate of the interface lobe's albedo
    (body colour 0; the BSDF's own sampler, independent random points) within 5 sigma +
    3e-4 (the table's quadrature error)."""
    bsdf = Dichromatic(body_reflectance=grey(0.0), roughness=roughness, ior=ior)
    mu_nodes, e_nodes = interface_albedo_table(roughness, ior)
    for mu in (1.0, 0.7, 0.3, 0.08):
        (a, e), _ = _albedo_estimates(bsdf, np.arccos(mu), N, 9)
        e_table = np.interp(mu, np.asarray(mu_nodes), np.asarray(e_nodes))
        assert abs(a[0] - e_table) <= SIGMAS * e[0] + 3e-4, (mu, a[0], e[0], e_table)


def test_dichromatic_white_body_is_a_white_furnace():
    """With rho = 1 the dichromatic albedo is E + (1 - E) = 1 for every wo (the body term
    takes exactly what the interface does not reflect): uniform-hemisphere estimate, 5 sigma
    + 1e-3 (table error)."""
    bsdf = Dichromatic(body_reflectance=grey(1.0), roughness=0.3, ior=1.5)
    for theta in (0.0, np.radians(45.0), np.radians(75.0)):
        _, (a, e) = _albedo_estimates(bsdf, theta, N, 10)
        np.testing.assert_array_less(np.abs(a - 1.0), SIGMAS * e + 1e-3)


# ---------------------------------------------------------------- Lambertian closed forms


def test_lambertian_closed_forms():
    """eval = rho/pi, pdf = |cos|/pi on wo's side (0 across), and every sample has weight
    exactly rho, so the sampler's albedo estimate is rho with zero variance."""
    rho = np.array([0.2, 0.5, 0.9])
    bsdf = Lambertian(reflectance=tuple(rho))
    rng = np.random.default_rng(11)
    n = 10_000
    wo = _random_directions(rng, n)
    wi = _random_directions(rng, n)
    same = wo[:, 2] * wi[:, 2] > 0
    f = np.asarray(_eval(bsdf, jnp.asarray(wo), jnp.asarray(wi)))
    np.testing.assert_allclose(f[same], np.broadcast_to(rho / np.pi, (same.sum(), 3)), rtol=1e-15)
    assert np.all(f[~same] == 0.0)
    pdf = np.asarray(_pdf(bsdf, jnp.asarray(wo), jnp.asarray(wi)))
    np.testing.assert_allclose(pdf[same], np.abs(wi[same, 2]) / np.pi, rtol=1e-15)
    assert np.all(pdf[~same] == 0.0)
    s = _sample(bsdf, jnp.asarray(wo), jnp.asarray(rng.random((n, 3))))
    w = np.asarray(s.weight)
    ok = np.asarray(s.pdf) > 0
    assert ok.mean() > 0.999
    np.testing.assert_allclose(w[ok], np.broadcast_to(rho, (ok.sum(), 3)), rtol=1e-15)


# ---------------------------------------------------------------- mirror and dielectric


def test_mirror():
    """wi = (-wo_x, -wo_y, wo_z), weight = reflectance exactly, delta; eval = pdf = 0."""
    bsdf = DELTA_CASES["mirror"]
    rng = np.random.default_rng(12)
    wo = _random_directions(rng, 1000)
    s = _sample(bsdf, jnp.asarray(wo), jnp.asarray(rng.random((1000, 3))))
    np.testing.assert_array_equal(np.asarray(s.wi), wo * np.array([-1.0, -1.0, 1.0]))
    np.testing.assert_array_equal(np.asarray(s.weight), np.broadcast_to([0.9, 0.5, 0.2], (1000, 3)))
    assert np.all(np.asarray(s.is_delta))
    assert np.all(np.asarray(_eval(bsdf, jnp.asarray(wo), s.wi)) == 0.0)
    assert np.all(np.asarray(_pdf(bsdf, jnp.asarray(wo), s.wi)) == 0.0)


@pytest.mark.parametrize("n1,n2", [(1.0, 1.5), (1.0, 2.4), (1.33, 1.0)])
def test_fresnel_normal_incidence(n1, n2):
    """R = ((n1 - n2)/(n1 + n2))^2 at normal incidence, from either side (1e-14)."""
    closed = ((n1 - n2) / (n1 + n2)) ** 2
    eta = n2 / n1
    assert abs(float(fresnel_dielectric(1.0, eta)) - closed) < 1e-14
    assert abs(float(fresnel_dielectric(-1.0, eta)) - closed) < 1e-14


@pytest.mark.parametrize("n1,n2", [(1.0, 1.5), (1.5, 1.0), (1.0, 2.4)])
def test_fresnel_brewster_angle(n1, n2):
    """At Brewster's angle tan(theta_B) = n2/n1 the p reflectance vanishes, so R = R_s / 2 with
    R_s = ((n1^2 - n2^2)/(n1^2 + n2^2))^2 (Born & Wolf sec. 1.5.3); 1e-14."""
    theta_b = np.arctan(n2 / n1)
    # light in medium n1: outside if n1 is the exterior index (cos > 0), else inside (cos < 0)
    eta = 1.5 if (n1, n2) in ((1.0, 1.5), (1.5, 1.0)) else 2.4
    cos_i = np.cos(theta_b) if n1 < n2 else -np.cos(theta_b)
    r_s, r_p, _ = fresnel_dielectric_sp(cos_i, eta)
    closed_rs = ((n1**2 - n2**2) / (n1**2 + n2**2)) ** 2
    assert abs(float(r_p)) < 1e-14
    assert abs(float(r_s) - closed_rs) < 1e-14
    assert abs(float(fresnel_dielectric(cos_i, eta)) - closed_rs / 2.0) < 1e-14


def test_fresnel_against_angle_form():
    """The Fresnel equations in their angle form (Born & Wolf eqs. 1.5.21-22): R_s =
    sin^2(ti - tt)/sin^2(ti + tt), R_p = tan^2(ti - tt)/tan^2(ti + tt); 1e-12."""
    eta = 1.7
    theta_i = np.linspace(0.01, 1.55, 50)
    theta_t = np.arcsin(np.sin(theta_i) / eta)
    r_s, r_p, cos_t = fresnel_dielectric_sp(jnp.asarray(np.cos(theta_i)), eta)
    np.testing.assert_allclose(
        np.asarray(r_s),
        np.sin(theta_i - theta_t) ** 2 / np.sin(theta_i + theta_t) ** 2,
        rtol=1e-12,
        atol=1e-15,
    )
    np.testing.assert_allclose(
        np.asarray(r_p),
        np.tan(theta_i - theta_t) ** 2 / np.tan(theta_i + theta_t) ** 2,
        rtol=1e-10,
        atol=1e-15,
    )
    np.testing.assert_allclose(np.asarray(cos_t), np.cos(theta_t), rtol=1e-14)


def test_dielectric_total_internal_reflection():
    """Inside glass (n = 1.5) beyond the critical angle asin(1/1.5): F = 1 and every sample
    reflects, with weight 1."""
    bsdf = Dielectric(int_ior=1.5, ext_ior=1.0)
    theta_c = np.arcsin(1.0 / 1.5)
    rng = np.random.default_rng(13)
    for theta in (theta_c + 1e-6, np.radians(60.0), np.radians(89.0)):
        wo = direction(np.pi - theta)  # below: inside the glass
        assert float(fresnel_dielectric(wo[2], 1.5)) == 1.0
        s = _sample(bsdf, _broadcast_wo(wo, 10_000), jnp.asarray(rng.random((10_000, 3))))
        np.testing.assert_allclose(
            np.asarray(s.wi), np.broadcast_to(wo * np.array([-1.0, -1.0, 1.0]), (10_000, 3)), atol=0
        )
        assert np.all(np.asarray(s.weight) == 1.0)


@pytest.mark.parametrize("name", ["dielectric", "dielectric-bubble"])
@pytest.mark.parametrize("theta_deg", [0.0, 30.0, 70.0, 150.0, 170.0])
def test_dielectric_sampling(name, theta_deg):
    """Reflected fraction = F (binomial, 5 sigma); refraction obeys Snell's law n_o sin_o = n_t
    sin_t (1e-12) with the azimuth turned by pi, crosses the surface, and has weight
    1/eta'^2 (pbrt radiance mode), reflection weight 1 (both exact)."""
    bsdf = DELTA_CASES[name]
    n_in, n_out = float(bsdf.int_ior), float(bsdf.ext_ior)
    wo = direction(np.radians(theta_deg))
    n = 200_000
    rng = np.random.default_rng(14)
    s = _sample(bsdf, _broadcast_wo(wo, n), jnp.asarray(rng.random((n, 3))))
    wi, weight = np.asarray(s.wi), np.asarray(s.weight)[:, 0]
    reflected = wi[:, 2] * wo[2] > 0
    fresnel = float(fresnel_dielectric(wo[2], n_in / n_out))
    sigma = np.sqrt(max(fresnel * (1 - fresnel), 1e-12) / n)
    assert abs(reflected.mean() - fresnel) < SIGMAS * sigma + 1e-12
    n_o, n_t = (n_out, n_in) if wo[2] > 0 else (n_in, n_out)
    if (~reflected).any():
        t = wi[~reflected]
        np.testing.assert_allclose(np.linalg.norm(t, axis=-1), 1.0, atol=1e-14)
        sin_o = np.hypot(wo[0], wo[1])
        np.testing.assert_allclose(n_t * np.hypot(t[:, 0], t[:, 1]), n_o * sin_o, atol=1e-12)
        if sin_o > 0:  # the refracted tangential part is antiparallel to wo's
            np.testing.assert_allclose(
                t[:, :2] / np.hypot(t[:, 0], t[:, 1])[:, None],
                np.broadcast_to(-wo[:2] / sin_o, (len(t), 2)),
                atol=1e-12,
            )
        np.testing.assert_allclose(weight[~reflected], (n_o / n_t) ** 2, rtol=1e-14)
    np.testing.assert_array_equal(weight[reflected], 1.0)
    np.testing.assert_array_equal(
        wi[reflected], np.broadcast_to(wo * np.array([-1.0, -1.0, 1.0]), (int(reflected.sum()), 3))
    )


# ---------------------------------------------------------------- no NaN


def _edge_directions():
    tiny = 1e-300
    return np.array(
        [
            [1.0, 0.0, 0.0],  # in the tangent plane
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],  # the normal
            [0.0, 0.0, -1.0],
            [np.sqrt(1 - 1e-16), 0.0, 1e-8],  # grazing
            [np.sqrt(1 - 1e-16), 0.0, -1e-8],
            [1.0, 0.0, tiny],
            [0.6, 0.0, 0.8],
            [-0.6, 0.0, 0.8],  # the mirror direction of the previous one
            [-0.6, 0.0, -0.8],  # the exact opposite of [0.6, 0, 0.8]
        ]
    )


@pytest.mark.parametrize("name", list(ALL_CASES))
def test_no_nan_at_edges(name):
    """All pairs of edge directions (tangent, normal, grazing, opposite, mirror) and extreme
    uniforms give finite eval, pdf and samples; wo.z == 0 gives zero weight; wi on the other
    side gives f = 0 for the opaque BSDFs."""
    bsdf = ALL_CASES[name]
    d = _edge_directions()
    k = len(d)
    wo = np.repeat(d, k, axis=0)
    wi = np.tile(d, (k, 1))
    f = np.asarray(_eval(bsdf, jnp.asarray(wo), jnp.asarray(wi)))
    pdf = np.asarray(_pdf(bsdf, jnp.asarray(wo), jnp.asarray(wi)))
    assert np.all(np.isfinite(f)) and np.all(f >= 0.0)
    assert np.all(np.isfinite(pdf)) and np.all(pdf >= 0.0)
    across = wo[:, 2] * wi[:, 2] <= 0.0
    assert np.all(f[across] == 0.0) and np.all(pdf[across] == 0.0)
    u_values = np.array([0.0, 0.5, 1.0 - 2.0**-53])
    u = np.stack(np.meshgrid(u_values, u_values, u_values, indexing="ij"), -1).reshape(-1, 3)
    wo_s = np.repeat(d, len(u), axis=0)
    u_s = np.tile(u, (k, 1))
    s = _sample(bsdf, jnp.asarray(wo_s), jnp.asarray(u_s))
    for field in (s.wi, s.weight, s.pdf):
        assert np.all(np.isfinite(np.asarray(field)))
    weight = np.asarray(s.weight)
    assert np.all(weight >= 0.0)
    assert np.all(weight[wo_s[:, 2] == 0.0] == 0.0)
