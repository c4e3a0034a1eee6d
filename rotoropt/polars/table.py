"""Tabulated aerofoil polars: the raw data a user brings.

A :class:`Polar` is one table C_L, C_D (and optionally C_M) against angle of
attack at one Reynolds number; an :class:`Airfoil` groups the tables of one
section shape. Both are immutable and validated on construction: every problem
is reported as an :class:`~rotoropt.errors.InputError` naming the source, the
row and the value.

Angles are stored in degrees, as every polar file in the field writes them.
Corrections (extrapolation to ±180°, aspect ratio, rotational augmentation)
live in :mod:`rotoropt.polars.poststall` and :mod:`rotoropt.polars.stall_delay`; the smooth
fit the NLP uses lives in :mod:`rotoropt.polars.fit`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError

#: An extrapolated table must reach this far (deg) to count as full range.
FULL_RANGE_DEG = 179.0
#: Sane bounds of section coefficients: |C_L| <= MAX_ABS_CL (the ideal 2π sin α of a thin
#: plate reaches 6.3), 0 <= C_D <= MAX_CD
#: (a flat plate normal to the flow has C_D ~ 2), |C_M| <= MAX_ABS_CM.
MAX_ABS_CL = 10.0
MAX_CD = 5.0
MAX_ABS_CM = 5.0


def _as_column(values, name: str, source: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers", source=source, field=name) from exc
    return arr


@dataclass(frozen=True)
class Polar:
    """One polar table at one Reynolds number.

    Parameters
    ----------
    alpha_deg, cl, cd, cm
        Angle of attack (deg, strictly increasing) and the section
        coefficients. ``cm`` may be ``None``.
    re
        Reynolds number (absolute, not in millions), or ``None`` if unknown.
    source
        Where the table came from (file name and table), used in messages.
    rows
        Optional 1-based line numbers of each row in ``source`` for messages.
    """

    alpha_deg: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray | None = None
    re: float | None = None
    source: str = "<polar>"
    rows: tuple[int, ...] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        src = self.source
        alpha = _as_column(self.alpha_deg, "alpha", src)
        cl = _as_column(self.cl, "cl", src)
        cd = _as_column(self.cd, "cd", src)
        cm = None if self.cm is None else _as_column(self.cm, "cm", src)
        n = alpha.size
        for name, col in (("cl", cl), ("cd", cd), ("cm", cm)):
            if col is not None and col.size != n:
                raise InputError(
                    f"column {name} has {col.size} values but alpha has {n}",
                    source=src,
                    field=name,
                )
        # 2 rows are a valid table: AeroDyn's cylinder polars are (-180, 0, 180) with constant Cd
        if n < 2:
            raise InputError("a polar needs at least 2 rows", source=src, field="alpha", value=n)
        for name, col in (("alpha", alpha), ("cl", cl), ("cd", cd), ("cm", cm)):
            if col is None:
                continue
            bad = np.flatnonzero(~np.isfinite(col))
            if bad.size:
                i = int(bad[0])
                raise InputError(
                    f"{name} is not a finite number in row {i + 1}",
                    source=src,
                    field=name,
                    value=float(col[i]),
                    row=self._row(i),
                )
        steps = np.diff(alpha)
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            kind = "repeated" if steps[i - 1] == 0.0 else "not increasing"
            raise InputError(
                f"alpha is {kind} at row {i + 1} ({alpha[i - 1]:g} then {alpha[i]:g} deg)",
                source=src,
                field="alpha",
                value=float(alpha[i]),
                row=self._row(i),
            )
        if alpha[0] < -180.0 - 1e-9 or alpha[-1] > 180.0 + 1e-9:
            raise InputError(
                "alpha must lie within -180..180 deg",
                source=src,
                field="alpha",
                value=(float(alpha[0]), float(alpha[-1])),
            )
        if np.any(cd < 0.0):
            i = int(np.flatnonzero(cd < 0.0)[0])
            raise InputError(
                f"cd is negative in row {i + 1}",
                source=src,
                field="cd",
                value=float(cd[i]),
                row=self._row(i),
            )
        for name, col, lim in (("cl", cl, MAX_ABS_CL), ("cd", cd, MAX_CD), ("cm", cm, MAX_ABS_CM)):
            if col is not None and np.any(np.abs(col) > lim):
                i = int(np.flatnonzero(np.abs(col) > lim)[0])
                raise InputError(f"{name} is outside ±{lim:g} in row {i + 1} (not a section "
                                 "coefficient)", source=src, field=name, value=float(col[i]),
                                 row=self._row(i))
        if n >= 4 and np.max(np.abs(alpha)) <= np.pi + 1e-9:
            raise InputError("every angle of attack lies within ±π: the table looks like "
                             "radians, polars are in degrees (a CSV may declare an alpha_rad "
                             "column)", source=src, field="alpha",
                             value=(float(alpha[0]), float(alpha[-1])))
        if self.re is not None and not (np.isfinite(self.re) and self.re > 0.0):
            raise InputError("Reynolds number must be positive", source=src, field="Re", value=self.re)
        for name, col in (("alpha_deg", alpha), ("cl", cl), ("cd", cd), ("cm", cm)):
            if col is not None:
                col.setflags(write=False)
            object.__setattr__(self, name, col)

    def __repr__(self) -> str:
        re = f"Re {self.re:.3g}" if self.re else "Re unknown"
        a = self.alpha_deg
        return (f"Polar({re}, {a.size} rows, α {a[0]:g}…{a[-1]:g}°, "
                f"C_L {self.cl.min():.3g}…{self.cl.max():.3g}, source={self.source!r})")

    def _row(self, i: int) -> int | None:
        if self.rows is not None and 0 <= i < len(self.rows):
            return self.rows[i]
        return None

    @classmethod
    def from_rows(
        cls,
        alpha_deg: ArrayLike,
        cl: ArrayLike,
        cd: ArrayLike,
        cm: ArrayLike | None = None,
        *,
        re: float | None = None,
        source: str = "<polar>",
        rows: list[int] | None = None,
        duplicates: str = "error",
    ) -> tuple[Polar, list[str]]:
        """Build a polar from raw rows, handling exact duplicate rows.

        ``duplicates="drop"`` removes rows that repeat the previous row exactly
        (CCBlade does the same with ``np.union1d``) and returns a note for each;
        rows that repeat an angle with *different* coefficients are always an
        error, since no reader can know which one is meant.
        """
        alpha = np.asarray(alpha_deg, dtype=float)
        cols = [np.asarray(cl, dtype=float), np.asarray(cd, dtype=float)]
        if cm is not None:
            cols.append(np.asarray(cm, dtype=float))
        notes: list[str] = []
        if duplicates not in ("error", "drop"):
            raise ValueError("duplicates must be 'error' or 'drop'")
        if duplicates == "drop" and alpha.size > 1:
            keep = np.ones(alpha.size, dtype=bool)
            for i in range(1, alpha.size):
                if alpha[i] == alpha[i - 1] and all(c[i] == c[i - 1] for c in cols):
                    keep[i] = False
                    line = rows[i] if rows is not None else i + 1
                    notes.append(
                        f"{source}: dropped duplicated row at alpha = {alpha[i]:g} deg (line {line})"
                    )
            alpha = alpha[keep]
            cols = [c[keep] for c in cols]
            if rows is not None:
                rows = tuple(r for r, k in zip(rows, keep) if k)
        polar = cls(
            alpha,
            cols[0],
            cols[1],
            cols[2] if cm is not None else None,
            re=re,
            source=source,
            rows=None if rows is None else tuple(rows),
        )
        return polar, notes

    @property
    def alpha_rad(self) -> np.ndarray:
        return np.radians(self.alpha_deg)

    @property
    def is_full_range(self) -> bool:
        """True if the table spans (nearly) −180…180°."""
        return self.alpha_deg[0] <= -FULL_RANGE_DEG and self.alpha_deg[-1] >= FULL_RANGE_DEG

    def with_table(self, alpha_deg: ArrayLike, cl: ArrayLike, cd: ArrayLike,
                   cm: ArrayLike | None = None, *, note: str = "") -> Polar:
        """A copy with a new table (used by corrections), keeping Re and source."""
        src = f"{self.source} [{note}]" if note else self.source
        return replace(self, alpha_deg=alpha_deg, cl=cl, cd=cd, cm=cm, source=src, rows=None)


@dataclass(frozen=True)
class Airfoil:
    """A section shape with one or more polar tables (one per Reynolds number).

    Parameters
    ----------
    name
        The name stations refer to.
    polars
        One or more tables; sorted by Reynolds number on construction.
    relative_thickness
        t/c as a fraction (0.18 for an 18 % section), or ``None``.
    source
        File the airfoil came from.
    notes
        Things the reader fixed or noticed (dropped duplicate rows, ...).
    """

    name: str
    polars: tuple[Polar, ...]
    relative_thickness: float | None = None
    source: str = "<airfoil>"
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        polars = tuple(self.polars)
        if not polars:
            raise InputError("an airfoil needs at least one polar table", source=self.source,
                             field="polars", value=self.name)
        res = [p.re for p in polars]
        if len(polars) > 1:
            if any(r is None for r in res):
                raise InputError(
                    "with several tables every table needs a Reynolds number",
                    source=self.source, field="Re", value=res,
                )
            polars = tuple(sorted(polars, key=lambda p: p.re))
            sorted_re = [p.re for p in polars]
            if len(set(sorted_re)) != len(sorted_re):
                raise InputError("two tables have the same Reynolds number",
                                 source=self.source, field="Re", value=sorted_re)
        tc = self.relative_thickness
        if tc is not None and not (np.isfinite(tc) and 0.0 < tc <= 1.0 + 1e-9):
            raise InputError("relative thickness must be a fraction in (0, 1]",
                             source=self.source, field="relative_thickness", value=tc)
        object.__setattr__(self, "polars", polars)
        object.__setattr__(self, "notes", tuple(self.notes))

    def __repr__(self) -> str:
        tc = (f", t/c {100 * self.relative_thickness:.3g} %" if self.relative_thickness
              else "")
        re = ", ".join(f"{r:.3g}" if r else "?" for r in self.reynolds)
        n = len(self.polars)
        return (f"Airfoil({self.name!r}{tc}, {n} table{'s' if n > 1 else ''} at Re {re}, "
                f"source={self.source!r})")

    @property
    def reynolds(self) -> tuple[float | None, ...]:
        return tuple(p.re for p in self.polars)
