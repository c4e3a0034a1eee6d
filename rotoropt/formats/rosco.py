"""ROSCO rotor-performance tables (``Cp_Ct_Cq.txt``): C_P, C_T, C_Q against pitch and TSR.

The layout is the one the ROSCO toolbox writes (``write_rotor_performance`` in
``rosco/toolbox/utilities.py``, formerly ``ROSCO_toolbox/utilities.py``) and the
ROSCO controller reads by line position (``ReadCpFile`` in
``ReadSetParameters.f90``: four lines skipped, the pitch vector, one line
skipped, the TSR vector, five lines skipped, the C_P rows, four lines skipped,
the C_T rows, four lines skipped, the C_Q rows)::

    # ----- Rotor performance tables for the NAME wind turbine -----␣
    # ------------ Written on Mon-DD-YY using rotoropt ------------␣
    <blank>
    # Pitch angle vector, N entries - x axis (matrix columns) (deg)
    -1.0   0.0   1.0␣␣␣                 '{:0.4}' + 3 spaces each
    # TSR vector, M entries - y axis (matrix rows) (-)
    3.0    4.0␣␣␣␣                      '{:0.4}' + 4 spaces each
    # Wind speed vector - z axis (m/s)
    11.4␣␣␣␣                            '{:0.4}' + 4 spaces
    <blank>
    # Power coefficient
    <blank>
    0.089542   0.094392   0.099145␣␣␣   M rows of N values, '{:.6f}' + 3 spaces each
    ...
    <blank>
    <blank>
    #  Thrust coefficient               (two spaces after '#', as ROSCO writes it)
    <blank>
    M rows
    <blank>
    <blank>
    # Torque coefficient
    <blank>
    M rows
    <blank>

(``␣`` marks the trailing spaces ROSCO leaves.) ``'{:0.4}'`` is Python's
general format with four significant digits, so the pitch, TSR and wind
vectors keep four significant digits (12.345 is written 12.35 or 12.34): pick
grid values with at most four significant digits if the file must hold the
grid exactly. The matrices keep six decimals.

:func:`read_rosco_table` reads the same positions as ROSCO's controller and
checks every line on the way, so a file ROSCO would misread (a missing header
line, a table with more rows than TSR entries, a row with too few values, a
word where a number belongs) is refused with an
:class:`~rotoropt.errors.InputError` naming the file, the line and the value.
Writing a table that was read gives the same bytes back.
"""

from __future__ import annotations

import datetime
import os
import re
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.formats.textfile import load_text, parse_float

if TYPE_CHECKING:
    from rotoropt.analysis.operating import Surface

__all__ = ["RoscoTable", "read_rosco_table", "surface_to_rosco", "write_rosco_table"]

#: Month abbreviations of ROSCO's ``strftime('%b-%d-%y')`` date, fixed so that
#: the header does not depend on the machine's locale.
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
#: Words ROSCO's Python reader (``load_from_txt``) keys on; a header line holding
#: one of them would be taken for a section title.
_READER_KEYWORDS = ("Pitch angle", "TSR", "Power", "Thrust", "Torque")
_TABLES = (("cp", "power coefficient", "# Power coefficient"),
           ("ct", "thrust coefficient", "#  Thrust coefficient"),
           ("cq", "torque coefficient", "# Torque coefficient"))
_COUNT = re.compile(r",\s*(\S+)\s+entries")


@dataclass(frozen=True, eq=False)
class RoscoTable:
    """A ROSCO performance table: coefficients on rows of TSR and columns of pitch.

    Parameters
    ----------
    pitch_deg
        Blade pitch angles (deg), N values, strictly increasing (matrix columns).
    tsr
        Tip-speed ratios, M values, strictly increasing (matrix rows).
    wind
        The wind speed (m/s) the table was computed at (ROSCO does not use it).
    cp, ct, cq
        Power, thrust and torque coefficients, shape (M, N).
    header
        The two ``#`` header lines as read (without end of line), written back
        unchanged by :meth:`write`; ``None`` for a table built in memory.
    source
        The file the table was read from, if any.

    The arrays are read-only.
    """

    pitch_deg: np.ndarray
    tsr: np.ndarray
    wind: float
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    header: tuple[str, str] | None = None
    source: str | None = None

    def write(self, path: str | os.PathLike[str], *, title: str = "rotoropt",
              date: str | datetime.date | None = None) -> RoscoTable:
        """Write the table; a table that was read keeps its two header lines.

        ``title`` and ``date`` are used only if the table has no ``header``
        (see :func:`write_rosco_table`).
        """
        return write_rosco_table(path, self.pitch_deg, self.tsr, self.wind, self.cp, self.ct,
                                 self.cq, title=title, date=date, header=self.header)


# --------------------------------------------------------------------------- writing


def _vector_text(values: np.ndarray, sep: str) -> str:
    # ROSCO: file.write('{:0.4}   '.format(x)) for each value (4 spaces for TSR and wind)
    return "".join(f"{float(v):0.4}{sep}" for v in values)


def _row_text(values: np.ndarray) -> str:
    # ROSCO: file.write('{0:.6f}   '.format(x)) for each value, then '\n'
    return "".join(f"{float(v):.6f}   " for v in values)


def _check_header_line(text: str, what: str) -> str:
    if not isinstance(text, str):
        raise InputError(f"the {what} must be text", field=what, value=text)
    if "\n" in text or "\r" in text:
        raise InputError(f"the {what} must be a single line", field=what, value=text)
    for word in _READER_KEYWORDS:
        if word in text:
            raise InputError(f"the {what} must not contain '{word}': ROSCO's reader would take "
                             "the line for a section title", field=what, value=text)
    return text


def _date_text(date: str | datetime.date | None) -> str:
    if date is None:
        date = datetime.date.today()
    if isinstance(date, datetime.date):
        return f"{_MONTHS[date.month - 1]}-{date:%d-%y}"
    return date


def _grid(values, name: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers", field=name) from exc
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D sequence", field=name,
                         value=tuple(arr.shape))
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite", field=name,
                         value=float(arr[~np.isfinite(arr)][0]))
    return arr


def _check_increasing(values: np.ndarray, name: str, *, source: str | None = None,
                      row: int | None = None, written: bool = False) -> None:
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        i = int(bad[0])
        how = " as written with 4 significant digits (ROSCO's format)" if written else ""
        raise InputError(f"{name} must be strictly increasing{how}: entries {i + 1} and {i + 2}",
                         source=source, row=row, field=name,
                         value=(float(values[i]), float(values[i + 1])))


def write_rosco_table(
    path: str | os.PathLike[str],
    pitch_deg: ArrayLike,
    tsr: ArrayLike,
    wind: float,
    cp: ArrayLike,
    ct: ArrayLike,
    cq: ArrayLike,
    *,
    title: str = "rotoropt",
    date: str | datetime.date | None = None,
    header: tuple[str, str] | None = None,
) -> RoscoTable:
    """Write a ROSCO ``Cp_Ct_Cq`` performance file (written atomically).

    Parameters
    ----------
    path
        The file to write.
    pitch_deg
        Pitch angles (deg), N values, strictly increasing (matrix columns).
    tsr
        Tip-speed ratios, M values, strictly increasing (matrix rows).
    wind
        Wind speed (m/s) of the table.
    cp, ct, cq
        Coefficients, shape (M, N): rows TSR, columns pitch.
    title
        Turbine name on the first header line ("Rotor performance tables for
        the *title* wind turbine").
    date
        Date on the second header line: a :class:`datetime.date` (written
        ``Oct-30-19`` as ROSCO does) or text; default today. Pass it to get the
        same bytes on every run.
    header
        The two header lines verbatim (each starting with ``#``), instead of
        ``title`` and ``date``; this is how a table that was read is written back.

    Returns
    -------
    RoscoTable
        The values as written (the vectors rounded to 4 significant digits and
        the coefficients to 6 decimals), equal to what :func:`read_rosco_table`
        returns for the file.

    Raises
    ------
    InputError
        For non-finite values, wrong shapes, vectors that are not strictly
        increasing (also after rounding), or header text that ROSCO's reader
        would mistake for a section title.
    """
    pitch = _grid(pitch_deg, "pitch_deg")
    lam = _grid(tsr, "tsr")
    _check_increasing(pitch, "pitch_deg")
    _check_increasing(lam, "tsr")
    try:
        wind_f = float(wind)
    except (TypeError, ValueError) as exc:
        raise InputError("wind speed must be a number", field="wind", value=wind) from exc
    if not np.isfinite(wind_f) or wind_f <= 0:
        raise InputError("wind speed must be a finite number > 0 m/s", field="wind", value=wind)
    shape = (lam.size, pitch.size)
    mats = {}
    for key, name, _ in _TABLES:
        try:
            m = np.asarray({"cp": cp, "ct": ct, "cq": cq}[key], dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"the {name} table must be numbers", field=key) from exc
        if m.shape != shape:
            raise InputError(f"the {name} table must have shape (len(tsr), len(pitch_deg)) = "
                             f"{shape}", field=key, value=tuple(m.shape))
        if not np.all(np.isfinite(m)):
            i, j = np.argwhere(~np.isfinite(m))[0]
            raise InputError(f"the {name} table must be finite: row {i + 1} (TSR {lam[i]:g}), "
                             f"column {j + 1} (pitch {pitch[j]:g} deg)", field=key,
                             value=float(m[i, j]))
        mats[key] = m

    if header is None:
        line1 = f"# ----- Rotor performance tables for the {title} wind turbine ----- "
        line2 = f"# ------------ Written on {_date_text(date)} using rotoropt ------------ "
        _check_header_line(line1, "title")
        _check_header_line(line2, "date")
    else:
        if len(header) != 2:
            raise InputError("header must be two lines", field="header", value=header)
        line1, line2 = (_check_header_line(h, "header") for h in header)
        for h in (line1, line2):
            if not h.startswith("#"):
                raise InputError("header lines must start with '#'", field="header", value=h)

    pitch_txt = _vector_text(pitch, "   ")
    tsr_txt = _vector_text(lam, "    ")
    wind_txt = _vector_text([wind_f], "    ")
    written_pitch = np.array([float(t) for t in pitch_txt.split()])
    written_tsr = np.array([float(t) for t in tsr_txt.split()])
    _check_increasing(written_pitch, "pitch_deg", written=True)
    _check_increasing(written_tsr, "tsr", written=True)

    out = [line1, line2, "",
           f"# Pitch angle vector, {pitch.size} entries - x axis (matrix columns) (deg)",
           pitch_txt,
           f"# TSR vector, {lam.size} entries - y axis (matrix rows) (-)",
           tsr_txt,
           "# Wind speed vector - z axis (m/s)",
           wind_txt]
    rounded = {}
    for key, _, heading in _TABLES:
        # ROSCO: '\n# Power coefficient\n\n', the rows, then '\n'
        out += ["", heading, ""]
        rows = [_row_text(r) for r in mats[key]]
        out += rows
        out.append("")
        rounded[key] = np.array([[float(t) for t in r.split()] for r in rows])
    atomic_write_text(path, "\n".join(out) + "\n")
    return _table(written_pitch, written_tsr, float(wind_txt), rounded, (line1, line2),
                  os.fspath(path))


def _table(pitch, tsr, wind, mats, header, source) -> RoscoTable:
    arrays = [np.array(a, dtype=float) for a in (pitch, tsr, mats["cp"], mats["ct"], mats["cq"])]
    for a in arrays:
        a.setflags(write=False)
    p, t, cp, ct, cq = arrays
    return RoscoTable(pitch_deg=p, tsr=t, wind=float(wind), cp=cp, ct=ct, cq=cq,
                      header=header, source=source)


def surface_to_rosco(surface: Surface, path: str | os.PathLike[str], *, title: str = "rotoropt",
                     date: str | datetime.date | None = None) -> RoscoTable:
    """Write a :class:`rotoropt.analysis.operating.Surface` as a ROSCO performance file.

    The surface's rows (TSR) and columns (pitch) are ROSCO's rows and columns.
    A warning names the number of grid points that did not converge (their
    coefficients are written as solved).
    """
    conv = getattr(surface, "converged", None)
    if conv is not None:
        n_bad = int(np.size(conv) - np.count_nonzero(conv))
        if n_bad:
            warnings.warn(f"{n_bad} of {np.size(conv)} surface points did not converge; "
                          "their coefficients are written as solved", stacklevel=2)
    return write_rosco_table(path, surface.pitch_deg, surface.tsr, surface.wind, surface.cp,
                             surface.ct, surface.cq, title=title, date=date)


# --------------------------------------------------------------------------- reading


class _Lines:
    """Line-by-line cursor over a file that names the file and line in every error."""

    def __init__(self, path) -> None:
        text = load_text(path)
        self.source = text.source
        lines = list(text.lines)
        if lines and lines[-1] == "":
            lines.pop()  # the split after the final newline
        self.lines = lines
        self.i = 0  # index of the next line

    @property
    def row(self) -> int:
        """1-based number of the line last taken."""
        return self.i

    def error(self, message: str, *, value=None, field: str | None = None,
              row: int | None = None) -> InputError:
        return InputError(message, source=self.source, row=self.row if row is None else row,
                          field=field, value=value)

    def take(self, what: str) -> str:
        if self.i >= len(self.lines):
            raise InputError(f"file ends after line {len(self.lines)}; expected {what}",
                             source=self.source, row=len(self.lines) + 1)
        line = self.lines[self.i]
        self.i += 1
        return line

    def blank(self, what: str) -> None:
        line = self.take(f"a blank line ({what})")
        if line.strip():
            raise self.error(f"expected a blank line ({what})", value=line.strip())

    def comment(self, what: str, *keywords: str) -> str:
        line = self.take(f"the {what} line")
        s = line.strip()
        if not s.startswith("#"):
            raise self.error(f"expected the {what} line (starting with '#')", value=s)
        low = s.lower()
        for kw in keywords:
            if kw.lower() not in low:
                raise self.error(f"expected the {what} line ('{kw}')", value=s)
        return line

    def numbers(self, what: str, field: str) -> np.ndarray:
        line = self.take(what)
        toks = line.split()
        if not toks:
            raise self.error(f"expected {what}, found a blank line", field=field)
        if toks[0].startswith("#"):
            raise self.error(f"expected {what}, found a comment", field=field, value=line.strip())
        vals = np.array([parse_float(t, source=self.source, row=self.row, field=field)
                         for t in toks])
        if not np.all(np.isfinite(vals)):
            k = int(np.flatnonzero(~np.isfinite(vals))[0])
            raise self.error(f"{field} values must be finite numbers", field=field, value=toks[k])
        return vals


def _declared_count(lines: _Lines, title: str, what: str) -> int | None:
    """The N of 'N entries' in a vector title (older ROSCO files have none)."""
    m = _COUNT.search(title)
    if m is None:
        return None
    tok = m.group(1)
    if not tok.isdigit():
        raise lines.error(f"the {what} title must give a whole number of entries", value=tok)
    return int(tok)


def _vector(lines: _Lines, what: str, keyword: str, field: str) -> np.ndarray:
    title = lines.comment(f"{what} title", keyword)
    declared = _declared_count(lines, title, what)
    vals = lines.numbers(f"the {what} values", field)
    if declared is not None and declared != vals.size:
        raise lines.error(f"the {what} title announces {declared} entries, the line has "
                          f"{vals.size}", field=field, value=vals.size)
    _check_increasing(vals, field, source=lines.source, row=lines.row)
    return vals


def read_rosco_table(path: str | os.PathLike[str]) -> RoscoTable:
    """Read a ROSCO ``Cp_Ct_Cq`` performance file.

    Both the current header (``# Pitch angle vector, N entries - ...``) and the
    older one without the entry count are accepted; the line positions are
    those ROSCO's controller reads (see the module docstring).

    Raises
    ------
    InputError
        For a missing or unreadable file, a missing header or section title, a
        value that is not a finite number, a count that does not match (the
        announced entries, the values in a row, the rows of a table), vectors
        that are not strictly increasing, or extra content after the torque
        table. Each message names the file and the line.
    """
    lines = _Lines(path)
    header = []
    for k in (1, 2):
        line = lines.take(f"header line {k}")
        if not line.startswith("#"):
            raise lines.error(f"expected header line {k} of a ROSCO performance file "
                              "(starting with '#')", value=line.strip())
        if any(word in line for word in _READER_KEYWORDS):
            raise lines.error(f"expected header line {k} of a ROSCO performance file, found a "
                              "section title (is a header line missing?)", value=line.strip())
        header.append(line)
    lines.blank("after the two header lines")
    pitch = _vector(lines, "pitch angle vector", "Pitch angle", "pitch_deg")
    tsr = _vector(lines, "TSR vector", "TSR", "tsr")
    lines.comment("wind speed vector title", "Wind speed")
    wind = lines.numbers("the wind speed value", "wind")
    if wind.size != 1:
        raise lines.error("expected one wind speed", field="wind", value=wind.size)
    if wind[0] <= 0:
        raise lines.error("wind speed must be > 0 m/s", field="wind", value=float(wind[0]))

    m, n = tsr.size, pitch.size
    mats = {}
    for key, name, heading in _TABLES:
        where = "after the wind speed" if key == "cp" else f"after the {m} rows of the previous table"
        lines.blank(where)
        lines.comment(f"{name} title", heading.lstrip("# "))
        lines.blank(f"after the {name} title")
        rows = []
        for i in range(m):
            vals = lines.numbers(f"row {i + 1} of {m} (one per TSR) of the {name} table", key)
            if vals.size != n:
                raise lines.error(f"row {i + 1} of the {name} table has {vals.size} values, "
                                  f"expected {n} (one per pitch angle)", field=key,
                                  value=vals.size)
            rows.append(vals)
        mats[key] = np.array(rows)
        # ROSCO ends each table with a blank line; the file may end without the last one.
        if lines.i < len(lines.lines) or key != "cq":
            line = lines.take(f"a blank line after the {name} table")
            if line.strip():
                raise lines.error(f"expected a blank line after the {m} rows of the {name} table "
                                  f"(one per TSR entry); the table has more rows than the TSR "
                                  "vector has entries, or a row was split", field=key,
                                  value=line.strip())
    for k in range(lines.i, len(lines.lines)):
        if lines.lines[k].strip():
            raise InputError("unexpected content after the torque coefficient table",
                             source=lines.source, row=k + 1, value=lines.lines[k].strip())
    return _table(pitch, tsr, float(wind[0]), mats, (header[0], header[1]), lines.source)
