"""The repository only points at what a reader of the repository can open.

The design note, the style note and the research notes the project started from live outside
this repository; code, docstrings, presets, data headers and docs cite the papers and the
pages under docs/ instead. The pattern is built from pieces so that this file does not match it.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: the outside files: the design and style notes, and the research notes, by name or by their
#: folder (its name and a slash, or its name, a space and a note's name)
NOTES = "(" + "|".join(("kerr-dngr", "next-layer", "wormhole")) + ")"
OUTSIDE_FILES = "|".join(
    (
        "DESIGN" + r"\.md",
        "STYLE" + r"\.md",
        "refs" + r"[/ ][a-z_]+\.md",
        "refs" + "/",
        "(^|[^A-Za-z0-9_-])" + NOTES + r"\.md",
    )
)
#: git's own ref names (heads, tags, remotes, pull requests) are not notes
GIT_REFS = re.compile("refs" + r"/(heads|tags|remotes|pull)/")


def test_no_pointers_to_files_outside_the_repository():
    git = shutil.which("git")
    if git is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and the repository's .git")
    found = subprocess.run(
        [git, "grep", "-nE", OUTSIDE_FILES], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert found.returncode in (0, 1), found.stderr  # 1: no match
    hits = "\n".join(
        line
        for line in found.stdout.splitlines()
        if re.search(OUTSIDE_FILES, GIT_REFS.sub("", line))
    )
    assert not hits, (
        "pointers to files outside the repository (cite the paper or a docs/ page "
        "instead):\n" + hits
    )
