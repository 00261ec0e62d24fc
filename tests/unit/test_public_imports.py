"""Packages meet only at their public faces.

``metrics``, ``geodesic``, ``scenes`` and ``validation`` (and the scripts in ``benchmarks/``,
``docs/`` and ``scripts/``) import one another's public names only: no module path with a
``_private`` part and no ``_private`` name, when the import crosses from one package to another.
Inside a package anything goes (``geodesic.rendering`` may use ``geodesic.rays._trace``). Tests are
exempt: a unit test reaches the internals it tests.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("metrics", "geodesic", "scenes", "validation")
SCANNED = PACKAGES + ("benchmarks", "docs", "scripts")


def _private_imports(path: Path, root: Path = ROOT) -> list[str]:
    own = path.relative_to(root).parts[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            modules = [(node.module, [alias.name for alias in node.names])]
        elif isinstance(node, ast.Import):
            modules = [(alias.name, []) for alias in node.names]
        else:
            continue
        for module, names in modules:
            parts = module.split(".")
            if parts[0] not in PACKAGES or parts[0] == own:
                continue
            private = [p for p in parts[1:] if p.startswith("_")]
            private += [n for n in names if n.startswith("_")]
            if private:
                found.append(
                    f"{path.relative_to(root)}:{node.lineno}: {module} ({', '.join(private)})"
                )
    return found


def test_no_private_import_crosses_a_package_boundary():
    files = [p for top in SCANNED if (ROOT / top).is_dir() for p in (ROOT / top).rglob("*.py")]
    assert len(files) > 100  # the scan sees the tree (a wrong ROOT would pass vacuously)
    found = [hit for path in sorted(files) for hit in _private_imports(path)]
    assert not found, "private imports across packages:\n" + "\n".join(found)


def test_the_checker_sees_a_private_import(tmp_path):
    # the rule itself: a scenes module reaching into geodesic's internals is caught, its own
    # internals and public names are not
    (tmp_path / "scenes").mkdir()
    module = tmp_path / "scenes" / "m.py"
    module.write_text(
        "from geodesic.rays._trace import trace\nfrom scenes._units import x\n"
        "from geodesic import Beams\nimport geodesic.rendering._base as b\n"
        "from metrics import _kerr\n"
    )
    hits = _private_imports(module, root=tmp_path)
    assert [h.split(": ", 1)[1] for h in hits] == [
        "geodesic.rays._trace (_trace)",
        "geodesic.rendering._base (_base)",
        "metrics (_kerr)",
    ]
