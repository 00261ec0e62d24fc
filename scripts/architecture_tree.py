"""Print (or, with --write, put into docs/architecture.md) the folder tree of the packages.

Each folder and module is listed with the first sentence of its docstring, cut to the width of
the page; tests/unit/test_architecture_tree.py holds the page's tree to the code's.

    python scripts/architecture_tree.py [--write]
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("metrics", "geodesic", "scenes", "validation")
PAGE = ROOT / "docs" / "architecture.md"
WIDTH = 100
NAME_COLUMN = 34


def _summary(path: Path) -> str:
    """The first sentence of a module's docstring, on one line."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    text = " ".join(doc.split())
    text = re.sub(r":[a-z]+:`~?([^`]*)`", r"\1", text).replace("`", "")
    sentence = re.split(r"(?<=[.])\s", text, maxsplit=1)[0].rstrip(".")
    return sentence


def _lines(folder: Path, depth: int) -> list[str]:
    out = []
    entries = sorted(folder.iterdir(), key=lambda p: (p.is_dir(), p.name))
    for path in entries:
        if path.is_dir() and (path / "__init__.py").exists():
            out.append(_row(depth, path.name + "/", _summary(path / "__init__.py")))
            out += _lines(path, depth + 1)
        elif path.suffix == ".py" and path.name != "__init__.py":
            out.append(_row(depth, path.name, _summary(path)))
    return out


def _row(depth: int, name: str, comment: str) -> str:
    head = "  " * depth + name
    head = head.ljust(max(NAME_COLUMN, len(head) + 2))
    room = WIDTH - len(head)
    if len(comment) > room:
        comment = comment[: room - 3].rstrip() + "..."
    return (head + comment).rstrip()


def tree() -> str:
    lines = []
    for top in PACKAGES:
        lines.append(_row(0, top + "/", _summary(ROOT / top / "__init__.py")))
        lines += _lines(ROOT / top, 1)
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    text = tree()
    if "--write" not in argv:
        print(text)
        return 0
    page = PAGE.read_text()
    head, rest = page.split("\n## Folder tree", 1)
    intro, _, after = rest.partition("```text\n")
    _, _, tail = after.partition("```\n")
    PAGE.write_text(head + "\n## Folder tree" + intro + "```text\n" + text + "\n```\n" + tail)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
