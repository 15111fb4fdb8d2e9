"""Read a TOML file and check it against a declarative spec, reporting every problem at once.

Used for the model's parameter files and for scenario files. A spec is a mapping from a
table path ("muscles.vasti" is written ``[vasti]`` in the muscle file) to a :class:`Block` of
fields. Each problem names the file, the line, the dotted key, the value and what is allowed;
unknown names get "did you mean" suggestions.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from footwell.errors import FootwellInputError, Problem, suggest


@dataclass(frozen=True)
class Num:
    """A finite real number with a unit and an allowed range."""

    unit: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    doc: str = ""
    default: float | None = None

    def allowed(self) -> str:
        kind = "an integer" if self.integer else "a number"
        parts = []
        if self.lo is not None:
            parts.append(("> " if self.lo_open else ">= ") + f"{self.lo:g}")
        if self.hi is not None:
            parts.append(("< " if self.hi_open else "<= ") + f"{self.hi:g}")
        rng = (" " + " and ".join(parts)) if parts else ""
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{kind}{rng}{unit}"

    def check(self, value: Any) -> tuple[Any, str | None]:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return None, f"{value!r} is not a number; allowed: {self.allowed()}"
        if self.integer and not (isinstance(value, int) or float(value).is_integer()):
            return None, f"{value!r} is not an integer; allowed: {self.allowed()}"
        v = float(value)
        if not math.isfinite(v):
            return None, f"{value!r} is not finite; allowed: {self.allowed()}"
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return None, f"{value!r} is out of range; allowed: {self.allowed()}"
        if self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)):
            return None, f"{value!r} is out of range; allowed: {self.allowed()}"
        return (int(v) if self.integer else v), None


@dataclass(frozen=True)
class Text:
    """A string, optionally one of a fixed set of choices."""

    choices: tuple[str, ...] | None = None
    doc: str = ""
    default: str | None = None

    def check(self, value: Any) -> tuple[Any, str | None]:
        if not isinstance(value, str):
            return None, f"{value!r} is not a string"
        if self.choices is not None and value not in self.choices:
            return None, f"{value!r} is not allowed.{suggest(value, self.choices)}"
        return value, None


@dataclass(frozen=True)
class Flag:
    """A boolean."""

    doc: str = ""
    default: bool | None = None

    def check(self, value: Any) -> tuple[Any, str | None]:
        if not isinstance(value, bool):
            return None, f"{value!r} is not true or false"
        return value, None


@dataclass(frozen=True)
class Vec:
    """A fixed-length list of numbers, each checked by ``item``."""

    n: int
    item: Num
    doc: str = ""
    default: tuple | None = None

    def check(self, value: Any) -> tuple[Any, str | None]:
        if not isinstance(value, list) or len(value) != self.n:
            return None, f"{value!r} is not a list of {self.n} numbers ({self.item.allowed()} each)"
        out = []
        for i, v in enumerate(value):
            c, err = self.item.check(v)
            if err:
                return None, f"element {i}: {err}"
            out.append(c)
        return out, None


@dataclass(frozen=True)
class TableList:
    """A list of inline tables, each with the given fields (all required)."""

    fields: Mapping[str, Num]
    min_len: int = 1
    max_len: int = 16
    doc: str = ""
    default: list | None = None

    def check(self, value: Any) -> tuple[Any, str | None]:
        if not isinstance(value, list) or not (self.min_len <= len(value) <= self.max_len):
            return None, f"must be a list of {self.min_len}-{self.max_len} tables"
        out = []
        for i, row in enumerate(value):
            if not isinstance(row, dict):
                return None, f"element {i} is not a table"
            unknown = set(row) - set(self.fields)
            if unknown:
                u = sorted(unknown)[0]
                return None, f"element {i}: unknown key {u!r}.{suggest(u, self.fields)}"
            clean = {}
            for k, spec in self.fields.items():
                if k not in row:
                    return None, f"element {i}: missing key {k!r}"
                c, err = spec.check(row[k])
                if err:
                    return None, f"element {i}: {k}: {err}"
                clean[k] = c
            out.append(clean)
        return out, None


FieldSpec = Num | Text | Flag | Vec | TableList


@dataclass(frozen=True)
class Block:
    """A TOML table: its fields, whether it must cite a source, whether it may be absent."""

    fields: Mapping[str, FieldSpec]
    cited: bool = True
    optional: bool = False
    doc: str = ""


@dataclass(frozen=True)
class Spec:
    """What a file of one kind must hold."""

    kind: str
    blocks: Mapping[str, Block]
    doc: str = ""
    extra_checks: tuple = field(default=())


_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*(?:\"([^\"]+)\"|'([^']+)'|([A-Za-z0-9_.\-]+))\s*=")


def key_lines(text: str) -> dict[str, int]:
    """Map 'table.key' and 'table' to their 1-based line numbers (best effort, plain TOML)."""
    lines: dict[str, int] = {}
    table = ""
    for i, raw in enumerate(text.splitlines(), start=1):
        m = _HEADER.match(raw)
        if m:
            table = m.group(1)
            lines.setdefault(table, i)
            continue
        m = _KEY.match(raw)
        if m:
            key = m.group(1) or m.group(2) or m.group(3)
            name = f"{table}.{key}" if table else key
            lines.setdefault(name, i)
    return lines


def read_toml(path: Path | str) -> tuple[dict, str]:
    """Read and parse a TOML file; a decoding or syntax error becomes a FootwellInputError."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise FootwellInputError([Problem(str(path), "file not found")]) from None
    except IsADirectoryError:
        raise FootwellInputError([Problem(str(path), "is a directory, expected a TOML file")]) from None
    except OSError as exc:
        raise FootwellInputError([Problem(str(path), f"cannot be read: {exc.strerror}")]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise FootwellInputError(
            [Problem(str(path), f"is not UTF-8 text (byte {exc.start}); save it as UTF-8", line=line)]
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"line (\d+)", msg)
        line = int(m.group(1)) if m else None
        raise FootwellInputError([Problem(str(path), f"is not valid TOML: {msg}", line=line)]) from None
    return data, text


def _walk_tables(data: dict, prefix: str = "") -> dict[str, dict]:
    """All tables of a parsed document by dotted path (arrays of tables are not expanded)."""
    out: dict[str, dict] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            path = f"{prefix}{k}"
            out[path] = v
            out.update(_walk_tables(v, path + "."))
    return out


def validate(data: dict, spec: Spec, where: str, lines: Mapping[str, int] | None = None) -> tuple[dict, list[Problem]]:
    """Check ``data`` against ``spec``. Returns the cleaned nested dict and the problems found."""
    lines = lines or {}
    problems: list[Problem] = []
    clean: dict[str, dict] = {}
    tables = _walk_tables(data)
    known_paths = set(spec.blocks)
    # every parent path of a known block is a known container
    containers = {".".join(p.split(".")[:i]) for p in known_paths for i in range(1, p.count(".") + 1)}

    # values at the top level that are not tables
    for k, v in data.items():
        if not isinstance(v, dict):
            problems.append(Problem(where, f"value outside any table.{suggest(k, known_paths)}", key=k, line=lines.get(k)))

    for path, table in tables.items():
        if path in known_paths or path in containers:
            continue
        parent = path.rsplit(".", 1)[0] if "." in path else ""
        if parent and parent not in known_paths and parent not in containers:
            continue  # reported at the parent
        problems.append(Problem(where, f"unknown table [{path}].{suggest(path, known_paths)}", line=lines.get(path)))

    for path, block in spec.blocks.items():
        table = tables.get(path)
        if table is None:
            if block.optional:
                table = {}
            else:
                problems.append(Problem(where, f"missing table [{path}]"))
                continue
        out: dict[str, Any] = {}
        allowed = set(block.fields) | ({"source", "assumption"} if block.cited else set())
        for k, v in table.items():
            if isinstance(v, dict) and (f"{path}.{k}" in known_paths or f"{path}.{k}" in containers):
                continue
            if k not in allowed:
                problems.append(Problem(where, f"unknown key.{suggest(k, allowed)}", key=f"{path}.{k}", line=lines.get(f"{path}.{k}")))
        if block.cited:
            src = table.get("source")
            if not isinstance(src, str) or not src.strip():
                if table or not block.optional:
                    problems.append(Problem(where, "every table must cite its source: add source = \"...\"", key=f"{path}.source", line=lines.get(path)))
            else:
                out["source"] = src
            if "assumption" in table:
                a = table["assumption"]
                if not isinstance(a, str) or not a.strip():
                    problems.append(Problem(where, "assumption must be a non-empty string giving the reason", key=f"{path}.assumption", line=lines.get(f"{path}.assumption")))
                else:
                    out["assumption"] = a
        for k, fspec in block.fields.items():
            name = f"{path}.{k}"
            if k not in table:
                if fspec.default is not None:
                    out[k] = fspec.default
                    continue
                if block.optional and not table:
                    continue
                problems.append(Problem(where, f"missing key; expected {describe(fspec)}", key=name, line=lines.get(path)))
                continue
            value, err = fspec.check(table[k])
            if err:
                problems.append(Problem(where, err, key=name, line=lines.get(name)))
            else:
                out[k] = value
        if table or not block.optional:
            clean[path] = out
    for check in spec.extra_checks:
        if not problems:
            problems.extend(check(clean, where, lines))
    return nest(clean), problems


def describe(fspec: FieldSpec) -> str:
    if isinstance(fspec, Num):
        return fspec.allowed()
    if isinstance(fspec, Text):
        return "a string" + (f" (one of {', '.join(fspec.choices)})" if fspec.choices else "")
    if isinstance(fspec, Flag):
        return "true or false"
    if isinstance(fspec, Vec):
        return f"a list of {fspec.n} numbers ({fspec.item.allowed()} each)"
    return "a list of tables"


def nest(flat: Mapping[str, dict]) -> dict:
    """Turn {'a.b': {...}} into {'a': {'b': {...}}}."""
    out: dict = {}
    for path, values in flat.items():
        node = out
        parts = path.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node.setdefault(parts[-1], {}).update(values)
    return out


def load_validated(path: Path | str, spec: Spec) -> tuple[dict, str]:
    """Read, parse and validate one file. Returns (clean data, text). Raises FootwellInputError."""
    data, text = read_toml(path)
    clean, problems = validate(data, spec, str(path), key_lines(text))
    if problems:
        raise FootwellInputError(problems)
    return clean, text
