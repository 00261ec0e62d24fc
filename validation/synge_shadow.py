"""Synge's shadow: the angular radius of the Schwarzschild shadow seen by a static camera at a
finite radius r_c (Synge 1966, MNRAS 131, 463): sin psi = (3 sqrt 3 / r_c) sqrt(1 - 2 / r_c),
psi > 90 deg inside r = 3. G = c = M = 1; psi from the hole's direction, in degrees.

Ours: rays of a static camera at (r_c, 90 deg, 0) in Kerr with a = 0, traced backward by
``geodesic.trace``; the edge is located by multisection on the ray status (HORIZON inside,
SKY outside). Reference: the closed form, and the table in
validation/data/synge_shadow.csv.
"""

from __future__ import annotations

import sys

import numpy as np

from validation import _common

NAME = "synge_shadow"
TITLE = "Schwarzschild shadow radius seen by a static camera (Synge 1966)"


def synge_psi_deg(r_c):
    """The closed form (degrees); psi > 90 deg for r_c < 3."""
    r_c = np.asarray(r_c, float)
    psi = np.degrees(np.arcsin(3 * np.sqrt(3) / r_c * np.sqrt(1 - 2 / r_c)))
    return np.where(r_c < 3, 180 - psi, psi)


def run(quick=False, out=_common.DEFAULT_OUT):
    import metrics
    from geodesic import Status, Stops, TraceSettings, observer_beams, trace

    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    table = _common.reference_table(NAME)
    table = [t for t in table if t["r_c"] in (6.03, 10.0)] if quick else table
    r_c = np.array([t["r_c"] for t in table])
    metric = metrics.Kerr(spin=0.0)
    rays_only = TraceSettings(beams=False)

    def captured(psi_deg, which):
        r = r_c[which]
        psi = np.radians(psi_deg)
        x = np.stack([0 * r, r, np.full_like(r, np.pi / 2), 0 * r], axis=-1)
        # psi from the hole's direction (-r-hat) toward phi-hat (static tetrad legs)
        view = np.stack([-np.cos(psi), 0 * psi, np.sin(psi)], axis=-1)
        status = np.asarray(
            trace(metric, observer_beams(metric, x, view), Stops(r_escape=1e4), rays_only).status
        )
        return status == Status.HORIZON

    expected = synge_psi_deg(r_c)
    tol_deg = 1e-4 if quick else 1e-5
    psi = _common.multisect(captured, expected - 2.0, expected + 2.0, tol=tol_deg)
    rows = []
    for t, e, p in zip(table, expected, psi):
        rows.append(
            _common.row(
                f"closed form vs table, r_c = {t['r_c']:g} (deg)",
                t["psi_deg"],
                e,
                1e-6,
                source=t["source"],
                why="the table prints 6 decimals",
            )
        )
        rows.append(
            _common.row(
                f"shadow radius psi, r_c = {t['r_c']:g} (deg)",
                e,
                p,
                2 * tol_deg,
                source="Synge 1966 closed form",
                why="twice the multisection resolution; the stop is exact",
            )
        )

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        rr = np.geomspace(2.2, 100, 200)
        ax.plot(rr, synge_psi_deg(rr), label="Synge closed form")
        ax.plot(r_c, psi, "o", label="geodesic.trace (bisection)")
        ax.set_xscale("log")
        ax.set_xlabel("camera radius r_c (M)")
        ax.set_ylabel("shadow radius psi (deg)")
        ax.legend()
        return fig

    return check.finish(rows, draw=draw, data={"r_c": r_c, "psi_deg": psi})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
