"""docs/architecture.md's folder tree is the tree of the packages.

The page's first fenced block under "## Folder tree" lists every package folder and module
(``name/`` for a folder, ``name.py`` for a module, two spaces of indent per level; text after
the name is a comment). It must name exactly the ``.py`` files and package folders of
``metrics``, ``geodesic``, ``scenes`` and ``validation`` (``__init__.py`` left out): a module
added, moved or removed without the page fails here.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("metrics", "geodesic", "scenes", "validation")


def documented_tree(markdown: str) -> set[str]:
    section = markdown.split("\n## Folder tree", 1)[1]
    block = section.split("```", 2)[1]
    paths, stack = set(), []
    for line in block.splitlines()[1:]:  # [0]: the fence's language tag
        match = re.match(r"^( *)([A-Za-z0-9_.]+/|[A-Za-z0-9_]+\.py)(\s|$)", line)
        if not match:
            continue
        depth = len(match[1]) // 2
        del stack[depth:]
        name = match[2]
        if name == "__init__.py":
            continue
        paths.add("/".join(stack + [name.rstrip("/")]))
        if name.endswith("/"):
            stack.append(name.rstrip("/"))
    return paths


def package_tree(root: Path = ROOT) -> set[str]:
    paths = set()
    for top in PACKAGES:
        paths.add(top)
        for path in (root / top).rglob("*"):
            relative = path.relative_to(root)
            if "__pycache__" in relative.parts:
                continue
            if path.is_dir() and (path / "__init__.py").exists():
                paths.add(relative.as_posix())
            elif path.suffix == ".py" and path.name != "__init__.py":
                paths.add(relative.as_posix())
    return paths


def test_the_documented_folder_tree_is_the_package_tree():
    documented = documented_tree((ROOT / "docs" / "architecture.md").read_text())
    actual = package_tree()
    assert len(actual) > 100
    missing, stale = sorted(actual - documented), sorted(documented - actual)
    assert not missing and not stale, (
        f"docs/architecture.md's folder tree: missing {missing}; not in the code {stale}"
    )


def test_the_tree_reader_nests_by_indent():
    text = (
        "x\n## Folder tree\n\n```text\ngeodesic/      the engine\n  ode/\n    _step.py  "
        "one step\n  __init__.py\nmetrics/\n  _kerr.py\n```\n"
    )
    assert documented_tree(text) == {
        "geodesic",
        "geodesic/ode",
        "geodesic/ode/_step.py",
        "metrics",
        "metrics/_kerr.py",
    }
