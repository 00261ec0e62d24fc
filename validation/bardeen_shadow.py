"""Bardeen's critical curve (the Kerr shadow edge for a distant observer), several spins and
inclinations. G = c = M = 1; image-plane coordinates (alpha, beta) in M.

Closed form (Bardeen 1973): for photon-orbit radius r in [r_1, r_2],
alpha = -b_o(r) / sin theta_o, beta = +-sqrt(q_o(r) + a^2 cos^2 theta_o - b_o(r)^2 cot^2
theta_o), with b_o, q_o of the spherical photon orbits (DNGR A.5, ``metrics.
spherical_photon_orbit``). Ours: backward rays from an observer at r_o = 1e4 with the constants
lambda = -alpha sin theta_o, eta = (alpha^2 - a^2) cos^2 theta_o + beta^2 (p_theta = beta,
p_r from R(r_o)), traced by ``geodesic.trace``; the edge is found by multisection on the ray
status along three image-plane lines: beta = 0 (alpha_min and alpha_max, the flat and round
edges) and alpha = alpha at beta_max (the top of the curve).

The observer sits at r_o = 1e4, not infinity: the constants of motion are exact, so the only
finite-distance effect is that the horizon-or-sky fate is decided by them alone (it is).
"""

from __future__ import annotations

import sys

import numpy as np
import scipy.optimize

from validation import _common

NAME = "bardeen_shadow"
TITLE = "Kerr critical curve vs Bardeen's closed form (distant observer)"
R_OBSERVER = 1e4


def photon_orbit_range(a):
    """r_1 (prograde) and r_2 (retrograde) of DNGR (A.6) / BPT72."""
    return (2 * (1 + np.cos(2 / 3 * np.arccos(-a))), 2 * (1 + np.cos(2 / 3 * np.arccos(a))))


def critical_curve(a, theta_o, n=4001):
    """(alpha, beta >= 0) points of Bardeen's curve, from its parametrisation in r."""
    import metrics

    r1, r2 = photon_orbit_range(a)
    r = np.linspace(r1, r2, n)
    b, q = (np.asarray(v) for v in metrics.spherical_photon_orbit(r, a))
    beta2 = q + a**2 * np.cos(theta_o) ** 2 - b**2 / np.tan(theta_o) ** 2
    keep = beta2 >= 0
    return -b[keep] / np.sin(theta_o), np.sqrt(beta2[keep]), r[keep]


def closed_form_extremes(a, theta_o):
    """alpha_min, alpha_max (at beta = 0) and (alpha, beta) at beta_max, exactly (root finds
    on the parametrisation)."""
    import metrics

    r1, r2 = photon_orbit_range(a)

    def b_q(r):
        b, q = metrics.spherical_photon_orbit(r, a)
        return float(b), float(q)

    def beta2(r):
        b, q = b_q(r)
        return q + a**2 * np.cos(theta_o) ** 2 - b**2 / np.tan(theta_o) ** 2

    if abs(np.cos(theta_o)) < 1e-12:
        ends = [r1, r2]
    else:
        rs = np.linspace(r1, r2, 2001)
        values = np.array([beta2(r) for r in rs])
        ends = [
            scipy.optimize.brentq(beta2, rs[i], rs[i + 1], xtol=1e-14)
            for i in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]
        ]
    alphas = sorted(-b_q(r)[0] / np.sin(theta_o) for r in ends)
    top = scipy.optimize.minimize_scalar(
        lambda r: -beta2(r),
        bounds=(ends[0], ends[-1]) if ends[0] < ends[-1] else (ends[-1], ends[0]),
        method="bounded",
        options={"xatol": 1e-12},
    )
    r_top = float(top.x)
    return alphas[0], alphas[-1], -b_q(r_top)[0] / np.sin(theta_o), np.sqrt(beta2(r_top))


def _captured(alpha, beta, spin, theta_o):
    """HORIZON (True) or SKY (False) for image points (alpha, beta) of (spin, theta_o) arrays."""
    import jax.numpy as jnp

    import metrics
    from geodesic import Beams, Status, Stops, TraceSettings, trace

    out = np.zeros(len(alpha), bool)
    for a in np.unique(spin):
        sel = spin == a
        th = theta_o[sel]
        lam = -alpha[sel] * np.sin(th)
        eta = (alpha[sel] ** 2 - a**2) * np.cos(th) ** 2 + beta[sel] ** 2
        r_o = R_OBSERVER
        delta = r_o**2 - 2 * r_o + a**2
        big_r = (r_o**2 + a**2 - a * lam) ** 2 - delta * ((lam - a) ** 2 + eta)
        n = len(lam)
        p = np.stack([-np.ones(n), np.sqrt(big_r) / delta, beta[sel], lam], -1)
        x = np.stack([np.zeros(n), np.full(n, r_o), th, np.zeros(n)], -1)
        beams = Beams(
            x_up=jnp.asarray(x),
            p_down=jnp.asarray(p),
            dx_up=jnp.zeros((n, 2, 4)),
            dp_down=jnp.zeros((n, 2, 4)),
            pixel_radius=jnp.zeros(n),
        )
        status = np.asarray(
            trace(
                metrics.Kerr(spin=float(a)), beams, Stops(r_escape=2e4), TraceSettings(beams=False)
            ).status
        )
        out[sel] = status == Status.HORIZON
    return out


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    table = _common.reference_table(NAME)
    if quick:
        table = [t for t in table if (t["spin"], t["theta_o_deg"]) == (0.9, 90.0)]
    tol = 2e-4 if quick else 2e-5
    rows, brackets = [], []
    # brackets: (spin, theta, fixed coordinate, kind, expected); kind 0: alpha along beta = 0,
    # kind 1: beta along alpha = alpha_top
    for t in table:
        a, th = t["spin"], np.radians(t["theta_o_deg"])
        a_min, a_max, a_top, b_top = closed_form_extremes(a, th)
        label = f"a = {a:g}, theta_o = {t['theta_o_deg']:g} deg"
        for key, value in (("alpha_min", a_min), ("alpha_max", a_max), ("beta_max", b_top)):
            rows.append(
                _common.row(
                    f"{key} closed form vs table, {label}",
                    t[key],
                    value,
                    2e-4,
                    source=t["source"],
                    why="the table prints 5 decimals read off a sampled curve "
                    "(1.3e-4 off the exact root at 17 deg)",
                )
            )
        brackets += [(a, th, 0.0, 0, a_min), (a, th, 0.0, 0, a_max), (a, th, a_top, 1, b_top)]
    spin = np.array([b[0] for b in brackets])
    theta = np.array([b[1] for b in brackets])
    fixed = np.array([b[2] for b in brackets])
    kind = np.array([b[3] for b in brackets])
    expected = np.array([b[4] for b in brackets])
    inward = np.where(expected > 0, -1.0, 1.0)  # toward the inside of the curve
    lo = expected - 0.05 * inward  # outside the curve: sky
    hi = expected + 0.05 * inward  # inside: horizon

    def predicate(values, which):
        alpha = np.where(kind[which] == 0, values, fixed[which])
        beta = np.where(kind[which] == 0, 0.0, values)
        return _captured(alpha, beta, spin[which], theta[which])

    found = _common.multisect(predicate, lo, hi, tol=tol, points=1)
    names = ["alpha_min", "alpha_max", "beta_max"]
    for i, (a, th, _, k, e) in enumerate(brackets):
        rows.append(
            _common.row(
                f"{names[i % 3]} traced, a = {a:g}, theta_o = {np.degrees(th):g} deg",
                e,
                found[i],
                1e-4 if not quick else 1e-3,
                source="Bardeen 1973 closed form",
                why="multisection resolution plus integration (rtol 1e-10)",
            )
        )

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 5))
        for t in table:
            a, th = t["spin"], np.radians(t["theta_o_deg"])
            al, be, _ = critical_curve(a, th)
            (line,) = ax.plot(al, be, lw=1, label=f"a={a:g}, {t['theta_o_deg']:g} deg")
            ax.plot(al, -be, lw=1, color=line.get_color())
        ax.plot(
            np.where(kind == 0, found, fixed),
            np.where(kind == 0, 0, found),
            "k.",
            label="geodesic.trace",
        )
        ax.set_aspect("equal")
        ax.set_xlabel("alpha (M)")
        ax.set_ylabel("beta (M)")
        ax.legend(fontsize=7)
        return fig

    return check.finish(rows, draw=draw, data={"expected": expected, "found": found})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
