"""The packaged ``beamtracer validate`` works from a wheel installed in a fresh venv.

The wheel is built (without build isolation, no network) from a copy of the tracked and
untracked-but-not-ignored files, so the repository gets no ``build/`` or ``*.egg-info``. It is
installed with ``--no-deps --no-index`` into a new venv, which reaches the dependencies (jax,
numpy, scipy, OpenEXR ...) through a ``.pth`` file listing this interpreter's site-packages;
lines of a ``.pth`` are not site directories, so this venv's own ``.pth`` files (the editable
install's, pointing at the source tree) are not read there. Every command runs with its working
directory outside the repository, and the test checks that beamtracer is imported from the
fresh venv, not from the source tree. About 15 s on 2 cores.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHEAP_CHECK = "dngr_fig12_speeds"  # about 2.5 s with --quick; the others take 10 s and more


def _run(command, *, cwd, env=None, timeout=300):
    done = subprocess.run(
        [str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, f"{command}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def _source_files():
    """Paths (relative to ROOT) of the files a checkout would ship: tracked or untracked but
    not ignored, and present in the work tree."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout to list the source files")
    listed = _run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=ROOT)
    return sorted({p for p in listed.split("\0") if p and (ROOT / p).is_file()})


def _build_litter():
    return {p.name for p in ROOT.iterdir() if p.name == "build" or p.name.endswith(".egg-info")}


@pytest.fixture
def fresh_venv(tmp_path):
    """(bin folder of a fresh venv with the wheel installed, its environment, a work folder)."""
    setuptools = pytest.importorskip("setuptools")
    major, minor = (int(v) for v in setuptools.__version__.split(".")[:2])
    if (major, minor) < (70, 1):  # bdist_wheel moved into setuptools in 70.1
        pytest.importorskip("wheel")
    tmp, litter_before = tmp_path, _build_litter()

    source = tmp / "source"
    for relative in _source_files():
        target = source / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / relative, target)
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--disable-pip-version-check",
            "-q",
            "-w",
            tmp / "dist",
            source,
        ],
        cwd=tmp,
    )
    (wheel,) = (tmp / "dist").glob("beamtracer-*.whl")
    assert _build_litter() == litter_before  # the repository stays clean

    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp)
    python = venv / ("Scripts" if os.name == "nt" else "bin") / "python"
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            python,
            "install",
            "--no-deps",
            "--no-index",
            "--disable-pip-version-check",
            "-q",
            wheel,
        ],
        cwd=tmp,
    )
    purelib = Path(
        _run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp
        ).strip()
    )
    ours = sysconfig.get_paths()
    deps = dict.fromkeys([ours["purelib"], ours["platlib"]])  # ordered, without repeats
    (purelib / "_beamtracer_test_dependencies.pth").write_text("\n".join(deps) + "\n")

    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP") and not k.startswith("JAX_")
    }
    env.update(BEAMTRACER_CACHE_DIR="off", JAX_PLATFORMS="cpu", PYTHONNOUSERSITE="1")
    work = tmp / "work"
    work.mkdir()
    return python.parent, env, work


def test_wheel_in_a_fresh_venv_ships_the_checks_and_validates(fresh_venv):
    """One test (one wheel build, also under xdist): the wheel's modules, every check and its
    data; then the installed ``beamtracer validate --list`` and the cheapest quick check."""
    bin_dir, env, work = fresh_venv
    probe = (
        "import importlib, json, sys\n"
        "import scenes, geodesic, metrics, validation\n"
        "import validation._common as common\n"
        "modules = [importlib.import_module('validation.' + n) for n in common.check_names()]\n"
        "spectral = importlib.import_module('validation.flat_cornell_spectral')\n"
        "print(json.dumps({'files': [m.__file__ for m in (scenes, geodesic, metrics, validation,"
        " *modules)], 'checks': common.check_names(), 'prefix': sys.prefix,"
        " 'rows': len(common.reference_table('synge_shadow')),"
        " 'npz': spectral.REFERENCE.is_file(), 'float64': metrics.float64_enabled()}))\n"
    )
    seen = json.loads(_run([bin_dir / "python", "-c", probe], cwd=work, env=env))
    prefix = Path(seen["prefix"]).resolve()
    for file in seen["files"]:  # the wheel's copies, not the source tree's
        assert Path(file).resolve().is_relative_to(prefix), file
        assert not Path(file).resolve().is_relative_to(ROOT), file
    spec = importlib.util.spec_from_file_location(
        "_source_validation_common", ROOT / "validation" / "_common.py"
    )
    source_common = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(source_common)
    assert seen["checks"] == source_common.check_names()  # every check is in the wheel
    assert seen["rows"] > 0 and seen["npz"]  # their data files too
    assert seen["float64"]  # import geodesic turned it on

    beamtracer = bin_dir / ("beamtracer.exe" if os.name == "nt" else "beamtracer")
    listed = _run([beamtracer, "validate", "--list"], cwd=work, env=env).split()
    assert CHEAP_CHECK in listed and "synge_shadow" in listed
    printed = _run(
        [beamtracer, "validate", CHEAP_CHECK, "--quick", "--out", "out"], cwd=work, env=env
    )
    assert "1 passed, 0 failed" in printed
    report = json.loads((work / "out" / "report.json").read_text())
    assert [(c["name"], c["status"]) for c in report["checks"]] == [(CHEAP_CHECK, "PASS")]
