"""DNGR Fig. 15: the frequency shift g = nu_camera / nu_emitted across the a = 0.6 thin disk.
G = c = M = 1.

DNGR (James et al. 2015, CQG 32 065001, section 4.2 on Fig. 15): the disk's left side moves
toward the camera at about 0.55c; the frequency factors are "about 1.5" at its approaching
edge and "about 0.4" at its receding edge, including about 20% gravitational redshift. Our
scene: the ``gargantua_physical`` preset (a = 0.6, ZAMO camera at r_c = 74.1, theta_c = 86.57
deg, Keplerian disk to 18.70 M), rendered small with a black sky; g is the EXR ``redshift``
channel of the pixel-centre rays. DNGR do not state the disk's inner radius; we take it from
their own 0.55c: the radius where the Keplerian speed relative to the ZAMO, v = (varpi /
alpha)(Omega - omega) (DNGR A.7), is 0.55 (r = 4.1348 for a = 0.6; at the
ISCO, r = 3.8291, v = 0.5771). Measured: with the inner edge at the ISCO instead, g spans
[0.329, 1.513] (the receding edge 0.07 below DNGR's 0.4); at v = 0.545 and 0.555, [0.368,
1.472] and [0.355, 1.484].

Two comparisons: the extremes of g over the disk image against DNGR's two numbers (tolerance
0.05: half a unit of DNGR's one significant digit), and every pixel's g against the closed
form g = (f_c / f') / (u^t (1 - Omega b)) (docs/theory/redshift.md; f_c / f' the camera's DNGR A.16
factor, b the ray's axial angular momentum, u^t and Omega of the circular orbit at the hit
radius), which checks the shading's redshift independently of the trace.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import numpy as np
import scipy.optimize

from validation import _common

NAME = "dngr_fig15_doppler"
TITLE = "DNGR Fig. 15: Doppler + gravitational frequency factors of the a = 0.6 disk"


SPIN = 0.6
#: DNGR's speed of the disk's approaching side (section 4.2), in c
DNGR_SPEED = 0.55


def zamo_speed(r, a=SPIN):
    """Keplerian (prograde, equatorial) speed relative to the ZAMO at radius r: v = (varpi /
    alpha)(Omega - omega), Omega = 1 / (r^{3/2} + a) (DNGR A.2, A.7; BPT72 2.16)."""
    delta = r * r - 2 * r + a * a
    sigma2 = (r * r + a * a) ** 2 - a * a * delta
    alpha, omega, varpi = r * np.sqrt(delta / sigma2), 2 * a * r / sigma2, np.sqrt(sigma2) / r
    return varpi / alpha * (1 / (r**1.5 + a) - omega)


def inner_radius(a=SPIN):
    """The radius where zamo_speed = DNGR_SPEED, between the prograde ISCO and 9.26 M."""
    import metrics

    return scipy.optimize.brentq(
        lambda r: zamo_speed(r, a) - DNGR_SPEED, float(metrics.isco_radius(a)), 9.26, xtol=1e-12
    )


def scene_dict(width, height, fov_deg):
    import scenes

    scene = tomllib.loads((Path(scenes.presets_dir()) / "gargantua_physical.toml").read_text())
    scene["camera"].update(width=width, height=height, fov=f"{fov_deg} deg")
    scene["sky"] = {"type": "constant", "radiance": [0.0, 0.0, 0.0]}
    assert scene["spacetime"]["spin"] == SPIN
    scene["disk"]["inner_radius"] = inner_radius()
    scene["render"]["spp"] = 1
    return scene


def run(quick=False, out=_common.DEFAULT_OUT):
    import jax.numpy as jnp

    import geodesic
    import metrics
    import scenes

    check = _common.CheckRun(NAME, TITLE, quick=quick, out=out)
    # the disk spans about +-15 deg; the extremes of g lie near the inner edge (+-3 deg)
    width, height, fov = (64, 16, 12.0) if quick else (240, 60, 12.0)
    scene = scenes.load(scene_dict(width, height, fov))
    image = geodesic.render(scene)
    status = np.asarray(image.channels["status"]).reshape(height, width)
    g = np.asarray(image.channels["redshift"]).reshape(height, width)
    hit_r = np.asarray(image.channels["hit.r"]).reshape(height, width)
    disk = status == 3
    camera = scene.camera
    ys, xs = np.mgrid[0:height, 0:width]
    centres = jnp.asarray(np.stack([xs + 0.5, ys + 0.5], -1).reshape(-1, 2), jnp.float64)
    b = np.asarray(camera.constants(centres)[0]).reshape(height, width)
    f_ratio = np.asarray(camera.frequency_ratio(centres)).reshape(height, width)
    spin = float(camera.spin)
    orbit = metrics.circular_orbit(jnp.asarray(np.where(disk, hit_r, 10.0)), spin)
    g_formula = f_ratio / (np.asarray(orbit.u_t_up) * (1 - np.asarray(orbit.omega) * b))
    # the first disk image only (the direct image: rays with few crossings) carries the
    # extremes; g of every disk pixel is compared with the formula
    g_max, g_min = float(g[disk].max()), float(g[disk].min())
    formula_error = float(np.max(np.abs(g[disk] / g_formula[disk] - 1))) if disk.any() else 1.0
    approaching_left = float(np.mean(np.where(disk, g, 0)[:, : width // 2])) > float(
        np.mean(np.where(disk, g, 0)[:, width // 2 :])
    )
    source = "DNGR 2015 section 4.2, Fig. 15 ('about 1.5', 'about 0.4')"
    why = (
        "half a unit of DNGR's one digit ('about'); inner edge where v = 0.55c (DNGR "
        "do not state the radius)"
    )
    rows = [
        _common.row(
            "g at the approaching edge (max over disk)", 1.5, g_max, 0.05, source=source, why=why
        ),
        _common.row(
            "g at the receding edge (min over disk)", 0.4, g_min, 0.05, source=source, why=why
        ),
        _common.row(
            "max |g / g_closed_form - 1| over disk pixels",
            0.0,
            formula_error,
            1e-6,
            source="docs/theory/redshift.md: g = (f_c/f') / (u^t (1 - Omega b))",
            why="the shading's g at the traced hit vs the formula (rounding ~1e-12)",
        ),
        _common.row(
            "Keplerian ZAMO speed at the ISCO (c)",
            0.577,
            zamo_speed(float(metrics.isco_radius(spin))),
            5e-4,
            source="DNGR A.7 on the BPT72 orbit (3 decimals)",
            why="half a unit of the third decimal (checks the speed that sets the inner edge)",
        ),
        _common.row(
            "Keplerian ZAMO speed at r = 9.26 (c)",
            0.349,
            zamo_speed(9.26),
            5e-4,
            source="DNGR A.7 on the BPT72 orbit (3 decimals)",
            why="half a unit of the third decimal",
        ),
        _common.row(
            "approaching side on the left (1 = yes)",
            1.0,
            float(approaching_left),
            0,
            source="DNGR Fig. 15: the left side moves toward the camera",
            why="a yes/no fact",
        ),
    ]
    notes = [
        f"{int(disk.sum())} disk pixels of {width}x{height}, fov {fov} deg; inner edge "
        f"r = {inner_radius():.4f} M (v = {DNGR_SPEED}c)"
    ]

    def draw(plt):
        fig, ax = plt.subplots(figsize=(7, 2.4))
        shown = np.where(disk, g, np.nan)
        half = np.tan(np.radians(fov / 2))
        im = ax.imshow(
            shown,
            cmap="coolwarm_r",
            extent=[-half, half, -half * height / width, half * height / width],
        )
        fig.colorbar(im, ax=ax, label="g = nu_cam / nu_em")
        ax.set_title("a = 0.6 disk, r_c = 74.1 M (DNGR Fig. 15 geometry)", fontsize=9)
        return fig

    return check.finish(rows, draw=draw, notes=notes, data={"g_max": g_max, "g_min": g_min})


if __name__ == "__main__":
    sys.exit(_common.script_main(NAME, run))
