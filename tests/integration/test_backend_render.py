"""Image parity of the backends: the same small frames rendered with jax and torch traces.

G = c = M = 1 (black holes), lengths in rho (wormholes); radians. Both backends integrate at the
same tight tolerance (dop853 / torchdiffeq dopri8, rtol 1e-10, atol 1e-12, beams on), passed
through the renderers' ``trace_settings`` hook; the camera, the sky filter and the disk shading
are the same jax code on both, so every difference is the integrators'. The lensing-map
channels ``steps`` and ``constraint`` are the integrators' own diagnostics and legitimately
differ; every other channel and R, G, B must agree per pixel.

Tolerance: 1e-6 relative per pixel (the issue's figure). Measured agreement is ~1e-11 (both
sit ~1e-11 from the exact flow); a grid-sky edge turns an angle error into a radiance error
with gain ~1 / line width ~ 1e2 per rad, still 1e-8. The absolute floor is 1e-9 of the
channel's largest value (pixels whose radiance is 0 on both, a horizon, a dark sky) and
1e-9 rad for angles that pass through 0. No pixel centre of these frames lies within 1e-6 of
a critical curve or the disk's edge (checked: statuses agree exactly), so none flips.

Independent numbers: the other backend's image; for the gradient, a central finite
difference of the rendered image.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("torchdiffeq")
# one intra-op thread: small batches gain nothing from more, and on shared cores torch's
# OpenMP threads wait on each other (benchmarks/bench_backends.py: 10x slower with 2)
torch_module = __import__("torch")
torch_module.set_num_threads(1)

from geodesic.ode import IntegratorSettings  # noqa: E402
from geodesic.ode._status import Status  # noqa: E402
from geodesic.rays._backend import to_numpy, trace  # noqa: E402
from geodesic.rays._stops import DiskStop, Stops  # noqa: E402
from geodesic.rays._trace import RENDER_TRACE_SETTINGS, TraceSettings  # noqa: E402
from geodesic.rendering._render_spacetime import _camera_beams, render_spacetime  # noqa: E402
from geodesic.rendering._render_wormhole import render_wormhole  # noqa: E402
from scenes._loader import load  # noqa: E402

TIGHT = TraceSettings(
    integrator=IntegratorSettings(method="dop853", rtol=1e-10, atol=1e-12), beams=True
)
GRID = {"type": "grid", "spacing": "7 deg"}
#: channels that are the same picture on both backends (steps, constraint: diagnostics)
IMAGE_CHANNELS = (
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
    "hit.r",
    "hit.phi",
)
ANGLES = ("sky.theta", "sky.phi", "hit.phi")


def _schwarzschild_disk(width=12, height=8):
    # a semi-transparent disk: the transmitted part restarts from the plane (up to 4 times)
    return {
        "spacetime": {"type": "schwarzschild"},
        "camera": {
            "type": "pinhole",
            "position": [30.0, "80 deg", "0 deg"],
            "frame": "static",
            "fov": "40 deg",
            "width": width,
            "height": height,
        },
        "sky": GRID,
        "disk": {
            "type": "blackbody",
            "temperature": "4500 K",
            "inner_radius": "isco",
            "outer_radius": 15.0,
            "opacity": 0.5,
        },
        "render": {"spp": 1, "beams": True},
    }


def _gargantua(width=12, height=8):
    # gargantua.toml's hole, disk and ZAMO camera, closer in (r = 30) and a grid sky
    return {
        "spacetime": {"type": "kerr", "spin": 0.6},
        "camera": {
            "type": "pinhole",
            "position": [30.0, "86.57 deg", "0 deg"],
            "frame": "zamo",
            "fov": "40 deg",
            "width": width,
            "height": height,
        },
        "sky": GRID,
        "disk": {
            "type": "blackbody",
            "temperature": "4500 K",
            "inner_radius": "isco",
            "outer_radius": 12.0,
            "opacity": 1.0,
        },
        "render": {"spp": 1, "beams": True},
    }


def _ellis(width=8, height=6):
    # ellis_wormhole.toml's camera; both skies grids; the 3-D path on both backends
    return {
        "spacetime": {"type": "ellis_wormhole", "throat_radius": 1.0},
        "camera": {
            "type": "pinhole",
            "position": [6.25, "90 deg", "0 deg"],
            "fov": "60 deg",
            "width": width,
            "height": height,
        },
        "sky": {"upper": GRID, "lower": {"type": "grid", "spacing": "5 deg"}},
        "render": {"spp": 1, "beams": True, "wormhole_fast_path": False},
    }


def _render(tree, backend, renderer):
    tree = dict(tree, render=dict(tree["render"], backend=backend))
    image = renderer(load(tree), trace_settings=TIGHT)
    assert image.metadata["backend"] == backend
    return {name: np.asarray(values) for name, values in image.channels.items()}


def _assert_same_image(tree, renderer):
    jax_image, torch_image = _render(tree, "jax", renderer), _render(tree, "torch", renderer)
    np.testing.assert_array_equal(torch_image["status"], jax_image["status"])
    for name in IMAGE_CHANNELS:
        expected, actual = jax_image[name], torch_image[name]
        if name == "beam.angle":  # mod pi: compare the difference wrapped into (-pi/2, pi/2]
            actual = expected + (actual - expected + np.pi / 2) % np.pi - np.pi / 2
        floor = 1e-9 if name in ANGLES else 1e-9 * float(np.max(np.abs(expected)))
        np.testing.assert_allclose(actual, expected, rtol=1e-6, atol=floor, err_msg=name)
    return jax_image


def test_ellis_wormhole_image_parity():
    image = _assert_same_image(_ellis(), render_wormhole)
    # the frame shows both universes (the disc through the throat and the camera's sky)
    assert {int(Status.SKY), int(Status.FAR_SKY)} <= set(np.unique(image["status"]).astype(int))


@pytest.mark.slow
def test_schwarzschild_semitransparent_disk_image_parity():
    image = _assert_same_image(_schwarzschild_disk(), render_spacetime)
    assert {int(Status.SKY), int(Status.HORIZON), int(Status.DISK)} <= set(
        np.unique(image["status"]).astype(int)
    )


@pytest.mark.slow
def test_gargantua_like_kerr_image_parity():
    image = _assert_same_image(_gargantua(), render_spacetime)
    assert {int(Status.SKY), int(Status.HORIZON), int(Status.DISK)} <= set(
        np.unique(image["status"]).astype(int)
    )


# --------------------------------------------------------- d(image) / d(disk temperature)
def _page_thorne_scene(peak_temperature, backend):
    return load(
        {
            "spacetime": {"type": "schwarzschild"},
            "camera": {
                "type": "pinhole",
                "position": [30.0, "80 deg", "0 deg"],
                "frame": "static",
                "fov": "30 deg",
                "width": 6,
                "height": 4,
            },
            "sky": {"type": "constant", "radiance": [0.0, 0.0, 0.0]},
            "disk": {
                "type": "page_thorne",
                "peak_temperature": peak_temperature,
                "inner_radius": "isco",
                "outer_radius": 20.0,
                "opacity": 1.0,
                "doppler_color": True,
                "beaming": True,
            },
            "render": {"spp": 1, "beams": True, "backend": backend},
        }
    )


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["jax", "torch"])
def test_disk_pixel_gradient_wrt_temperature(backend):
    # the temperature moves no ray: d(pixel)/dT is the derivative of the shading at the hits
    # the backend traced (colour temperature g T(r) with each hit's own shift g), by jax
    # autodiff; the reference is a central difference of two whole renders on that backend
    t_peak, h = 6000.0, 1e-3
    scene = _page_thorne_scene(t_peak, backend)
    width, height = int(scene.camera.width), int(scene.camera.height)
    xy = np.stack(np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5), -1)
    beams, camera_energy = _camera_beams(scene.camera, jnp.asarray(xy.reshape(-1, 2)), 1.0)
    stops = Stops(
        r_escape=scene.settings.escape_radius,
        disk=DiskStop(float(scene.disk.inner_edge()), float(scene.disk.outer_radius)),
    )
    hits = to_numpy(trace(scene.spacetime, beams, stops, RENDER_TRACE_SETTINGS, backend=backend))
    disk = hits.status == int(Status.DISK)
    assert disk.sum() >= 4

    def red(temperature):
        shaded = dataclasses.replace(scene.disk, peak_temperature=temperature)
        rgb, _, _ = shaded.shade(
            jnp.asarray(hits.x_up[disk]),
            jnp.asarray(hits.p_down[disk]),
            jnp.asarray(np.asarray(camera_energy)[disk]),
        )
        return rgb[:, 0]

    derivative = np.asarray(jax.jvp(red, (jnp.float64(t_peak),), (jnp.float64(1.0),))[1])
    up, down = (
        render_spacetime(_page_thorne_scene(t_peak + d, backend)).channels["R"] for d in (h, -h)
    )
    finite_difference = ((np.asarray(up) - np.asarray(down)) / (2 * h)).reshape(-1)[disk]
    # the colour is linear in log T between table nodes (h = 1e-3 K stays inside one), so
    # the difference is exact up to rounding: 1e-16 R / (2 h / T) ~ 1e-9 relative; 1e-6
    np.testing.assert_allclose(derivative, finite_difference, rtol=1e-6, atol=1e-12)
    assert np.all(np.abs(derivative) > 0)


# ------------------------------------------------------------------------------ the CLI
def test_cli_without_torch_exits_2_naming_pip(tmp_path, capsys, monkeypatch):
    from scenes.cli import main

    # an import of a module set to None in sys.modules raises ImportError: torch "missing"
    monkeypatch.setitem(__import__("sys").modules, "torch", None)
    monkeypatch.setitem(__import__("sys").modules, "torchdiffeq", None)
    out = tmp_path / "hole.exr"
    code = main(
        [
            "render",
            "schwarzschild_disk",
            "--backend",
            "torch",
            "--width",
            "4",
            "--height",
            "2",
            "-o",
            str(out),
            "-q",
        ]
    )
    assert code == 2
    assert "pip install torch" in capsys.readouterr().err
    assert not out.exists()


def test_cli_renders_with_torch(tmp_path):
    # a 4 x 2 frame of the Luminet preset traced on torch (~11 s)
    from geodesic.rendering._film import read_exr
    from scenes.cli import main

    out = tmp_path / "hole.exr"
    code = main(
        [
            "render",
            "schwarzschild_disk",
            "--backend",
            "torch",
            "--width",
            "4",
            "--height",
            "2",
            "-o",
            str(out),
            "-q",
            "--no-preview",
        ]
    )
    assert code == 0
    channels, header = read_exr(out)
    assert header["backend"] == "torch"
    assert np.all(np.isfinite(channels["R"]))
