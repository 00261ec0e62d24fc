"""Photon-ring demagnification: the Lyapunov exponent gamma of Kerr's spherical photon orbits,
measured from rays at successive windings. G = c = M = 1.

Reference (Johnson et al. 2020, Sci. Adv. 6 eaaz1310, eq. 4; kerr-dngr.md 4.4): per half
theta-orbit, gamma(r) = 4 r sqrt(chi) K(u+/u-) / sqrt(-u- a^2), chi = 1 - Delta / (r (r - 1)^2),
u+- = r / (a^2 (r - 1)^2) [-r^3 + 3r - 2a^2 +- 2 sqrt(Delta (2r^3 - 3r^2 + a^2))]; gamma = pi for
Schwarzschild. Successive subrings n -> n + 1 are thinner and fainter by e^-gamma.

Ours: for the point of Bardeen's critical curve that belongs to the orbit radius r (observer
at r_o = 1e4, inclination 85 deg), rays at image points (alpha_c, beta_c)(1 + delta) just
outside the curve are traced by ``geodesic.trace`` and their crossings of the equatorial plane
counted (one per half theta-orbit). The count steps up by one each time delta shrinks by
e^gamma: the delta_n where it steps are located by multisection in ln delta, and
gamma = ln(delta_n / delta_(n+1)) for the last two steps (the smallest delta: the asymptotic
regime, where the corrections, measured ~3 delta_n, are below 1e-5).

The rays are integrated with DOP853 at rtol 1e-13: an integration error acts like an extra
offset from the critical curve, and at delta ~ 1e-8 the default rtol 1e-10 moved the last
step's gamma by up to 6e-3 (a = 0.5, r = 2.64349: 3.02997 against 3.023926; rtol 1e-13 gives
3.02392).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.special import ellipk

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402

NAME = "photon_ring"
TITLE = "Photon-ring Lyapunov exponents gamma (Schwarzschild pi; Kerr, Johnson et al. 2020)"
THETA_O = np.radians(85.0)
R_OBSERVER = 1e4
#: multisection resolution in ln delta
LN_DELTA_TOL = 1e-5


def lyapunov_gamma(r, a):
    if a == 0:
        return np.pi
    delta = r * r - 2 * r + a * a
    root = 2 * np.sqrt(delta * (2 * r**3 - 3 * r * r + a * a))
    u_plus = r / (a * a * (r - 1) ** 2) * (-(r**3) + 3 * r - 2 * a * a + root)
    u_minus = r / (a * a * (r - 1) ** 2) * (-(r**3) + 3 * r - 2 * a * a - root)
    chi = 1 - delta / (r * (r - 1) ** 2)
    return 4 * r * np.sqrt(chi) * ellipk(u_plus / u_minus) / np.sqrt(-u_minus * a * a)


def critical_point(a, r):
    """(alpha_c, beta_c) of the orbit radius r on Bardeen's curve at THETA_O."""
    import metrics

    if a == 0:
        return 0.0, np.sqrt(27.0)
    b, q = (float(v) for v in metrics.spherical_photon_orbit(r, a))
    beta2 = q + a * a * np.cos(THETA_O) ** 2 - b * b / np.tan(THETA_O) ** 2
    return -b / np.sin(THETA_O), np.sqrt(beta2) if beta2 > 0 else np.nan


def _tight():
    from geodesic._integrate import IntegratorSettings

    # the integration error must stay far below the smallest offset delta = 1e-8 (docstring)
    return IntegratorSettings(method="dop853", rtol=1e-13, atol=1e-15)


def crossing_counts(spin, alpha, beta):
    import jax.numpy as jnp
    import metrics
    from geodesic._beams import Beams
    from geodesic._stops import DiskStop, Stops
    from geodesic._trace import TraceSettings, trace

    counts = np.zeros(len(alpha), int)
    for a in np.unique(spin):
        sel = spin == a
        lam = -alpha[sel] * np.sin(THETA_O)
        eta = (alpha[sel] ** 2 - a * a) * np.cos(THETA_O) ** 2 + beta[sel] ** 2
        r_o = R_OBSERVER
        delta = r_o**2 - 2 * r_o + a * a
        big_r = (r_o**2 + a * a - a * lam) ** 2 - delta * ((lam - a) ** 2 + eta)
        n = len(lam)
        p = np.stack([-np.ones(n), np.sqrt(big_r) / delta, beta[sel], lam], -1)
        x = np.stack([np.zeros(n), np.full(n, r_o), np.full(n, THETA_O), np.zeros(n)], -1)
        beams = Beams(x_up=jnp.asarray(x), p_down=jnp.asarray(p), dx_up=jnp.zeros((n, 2, 4)),
                      dp_down=jnp.zeros((n, 2, 4)), pixel_radius=jnp.zeros(n))
        metric = metrics.Kerr(spin=float(a))
        r_plus = float(metric.horizon_radius())
        stops = Stops(r_escape=2 * R_OBSERVER,
                      disk=DiskStop(r_plus * 1.001, 1e9, terminal=False))
        hits = trace(metric, beams, stops, TraceSettings(beams=False, integrator=_tight()))
        counts[sel] = np.asarray(hits.event_count)[:, hits.event("disk")]
    return counts


def measure(cases, n_grid):
    """gamma measured for each (spin, r) case."""
    log_delta = np.linspace(np.log(3e-2), np.log(1e-8), n_grid)
    spins, alphas, betas = [], [], []
    for a, r in cases:
        alpha_c, beta_c = critical_point(a, r)
        spins += [a] * n_grid
        alphas += list(alpha_c * (1 + np.exp(log_delta)))
        betas += list(beta_c * (1 + np.exp(log_delta)))
    spins, alphas, betas = np.array(spins), np.array(alphas), np.array(betas)
    counts = crossing_counts(spins, alphas, betas).reshape(len(cases), n_grid)
    brackets = []  # (case, lo log delta, hi log delta, count at lo)
    for i in range(len(cases)):
        for j in range(n_grid - 1):
            if counts[i, j + 1] == counts[i, j] + 1:
                brackets.append((i, log_delta[j], log_delta[j + 1]))
    case = np.array([b[0] for b in brackets])
    crit = np.array([critical_point(*cases[i]) for i in case])

    def predicate(values, which):
        d = np.exp(values)
        k = case[which]
        return crossing_counts(np.array([cases[i][0] for i in k]), crit[which, 0] * (1 + d),
                               crit[which, 1] * (1 + d))

    steps = _common.multisect(lambda v, w: predicate(v, w) > predicate(
        np.array([brackets[i][1] for i in w]), w), [b[1] for b in brackets],
        [b[2] for b in brackets], tol=LN_DELTA_TOL, points=3)
    gammas = []
    for i in range(len(cases)):
        mine = np.sort(steps[case == i])[::-1]  # from large to small delta
        diffs = mine[:-1] - mine[1:]
        gammas.append(float(diffs[-1]) if len(diffs) else np.nan)
    return np.array(gammas), counts


def run(quick=False, out=_common.DEFAULT_OUT):
    timer = _common.Timer()
    table = _common.reference_table(NAME)
    if quick:
        table = [t for t in table if (t["spin"], t["fraction"]) in ((0.0, 0.5), (0.9, 0.5))]
    rows, cases = [], []
    for t in table:
        a = t["spin"]
        if a == 0:
            r = 3.0
        else:
            r1 = 2 * (1 + np.cos(2 / 3 * np.arccos(-a)))
            r2 = 2 * (1 + np.cos(2 / 3 * np.arccos(a)))
            r = r1 + t["fraction"] * (r2 - r1)
        cases.append((a, r))
        rows.append(_common.row(f"gamma closed form vs refs, a={a:g}, r={r:.5f}", t["gamma"],
                                lyapunov_gamma(r, a), 2e-6, source=t["source"],
                                why="refs print 6 decimals"))
    gammas, counts = measure(cases, 16 if quick else 24)
    for t, (a, r), g in zip(table, cases, gammas):
        rows.append(_common.row(f"gamma from successive windings, a={a:g}, r={r:.5f}",
                                lyapunov_gamma(r, a), g, 1e-4, source=t["source"],
                                why="2e-5 from the 1e-5 step resolution in ln delta, O(delta) "
                                    "corrections ~3 delta < 1e-5 and integration (rtol 1e-13) "
                                    "~1e-5 at the last step; margin 2x"))

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        log_delta = np.linspace(np.log(3e-2), np.log(1e-8), counts.shape[1])
        for (a, r), c in zip(cases, counts):
            ax.step(-log_delta, c, where="post", label=f"a={a:g}, r={r:.3f}")
        ax.set_xlabel("-ln delta (distance outside the critical curve)")
        ax.set_ylabel("equatorial crossings")
        ax.legend(fontsize=7)
        return fig

    return _common.finish(NAME, TITLE, rows, quick=quick, out=out, timer=timer, draw=draw,
                          data={"gamma": gammas})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
