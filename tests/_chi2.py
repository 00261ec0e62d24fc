"""A reusable chi-square test of a direction sampler against its density (pbrt-v3's
``bsdfs_test``/mitsuba 3's ``chi2.py`` method).

Directions are binned over the sphere in (cos theta, phi), an equal-solid-angle grid; the
expected count of each bin is n_samples times the pdf integrated over the bin by a tensor
Gauss-Legendre rule (d omega = d cos(theta) d phi). Samples the sampler marks invalid (failed
samples, weight 0) form one extra category whose expected count is n_samples times the mass
the pdf does not account for, so a sub-normalised pdf (lobes clipped by the horizon) is
tested properly. Bins expecting fewer than ``min_expected`` samples are pooled into one
category (Cochran's rule of thumb). The statistic is Pearson's, with (categories - 1) degrees
of freedom; the null hypothesis "the sampler draws from pdf" is rejected when the p-value is
below ``significance``, Sidak-corrected to 1 - (1 - significance)^(1/test_count) when one
runs ``test_count`` such tests, so that the whole family fails by chance with probability
``significance``.

Usage::

    result = chi2_test(sample_fn, pdf_fn, n_samples=200_000, test_count=40)
    assert result.passed, result.message

``sample_fn(u)`` takes uniforms of shape (n, 3) and returns (wi (n, 3), valid (n,));
``pdf_fn(wi)`` takes unit directions (m, 3) and returns the solid-angle density (m,).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.stats


@dataclasses.dataclass(frozen=True)
class Chi2Result:
    passed: bool
    p_value: float
    statistic: float
    dof: int
    alpha: float
    message: str


def bin_pdf_integrals(pdf_fn, res_cos, res_phi, ires):
    """Integral of pdf over each (cos theta, phi) bin, shape (res_cos, res_phi)."""
    nodes, weights = np.polynomial.legendre.leggauss(ires)
    d_cos = 2.0 / res_cos
    d_phi = 2.0 * np.pi / res_phi
    cos_lo = -1.0 + d_cos * np.arange(res_cos)
    phi_lo = -np.pi + d_phi * np.arange(res_phi)
    cos = (cos_lo[:, None] + 0.5 * d_cos * (nodes[None, :] + 1.0)).reshape(-1)
    phi = (phi_lo[:, None] + 0.5 * d_phi * (nodes[None, :] + 1.0)).reshape(-1)
    c, p = np.meshgrid(cos, phi, indexing="ij")
    s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
    w = np.stack([s * np.cos(p), s * np.sin(p), c], axis=-1).reshape(-1, 3)
    values = np.asarray(pdf_fn(w), dtype=np.float64).reshape(res_cos, ires, res_phi, ires)
    quad = np.einsum("aibj,i,j->ab", values, weights, weights)
    return quad * (0.5 * d_cos) * (0.5 * d_phi)


def histogram(wi, valid, res_cos, res_phi):
    """Counts of the valid directions per (cos theta, phi) bin, shape (res_cos, res_phi)."""
    wi = np.asarray(wi, dtype=np.float64)[np.asarray(valid, dtype=bool)]
    cos = np.clip(wi[:, 2], -1.0, 1.0)
    phi = np.arctan2(wi[:, 1], wi[:, 0])
    i = np.clip(np.floor((cos + 1.0) * 0.5 * res_cos).astype(int), 0, res_cos - 1)
    j = np.clip(np.floor((phi + np.pi) / (2.0 * np.pi) * res_phi).astype(int), 0, res_phi - 1)
    counts = np.zeros((res_cos, res_phi))
    np.add.at(counts, (i, j), 1.0)
    return counts


def chi2_test(
    sample_fn,
    pdf_fn,
    *,
    n_samples=200_000,
    res_cos=48,
    res_phi=96,
    ires=10,
    significance=1e-4,
    test_count=1,
    min_expected=5.0,
    seed=0,
):
    """Run the test; see the module docstring. ``res_cos`` even puts a bin edge on the horizon,
    where reflection pdfs jump to zero. ``ires`` Gauss-Legendre nodes per bin and axis: 6 is
    too few for a GGX lobe of roughness 0.08 at 85 degrees (a false rejection), 10 is enough."""
    rng = np.random.default_rng(seed)
    u = rng.random((n_samples, 3))
    wi, valid = sample_fn(u)
    valid = np.asarray(valid, dtype=bool)
    observed = histogram(wi, valid, res_cos, res_phi).reshape(-1)
    expected = n_samples * bin_pdf_integrals(pdf_fn, res_cos, res_phi, ires).reshape(-1)
    alpha = 1.0 - (1.0 - significance) ** (1.0 / test_count)

    if not np.all(np.isfinite(expected)) or np.any(expected < 0.0):
        return Chi2Result(False, 0.0, np.inf, 0, alpha, "pdf is negative or not finite")
    stray = (expected == 0.0) & (observed > 0.0)
    if np.any(stray):
        return Chi2Result(
            False,
            0.0,
            np.inf,
            0,
            alpha,
            f"{int(observed[stray].sum())} samples in {int(stray.sum())} bins "
            "where the pdf is zero",
        )

    # the failed-sample category: what the pdf leaves of the unit mass (clamped: quadrature
    # error may make it slightly negative when nothing fails)
    obs_invalid = float(n_samples - valid.sum())
    exp_invalid = max(0.0, n_samples - float(expected.sum()))
    observed = np.append(observed, obs_invalid)
    expected = np.append(expected, exp_invalid)

    keep = expected > 0.0
    observed, expected = observed[keep], expected[keep]
    low = expected < min_expected
    obs_cat = list(observed[~low])
    exp_cat = list(expected[~low])
    if np.any(low):
        obs_cat.append(observed[low].sum())
        exp_cat.append(expected[low].sum())
    obs_cat, exp_cat = np.array(obs_cat), np.array(exp_cat)
    if exp_cat.size and exp_cat[-1] < min_expected and exp_cat.size > 1:
        # a pooled category still too small: merge it into the smallest proper one
        k = int(np.argmin(exp_cat[:-1]))
        obs_cat[k] += obs_cat[-1]
        exp_cat[k] += exp_cat[-1]
        obs_cat, exp_cat = obs_cat[:-1], exp_cat[:-1]
    dof = int(exp_cat.size - 1)
    if dof < 1:
        return Chi2Result(False, 0.0, np.nan, dof, alpha, "fewer than two categories")
    statistic = float(np.sum((obs_cat - exp_cat) ** 2 / exp_cat))
    p_value = float(scipy.stats.chi2.sf(statistic, dof))
    passed = p_value > alpha
    message = (
        f"chi2 = {statistic:.1f} with {dof} dof, p = {p_value:.3g} "
        f"({'>' if passed else '<='} alpha = {alpha:.3g}); "
        f"expected mass {expected.sum() / n_samples:.6f}, "
        f"valid fraction {valid.mean():.6f}"
    )
    return Chi2Result(passed, p_value, statistic, dof, alpha, message)
