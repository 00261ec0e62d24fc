"""Film output: EXR round trips and atomic writes; the tone curve, sRGB and the PNG preview."""

from __future__ import annotations

import os

import numpy as np
import OpenEXR
import pytest
from PIL import Image

from geodesic.rendering import _film
from geodesic.rendering._film import read_exr, write_exr
from geodesic.rendering._preview import (
    aces_filmic,
    linear_to_srgb,
    srgb_to_linear,
    tonemap,
    write_png,
)


def _channels(height=3, width=5, seed=0):
    rng = np.random.default_rng(seed)
    rgb = rng.lognormal(0.0, 3.0, size=(3, height, width)).astype(np.float32)
    special = np.array([0.0, -0.0, 1e-42, 3.4e38, -2.5, 9.0], dtype=np.float32)  # denormal, max
    theta = rng.uniform(0, np.pi, (height, width)).astype(np.float32)
    theta.flat[: special.size] = special
    return {
        "R": rgb[0],
        "G": rgb[1],
        "B": rgb[2],
        "status": rng.integers(0, 10, (height, width)).astype(np.float32),
        "bounce.0": rgb[1] * 0.5,
        "sky.theta": theta,
    }


def test_exr_round_trip_is_bit_exact_and_keeps_exactly_the_channels(tmp_path):
    path = tmp_path / "image.exr"
    channels = _channels()
    write_exr(path, channels, {"spp": 16})
    back, _ = read_exr(path)
    # exactly the channels asked for: no extras (no alpha, no merged "RGB"), none missing
    assert sorted(back) == sorted(channels)
    for name, values in channels.items():
        assert back[name].dtype == np.float32 and back[name].shape == values.shape
        # bit-exact: lossless ZIP of FLOAT channels; compare the bit patterns (-0.0 included)
        np.testing.assert_array_equal(back[name].view(np.uint32), values.view(np.uint32))


def test_exr_float64_input_is_stored_as_its_float32_rounding(tmp_path):
    values = np.linspace(0.0, 1.0, 12).reshape(3, 4) + 1e-12
    write_exr(tmp_path / "a.exr", {"Y": values})
    back, _ = read_exr(tmp_path / "a.exr")
    np.testing.assert_array_equal(back["Y"], values.astype(np.float32))


def test_exr_header_round_trip(tmp_path):
    scene = 'title = "Gargantua, α = 0.999"\n[camera]\nfov = "60 deg"\n'
    header = {
        "scene": scene,
        "seed": 7,
        "spp": 64,
        "render_seconds": 12.5,
        "time_fraction": 0.1,
        "version": "0.1.0",
        "big_seed": 2**40,
        "complete": True,
        "np_int": np.int64(-3),
    }
    write_exr(tmp_path / "h.exr", {"R": np.zeros((2, 2))}, header)
    _, back = read_exr(tmp_path / "h.exr")
    assert set(back) == set(header)  # structural attributes are not reported
    assert back["scene"] == scene and back["version"] == "0.1.0"
    assert back["seed"] == 7 and back["spp"] == 64 and back["np_int"] == -3
    assert back["complete"] == 1
    assert back["render_seconds"] == 12.5  # exactly representable in float32
    # EXR float attributes are 32-bit: 0.1 comes back as its float32 rounding, exactly
    assert back["time_fraction"] == float(np.float32(0.1))
    # an int beyond the EXR 32-bit int attribute is kept exactly, as its decimal string
    assert back["big_seed"] == str(2**40)
    raw = OpenEXR.File(str(tmp_path / "h.exr"), header_only=True).header()
    assert raw["beamtracer.version"] == "0.1.0"  # OpenEXR drops a plain "version" attribute
    assert raw["compression"] == OpenEXR.ZIP_COMPRESSION
    # declared linear Rec.709 / D65: the BT.709-6 xy of the primaries and white
    np.testing.assert_allclose(
        np.ravel(raw["chromaticities"]),
        [0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290],
        atol=1e-7,
    )


def test_exr_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="shape"):
        write_exr(tmp_path / "x.exr", {"R": np.zeros((2, 3)), "G": np.zeros((3, 2))})
    with pytest.raises(ValueError, match="no channels"):
        write_exr(tmp_path / "x.exr", {})
    with pytest.raises(TypeError, match="note"):
        write_exr(tmp_path / "x.exr", {"R": np.zeros((2, 2))}, {"note": None})
    with pytest.raises(ValueError, match="both"):
        write_exr(
            tmp_path / "x.exr", {"R": np.zeros((2, 2))}, {"version": "1", "beamtracer.version": "2"}
        )
    assert os.listdir(tmp_path) == []
    with pytest.raises(FileNotFoundError, match="missing.exr"):
        read_exr(tmp_path / "missing.exr")
    (tmp_path / "junk.exr").write_bytes(b"not an exr at all")
    with pytest.raises(ValueError, match="junk.exr"):
        read_exr(tmp_path / "junk.exr")


def _failing_writer(error):
    def write(path, header, channels):
        with open(path, "wb") as file:  # a half-written file, as a crash would leave
            file.write(b"\x76\x2f\x31\x01 partial")
        raise error

    return write


@pytest.mark.parametrize("error", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_exr_failed_write_leaves_nothing_behind(tmp_path, monkeypatch, error):
    monkeypatch.setattr(_film, "_write_exr_file", _failing_writer(error))
    with pytest.raises(type(error)):
        write_exr(tmp_path / "new.exr", _channels())
    assert os.listdir(tmp_path) == []  # neither the target nor a temporary file


def test_exr_failed_write_keeps_the_older_file(tmp_path, monkeypatch):
    path = tmp_path / "render.exr"
    write_exr(path, {"R": np.ones((2, 2))}, {"spp": 1})
    old_bytes = path.read_bytes()
    monkeypatch.setattr(_film, "_write_exr_file", _failing_writer(RuntimeError("crash")))
    with pytest.raises(RuntimeError):
        write_exr(path, _channels(), {"spp": 2})
    assert os.listdir(tmp_path) == ["render.exr"]
    assert path.read_bytes() == old_bytes
    monkeypatch.undo()
    write_exr(path, {"R": np.full((2, 2), 3.0)}, {"spp": 3})  # and a good write replaces it
    channels, header = read_exr(path)
    assert header["spp"] == 3 and channels["R"][0, 0] == 3.0


def test_srgb_transfer_function_closed_form_values():
    # IEC 61966-2-1: exact endpoints; the two branches meet at 0.0031308 -> 0.04045 (the
    # standard's rounded constants leave a 3e-8 gap, hence 1e-7); 0.18 -> 1.055 0.18^(1/2.4)
    # - 0.055 = 0.46135613 (to float rounding, 1e-12)
    assert linear_to_srgb(0.0) == 0.0
    assert abs(linear_to_srgb(1.0) - 1.0) < 1e-15
    below = 12.92 * 0.0031308
    above = 1.055 * 0.0031308 ** (1 / 2.4) - 0.055
    assert abs(linear_to_srgb(0.0031308) - 0.04045) < 1e-6
    assert abs(linear_to_srgb(np.nextafter(0.0031308, 1.0)) - below) < 1e-7
    assert abs(below - above) < 1e-7
    assert abs(linear_to_srgb(0.18) - 0.4613561295) < 1e-9
    x = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(srgb_to_linear(linear_to_srgb(x)), x, atol=1e-12)


def test_filmic_curve_is_monotone_bounded_and_matches_the_narkowicz_fit():
    x = np.concatenate([[0.0], np.logspace(-8, 8, 4001)])
    y = aces_filmic(x)
    assert y[0] == 0.0
    assert np.all(np.diff(y) >= 0.0)
    assert y[-1] <= 1.0 and y[-1] > 0.999
    # closed form at x = 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 2.54 / 3.16
    assert abs(aces_filmic(1.0) - 2.54 / 3.16) < 1e-15
    assert abs(tonemap(np.ones(3))[0] - linear_to_srgb(2.54 / 3.16)) < 1e-15
    display = tonemap(np.array([0.0, 1e3, 1e300, np.inf, np.nan, -1.0]))
    np.testing.assert_array_equal(display, [0.0, 1.0, 1.0, 1.0, 0.0, 0.0])


def test_exposure_one_stop_doubles_the_input():
    rgb = np.random.default_rng(1).lognormal(-1.0, 1.0, (4, 4, 3))
    for curve in ("filmic", "linear"):
        np.testing.assert_allclose(
            tonemap(rgb, exposure_stops=1.0, curve=curve),
            tonemap(2.0 * rgb, curve=curve),
            rtol=1e-14,
        )
    assert abs(tonemap(np.array([0.09]), 1.0, "linear")[0] - 0.4613561295) < 1e-9
    assert tonemap(np.array([2.0]), curve="linear")[0] == 1.0  # "linear" clamps
    with pytest.raises(ValueError, match="tone curve"):
        tonemap(rgb, curve="reinhard")


def test_png_round_trip_through_pillow(tmp_path):
    rgb = np.array([[[0.0, 0.18, 1.0], [0.5, 2.0, 0.0031308]]])  # (1, 2, 3)
    path = tmp_path / "preview.png"
    write_png(path, rgb, curve="linear")
    with Image.open(path) as image:
        assert image.mode == "RGB" and image.size == (2, 1)
        pixels = np.asarray(image)
    # 8-bit sRGB by the closed form: 0.18 -> 0.461356 * 255 = 117.6 -> 118; 0.5 -> 0.735357
    # * 255 = 187.5 -> 188; 2.0 clamps to 255; 0.0031308 -> 0.04045 * 255 = 10.3 -> 10
    np.testing.assert_array_equal(pixels, [[[0, 118, 255], [188, 255, 10]]])
    assert os.listdir(tmp_path) == ["preview.png"]
    with pytest.raises(ValueError, match="H, W, 3"):
        write_png(tmp_path / "bad.png", np.zeros((2, 2)))
