"""Plain CSV polar tables: a header line naming the columns, then one row per angle.

Accepted layout::

    # any number of comment lines starting with '#'
    alpha_deg, cl, cd, cm
    -10.0, -0.80, 0.0120, -0.05
    ...

Columns are found by name (case-insensitive): the angle as ``alpha_deg`` or
``alpha`` (also ``aoa_deg`` / ``aoa``; ``alpha_rad`` declares radians, converted),
``cl``, ``cd`` and optionally ``cm``;
other columns are ignored. Fields are separated by commas if the header has
any, else by whitespace. A CSV table carries no Reynolds number: pass ``re``.
"""

from __future__ import annotations

import os

import numpy as np

from rotoropt.errors import InputError
from rotoropt.formats.polarformat import ALPHA_NAMES, check_duplicates
from rotoropt.formats.textfile import TextFile, is_number, load_text, parse_float, unquote
from rotoropt.polars.table import Airfoil, Polar

__all__ = ["read_csv_polar", "read_csv_text"]


def read_csv_polar(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    re: float | None = None,
    duplicates: str = "drop",
) -> Airfoil:
    """Read a CSV polar table.

    Parameters
    ----------
    path
        The CSV file.
    name
        Airfoil name; default the file stem.
    re
        Reynolds number (absolute) of the table, or ``None`` if unknown.
    duplicates
        ``"drop"`` removes rows that exactly repeat the previous row (with a
        note); ``"error"`` refuses them.

    Returns
    -------
    Airfoil
        One table; ``cm`` is ``None`` without a ``cm`` column.

    Raises
    ------
    InputError
        For an unreadable file, a missing column, a row with the wrong number
        of fields, a value that is not a number, or a table
        :class:`~rotoropt.polars.table.Polar` refuses (NaN, alpha not increasing,
        cd < 0 ...), always naming the file and line.
    """
    return read_csv_text(load_text(path), name=name, re=re, duplicates=duplicates)


def _split(line: str, sep: str | None) -> list[str]:
    return [unquote(f.strip()).strip() for f in line.split(sep)]


def read_csv_text(
    text: TextFile, *, name: str | None, re: float | None, duplicates: str
) -> Airfoil:
    """:func:`read_csv_polar` of a file already loaded (:func:`~rotoropt.formats.textfile.load_text`)."""
    src = text.source
    check_duplicates(duplicates)
    content = [
        (i + 1, line.split("#", 1)[0].strip())
        for i, line in enumerate(text.lines)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    content = [(n, s) for n, s in content if s]
    if not content:
        raise InputError("no header line and no data (only comments)", source=src)
    head_line, head = content[0]
    sep = "," if "," in head else None
    names = [nm.lower() for nm in _split(head, sep)]
    if all(is_number(nm) for nm in names if nm):
        raise InputError("the first line must be a header naming the columns "
                         "(alpha_deg, cl, cd[, cm]), found numbers", source=src, row=head_line,
                         field="header", value=head[:60])
    for nm in names:
        if names.count(nm) > 1:
            raise InputError("column name given twice", source=src, row=head_line, field=nm)
    alpha_col = next((names.index(a) for a in ALPHA_NAMES if a in names), None)
    radians = alpha_col is None and "alpha_rad" in names
    if radians:  # declared radians: converted to the degrees every polar is kept in
        alpha_col = names.index("alpha_rad")
    if alpha_col is None:
        raise InputError("missing column alpha_deg (or alpha) in the header", source=src,
                         row=head_line, field="alpha_deg", value=head[:60])
    cols = {"alpha": alpha_col}
    for key in ("cl", "cd"):
        if key not in names:
            raise InputError(f"missing column {key} in the header", source=src, row=head_line,
                             field=key, value=head[:60])
        cols[key] = names.index(key)
    if "cm" in names:
        cols["cm"] = names.index("cm")

    data: dict[str, list[float]] = {key: [] for key in cols}
    rows: list[int] = []
    for lineno, s in content[1:]:
        fields = _split(s, sep)
        if len(fields) != len(names):
            raise InputError(f"row has {len(fields)} fields but the header names {len(names)}",
                             source=src, row=lineno, field="columns", value=len(fields))
        for key, j in cols.items():
            tok = fields[j]
            if not tok:
                raise InputError("empty value", source=src, row=lineno, field=names[j])
            data[key].append(parse_float(tok, source=src, row=lineno, field=names[j]))
        rows.append(lineno)
    if not rows:
        raise InputError("no data rows after the header", source=src, row=head_line)

    cm = np.asarray(data["cm"]) if "cm" in data else None
    if radians:
        data["alpha"] = list(np.degrees(data["alpha"]))
    polar, notes = Polar.from_rows(
        np.asarray(data["alpha"]), np.asarray(data["cl"]), np.asarray(data["cd"]), cm,
        re=re, source=src, rows=tuple(rows), duplicates=duplicates,
    )
    return Airfoil(
        name=name if name is not None else text.path.stem,
        polars=(polar,),
        source=src,
        notes=tuple(text.notes) + tuple(notes),
    )
