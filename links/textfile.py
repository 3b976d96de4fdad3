"""Reading the operator's text files (scenario and GNC TOML, wind-table and fence CSV): one rule for all.

``read_text`` returns the UTF-8 text of a file (``read_toml`` its parsed TOML) or raises
:class:`TextFileError` with a message that names the file (and the line, for bytes that are not
UTF-8, a NUL byte or bad TOML), so that every loader refuses a directory, a missing file, a
binary file or an oversized one the same way.
"""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path
from typing import Any


class TextFileError(ValueError):
    """A text file could not be read; the message names the file (and the line)."""


def read_text(path: Path, what: str, max_bytes: int | None = None, encoding: str = "utf-8") -> str:
    """The text of ``path`` (``what`` says what it should be, e.g. "a CSV file")."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read() if max_bytes is None else fh.read(max_bytes + 1)
    except IsADirectoryError:
        raise TextFileError(f"{path}: is a directory, expected {what}") from None
    except OSError as exc:
        raise TextFileError(f"{path}: {exc.strerror}") from None
    if max_bytes is not None and len(raw) > max_bytes:
        raise TextFileError(f"{path}: larger than {max_bytes} bytes, expected {what}")
    try:
        text = raw.decode(encoding)
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise TextFileError(f"{path}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}), expected {what}") from None
    if "\0" in text:
        line = text[:text.index("\0")].count("\n") + 1
        raise TextFileError(f"{path}:{line}: NUL byte, expected {what}")
    return text


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed TOML of ``path`` (read with :func:`read_text`); TextFileError naming the file
    (and the parser's line) if it cannot be read or is not valid TOML."""
    text = read_text(path, what)
    try:
        return tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or an integer too long to convert
        raise TextFileError(f"{path}: not valid TOML: {exc}") from None


def csv_rows(path: Path, what: str, max_bytes: int, header: tuple[str, ...]) -> list[tuple[int, list[str]]]:
    """The data rows of a CSV file as (line number, cells), blank lines skipped, after checking
    that the first line is ``header`` and every row has its number of fields; TextFileError
    naming ``file:line`` otherwise (read with :func:`read_text`, a byte-order mark dropped)."""
    path = Path(path)
    text = read_text(path, what, max_bytes, "utf-8-sig")  # a spreadsheet's BOM is not part of the header
    try:
        rows = list(csv.reader(text.splitlines()))
    except csv.Error as exc:
        raise TextFileError(f"{path}: not a CSV file: {exc}") from None
    if not rows:
        raise TextFileError(f"{path}: empty file, expected the header {','.join(header)}")
    found = tuple(cell.strip() for cell in rows[0])
    if found != header:
        raise TextFileError(f"{path}:1: header is {','.join(found)!r}, expected {','.join(header)!r}")
    out = []
    for line_no, row in enumerate(rows[1:], start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise TextFileError(f"{path}:{line_no}: {len(row)} fields, expected {len(header)}")
        out.append((line_no, row))
    return out


def shipped_or_path(name_or_path: str | Path, folder: Path, what: str) -> Path:
    """A shipped file named by its stem in ``folder`` (``default`` for ``folder/default.toml``), or
    a path to a .toml file (or to an existing file); TextFileError listing the shipped names
    otherwise (``what``: e.g. "scenario"). A folder of the same name as a shipped file (a campaign
    output ``windy/`` in the working directory) does not hide the shipped file."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.is_file():
        return path
    candidate = folder / f"{name_or_path}.toml"
    if candidate.exists():
        return candidate
    known = ", ".join(sorted(p.stem for p in folder.glob("*.toml")))
    raise TextFileError(f"unknown {what} {str(name_or_path)!r} (shipped: {known}; or give a .toml path)")
