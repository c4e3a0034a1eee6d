"""AeroDyn airfoil polars: the v15 AirfoilInfo format (read and written) and the older v13 format.

AeroDyn v15 files are keyword files: each setting is a line ``VALUE  KEYWORD
! comment`` (value first), and lines starting with ``!`` are comments. A file
has a short header (``InterpOrd``, ``NonDimArea``, ``NumCoords``, ``BL_file``,
``NumTabs``), then per table ``Re`` (in millions), ``Ctrl`` / ``UserProp``,
``InclUAdata`` (and, if true, about 30 unsteady-aerodynamics keywords this
package does not use), ``NumAlf`` and ``NumAlf`` rows ``alpha cl cd [cm ...]``.

AeroDyn v13 files are positional: free-text title lines, ``N  Number of airfoil
tables``, then per table nine numeric header lines (Re in millions, control
setting, stall angle, zero-Cn angle, Cn slope, Cn at +stall, Cn at -stall,
alpha at minimum Cd, minimum Cd) and rows up to a line ``EOT``.

Every problem is raised as an :class:`~rotoropt.errors.InputError` naming the
file, the 1-based line and the field; the table checks themselves (finite,
increasing alpha, cd >= 0) are :class:`~rotoropt.polars.table.Polar`'s, fed with the
line number of each row so its messages point into the file.
"""

from __future__ import annotations

import os
from decimal import Decimal
from pathlib import Path

import numpy as np

from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.formats.polarformat import (
    check_duplicates,
    detect_polar_format,
    find_v13_table_count_line,
)
from rotoropt.formats.textfile import (
    BOOL_WORDS,
    ContentLines,
    TextFile,
    is_number,
    keyword_line,
    keyword_of,
    load_text,
    parse_float,
    parse_int,
    split_tokens,
    unquote,
)
from rotoropt.polars.table import Airfoil, Polar

__all__ = [
    "read_aerodyn_polar",
    "read_aerodyn_v13",
    "read_aerodyn_v15",
    "read_v13_text",
    "read_v15_text",
    "write_aerodyn_v15",
]

_COLUMNS = ("alpha", "cl", "cd", "cm")
# Keywords that open or belong to a v15 table: meeting one while rows are still
# expected means the table has fewer rows than its NumAlf says.
_TABLE_KEYS = frozenset({"re", "ctrl", "userprop", "incluadata", "numalf", "numtabs"})


def _reynolds(token: str, *, source: str, row: int, field: str = "Re") -> float:
    """Absolute Re from a value in millions.

    Scaled as a decimal, not as ``float * 1e6``: ``float(Decimal(t) * 10**6)`` is
    the double nearest to the written number, which is what makes
    :func:`write_aerodyn_v15` → reader round trips exact for any Re.
    """
    t = unquote(token)
    value = parse_float(t, source=source, row=row, field=field)
    if not (np.isfinite(value) and value > 0.0):
        raise InputError("Reynolds number must be a positive number (in millions)",
                         source=source, row=row, field=field, value=token)
    return float(Decimal(t.replace("d", "e").replace("D", "e")).scaleb(6))


def _millions_text(re_abs: float) -> str:
    """Re / 1e6 as an exact decimal string (the inverse of :func:`_reynolds`)."""
    d = Decimal(repr(float(re_abs))).scaleb(-6).normalize()
    return format(d, "f")


def _data_row(
    tokens: list[str],
    *,
    lineno: int,
    source: str,
    width: int | None,
    hint: str = "",
) -> list[float]:
    """Parse ``alpha cl cd [cm]`` from one row; extra columns are checked for count only.

    ``width`` is the column count of the table's first row (``None`` for the
    first row itself): a row with a different count is refused, since a short
    row usually means a value went missing and silently dropping ``cm`` for
    the whole table would hide that.
    """
    n = len(tokens)
    if n < 3:
        raise InputError(f"a data row needs at least 3 columns (alpha cl cd), found {n}{hint}",
                         source=source, row=lineno, field="columns", value=n)
    values = []
    for tok, col in zip(tokens[:4], _COLUMNS):
        # Numbers first: a stray keyword or header line is better named by its
        # text than by its column count.
        if not is_number(tok):
            raise InputError(f"not a number{hint}", source=source, row=lineno, field=col,
                             value=tok)
        values.append(parse_float(tok, source=source, row=lineno, field=col))
    if width is not None and n != width:
        raise InputError(f"row has {n} columns but the table's first row has {width}{hint}",
                         source=source, row=lineno, field="columns", value=n)
    return values


def _build_polar(
    rows: list[list[float]],
    lines: list[int],
    *,
    re_abs: float | None,
    source: str,
    duplicates: str,
) -> tuple[Polar, list[str]]:
    data = np.array(rows, dtype=float)[:, :4]
    cm = data[:, 3] if data.shape[1] >= 4 else None
    polar, pnotes = Polar.from_rows(data[:, 0], data[:, 1], data[:, 2], cm, re=re_abs,
                                    source=source, rows=tuple(lines), duplicates=duplicates)
    return polar, pnotes


def _check_reynolds_unique(re_rows: list[tuple[float, int, str | None]], source: str) -> None:
    seen: dict[float, tuple[int, str | None]] = {}
    for re_abs, row, ctrl in re_rows:
        if re_abs in seen:
            first_row, first_ctrl = seen[re_abs]
            why = "two tables have the same Reynolds number"
            if ctrl != first_ctrl:
                why += (" (tables that differ only by Ctrl / UserProp are not supported: "
                        "rotoropt interpolates polars in Re only)")
            raise InputError(f"{why}; the other one is at line {first_row}", source=source,
                             row=row, field="Re", value=re_abs)
        seen[re_abs] = (row, ctrl)


# --------------------------------------------------------------------------- v15 polars


def read_aerodyn_v15(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    duplicates: str = "drop",
) -> Airfoil:
    """Read an AeroDyn v15 AirfoilInfo polar file.

    Parameters
    ----------
    path
        The ``.dat`` file.
    name
        Airfoil name; default the file stem.
    duplicates
        ``"drop"`` removes rows that exactly repeat the previous row (with a
        note in :attr:`Airfoil.notes`); ``"error"`` refuses them.

    Returns
    -------
    Airfoil
        One :class:`Polar` per table, Re absolute (the file's value × 1e6).
        ``relative_thickness`` comes from an optional ``RelThickness`` keyword,
        else ``None``. ``cm`` is ``None`` for a table with only 3 columns.

    Notes
    -----
    A ``NumCoords`` value ``@"file"`` refers to a coordinates file, which is not
    read; an integer N > 0 means N coordinate rows follow, which are skipped.
    The unsteady-aerodynamics keywords after ``InclUAdata = True`` are skipped.
    """
    check_duplicates(duplicates)
    return read_v15_text(load_text(path), name=name, duplicates=duplicates)


def read_v15_text(text: TextFile, *, name: str | None, duplicates: str) -> Airfoil:
    """:func:`read_aerodyn_v15` of a file already loaded (:func:`~rotoropt.formats.textfile.load_text`)."""
    check_duplicates(duplicates)
    src = text.source
    cur = ContentLines(text)
    notes: list[str] = list(text.notes)

    # Header: keyword lines up to NumTabs.
    header: dict[str, tuple[str, int]] = {}
    while True:
        item = cur.next()
        if item is None:
            raise InputError("missing keyword NumTabs (the number of tables)", source=src,
                             field="NumTabs")
        lineno, s = item
        toks = split_tokens(s)
        key = keyword_of(toks)
        if key is None or key in _TABLE_KEYS - {"numtabs"}:
            raise InputError(
                "missing keyword NumTabs: expected the header keywords (InterpOrd, NonDimArea, "
                "NumCoords, BL_file, NumTabs) before the tables",
                source=src, row=lineno, field="NumTabs", value=s[:60],
            )
        if key in header:
            raise InputError(f"keyword {toks[1]} given twice (first at line {header[key][1]})",
                             source=src, row=lineno, field=toks[1])
        header[key] = (toks[0], lineno)
        if key == "numcoords":
            _skip_coordinates(cur, toks[0], lineno, src)
        if key == "numtabs":
            break
    n_tabs = parse_int(header["numtabs"][0], source=src, row=header["numtabs"][1],
                       field="NumTabs", minimum=1)
    rel_thickness = _relative_thickness(header.get("relthickness"), src)

    polars: list[Polar] = []
    re_rows: list[tuple[float, int, str | None]] = []
    for k in range(1, n_tabs + 1):
        tsrc = src if n_tabs == 1 else f"{src} [table {k}]"
        keys: dict[str, tuple[str, int]] = {}
        while True:
            item = cur.next()
            if item is None:
                raise InputError(f"missing keyword NumAlf in table {k} of {n_tabs}",
                                 source=src, field="NumAlf")
            lineno, s = item
            toks = split_tokens(s)
            key = keyword_of(toks)
            if key is None:
                if k > 1 and not keys:
                    raise InputError(
                        f"more data rows than NumAlf in table {k - 1} (expected the keywords "
                        f"of table {k} here)",
                        source=src, row=lineno, field="NumAlf", value=s[:60],
                    )
                raise InputError(f"missing keyword NumAlf before the data rows of table {k}",
                                 source=src, row=lineno, field="NumAlf", value=s[:60])
            if key == "numalf":
                keys[key] = (toks[0], lineno)
                break
            if key == "re" and "re" in keys:
                raise InputError(
                    f"missing keyword NumAlf in table {k}: a new table starts at this line",
                    source=src, row=lineno, field="NumAlf",
                )
            if key in _TABLE_KEYS and key in keys:
                raise InputError(f"keyword {toks[1]} given twice in table {k}", source=src,
                                 row=lineno, field=toks[1])
            # Unsteady-aero keywords (alpha0 ... filtCutOff) are stored but not used.
            keys.setdefault(key, (toks[0], lineno))

        if "re" not in keys:
            raise InputError(f"missing keyword Re in table {k}", source=src,
                             row=keys["numalf"][1], field="Re")
        re_tok, re_line = keys["re"]
        re_abs = _reynolds(re_tok, source=src, row=re_line)
        if "incluadata" in keys:
            ua_tok, ua_line = keys["incluadata"]
            if unquote(ua_tok).lower() not in BOOL_WORDS:
                raise InputError("InclUAdata must be True or False", source=src, row=ua_line,
                                 field="InclUAdata", value=ua_tok)
        ctrl = keys.get("userprop", keys.get("ctrl", ("0", 0)))
        if ctrl[1]:
            parse_float(ctrl[0], source=src, row=ctrl[1], field="UserProp")
        re_rows.append((re_abs, re_line, unquote(ctrl[0])))

        n_alf_tok, n_alf_line = keys["numalf"]
        n_alf = parse_int(n_alf_tok, source=src, row=n_alf_line, field="NumAlf", minimum=1)
        rows, lines = _read_v15_rows(cur, n_alf, n_alf_line, k, src)
        polar, pnotes = _build_polar(rows, lines, re_abs=re_abs, source=tsrc,
                                     duplicates=duplicates)
        polars.append(polar)
        notes.extend(pnotes)

    return _finish_airfoil(cur, polars, notes, re_rows, src,
                           name=name if name is not None else text.path.stem,
                           relative_thickness=rel_thickness)


def _finish_airfoil(cur: ContentLines, polars: list, notes: list, re_rows: list, src: str, *,
                    name: str, relative_thickness) -> Airfoil:
    """The airfoil of a file's tables, with a note on the lines after the last table."""
    left = cur.rest()
    if left:
        # AeroDyn stops reading after the last table, so do we; but say so, since
        # rows here usually mean NumAlf is smaller than the table.
        notes.append(f"{src}: {len(left)} line(s) after the last table ignored "
                     f"(from line {left[0]})")
    _check_reynolds_unique(re_rows, src)
    return Airfoil(
        name=name,
        polars=tuple(polars),
        relative_thickness=relative_thickness,
        source=src,
        notes=tuple(notes),
    )


def _skip_coordinates(cur: ContentLines, token: str, lineno: int, src: str) -> None:
    """Skip inline coordinates after ``NumCoords``; an ``@file`` reference is not followed."""
    if token.startswith("@"):
        return
    n = parse_int(token, source=src, row=lineno, field="NumCoords", minimum=0)
    for j in range(n):
        item = cur.next()
        toks = [] if item is None else item[1].split("!", 1)[0].split()
        if item is None or len(toks) < 2 or not all(is_number(t) for t in toks[:2]):
            raise InputError(
                f"NumCoords = {n} but only {j} coordinate rows (x/c y/c) follow",
                source=src, row=lineno if item is None else item[0], field="NumCoords",
                value=n if item is None else (item[1][:60]),
            )


def _relative_thickness(entry: tuple[str, int] | None, src: str) -> float | None:
    if entry is None or unquote(entry[0]).lower() == "default":
        return None
    tc = parse_float(entry[0], source=src, row=entry[1], field="RelThickness")
    if not (np.isfinite(tc) and 0.0 < tc <= 1.0):
        raise InputError("RelThickness must be a fraction in (0, 1]", source=src, row=entry[1],
                         field="RelThickness", value=entry[0])
    return tc


def _read_v15_rows(
    cur: ContentLines, n_alf: int, n_alf_line: int, k: int, src: str
) -> tuple[list[list[float]], list[int]]:
    rows: list[list[float]] = []
    lines: list[int] = []
    width: int | None = None
    while len(rows) < n_alf:
        item = cur.next()
        if item is None or keyword_of(item[1].split()) in _TABLE_KEYS:
            where = "the file ends" if item is None else f"line {item[0]} starts new keywords"
            raise InputError(
                f"too few rows in table {k}: NumAlf = {n_alf} but {where} after {len(rows)}",
                source=src, row=n_alf_line, field="NumAlf", value=n_alf,
            )
        lineno, s = item
        toks = s.split("!", 1)[0].split()
        # A column-title line without "!" ("Alpha Cl Cd Cm", "(deg) (-) (-)") may
        # precede the rows; a line with any number in it is a row and is checked.
        if not rows and not any(is_number(t) for t in toks):
            continue
        values = _data_row(toks, lineno=lineno, source=src, width=width)
        width = len(toks)
        rows.append(values)
        lines.append(lineno)
    return rows, lines


# --------------------------------------------------------------------------- v13 polars

_V13_HEADER = (
    "Re (millions)",
    "control setting",
    "stall angle",
    "zero-Cn angle",
    "Cn slope",
    "Cn at +stall",
    "Cn at -stall",
    "alpha at minimum Cd",
    "minimum Cd",
)


def read_aerodyn_v13(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    duplicates: str = "drop",
) -> Airfoil:
    """Read an AeroDyn v13 polar file (the NREL 5-MW ``5MW_AFFiles`` format).

    Parameters
    ----------
    path
        The ``.dat`` file.
    name
        Airfoil name; default the file stem.
    duplicates
        ``"drop"`` removes rows that exactly repeat the previous row (with a
        note); ``"error"`` refuses them.

    Returns
    -------
    Airfoil
        One :class:`Polar` per table, Re absolute; relative thickness ``None``.

    Notes
    -----
    The "Number of airfoil tables" line is found by content among lines 3-6
    (the NREL 5-MW files have three title lines, not the two of the v13 guide).
    Each table is its nine numeric header lines, then rows up to ``EOT`` (or the
    end of the file for the last table).
    """
    check_duplicates(duplicates)
    return read_v13_text(load_text(path), name=name, duplicates=duplicates)


def read_v13_text(text: TextFile, *, name: str | None, duplicates: str) -> Airfoil:
    """:func:`read_aerodyn_v13` of a file already loaded (:func:`~rotoropt.formats.textfile.load_text`)."""
    check_duplicates(duplicates)
    src = text.source
    idx = find_v13_table_count_line(text.lines)
    if idx is None:
        raise InputError(
            "not an AeroDyn v13 polar: no 'N  Number of airfoil tables' line in lines 3-6",
            source=src, field="Number of airfoil tables",
        )
    ntab_line = idx + 1
    n_tabs = parse_int(text.lines[idx].split()[0], source=src, row=ntab_line,
                       field="Number of airfoil tables", minimum=1)
    # v13 has no comment syntax; only blank lines are skipped.
    cur = ContentLines(text, start=idx + 1, comment=None)
    notes: list[str] = list(text.notes)
    polars: list[Polar] = []
    re_rows: list[tuple[float, int, str | None]] = []
    hint = "; a v13 row is 'alpha cl cd [cm]' and each table ends with a line EOT"
    for k in range(1, n_tabs + 1):
        tsrc = src if n_tabs == 1 else f"{src} [table {k}]"
        head: list[tuple[str, int]] = []
        for label in _V13_HEADER:
            item = cur.next()
            if item is None:
                raise InputError(
                    f"file ends in the header of table {k} of {n_tabs} "
                    f"(expected the '{label}' line)",
                    source=src, row=ntab_line, field=label, value=n_tabs,
                )
            lineno, s = item
            toks = s.split()
            tok = toks[0]
            if len(toks) >= 3 and all(is_number(t) for t in toks[:3]):
                # v13 is positional: a missing header line would silently shift
                # every value and swallow the first row, so refuse it.
                raise InputError(
                    f"table {k}: expected the '{label}' line, found a data row "
                    "(is a header line missing?)",
                    source=src, row=lineno, field=label, value=s[:60],
                )
            if not is_number(tok):
                raise InputError(f"table {k}: expected the '{label}' line (a number first)",
                                 source=src, row=lineno, field=label, value=s[:60])
            parse_float(tok, source=src, row=lineno, field=label)
            head.append((tok, lineno))
        re_abs = _reynolds(head[0][0], source=src, row=head[0][1], field="Re")
        re_rows.append((re_abs, head[0][1], unquote(head[1][0])))

        rows: list[list[float]] = []
        lines: list[int] = []
        width: int | None = None
        ended = False
        while (item := cur.next()) is not None:
            lineno, s = item
            toks = s.split()
            if toks[0].upper().startswith("EOT"):
                ended = True
                break
            rows.append(_data_row(toks, lineno=lineno, source=src, width=width, hint=hint))
            lines.append(lineno)
            width = len(toks)
        if not ended and k < n_tabs:
            raise InputError(
                f"file ends in table {k}, but 'Number of airfoil tables' is {n_tabs} "
                "(does a table lack its EOT line?)",
                source=src, row=ntab_line, field="Number of airfoil tables", value=n_tabs,
            )
        if not rows:
            raise InputError(f"table {k} has no data rows", source=src,
                             row=head[-1][1] + 1, field="alpha")
        polar, pnotes = _build_polar(rows, lines, re_abs=re_abs, source=tsrc,
                                     duplicates=duplicates)
        polars.append(polar)
        notes.extend(pnotes)

    return _finish_airfoil(cur, polars, notes, re_rows, src,
                           name=name if name is not None else text.path.stem,
                           relative_thickness=None)


def read_aerodyn_polar(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    duplicates: str = "drop",
) -> Airfoil:
    """Read an AeroDyn polar, v15 or v13, recognised by content.

    A file with a ``NumTabs`` or ``NumAlf`` keyword line is v15; one with a
    "Number of airfoil tables" line or an ``EOT`` line is v13.

    Raises
    ------
    InputError
        If the file is neither (or anything the two readers refuse).
    """
    check_duplicates(duplicates)
    text = load_text(path)
    fmt = detect_polar_format(text)
    if fmt == "aerodyn15":
        return read_v15_text(text, name=name, duplicates=duplicates)
    if fmt == "aerodyn13":
        return read_v13_text(text, name=name, duplicates=duplicates)
    raise InputError(
        "not an AeroDyn polar: found neither v15 keywords (NumTabs, NumAlf) nor a v13 "
        "'Number of airfoil tables' line",
        source=text.source,
    )


# --------------------------------------------------------------------------- v15 writer


def write_aerodyn_v15(
    airfoil: Airfoil,
    path: str | os.PathLike[str],
    *,
    comment: str = "",
    relative_thickness: bool = False,
) -> Path:
    """Write an airfoil as an AeroDyn v15 AirfoilInfo file.

    Numbers are written with 17 significant digits and Re as an exact decimal
    in millions, so :func:`read_aerodyn_v15` gives back the same arrays and Re
    bit for bit. A table without ``cm`` is written with three columns.

    Parameters
    ----------
    airfoil
        The airfoil; every table needs a Reynolds number (AeroDyn requires one).
    path
        Output file (overwritten).
    comment
        Extra text for the comment lines at the top (may span several lines).
    relative_thickness
        Also write the airfoil's t/c as the optional ``RelThickness`` line
        after ``InterpOrd`` (where AeroDyn's AirfoilInfo looks for it; the
        reader gives it back as ``Airfoil.relative_thickness``).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    InputError
        If a table has no Reynolds number or the file cannot be written.
    """
    if not isinstance(airfoil, Airfoil):
        raise InputError("write_aerodyn_v15 needs an Airfoil", field="airfoil",
                         value=type(airfoil).__name__)
    out = Path(path)
    for k, polar in enumerate(airfoil.polars, 1):
        if polar.re is None:
            raise InputError(
                f"table {k} has no Reynolds number; AeroDyn needs one (give re= when reading "
                "a CSV polar)",
                source=airfoil.source, field="Re",
            )

    def kw(value: str, key: str, text: str) -> str:
        return keyword_line(value, key, text, widths=(24, 11), mark="!")

    lines = [
        "! ------------ AirfoilInfo v1.01.x Input File ----------------------------------",
        f"! {airfoil.name} (written by rotoropt)",
    ]
    lines += [f"! {c}" for c in comment.splitlines()] if comment else []
    lines += [
        "! ------------------------------------------------------------------------------",
        kw('"DEFAULT"', "InterpOrd", "Interpolation order for table lookup {1=linear; "
           '3=cubic spline; "default"} [default=3]'),
    ]
    if relative_thickness and airfoil.relative_thickness is not None:
        lines.append(kw(repr(float(airfoil.relative_thickness)), "RelThickness",
                        "The non-dimensional thickness of the airfoil (thickness/chord) (-)"))
    lines += [
        kw("1", "NonDimArea", "The non-dimensional area of the airfoil (area/chord^2)"),
        kw("0", "NumCoords", "The number of coordinates in the airfoil shape file"),
        kw('"unused"', "BL_file", "The file name with the boundary-layer characteristics"),
        kw(str(len(airfoil.polars)), "NumTabs", "Number of airfoil tables in this file"),
    ]
    for k, polar in enumerate(airfoil.polars, 1):
        has_cm = polar.cm is not None
        lines += [
            "! ------------------------------------------------------------------------------",
            f"! data for table {k}",
            "! ------------------------------------------------------------------------------",
            kw(_millions_text(polar.re), "Re", "Reynolds number in millions"),
            kw("0", "UserProp", "User property (control) setting"),
            kw("False", "InclUAdata", "Is unsteady aerodynamics data included in this table?"),
            "!........................................",
            "! Table of aerodynamics coefficients",
            kw(str(polar.alpha_deg.size), "NumAlf", "Number of data lines in the following table"),
            "!    Alpha      Cl      Cd" + ("        Cm" if has_cm else ""),
            "!    (deg)      (-)     (-)" + ("       (-)" if has_cm else ""),
        ]
        cols = [polar.alpha_deg, polar.cl, polar.cd] + ([polar.cm] if has_cm else [])
        # %.16e is 17 significant digits: enough to give back every double exactly.
        for row in zip(*cols):
            lines.append(" ".join(f"{float(v):24.16e}" for v in row))
    # whole or not at all, and listed in a results folder's manifest
    atomic_write_text(out, "\n".join(lines) + "\n")
    return out
