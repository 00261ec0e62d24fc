"""``beamtracer validate`` says exactly what it needs: without scipy (the ``validate`` extra)
it exits 2 with the pip line and runs nothing; ``--list`` needs no scipy; the checks are
modules of the installed package ``validation``."""

from __future__ import annotations

import sys

from scenes.cli import EXIT_BAD_INPUT, main


def test_validate_without_scipy_exits_2_with_the_pip_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "scipy", None)  # now `import scipy` raises ImportError
    out = tmp_path / "out"
    assert main(["validate", "dngr_fig12_speeds", "--quick", "--out", str(out)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "needs scipy" in err and "pip install 'beamtracer[validate]'" in err
    assert not out.exists()  # no check ran, no report written
    assert main(["validate", "--list"]) == 0  # listing imports no check
    assert "dngr_fig12_speeds" in capsys.readouterr().out.split()


def test_validate_without_the_validation_package_exits_2(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "validation._common", None)
    assert main(["validate", "--list"]) == EXIT_BAD_INPUT
    assert "cannot import the checks" in capsys.readouterr().err


def test_checks_are_modules_of_the_validation_package():
    import validation._common as common

    module = common.load_check("dngr_fig12_speeds")
    assert module.__name__ == "validation.dngr_fig12_speeds" and callable(module.run)
    assert module._common is common  # one shared _common, not a second copy by file path
    assert common.reference_table("synge_shadow")  # data files found beside the package
