"""Read a user's input file and check it against its schema, naming the file, key and line.

An input file (a plan, an import folder's ``mapping.json`` or ``anatomy.json``) is read
whole by `read_toml` or `read_json`: a file that is missing, not UTF-8 or not valid TOML or
JSON is an `InputError` that says so, with the line. Its schema is a `Parameter` of type
``dict`` whose `fields` are the file's keys, declared as a plugin declares its parameters
(type, unit, bounds, required), so that one vocabulary checks a plan's tables and its
steps' parameters alike. `InputFile.check` refuses every value that does not fit, before
any work starts::

    plan = read_toml("fca.toml", "plan")
    plan.check(PLAN)
    # plan fca.toml, line 14: checks.impingement_max_deg = -40 deg is below 0.0

Checks that need more than a declaration (a bone realigned relative to itself) raise an
`InputError` whose `key` says where; `InputFile.located` puts the line in its message.
The lines are found only when a message needs one (a JSON file is scanned for its keys).

Why by hand on `Parameter` and not pydantic or msgspec: neither knows the line of a TOML or
JSON key (both report a path), both would declare the plan's keys a second time beside the
`Parameter`s that the steps and implant families already declare, with messages of another
style, and either would be one more dependency for some 300 lines.
"""

from __future__ import annotations

import bisect
import json
import re
import tomllib
from collections.abc import Iterator
from functools import cached_property
from itertools import islice
from pathlib import Path
from typing import Any

from vsurgery.errors import InputError
from vsurgery.plugins.types import Parameter, key_name

Key = tuple[str | int, ...]
#: How many problems one message lists (each with its line); the rest are counted.
SHOWN_PROBLEMS = 3


class InputFile:
    """A TOML or JSON file read for its values, and where each key of it is.

    what : what the file is, for messages (``plan``, ``mapping file``)
    path : the file, as the user named it; None for values given in Python (no lines)
    data : its values (tables are dicts, arrays lists)
    """

    def __init__(self, what: str, path: Path | None, text: str, data: Any, kind: str) -> None:
        self.what, self.path, self.data = what, path, data
        self._text, self._kind = text, kind

    def line(self, key: Key) -> int | None:
        """Return the line (from 1) of `key` in the file, or of the nearest table holding
        it (a key inside an inline table); None if not even the top is found."""
        for length in range(len(key), 0, -1):
            if key[:length] in self._lines:
                return self._lines[key[:length]]
        return None

    def where(self, key: Key = ()) -> str:
        """Return ``plan fca.toml, line 14`` for `key` (without the line if unknown)."""
        if self.path is None:
            return self.what
        line = self.line(key)
        return f"{self.what} {self.path}" + (f", line {line}" if line else "")

    def error(self, message: str, key: Key = ()) -> InputError:
        """Return an `InputError` that puts `message` at `key` of this file."""
        return InputError(f"{self.where(key)}: {message}", key=key)

    def located(self, error: InputError, prefix: Key = ()) -> InputError:
        """Return `error` (raised about the part of the file at `prefix`) with the file and
        the line of its key in front of its message."""
        return self.error(str(error), (*prefix, *error.key))

    def check(self, schema: Parameter, value: Any = None, prefix: Key = ()) -> None:
        """Raise an `InputError` naming each problem (file, line, key) if `value`, found at
        `prefix` of the file (default: the whole file's values), does not fit `schema`."""
        if value is None:
            value = self.data
            for key in prefix:
                value = value[key]
        found = list(islice(schema.problems(value), SHOWN_PROBLEMS + 1))
        if not found:
            return
        shown = []
        for path, problem in found[:SHOWN_PROBLEMS]:
            key = (*prefix, *path)
            line = self.line(key)
            at = (f"line {line}: " if line else "") if shown else f"{self.where(key)}: "
            shown.append(f"{at}{key_name(key) or 'the file'} {problem}")
        more = sum(1 for _ in schema.problems(value)) - SHOWN_PROBLEMS
        raise InputError(
            "; ".join(shown) + (f"; and {more} more" if more > 0 else ""),
            key=(*prefix, *found[0][0]),
        )

    @cached_property
    def _lines(self) -> dict[Key, int]:
        return _toml_lines(self._text) if self._kind == "toml" else _json_lines(self._text)


def read_toml(path: str | Path, what: str) -> InputFile:
    """Return the TOML file `path` (a `what`, for messages) read, or raise `InputError`."""
    path = Path(path)
    text = read_text(path, what)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # tomllib says "(at line 3, column 5)" or "(at end of document)" after the message.
        message = str(exc)
        found = re.search(r" \(at line (\d+), column (\d+)\)$", message)
        if found:
            line, message = found[1], f"{message[: found.start()]} (column {found[2]})"
        else:
            line = str(len(text.splitlines()) or 1)
            message = message.replace(" (at end of document)", " at the end of the file")
        raise InputError(f"{what} {path}, line {line}: not valid TOML: {message}") from None
    return InputFile(what, path, text, data, "toml")


def read_json(path: str | Path, what: str) -> InputFile:
    """Return the JSON file `path` (a `what`, for messages) read, or raise `InputError`;
    a key given twice in one object is refused (JSON readers keep either)."""
    path = Path(path)
    text = read_text(path, what)
    try:
        data = json.loads(text, object_pairs_hook=_refuse_repeats)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{what} {path}, line {exc.lineno}: not valid JSON: {exc.msg} (column {exc.colno})"
        ) from None
    except _Repeated as exc:
        file = InputFile(what, path, text, None, "json")
        raise InputError(f"{file.where()}: key {exc.args[0]!r} is given twice") from None
    return InputFile(what, path, text, data, "json")


def read_text(path: Path, what: str) -> str:
    """Return the UTF-8 text of the file `path` (a `what`), or raise `InputError` saying
    why it cannot be read: missing, a folder, unreadable, or not UTF-8 (which byte, where)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{what} {path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{what} {path}: is a folder, not a file") from None
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot read it ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - raw.rfind(b"\n", 0, exc.start)
        raise InputError(
            f"{what} {path}, line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
            f"column {column}); save the file as UTF-8"
        ) from None
    return text.removeprefix("\ufeff")  # the byte-order mark some editors write


class _Repeated(ValueError):
    pass


def _refuse_repeats(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    table: dict[str, Any] = {}
    for key, value in pairs:
        if key in table:
            raise _Repeated(key)
        table[key] = value
    return table


# -- where each key is ---------------------------------------------------------------------
_BARE_OR_QUOTED = r'[A-Za-z0-9_-]+|"(?:[^"\\]|\\.)*"|\'[^\']*\''
_DOTTED = rf"(?:{_BARE_OR_QUOTED})(?:\s*\.\s*(?:{_BARE_OR_QUOTED}))*"
_TOML_HEADER = re.compile(rf"^\s*(\[\[?)\s*({_DOTTED})\s*\]\]?\s*(?:#.*)?$")
_TOML_KEY = re.compile(rf"^\s*({_DOTTED})\s*=")


def _toml_parts(dotted: str) -> list[str]:
    parts = []
    for part in re.findall(_BARE_OR_QUOTED, dotted):
        if part.startswith('"'):
            part = json.loads(part)  # TOML's basic strings escape as JSON's do
        elif part.startswith("'"):
            part = part[1:-1]
        parts.append(part)
    return parts


def _toml_lines(text: str) -> dict[Key, int]:
    """Return the line of every table header and ``key =`` of a TOML text by key path; an
    array of tables' entries are numbered from 0 (``("steps", 1)``), as in the data."""
    lines: dict[Key, int] = {}
    arrays: dict[Key, int] = {}  # array of tables -> entries so far
    table: Key = ()
    in_string = False
    for number, line in enumerate(text.splitlines(), start=1):
        if line.count('"""') % 2 or line.count("'''") % 2:
            in_string = not in_string
            if not in_string:
                continue
        if in_string:
            continue
        header = _TOML_HEADER.match(line)
        if header:
            parts = _toml_parts(header.group(2))
            path: Key = ()
            for index, part in enumerate(parts):
                path = (*path, part)
                if index == len(parts) - 1 and header.group(1) == "[[":
                    arrays[path] = arrays.get(path, 0) + 1
                    path = (*path, arrays[path] - 1)
                elif path in arrays:  # [steps.parameters]: of the last [[steps]] entry
                    path = (*path, arrays[path] - 1)
            table = path
            lines.setdefault(table, number)
            continue
        key = _TOML_KEY.match(line)
        if key:
            lines.setdefault((*table, *_toml_parts(key.group(1))), number)
    return lines


_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[{}\[\]:,]|[^\s{}\[\]:,"]+')


def _json_lines(text: str) -> dict[Key, int]:
    """Return the line of every key and list item of a (valid) JSON text by key path."""
    newlines = [m.start() for m in re.finditer("\n", text)]
    tokens: Iterator[re.Match[str]] = _JSON_TOKEN.finditer(text)
    lines: dict[Key, int] = {}

    def line_of(match: re.Match[str]) -> int:
        return bisect.bisect_left(newlines, match.start()) + 1

    def value(path: Key, token: re.Match[str]) -> re.Match[str] | None:
        """Record the value starting at `token`; return the token after it (None at the
        end of the text)."""
        lines.setdefault(path, line_of(token))
        if token.group() not in ("{", "["):
            return next(tokens, None)
        closing, index = ("}" if token.group() == "{" else "]"), 0
        following = next(tokens)
        while following.group() != closing:
            if closing == "}":
                key: str | int = json.loads(following.group())
                lines[(*path, key)] = line_of(following)
                next(tokens)  # the colon
                following = next(tokens)
            else:
                key, index = index, index + 1
            after = value((*path, key), following)
            assert after is not None  # the text is valid JSON: a closing bracket follows
            following = next(tokens) if after.group() == "," else after
        return next(tokens, None)

    first = next(tokens, None)
    if first is not None:
        value((), first)
    return lines
