"""The fitted station polars as cubic pieces: what the float solvers and the NLP evaluate.

:class:`PiecewiseCubic` re-expresses the C_L and log C_D splines of a
:class:`~rotoropt.polars.fit.SplineTable` as cubic pieces (one interval search and
Horner's rule); :class:`NumpyPolar` is the α → (C_L, C_D) callable of
:class:`~rotoropt.bemt.StationContext` for chosen sections, and :class:`TablePolar` the
same pieces on CasADi symbols, read from a table that is an *input* of the function.

Why a table input and not the spline nodes: a CasADi ``bspline`` node costs far more in
its forward-over-adjoint (Hessian) derivatives than the rest of the BEMT equations, and
the generated C of a function holding the coefficients as constants is megabytes long
and copies them on every call. Read from an input, the same numbers cost one interval
search and a gather; the generated code does not depend on the polars, and a compiled
function reads the table where it lies.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline, PPoly

from rotoropt.polars.fit import DEGREE, SplineTable, wrap_angle

#: Up to this many angles :class:`PiecewiseCubic` gathers each piece's coefficients in one
#: call (:meth:`PiecewiseCubic.horner_rows`); above, one 1-D gather per coefficient.
_FEW = 256
_MIN, _MAX = np.minimum.reduce, np.maximum.reduce


class PiecewiseCubic:
    """The C_L and log C_D splines of a SplineTable as cubic polynomials per knot interval.

    The same functions as :meth:`SplineTable.evaluate` (to rounding), evaluated by one
    interval search and Horner's rule instead of de Boor's recursion: about three
    times faster, which is most of the float residual's cost in batches.
    """

    def __init__(self, table: SplineTable) -> None:
        def pieces(coef):
            return np.stack([PPoly.from_spline(BSpline(table.knots, c, DEGREE)).c
                             for c in coef], 0)  # (section, power, interval)

        left = table.knots[:-1]
        keep = np.diff(table.knots) > 0  # repeated end knots give empty intervals
        both = np.stack([pieces(table.cl_coef), pieces(table.logcd_coef)], -1)[:, :, keep]
        self.left = left[keep]
        n_sec, n_pow, n_int, _ = both.shape
        self.n_int = n_int
        # one flat array per (output, power), indexed by section × interval: np.take on
        # 1-D arrays is several times faster than gathering rows of a 3-D array
        flat = both.transpose(3, 1, 0, 2).reshape(2, n_pow, n_sec * n_int)
        self.cl_pow = [np.ascontiguousarray(c) for c in flat[0]]  # highest power first
        self.lcd_pow = [np.ascontiguousarray(c) for c in flat[1]]
        # the same coefficients one column per (section, interval), C_L and log C_D
        # interleaved (rows cl₃, lcd₃, cl₂, lcd₂, ...): for few angles one gather and both
        # Horner sums at once, on contiguous rows
        self.table = np.ascontiguousarray(
            np.stack([c for pair in zip(self.cl_pow, self.lcd_pow) for c in pair], 0))
        self.drag_factor = table.drag_factor
        # at_rows's search: the first left end replaced by −∞ (an angle left of it takes the
        # first piece without a clip), and the left ends one place on (index j is piece j − 1)
        self._search = self.left.copy()
        self._search[0] = -np.inf
        self._left_before = np.concatenate([[np.nan], self.left])
        # wrapped angles lie in [−π, π); an angle left of the first knot takes the first piece
        ext = np.append(self.left, np.pi)
        width = np.diff(ext)
        width[0] = max(width[0], self.left[0] + np.pi)
        # |piece| ≤ Σ |c_p| w^p on its interval: C_L, C_D finite at every angle if small
        powers = width[None, :] ** np.arange(n_pow - 1, -1, -1)[:, None]  # (power, interval)

        def bound(coef):  # coef: (power, section, interval)
            return float(np.max(np.sum(np.abs(coef) * powers[:, None, :], axis=0)))

        c3 = both.transpose(3, 1, 0, 2)  # (output, power, section, interval)
        #: True if C_L and C_D are finite at every angle (no overflow of exp(log C_D)).
        self.finite = bool(np.all(np.isfinite(both)) and np.all(np.isfinite(width))
                           and bound(c3[0]) < 1e300 and bound(c3[1]) < 700.0)

    def __call__(self, alpha: ArrayLike, sections: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        alpha = np.asarray(alpha, float)
        sec = np.asarray(sections)
        sec = sec.reshape(-1) if sec.shape == alpha.shape else np.broadcast_to(
            sec, alpha.shape).reshape(-1)
        return self.at_rows(alpha, sec * self.n_int - 1)

    def at_rows(self, alpha: np.ndarray, before: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`__call__` at float α with each angle's section given by the piece before
        its first, section · ``n_int`` − 1 (one entry per angle, flat): a caller evaluating
        the same sections again keeps ``before``."""
        x = alpha.reshape(-1)
        if not (x.size and _MIN(x) > -3.0 and _MAX(x) < 3.0):  # NaN fails both
            # (within ±3 rad the wrap is α − 2π · 0, which is α: two reductions instead)
            x = wrap_angle(x)
        # j − 1 is the interval of __call__'s search (clipped into [0, n_int − 1]: an angle
        # left of the first knot finds −∞ only, NaN and angles right of the last knot the
        # last piece)
        j = self._search.searchsorted(x, side="right")
        d = x - self._left_before.take(j)
        row = before + j
        if row.size <= _FEW:
            cl, lcd = self.horner_rows(row, d)
            return cl.reshape(alpha.shape), self.drag_factor * np.exp(lcd).reshape(alpha.shape)
        cl = self.cl_pow[0].take(row)
        lcd = self.lcd_pow[0].take(row)
        for c_cl, c_lcd in zip(self.cl_pow[1:], self.lcd_pow[1:]):
            cl = cl * d + c_cl.take(row)
            lcd = lcd * d + c_lcd.take(row)
        return cl.reshape(alpha.shape), self.drag_factor * np.exp(lcd).reshape(alpha.shape)

    def horner_rows(self, row: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(C_L, log C_D) of the pieces ``row`` (section · n_int + interval) at the offsets
        ``d`` from their left ends: the same operations as :meth:`__call__`'s, both outputs
        in one array (one gather), so fewer numpy calls for few angles."""
        c = self.table.take(row, axis=1)
        y = c[0:2]
        for p in range(1, len(self.cl_pow)):
            y = y * d + c[2 * p:2 * p + 2]
        return y[0], y[1]

    def with_slopes(self, alpha: np.ndarray, sections: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(C_L, C_D, dC_L/dα, dC_D/dα) at 1-D α (rad): the values exactly as
        :meth:`__call__`, the slopes of the same pieces (right-continuous at knots)."""
        x = wrap_angle(np.asarray(alpha, float))
        i = np.searchsorted(self.left, x, side="right") - 1
        np.minimum(np.maximum(i, 0, out=i), self.n_int - 1, out=i)
        d = x - self.left.take(i)
        row = np.asarray(sections) * self.n_int + i
        cl = self.cl_pow[0].take(row)
        lcd = self.lcd_pow[0].take(row)
        dcl = np.zeros_like(cl)
        dlcd = np.zeros_like(lcd)
        for c_cl, c_lcd in zip(self.cl_pow[1:], self.lcd_pow[1:]):
            # Horner for the value and, one step behind, for the derivative
            dcl = dcl * d + cl
            dlcd = dlcd * d + lcd
            cl = cl * d + c_cl.take(row)
            lcd = lcd * d + c_lcd.take(row)
        cd = self.drag_factor * np.exp(lcd)
        return cl, cd, dcl, cd * dlcd

    @property
    def n_sections(self) -> int:
        return self.cl_pow[0].size // self.n_int

    def flat_table(self) -> np.ndarray:
        """The pieces as one flat array, the input :class:`TablePolar` reads: the
        intervals' left ends, then C_L's coefficients power by power (highest first), then
        log C_D's, each indexed by section × interval."""
        return np.concatenate([self.left, *self.cl_pow, *self.lcd_pow])


class TablePolar:
    """α → (C_L, C_D) of chosen sections on CasADi symbols, from :meth:`PiecewiseCubic.flat_table`.

    ``table`` is a CasADi symbol (an input of the function being built) of the size of
    ``pieces.flat_table()``. The operations are those of :meth:`PiecewiseCubic.__call__`: the
    same interval (right-continuous at knots), Horner's rule, so the values agree with
    the numpy polar to rounding. Derivatives follow the piece (the interval index has
    none), which is the spline's derivative inside an interval; C_L, log C_D and their
    first two derivatives are continuous at the knots of a cubic spline, so are these.
    The operating-point stall-delay increments, when the table has a law, are the
    spline nodes of :meth:`~rotoropt.polars.fit.SplineTable.increments_function`.
    """

    def __init__(self, pieces: PiecewiseCubic, sections: np.ndarray, table: ca.MX,
                 splines: SplineTable) -> None:
        self.pieces = pieces
        self.sections = np.asarray(sections, int)
        self.table = table
        self.splines = splines.subset(self.sections)
        self.stall_delay = splines.stall_delay

    def __call__(self, alpha: ca.MX) -> tuple[ca.MX, ca.MX]:
        pc = self.pieces
        n_int = pc.n_int
        block = pc.n_sections * n_int
        left = self.table[:n_int]
        x = wrap_angle(alpha)
        i = ca.fmin(ca.fmax(ca.low(left, x, {"lookup_mode": "binary"}), 0), n_int - 1)
        d = x - left[i]
        row = ca.DM(self.sections * n_int + n_int) + i
        n_pow = len(pc.cl_pow)
        cl = self.table[row]
        lcd = self.table[row + n_pow * block]
        for k in range(1, n_pow):
            cl = cl * d + self.table[row + k * block]
            lcd = lcd * d + self.table[row + (n_pow + k) * block]
        return cl, pc.drag_factor * ca.exp(lcd)

    def increments(self, alpha: ca.MX) -> tuple[ca.MX, ca.MX]:
        out = self.splines.increments_function.call({"alpha": alpha})
        return out["dcl"], out["dcd"]


class NumpyPolar:
    """α → (C_L, C_D) for given sections of a SplineTable, numpy."""

    def __init__(self, table: SplineTable, index: np.ndarray,
                 pieces: PiecewiseCubic | None = None) -> None:
        self.table = table
        self.index = np.asarray(index, int)
        self.stall_delay = table.stall_delay  # operating-point stall delay, or None
        self.pieces = pieces
        # the piece before each section's first, kept (PiecewiseCubic.at_rows)
        self._before = None if pieces is None else self.index.reshape(-1) * pieces.n_int - 1

    def __call__(self, alpha: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        if self.pieces is not None:
            alpha = np.asarray(alpha, float)
            if alpha.shape == self.index.shape:  # one angle per section
                return self.pieces.at_rows(alpha, self._before)
            return self.pieces(alpha, self.index)
        return self.table.evaluate(alpha, sections=self.index)

    def increments(self, alpha: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        return self.table.increments(alpha, sections=self.index)

    def subset(self, mask: ArrayLike) -> NumpyPolar:
        return NumpyPolar(self.table, self.index[mask], self.pieces)
