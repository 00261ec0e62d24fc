"""Wormhole scenes end to end: presets -> loader -> camera -> renderer -> EXR channels.

rho = 1, angles in radians unless named _deg. Independent numbers: the disc radius
arcsin(rho / r(l_c)) with r_c from JVFT15 Eq. (5) written out here (docs/theory/wormholes.md:
r_c = 7.04944107, 8.155214 deg for the film wormhole at l_c = 6.25 + a), special-relativistic
aberration and Doppler in closed form, the 3-D integration of every pixel's beam through the
metric's own Hamiltonian (the general path) against the 1-D table, and the mirror symmetry of
a camera on the equator looking at the throat.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import geodesic
import scenes
from geodesic.rendering._film import read_exr
from geodesic.rendering._render_wormhole import MirroredSky
from scenes.cli import main

RED, BLUE = [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]
TWO_CONSTANT_SKIES = {
    "upper": {"type": "constant", "radiance": RED},
    "lower": {"type": "constant", "radiance": BLUE},
}
GRID_SKIES = {
    "upper": {"type": "grid", "spacing": "7 deg"},
    "lower": {"type": "grid", "spacing": "5 deg", "line_color": [1.0, 0.8, 0.4]},
}


def film_scene(camera=None, sky=None, render=None):
    """Interstellar's wormhole (a = 0.005, W = 0.05) as a dict scene, small frames."""
    cam = {
        "type": "pinhole",
        "position": [6.255, "90 deg", "0 deg"],
        "fov": "24 deg",
        "width": 12,
        "height": 8,
    }
    cam.update(camera or {})
    settings = {"spp": 1, "beams": True}
    settings.update(render or {})
    return {
        "spacetime": {
            "type": "dneg_wormhole",
            "throat_radius": 1.0,
            "length": 0.005,
            "lensing_width": 0.05,
        },
        "camera": cam,
        "sky": sky or TWO_CONSTANT_SKIES,
        "render": settings,
    }


def film_radius(l):
    """JVFT15 Eq. (5a-c) r(l), written out independently of metrics._wormhole."""
    a, m = 0.005, 0.05 / 1.42953
    x = 2.0 * (abs(l) - a) / (math.pi * m)
    return 1.0 + m * (x * math.atan(x) - 0.5 * math.log1p(x * x))


def pinhole_psi(width, height, fov):
    """Angle of each pixel centre's look direction from the image centre, (height, width)."""
    half_w = math.tan(fov / 2)
    x = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * half_w
    y = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * half_w * height / width
    xx, yy = np.meshgrid(x, y)
    return np.arctan(np.hypot(xx, yy))


def test_disc_edge_is_arcsin_rho_over_r_and_aberrates():
    # the film wormhole from l_c = 6.25 + a: r_c = 7.04944107, edge 8.155214 deg
    # (computed with the closed-form W/M = 1.4295268, the code and the paper use
    # 1.42953: M differs by 2e-6 relative, r_c by 4e-7, the edge by 5e-7 deg)
    r_c = film_radius(6.255)
    assert abs(r_c - 7.04944107) < 1e-6
    edge = math.asin(1.0 / r_c)
    assert abs(math.degrees(edge) - 8.155214) < 1e-6
    width, height, fov = 96, 54, math.radians(30.0)
    image = geodesic.render(
        scenes.load(film_scene({"fov": "30 deg", "width": width, "height": height}))
    )
    status = image.channels["status"]
    assert set(np.unique(status)) == {0.0, 1.0}
    psi = pinhole_psi(width, height, fov)
    pitch = 2.0 * math.tan(fov / 2) / width  # rad per pixel at the centre
    # every pixel: far sky (1) inside the disc, the camera's sky (0) outside; none of these
    # pixel centres lies within 1e-4 rad of the edge, so the classification is exact
    assert np.min(np.abs(psi - edge)) > 1e-4
    np.testing.assert_array_equal(status, np.where(psi < edge, 1.0, 0.0))
    # and measured from the status image alone: the disc's solid angle over the pixels'
    # solid angles gives the radius to within a pixel (the rim's pixel-quantisation error is
    # ~ pitch / sqrt(n_rim) << pitch)
    omega = np.asarray(
        scenes.load(
            film_scene({"fov": "30 deg", "width": width, "height": height})
        ).camera.pixel_solid_angle(
            np.stack(np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5), -1)
        )
    )
    disc = float(np.sum(omega[status == 1.0]))
    measured = math.acos(1.0 - disc / (2.0 * math.pi))
    assert abs(measured - edge) < pitch
    # a camera moving at beta = 0.6 toward the throat sees the disc shrunk by aberration,
    # cos psi' = (cos psi + beta) / (1 + beta cos psi), and blueshifted, g = 1 / (gamma (1 -
    # beta cos psi')) (the centre: sqrt((1 + beta) / (1 - beta)) = 2)
    beta = 0.6
    moving = geodesic.render(
        scenes.load(
            film_scene(
                {
                    "fov": "30 deg",
                    "width": width,
                    "height": height,
                    "speed": beta,
                    "direction": [-1.0, 0.0, 0.0],
                }
            )
        )
    )
    edge_moving = math.acos((math.cos(edge) + beta) / (1.0 + beta * math.cos(edge)))
    assert np.min(np.abs(psi - edge_moving)) > 1e-4
    np.testing.assert_array_equal(moving.channels["status"], np.where(psi < edge_moving, 1.0, 0.0))
    g = np.sqrt(1.0 - beta**2) / (1.0 - beta * np.cos(psi))
    # float64 closed form vs the camera's aberration chain: rounding only
    np.testing.assert_allclose(moving.channels["redshift"], g, rtol=1e-12)
    np.testing.assert_allclose(image.channels["redshift"], 1.0, rtol=0, atol=0)


@pytest.fixture(scope="module")
def fast_and_general():
    """The film wormhole on a 12 x 8 frame (24 deg) through both paths, static and moving."""
    out = {}
    moving = {"speed": 0.3, "direction": [-0.8, 0.3, 0.5]}  # the disc stays in the frame
    for name, camera in (("static", {}), ("moving", moving)):
        for path in (True, False):
            scene = scenes.load(film_scene(camera, GRID_SKIES, {"wormhole_fast_path": path}))
            out[name, path] = geodesic.render(scene)
    return out


def _directions(channels):
    th, ph = channels["sky.theta"], channels["sky.phi"]
    return np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)


@pytest.mark.parametrize("camera", ["static", "moving"])
def test_fast_path_matches_general_integrator(fast_and_general, camera):
    fast = fast_and_general[camera, True].channels
    general = fast_and_general[camera, False].channels
    assert fast_and_general[camera, True].metadata["fast_path"]
    assert not fast_and_general[camera, False].metadata["fast_path"]
    np.testing.assert_array_equal(fast["status"], general["status"])
    assert set(np.unique(fast["status"])) == {0.0, 1.0}  # the frame holds both skies
    # sky points to 1e-7 rad: the table's interpolation (1e-9) and the 3-D dop853 at rtol
    # 1e-12 (conditioning ~ rtol |dDelta chi / dpsi|) are both far below it
    cos = np.sum(_directions(fast) * _directions(general), -1)
    assert float(np.max(np.arccos(np.clip(cos, -1.0, 1.0)))) < 1e-7
    # footprints to 1e-4 relative (the table's slope tolerance is 1e-7; the 3-D side is the
    # jvp of the exact flow), with the same parity (sign of minor) and orientation mod pi
    for name in ("beam.major", "beam.minor"):
        np.testing.assert_allclose(fast[name], general[name], rtol=1e-4)
    np.testing.assert_allclose(fast["magnification"], general["magnification"], rtol=2e-4)
    anisotropic = fast["beam.major"] > (1.0 + 1e-3) * np.abs(fast["beam.minor"])
    d_angle = (fast["beam.angle"] - general["beam.angle"] + np.pi / 2) % np.pi - np.pi / 2
    assert np.all(np.abs(d_angle[anisotropic]) < 1e-4)
    # the camera's Doppler factor is the same in both (fast: aberration into the static
    # frame; general: the momentum's energy), and the colours then agree too
    np.testing.assert_allclose(fast["redshift"], general["redshift"], rtol=1e-12)
    for c in "RGB":
        np.testing.assert_allclose(fast[c], general[c], rtol=1e-5, atol=1e-12)
    assert np.all(fast["steps"] == 0) and np.all(general["steps"] > 0)
    # the general path keeps H = 0 (the constraint channel) to round-off
    assert float(np.max(general["constraint"])) < 1e-9


def test_two_skies_inside_and_outside_the_disc():
    # constant skies return their radiance for any footprint, so each pixel is exactly the
    # colour of the sky its ray ends on (times g^4 = 1 for a static camera)
    upper_side = geodesic.render(scenes.load(film_scene()))
    rgb, status = upper_side.rgb, upper_side.channels["status"]
    np.testing.assert_allclose(rgb[status == 1.0], np.broadcast_to(BLUE, rgb[status == 1.0].shape))
    np.testing.assert_allclose(rgb[status == 0.0], np.broadcast_to(RED, rgb[status == 0.0].shape))
    assert np.any(status == 1.0) and np.any(status == 0.0)
    # from the lower universe (l < 0, looking at the throat) the roles swap: the camera's own
    # sky (status 0) is the lower one, the far sky (1) the upper one
    lower_side = geodesic.render(scenes.load(film_scene({"position": [-6.255, "90 deg", "0 deg"]})))
    np.testing.assert_array_equal(lower_side.channels["status"], status)  # same |l|: same disc
    flipped = lower_side.rgb
    np.testing.assert_allclose(
        flipped[status == 1.0], np.broadcast_to(RED, rgb[status == 1.0].shape)
    )
    np.testing.assert_allclose(
        flipped[status == 0.0], np.broadcast_to(BLUE, rgb[status == 0.0].shape)
    )
    # a single [sky] serves both universes
    single = scenes.load(film_scene(sky={"type": "constant", "radiance": RED}))
    np.testing.assert_allclose(geodesic.render(single).rgb, np.broadcast_to(RED, rgb.shape))


def test_mirror_lower_flips_the_far_sky_left_right():
    # a camera at theta = 90 deg, phi = 0 looking at the throat, north up, is symmetric under
    # phi -> -phi (e_phi = image right): mirroring the lower sky must mirror the disc's
    # content left-right exactly (even width: the pixel grid is symmetric), and leave the
    # (constant) upper sky alone
    sky = {
        "upper": {"type": "constant", "radiance": RED},
        "lower": {"type": "grid", "spacing": "4 deg"},
    }
    plain = geodesic.render(scenes.load(film_scene({"width": 16, "height": 8}, sky)))
    mirror = scenes.load(film_scene({"width": 16, "height": 8}, {**sky, "mirror_lower": True}))
    assert isinstance(mirror.sky_lower, MirroredSky)
    mirrored = geodesic.render(mirror)
    inside = plain.channels["status"] == 1.0
    assert inside.sum() >= 8
    np.testing.assert_allclose(
        mirrored.rgb[:, ::-1][inside], plain.rgb[inside], rtol=1e-9, atol=1e-12
    )
    assert not np.allclose(mirrored.rgb[inside], plain.rgb[inside])  # the grid is not symmetric
    np.testing.assert_array_equal(mirrored.rgb[~inside], plain.rgb[~inside])


def test_cli_renders_the_interstellar_preset_to_exr(tmp_path, capsys):
    out = tmp_path / "wormhole.exr"
    code = main(
        [
            "render",
            "interstellar_wormhole",
            "-o",
            str(out),
            "--width",
            "32",
            "--height",
            "18",
            "--set",
            "render.beams=false",
            "-q",
        ]
    )
    assert code == 0, capsys.readouterr().err
    channels, header = read_exr(out)
    expected = {
        "R",
        "G",
        "B",
        "status",
        "sky.theta",
        "sky.phi",
        "beam.major",
        "beam.minor",
        "beam.angle",
        "magnification",
        "redshift",
        "steps",
        "constraint",
    }
    assert expected <= set(channels)
    assert channels["status"].shape == (18, 32)
    assert set(np.unique(channels["status"])) == {0.0, 1.0}
    assert 'type = "dneg_wormhole"' in header["scene"]
    assert all(np.all(np.isfinite(v)) for v in channels.values())
    # the disc (status 1) covers the solid angle of arcsin(1 / r_c) (8.155 deg; 60 deg fov):
    # about pi (8.155 / 60)^2 / (18 / 32) of the frame, to the rim's pixel quantisation
    fraction = float(np.mean(channels["status"] == 1.0))
    assert (
        abs(
            fraction
            - math.pi
            * (math.tan(math.radians(8.155214)) / math.tan(math.radians(30))) ** 2
            / 4
            * 32
            / 18
        )
        < 0.02
    )


def test_wormhole_scene_tables_load_override_and_round_trip():
    # overrides reach into the two sky tables; mirror_lower wraps the lower sky
    scene = scenes.load(
        "interstellar_wormhole", overrides=["sky.upper.count=10", "sky.mirror_lower=true"]
    )
    assert scene.sky.count == 10 and isinstance(scene.sky_lower, MirroredSky)
    metric = scene.spacetime
    # W = 1.42953 M (JVFT15 Eq. 7) and a = 0.005: the loader's length / lensing_width
    assert metric.half_length == 0.005 and abs(metric.lensing_mass * 1.42953 - 0.05) < 1e-15
    again = scenes.load(scenes._presets._parse_toml(scenes.dump_scene(scene), "dump"))
    assert again.spacetime == metric and again.camera.l == scene.camera.l
    assert isinstance(again.sky_lower, MirroredSky) and again.sky.count == 10
    long = scenes.load("long_wormhole").spacetime
    assert (long.half_length, long.lensing_mass) == (1.0, 0.5)
    assert scenes.load("ellis_wormhole").spacetime.throat_radius == 1.0
    bad = [
        # M and W both given
        film_scene()
        | {"spacetime": {"type": "dneg_wormhole", "lensing_mass": 0.1, "lensing_width": 0.1}},
        # two skies without a wormhole
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {"type": "pinhole"},
            "sky": TWO_CONSTANT_SKIES,
        },
        # an unknown key next to the two skies
        film_scene(sky={**TWO_CONSTANT_SKIES, "middle": {"type": "constant"}}),
    ]
    for tree in bad:
        with pytest.raises(scenes.SceneError):
            scenes.load(tree)
