"""Wormhole apparent-disc edge and Einstein rings against camera distance.
G = c = 1, lengths in the throat radius rho = 1, angles in degrees from the throat direction.

* edge: the apparent disc's radius, where the rays switch from the far universe to the
  camera's; exactly arcsin(rho / r(l_c)).
* E-ring: the camera-side Einstein ring, where the swept angle Delta phi = pi outside the disc
  (the upper-sphere point behind the wormhole).
* far-ring: the ring inside the disc where the through-ray Delta phi = pi.

Ours: plane-reduced rays of a static camera (``geodesic.rays._spherical_table.trace_plane``, the
engine's fast path for spherically symmetric spacetimes; the full 3-D A.7 rays agree with it
to 1e-7 rad, tests/unit/test_spherical_table.py), multisection on the side flag (edge) and on
the sign of Delta phi - pi (rings). References: validation/data/wormhole_rings.csv.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from validation import _common

NAME = "wormhole_rings"
TITLE = "Wormhole disc edge and Einstein rings vs camera distance (Ellis, DNEG)"


#: W / M of the Dneg wormhole, the closed form of JVFT15 eq. (7) (docs/theory/wormholes.md):
#: (pi / 2 sqrt 2) tan(pi / 2 sqrt 2) - ln sec(pi / 2 sqrt 2) = 1.4295268...; the table
#: (validation/data/wormhole_rings.csv) was computed with it (the paper prints 1.42953)
WIDTH_PER_MASS = math.pi / (2 * math.sqrt(2)) * math.tan(math.pi / (2 * math.sqrt(2))) + math.log(
    math.cos(math.pi / (2 * math.sqrt(2)))
)


def lensing_mass(t):
    """M of a table row: given, or from its lensing width W by the closed form."""
    if isinstance(t.get("lensing_mass"), float):
        return t["lensing_mass"]
    return t["lensing_width"] / WIDTH_PER_MASS


def _metric(t):
    from metrics import DnegWormhole, EllisWormhole

    if t["metric"] == "ellis":
        return EllisWormhole.create(1.0)
    return DnegWormhole.create(1.0, t["half_length"], lensing_mass(t))


def measure(t):
    """(edge, E-ring, far-ring) in degrees for one table row."""
    from geodesic.rays import trace_plane

    metric = _metric(t)
    l_c = t["l_minus_a"] + t["half_length"]
    edge_exact = float(metric.apparent_disc_radius(np.float64(l_c)))

    def predicate(psi, which):
        # bracket 0: the far universe (edge); 1, 2: Delta phi beyond pi (rings); one batch
        rays = trace_plane(metric, l_c, psi)
        return np.where(which == 0, rays.side < 0, rays.delta_chi > math.pi)

    # 31 interior points per bracket: the padded batch (256 slots) costs the same as 3. The
    # E-ring bracket runs from the edge to 1.5 rad: Delta phi falls monotonically from infinity
    # there to ~ pi - psi, and far cameras of wide lenses have the ring at ~10x the edge
    # (Dneg a = 1, M = 0.5 at l_c - a = 100: 5.69 vs 0.58 deg)
    edge, ring, far_ring = _common.multisect(
        predicate,
        [0.5 * edge_exact, edge_exact + 1e-9, 1e-6],
        [min(1.5 * edge_exact, 1.5), 1.5, edge_exact - 1e-9],
        tol=1e-10,
        points=31,
    )
    return np.degrees([edge, ring, far_ring]), math.degrees(edge_exact)


def run(quick=False, out=_common.DEFAULT_OUT):
    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    table = _common.reference_table(NAME)
    if quick:
        table = [t for t in table if t["l_minus_a"] == 10.0 and t["half_length"] in (0, 0.005)]
    rows, measured = [], []
    for t in table:
        (edge, ering, farring), edge_exact = measure(t)
        measured.append((t["l_minus_a"], edge, ering, farring))
        size = (
            ""
            if t["metric"] == "ellis"
            else f" a={t['half_length']:g} "
            + (
                f"M={t['lensing_mass']:g}"
                if isinstance(t["lensing_mass"], float)
                else f"W={t['lensing_width']:g}"
            )
        )
        label = f"{t['metric']}{size}, l_c-a={t['l_minus_a']:g}"
        why = (
            "half a unit of the table's fifth decimal (deg), plus 1e-6 for the table's own "
            "1e-8 agreement and our 1e-10 rad multisection"
        )
        for key, value in (("edge", edge), ("E-ring", ering), ("far-ring", farring)):
            rows.append(
                _common.row(
                    f"{key} (deg), {label}",
                    t[key.replace("-", "").lower() + "_deg"],
                    value,
                    6e-6,
                    source=t["source"],
                    why=why,
                )
            )
        rows.append(
            _common.row(
                f"edge vs arcsin(rho / r_c) (deg), {label}",
                edge_exact,
                edge,
                1e-7,
                source="exact predicate (docs/theory/wormholes.md)",
                why="multisection to 1e-10 rad",
            )
        )
    measured = np.array(measured)

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for t, m in zip(table, measured):
            color = "C0" if t["metric"] == "ellis" else "C1"
            ax.plot(m[0], m[1], "s", color=color, mfc="none")
            ax.plot(m[0], m[2], "o", color=color)
            ax.plot(m[0], m[3], "v", color=color)
            ax.plot(t["l_minus_a"], t["ering_deg"], "k+")
            ax.plot(t["l_minus_a"], t["farring_deg"], "k+")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("l_c - a (rho)")
        ax.set_ylabel("angle from the throat (deg)")
        ax.set_title("edge (squares), E-ring (circles), far-ring (triangles); + table", fontsize=8)
        return fig

    return check.finish(rows, draw=draw, data={"measured": measured})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
