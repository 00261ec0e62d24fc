"""The documentation: every ```python block in docs/ runs, every TOML snippet of the generated
scene reference parses and builds its plugin through the loader, the validation page is
generated from the committed report, and the site builds without warnings (``mkdocs build
--strict``) when mkdocs is installed (``pip install -e '.[docs]'``)."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
FENCE = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)


def _python_blocks():
    blocks = []
    for page in sorted(DOCS.rglob("*.md")):
        for k, match in enumerate(FENCE.finditer(page.read_text())):
            blocks.append(pytest.param(match.group(1), id=f"{page.relative_to(DOCS)}#{k}"))
    return blocks


def test_docs_have_python_examples():
    assert len(_python_blocks()) >= 2


#: ``print(...)  # VALUE: words`` or ``print(...)  # VALUE``: the page promises VALUE is printed
PROMISE = re.compile(r"^print\(.*\)\s+#\s*([^:#]+?)\s*(?::|$)", re.MULTILINE)


@pytest.mark.parametrize("code", _python_blocks())
def test_python_block_runs(code, capsys):
    """The block runs, and what its comments say a print shows is printed."""
    exec(compile(code, "<docs>", "exec"), {"__name__": "__docs__"})  # noqa: S102
    printed = capsys.readouterr().out
    for promised in PROMISE.findall(code):
        assert promised in printed, (promised, printed)


def test_print_promises_are_read():
    assert PROMISE.findall("print(x)             # [2, 0]: horizon, then sky\nprint(y)\n") == [
        "[2, 0]"
    ]


def _hooks():
    spec = importlib.util.spec_from_file_location(
        "_docs_hooks_under_test", DOCS / "hooks" / "generated.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _reference_snippets():
    """(kind, name, TOML text) of every ```toml block of the generated scene reference, from
    the ``### `kind.name` `` heading above it."""
    markdown = _hooks().scene_reference(ROOT)
    found, heading = [], None
    for match in re.finditer(
        r"^### `(\w+)\.(\w+)`$|^```toml\n(.*?)^```", markdown, re.DOTALL | re.MULTILINE
    ):
        if match.group(1):
            heading = (match.group(1), match.group(2))
        else:
            found.append((*heading, match.group(3)))
    return found


def test_every_scene_reference_snippet_builds_its_plugin(tmp_path):
    """Each snippet is valid TOML, names the type its heading documents (or an alias), and
    the loader's plugin builder (unit conversion, range checks, unknown keys) accepts it. Files a snippet
    names (the image sky's texture) are made as 2 x 4 EXRs in a scratch folder."""
    import scenes
    from geodesic import write_exr
    from scenes._build import build_plugin
    from scenes._context import _Context
    from scenes._registry import KINDS, lookup, names
    from scenes._schema import SHAPE_ENTRY_KEYS

    scenes.load_plugins()
    # names starting with "_" are test-only plugins that tests/unit/test_loader.py registers
    # at import (pytest imports every test module before running any)
    snippets = [s for s in _reference_snippets() if not s[1].startswith("_")]
    documented = {(kind, name) for kind, name, _ in snippets}
    assert documented == {
        (kind, name) for kind in KINDS for name in names(kind) if not name.startswith("_")
    }
    ctx = _Context(file=None, base_dir=tmp_path, lines={}, origins={})
    for kind, name, text in snippets:
        try:
            tree = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise AssertionError(f"{kind}.{name}: snippet is not TOML ({error}):\n{text}")
        if kind in ("shape", "emitter"):
            (table,) = tree["shapes"]
        elif kind == "bsdf":
            (table,) = tree["bsdfs"].values()
        else:
            table = tree[kind]
        if kind == "emitter":
            table = table["emitter"]
        # the snippet's type is the documented one (or an alias of the same class: cube/box)
        assert lookup(kind, table["type"]) is lookup(kind, name), (kind, name, text)
        if isinstance(table.get("path"), str):
            write_exr(tmp_path / table["path"], {c: np.full((2, 4), 0.5) for c in "RGB"})
        extra = SHAPE_ENTRY_KEYS if kind == "shape" else ()
        instance, _ = build_plugin(kind, table, (kind,), ctx, extra_keys=extra)
        assert instance is not None


def test_validation_page_is_generated_from_the_committed_full_run():
    """docs/validation-report.json is a complete, full (not quick) run that passed, and the
    page generated from it lists every check with its rows and the run's wall time."""
    committed = json.loads((DOCS / "validation-report.json").read_text())
    assert committed["complete"] and not committed["quick"]
    common_spec = importlib.util.spec_from_file_location(
        "_validation_common_for_docs", ROOT / "validation" / "_common.py"
    )
    common = importlib.util.module_from_spec(common_spec)
    common_spec.loader.exec_module(common)
    assert [c["name"] for c in committed["checks"]] == common.check_names()
    assert all(c["status"] in ("PASS", "SKIP") for c in committed["checks"])
    page = _hooks().validation_report(ROOT, path=DOCS / "validation-report.json")
    for check in committed["checks"]:
        assert f"## {check['name']}" in page
        for row in check["rows"]:
            assert row["quantity"].replace("|", "\\|") in page
    assert _hooks()._duration(committed["seconds"]) in page


def test_mkdocs_build_strict(tmp_path):
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]'); docs build not checked")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    # links mkdocs only reports at INFO level (strict does not fail on them)
    assert (
        "no such anchor" not in done.stderr and "not found among documentation" not in done.stderr
    ), done.stderr
    page = (tmp_path / "site" / "scene-reference" / "index.html").read_text()
    # the reference is generated from the registry: every kind and a few known types appear
    for text in (
        "spacetime.kerr",
        "camera.pinhole",
        "camera.thin_lens",
        "disk.page_thorne",
        "bsdf.lambertian",
    ):
        assert text in page
    assert "cornell_box" in (tmp_path / "site" / "gallery" / "index.html").read_text()
