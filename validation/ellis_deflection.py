"""Ellis wormhole deflection against the exact elliptic-integral forms (Nakajima & Asada 2012).
G = c = 1, lengths in the throat radius rho = 1, angles in radians.

Nakajima & Asada (2012, PRD 85 107501): alpha(b) = 2 K(1/b) - pi for b > rho (source and
camera at infinity), and the through-throat sweep 2 b K(b) for b < rho (from l = +inf to
l = -inf). Ours: a whole ray is the sum of its two halves seen from a static camera at
l_c = 10 on the ray (angle psi inward, pi - psi outward, b = r_c sin psi), each traced by the
engine's plane-reduced fast path (``geodesic.rays._spherical_table.trace_plane``, dop853 at rtol
1e-12, escape at |l| = 2e4 with the asymptotic direction from the momentum).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from scipy.special import ellipk

from validation import _common

NAME = "ellis_deflection"
TITLE = "Ellis wormhole deflection and through-throat sweep (Nakajima & Asada 2012)"
L_CAMERA = 10.0


def closed_form(b, kind):
    b = np.asarray(b, float)
    if kind == "deflection":
        return 2 * ellipk(1 / b**2) - np.pi
    return 2 * b * ellipk(b**2)


def traced(b):
    """Deflection (b > 1) or through sweep (b < 1) from two half rays at l_c = 10."""
    from geodesic.rays import trace_plane
    from metrics import EllisWormhole

    metric = EllisWormhole.create(1.0)
    r_c = math.hypot(1.0, L_CAMERA)
    psi = np.arcsin(np.asarray(b) / r_c)
    rays = trace_plane(metric, L_CAMERA, np.concatenate([psi, np.pi - psi]))
    n = len(psi)
    total = rays.delta_chi[:n] + rays.delta_chi[n:]
    ok = rays.ok[:n] & rays.ok[n:]
    return np.where(ok, np.where(np.asarray(b) > 1, total - np.pi, total), np.nan)


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    table = _common.reference_table(NAME)
    if quick:
        table = [t for t in table if t["b"] in (1.01, 2.0, 10.0, 0.5, 0.99)]
    b = np.array([t["b"] for t in table])
    ours = traced(b)
    rows = []
    for t, o in zip(table, ours):
        exact = float(closed_form(t["b"], t["kind"]))
        rows.append(
            _common.row(
                f"{t['kind']} closed form vs table, b = {t['b']:g}",
                t["value_rad"],
                exact,
                1e-9,
                source=t["source"],
                why="the table prints 10 decimals",
            )
        )
        rows.append(
            _common.row(
                f"{t['kind']} traced, b = {t['b']:g} (rad)",
                exact,
                o,
                1e-8,
                source="Nakajima & Asada 2012 closed form",
                why="two half rays at rtol 1e-12 (measured ~1e-10)",
            )
        )

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        bb = np.geomspace(1.0005, 20, 200)
        ax.loglog(bb - 1, closed_form(bb, "deflection"), label="2K(1/b) - pi")
        sel = b > 1
        ax.loglog(b[sel] - 1, ours[sel], "o", label="fast path (two half rays)")
        ax.set_xlabel("b / rho - 1")
        ax.set_ylabel("deflection (rad)")
        ax.legend()
        return fig

    return check.finish(rows, draw=draw, data={"b": b, "ours": ours})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
