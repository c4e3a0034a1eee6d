"""Line-oriented text input files: loading, tokens, numbers, keyword lines.

AeroDyn, OpenFAST, ROSCO and CSV files are all read line by line. The helpers here
exist so that every reader reports a missing, empty or binary file, and a value
that is not a number, in the same words, always naming the file and the 1-based
line; :func:`keyword_line` writes the ``VALUE  KEYWORD  - comment`` lines of the
files rotoropt writes for AeroDyn and OpenFAST.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from rotoropt.errors import InputError
from rotoropt.files.inputfile import read_input_bytes

__all__ = [
    "BOOL_WORDS",
    "ContentLines",
    "TextFile",
    "is_integer",
    "is_number",
    "keyword_line",
    "keyword_of",
    "load_text",
    "parse_float",
    "parse_int",
    "split_tokens",
    "unquote",
]

# A plain decimal or Fortran number ("1.5", "-.5", "1e-3", "1.0D+00"). Python's
# float() alone would also take "1_000" and " infinity", which no polar tool
# writes; NaN / Inf are matched separately so the table check can name them.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?")
_INTEGER = re.compile(r"[+-]?\d+")
_NONFINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}
# Quote-aware tokens: AeroDyn values may be quoted ("DEFAULT", "my file.txt") or
# be an @-reference to another file (@"coords.txt").
# A keyword: what AeroDyn writes after the value on a ``VALUE KEYWORD ! comment`` line.
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_TOKEN = re.compile(r"""@?"[^"]*"|@?'[^']*'|\S+""")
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


def is_integer(token: str) -> bool:
    """True for a whole number written as such (``"200"``, ``"-3"``; not ``"200.0"``)."""
    return bool(_INTEGER.fullmatch(token))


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
    if not is_integer(t):
        raise InputError("must be a whole number", source=source, row=row, field=field,
                         value=token)
    value = int(t)
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum}", source=source, row=row, field=field,
                         value=value)
    return value


def keyword_of(tokens: list[str]) -> str | None:
    """The lower-case keyword of a ``VALUE KEYWORD ...`` line, or ``None`` for a data row."""
    if len(tokens) >= 2 and _IDENT.fullmatch(tokens[1]) and not is_number(tokens[1]):
        return tokens[1].lower()
    return None


class ContentLines:
    """Walks a file's content lines (not blank, not a comment), keeping line numbers.

    ``start`` is the index of the first line to look at; ``comment`` the prefix of a
    comment line (``None``: only blank lines are skipped).
    """

    def __init__(self, text: TextFile, start: int = 0, comment: str | None = "!") -> None:
        self.text = text
        self.pos = start
        self.comment = comment

    def next(self) -> tuple[int, str] | None:
        """The next content line as ``(line_number, stripped_text)``, or ``None`` at EOF."""
        lines = self.text.lines
        while self.pos < len(lines):
            i = self.pos
            self.pos += 1
            s = lines[i].strip()
            if not s or (self.comment and s.startswith(self.comment)):
                continue
            return i + 1, s
        return None

    def peek(self) -> tuple[int, str] | None:
        pos = self.pos
        item = self.next()
        self.pos = pos
        return item

    def rest(self) -> list[int]:
        """Line numbers of the content lines left (read to the end)."""
        out = []
        while (item := self.next()) is not None:
            out.append(item[0])
        return out


#: The Fortran logical spellings AeroDyn and OpenFAST accept (lower case), and their value.
BOOL_WORDS = {"true": True, "t": True, ".true.": True,
              "false": False, "f": False, ".false.": False}


def keyword_line(value: str, key: str, text: str, *, widths: tuple[int, int] = (24, 12),
                 mark: str = "-") -> str:
    """One ``VALUE  KEY  - text`` line of an AeroDyn / OpenFAST input file.

    ``widths`` are the padded widths of the value and the key; ``mark`` separates the
    key from its description (``-`` in OpenFAST files, ``!`` in AirfoilInfo files).
    """
    return f"{value:<{widths[0]}s} {key:<{widths[1]}s} {mark} {text}"
