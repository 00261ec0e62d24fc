"""``--set key.path=value`` overrides of a scene tree (Gyoto's ``-E Path::Name=value``, mitsuba's
``-D``).

* The key path is dotted: ``camera.fov``, ``render.spp``; an element of an array of tables is
  picked by index (``shapes.2.radius``, also written ``shapes[2].radius``) or by its ``name``
  (``shapes.light.emitter.radiance``).
* The value is read as a TOML value (``camera.fov="30 deg"``, ``render.spp=4``,
  ``shapes.0.emitter.radiance=[1, 1, 1]``, ``sky={type="constant", radiance=1}``), and as a bare
  string where it is not TOML (``camera.type=pinhole``, ``camera.fov=30 deg``).
* A key the tree does not have may be set only if the schema knows it (``known_keys``): so
  ``render.spp=4`` works on a file without ``[render]``, and ``camera.fvo=1`` is an error that
  suggests ``fov``. Missing intermediate tables are created the same way.
"""

from __future__ import annotations

import copy
import difflib
import re
import tomllib
from collections.abc import Callable, Collection, Iterable

from ._errors import SceneError
from ._toml_lines import dump_value

#: ``known_keys`` result meaning "any key is allowed here" (e.g. a new name under [bsdfs])
ANY_KEY = object()

KnownKeys = Callable[[tuple, dict], "Collection[str] | object"]


def format_key_path(path: Iterable) -> str:
    """``("shapes", 3, "bsdf")`` -> ``"shapes[3].bsdf"`` (keys that are not bare are quoted)."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            key = part if re.fullmatch(r"[A-Za-z0-9_-]+", part) else '"' + part + '"'
            text += ("." if text else "") + key
    return text


def parse_value(text: str):
    """A TOML value from ``text``, or ``text`` itself (stripped) where it is not TOML."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def parse_override(override: str) -> tuple[list[str], object]:
    """Split ``"a.b.2.c=value"`` into (["a", "b", "2", "c"], parsed value)."""
    if not isinstance(override, str) or "=" not in override:
        raise SceneError(
            key_path=None,
            expected='an override "key.path=value"',
            found=repr(override),
            reason="no '=' in it",
        )
    key_text, value_text = override.split("=", 1)
    key_text = re.sub(r"\[(\d+)\]", r".\1", key_text.strip())
    keys = [key.strip() for key in key_text.split(".")]
    if not key_text or any(not key for key in keys):
        raise SceneError(
            key_path=key_text or None,
            expected='an override "key.path=value"',
            found=repr(override),
            reason="empty key in the key path",
        )
    return keys, parse_value(value_text)


def _unknown_key_error(override, path, key, known, node) -> SceneError:
    candidates = sorted(set(known if known is not ANY_KEY else ()) | set(node))
    close = difflib.get_close_matches(key, candidates, n=1)
    hint = f'did you mean "{close[0]}"?' if close else "not in the file and not a known key"
    return SceneError(
        key_path=format_key_path(path + (key,)),
        expected="one of the keys " + ", ".join(candidates) if candidates else "no keys here",
        found=f'"{key}"',
        reason=f"override {override!r}: {hint}",
    )


def apply_override(
    tree: dict, override: str, *, known_keys: KnownKeys | None = None
) -> tuple[tuple, object]:
    """Apply one override to ``tree`` in place; returns (resolved key path, value).

    The resolved path has indices for array elements (``("shapes", 1, "radius")``), whatever
    way the override named them.
    """
    keys, value = parse_override(override)
    known_keys = known_keys or (lambda path, tree: ())
    node = tree
    path: tuple = ()
    for position, key in enumerate(keys):
        last = position == len(keys) - 1
        if isinstance(node, list):
            index = _list_index(node, key)
            if index is None:
                names = [item.get("name") for item in node if isinstance(item, dict)]
                names = [str(name) for name in names if name is not None]
                expected = f"an index 0..{len(node) - 1}" if node else "no elements (empty array)"
                if names:
                    expected += " or a name (" + ", ".join(names) + ")"
                raise SceneError(
                    key_path=format_key_path(path),
                    expected=expected,
                    found=f'"{key}"',
                    reason=f"override {override!r}",
                )
            if last:
                node[index] = value
            else:
                node = node[index]
            path += (index,)
            continue
        if not isinstance(node, dict):
            raise SceneError(
                key_path=format_key_path(path),
                expected="a table to set keys in",
                found=dump_value(node),
                reason=f"override {override!r} goes inside a value that is not a table",
            )
        if key not in node:
            known = known_keys(path, tree)
            if known is not ANY_KEY and key not in known:
                raise _unknown_key_error(override, path, key, known, node)
            if not last:
                node[key] = {}
        path += (key,)
        if last:
            node[key] = value
        else:
            node = node[key]
    return path, value


def _list_index(items: list, key: str) -> int | None:
    if re.fullmatch(r"\d+", key):
        index = int(key)
        return index if index < len(items) else None
    for index, item in enumerate(items):
        if isinstance(item, dict) and item.get("name") == key:
            return index
    return None


def apply_overrides(
    tree: dict, overrides: Iterable[str], *, known_keys: KnownKeys | None = None
) -> tuple[dict, dict[tuple, str]]:
    """Apply ``overrides`` in order to a copy of ``tree``.

    **Arguments:**

    * ``tree``: the scene tree (left unchanged).
    * ``overrides``: strings ``"key.path=value"``.
    * ``known_keys(path, tree)``: the keys the schema allows in the table at ``path`` (a
      collection, or :data:`ANY_KEY`); ``None`` allows only keys already in the tree.

    **Returns:** (new tree, {resolved key path: override string}) so that errors in an
    overridden value can name the override instead of a line of the file.
    """
    tree = copy.deepcopy(tree)
    origins: dict[tuple, str] = {}
    for override in overrides:
        path, _ = apply_override(tree, override, known_keys=known_keys)
        origins[path] = override
    return tree, origins
