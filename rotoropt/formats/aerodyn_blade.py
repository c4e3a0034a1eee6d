"""AeroDyn v15 blade definition files: the node table, read and written.

The file holds, after free-text title lines, ``NumBlNds`` and a table with the seven
columns every AeroDyn 15 version reads::

    BlSpn    BlCrvAC  BlSwpAC  BlCrvAng  BlTwist  BlChord  BlAFID
    (m)      (m)      (m)      (deg)     (deg)    (m)      (-)

with ``BlSpn = span − hub radius`` (AeroDyn measures along the blade from its
root), ``BlCrvAC = precurve`` (out of plane, positive downwind), ``BlSwpAC =
presweep``, ``BlCrvAng = atan(d BlCrvAC / d BlSpn)`` (deg), ``BlTwist =
twist`` (deg, positive toward feather) and ``BlAFID`` the 1-based index of the
station's airfoil in a list the caller keeps (AeroDyn's ``AFNames``).

:func:`read_aerodyn_blade` finds the columns by name, so extra columns (BlCb,
BlCenBn ...) are tolerated, and raises an :class:`~rotoropt.errors.InputError`
naming the file, line and column for anything AeroDyn would misread.
:func:`write_rotor_aerodyn_blade` writes a rotor's blade: a station blended
between two airfoils (windIO's way) gets the airfoil with the larger weight, since
AeroDyn has no blending. Numbers are written with 17 significant digits, so the
reader gives back the same doubles.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.formats.textfile import (
    ContentLines,
    is_number,
    keyword_line,
    keyword_of,
    load_text,
    parse_float,
    parse_int,
    split_tokens,
)
from rotoropt.rotor import Rotor

__all__ = [
    "AeroDynBladeTable",
    "blade_airfoil_ids",
    "read_aerodyn_blade",
    "write_aerodyn_blade",
    "write_rotor_aerodyn_blade",
]

# lower-case header name -> the column's name in AeroDyn's files, in file order
_BLADE_COLUMNS = {
    "blspn": "BlSpn",
    "blcrvac": "BlCrvAC",
    "blswpac": "BlSwpAC",
    "blcrvang": "BlCrvAng",
    "bltwist": "BlTwist",
    "blchord": "BlChord",
    "blafid": "BlAFID",
}
_UNITS = ("(m)", "(m)", "(m)", "(deg)", "(deg)", "(m)", "(-)")
_WIDTH = 24


@dataclass(frozen=True)
class AeroDynBladeTable:
    """The node table of an AeroDyn v15 blade file.

    Parameters
    ----------
    span
        BlSpn (m), measured along the blade from its root, i.e. from the hub:
        add the hub radius to get rotoropt's span from the rotor centre.
    curve_ac, sweep_ac
        BlCrvAC and BlSwpAC (m): out-of-plane and in-plane offsets of the
        aerodynamic centre.
    curve_angle_deg
        BlCrvAng (deg).
    twist_deg
        BlTwist (deg, positive toward feather).
    chord
        BlChord (m), > 0.
    af_id
        BlAFID: 1-based index into AeroDyn's list of airfoil files (int).
    source
        The file read.
    notes
        What the reader noticed (e.g. ignored lines after the node table).
    """

    span: np.ndarray
    curve_ac: np.ndarray
    sweep_ac: np.ndarray
    curve_angle_deg: np.ndarray
    twist_deg: np.ndarray
    chord: np.ndarray
    af_id: np.ndarray
    source: str = "<blade file>"
    notes: tuple[str, ...] = field(default=(), compare=False)

    @property
    def n_nodes(self) -> int:
        return int(self.span.size)


def read_aerodyn_blade(path: str | os.PathLike[str]) -> AeroDynBladeTable:
    """Read an AeroDyn v15 blade definition file.

    ``NumBlNds`` gives the number of node rows; the columns are found by their
    header names (case-insensitive), so extra columns (BlCb, BlCenBn, BlCax ...)
    are tolerated. The line after the names holds the units.

    Parameters
    ----------
    path
        The blade ``.dat`` file.

    Returns
    -------
    AeroDynBladeTable

    Raises
    ------
    InputError
        For a missing ``NumBlNds`` or column, too few or malformed rows, a
        non-finite value, span not increasing, chord <= 0 or BlAFID < 1.
    """
    text = load_text(path)
    src = text.source
    cur = ContentLines(text)
    notes: list[str] = list(text.notes)

    # Free-text title lines come first, so look for the keyword rather than
    # reading positionally; the column names must not come before it.
    n_nodes = None
    n_line = 0
    while (item := cur.next()) is not None:
        lineno, s = item
        toks = split_tokens(s)
        if keyword_of(toks) == "numblnds":
            n_nodes = parse_int(toks[0], source=src, row=lineno, field="NumBlNds", minimum=2)
            n_line = lineno
            break
        if any(t.lower() == "blspn" for t in toks):
            raise InputError("missing keyword NumBlNds before the column names", source=src,
                             row=lineno, field="NumBlNds")
    if n_nodes is None:
        raise InputError("missing keyword NumBlNds (the number of blade nodes)", source=src,
                         field="NumBlNds")

    item = cur.next()
    if item is None:
        raise InputError("the file ends before the column names (BlSpn BlCrvAC ...)",
                         source=src, row=n_line, field="BlSpn")
    names_line, s = item
    names = [t.lower() for t in s.split("!", 1)[0].split()]
    if len(set(names)) != len(names):
        dup = next(nm for nm in names if names.count(nm) > 1)
        raise InputError("column name given twice", source=src, row=names_line, field=dup)
    col: dict[str, int] = {}
    for key, label in _BLADE_COLUMNS.items():
        if key not in names:
            raise InputError(f"missing column {label} in the column names", source=src,
                             row=names_line, field=label, value=s[:80])
        col[key] = names.index(key)
    width = len(names)

    # The units line; AeroDyn reads it positionally, so a missing one would make
    # it eat the first node. Accept a numeric line as data but say so.
    item = cur.peek()
    if item is not None:
        units_toks = item[1].split()
        if units_toks and all(is_number(t) for t in units_toks):
            notes.append(f"{src}: no units line after the column names (line {item[0]} "
                         "is read as the first node)")
        else:
            cur.next()

    data: dict[str, list[float]] = {key: [] for key in _BLADE_COLUMNS}
    rows: list[int] = []
    while len(rows) < n_nodes:
        item = cur.next()
        if item is None:
            raise InputError(
                f"too few node rows: NumBlNds = {n_nodes} but the file has {len(rows)}",
                source=src, row=n_line, field="NumBlNds", value=n_nodes,
            )
        lineno, s = item
        toks = s.split("!", 1)[0].split()
        if len(toks) < width:
            raise InputError(f"row has {len(toks)} columns, the header names {width}",
                             source=src, row=lineno, field="columns", value=len(toks))
        for key, label in _BLADE_COLUMNS.items():
            tok = toks[col[key]]
            if key == "blafid":
                v = float(parse_int(tok, source=src, row=lineno, field=label))
            else:
                v = parse_float(tok, source=src, row=lineno, field=label)
            if not np.isfinite(v):
                raise InputError("not a finite number", source=src, row=lineno, field=label,
                                 value=tok)
            data[key].append(v)
        rows.append(lineno)

    left, extra_nodes = [], 0
    while (item := cur.next()) is not None:
        left.append(item[0])
        toks = item[1].split("!", 1)[0].split()
        if len(toks) >= width and all(is_number(t) for t in toks[:width]):
            extra_nodes += 1
    if extra_nodes > 1:
        # more node rows than NumBlNds says: a stale count, never read silently
        raise InputError(f"NumBlNds = {n_nodes} but {extra_nodes} more node rows follow (from "
                         f"line {left[0]}); AeroDyn would read only the first {n_nodes}: set "
                         f"NumBlNds = {n_nodes + extra_nodes} or remove the rows", source=src,
                         row=n_line, field="NumBlNds", value=n_nodes)
    if left:
        # The NREL 5-MW file has a commented-out alternative tip node after its
        # 19 rows; AeroDyn reads NumBlNds rows and stops, and so does this reader.
        notes.append(f"{src}: {len(left)} line(s) after the NumBlNds = {n_nodes} node rows "
                     f"ignored (from line {left[0]})")

    arrays = {key: np.asarray(vals, dtype=float) for key, vals in data.items()}
    span = arrays["blspn"]
    steps = np.diff(span)
    if np.any(steps <= 0.0):
        i = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        raise InputError(f"BlSpn must increase from node to node (node {i + 1})", source=src,
                         row=rows[i], field="BlSpn", value=float(span[i]))
    chord = arrays["blchord"]
    if np.any(chord <= 0.0):
        i = int(np.flatnonzero(chord <= 0.0)[0])
        raise InputError(f"chord must be > 0 (node {i + 1})", source=src, row=rows[i],
                         field="BlChord", value=float(chord[i]))
    af_id = arrays["blafid"].astype(int)
    if np.any(af_id < 1):
        i = int(np.flatnonzero(af_id < 1)[0])
        raise InputError(f"BlAFID must be >= 1, it is a 1-based airfoil index (node {i + 1})",
                         source=src, row=rows[i], field="BlAFID", value=int(af_id[i]))
    arrays["blafid"] = af_id
    for arr in arrays.values():
        arr.setflags(write=False)
    return AeroDynBladeTable(
        span=arrays["blspn"],
        curve_ac=arrays["blcrvac"],
        sweep_ac=arrays["blswpac"],
        curve_angle_deg=arrays["blcrvang"],
        twist_deg=arrays["bltwist"],
        chord=arrays["blchord"],
        af_id=arrays["blafid"],
        source=src,
        notes=tuple(notes),
    )


# --------------------------------------------------------------------------- writing


def _column(values: ArrayLike, name: str, n: int | None) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if n is not None and arr.size != n:
        raise InputError(f"{name} has {arr.size} values, expected {n} (one per node)",
                         field=name, value=arr.size)
    if not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InputError(f"{name} is not finite at node {i + 1}", field=name,
                         value=float(arr[i]))
    return arr


def write_aerodyn_blade(
    path: str | os.PathLike[str],
    *,
    bl_span: ArrayLike,
    chord: ArrayLike,
    twist_deg: ArrayLike,
    af_id: ArrayLike,
    curve_ac: ArrayLike | None = None,
    sweep_ac: ArrayLike | None = None,
    curve_angle_deg: ArrayLike | None = None,
    title: str = "",
) -> Path:
    """Write an AeroDyn v15 blade file from its columns (the file is replaced atomically).

    Parameters
    ----------
    path
        Output ``.dat`` file.
    bl_span
        BlSpn (m from the blade root), strictly increasing.
    chord, twist_deg
        BlChord (m, > 0) and BlTwist (deg).
    af_id
        BlAFID, whole numbers >= 1.
    curve_ac, sweep_ac
        BlCrvAC and BlSwpAC (m); default zero.
    curve_angle_deg
        BlCrvAng (deg); default ``atan(d curve_ac / d bl_span)``.
    title
        The free-text title line (one line; newlines are replaced by spaces).

    Returns
    -------
    Path
        The file written.
    """
    span = _column(bl_span, "BlSpn", None)
    n = span.size
    if n < 2:
        raise InputError("a blade file needs at least 2 nodes", field="BlSpn", value=n)
    if np.any(np.diff(span) <= 0):
        i = int(np.flatnonzero(np.diff(span) <= 0)[0]) + 1
        raise InputError(f"BlSpn must increase from node to node (node {i + 1})",
                         field="BlSpn", value=float(span[i]))
    c = _column(chord, "BlChord", n)
    if np.any(c <= 0):
        i = int(np.flatnonzero(c <= 0)[0])
        raise InputError(f"chord must be > 0 (node {i + 1})", field="BlChord", value=float(c[i]))
    tw = _column(twist_deg, "BlTwist", n)
    crv = np.zeros(n) if curve_ac is None else _column(curve_ac, "BlCrvAC", n)
    swp = np.zeros(n) if sweep_ac is None else _column(sweep_ac, "BlSwpAC", n)
    ang = (np.degrees(np.arctan(np.gradient(crv, span))) if curve_angle_deg is None
           else _column(curve_angle_deg, "BlCrvAng", n))
    ids = np.asarray(af_id).reshape(-1)
    if ids.size != n:
        raise InputError(f"BlAFID has {ids.size} values, expected {n} (one per node)",
                         field="BlAFID", value=ids.size)
    if not all(float(x).is_integer() and x >= 1 for x in ids):
        raise InputError("BlAFID must be whole numbers >= 1 (1-based airfoil indices)",
                         field="BlAFID", value=[x for x in ids if not x >= 1][:1] or ids[:1])
    ids = ids.astype(int)

    title = " ".join(title.split()) or "blade written by rotoropt"
    lines = [
        "------- AERODYN v15.00.* BLADE DEFINITION INPUT FILE -------------------------------------",
        title,
        "======  Blade Properties =================================================================",
        keyword_line(str(n), "NumBlNds", "Number of blade nodes used in the analysis (-)",
                     widths=(11, 11)),
        "".join(f"{name:>{_WIDTH}s}" for name in _BLADE_COLUMNS.values()),
        "".join(f"{unit:>{_WIDTH}s}" for unit in _UNITS),
    ]
    for row in zip(span, crv, swp, ang, tw, c, ids):
        # %.16e is 17 significant digits: every double reads back exactly
        lines.append("".join(f"{float(v):{_WIDTH}.16e}" for v in row[:6]) + f"{row[6]:{_WIDTH}d}")
    atomic_write_text(path, "\n".join(lines) + "\n")
    return Path(path)


def blade_airfoil_ids(rotor: Rotor) -> tuple[np.ndarray, tuple[str, ...]]:
    """BlAFID of every station and the airfoil names they index (1-based), in order of use.

    A blended station takes its largest-weight airfoil.
    """
    dominant = rotor.blade.dominant_airfoil()
    names: list[str] = []
    for nm in dominant:
        if nm not in names:
            names.append(nm)
    ids = np.array([names.index(nm) + 1 for nm in dominant], dtype=int)
    return ids, tuple(names)


def write_rotor_aerodyn_blade(rotor: Rotor, path: str | os.PathLike[str], *, title: str = ""
                              ) -> tuple[Path, tuple[str, ...]]:
    """Write a rotor's blade as an AeroDyn v15 blade file.

    Returns the path and the airfoil names in BlAFID order (AeroDyn's ``AFNames``
    list must give the polar files in that order). The names are also listed on
    the title line.
    """
    b = rotor.blade
    ids, names = blade_airfoil_ids(rotor)
    listing = ", ".join(f"{i + 1} = {nm}" for i, nm in enumerate(names))
    head = title or f"{rotor.name} blade written by rotoropt"
    write_aerodyn_blade(
        path, bl_span=b.span - rotor.hub_radius, chord=b.chord, twist_deg=b.twist_deg, af_id=ids,
        curve_ac=b.precurve, sweep_ac=b.presweep, title=f"{head}; BlAFID: {listing}",
    )
    return Path(path), names
