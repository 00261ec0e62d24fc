"""``beamtracer validate``: the quick subset of the validation scripts through the CLI, the
per-check JSON and the report, exit codes, and a script run alone.

The checks themselves compare against published and closed-form numbers (validation/data/*.csv
and the scripts' docstrings); here we check the plumbing and that the cheap quick checks pass.
The full set is ``beamtracer validate`` (or ``make validate``), minutes to tens of minutes.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from scenes.cli import main

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["dngr_fig12_speeds", "ellis_deflection", "synge_shadow"]  # seconds each


def _common():
    spec = importlib.util.spec_from_file_location(
        "_validation_common_under_test", ROOT / "validation" / "_common.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_quick_subset_passes_and_writes_report(tmp_path, capsys):
    code = main(["validate", *QUICK, "--quick", "--out", str(tmp_path)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    report = json.loads((tmp_path / "report.json").read_text())
    assert [c["name"] for c in report["checks"]] == QUICK
    # named checks: not the complete set (the docs page only takes complete full runs); the
    # run's wall time is recorded; the per-check arrays stay in <name>.json
    assert report["complete"] is False and report["quick"] is True and report["seconds"] > 0
    assert all("data" not in c for c in report["checks"])
    for check in report["checks"]:
        assert check["status"] == "PASS" and check["quick"]
        assert (tmp_path / f"{check['name']}.json").is_file()
        for row in check["rows"]:
            # every row carries the compared numbers, its tolerance and where the number is from
            assert row["status"] == "PASS" and row["source"]
            assert row["error"] <= row["tolerance"] * (
                abs(row["reference"]) if row["relative"] else 1.0
            )
    # the printed table names the quantity, both values, the tolerance and the verdict
    assert "static speed relative to the geodesic camera" in printed
    assert "-0.813" in printed and "PASS" in printed and "3 passed, 0 failed" in printed


def test_list_and_unknown_names(capsys):
    assert main(["validate", "--list"]) == 0
    names = capsys.readouterr().out.split()
    for required in (
        "bardeen_shadow",
        "synge_shadow",
        "darwin_deflection",
        "dngr_fig5_caustic",
        "dngr_fig12_speeds",
        "dngr_fig15_doppler",
        "luminet_disk",
        "photon_ring",
        "wormhole_rings",
        "ellis_deflection",
        "flat_cornell",
    ):
        assert required in names
    assert main(["validate", "no_such_check"]) == 2
    assert "unknown check" in capsys.readouterr().err


def test_a_failing_or_raising_check_makes_exit_code_1(tmp_path, monkeypatch, capsys):
    common = _common()
    bad = common.row("a number", 1.0, 1.5, 0.1)  # off by 0.5 > 0.1: FAIL
    good = common.row("another", 2.0, 2.05, 0.1)
    assert bad["status"] == "FAIL" and good["status"] == "PASS"
    assert common.row("relative", 100.0, 100.5, 1e-2, relative=True)["status"] == "PASS"
    assert common.row("non-finite", 1.0, float("nan"), 1.0)["status"] == "FAIL"

    class Fake:
        def __init__(self, rows=None, raises=False):
            self.rows, self.raises = rows, raises

        def run(self, quick, out):
            if self.raises:
                raise RuntimeError("boom")
            return common.summary("fake", "fake", self.rows, quick=quick, seconds=0.0)

    checks = {
        "fails": Fake([good, bad]),
        "raises": Fake(raises=True),
        "skips": Fake([common.skip_row("x", "no mitsuba")]),
        "passes": Fake([good]),
    }
    monkeypatch.setattr(common, "load_check", lambda name: checks[name])
    assert common.run_checks(["passes", "skips"], quick=True, out=tmp_path) == 0
    assert common.run_checks(["passes", "fails"], quick=True, out=tmp_path) == 1
    assert common.run_checks(["raises"], quick=True, out=tmp_path) == 1
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["checks"][0]["status"] == "FAIL"
    assert "boom" in report["checks"][0]["notes"][0]
    capsys.readouterr()


def test_multisect_finds_a_step_and_flags_brackets_without_one():
    common = _common()
    # a step at 0.3 (and at 2.0 for the second bracket's parameter); the third bracket has none
    steps = [0.3, 2.0, 5.0]

    def predicate(values, which):
        return values > [steps[i] for i in which]

    found = common.multisect(predicate, [0.0, 1.0, 0.0], [1.0, 3.0, 1.0], tol=1e-9)
    assert abs(found[0] - 0.3) < 1e-9 and abs(found[1] - 2.0) < 1e-9
    assert found[2] != found[2]  # NaN: no crossing inside [0, 1]


@pytest.mark.parametrize("name", ["dngr_fig12_speeds"])
def test_script_runs_alone(tmp_path, name):
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "validation" / f"{name}.py"),
            "--quick",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert json.loads((tmp_path / f"{name}.json").read_text())["status"] == "PASS"
