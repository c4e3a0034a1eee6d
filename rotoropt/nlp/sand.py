"""The symbolic SAND problem of :mod:`rotoropt.nlp.spec`, built once per model and structure.

:class:`BuiltProblem` holds the CasADi variables, parameters, objective and rows of one
problem structure, with a structured id ``(kind, point, row)`` for every row, and makes
IPOPT solvers on it; :func:`built_problem` keeps one per model and structure so that a
new :class:`~rotoropt.nlp.spec.SANDProblem` with new numbers re-solves it. :func:`activity`
is the one rule for active constraints and the multipliers that are shadow prices.

IPOPT's derivatives (:meth:`BuiltProblem.derivative_functions`) are taken with respect
to the variables *and* the station chord and twist, which the rows are written in, and
chained through the constant B-spline basis: each station's equations then involve
only its own chord and twist, so the Lagrangian Hessian is coloured station by station
instead of every control point against every station (at 8 + 8 control points and 48
stations it evaluates about 3× faster, and a design solves about 1.5-2× faster).

The station polars enter as a table (:class:`~rotoropt.analysis.floatpolar.TablePolar`,
the float solver's cubic pieces): the last block of IPOPT's parameter vector, appended
by :class:`ParametricFunction`, so callers pass the problem's own ``p``. With the
spline nodes of :class:`~rotoropt.polars.fit.SplineTable` instead, the generated C was
0.4-1.9 MB per function (the coefficients of every spline and of its derivatives), the
constraint Jacobian compiled in 58 s at -O1, and ran only 1.1-1.5x faster than the VM:
the time was the splines' derivative evaluations. From the table, each derivative
function takes less time in the VM (2-3x on the schedule, 1.2-1.5x on the N = 50
design; the point function is inlined, as a call node would copy the table input once
more per evaluation) and compiles, with the objective, the rows and the points' totals,
in 10-30 s at -O1 (:data:`COMPILE_NLP`; the code is the same for every rotor of the
structure). Compiled and VM functions give the same numbers (tests/test_nlp_compiled.py).
In the VM every call copies the table into the VM's work vector, and a DM argument is
copied several times more on its way in: the compiled objective and rows (nlpsol's own
copied the table on each of a design's ~70 evaluations of each) and the numpy buffers of
:meth:`ParametricFunction.evaluate` avoid both.
"""

from __future__ import annotations

import functools
import os
import threading
import weakref
from dataclasses import dataclass, replace
from typing import Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline

from rotoropt import compiled
from rotoropt.analysis.operating import BEMTModel
from rotoropt.bemt import solidity
from rotoropt.nlp.parametric import ParametricFunction
from rotoropt.nlp.records import Constraint, OperatingSpec, SolverSettings


class ProblemLike(Protocol):
    """What :class:`BuiltProblem` reads of a :class:`~rotoropt.nlp.spec.SANDProblem`."""

    model: BEMTModel
    points: list[OperatingSpec]
    objective_kind: str
    constraints: list[Constraint]
    settings: SolverSettings
    bound_rows: bool
    x_stations: np.ndarray
    chord: Distribution
    twist: Distribution

    @property
    def structure(self) -> tuple: ...


@dataclass(frozen=True)
class PointSymbols:
    """The symbols of one operating point k of a built problem: its inputs (V, Ω, θ, the
    objective weight w, the dynamic pressure times area q), the totals of the model's point
    function (T, Q, P, root flap moment Mf), the station α and a, and the tie-break term;
    :meth:`coefficients` gives (C_P, C_T, C_Q) of the point."""

    V: ca.MX
    omega: ca.MX
    pitch: ca.MX
    T: ca.MX
    Q: ca.MX
    P: ca.MX
    Mf: ca.MX
    alpha: ca.MX
    a: ca.MX
    w: ca.MX
    tie: ca.MX | float
    model: BEMTModel

    def coefficients(self) -> tuple[ca.MX, ca.MX, ca.MX]:
        return self.model.coefficients(self.P, self.T, self.Q, self.V)


@dataclass(frozen=True)
class RowBlock:
    """One symbolic block of a named constraint: ``expr`` ≤ (``upper``) or ≥ a bound.

    index
        Position of the constraint in the problem's list; −1 is the induction safeguard.
    scale
        The name of a reference scale (``"T"``, ``"P"``, ``"M"``: parameters of the built
        problem) or a number; the rows are ``expr / scale``.
    bound
        Which bound: ``"bound"`` (the constraint's), ``"neg"`` (its negative) or ``"zero"``.
    rows
        The block's rows of g, or ``None`` for a quantity the problem does not vary, which
        ``fixed`` (p → expr) evaluates per solve instead.
    """

    expr: ca.MX
    scale: str | float
    unit: str
    upper: bool = True
    point: int | None = None
    bound: str = "bound"
    suffix: str | None = None
    index: int = -1
    rows: slice | None = None
    fixed: ca.Function | None = None


def bspline_basis(x: np.ndarray, n_points: int, degree: int = 3) -> np.ndarray:
    """Matrix A with A @ c = the clamped cubic B-spline with n control points at x."""
    x = np.asarray(x, float)
    return _basis(x.tobytes(), x.size, int(n_points), int(degree)).copy()


@functools.lru_cache(maxsize=64)
def _basis(xb: bytes, size: int, n_points: int, degree: int) -> np.ndarray:
    """:func:`bspline_basis`, remembered: every problem on the same stations (a study's
    points, a schedule's re-solves) shares it."""
    x = np.frombuffer(xb, float, size)
    lo, hi = x[0], x[-1]
    n_inner = n_points - degree - 1
    inner = np.linspace(lo, hi, n_inner + 2)[1:-1] if n_inner > 0 else np.array([])
    t = np.concatenate([[lo] * (degree + 1), inner, [hi] * (degree + 1)])
    A = np.zeros((x.size, n_points))
    for j in range(n_points):
        c = np.zeros(n_points)
        c[j] = 1.0
        A[:, j] = BSpline(t, c, degree, extrapolate=False)(x)
    A[-1] = 0.0
    A[-1, -1] = 1.0  # the clamped spline ends exactly at the last control point
    return np.nan_to_num(A)


class Distribution:
    """A design distribution along the interior stations: control points or frozen values.

    Numbers only (basis, scaling, start, bounds); the symbols live in :class:`BuiltProblem`.
    A frozen distribution is a parameter of the built problem, so the same problem
    serves any blade (a schedule is the design problem with the blade frozen).
    """

    def __init__(self, x, ref, n_points, bounds, freeze_root):
        self.ref = np.asarray(ref, float)
        self.n = n_points
        self.frozen = n_points == 0
        self.scale = float(np.max(np.abs(self.ref))) or 1.0
        if self.frozen:
            self.basis = None
            self.size = 0
            return
        self.basis = np.eye(x.size) if n_points >= x.size else bspline_basis(x, n_points)
        self.ctrl0, *_ = np.linalg.lstsq(self.basis, self.ref, rcond=None)
        self.size = self.basis.shape[1]
        self.lo = np.full(self.size, bounds[0] / self.scale)
        self.hi = np.full(self.size, bounds[1] / self.scale)
        self.freeze_root = freeze_root
        self.root = self.ctrl0[0] / self.scale

    def bounds(self, simple: bool) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) of the scaled control points; with simple bounds a frozen root point
        is a fixed variable (lo = hi), which IPOPT takes out of its KKT system."""
        lo, hi = self.lo.copy(), self.hi.copy()
        if simple and self.freeze_root:
            lo[0] = hi[0] = self.root
        return lo, hi

    def start(self) -> np.ndarray:
        """Station values of the start blade (the least-squares fit of the reference)."""
        return self.ref.copy() if self.frozen else self.basis @ self.ctrl0


def activity(g: np.ndarray, gb: float, upper: bool, lam: np.ndarray,
             optimal: bool) -> tuple[int, bool, float, np.ndarray]:
    """The one rule for activity and shadow prices of a (scaled) constraint block.

    ``g`` are the scaled rows, ``gb`` the scaled bound, ``lam`` IPOPT's multipliers.
    Returns (row nearest its bound, active, Σ|λ| over the rows at their bound, slack).
    Active means at the bound within 1e-6 (interior-point multipliers of slack rows are
    not zero); the multiplier sum is the price only at an optimum, else 0.
    """
    slack = (gb - g) if upper else (g - gb)
    i = int(np.argmin(slack))
    tol = ACTIVE_TOL * max(1.0, abs(gb))
    active = bool(slack[i] < tol)
    lam_sum = float(np.sum(np.abs(lam[slack < tol]))) if (active and optimal) else 0.0
    return i, active, lam_sum, slack


#: Relative distance to its bound within which a constraint counts as active.
ACTIVE_TOL = 1e-6

_IPOPT_BASE = {"sb": "yes", "mu_strategy": "adaptive"}
#: the functions IPOPT is handed as nlpsol options (f and g go through its cache)
_DERIVATIVES = ("grad_f", "jac_g", "hess_lag")
#: IPOPT's derivatives through the lifted station chord and twist (see
#: :meth:`BuiltProblem.solver`); False: CasADi's automatic derivatives on (x, p).
LIFTED_DERIVATIVES = True
#: Whether IPOPT's derivative functions are compiled (:meth:`BuiltProblem.solver`).
#: True: before the first solve, waiting for the compiler (10-30 s per problem
#: structure at -O1; then cached on disk); False: CasADi's VM; None (the default): from
#: the :data:`HOT_SOLVES`-th solve of one built problem in a process (a schedule, a
#: study; never a single design) compiled ones, taken from the disk cache at once or,
#: the first time, built in a background thread while the solves go on in the VM and
#: used from the first solve after they are ready. The compiled functions give the
#: VM's numbers. The process-wide switch (``--no-compile``, ``[solver] compile =
#: false``, ``ROTOROPT_COMPILE=0``) turns all of it off; ``ROTOROPT_COMPILE_NLP``
#: (``0``/``1``) overrides this default.
COMPILE_NLP: bool | None = None
#: The solve of one built problem from which COMPILE_NLP = None compiles.
HOT_SOLVES = 3
#: Optimisation of the NLP functions: -O2 takes twice as long to compile (about 60 s
#: for the schedule's three) for no measurable gain per call.
NLP_OPTIMISE = "-O1"
#: Options of a primal-dual warm start (continuation along a schedule or a study).
WARM_START = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
              "warm_start_mult_bound_push": 1e-9}


def _compile_mode(compile: bool | None) -> bool | None:
    """True / False / None (auto) for compiling the NLP functions, switches applied."""
    if not compiled.enabled():
        return False
    if compile is not None:
        return bool(compile)
    env = os.environ.get("ROTOROPT_COMPILE_NLP", "").strip().lower()
    if env:
        return env not in {"0", "false", "no", "off"}
    return COMPILE_NLP


class BuiltProblem:
    """The symbolic SAND problem of one structure, built once per model and re-solved.

    Variables x: chord and twist control points (scaled), then per point φ (all
    stations and sectors), λ if free, θ if free. Parameters p: per point V, the fixed λ
    and θ, the residual row scales and the objective weight; the frozen chord/twist;
    the reference scales of the objective and the load constraints; the tie-break.
    Rows g carry structured ids ``(kind, point, row)``.
    """

    def __init__(self, prob: ProblemLike, chord: Distribution, twist: Distribution):
        m = prob.model
        R = m.rotor_radius
        self.xs: dict[str, slice] = {}
        self.ps: dict[str, slice] = {}
        xsyms, psyms = [], []
        rows, ids = [], []
        self.bound_rows = prob.bound_rows
        #: (row, x index) of every bound row; the rows that hold a frozen root point
        self.bound_map: list[tuple[int, int]] = []
        self.freeze_rows: dict[str, int] = {}

        def nrows():
            return sum(r.shape[0] for r in rows)

        def var(name, n=1):
            s = ca.MX.sym(name, n)
            off = sum(v.shape[0] for v in xsyms)
            self.xs[name] = slice(off, off + n)
            xsyms.append(s)
            if self.bound_rows:
                # lo ≤ x ≤ hi as rows of g (IPOPT's slack form) rather than simple bounds,
                # in the order every design result so far was computed with; on hard starts
                # (a start that violates a ≤ a_max) it is the more robust of the two
                r0 = nrows()
                self.bound_map.extend((r0 + i, off + i) for i in range(n))
                rows.append(s)
                ids.extend(("bound", None, off + i) for i in range(n))
            return s

        def par(name, n=1):
            s = ca.MX.sym(name, n)
            off = sum(v.shape[0] for v in psyms)
            self.ps[name] = slice(off, off + n)
            psyms.append(s)
            return s

        # station values of a free distribution are symbols of their own ("lifted"): the
        # physics sees one chord and twist per station, and the NLP's derivatives are
        # taken with respect to them and chained through the (constant) basis; see
        # _derivative_functions
        lifted, lifted_of_x = [], []

        def values(dist, name):
            if dist.frozen:
                return par(name, dist.ref.size)
            c = var(name, dist.size)
            if self.bound_rows and dist.freeze_root:
                self.freeze_rows[name] = nrows()
                rows.append(c[0])
                ids.append(("freeze", None, 0))
            z = ca.MX.sym(f"{name}_stations", dist.basis.shape[0])
            lifted.append(z)
            # a dense DM would make every station depend on every control point structurally
            lifted_of_x.append(ca.mtimes(ca.sparsify(ca.DM(dist.basis)), c * dist.scale))
            return z

        cv = values(chord, "chord")
        tv = values(twist, "twist")
        # the station polars' cubic pieces: the last input block of IPOPT's p, appended
        # by ParametricFunction, so that no function holds them as a constant
        polar = ca.MX.sym("polar", m.polar_table.size)
        n = m.stations.s.size
        self.n_phi = n
        pts = []
        for k, sp in enumerate(prob.points):
            V = par(f"V{k}")
            if sp.tsr_bounds is not None:
                lam = var(f"tsr{k}")
                tie = lam * par(f"inv_tsr_hi{k}")
            else:
                lam = par(f"tsr{k}")
                tie = 0.0
            omega = lam * V / R
            pitch = var(f"pitch{k}") if sp.pitch_bounds is not None else par(f"pitch{k}")
            phi = var(f"phi{k}", n)
            rs = par(f"rowscale{k}", n)
            w = par(f"w{k}")
            # inlined: a call node would copy the table-sized input once more per evaluation
            # in CasADi's VM (every function copies its inputs into its work vector)
            out = m.point_function.call({"phi": phi, "p": ca.vertcat(V, omega, pitch, cv, tv),
                                         "polar": polar}, True)
            rows.append(out["residual"] * rs)
            ids.extend(("bemt", k, i) for i in range(n))
            pts.append(PointSymbols(V=V, omega=omega, pitch=pitch, T=out["thrust"],
                                    Q=out["torque"], P=out["power"], Mf=out["root_flap_moment"],
                                    alpha=out["alpha"], a=out["a"], w=w, tie=tie, model=m))
        scales = {"T": par("T_ref"), "P": par("P_ref"), "M": par("M_ref")}
        E_ref = par("E_ref")
        tie_break = par("tie_break")
        kind = prob.objective_kind
        if kind == "max_cp":
            J = sum(p.w * p.coefficients()[0] for p in pts)
        elif kind == "max_energy":
            J = sum(p.w * p.P for p in pts) / E_ref
        elif kind == "max_power":
            J = sum(p.w * p.P for p in pts) / scales["P"]
        elif kind == "min_thrust":
            J = -sum(p.w * p.T for p in pts) / scales["T"]
        else:
            J = -sum(p.w * p.Mf for p in pts) / scales["M"]
        tie = tie_break * sum(p.tie for p in pts)
        self.x = ca.vertcat(*xsyms)
        #: the problem's parameters (what callers pass as ``p``); IPOPT's are (p, polar)
        self.p = ca.vertcat(*psyms)
        self.polar = polar
        #: the polar table, once as a DM: from numpy it would cost more than a solve
        self.polar_values = table = ca.DM(m.polar_table)
        p_all = ca.vertcat(self.p, polar)
        z = ca.vertcat(*lifted)
        z_of_x = ca.vertcat(*lifted_of_x)
        w = ca.vertcat(self.x, z)  # every symbol the rows are written in
        # constraint blocks; index -1 is the induction safeguard
        self.handles: list[RowBlock] = []
        blocks = [(-1, Constraint("max_induction", 0.0))] if prob.settings.a_max is not None else []
        blocks += list(enumerate(prob.constraints))
        x_st = prob.x_stations
        for ci, c in blocks:
            for h in _constraint_rows(m, c, pts, cv, tv, x_st, chord):
                scale_sym = scales[h.scale] if isinstance(h.scale, str) else h.scale
                g = h.expr / scale_sym
                if c.kind == "pitch_monotonic" and not ca.depends_on(g, w):
                    continue  # two fixed pitches: nothing to keep on a branch
                if not ca.depends_on(g, w):
                    # a constraint on a quantity the problem does not vary: checked per solve
                    h = replace(h, index=ci, fixed=ca.Function(
                        "fixed", [self.p], [ca.substitute(h.expr, polar, table)]))
                else:
                    off = nrows()
                    h = replace(h, index=ci, rows=slice(off, off + g.shape[0]))
                    rows.append(g)
                    ids.extend((c.kind, h.point, i) for i in range(g.shape[0]))
                self.handles.append(h)
        g_w = ca.vertcat(*rows)
        f_w = -J - tie
        #: one structured id (kind, point, row) per constraint row
        self.row_ids = ids
        self.f, self.g, cv, tv, J = ca.substitute([f_w, g_w, cv, tv, J], [z], [z_of_x])
        totals = ca.substitute(ca.vertcat(*[ca.vertcat(p.T, p.Q, p.P, p.Mf) for p in pts]),
                               z, z_of_x)
        self.nlp = {"x": self.x, "p": p_all, "f": self.f, "g": self.g}
        self._lifted = (w, z, z_of_x, f_w, g_w)
        self._derivatives: dict[str, ca.Function] | None = None
        s = prob.settings
        self._ipopt = {"max_iter": s.max_iter, "tol": s.tol, "print_level": s.print_level,
                       **_IPOPT_BASE}
        self._solvers: dict[tuple, ParametricFunction] = {}
        self._requests = 0
        self._vm_functions: dict[str, ca.Function] | None = None
        self._compiled: dict[str, ca.Function] | None = None
        self._pending: dict[str, compiled.Pending] | None = None
        self.values = self._parametric(ca.Function(
            "sand_values", [self.x, p_all],
            [cv, tv, J, self.g, ca.vertcat(*[p.omega for p in pts]),
             ca.vertcat(*[p.pitch for p in pts]), totals],
            ["x", "p"], ["chord", "twist", "J", "g", "omega", "pitch", "totals"]))
        self._totals = ca.Function("sand_totals", [self.x, p_all], [totals], ["x", "p"],
                                   ["totals"])
        self._calls: dict[int, ParametricFunction] = {}

    def solver(self, warm: bool = False, lifted: bool | None = None,
               compile: bool | None = None, options: dict | None = None
               ) -> ParametricFunction:
        """IPOPT on this problem (built on first use; ``warm``: primal-dual warm start).

        ``lifted`` (default :data:`LIFTED_DERIVATIVES`): IPOPT's derivative functions are
        :meth:`derivative_functions`; False leaves them to CasADi's automatic ones on
        (x, p) (the same numbers, several times the Hessian's cost; for comparisons).
        ``compile`` (default :data:`COMPILE_NLP`): whether IPOPT's derivative functions
        are compiled C (:meth:`nlp_functions`) or run in CasADi's VM; the same numbers.
        Each call counts as one solve of this problem (see :data:`COMPILE_NLP`).
        ``options``: IPOPT options over the problem's and the warm start's (a schedule's
        rated points and a study's continuation each have their own; one solver per set).
        """
        lifted = LIFTED_DERIVATIVES if lifted is None else bool(lifted)
        self._requests += 1
        fns = self._compiled_functions(compile) if lifted else None
        extra = tuple(sorted((options or {}).items()))
        key = (warm, lifted, fns is not None, extra)
        if key not in self._solvers:
            ipopt = {**self._ipopt, **(WARM_START if warm else {}), **dict(extra)}
            opts = {"print_time": False, "error_on_fail": False, "calc_lam_p": False,
                    "ipopt": ipopt}
            if lifted:
                opts.update({k: f for k, f in (fns or self.nlp_functions()).items()
                             if k in _DERIVATIVES})
            if fns:
                # nlpsol takes its objective and rows from its function cache when they
                # are there: compiled, they read the table in place, where the VM copies
                # it on every call
                opts["cache"] = {f"nlp_{k}": fns[k] for k in ("f", "g")}
            self._solvers[key] = self._parametric(ca.nlpsol("sand", "ipopt", self.nlp, opts))
        return self._solvers[key]

    def nlp_functions(self) -> dict[str, ca.Function]:
        """IPOPT's functions on (x, (p, polar)) in CasADi's VM: the objective ``f``, the
        rows ``g``, ``grad_f`` and :meth:`derivative_functions` (``jac_g``, ``hess_lag``);
        and the points' ``totals`` (:meth:`totals`) and the ``values`` of a solution
        (:meth:`evaluate_values`), compiled with them.

        None of their code depends on the polars (a table input), so one compilation
        serves every rotor of the same structure (stations, points, rows). Compiled,
        ``f`` and ``g`` replace nlpsol's own (through its function cache); nlpsol still
        holds the symbolic problem, for anything else it derives from it."""
        if self._vm_functions is None:
            x, p = self.x, self.nlp["p"]
            f = ca.Function("nlp_f", [x, p], [self.f], ["x", "p"], ["f"])
            g = ca.Function("nlp_g", [x, p], [self.g], ["x", "p"], ["g"])
            grad = ca.Function("nlp_grad_f", [x, p], [self.f, ca.gradient(self.f, x)],
                               ["x", "p"], ["f", "grad"])
            self._vm_functions = {"f": f, "g": g, "grad_f": grad,
                                  **self.derivative_functions(), "totals": self._totals,
                                  "values": self.values.fn}
        return dict(self._vm_functions)

    def totals(self, x: ArrayLike, p: ArrayLike) -> np.ndarray:
        """(T, Q, P, M_flap) of every point, flat, at the variables ``x`` and the problem's
        parameters ``p``: compiled with IPOPT's functions when those are."""
        return self._evaluate("totals", self._totals, x, p)["totals"]

    def evaluate_values(self, x: ArrayLike, p: ArrayLike) -> dict[str, np.ndarray]:
        """:attr:`values` on numbers (flat arrays by output name), compiled with IPOPT's
        functions when those are."""
        return self._evaluate("values", self.values.fn, x, p)

    def _evaluate(self, name: str, vm: ca.Function, x, p) -> dict[str, np.ndarray]:
        fn = (self._compiled or {}).get(name, vm)
        call = self._calls.get(id(fn))
        if call is None:
            call = self._calls[id(fn)] = self._parametric(fn)
        return call.evaluate({"x": x, "p": p})

    def _compiled_functions(self, compile: bool | None) -> dict[str, ca.Function] | None:
        """The compiled :meth:`nlp_functions` when they are to be used now, else None."""
        if self._compiled is not None:
            return self._compiled or None
        mode = _compile_mode(compile)
        if mode is False:
            return None
        if mode is True:
            self._compiled = {k: compiled.compile_function(f, optimise=NLP_OPTIMISE)
                              for k, f in self.nlp_functions().items()}
        else:
            if self._pending is None:
                if self._requests < HOT_SOLVES:
                    return None
                self._pending = {k: compiled.compile_in_background(f, optimise=NLP_OPTIMISE)
                                 for k, f in self.nlp_functions().items()}
            ready = {k: job.poll() for k, job in self._pending.items()}
            if any(f is None for f in ready.values()):
                return None
            self._compiled = ready
        vm = self.nlp_functions()
        if all(self._compiled[k] is vm[k] for k in self._compiled):
            self._compiled = {}  # every one fell back to the VM (warned): the VM solver
        return self._compiled or None

    def parameters(self, p: ArrayLike) -> ca.DM:
        """IPOPT's parameter vector: the problem's ``p`` and the polar table."""
        return self._parametric(None).append(p)

    def _parametric(self, fn: ca.Function | None) -> ParametricFunction:
        return ParametricFunction(fn, self.p.shape[0], self.polar_values)

    def derivative_functions(self) -> dict[str, ca.Function]:
        """IPOPT's ``jac_g`` and ``hess_lag`` through the lifted stations
        (built on first use; see :func:`_derivative_functions`)."""
        if self._derivatives is None:
            self._derivatives = _derivative_functions(self.x, self.nlp["p"], *self._lifted)
        return self._derivatives

    def rows(self, kind: str, point: int | None = None) -> np.ndarray:
        """Indices of the constraint rows of one kind (and point), from their ids."""
        return np.array([i for i, (k, pt, _r) in enumerate(self.row_ids)
                         if k == kind and (point is None or pt == point)], int)


def _derivative_functions(x, p, w, z, z_of_x, f_w, g_w) -> dict[str, ca.Function]:
    """IPOPT's constraint Jacobian and Lagrangian Hessian, through the lifted stations.

    The rows are written in w = (x, z), z the station chord and twist, z = A x linear
    (the B-spline basis). Each station's equations involve only its own chord and twist,
    so the derivatives with respect to w are sparse and cheap; those with respect to x
    follow by the chain rule, J = J_w M, H = Mᵀ H_w M with M = dw/dx
    (constant: A is linear, so there is no second-order term). Taking the derivatives
    with respect to x directly would colour a Hessian in which every control point meets
    every station (several times the work at 8 + 8 control points).
    """
    wx = ca.vertcat(x, z_of_x)
    M = ca.sparsify(ca.DM(ca.evalf(ca.jacobian(wx, x))))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g_w.shape[0])
    jac_w = _split_jacobian(g_w, w)
    lag = lam_f * f_w + ca.dot(lam_g, g_w)
    hess_w = ca.hessian(lag, w)[0]
    jac = ca.mtimes(jac_w, M)
    hess = ca.triu(ca.mtimes(ca.mtimes(M.T, hess_w), M))
    g, jac, hess = ca.substitute([g_w, jac, hess], [z], [z_of_x])
    # the objective's gradient is one reverse sweep either way: CasADi's own (on x) is
    # the faster of the two (measured 0.28 against 0.61 ms at 48 stations)
    return {"jac_g": ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac"]),
            "hess_lag": ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess],
                                    ["x", "p", "lam_f", "lam_g"], ["hess"])}


#: A constraint row is "dense" (a rotor total: thrust, power, C_T, flap moment) when it
#: involves more than this many symbols and a quarter of them; see :func:`_split_jacobian`.
DENSE_ROW_MIN = 8


#: Split only where it at least halves the sweeps (:func:`_sweeps`).
SPLIT_GAIN = 0.5


def _sweeps(pattern: ca.Sparsity) -> int:
    """Directional sweeps of a Jacobian with this pattern: the fewer of the forward
    (column colouring) and reverse (row colouring) ones."""
    return min(pattern.uni_coloring().size2(), pattern.T.uni_coloring().size2())


def _split_jacobian(g: ca.MX, w: ca.MX) -> ca.MX:
    """dg/dw, the station-local rows and the dense rows differentiated separately.

    One colouring of the whole Jacobian must choose one mode: the totals rows (every φ)
    forbid colouring the φ columns together in forward mode, the λ and θ columns (every
    residual row) forbid colouring the residual rows together in reverse mode, so
    CasADi's one-mode colouring sweeps about once per station. Apart, the local rows
    take a few forward sweeps (their own φ, chord, twist, plus λ and θ) and the few
    dense rows one reverse sweep each: at N = 30 the schedule's Jacobian evaluates about
    2x faster, with the same sparsity and values to round-off (~1e-15). A design's rows
    (no free λ, θ) already colour in reverse mode; it is left whole.
    """
    pattern = ca.jacobian_sparsity(g, w)
    per_row = np.bincount(np.asarray(pattern.get_triplet()[0], int), minlength=g.shape[0])
    dense = (per_row > DENSE_ROW_MIN) & (per_row > 0.25 * w.shape[0])
    if not dense.any() or dense.all():
        return ca.jacobian(g, w)
    local_rows, dense_rows = np.flatnonzero(~dense), np.flatnonzero(dense)
    whole = _sweeps(pattern)
    g_local, g_dense = g[local_rows.tolist()], g[dense_rows.tolist()]
    apart = (_sweeps(ca.jacobian_sparsity(g_local, w))
             + _sweeps(ca.jacobian_sparsity(g_dense, w)))
    if apart > SPLIT_GAIN * whole:
        return ca.jacobian(g, w)  # one sweep direction already colours it (a design's rows)
    stacked = ca.vertcat(ca.jacobian(g_local, w), ca.jacobian(g_dense, w))
    order = np.argsort(np.concatenate([local_rows, dense_rows]), kind="stable")
    return stacked[order.tolist(), :]


def _constraint_rows(m, c, pts, cv, tv, x, chord) -> list[RowBlock]:
    """The symbolic blocks of constraint c: expression, scale, sense, unit, bound rule."""
    out = []

    def add(expr, scale, unit, upper=True, point=None, bound="bound", suffix=None):
        out.append(RowBlock(expr=expr, scale=scale, unit=unit, upper=upper, point=point,
                            bound=bound, suffix=suffix))

    if c.kind == "pitch_monotonic":
        for k in range((c.point or 0), len(pts) - 1):
            d = pts[k + 1].pitch - pts[k].pitch
            add(d, 1.0, "rad", upper=False, point=k, bound="zero", suffix=f" [{k}→{k + 1}]")
        return out
    load = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "tip_speed",
            "stall_margin", "max_induction")
    if c.kind in load:
        sel = range(len(pts)) if c.point is None else [c.point]
        for k in sel:
            p = pts[k]
            suf = None if len(sel) == 1 else f" [point {k}]"
            if c.kind == "thrust":
                add(p.T, "T", "N", point=k, suffix=suf)
            elif c.kind == "ct":
                add(p.coefficients()[1], 1.0, "-", point=k, suffix=suf)
            elif c.kind == "root_flap_moment":
                add(p.Mf, "M", "N m", point=k, suffix=suf)
            elif c.kind == "power_min":
                add(p.P, "P", "W", upper=False, point=k, suffix=suf)
            elif c.kind == "power_max":
                add(p.P, "P", "W", point=k, suffix=suf)
            elif c.kind == "tip_speed":
                add(p.omega * m.rotor.tip_radius, 100.0, "m/s", point=k, suffix=suf)
            elif c.kind == "stall_margin":
                # margin = α_stall − α (deg) ≥ bound, at the lifting sections only
                lifting = np.flatnonzero(m.polars.lifting[m.point_station])
                if lifting.size:
                    margin = (ca.DM(m.stations.alpha_stall[lifting])
                              - p.alpha[lifting.tolist()]) * 180 / np.pi
                    add(margin, 1.0, "deg", upper=False, point=k, suffix=suf)
            else:
                add(p.a, 1.0, "-", point=k, suffix=suf)
        return out
    cs = chord_scale(chord)
    if c.kind == "max_chord":
        add(cv, cs, "m")
    elif c.kind == "min_chord":
        add(cv, cs, "m", upper=False)
    elif c.kind == "chord_monotonic":
        i_max = int(np.argmax(chord.ref))
        if i_max < x.size - 1:
            add(cv[i_max + 1:] - cv[i_max:-1], cs, "m", bound="zero")
    elif c.kind in ("chord_slope", "twist_slope"):
        ds = np.diff(x)
        if c.kind == "chord_slope":
            slope, unit = (cv[1:] - cv[:-1]) / ds, "m/m"
        else:
            slope, unit = (tv[1:] - tv[:-1]) / ds * 180.0 / np.pi, "deg/m"
        add(slope, 1.0, unit)
        add(slope, 1.0, unit, upper=False, bound="neg", suffix=" (negative)")
    elif c.kind in ("solidity_max", "solidity_min"):
        sig = solidity(m.rotor.n_blades, cv, x)
        add(sig, 1.0, "-", upper=c.kind == "solidity_max")
    return out


#: Built problems per model, keyed by structure: built once, re-solved with new numbers.
_BUILT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_BUILT_LOCK = threading.Lock()


def built_problem(prob: ProblemLike) -> BuiltProblem:
    """The built problem of ``prob``'s structure on its model (built on first use)."""
    key = prob.structure
    with _BUILT_LOCK:
        per_model = _BUILT.setdefault(prob.model, {})
        b = per_model.get(key)
    if b is None:
        b = BuiltProblem(prob, prob.chord, prob.twist)
        with _BUILT_LOCK:
            per_model[key] = b
    return b


def clear_built() -> None:
    """Forget every built problem (tests: the next solve builds afresh)."""
    with _BUILT_LOCK:
        _BUILT.clear()


def chord_scale(chord: Distribution) -> float:
    return float(np.max(chord.ref))
