"""DNGR Fig. 12 (and Fig. 4) camera speeds: a = 0.999, r_c = 2.60 (Fig. 12) and 6.03 (Fig. 4).
G = c = M = 1; speeds in units of c along e_phi-hat.

DNGR (James et al. 2015, CQG 32 065001) Fig. 12 quotes the speeds of the ZAMO (FIDO) and the
static camera relative to the prograde circular-geodesic camera as -0.546c and -0.813c; an
independent reimplementation gives 0.5464 and -0.8133, and beta = 0.408196 of the geodesic at
6.03 (DNGR A.7). Ours: ``scenes.cameras.KerrCamera(...).velocity()`` (speed relative to the
FIDO) and the collinear relativistic subtraction.
"""

from __future__ import annotations

import sys

from validation import _common

NAME = "dngr_fig12_speeds"
TITLE = "DNGR Fig. 12 camera speeds (a = 0.999, r_c = 2.60) and Fig. 4's orbit speed"


def run(quick=False, out=_common.DEFAULT_OUT):
    from scenes.cameras import KerrCamera, relative_speed

    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    geo = float(KerrCamera(r=2.6, spin=0.999, frame="circular-orbit").velocity()[0])
    static = float(KerrCamera(r=2.6, spin=0.999, frame="static").velocity()[0])
    orbit_603 = float(KerrCamera(r=6.03, spin=0.999, frame="circular-orbit").velocity()[0])
    zamo_rel = float(relative_speed(0.0, geo))
    static_rel = float(relative_speed(static, geo))
    dngr = "DNGR 2015 Fig. 12 caption (3 digits)"
    rows = [
        _common.row(
            "ZAMO speed relative to the geodesic camera (c)",
            -0.546,
            zamo_rel,
            5e-4,
            source=dngr,
            why="half a unit of DNGR's third digit",
        ),
        _common.row(
            "static speed relative to the geodesic camera (c)",
            -0.813,
            static_rel,
            5e-4,
            source=dngr,
            why="half a unit of DNGR's third digit",
        ),
        _common.row(
            "geodesic speed vs reimplementation, r_c = 2.60 (c)",
            0.5464,
            geo,
            5e-5,
            source="DNGR Fig. 12 reimplementation (4 digits)",
            why="half a unit of the fourth digit",
        ),
        _common.row(
            "static relative speed vs reimplementation, r_c = 2.60 (c)",
            -0.8133,
            static_rel,
            5e-5,
            source="DNGR Fig. 12 reimplementation (4 digits)",
            why="half a unit of the fourth digit",
        ),
        _common.row(
            "Fig. 4 geodesic speed, r_c = 6.03 (c)",
            0.408196,
            orbit_603,
            5e-7,
            source="DNGR A.7, Fig. 4 camera (6 digits)",
            why="half a unit of the sixth digit",
        ),
    ]
    return check.finish(rows)


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
