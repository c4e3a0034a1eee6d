"""Tables of operating points (wind, rotor speed or tip-speed ratio, pitch) in and totals out.

:func:`read_operating_table` reads a CSV file with a header line. Columns are
recognised by name, case-insensitive, with the unit after the last ``_`` or
in brackets / parentheses (``pitch_deg``, ``pitch [deg]``, ``Pitch (deg)``):

=============  =====================================================  ===========
quantity       accepted names                                         units
=============  =====================================================  ===========
wind speed     ``wind``, ``wind_speed``, ``v``, ``u``, ``ws``,         m/s (``m_s``,
               ``v_hub``, ``u_hub``, ``windspeed``                     ``mps``, ``m/s``)
rotor speed    ``rpm``, ``rotor_speed``, ``omega``, ``rotspeed``,      rpm, rad/s
               ``speed``                                              (``rad_s``)
tip-speed      ``tsr``, ``lambda``, ``tip_speed_ratio``                -
ratio
pitch          ``pitch``, ``blade_pitch``, ``theta``, ``blpitch``,     deg, rad
               ``bldpitch``
=============  =====================================================  ===========

A name without a unit takes the first unit of its row (m/s, rpm, deg). The
file needs wind, pitch and exactly one of rotor speed and tip-speed ratio;
other columns (reference values, notes) are ignored. Every problem is an
:class:`~rotoropt.errors.InputError` naming the file, line and column.

:func:`totals_table` gives the header and rows of the results (one row per
operating point, SI units in the column names), written by
:func:`~rotoropt.files.atomicfile.write_csv` or as JSON.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotoropt.errors import InputError

if TYPE_CHECKING:
    from rotoropt.analysis.operating import BatchResult

__all__ = ["OperatingTable", "TOTALS_COLUMNS", "read_operating_table", "totals_table"]

_QUANTITIES = {
    "wind": (("wind", "wind_speed", "windspeed", "v", "u", "ws", "v_hub", "u_hub", "vhub",
              "uhub", "hub_wind_speed"), {"": 1.0, "m_s": 1.0, "mps": 1.0, "ms": 1.0,
                                          "m/s": 1.0}),
    "rpm": (("rpm", "rotor_speed", "rotorspeed", "omega", "rotspeed", "speed", "rot_speed"),
            {"": 1.0, "rpm": 1.0, "rad_s": 30.0 / math.pi, "rad/s": 30.0 / math.pi,
             "rads": 30.0 / math.pi}),
    "tsr": (("tsr", "lambda", "tip_speed_ratio", "tipspeedratio"), {"": 1.0, "-": 1.0}),
    "pitch": (("pitch", "blade_pitch", "theta", "blpitch", "bldpitch", "pitch_angle"),
              {"": 1.0, "deg": 1.0, "degree": 1.0, "degrees": 1.0, "rad": 180.0 / math.pi}),
}
_UNIT_SUFFIX = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")

#: Columns of :func:`totals_table`.
TOTALS_COLUMNS = ("row", "wind_m_s", "rotor_speed_rpm", "tsr", "pitch_deg", "power_W",
                  "thrust_N", "torque_Nm", "root_flap_moment_Nm", "CP", "CT", "CQ",
                  "converged", "windmill")


@dataclass(frozen=True)
class OperatingTable:
    """The operating points of a table: wind (m/s), rpm or tsr, pitch (deg), file lines."""

    wind: np.ndarray
    rpm: np.ndarray | None
    tsr: np.ndarray | None
    pitch_deg: np.ndarray
    lines: tuple[int, ...]
    columns: dict  # quantity -> the header name it was read from
    source: str

    def rotor_speed_rpm(self, rotor_radius: float) -> np.ndarray:
        """Rotor speed (rpm) of every row; from the tip-speed ratio when the table gives that."""
        if self.rpm is not None:
            return self.rpm
        return self.tsr * self.wind / rotor_radius * 30.0 / math.pi


def _classify(name: str) -> tuple[str, float] | None:
    """(quantity, factor to rotoropt's unit) of a header name, or None if not recognised."""
    text = name.strip().lower()
    m = _UNIT_SUFFIX.match(text)
    candidates = []
    if m:
        candidates.append((m.group(1).strip().replace(" ", "_"), m.group(2).strip()))
    else:
        base = text.replace(" ", "_")
        candidates.append((base, ""))
        # the unit after the last one or two underscores: wind_m_s, rotor_speed_rpm
        parts = base.split("_")
        for k in (1, 2):
            if len(parts) > k:
                candidates.append(("_".join(parts[:-k]), "_".join(parts[-k:])))
    for stem, unit in candidates:
        for qty, (names, units) in _QUANTITIES.items():
            if stem in names and unit.replace(" ", "_") in units:
                return qty, units[unit.replace(" ", "_")]
    return None


def _accepted() -> str:
    return "; ".join(f"{q}: {', '.join(n[:4])} ..." for q, (n, _) in _QUANTITIES.items())


def read_operating_table(path: str | os.PathLike[str]) -> OperatingTable:
    """Read a CSV table of operating points (see the module notes for the header names).

    Raises
    ------
    InputError
        For a missing or empty file, no recognisable wind / pitch column,
        both or neither of rotor speed and tip-speed ratio, a cell that is
        not a number, wind <= 0, rotor speed or tip-speed ratio < 0.
    """
    src = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise InputError("file not found", source=src, field="--table") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the file ({exc})", source=src, field="--table") from None
    numbered = [(i + 1, r) for i, r in enumerate(rows)
                if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not numbered:
        raise InputError("the table is empty (expected a header line and rows)", source=src,
                         field="--table")
    head_line, header = numbered[0]
    found: dict[str, tuple[int, float, str]] = {}
    for j, name in enumerate(header):
        c = _classify(name)
        if c is None:
            continue
        qty, factor = c
        if qty in found:
            raise InputError(f"two columns give the {qty}: '{found[qty][2]}' and '{name}'",
                             source=src, row=head_line, field=name.strip())
        found[qty] = (j, factor, name.strip())
    for qty in ("wind", "pitch"):
        if qty not in found:
            raise InputError(f"no {qty} column in the header (accepted: {_accepted()})",
                             source=src, row=head_line, field="header", value=",".join(header))
    if ("rpm" in found) == ("tsr" in found):
        what = "both" if "rpm" in found else "neither"
        raise InputError(f"the table gives {what} rotor speed and tip-speed ratio; give one",
                         source=src, row=head_line, field="header", value=",".join(header))
    data = numbered[1:]
    if not data:
        raise InputError("the table has a header but no rows", source=src, row=head_line,
                         field="--table")
    cols: dict[str, np.ndarray] = {}
    for qty, (j, factor, name) in found.items():
        vals = np.empty(len(data))
        for k, (line, r) in enumerate(data):
            if j >= len(r) or not r[j].strip():
                raise InputError("missing value", source=src, row=line, field=name)
            try:
                v = float(r[j])
            except ValueError:
                raise InputError("not a number", source=src, row=line, field=name,
                                 value=r[j].strip()) from None
            if not math.isfinite(v):
                raise InputError("not a finite number", source=src, row=line, field=name,
                                 value=r[j].strip())
            vals[k] = v * factor
        cols[qty] = vals
    lines = tuple(line for line, _ in data)
    checks = (("wind", lambda v: v > 0, "must be > 0 (m/s)"),
              ("rpm", lambda v: v >= 0, "must be >= 0"),
              ("tsr", lambda v: v >= 0, "must be >= 0"),
              ("pitch", lambda v: abs(v) <= 180, "must lie within ±180 deg"))
    for qty, ok, why in checks:
        if qty in cols:
            bad = np.flatnonzero(~ok(cols[qty]))
            if bad.size:
                k = int(bad[0])
                raise InputError(why, source=src, row=lines[k], field=found[qty][2],
                                 value=data[k][1][found[qty][0]].strip())
    return OperatingTable(wind=cols["wind"], rpm=cols.get("rpm"), tsr=cols.get("tsr"),
                          pitch_deg=cols["pitch"], lines=lines,
                          columns={q: v[2] for q, v in found.items()}, source=src)


def totals_table(table: OperatingTable, batch: BatchResult, rotor_radius: float
                 ) -> tuple[list[str], list[list]]:
    """Header and rows of the totals, one row per operating point (SI units, pitch in deg).

    ``batch`` is the :class:`~rotoropt.analysis.operating.BatchResult` of the table's points.
    """
    rows = []
    for k, line in enumerate(table.lines):
        w = float(batch.wind[k])
        rpm = float(batch.rpm[k])
        rows.append([line, w, rpm, rpm * math.pi / 30.0 * rotor_radius / w,
                     float(batch.pitch_deg[k]), float(batch.power[k]), float(batch.thrust[k]),
                     float(batch.torque[k]), float(batch.root_flap_moment[k]),
                     float(batch.cp[k]), float(batch.ct[k]), float(batch.cq[k]),
                     bool(batch.converged[k]), bool(batch.windmill[k])])
    return list(TOTALS_COLUMNS), rows
