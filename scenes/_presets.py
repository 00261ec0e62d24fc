"""The preset scenes, and what :func:`scenes.load` is given read into a scene tree.

The presets are package data, ``scenes/presets/<name>.toml``; a scene is a path to a TOML
file, the name of a preset, or a dict with the same tree.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ._errors import SceneError

# --- presets ---------------------------------------------------------------------------------


def presets_dir() -> Path:
    """The folder of the preset scene files (package data ``scenes/presets/*.toml``)."""
    return Path(__file__).resolve().parent / "presets"


def list_presets() -> list[tuple[str, str]]:
    """(name, one-line description) of every preset, sorted by name; the description is the
    text of the preset file's first comment line."""
    presets = []
    for file in sorted(presets_dir().glob("*.toml")):
        description = ""
        for line in file.read_text(encoding="utf-8").splitlines():
            if line.strip().startswith("#"):
                description = line.strip().lstrip("#").strip()
                break
        presets.append((file.stem, description))
    return presets


def preset_file(name) -> Path | None:
    """The file of the preset ``name`` (``scenes/presets/<name>.toml``), or None where ``name``
    is no preset's name."""
    if isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        preset = presets_dir() / f"{name}.toml"
        if preset.is_file():
            return preset
    return None


# --- the scene argument ----------------------------------------------------------------------


def _parse_toml(text: str, file: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        match = re.search(r"\(at line (\d+), column (\d+)\)", message)
        line = int(match.group(1)) if match else None
        reason = (
            message[: match.start()].strip() + f" (column {match.group(2)})" if match else message
        )
        raise SceneError(file=file, line=line, reason=f"invalid TOML: {reason}") from None


def _plain_tree(node):
    """A Python scene tree as TOML would give it: tuples and arrays become lists, numpy
    scalars Python numbers (a copy; the caller's dict is left alone)."""
    if isinstance(node, Mapping):
        return {key: _plain_tree(value) for key, value in node.items()}
    if isinstance(node, (list, tuple)):
        return [_plain_tree(value) for value in node]
    if isinstance(node, (np.ndarray, np.generic)) or type(node).__module__.startswith("jax"):
        return _plain_tree(np.asarray(node).tolist())
    return copy.deepcopy(node)


def _read_scene(scene):
    """(tree, file as given or None, TOML text or None, base folder for relative paths)."""
    if isinstance(scene, Mapping):
        return _plain_tree(scene), None, None, Path.cwd()
    if not isinstance(scene, (str, os.PathLike)):
        raise SceneError(
            expected="a scene file path, a preset name or a dict",
            found=type(scene).__name__,
            reason="cannot load this",
        )
    file = Path(scene)
    if not file.is_file():
        file = preset_file(scene) or file
    if not file.is_file():
        presets = ", ".join(name for name, _ in list_presets()) or "none"
        raise SceneError(
            file=str(scene), reason=f"no such scene file or preset (presets: {presets})"
        )
    shown = str(scene) if file == Path(scene) else str(file)
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise SceneError(file=shown, reason=f"cannot read the scene file: {error}") from None
    return _parse_toml(text, shown), shown, text, file.resolve().parent
