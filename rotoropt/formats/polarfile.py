"""Polar files of any supported format, and the text handling the polar readers share.

:func:`read_polar_file` is the one entry point the rest of rotoropt uses for a
user's polar: it picks the CSV or AeroDyn (v15 / v13) reader from the file's
extension and content, and refuses anything else with one clear
:class:`~rotoropt.errors.InputError`.

The helpers below (:func:`load_text`, :func:`split_tokens`, :func:`parse_float`,
:func:`parse_int`) exist so that every reader reports a missing, empty or
binary file, and a value that is not a number, in the same words, always naming
the file and the 1-based line.
"""

from __future__ import annotations

import os
import re as _re
from dataclasses import dataclass
from pathlib import Path

from rotoropt.errors import InputError
from rotoropt.polars.table import Airfoil

__all__ = [
    "ALPHA_NAMES",
    "TextFile",
    "detect_polar_format",
    "find_v13_table_count_line",
    "is_number",
    "load_text",
    "looks_like_csv_header",
    "parse_float",
    "parse_int",
    "read_polar_file",
    "split_tokens",
    "unquote",
]

# A plain decimal or Fortran number ("1.5", "-.5", "1e-3", "1.0D+00"). Python's
# float() alone would also take "1_000" and " infinity", which no polar tool
# writes; NaN / Inf are matched separately so the table check can name them.
_NUMBER = _re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?")
_INTEGER = _re.compile(r"[+-]?\d+")
_NONFINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}
# Quote-aware tokens: AeroDyn values may be quoted ("DEFAULT", "my file.txt") or
# be an @-reference to another file (@"coords.txt").
_TOKEN = _re.compile(r"""@?"[^"]*"|@?'[^']*'|\S+""")
# Control characters that never occur in a text polar; used to tell a Latin-1
# text file (a degree sign in a comment) from binary data.
_BINARY_BYTES = bytes(range(0x00, 0x09)) + bytes([0x0B]) + bytes(range(0x0E, 0x20)) + b"\x7f"


@dataclass(frozen=True)
class TextFile:
    """A text file split into lines, ready for a line-oriented reader.

    Parameters
    ----------
    source
        The path as the caller gave it; every message names it.
    path
        The same path as a :class:`~pathlib.Path`.
    lines
        The lines without their end-of-line characters; ``lines[i]`` is line
        ``i + 1``.
    notes
        Things noticed while decoding (e.g. a Latin-1 file).
    """

    source: str
    path: Path
    lines: tuple[str, ...]
    notes: tuple[str, ...] = ()


def load_text(path: str | os.PathLike[str]) -> TextFile:
    """Read a text file, refusing missing, empty and binary files.

    Parameters
    ----------
    path
        File to read.

    Returns
    -------
    TextFile
        The decoded lines.

    Raises
    ------
    InputError
        If the file does not exist, cannot be read, is empty or is binary.
    """
    p = Path(path)
    source = os.fspath(path)
    from rotoropt.files.inputfile import read_input_bytes

    raw = read_input_bytes(p, source)  # regular files of sane size only
    if not raw.strip():
        raise InputError("file is empty", source=source)
    notes: list[str] = []
    if b"\x00" in raw:
        line = raw[: raw.index(b"\x00")].count(b"\n") + 1
        raise InputError("binary file (contains NUL bytes), expected a text file",
                         source=source, row=line)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        # Old polar files are often Latin-1 (a degree sign in a comment). Accept
        # that, but only if there are no control bytes that mark binary data.
        bad = next((i for i, b in enumerate(raw) if b in _BINARY_BYTES), None)
        if bad is not None:
            line = raw[:bad].count(b"\n") + 1
            raise InputError("binary file (control bytes, not UTF-8 text), expected a text file",
                             source=source, row=line, value=raw[bad:bad + 1]) from exc
        text = raw.decode("latin-1")
        notes.append(f"{source}: not UTF-8, read as Latin-1")
    else:
        bad = next((i for i, ch in enumerate(text) if ord(ch) < 0x20 and ch not in "\t\n\r\f"),
                   None)
        if bad is not None:
            line = text[:bad].count("\n") + 1
            raise InputError("binary file (control characters), expected a text file",
                             source=source, row=line, value=text[bad])
    # Split on \r\n, \r and \n only: str.splitlines() also splits on form feeds
    # and Unicode separators, which would shift the line numbers in messages.
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    return TextFile(source=source, path=p, lines=tuple(lines), notes=tuple(notes))


def split_tokens(text: str) -> list[str]:
    """Split a line on whitespace, keeping quoted strings (and ``@"file"``) whole."""
    return _TOKEN.findall(text)


def unquote(token: str) -> str:
    """``'"DEFAULT"'`` → ``'DEFAULT'``; unquoted tokens are returned unchanged."""
    if len(token) >= 2 and token[0] == token[-1] and token[0] in "\"'":
        return token[1:-1]
    return token


def is_number(token: str) -> bool:
    """True for a decimal / Fortran number and for NaN or Inf spelled out."""
    t = unquote(token)
    return bool(_NUMBER.fullmatch(t)) or t.lower() in _NONFINITE


def parse_float(token: str, *, source: str, row: int | None, field: str) -> float:
    """A number from a file, or an :class:`InputError` naming file, line and field.

    NaN and Inf are returned as such (the polar and blade checks report them
    with the column name); anything else that is not a number is refused here.
    """
    t = unquote(token)
    if _NUMBER.fullmatch(t):
        return float(t.replace("d", "e").replace("D", "e"))
    if t.lower() in _NONFINITE:
        return float(t)
    raise InputError("not a number", source=source, row=row, field=field, value=token)


def parse_int(token: str, *, source: str, row: int | None, field: str,
              minimum: int | None = None) -> int:
    """A whole number from a file (``"200"``; not ``"200.0"``, which AeroDyn refuses)."""
    t = unquote(token)
    if not _INTEGER.fullmatch(t):
        raise InputError("must be a whole number", source=source, row=row, field=field,
                         value=token)
    value = int(t)
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum}", source=source, row=row, field=field,
                         value=value)
    return value


# --------------------------------------------------------------------------- format sniffing

ALPHA_NAMES = ("alpha_deg", "alpha", "aoa_deg", "aoa")


def _csv_header_names(line: str) -> list[str]:
    sep = "," if "," in line else None
    return [unquote(f.strip()).strip().lower() for f in line.split(sep)]


def looks_like_csv_header(line: str) -> bool:
    """True if ``line`` names an angle column and ``cl`` and ``cd`` columns."""
    names = _csv_header_names(line)
    return any(a in names for a in ALPHA_NAMES) and "cl" in names and "cd" in names


def detect_polar_format(text: TextFile) -> str | None:
    """Guess the format of a polar file from its content.

    Returns
    -------
    str or None
        ``"aerodyn15"`` if a ``NumTabs`` or ``NumAlf`` keyword line is present,
        ``"aerodyn13"`` if a "Number of airfoil tables" line (lines 3-6) or an
        ``EOT`` line is present, ``"csv"`` if the first non-comment line is a
        header naming alpha, cl and cd, else ``None``.
    """
    lines = text.lines
    for line in lines:
        s = line.strip()
        if not s or s.startswith("!"):
            continue
        toks = split_tokens(s)
        if len(toks) >= 2 and toks[1].lower() in ("numtabs", "numalf"):
            return "aerodyn15"
    if find_v13_table_count_line(lines) is not None:
        return "aerodyn13"
    if any(line.strip().upper() == "EOT" for line in lines):
        return "aerodyn13"
    first = next((ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")), "")
    if looks_like_csv_header(first):
        return "csv"
    return None


def find_v13_table_count_line(lines: tuple[str, ...] | list[str]) -> int | None:
    """Index of the v13 "N  Number of airfoil tables" line, or ``None``.

    AeroDyn v13 files start with free-text title lines (the NREL 5-MW files
    have three, older ones two), so the line is found by content: among lines
    3-6, the first whose first token is a whole number and whose text mentions
    "table".
    """
    for i in range(2, min(6, len(lines))):
        toks = lines[i].split()
        if toks and _INTEGER.fullmatch(toks[0]) and "table" in lines[i].lower():
            return i
    return None


# --------------------------------------------------------------------------- dispatcher


def read_polar_file(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    duplicates: str = "drop",
    re: float | None = None,
) -> Airfoil:
    """Read a polar file in any supported format.

    ``.csv`` files go to :func:`~rotoropt.formats.csvpolar.read_csv_polar`;
    anything else is recognised by content (AeroDyn v15, AeroDyn v13, or a
    CSV-style table with a header line).

    Parameters
    ----------
    path
        The polar file.
    name
        Airfoil name; default the file stem.
    duplicates
        ``"drop"`` (default) removes exact duplicate rows with a note;
        ``"error"`` refuses them.
    re
        Reynolds number (absolute) for a CSV table, which carries none.
        AeroDyn files carry their own, so giving one for them is an error.

    Returns
    -------
    Airfoil

    Raises
    ------
    InputError
        For an unreadable file, an unknown format or any bad value.
    """
    # Imported here, not at the top: both readers import this module's helpers.
    from rotoropt.formats.aerodyn import _read_v13_text, _read_v15_text
    from rotoropt.formats.csvpolar import _read_csv_text

    text = load_text(path)
    if Path(path).suffix.lower() == ".csv":
        fmt = "csv"
    else:
        fmt = detect_polar_format(text)
    if fmt is None:
        raise InputError(
            "unknown polar format: expected an AeroDyn v15 file (NumTabs / NumAlf keywords), "
            "an AeroDyn v13 file ('Number of airfoil tables' line) or a CSV table with a "
            "header naming alpha_deg, cl, cd",
            source=text.source,
        )
    if fmt == "csv":
        return _read_csv_text(text, name=name, re=re, duplicates=duplicates)
    if re is not None:
        raise InputError("an AeroDyn polar carries its own Reynolds numbers; do not pass re",
                         source=text.source, field="re", value=re)
    if fmt == "aerodyn15":
        return _read_v15_text(text, name=name, duplicates=duplicates)
    return _read_v13_text(text, name=name, duplicates=duplicates)
