"""The command line as a user runs it: exit codes, messages, files written or not."""

import subprocess
import sys

import numpy as np
import pytest

from geodesic.rendering._film import read_exr
from scenes.cli import main


def _cli(*args):
    """Run the CLI in a subprocess (exit codes and stderr exactly as a user sees them)."""
    done = subprocess.run(
        [sys.executable, "-m", "scenes.cli", *args], capture_output=True, text=True, timeout=600
    )
    return done.returncode, done.stderr


BROKEN = {
    "bad_toml": ("[camera\ntype = 'pinhole'\n", "bad_toml.toml:1"),
    "unknown_type": ("[camera]\ntype = 'fisheye'\n", "camera.type"),
    "unknown_key": ("[camera]\ntype = 'pinhole'\nfocal = 3\n", "camera.focal"),
    "wrong_type": ("[camera]\ntype = 'pinhole'\nfov = 'wide'\n", "camera.fov"),
    "out_of_range": ("[camera]\ntype = 'pinhole'\n[render]\nspp = 0\n", "render.spp"),
    "missing_texture": (
        "[camera]\ntype = 'pinhole'\n[sky]\ntype = 'image'\npath = 'no_such_sky.exr'\n",
        "sky.path",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_bad_input_exits_2_names_the_key_and_writes_nothing(tmp_path, case, capsys):
    text, expected = BROKEN[case]
    scene = tmp_path / f"{case}.toml"
    scene.write_text(text)
    out = tmp_path / "out.exr"
    code = main(["render", str(scene), "-o", str(out), "--quiet"])
    stderr = capsys.readouterr().err
    assert code == 2
    assert expected in stderr, stderr
    assert not out.exists() and not out.with_suffix(".png").exists()
    assert list(tmp_path.iterdir()) == [scene]


def test_bad_override_and_bad_output_path_exit_2(tmp_path, capsys):
    out = tmp_path / "x.exr"
    assert main(["render", "furnace", "-o", str(out), "--set", "camera.fov=500", "-q"]) == 2
    assert "camera.fov" in capsys.readouterr().err
    assert main(["render", "furnace", "-o", str(tmp_path / "x.jpg"), "-q"]) == 2
    assert main(["render", "furnace", "-o", str(tmp_path / "no" / "x.exr"), "-q"]) == 2
    assert list(tmp_path.iterdir()) == []


def test_render_writes_exr_with_channels_and_header_and_a_preview(tmp_path):
    out = tmp_path / "furnace.exr"
    code, stderr = _cli(
        "render",
        "furnace",
        "-o",
        str(out),
        "--width",
        "8",
        "--height",
        "6",
        "--spp",
        "4",
        "--bounces",
        "--seed",
        "5",
    )
    assert code == 0, stderr
    assert "sample/s" in stderr  # the progress bar reports samples per second
    channels, header = read_exr(out)
    assert {"R", "G", "B", "bounce.0.R", "bounce.1.G"} <= set(channels)
    assert channels["R"].shape == (6, 8) and channels["R"].dtype == np.float32
    assert header["spp"] == 4 and header["seed"] == 5 and "version" in header
    assert 'type = "sphere"' in header["scene"]  # the resolved scene travels with the image
    assert out.with_suffix(".png").exists()
    # the furnace: every pixel 1 within noise (closed form Le / (1 - Kd))
    assert abs(float(channels["G"].mean()) - 1.0) < 0.1


def test_presets_lists_each_with_a_line(capsys):
    assert main(["presets"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = {line.split()[0] for line in lines}
    assert {"cornell_box", "furnace", "materials"} <= names
    assert all(len(line.split(None, 1)) == 2 for line in lines)


def test_usage_error_exits_2():
    code, stderr = _cli("render")
    assert code == 2 and "usage" in stderr
