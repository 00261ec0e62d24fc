"""TOML text utilities the standard library lacks: where each key is, and writing TOML.

* :func:`key_lines` maps every key path of a (valid) TOML document to the 1-based line where it
  is defined, so semantic errors found after ``tomllib`` parsed the file can name a line.
  Key paths are tuples of table keys (str) and array indices (int): ``("shapes", 3, "bsdf")``.
* :func:`dumps` writes plain data (dicts, lists, str, int, float, bool) as TOML text that
  ``tomllib`` reads back to the same data (TOML v1.0.0, https://toml.io/en/v1.0.0).
"""

from __future__ import annotations

import datetime
import math
import re
import tomllib

KeyPath = tuple


class _Stop(Exception):
    """The scanner met text it does not understand; keep what was found so far."""


class _Scanner:
    """A position-only TOML reader: it records where keys are and skips every value."""

    def __init__(self, text: str):
        self.text = text
        self.pos = 0
        self.line = 1
        self.lines: dict[KeyPath, int] = {}
        self.array_tables: dict[KeyPath, int] = {}  # resolved [[path]] -> last index

    def peek(self, n: int = 1) -> str:
        return self.text[self.pos : self.pos + n]

    def advance(self, n: int = 1) -> None:
        self.line += self.text.count("\n", self.pos, self.pos + n)
        self.pos += n

    def at_end(self) -> bool:
        return self.pos >= len(self.text)

    def record(self, path: KeyPath) -> None:
        self.lines.setdefault(path, self.line)

    def skip_space(self, newlines: bool) -> None:
        while not self.at_end():
            char = self.peek()
            if char in " \t" or (newlines and char in "\r\n"):
                self.advance()
            elif char == "#":
                end = self.text.find("\n", self.pos)
                self.advance((len(self.text) if end < 0 else end) - self.pos)
            else:
                return

    def expect(self, token: str) -> None:
        if self.peek(len(token)) != token:
            raise _Stop
        self.advance(len(token))

    def skip_string(self) -> str:
        """Skip a string value, returning its raw text (with quotes)."""
        start = self.pos
        quote = self.peek()
        if self.peek(3) == quote * 3:
            end = self.text.find(quote * 3, self.pos + 3)
            while quote == '"' and end > 0 and self._escaped(end):
                end = self.text.find(quote * 3, end + 1)
            if end < 0:
                raise _Stop
            end += 3
            while self.text[end : end + 1] == quote:  # up to two quotes may end the content
                end += 1
            self.advance(end - self.pos)
            return self.text[start:end]
        self.advance()
        while not self.at_end():
            char = self.peek()
            if char == "\n":
                raise _Stop
            if char == "\\" and quote == '"':
                self.advance(2)
                continue
            self.advance()
            if char == quote:
                return self.text[start : self.pos]
        raise _Stop

    def _escaped(self, index: int) -> bool:
        backslashes = 0
        while index - 1 - backslashes >= 0 and self.text[index - 1 - backslashes] == "\\":
            backslashes += 1
        return backslashes % 2 == 1

    def parse_key(self) -> tuple[str, ...]:
        keys = []
        while True:
            self.skip_space(newlines=False)
            char = self.peek()
            if char in "\"'":
                raw = self.skip_string()
                keys.append(next(iter(tomllib.loads(f"{raw} = 0"))))
            else:
                match = re.compile(r"[A-Za-z0-9_-]+").match(self.text, self.pos)
                if match is None:
                    raise _Stop
                keys.append(match.group())
                self.advance(match.end() - self.pos)
            self.skip_space(newlines=False)
            if self.peek() != ".":
                return tuple(keys)
            self.advance()

    def record_dotted(self, base: KeyPath, keys: tuple[str, ...]) -> None:
        for count in range(1, len(keys) + 1):
            self.record(base + keys[:count])

    def resolve_header(self, keys: tuple[str, ...], array: bool) -> KeyPath:
        resolved: KeyPath = ()
        for position, key in enumerate(keys):
            resolved += (key,)
            if array and position == len(keys) - 1:
                index = self.array_tables.get(resolved, -1) + 1
                self.array_tables[resolved] = index
                self.record(resolved)
                resolved += (index,)
            elif resolved in self.array_tables:
                resolved += (self.array_tables[resolved],)
        self.record(resolved)
        return resolved

    def parse_value(self, path: KeyPath) -> None:
        char = self.peek()
        if char == "{":
            self.advance()
            while True:
                self.skip_space(newlines=True)
                if self.peek() == "}":
                    self.advance()
                    return
                keys = self.parse_key()
                self.record_dotted(path, keys)
                self.expect("=")
                self.skip_space(newlines=False)
                self.parse_value(path + keys)
                self.skip_space(newlines=True)
                if self.peek() == ",":
                    self.advance()
                elif self.peek() != "}":
                    raise _Stop
        elif char == "[":
            self.advance()
            index = 0
            while True:
                self.skip_space(newlines=True)
                if self.peek() == "]":
                    self.advance()
                    return
                self.record(path + (index,))
                self.parse_value(path + (index,))
                self.skip_space(newlines=True)
                if self.peek() == ",":
                    self.advance()
                elif self.peek() != "]":
                    raise _Stop
                index += 1
        elif char in "\"'":
            self.skip_string()
        else:
            start = self.pos
            while not self.at_end() and self.peek() not in ",]}\r\n#":
                self.advance()
            if self.pos == start:
                raise _Stop

    def run(self) -> dict[KeyPath, int]:
        table: KeyPath = ()
        try:
            while True:
                self.skip_space(newlines=True)
                if self.at_end():
                    break
                if self.peek(2) == "[[":
                    self.advance(2)
                    keys = self.parse_key()
                    self.expect("]]")
                    table = self.resolve_header(keys, array=True)
                elif self.peek() == "[":
                    self.advance()
                    keys = self.parse_key()
                    self.expect("]")
                    table = self.resolve_header(keys, array=False)
                else:
                    keys = self.parse_key()
                    self.record_dotted(table, keys)
                    self.expect("=")
                    self.skip_space(newlines=False)
                    self.parse_value(table + keys)
        except _Stop:
            pass
        return self.lines


def key_lines(text: str) -> dict[KeyPath, int]:
    """Line (1-based) where each key path of the TOML ``text`` first appears.

    Tables from headers (``[camera]``), array-of-tables elements (``[[shapes]]`` gives
    ``("shapes", 0)``, ``("shapes", 1)`` ...), keys, dotted keys, inline tables and array
    elements are all recorded. Meant for text that ``tomllib`` has accepted; on anything it
    does not understand it stops and returns what it found so far (never raises).
    """
    return _Scanner(text).run()


def line_of(lines: dict[KeyPath, int], path: KeyPath) -> int | None:
    """The line of ``path``, or of its longest recorded prefix (the enclosing table or key)."""
    for length in range(len(path), 0, -1):
        if tuple(path[:length]) in lines:
            return lines[tuple(path[:length])]
    return None


# --- writing ---------------------------------------------------------------------------------

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _plain(value):
    """numpy / jax scalars and arrays, tuples -> Python scalars and lists."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return value


def dump_string(text: str) -> str:
    """A TOML basic string (double quotes, escapes for quotes, backslashes and controls)."""
    out = []
    for char in text:
        if char in _ESCAPES:
            out.append(_ESCAPES[char])
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04X}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def dump_key(key) -> str:
    """A key, bare where TOML allows it, else quoted."""
    key = str(key)
    return key if _BARE_KEY.match(key) else dump_string(key)


def dump_value(value) -> str:
    """A TOML value on one line (tables become inline tables)."""
    value = _plain(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return dump_string(value)
    if isinstance(value, (datetime.datetime, datetime.date, datetime.time)):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(dump_value(item) for item in value) + "]"
    if isinstance(value, dict):
        items = [f"{dump_key(k)} = {dump_value(v)}" for k, v in value.items() if v is not None]
        return "{" + ", ".join(items) + "}" if items else "{}"
    raise TypeError(f"cannot write a {type(value).__name__} as TOML")


def _is_table_array(value) -> bool:
    value = _plain(value)
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _dump_table(path: list[str], table: dict, out: list[str], header: str | None) -> None:
    simple = {
        k: v
        for k, v in table.items()
        if v is not None and not isinstance(v, dict) and not _is_table_array(v)
    }
    nested = {k: v for k, v in table.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in table.items() if _is_table_array(v)}
    if header is not None and (simple or not (nested or arrays)):
        out.append(header)
    out.extend(f"{dump_key(k)} = {dump_value(v)}" for k, v in simple.items())
    if header is not None or simple:
        out.append("")
    for key, sub in nested.items():
        sub_path = path + [dump_key(key)]
        _dump_table(sub_path, sub, out, "[" + ".".join(sub_path) + "]")
    for key, items in arrays.items():
        sub_path = ".".join(path + [dump_key(key)])
        for item in items:
            # nested tables of an array element are written inline: simple and unambiguous
            out.append(f"[[{sub_path}]]")
            out.extend(f"{dump_key(k)} = {dump_value(v)}" for k, v in item.items() if v is not None)
            out.append("")


def dumps(data: dict) -> str:
    """TOML text for ``data`` (a dict of plain data); ``None`` values are left out.

    Top-level tables become ``[section]`` headers (nested tables ``[a.b]``), lists of tables
    ``[[array]]`` blocks whose own nested tables are inline; ``tomllib.loads(dumps(d)) == d``.
    """
    out: list[str] = []
    _dump_table([], data, out, None)
    while out and out[-1] == "":
        out.pop()
    return "\n".join(out) + "\n"
