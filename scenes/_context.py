"""Where a problem in a scene is: the context every reader raises its SceneError through.

A :class:`_Context` knows the scene file, the line of each key (scenes/_toml_lines.py) and the
overrides that set values (scenes/_overrides.py), so a reader names only the key path, what it
expected and what it found; it also holds the named materials ([bsdfs]) built so far.
"""

from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path

from ._errors import SceneError
from ._overrides import format_key_path
from ._toml_lines import dump_value, line_of

_NOTHING = object()


# --- where errors are --------------------------------------------------------------------------


def _found_text(value) -> str:
    try:
        text = dump_value(value)
    except TypeError:
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclasses.dataclass
class _Context:
    """What the readers need to place an error, and the named materials built so far."""

    file: str | None
    base_dir: Path
    lines: dict
    origins: dict  # resolved key path -> the override that set it
    bsdfs: dict = dataclasses.field(default_factory=dict)

    def origin(self, path) -> str | None:
        """The override that set the value at ``path`` (or a table above it), if any."""
        return next(
            (text for where, text in self.origins.items() if tuple(path[: len(where)]) == where),
            None,
        )

    def error(self, path, *, expected=None, found=_NOTHING, reason=None) -> SceneError:
        origin = self.origin(path)
        if origin is not None:
            reason = (f"{reason}; " if reason else "") + f"set by override {origin!r}"
        return SceneError(
            file=self.file,
            line=None if origin else line_of(self.lines, path),
            key_path=format_key_path(path) or None,
            expected=expected,
            found=None if found is _NOTHING else _found_text(found),
            reason=reason,
        )


def _suggest(word, candidates) -> str | None:
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=1)
    return f'did you mean "{close[0]}"?' if close else None


def _unknown_key(ctx, path, key, known, what) -> SceneError:
    return ctx.error(
        path + (key,),
        expected=f"a key of {what} ({', '.join(known)})",
        found=str(key),
        reason=_suggest(key, known) or "unknown key",
    )


# --- what was found --------------------------------------------------------------------------


def _type_word(value) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


def _check_table(ctx, path, value, expected):
    if not isinstance(value, dict):
        raise ctx.error(path, expected=expected, found=value, reason=f"a {_type_word(value)}")
