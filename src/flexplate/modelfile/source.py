"""Model-file text: key paths to line numbers, the :class:`Source` that locates errors, parsing."""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AnalysisFailure, InputError


class ModelFileError(InputError):
    """An error in a model file, with its file, line and key path."""


# -- key paths and their lines ----------------------------------------------------
_BARE = r"[A-Za-z0-9_-]+"


_KEYPART = rf'(?:{_BARE}|"(?:[^"\\]|\\.)*"|\'[^\']*\')'


_DOTTED = rf"{_KEYPART}(?:\s*\.\s*{_KEYPART})*"


_HEADER_RE = re.compile(rf"^\s*(\[\[|\[)\s*({_DOTTED})\s*(\]\]|\])")


_KEY_RE = re.compile(rf"^\s*({_DOTTED})\s*=")


def _split_dotted(text: str) -> list[str]:
    parts = re.findall(_KEYPART, text)
    return [p[1:-1] if p[:1] in "\"'" else p for p in parts]


def _scan_value(rest: str, depth: int, in_string: str | None):
    """Bracket depth and open multi-line string after scanning ``rest``."""
    i = 0
    while i < len(rest):
        if in_string:
            j = rest.find(in_string, i)
            if j < 0:
                return depth, in_string
            i, in_string = j + 3, None
            continue
        ch = rest[i]
        if rest.startswith('"""', i) or rest.startswith("'''", i):
            in_string = rest[i : i + 3]
            i += 3
        elif ch == '"':
            i += 1
            while i < len(rest) and rest[i] != '"':
                i += 2 if rest[i] == "\\" else 1
            i += 1
        elif ch == "'":
            j = rest.find("'", i + 1)
            i = len(rest) if j < 0 else j + 1
        elif ch == "#":
            break
        else:
            if ch in "[{":
                depth += 1
            elif ch in "]}":
                depth -= 1
            i += 1
    return max(depth, 0), in_string


def key_lines(text: str) -> dict[str, int]:
    """Map every key path of a TOML text to its (1-based) line.

    Paths are dotted, with array-of-tables indices: ``material.nu``,
    ``analysis[1].n_modes``, ``geometry`` (the table header's line).
    Keys inside inline tables and the elements of arrays map to the line
    of the key that holds them (see :func:`line_of`).
    """
    lines: dict[str, int] = {}
    counts: dict[str, int] = {}
    current = ""
    depth, in_string = 0, None

    def resolve(parts):
        path = ""
        for p in parts:
            path = f"{path}.{p}" if path else p
            if path in counts:
                path = f"{path}[{counts[path] - 1}]"
        return path

    for no, line in enumerate(text.splitlines(), start=1):
        if in_string or depth:
            depth, in_string = _scan_value(line, depth, in_string)
            continue
        m = _HEADER_RE.match(line)
        if m:
            parts = _split_dotted(m.group(2))
            parent = resolve(parts[:-1])
            base = f"{parent}.{parts[-1]}" if parent else parts[-1]
            if m.group(1) == "[[":
                counts[base] = counts.get(base, 0) + 1
                current = f"{base}[{counts[base] - 1}]"
                lines.setdefault(base, no)
            else:
                current = base
            lines.setdefault(current, no)
            continue
        m = _KEY_RE.match(line)
        if m:
            parts = _split_dotted(m.group(1))
            path = current
            for p in parts:
                path = f"{path}.{p}" if path else p
                lines.setdefault(path, no)
            depth, in_string = _scan_value(line[m.end():], 0, None)
    return lines


def line_of(lines: dict[str, int], path: str) -> int | None:
    """Line of ``path``, or of its nearest parent that has one."""
    while path:
        if path in lines:
            return lines[path]
        m = re.match(r"^(.*)(\[\d+\]|\.[^.\[\]]+)$", path)
        if not m:
            break
        path = m.group(1)
    return None


@dataclass
class Source:
    """A model file's name, text and key lines: makes located errors."""

    name: str
    text: str = ""
    lines: dict = field(default_factory=dict)

    def _located(self, path: str, message: str) -> str:
        line = line_of(self.lines, path) if path else None
        where = f"{self.name}:{line}" if line else self.name
        return f"{where}: {path}: {message}" if path else f"{where}: {message}"

    def error(self, path: str, message: str) -> ModelFileError:
        return ModelFileError(self._located(path, message))

    def failure(self, path: str, message: str) -> AnalysisFailure:
        """A run-time failure of the analysis at ``path`` (exit status 1), located like an error."""
        return AnalysisFailure(self._located(path, message))


#: the largest model file read [bytes]; a model is a few kB, its meshes live in their own files
MAX_MODEL_BYTES = 16 << 20


def parse(path) -> tuple[dict, Source]:
    """Read and parse a model file: (document, source). Only a regular file of at most
    ``MAX_MODEL_BYTES`` is read (a device such as /dev/zero would be read forever, a FIFO
    would hang); a UTF-8 byte-order mark is skipped."""

    from ..io import unreadable

    path = Path(path)
    why = unreadable(path)
    if why is not None:
        what = "model file " if why == "does not exist" or why.startswith("cannot") else ""
        allowed = "" if what else "; allowed: a TOML model file"
        raise ModelFileError(f"{path}: {what}{why}{allowed}")
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_MODEL_BYTES + 1)
        if len(data) > MAX_MODEL_BYTES:
            raise ModelFileError(f"{path}: model file larger than {MAX_MODEL_BYTES >> 20} MB; allowed: a TOML model "
                                 "file (meshes belong in their own files)")
        text = data.decode("utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{path}: model file cannot be read ({type(exc).__name__}: {exc})") from None
    return parse_text(text, str(path))


def parse_text(text: str, name: str = "<model>") -> tuple[dict, Source]:
    text = text.removeprefix("\ufeff")
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise ModelFileError(f"{name}: arrays or tables nested too deeply; allowed: a model file's few levels") \
            from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        where = f"{name}:{m.group(1)}" if m else name
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg) + (f" (column {m.group(2)})" if m else "")
        raise ModelFileError(f"{where}: malformed TOML: {msg}") from None
    return doc, Source(name, text, key_lines(text))
