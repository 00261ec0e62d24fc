"""Schwarzschild light deflection against Darwin's exact formula (Darwin 1959).
G = c = M = 1; impact parameter b in M, deflection in radians.

Darwin (1959), in Luminet's (1979) notation: with periastron P, Q = sqrt((P - 2)(P + 6)),
k^2 = (Q - P + 6) / (2Q), zeta = arcsin sqrt((Q - P + 2) / (Q - P + 6)), b = sqrt(P^3 / (P - 2)),
alpha = 4 sqrt(P / Q) [K(k) - F(zeta, k)] - pi.

Ours: equatorial rays of impact parameter b from r = 1e7 (photon moving outward), traced back
past the hole by ``geodesic.trace`` to r = 1e7; the deflection is the angle between the
sky-map directions of the two ends (the map's asymptotic correction leaves < 3e-17). The rays
are taken at the periastra of validation/data/darwin_deflection.csv, so its table is
compared directly too.
"""

from __future__ import annotations

import sys

import numpy as np
import scipy.optimize
import scipy.special

from validation import _common

NAME = "darwin_deflection"
TITLE = "Schwarzschild deflection angle vs Darwin's exact formula"


def darwin(periastron):
    p = np.asarray(periastron, float)
    q = np.sqrt((p - 2) * (p + 6))
    m = (q - p + 6) / (2 * q)
    zeta = np.arcsin(np.sqrt((q - p + 2) / (q - p + 6)))
    return 4 * np.sqrt(p / q) * (scipy.special.ellipk(m) - scipy.special.ellipkinc(zeta, m)) - np.pi


def impact_parameter(periastron):
    p = np.asarray(periastron, float)
    return np.sqrt(p**3 / (p - 2))


def traced_deflection(b):
    import jax.numpy as jnp

    import metrics
    from geodesic import Beams, IntegratorSettings, Stops, TraceSettings, trace
    from geodesic.rays import sky_angles

    b = np.asarray(b, float)
    r_far = 1e7
    metric = metrics.Kerr(spin=0.0)
    f = 1 - 2 / r_far
    p_r = np.sqrt((1 / f - b**2 / r_far**2) / f)
    n = len(b)
    x = np.stack([np.zeros(n), np.full(n, r_far), np.full(n, np.pi / 2), np.zeros(n)], -1)
    p = np.stack([-np.ones(n), p_r, np.zeros(n), b], -1)
    beams = Beams(
        x_up=jnp.asarray(x),
        p_down=jnp.asarray(p),
        dx_up=jnp.zeros((n, 2, 4)),
        dp_down=jnp.zeros((n, 2, 4)),
        pixel_radius=jnp.zeros(n),
    )
    # rtol 1e-13: the small deflections at large b need ~1e-13 in phi over 2e7 M
    tight = TraceSettings(beams=False, integrator=IntegratorSettings(rtol=1e-13, atol=1e-15))
    hits = trace(metric, beams, Stops(r_escape=r_far), tight)
    _, phi_out = sky_angles(metric, jnp.asarray(x), jnp.asarray(p))
    deflection = np.asarray(phi_out) - (np.asarray(hits.sky_phi) + np.pi)
    # the sky map has no winding number: unwrap with the closed form's winding
    return np.asarray(hits.status), deflection


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    table = _common.reference_table(NAME)
    if quick:
        table = [t for t in table if t["periastron"] in (3.05, 4.0, 100.0)]
    periastron = np.array([t["periastron"] for t in table])
    exact = darwin(periastron)
    status, deflection = traced_deflection(impact_parameter(periastron))
    winding = np.round((exact - deflection) / (2 * np.pi))
    ours = np.where(status == 0, deflection + 2 * np.pi * winding, np.nan)
    rows = []
    for t, e, o in zip(table, exact, ours):
        rows.append(
            _common.row(
                f"Darwin formula vs table, P = {t['periastron']:g}",
                t["alpha_rad"],
                e,
                2e-9,
                source=t["source"],
                why="the table prints 9 decimals",
            )
        )
        rows.append(
            _common.row(
                f"deflection, b = {impact_parameter(t['periastron']):.6g} (rad)",
                e,
                o,
                1e-8,
                relative=True,
                source="Darwin 1959 closed form",
                why="integration at rtol 1e-13 over 2e7 M (measured < 1e-9)",
            )
        )

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        pp = np.geomspace(3.01, 2000, 300)
        ax.loglog(impact_parameter(pp) - 3 * np.sqrt(3), darwin(pp), label="Darwin (exact)")
        ax.loglog(impact_parameter(periastron) - 3 * np.sqrt(3), ours, "o", label="geodesic.trace")
        ax.set_xlabel("b - 3 sqrt(3) (M)")
        ax.set_ylabel("deflection (rad)")
        ax.legend()
        return fig

    return check.finish(
        rows, draw=draw, data={"periastron": periastron, "exact": exact, "ours": ours}
    )


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
