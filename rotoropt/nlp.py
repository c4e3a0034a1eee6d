"""The simultaneous-analysis-and-design (SAND) problem, assembled in one place.

One CasADi ``Opti`` problem holds, for every operating point k, the inflow
angles φ_k of every station (and azimuth sector) as variables, and the BEMT
residual R(φ_k; V_k, Ω_k, θ_k, c, β) = 0 (:mod:`rotoropt.bemt`, the same
equations the analysis solves) as equality constraints. Chord and twist are
cubic B-splines along the span whose control points are variables; pitch and
rotor speed of each point may be variables too. IPOPT then moves induction and
design together, with exact first and second derivatives.

Every named constraint keeps its CasADi handle so that its multiplier can be
read after the solve and converted into a shadow price in physical units:
with the objective f = −J / J_ref (J the quantity maximised) and a constraint
g = G / G_ref ≤ b / G_ref, IPOPT's multiplier λ ≥ 0 gives
dJ*/db = λ J_ref / G_ref.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.interpolate import BSpline

from .errors import InputError
from .operating import RPM, BEMTModel

#: IPOPT statuses that mean "optimal": anything else is reported as not optimal.
OPTIMAL = ("Solve_Succeeded",)
ACCEPTABLE = ("Solved_To_Acceptable_Level",)
INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed",
              "Local_Infeasibility", "Error_In_Step_Computation")

#: Primal infeasibility of a stopped solve above which no feasible design was found.
INFEASIBLE_TOL = 1e-4


def ipopt_verdict(status: str) -> str:
    """rotoropt's verdict on an IPOPT return status: optimal only if IPOPT says so."""
    if status in OPTIMAL:
        return "optimal"
    if status in ACCEPTABLE:
        return "acceptable"
    if status in INFEASIBLE:
        return "infeasible"
    return "failed"


OBJECTIVES = ("max_cp", "max_power", "max_energy", "min_thrust", "min_root_flap_moment")
CONSTRAINT_KINDS = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "max_chord",
                    "min_chord",
                    "chord_monotonic", "chord_slope", "twist_slope", "stall_margin",
                    "max_induction", "tip_speed", "solidity_max", "solidity_min",
                    "pitch_monotonic")


@dataclass(frozen=True)
class OperatingSpec:
    """One design operating point.

    ``tsr`` or ``rpm`` fixes the rotor speed; ``tsr_bounds`` frees it.
    ``pitch_bounds`` frees the pitch (deg). ``weight`` weights the point in a
    multi-point objective.
    """

    wind: float = 10.0
    tsr: float | None = None
    rpm: float | None = None
    pitch_deg: float = 0.0
    tsr_bounds: tuple[float, float] | None = None
    pitch_bounds: tuple[float, float] | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.wind) and self.wind > 0):
            raise InputError("wind speed must be > 0 m/s", field="wind", value=self.wind)
        if self.tsr is None and self.rpm is None and self.tsr_bounds is None:
            raise InputError("an operating point needs tsr, rpm or tsr_bounds", field="tsr")
        if self.tsr is not None and self.rpm is not None:
            raise InputError("give tsr or rpm, not both", field="tsr/rpm",
                             value=(self.tsr, self.rpm))
        for nm in ("tsr_bounds", "pitch_bounds"):
            b = getattr(self, nm)
            if b is not None and not (len(b) == 2 and b[0] <= b[1]):
                raise InputError("bounds must be [low, high] with low <= high", field=nm, value=b)
        if self.weight < 0:
            raise InputError("weight must be >= 0", field="weight", value=self.weight)
        for nm in ("tsr", "rpm"):
            v = getattr(self, nm)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise InputError(f"{nm} must be > 0", field=nm, value=v)
        if self.tsr is not None and self.tsr_bounds is not None and not (
                self.tsr_bounds[0] <= self.tsr <= self.tsr_bounds[1]):
            raise InputError("tsr must lie within tsr_bounds", field="tsr", value=self.tsr)
        if self.pitch_bounds is not None and not (
                self.pitch_bounds[0] <= self.pitch_deg <= self.pitch_bounds[1]):
            raise InputError("pitch_deg must lie within pitch_bounds", field="pitch_deg",
                             value=self.pitch_deg)


@dataclass(frozen=True)
class DesignVariables:
    """Chord and twist as B-spline control points along the span.

    ``chord_points``/``twist_points``: number of control points (0 freezes the
    distribution; a value ≥ the station count puts one per station).
    Bounds are in m and deg. ``freeze_root_chord``/``freeze_root_twist`` hold the
    innermost control point at its reference value.
    """

    chord_points: int = 8
    twist_points: int = 8
    chord_bounds: tuple[float, float] = (0.05, 20.0)
    twist_bounds_deg: tuple[float, float] = (-20.0, 45.0)
    freeze_root_chord: bool = True
    freeze_root_twist: bool = False

    def __post_init__(self) -> None:
        for nm in ("chord_points", "twist_points"):
            v = getattr(self, nm)
            if not isinstance(v, (int, np.integer)) or v < 0 or v in (1, 2, 3):
                raise InputError("control points must be 0 (frozen) or >= 4", field=nm, value=v)
        if not (0 < self.chord_bounds[0] < self.chord_bounds[1]):
            raise InputError("chord bounds must satisfy 0 < low < high", field="chord_bounds",
                             value=self.chord_bounds)
        if not (self.twist_bounds_deg[0] < self.twist_bounds_deg[1]):
            raise InputError("twist bounds must satisfy low < high", field="twist_bounds_deg",
                             value=self.twist_bounds_deg)


@dataclass(frozen=True)
class Constraint:
    """A named design constraint.

    kind
        One of :data:`CONSTRAINT_KINDS`. Caps are upper bounds (thrust N, ct,
        root_flap_moment N m, max_chord m, chord_slope and twist_slope per m of
        span (twist in deg/m), max_induction, tip_speed m/s, solidity_max);
        ``power_max`` (W, e.g. rated power) is an upper bound too;
        ``pitch_monotonic`` requires θ_{k+1} ≥ θ_k for the points from ``point`` on
        (the feather branch of a schedule);
        ``power_min`` (W), ``min_chord`` (m) and ``solidity_min`` are lower
        bounds; ``stall_margin`` (deg) requires α ≤ α_stall − margin at every
        station; ``chord_monotonic`` needs no bound.
    point
        The operating point (index) a load constraint applies to; ``None`` = all.
    """

    kind: str
    bound: float = 0.0
    point: int | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in CONSTRAINT_KINDS:
            raise InputError(f"unknown constraint kind; known: {', '.join(CONSTRAINT_KINDS)}",
                             field="constraints.kind", value=self.kind)
        if not np.isfinite(self.bound):
            raise InputError("bound must be finite", field=f"constraints.{self.kind}",
                             value=self.bound)
        if not self.name:
            object.__setattr__(self, "name", self.kind.replace("_", " "))


@dataclass(frozen=True)
class SolverSettings:
    """IPOPT settings and model safeguards.

    ``a_max`` bounds the axial induction at every station (the optimiser would
    otherwise farm the empirical heavy-loading law); ``tie_break`` adds
    ε Σ λ_k/λ_max,k to the objective so that degenerate optima (rated power)
    prefer the highest rotor speed, as in :mod:`rotoropt.schedule`.
    """

    max_iter: int = 500
    tol: float = 1e-9
    print_level: int = 0
    a_max: float | None = 0.5
    tie_break: float = 0.0


@dataclass
class ConstraintReport:
    name: str
    kind: str
    value: float
    bound: float
    active: bool
    shadow_price: float
    unit: str
    shadow_price_power: float | None = None
    power_unit: str | None = None
    violation: float = 0.0
    multiplier: float = 0.0

    def as_dict(self) -> dict:
        d = {"name": self.name, "kind": self.kind, "value": self.value, "bound": self.bound,
             "active": self.active, "violation": self.violation,
             "shadow_price": self.shadow_price, "shadow_price_unit": self.unit}
        if self.shadow_price_power is not None:
            d["shadow_price_power"] = self.shadow_price_power
            d["shadow_price_power_unit"] = self.power_unit
        return d

    def describe(self) -> str:
        """'thrust: 0.83 W of power per N' style, for summaries."""
        if self.shadow_price_power is not None:
            return f"{self.name}: {self.shadow_price_power:.4g} {self.power_unit}"
        return f"{self.name}: {self.shadow_price:.4g} {self.unit}"


@dataclass
class DesignResult:
    """What a SAND solve returns. ``status`` is ``optimal`` only if IPOPT said so."""

    status: str
    solver_status: str
    iterations: int
    solve_time: float
    objective: float
    chord: np.ndarray
    twist_deg: np.ndarray
    pitch_deg: np.ndarray
    rpm: np.ndarray
    phi: list
    cp: np.ndarray
    ct: np.ndarray
    power: np.ndarray
    thrust: np.ndarray
    root_flap_moment: np.ndarray
    constraints: list = field(default_factory=list)
    chord_ctrl: np.ndarray | None = None
    twist_ctrl: np.ndarray | None = None
    tsr: np.ndarray | None = None
    build_time: float = 0.0
    message: str = ""

    @property
    def optimal(self) -> bool:
        return self.status == "optimal"


def bspline_basis(x: np.ndarray, n_points: int, degree: int = 3) -> np.ndarray:
    """Matrix A with A @ c = the clamped cubic B-spline with n control points at x."""
    x = np.asarray(x, float)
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


class _Distribution:
    """A design distribution along the interior stations: control points or frozen values."""

    def __init__(self, opti, x, ref, n_points, bounds, freeze_root):
        self.ref = np.asarray(ref, float)
        self.n = n_points
        if n_points == 0:
            self.values = ca.DM(self.ref)
            self.var = None
            self.basis = None
            return
        if n_points >= x.size:
            self.basis = np.eye(x.size)
        else:
            self.basis = bspline_basis(x, n_points)
        ctrl0, *_ = np.linalg.lstsq(self.basis, self.ref, rcond=None)
        self.scale = float(np.max(np.abs(self.ref))) or 1.0
        self.var = opti.variable(self.basis.shape[1])
        self.ctrl0 = ctrl0
        opti.set_initial(self.var, ctrl0 / self.scale)
        lo, hi = bounds
        opti.subject_to(opti.bounded(lo / self.scale, self.var, hi / self.scale))
        if freeze_root:
            opti.subject_to(self.var[0] == ctrl0[0] / self.scale)
        # a dense DM would make every station depend on every control point structurally
        self.values = ca.mtimes(ca.sparsify(ca.DM(self.basis)), self.var * self.scale)


class SANDProblem:
    """Build and solve a design NLP on a :class:`~rotoropt.operating.BEMTModel`."""

    def __init__(self, model: BEMTModel, points: list[OperatingSpec], variables: DesignVariables,
                 objective: str = "max_cp", constraints: list[Constraint] = (),
                 settings: SolverSettings | None = None) -> None:
        if objective not in OBJECTIVES:
            raise InputError(f"unknown objective; known: {', '.join(OBJECTIVES)}",
                             field="objective", value=objective)
        if not points:
            raise InputError("a design problem needs at least one operating point", field="points")
        for c in constraints:
            if c.point is not None and not 0 <= c.point < len(points):
                raise InputError(f"constraint '{c.name}' names operating point {c.point}, but "
                                 f"there are {len(points)}", field="constraints.point",
                                 value=c.point)
        self.model = model
        self.points = list(points)
        self.variables = variables
        self.objective_kind = objective
        self.constraints = list(constraints)
        self.settings = settings or SolverSettings()

    # -------------------------------------------------------------- assembly
    def _build(self, initial: DesignResult | None = None):
        m = self.model
        rotor = m.rotor
        opti = ca.Opti()
        idx = np.flatnonzero(m.interior)
        x = rotor.blade.span[idx]
        v = self.variables
        chord = _Distribution(opti, x, rotor.blade.chord[idx], min(v.chord_points, x.size),
                              v.chord_bounds, v.freeze_root_chord)
        twist = _Distribution(opti, x, np.radians(rotor.blade.twist_deg[idx]),
                              min(v.twist_points, x.size), np.radians(v.twist_bounds_deg),
                              v.freeze_root_twist)
        R = m.rotor_radius
        q_area = 0.5 * m.rho * m.area
        pts = []
        for sp in self.points:
            V = sp.wind
            if sp.tsr_bounds is not None:
                lam = opti.variable()
                opti.subject_to(opti.bounded(sp.tsr_bounds[0], lam, sp.tsr_bounds[1]))
                lam0 = sp.tsr if sp.tsr is not None else 0.5 * sum(sp.tsr_bounds)
                opti.set_initial(lam, lam0)
                omega = lam * V / R
                tie = lam / sp.tsr_bounds[1]
            else:
                lam0 = sp.tsr if sp.tsr is not None else sp.rpm * RPM * R / V
                omega = lam0 * V / R
                tie = 0.0
            if sp.pitch_bounds is not None:
                th = opti.variable()
                opti.subject_to(opti.bounded(np.radians(sp.pitch_bounds[0]), th,
                                             np.radians(sp.pitch_bounds[1])))
                opti.set_initial(th, np.radians(sp.pitch_deg))
                pitch = th
            else:
                pitch = np.radians(sp.pitch_deg)
            # start from the analysis of the reference blade at this point
            omega0 = lam0 * V / R
            ref = m.solve(V, omega0 / RPM, sp.pitch_deg)
            phi = opti.variable(m.stations.s.size)
            opti.set_initial(phi, self._consistent_start(ref, V, omega0, sp.pitch_deg,
                                                         chord, twist))
            opti.subject_to(opti.bounded(1e-4, phi, np.pi / 2))
            p = ca.vertcat(V, omega, pitch, chord.values, twist.values)
            out = m.point_function(phi, p)
            res, T, Q, P, Mf, alpha, a, _cl = out
            # Ning's residual grows like 1/λ_r near the hub; rows scaled by λ_r/(1 + λ_r)
            # (at the start) weigh every station alike in IPOPT's feasibility measure
            ctx = m.numeric_context(V, omega0, np.radians(sp.pitch_deg))
            lam_r = np.abs(ctx["vy"] / ctx["vx"])
            opti.subject_to(res * ca.DM(lam_r / (1.0 + lam_r)) == 0)
            pts.append(dict(spec=sp, V=V, omega=omega, pitch=pitch, phi=phi, T=T, Q=Q, P=P,
                            Mf=Mf, alpha=alpha, a=a, ref=ref, q=q_area * V**2, tie=tie))
        # reference values for scaling
        P_ref = max(abs(p["ref"].power) for p in pts) or 1.0
        T_ref = max(abs(p["ref"].thrust) for p in pts) or 1.0
        M_ref = max(abs(p["ref"].root_flap_moment) for p in pts) or 1.0
        weights = np.array([p["spec"].weight for p in pts], float)
        if weights.sum() <= 0:
            raise InputError("operating-point weights sum to zero", field="weight")
        kind = self.objective_kind
        if kind != "max_energy":
            weights = weights / weights.sum()
        if kind == "max_cp":
            J = sum(w * p["P"] / (p["q"] * p["V"]) for w, p in zip(weights, pts))
            J_ref, J_unit = 1.0, "CP"
            # a CP price times the weighted ½ρV³A is a price in watts of (weighted) power
            self._cp_to_power = float(sum(w * p["q"] * p["V"] for w, p in zip(weights, pts)))
        elif kind == "max_energy":
            # Σ w_i P_i with w_i in hours (e.g. AEP weights): the objective is energy in Wh
            E_ref = float(sum(w * abs(p["ref"].power) for w, p in zip(weights, pts))) or 1.0
            J = sum(w * p["P"] for w, p in zip(weights, pts)) / E_ref
            J_ref, J_unit = E_ref, "Wh"
        elif kind == "max_power":
            J = sum(w * p["P"] for w, p in zip(weights, pts)) / P_ref
            J_ref, J_unit = P_ref, "W"
        elif kind == "min_thrust":
            J = -sum(w * p["T"] for w, p in zip(weights, pts)) / T_ref
            J_ref, J_unit = -T_ref, "N"
        else:
            J = -sum(w * p["Mf"] for w, p in zip(weights, pts)) / M_ref
            J_ref, J_unit = -M_ref, "N m"
        tie = self.settings.tie_break * sum(p["tie"] for p in pts)
        opti.minimize(-J - tie)
        handles = []
        if self.settings.a_max is not None:
            # the safeguard is a constraint like any other: reported, with its shadow price
            guard = Constraint("max_induction", self.settings.a_max,
                               name="induction safeguard a <= a_max")
            handles.extend(self._add_constraint(opti, guard, pts, chord, twist, x, {}))
        for c in self.constraints:
            handles.extend(self._add_constraint(opti, c, pts, chord, twist, x, dict(
                P=P_ref, T=T_ref, M=M_ref, R=R)))
        ipopt = {"max_iter": self.settings.max_iter, "tol": self.settings.tol,
                 "print_level": self.settings.print_level, "sb": "yes",
                 "mu_strategy": "adaptive"}
        opti.solver("ipopt", {"print_time": False, "error_on_fail": False}, ipopt)
        if initial is not None:
            self._warm_start(opti, pts, chord, twist, initial)
        return opti, pts, chord, twist, handles, (J, J_ref, J_unit)

    def _consistent_start(self, ref, V, omega, pitch_deg, chord, twist) -> np.ndarray:
        """φ that solves the BEMT equations for the *spline-fitted* start blade.

        The control points start from a least-squares fit of the reference blade; the
        reference analysis solves the unfitted blade. A Newton solve from the reference
        φ on the fitted blade gives IPOPT a start that satisfies the equalities.
        """
        m = self.model
        c0 = np.array(ca.evalf(ca.substitute(chord.values, chord.var, chord.ctrl0 / chord.scale))
                      if chord.var is not None else chord.values).ravel()
        t0 = np.array(ca.evalf(ca.substitute(twist.values, twist.var, twist.ctrl0 / twist.scale))
                      if twist.var is not None else twist.values).ravel()
        p = m.parameters(V, omega, np.radians(pitch_deg), c0, t0)
        phi = np.array(m.rootfinder(ref.phi_points, p)).ravel()
        res = np.array(m.residual_function(phi, p)).ravel()
        ok = (np.all(np.isfinite(phi)) and np.all(np.abs(res) < 1e-8)
              and np.all((phi > 0) & (phi <= np.pi / 2)))
        return phi if ok else ref.phi_points

    def _warm_start(self, opti, pts, chord, twist, initial: DesignResult) -> None:
        """Start from a neighbouring solution (continuation along a sweep)."""
        for dist, ctrl in ((chord, initial.chord_ctrl), (twist, initial.twist_ctrl)):
            if dist.var is not None and ctrl is not None and ctrl.size == dist.var.shape[0]:
                opti.set_initial(dist.var, ctrl)
        if len(initial.phi) == len(pts):
            for k, p in enumerate(pts):
                if initial.phi[k].size == p["phi"].shape[0]:
                    opti.set_initial(p["phi"], initial.phi[k])
                if isinstance(p["pitch"], ca.MX):
                    opti.set_initial(p["pitch"], np.radians(initial.pitch_deg[k]))
                if p["spec"].tsr_bounds is not None and initial.tsr is not None:
                    opti.set_initial(p["tie"] * p["spec"].tsr_bounds[1], initial.tsr[k])

    def _add_constraint(self, opti, c: Constraint, pts, chord, twist, x, ref):
        """Add constraint c; return [(constraint, handle expression, g, scale, sign, unit)]."""
        out = []
        sel = pts if (c.point is None or c.kind == "pitch_monotonic") else [pts[c.point]]
        if c.kind == "pitch_monotonic":
            sel = []

        def add(expr, bound, scale, unit, upper=True, label=None):
            g = expr / scale
            b = bound / scale
            if not isinstance(g, ca.MX) or not ca.depends_on(g, opti.x):
                # a constraint on a quantity the problem does not vary: check it once
                val = np.atleast_1d(np.array(ca.evalf(g) if isinstance(g, ca.MX) else g,
                                             float)).ravel()
                ok = np.all(val <= b + 1e-12) if upper else np.all(val >= b - 1e-12)
                if not ok:
                    raise InputError(f"constraint '{label or c.name}' acts on a fixed quantity "
                                     "and is violated; free the variable or change the bound",
                                     field=f"constraints.{c.kind}", value=c.bound)
                out.append(dict(constraint=c, label=label or c.name, g=None, expr=expr,
                                bound=bound, scale=scale, upper=upper, unit=unit, handle=None,
                                fixed=val * scale))
                return
            h = g <= b if upper else g >= b
            opti.subject_to(h)
            out.append(dict(constraint=c, label=label or c.name, g=g, expr=expr, bound=bound,
                            scale=scale, upper=upper, unit=unit, handle=h))

        k0 = pts.index(sel[0]) if sel else 0
        for j, p in enumerate(sel):
            lab = c.name if len(sel) == 1 else f"{c.name} [point {k0 + j}]"
            if c.kind == "thrust":
                add(p["T"], c.bound, ref["T"], "N", label=lab)
            elif c.kind == "ct":
                add(p["T"] / p["q"], c.bound, 1.0, "-", label=lab)
            elif c.kind == "root_flap_moment":
                add(p["Mf"], c.bound, ref["M"], "N m", label=lab)
            elif c.kind == "power_min":
                add(p["P"], c.bound, ref["P"], "W", upper=False, label=lab)
            elif c.kind == "power_max":
                add(p["P"], c.bound, ref["P"], "W", label=lab)
            elif c.kind == "tip_speed":
                add(p["omega"] * ref["R"], c.bound, 100.0, "m/s", label=lab)
            elif c.kind == "stall_margin":
                # margin = α_stall − α (deg) ≥ bound, at the lifting sections only
                st = self.model.stations
                lifting = np.flatnonzero(self.model.polars.lifting[self.model.point_station])
                if lifting.size:
                    margin = (ca.DM(st.alpha_stall[lifting]) - p["alpha"][lifting]) * 180 / np.pi
                    add(margin, c.bound, 1.0, "deg", upper=False, label=lab)
            elif c.kind == "max_induction":
                add(p["a"], c.bound, 1.0, "-", label=lab)
        if c.kind in ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "tip_speed",
                      "stall_margin", "max_induction"):
            return out
        if c.kind == "pitch_monotonic":
            start = c.point or 0
            for k in range(start, len(pts) - 1):
                d = pts[k + 1]["pitch"] - pts[k]["pitch"]
                if isinstance(d, ca.MX):
                    add(d, 0.0, 1.0, "rad", upper=False, label=f"{c.name} [{k}→{k + 1}]")
            return out
        cv = chord.values
        tv = twist.values
        B = self.model.rotor.n_blades
        if c.kind == "max_chord":
            add(cv, c.bound, chord_scale(chord), "m")
        elif c.kind == "min_chord":
            add(cv, c.bound, chord_scale(chord), "m", upper=False)
        elif c.kind == "chord_monotonic":
            i_max = int(np.argmax(chord.ref))
            if i_max < x.size - 1:
                d = cv[i_max + 1:] - cv[i_max:-1]
                add(d, 0.0, chord_scale(chord), "m")
        elif c.kind == "chord_slope":
            ds = np.diff(x)
            slope = (cv[1:] - cv[:-1]) / ds
            add(slope, c.bound, 1.0, "m/m")
            add(slope, -c.bound, 1.0, "m/m", upper=False, label=f"{c.name} (negative)")
        elif c.kind == "twist_slope":
            ds = np.diff(x)
            slope = (tv[1:] - tv[:-1]) / ds * 180.0 / np.pi
            add(slope, c.bound, 1.0, "deg/m")
            add(slope, -c.bound, 1.0, "deg/m", upper=False, label=f"{c.name} (negative)")
        elif c.kind in ("solidity_max", "solidity_min"):
            sig = B * cv / (2 * np.pi * x)
            add(sig, c.bound, 1.0, "-", upper=c.kind == "solidity_max")
        return out

    # ----------------------------------------------------------------- solve
    def solve(self, initial: DesignResult | None = None) -> DesignResult:
        """Solve; ``initial`` warm-starts from a neighbouring solution of the same problem.

        ``solve_time`` covers assembly and solve; ``build_time`` the assembly (NLP,
        reference analyses, derivative generation) alone.
        """
        t0 = time.perf_counter()
        opti, pts, chord, twist, handles, (J, J_ref, J_unit) = self._build(initial)
        t_build = time.perf_counter() - t0
        try:
            sol = opti.solve_limited()
            val = sol.value
            stats = sol.stats()
        except RuntimeError as exc:
            # Opti raises for some IPOPT exits (infeasibility among them): read its status
            try:
                stats = opti.stats()
                val = opti.debug.value
            except RuntimeError:
                return self._failed(f"IPOPT stopped: {exc}", t0)
        status = str(stats.get("return_status", "unknown"))
        iters = int(stats.get("iter_count", -1))
        verdict = ipopt_verdict(status)
        inf_pr = stats.get("iterations", {}).get("inf_pr", [0.0])
        if verdict == "failed" and inf_pr and inf_pr[-1] > INFEASIBLE_TOL:
            # IPOPT gave up while still far from every constraint being met (e.g. at the
            # iteration limit): no feasible design was found
            verdict = "infeasible"
        chord_v = np.array(val(chord.values)).ravel()
        twist_v = np.degrees(np.array(val(twist.values)).ravel())
        reports = []
        for h in handles:
            reports.append(self._report(h, val, opti, J_ref, J_unit, verdict == "optimal"))
        phis, totals = self._polish(pts, val, chord, twist, verdict)
        res = DesignResult(
            status=verdict, solver_status=status, iterations=iters,
            solve_time=time.perf_counter() - t0, objective=float(val(J)) * (J_ref if J_unit != "CP" else 1.0),
            chord=chord_v, twist_deg=twist_v,
            chord_ctrl=None if chord.var is None else np.array(val(chord.var)).ravel(),
            twist_ctrl=None if twist.var is None else np.array(val(twist.var)).ravel(),
            tsr=np.array([float(val(p["omega"])) * self.model.rotor_radius / p["V"] for p in pts]),
            build_time=t_build,
            pitch_deg=np.array([float(np.degrees(val(p["pitch"]))) for p in pts]),
            rpm=np.array([float(val(p["omega"])) / RPM for p in pts]),
            phi=phis,
            cp=np.array([t[2] / (p["q"] * p["V"]) for t, p in zip(totals, pts)]),
            ct=np.array([t[0] / p["q"] for t, p in zip(totals, pts)]),
            power=np.array([t[2] for t in totals]),
            thrust=np.array([t[0] for t in totals]),
            root_flap_moment=np.array([t[3] for t in totals]),
            constraints=reports,
        )
        if verdict != "optimal":
            # at, past, or pulling on their bounds (in an infeasible iterate the multipliers
            # point at the constraints that conflict)
            involved = [r.name for r in reports
                        if r.violation > 1e-6 or r.active or r.multiplier > 1e-6]
            what = ("infeasible: IPOPT found no design satisfying the constraints"
                    if verdict == "infeasible" else
                    f"not optimal: IPOPT stopped with {status}; the last iterate is not a result")
            res.message = (f"{what}; constraints involved: "
                           f"{', '.join(involved) if involved else 'the BEMT equations'}")
        return res

    def _polish(self, pts, val, chord, twist, verdict):
        """φ and totals of the returned design, polished by Newton at fixed design.

        IPOPT meets the (scaled) BEMT rows to its tolerance; one Newton solve of the
        analysis at the optimal chord, twist, Ω and θ makes the reported φ and loads the
        exact analysis of the reported design. Where Newton moves φ by more than 1e-6
        (it should not, at a converged optimum), IPOPT's values are kept.
        """
        m = self.model
        c = np.array(val(chord.values)).ravel()
        t = np.array(val(twist.values)).ravel()
        phis, totals = [], []
        for p in pts:
            phi = np.array(val(p["phi"])).ravel()
            par = m.parameters(p["V"], float(val(p["omega"])), float(val(p["pitch"])), c, t)
            if verdict in ("optimal", "acceptable"):
                new = np.array(m.rootfinder(phi, par)).ravel()
                if np.all(np.isfinite(new)) and np.max(np.abs(new - phi)) < 1e-6:
                    phi = new
            phis.append(phi)
            totals.append([float(v) for v in m.totals_function(phi, par)])
        return phis, totals

    def _report(self, h, val, opti, J_ref, J_unit, optimal: bool) -> ConstraintReport:
        """Value, activity and shadow price of one named constraint (possibly many rows)."""
        if h["handle"] is None:
            expr = np.atleast_1d(h["fixed"])
            lam = np.zeros_like(expr)
            g = expr / h["scale"]
        else:
            g = np.atleast_1d(np.array(val(h["g"])).ravel())
            lam = np.atleast_1d(np.array(val(opti.dual(h["handle"]))).ravel())
            expr = np.atleast_1d(np.array(val(h["expr"])).ravel())
        gb = h["bound"] / h["scale"]
        slack = (gb - g) if h["upper"] else (g - gb)
        i = int(np.argmin(slack))  # the row nearest (or furthest past) its bound
        tol = 1e-6 * max(1.0, abs(gb))
        # active means at its bound: interior-point multipliers of slack rows are not zero
        active = bool(slack[i] < tol)
        # moving the bound moves every row: dJ*/d(bound) = Σ λ_i J_ref / scale (sign flips
        # for a lower bound); prices mean nothing unless IPOPT converged
        near = slack < tol
        price = float(np.sum(np.abs(lam[near])) * J_ref / h["scale"]) * (1.0 if h["upper"] else -1.0)
        if not active or not optimal:
            price = 0.0
        rep = ConstraintReport(
            name=h["label"], kind=h["constraint"].kind, value=float(expr[i]),
            bound=float(h["bound"]), active=active, shadow_price=price,
            unit=f"{J_unit} per {h['unit']}", violation=float(max(0.0, -slack[i]) * h["scale"]),
            multiplier=float(np.max(np.abs(lam))) if lam.size else 0.0)
        if J_unit == "CP":
            rep.shadow_price_power = price * self._cp_to_power
            rep.power_unit = f"W of power per {h['unit']}"
        return rep

    def _failed(self, message, t0):
        n = len(self.points)
        z = np.full(n, np.nan)
        return DesignResult(status="failed", solver_status="evaluation error", iterations=-1,
                            solve_time=time.perf_counter() - t0, objective=float("nan"),
                            chord=np.array([]), twist_deg=np.array([]), pitch_deg=z, rpm=z,
                            phi=[], cp=z, ct=z, power=z, thrust=z, root_flap_moment=z,
                            message=message)


def chord_scale(chord: _Distribution) -> float:
    return float(np.max(chord.ref))
