"""Smooth polar fits for the NLP: C² cubic B-splines over −180…180°.

Every section of a rotor (one per blade station) is fitted on *one shared knot
vector*, so that the whole blade's polars are a coefficient matrix
``(n_sections, n_coef)``:

* C_L(α) is a cubic B-spline; ln C_D(α) is a cubic B-spline, so C_D = exp(·)
  stays positive for any α the solver tries;
* the same coefficients evaluate in numpy (:meth:`SplineTable.evaluate`, used by
  the float reference solver) and in CasADi (:meth:`SplineTable.casadi_function`,
  one parametric ``bspline`` mapped over the stations), so both solvers see the
  same curve to rounding error and IPOPT gets exact first and second
  derivatives;
* by default the spline interpolates the table at its nodes (not-a-knot end
  conditions); ``smoothing > 0`` fits a penalised smoothing spline instead
  (``scipy.interpolate.make_smoothing_spline``'s λ, applied to C_L and ln C_D).

Angles are wrapped into [−π, π) before evaluation, so the fit is periodic
as the data are (full-range tables have equal values at ±180°).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import make_interp_spline, make_smoothing_spline

from rotoropt.errors import InputError
from rotoropt.polars.table import Polar
from rotoropt.symbolic import Expr

#: Floor of C_D before taking its logarithm (a table with C_D = 0 is accepted).
CD_FLOOR = 1e-4
#: Nodes closer than this (deg) are merged when the sections' grids are united.
MIN_NODE_SPACING_DEG = 0.05
#: Where to look for the stall angle (deg): the attached-flow range of any aerofoil. The
#: stall angle is the angle of the largest C_L of the fitted curve in this window (a flat
#: plate's second lift peak near 45° lies outside); ``[polars] stall_angle_deg`` overrides it
#: per airfoil and ``[polars] stall_search_deg`` moves the window.
STALL_SEARCH_DEG = (0.0, 30.0)
DEGREE = 3


def wrap_angle(alpha: Expr) -> Expr:
    """Wrap an angle (rad) into [−π, π); works on floats, arrays and CasADi symbols."""
    if isinstance(alpha, (ca.MX, ca.SX, ca.DM)):
        return alpha - 2 * np.pi * ca.floor((alpha + np.pi) / (2 * np.pi))
    return alpha - 2 * np.pi * np.floor((np.asarray(alpha) + np.pi) / (2 * np.pi))


def union_grid(grids: list[ArrayLike], min_spacing_deg: float = MIN_NODE_SPACING_DEG) -> np.ndarray:
    """Merge several α grids (deg) into one increasing grid over −180…180°.

    Nodes within ``min_spacing_deg`` of an already kept node are dropped, so that
    near-coincident nodes of different tables do not create a badly conditioned
    spline. A 5° base grid fills the gaps of very short tables (AeroDyn's
    cylinder polars have 2–3 rows) wherever no table node is near.
    """
    table = np.unique(np.concatenate([np.asarray(g, float) for g in grids] + [[-180.0, 180.0]]))
    kept = [table[0]]
    for x in table[1:]:
        if x - kept[-1] >= min_spacing_deg:
            kept.append(x)
    kept[-1] = 180.0
    kept = np.asarray(kept)
    base = np.arange(-175.0, 175.1, 5.0)
    far = np.min(np.abs(base[:, None] - kept[None, :]), axis=1) >= max(min_spacing_deg, 1.0)
    return np.union1d(kept, base[far])


def resample(polar: Polar, grid_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear resampling of a full-range table on ``grid_deg`` (cl, cd, cm)."""
    a = polar.alpha_deg
    if not polar.is_full_range:
        raise InputError(
            "the table does not cover -180..180 deg and no extrapolation was chosen "
            f"(range {a[0]:g}..{a[-1]:g} deg); choose 'viterna' or 'flat-plate' "
            "(polars.extrapolation in a turbine or problem file, --extrapolation on the "
            "command line)",
            source=polar.source, field="alpha", value=(float(a[0]), float(a[-1])),
        )
    # Tables that stop at ±179° (or so) are closed periodically.
    ap = np.concatenate([[a[-1] - 360.0], a, [a[0] + 360.0]])

    def col(v):
        vp = np.concatenate([[v[-1]], v, [v[0]]])
        return np.interp(grid_deg, ap, vp)

    cm = polar.cm if polar.cm is not None else np.zeros_like(polar.cl)
    return col(polar.cl), col(polar.cd), col(cm)


def _fit(x: np.ndarray, y: np.ndarray, smoothing: float):
    if smoothing > 0.0:
        return make_smoothing_spline(x, y, lam=smoothing)
    return make_interp_spline(x, y, k=DEGREE)


def _basis(knots: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Non-zero cubic B-spline basis values at x (The NURBS Book, A2.2), vectorised.

    Returns the span index i (basis functions i−3…i are non-zero) and an array
    ``(len(x), 4)`` of their values.
    """
    k = DEGREE
    t = knots
    n_coef = t.size - k - 1
    i = np.clip(np.searchsorted(t, x, side="right") - 1, k, n_coef - 1)
    m = x.size
    N = np.zeros((m, k + 1))
    N[:, 0] = 1.0
    left = np.zeros((m, k + 1))
    right = np.zeros((m, k + 1))
    for j in range(1, k + 1):
        left[:, j] = x - t[i + 1 - j]
        right[:, j] = t[i + j] - x
        saved = np.zeros(m)
        for r in range(j):
            denom = right[:, r + 1] + left[:, j - r]
            temp = np.divide(N[:, r], denom, out=np.zeros(m), where=denom != 0)
            N[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        N[:, j] = saved
    return i, N


@dataclass(frozen=True)
class SplineTable:
    """Spline fits of several sections (one per station) on one knot vector.

    Attributes
    ----------
    knots
        B-spline knots in radians (shared by all sections and coefficients).
    cl_coef, logcd_coef, cm_coef
        Coefficients, shape ``(n_sections, n_coef)``.
    alpha_nodes_deg
        The α grid the sections were tabulated on.
    labels
        A name per section (airfoil name or blend description).
    drag_factor
        C_D is multiplied by this; 0 gives the frictionless aerofoil of the ideal-rotor
        checks (C_D = 0 exactly, which ln C_D cannot express).
    alpha_stall
        Per section, the angle (rad) of maximum C_L in the attached range
        (``STALL_SEARCH_DEG``) of the fitted curve: the stall angle used by
        Xu's tip loss (A.43) and by stall-margin constraints.
    """

    knots: np.ndarray
    cl_coef: np.ndarray
    logcd_coef: np.ndarray
    cm_coef: np.ndarray
    alpha_nodes_deg: np.ndarray
    labels: tuple[str, ...]
    alpha_stall: np.ndarray = field(default=None)
    smoothing: float = 0.0
    drag_factor: float = 1.0
    stall_search_deg: tuple[float, float] = STALL_SEARCH_DEG
    #: Operating-point stall delay: the law (``rotoropt.polars.stall_delay``) whose factor
    #: f(c/r, λ_r) multiplies the increments ΔC_L(α), ΔC_D(α) (cubic splines on
    #: ``delta_knots``, one row per section); ``None`` for 2-D (or preprocessed) polars.
    stall_delay: object = None
    delta_knots: np.ndarray | None = None
    dcl_coef: np.ndarray | None = None
    dcd_coef: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("knots", "cl_coef", "logcd_coef", "cm_coef", "alpha_nodes_deg",
                     "delta_knots", "dcl_coef", "dcd_coef"):
            if getattr(self, name) is None:
                continue
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.alpha_stall is None:
            object.__setattr__(self, "alpha_stall", self._find_stall())

    def __repr__(self) -> str:
        st = np.degrees(self.alpha_stall)
        return (f"SplineTable({self.n_sections} sections, {self.knots.size} knots, "
                f"{len(set(self.labels))} distinct labels, stall {st.min():.3g}…{st.max():.3g}°, "
                f"smoothing {self.smoothing:g})")

    # ----------------------------------------------------------------- build
    @classmethod
    def fit(
        cls,
        tables: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
        grid_deg: np.ndarray,
        labels: list[str],
        *,
        smoothing: float = 0.0,
    ) -> SplineTable:
        """Fit sections tabulated on a common grid.

        ``tables`` holds ``(cl, cd, cm)`` arrays on ``grid_deg`` (full range).
        """
        x = np.radians(np.asarray(grid_deg, dtype=float))
        cl_c, lcd_c, cm_c = [], [], []
        knots = None
        for cl, cd, cm in tables:
            sp_l = _fit(x, np.asarray(cl, float), smoothing)
            sp_d = _fit(x, np.log(np.maximum(np.asarray(cd, float), CD_FLOOR)), smoothing)
            sp_m = _fit(x, np.asarray(cm, float), smoothing)
            knots = sp_l.t if knots is None else knots
            cl_c.append(sp_l.c)
            lcd_c.append(sp_d.c)
            cm_c.append(sp_m.c)
        return cls(
            knots=knots,
            cl_coef=np.vstack(cl_c),
            logcd_coef=np.vstack(lcd_c),
            cm_coef=np.vstack(cm_c),
            alpha_nodes_deg=np.asarray(grid_deg, float),
            labels=tuple(labels),
            smoothing=smoothing,
        )

    @classmethod
    def from_polar(cls, polar: Polar, *, smoothing: float = 0.0,
                   label: str | None = None) -> SplineTable:
        """Fit one full-range table on its own nodes."""
        grid = union_grid([polar.alpha_deg])
        return cls.fit([resample(polar, grid)], grid, [label or polar.source], smoothing=smoothing)

    # ------------------------------------------------------------ evaluation
    @property
    def n_sections(self) -> int:
        return int(self.cl_coef.shape[0])

    def _eval(self, coef: np.ndarray, alpha, sections, *more: np.ndarray):
        """Evaluate one or more coefficient sets at α, sharing the basis evaluation."""
        alpha = np.asarray(alpha, dtype=float)
        x = wrap_angle(alpha).reshape(-1)
        sec = np.broadcast_to(np.asarray(sections), alpha.shape).reshape(-1)
        i, N = _basis(self.knots, x)
        cols = i[:, None] - DEGREE + np.arange(DEGREE + 1)[None, :]
        rows = sec[:, None]
        out = [np.sum(N * c[rows, cols], axis=1).reshape(alpha.shape) for c in (coef,) + more]
        return out[0] if not more else out

    def _sections(self, alpha, sections):
        if sections is None:
            alpha = np.asarray(alpha, dtype=float)
            if alpha.shape[-1:] != (self.n_sections,):
                raise ValueError(
                    f"alpha's last axis must have one value per section ({self.n_sections})"
                )
            return np.arange(self.n_sections)
        return sections

    def cl(self, alpha: ArrayLike, sections: ArrayLike | None = None) -> np.ndarray:
        """C_L at α (rad); α's last axis is the section axis unless ``sections`` is given."""
        return self._eval(self.cl_coef, alpha, self._sections(alpha, sections))

    def cd(self, alpha: ArrayLike, sections: ArrayLike | None = None) -> np.ndarray:
        return self.drag_factor * np.exp(self._eval(self.logcd_coef, alpha,
                                                    self._sections(alpha, sections)))

    def cm(self, alpha: ArrayLike, sections: ArrayLike | None = None) -> np.ndarray:
        return self._eval(self.cm_coef, alpha, self._sections(alpha, sections))

    def evaluate(self, alpha: ArrayLike,
                 sections: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(C_L, C_D) at α (rad), numpy."""
        sec = self._sections(alpha, sections)
        cl, lcd = self._eval(self.cl_coef, alpha, sec, self.logcd_coef)
        return cl, self.drag_factor * np.exp(lcd)

    def increments(self, alpha: ArrayLike,
                   sections: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Stall-delay increments (ΔC_L, ΔC_D) per unit factor at α (rad), numpy."""
        sec = self._sections(alpha, sections)
        if self.stall_delay is None:
            z = np.zeros(np.shape(alpha))
            return z, z
        alpha = np.asarray(alpha, dtype=float)
        x = wrap_angle(alpha).reshape(-1)
        sec = np.broadcast_to(np.asarray(sec), alpha.shape).reshape(-1)
        i, N = _basis(self.delta_knots, x)
        cols = i[:, None] - DEGREE + np.arange(DEGREE + 1)[None, :]
        rows = sec[:, None]
        return tuple(np.sum(N * c[rows, cols], axis=1).reshape(alpha.shape)
                     for c in (self.dcl_coef, self.dcd_coef))

    def with_stall_delay(self, law: Any, tables: list[tuple[np.ndarray, np.ndarray]],
                         grid_deg: np.ndarray) -> SplineTable:
        """This table with operating-point stall delay: ``tables`` holds (ΔC_L, ΔC_D) on
        ``grid_deg`` per section (per unit factor of ``law``)."""
        x = np.radians(np.asarray(grid_deg, dtype=float))
        dl = [make_interp_spline(x, np.asarray(a, float), k=DEGREE) for a, _ in tables]
        dd = [make_interp_spline(x, np.asarray(b, float), k=DEGREE) for _, b in tables]
        return dataclasses.replace(self, stall_delay=law, delta_knots=dl[0].t,
                                   dcl_coef=np.vstack([sp.c for sp in dl]),
                                   dcd_coef=np.vstack([sp.c for sp in dd]))

    @cached_property
    def lifting(self) -> np.ndarray:
        """True for sections whose C_L reaches 0.2 in the attached range (not cylinders)."""
        lo, hi = np.radians(STALL_SEARCH_DEG)
        a = np.linspace(lo, hi, 401)
        return np.array([self._eval(self.cl_coef, a, np.full(a.shape, j)).max() > 0.2
                         for j in range(self.n_sections)])

    def _find_stall(self) -> np.ndarray:
        """The angle of maximum C_L in the search window ``stall_search_deg`` (attached range).

        Not the first local maximum: S809's C_L has a local peak at 7.2° and its
        maximum 1.009 at 14.3°. The window ends below the flat-plate lift peak
        near 45°, so deep-stall lift does not move the stall angle.
        """
        lo, hi = np.radians(self.stall_search_deg)
        a = np.linspace(lo, hi, int(round(20 * (self.stall_search_deg[1]
                                                - self.stall_search_deg[0]))) + 1)
        out = np.empty(self.n_sections)
        for j in range(self.n_sections):
            cl = self._eval(self.cl_coef, a, np.full(a.shape, j))
            k = int(np.argmax(cl))
            if 0 < k < a.size - 1:
                # refine on the parabola through the three samples around the maximum
                y0, y1, y2 = cl[k - 1], cl[k], cl[k + 1]
                den = y0 - 2 * y1 + y2
                out[j] = a[k] + (0.5 * (y0 - y2) / den if den < 0 else 0.0) * (a[1] - a[0])
            else:
                out[j] = a[k]
            if cl.max() <= 0.2:
                # a section without lift (a cylinder) does not stall: π/2 keeps Xu's
                # pre-stall branch and any stall-margin test out of its way
                out[j] = np.pi / 2
        return out

    # --------------------------------------------------------------- CasADi
    @cached_property
    def casadi_function(self) -> ca.Function:
        """``polars(alpha[n]) -> (cl[n], cd[n])`` for all sections, built once.

        Each section is one CasADi ``bspline`` node with constant coefficients: its
        derivatives are computed directly by the spline (4–6× cheaper Jacobians and
        Hessians than a parametric spline mapped over the coefficients).
        """
        n = self.n_sections
        a = ca.MX.sym("alpha", n)
        kn = [list(self.knots)]
        cls, cds = [], []
        for j in range(n):
            aw = wrap_angle(a[j])
            cls.append(ca.bspline(aw, ca.DM(self.cl_coef[j]), kn, [DEGREE], 1, {}))
            lcd = ca.bspline(aw, ca.DM(self.logcd_coef[j]), kn, [DEGREE], 1, {})
            cds.append(self.drag_factor * ca.exp(lcd))
        return ca.Function("polars", [a], [ca.vertcat(*cls), ca.vertcat(*cds)],
                           ["alpha"], ["cl", "cd"])

    def casadi(self, alpha: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(C_L, C_D) for a CasADi column of α, one per section."""
        out = self.casadi_function.call({"alpha": alpha})
        return out["cl"], out["cd"]

    @cached_property
    def increments_function(self) -> ca.Function:
        """``increments(alpha[n]) -> (dcl[n], dcd[n])``, the stall-delay increments."""
        n = self.n_sections
        a = ca.MX.sym("alpha", n)
        kn = [list(self.delta_knots)]
        dl, dd = [], []
        for j in range(n):
            aw = wrap_angle(a[j])
            dl.append(ca.bspline(aw, ca.DM(self.dcl_coef[j]), kn, [DEGREE], 1, {}))
            dd.append(ca.bspline(aw, ca.DM(self.dcd_coef[j]), kn, [DEGREE], 1, {}))
        return ca.Function("stall_delay_increments", [a], [ca.vertcat(*dl), ca.vertcat(*dd)],
                           ["alpha"], ["dcl", "dcd"])

    def casadi_polar(self) -> CasadiPolar:
        """The station polar for :func:`rotoropt.bemt.station_state` on CasADi symbols."""
        return CasadiPolar(self)

    def subset(self, index: ArrayLike) -> SplineTable:
        """The sections at ``index`` (a list of ints), same knots."""
        idx = np.asarray(index, dtype=int)
        return SplineTable(
            knots=self.knots, cl_coef=self.cl_coef[idx], logcd_coef=self.logcd_coef[idx],
            cm_coef=self.cm_coef[idx], alpha_nodes_deg=self.alpha_nodes_deg,
            labels=tuple(self.labels[i] for i in idx), alpha_stall=self.alpha_stall[idx],
            smoothing=self.smoothing, drag_factor=self.drag_factor,
            stall_search_deg=self.stall_search_deg, stall_delay=self.stall_delay,
            delta_knots=self.delta_knots,
            dcl_coef=None if self.dcl_coef is None else self.dcl_coef[idx],
            dcd_coef=None if self.dcd_coef is None else self.dcd_coef[idx],
        )


class CasadiPolar:
    """α → (C_L, C_D) of every section on CasADi symbols, with the stall-delay increments.

    The object :func:`rotoropt.bemt.station_state` calls: ``stall_delay`` is the
    table's operating-point law (or ``None``) and :meth:`increments` its ΔC_L, ΔC_D.
    """

    def __init__(self, table: SplineTable) -> None:
        self.table = table
        self.stall_delay = table.stall_delay

    def __call__(self, alpha: ca.MX) -> tuple[ca.MX, ca.MX]:
        return self.table.casadi(alpha)

    def increments(self, alpha: ca.MX) -> tuple[ca.MX, ca.MX]:
        out = self.table.increments_function.call({"alpha": alpha})
        return out["dcl"], out["dcd"]
