"""What the polar readers share above plain text: which format a file holds, and the
duplicate-row option.

:func:`detect_polar_format` tells AeroDyn v15, AeroDyn v13 and CSV polars apart by
content; :func:`~rotoropt.formats.polarfile.read_polar_file` and
:func:`~rotoropt.formats.aerodyn_polar.read_aerodyn_polar` dispatch on it.
"""

from __future__ import annotations

from rotoropt.errors import InputError
from rotoropt.formats.textfile import TextFile, is_integer, keyword_of, split_tokens, unquote

__all__ = [
    "ALPHA_NAMES",
    "DUPLICATES",
    "check_duplicates",
    "detect_polar_format",
    "find_v13_table_count_line",
    "looks_like_csv_header",
]

#: Accepted values of the readers' ``duplicates`` option.
DUPLICATES = ("drop", "error")


def check_duplicates(duplicates: str) -> None:
    """Refuse a ``duplicates`` option other than ``"drop"`` or ``"error"``."""
    if duplicates not in DUPLICATES:
        raise InputError("duplicates must be 'drop' or 'error'", field="duplicates",
                         value=duplicates)


#: Header names of the angle column of a CSV polar (degrees), in order of preference.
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
        if keyword_of(toks) in ("numtabs", "numalf"):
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
        if toks and is_integer(toks[0]) and "table" in lines[i].lower():
            return i
    return None
