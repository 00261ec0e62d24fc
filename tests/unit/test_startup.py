"""The command line starts without the engine where it does not need it.

``beamtracer --help`` and ``beamtracer presets`` must answer at once: they import neither jax
nor the engine (``geodesic``), whose import alone takes most of a second (a fresh process is
the only honest test of what a command imports). ``scenes``' names still load on first use.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

_PROBE = """
import sys
from scenes.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
heavy = sorted(m for m in ("jax", "geodesic", "metrics", "torch") if m in sys.modules)
print("HEAVY", heavy)
"""


@pytest.mark.parametrize("argv", [["--help"], ["presets"], ["render", "--help"]])
def test_help_and_presets_import_no_engine(argv):
    run = subprocess.run(
        [sys.executable, "-c", _PROBE.format(argv=argv)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert "HEAVY []" in run.stdout, run.stdout[-500:]


def test_scenes_names_and_subpackages_load_on_first_use():
    run = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, scenes\n"
            "assert 'jax' not in sys.modules\n"
            "assert scenes.load.__module__ == 'scenes._loader'\n"
            "import metrics\n"
            "assert metrics.float64_enabled()  # loading scenes.load imported geodesic\n"
            "assert scenes.cameras.KerrCamera.__name__ == 'KerrCamera'\n"
            "assert 'load' in dir(scenes)\n"
            "try:\n    scenes.no_such_name\nexcept AttributeError:\n    print('OK')\n",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "OK"
