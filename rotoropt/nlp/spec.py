"""The simultaneous-analysis-and-design (SAND) problem, assembled in one place.

One IPOPT problem holds, for every operating point k, the inflow angles φ_k of
every station (and azimuth sector) as variables, and the BEMT residual
R(φ_k; V_k, Ω_k, θ_k, c, β) = 0 (the model's point function,
:attr:`rotoropt.analysis.operating.BEMTModel.point_function`, the same equations the analysis
solves) as equality constraints. Chord and twist are cubic B-splines along the span
whose control points are variables, or frozen (then they are parameters); pitch and
rotor speed of each point may be variables too. IPOPT then moves induction and
design together, with exact first and second derivatives.

The symbolic problem (:class:`BuiltProblem`) is built once per model and
*structure* and re-solved: wind speeds, fixed tip-speed ratios and pitches, the
frozen blade, bounds, weights, scales and constraint bounds are numbers. Design runs,
studies (which re-solve it warm-started in primal and dual) and schedules (the same
problem with the blade frozen, :mod:`rotoropt.schedule.optimal`) all solve it.

Every constraint row carries a structured id ``(kind, point, row)``; one function
(:func:`activity`) decides activity and the multiplier sum that is a shadow price in
physical units: with the objective f = −J / J_ref (J the quantity maximised) and a
constraint g = G / G_ref ≤ b / G_ref, IPOPT's multiplier λ ≥ 0 gives
dJ*/db = λ J_ref / G_ref.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotoropt.analysis.operating import RPM, TOTALS, BEMTModel
from rotoropt.errors import InputError
from rotoropt.nlp.records import (
    GAUGE_MESSAGE,
    INFEASIBLE_TOL,
    OBJECTIVES,
    Constraint,
    ConstraintReport,
    DesignResult,
    DesignVariables,
    OperatingSpec,
    SolverSettings,
    has_pitch_twist_gauge,
    ipopt_verdict,
)
from rotoropt.nlp.sand import (
    BuiltProblem,
    Distribution,
    RowBlock,
    activity,
    built_problem,
)


@dataclass(frozen=True)
class ConstraintHandle:
    """A row block of a built problem with this problem's numbers: the constraint it
    belongs to, its bound and scale, its label, and (for a quantity the problem does not
    vary) the value checked at set-up."""

    block: RowBlock
    constraint: Constraint
    bound: float
    scale: float
    label: str
    fixed_value: np.ndarray | None = None


@dataclass(frozen=True)
class Arguments:
    """The numbers of one solve of a built problem: IPOPT's start, parameters and bounds,
    the constraint handles, the objective's reference and unit, and ½ρAV² per point."""

    x0: np.ndarray
    p: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    handles: list[ConstraintHandle]
    J_ref: float
    J_unit: str
    q: list[float]

    def solver_args(self) -> dict[str, np.ndarray]:
        """The keywords of IPOPT's call."""
        return dict(x0=self.x0, p=self.p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg,
                    ubg=self.ubg)

#: Reference analyses and φ starts per model (:meth:`SANDProblem._start`), the newest
#: few hundred points of each.
_STARTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_STARTS_LOCK = threading.Lock()
_STARTS_PER_MODEL = 256


class SANDProblem:
    """A design NLP on a :class:`~rotoropt.analysis.operating.BEMTModel`.

    The symbolic problem depends only on the *structure* (objective, which of λ and θ are
    free at each point, control-point counts, constraint kinds and points, IPOPT
    settings); wind speeds, fixed λ and θ, bounds, weights, scales and constraint bounds
    are numbers passed to one built problem per model and structure, so a second
    ``SANDProblem`` with new numbers (a study point, a design of the same file) re-solves
    the already built problem.
    """

    #: IPOPT options of a solve warm-started in primal and dual (``solve(warm_dual=True)``)
    #: over :data:`rotoropt.nlp.sand.WARM_START`; None: those alone.
    warm_options: dict | None = None

    def __init__(self, model: BEMTModel, points: list[OperatingSpec], variables: DesignVariables,
                 objective: str = "max_cp", constraints: list[Constraint] = (),
                 settings: SolverSettings | None = None, *, bound_rows: bool = True) -> None:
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
        if has_pitch_twist_gauge(points, variables):
            raise InputError(GAUGE_MESSAGE, field="design.freeze_root_twist", value=False)
        self.model = model
        self.points = list(points)
        self.variables = variables
        self.objective_kind = objective
        self.constraints = list(constraints)
        self.settings = settings or SolverSettings()
        #: variable bounds as rows of g (the design default) or as IPOPT's simple bounds
        self.bound_rows = bound_rows
        m = model
        idx = np.flatnonzero(m.interior)
        x = m.rotor.blade.span[idx]
        #: span (m) of the interior stations the distributions live on
        self.x_stations = x
        v = self.variables
        self.chord = Distribution(x, m.rotor.blade.chord[idx], min(v.chord_points, x.size),
                                   v.chord_bounds, v.freeze_root_chord)
        self.twist = Distribution(x, np.radians(m.rotor.blade.twist_deg[idx]),
                                   min(v.twist_points, x.size), np.radians(v.twist_bounds_deg),
                                   v.freeze_root_twist)

    # -------------------------------------------------------------- assembly
    @property
    def structure(self) -> tuple:
        """What the symbolic problem depends on (besides the model)."""
        s = self.settings
        return (self.objective_kind, self.chord.n, self.twist.n,
                tuple((sp.tsr_bounds is not None, sp.pitch_bounds is not None)
                      for sp in self.points),
                s.a_max is not None, tuple((c.kind, c.point) for c in self.constraints),
                s.max_iter, s.tol, s.print_level, self.bound_rows,
                self.chord.frozen or self.chord.freeze_root,
                self.twist.frozen or self.twist.freeze_root)

    @property
    def structure_key(self) -> str:
        """:attr:`structure` as a string (survives JSON, identifies multipliers)."""
        return repr(self.structure)

    def built(self) -> BuiltProblem:
        """The built problem of this structure on this model (built on first use)."""
        return built_problem(self)

    def arguments(self, b: BuiltProblem, initial: DesignResult | None = None) -> Arguments:
        """The numbers of this problem for the built problem b: x0, p, lbx, ubx, lbg, ubg."""
        m = self.model
        R = m.rotor_radius
        nx, npar, ng = b.x.shape[0], b.p.shape[0], b.g.shape[0]
        x0, lbx, ubx = np.zeros(nx), np.full(nx, -np.inf), np.full(nx, np.inf)
        p = np.zeros(npar)
        q_area = 0.5 * m.rho * m.area
        for dist, name in ((self.chord, "chord"), (self.twist, "twist")):
            if dist.frozen:
                p[b.ps[name]] = dist.ref
            else:
                sl = b.xs[name]
                x0[sl] = dist.ctrl0 / dist.scale
                lbx[sl], ubx[sl] = dist.bounds(simple=not b.bound_rows)
        c0, t0 = self.chord.start(), self.twist.start()
        refs, qs = [], []
        for k, sp in enumerate(self.points):
            V = sp.wind
            p[b.ps[f"V{k}"]] = V
            if sp.tsr_bounds is not None:
                lam0 = sp.tsr if sp.tsr is not None else 0.5 * sum(sp.tsr_bounds)
                sl = b.xs[f"tsr{k}"]
                x0[sl], lbx[sl], ubx[sl] = lam0, sp.tsr_bounds[0], sp.tsr_bounds[1]
                p[b.ps[f"inv_tsr_hi{k}"]] = 1.0 / sp.tsr_bounds[1]
            else:
                lam0 = sp.tsr if sp.tsr is not None else sp.rpm * RPM * R / V
                p[b.ps[f"tsr{k}"]] = lam0
            th0 = np.radians(sp.pitch_deg)
            if sp.pitch_bounds is not None:
                sl = b.xs[f"pitch{k}"]
                x0[sl] = th0
                lbx[sl], ubx[sl] = np.radians(sp.pitch_bounds[0]), np.radians(sp.pitch_bounds[1])
            else:
                p[b.ps[f"pitch{k}"]] = th0
            # start from the analysis of the reference blade at this point
            omega0 = lam0 * V / R
            ref, phi0 = self._start(V, omega0, sp.pitch_deg, c0, t0)
            refs.append(ref)
            sl = b.xs[f"phi{k}"]
            x0[sl] = phi0
            lbx[sl], ubx[sl] = 1e-4, np.pi / 2
            # Ning's residual grows like 1/λ_r near the hub; rows scaled by λ_r/(1 + λ_r)
            # (at the start) weigh every station alike in IPOPT's feasibility measure
            ctx = m.numeric_context(V, omega0, th0)
            lam_r = np.abs(ctx.vy / ctx.vx)
            p[b.ps[f"rowscale{k}"]] = lam_r / (1.0 + lam_r)
            qs.append(q_area * V**2)
        weights = np.array([sp.weight for sp in self.points], float)
        if weights.sum() <= 0:
            raise InputError("operating-point weights sum to zero", field="weight")
        kind = self.objective_kind
        if kind != "max_energy":
            weights = weights / weights.sum()
        for k, w in enumerate(weights):
            p[b.ps[f"w{k}"]] = w
        scale = {"P": max(abs(r.power) for r in refs) or 1.0,
                 "T": max(abs(r.thrust) for r in refs) or 1.0,
                 "M": max(abs(r.root_flap_moment) for r in refs) or 1.0}
        E_ref = float(sum(w * abs(r.power) for w, r in zip(weights, refs))) or 1.0
        p[b.ps["P_ref"]], p[b.ps["T_ref"]], p[b.ps["M_ref"]] = scale["P"], scale["T"], scale["M"]
        p[b.ps["E_ref"]] = E_ref
        p[b.ps["tie_break"]] = self.settings.tie_break
        if kind == "max_cp":
            J_ref, J_unit = 1.0, "CP"
            # a CP price times the weighted ½ρV³A is a price in watts of (weighted) power
            self._cp_to_power = float(sum(w * q * sp.wind
                                          for w, q, sp in zip(weights, qs, self.points)))
        else:
            J_ref, J_unit = {"max_energy": (E_ref, "Wh"), "max_power": (scale["P"], "W"),
                             "min_thrust": (-scale["T"], "N"),
                             "min_root_flap_moment": (-scale["M"], "N m")}[kind]
        lbg, ubg = np.zeros(ng), np.zeros(ng)

        def fixed_value(h):
            return np.atleast_1d(np.array(h.fixed(p), float)).ravel()

        handles = self.constraint_bounds(
            b, lambda h: scale[h.scale] if isinstance(h.scale, str) else float(h.scale),
            fixed_value, lbg, ubg)
        if initial is not None:
            self.warm_start_point(b, x0, initial)
        if b.bound_rows:
            gi, xi = np.array(b.bound_map, int).T
            lbg[gi], ubg[gi] = lbx[xi], ubx[xi]
            for name, row in b.freeze_rows.items():
                lbg[row] = ubg[row] = getattr(self, name).root
            lbx, ubx = np.full(nx, -np.inf), np.full(nx, np.inf)
        return Arguments(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, handles=handles,
                         J_ref=J_ref, J_unit=J_unit, q=qs)

    def _start(self, V: float, omega: float, pitch_deg: float, c0: np.ndarray,
               t0: np.ndarray) -> tuple:
        """(reference analysis, consistent φ start) of one point, remembered per model:
        both are functions of the model and these numbers only, and a re-solve of the
        built problem (a study, a repeated design) need not analyse the same point again."""
        key = (float(V), float(omega), float(pitch_deg), c0.tobytes(), t0.tobytes())
        with _STARTS_LOCK:
            per_model = _STARTS.setdefault(self.model, {})
            hit = per_model.get(key)
        if hit is None:
            ref = self.model.solve(V, omega / RPM, pitch_deg)
            hit = (ref, self._consistent_start(ref, V, omega, np.radians(pitch_deg), c0, t0))
            with _STARTS_LOCK:
                if len(per_model) >= _STARTS_PER_MODEL:
                    per_model.pop(next(iter(per_model)))  # the oldest
                per_model[key] = hit
        ref, phi = hit
        return ref, phi.copy()

    def _consistent_start(self, ref, V, omega, pitch, c0, t0) -> np.ndarray:
        """φ that solves the BEMT equations for the *spline-fitted* start blade.

        The control points start from a least-squares fit of the reference blade; the
        reference analysis solves the unfitted blade. A Newton solve from the reference
        φ on the fitted blade gives IPOPT a start that satisfies the equalities.
        """
        m = self.model
        p = m.parameters(V, omega, pitch, c0, t0)
        phi = np.array(m.rootfinder(ref.phi_points, p)).ravel()
        res = np.array(m.residual_function(phi, p)).ravel()
        ok = (np.all(np.isfinite(phi)) and np.all(np.abs(res) < 1e-8)
              and np.all((phi > 0) & (phi <= np.pi / 2)))
        return phi if ok else ref.phi_points

    def constraint_bounds(self, b: BuiltProblem, scale_of: Callable[[RowBlock], float],
                          fixed_value: Callable[[RowBlock], np.ndarray], lbg: np.ndarray,
                          ubg: np.ndarray) -> list[ConstraintHandle]:
        """Bounds of this problem's constraint rows written into ``lbg``/``ubg``, and their
        handles. ``scale_of(block)`` is a block's reference scale, ``fixed_value(block)``
        the value of a block on a quantity the problem does not vary (checked here: a
        violated one is an error, it cannot be a row)."""
        handles = []
        for h in b.handles:
            c = self.constraints[h.index] if h.index >= 0 else Constraint(
                "max_induction", self.settings.a_max, name="induction safeguard a <= a_max")
            bound = {"bound": c.bound, "neg": -c.bound, "zero": 0.0}[h.bound]
            sc = scale_of(h)
            label = c.name + (h.suffix or "")
            fixed = None
            if h.rows is None:
                fixed = fixed_value(h)
                val, gb = fixed / sc, bound / sc
                ok = np.all(val <= gb + 1e-12) if h.upper else np.all(val >= gb - 1e-12)
                if not ok:
                    raise InputError(f"constraint '{label}' acts on a fixed quantity "
                                     "and is violated; free the variable or change the bound",
                                     field=f"constraints.{c.kind}", value=c.bound)
            elif h.upper:
                lbg[h.rows], ubg[h.rows] = -np.inf, bound / sc
            else:
                lbg[h.rows], ubg[h.rows] = bound / sc, np.inf
            handles.append(ConstraintHandle(block=h, constraint=c, bound=bound, scale=sc,
                                            label=label, fixed_value=fixed))
        return handles

    def warm_start_point(self, b: BuiltProblem, x0: np.ndarray, initial: DesignResult) -> None:
        """Start ``x0`` from a neighbouring solution (continuation along a sweep)."""
        for name, dist, ctrl in (("chord", self.chord, initial.chord_ctrl),
                                 ("twist", self.twist, initial.twist_ctrl)):
            if not dist.frozen and ctrl is not None and ctrl.size == dist.size:
                x0[b.xs[name]] = ctrl
        if len(initial.phi) == len(self.points):
            for k, sp in enumerate(self.points):
                if initial.phi[k].size == b.n_phi:
                    x0[b.xs[f"phi{k}"]] = initial.phi[k]
                if sp.pitch_bounds is not None:
                    x0[b.xs[f"pitch{k}"]] = np.radians(initial.pitch_deg[k])
                if sp.tsr_bounds is not None and initial.tsr is not None:
                    x0[b.xs[f"tsr{k}"]] = initial.tsr[k]

    def nlp_expressions(self) -> tuple:
        """(x, f, g, x0): the NLP's variables, objective and rows with this problem's
        parameters substituted, and its start (tests of structure and derivatives)."""
        b = self.built()
        a = self.arguments(b)
        f, g = ca.substitute([b.f, b.g], [b.p, b.polar], [ca.DM(a.p), b.polar_values])
        return b.x, f, g, a.x0

    # ----------------------------------------------------------------- solve
    def solve(self, initial: DesignResult | None = None, *,
              warm_dual: bool = False) -> DesignResult:
        """Solve; ``initial`` warm-starts from a neighbouring solution of the same problem.

        ``warm_dual`` also starts IPOPT from ``initial``'s multipliers (when it is a solve
        of the same structure). ``solve_time`` covers assembly and solve; ``build_time``
        the symbolic build (zero when the problem was built before) plus the numeric set-up.
        """
        t0 = time.perf_counter()
        b = self.built()
        a = self.arguments(b, initial)
        dual = (warm_dual and initial is not None and initial.lam_g is not None
                and initial.structure == self.structure_key
                and np.size(initial.lam_g) == b.g.shape[0])
        solver = b.solver(warm=dual, options=self.warm_options if dual else None)
        t_build = time.perf_counter() - t0
        args = a.solver_args()
        if dual:
            args.update(lam_x0=initial.lam_x, lam_g0=initial.lam_g)
        try:
            sol = solver.evaluate(args)
        except RuntimeError as exc:
            return self._failed(f"IPOPT stopped: {exc}", t0)
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iters = int(stats.get("iter_count", -1))
        verdict = ipopt_verdict(status)
        inf_pr = stats.get("iterations", {}).get("inf_pr", [0.0])
        if verdict == "failed" and inf_pr and inf_pr[-1] > INFEASIBLE_TOL:
            # IPOPT gave up while still far from every constraint being met (e.g. at the
            # iteration limit): no feasible design was found
            verdict = "infeasible"
        x, lam_g = sol["x"], sol["lam_g"]
        vals = b.evaluate_values(x, a.p)
        cv, tv, om, th = vals["chord"], vals["twist"], vals["omega"], vals["pitch"]
        reports = [self._report(h, vals["g"], lam_g, a.J_ref, a.J_unit, verdict == "optimal")
                   for h in a.handles]
        phis, totals = self._polish(b, x, a.p, cv, tv, om, th, verdict)
        R = self.model.rotor_radius
        Vs = np.array([sp.wind for sp in self.points])
        P = np.array([t[2] for t in totals])
        T = np.array([t[0] for t in totals])
        cp, ct, _ = self.model.coefficients(P, T, np.array([t[1] for t in totals]), Vs)
        res = DesignResult(
            status=verdict, solver_status=status, iterations=iters,
            solve_time=time.perf_counter() - t0,
            objective=float(vals["J"][0]) * (a.J_ref if a.J_unit != "CP" else 1.0),
            chord=cv, twist_deg=np.degrees(tv),
            chord_ctrl=None if self.chord.frozen else x[b.xs["chord"]].copy(),
            twist_ctrl=None if self.twist.frozen else x[b.xs["twist"]].copy(),
            tsr=om * R / Vs, build_time=t_build, pitch_deg=np.degrees(th), rpm=om / RPM,
            phi=phis,
            cp=cp, ct=ct, power=P, thrust=T,
            root_flap_moment=np.array([t[3] for t in totals]),
            constraints=reports, x=x, lam_x=sol["lam_x"], lam_g=lam_g,
            structure=self.structure_key,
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

    def _polish(self, b, x, p, c, t, om, th, verdict):
        """φ and totals of the returned design, polished by Newton at fixed design.

        IPOPT meets the (scaled) BEMT rows to its tolerance; one Newton solve of the
        analysis at the optimal chord, twist, Ω and θ makes the reported φ and loads the
        exact analysis of the reported design. Where Newton moves φ by more than 1e-6
        (it should not, at a converged optimum), IPOPT's values are kept.
        """
        m = self.model
        phis, totals = [], []
        for k, sp in enumerate(self.points):
            phi = x[b.xs[f"phi{k}"]].copy()
            par = m.parameters(sp.wind, float(om[k]), float(th[k]), c, t)
            if verdict in ("optimal", "acceptable"):
                new = np.array(m.rootfinder(phi, par)).ravel()
                if np.all(np.isfinite(new)) and np.max(np.abs(new - phi)) < 1e-6:
                    phi = new
            phis.append(phi)
            out = m.totals_function.call({"phi": phi, "p": par})
            totals.append([float(out[k]) for k in TOTALS])
        return phis, totals

    def _report(self, h: ConstraintHandle, g_all, lam_all, J_ref, J_unit,
                optimal: bool) -> ConstraintReport:
        """Value, activity and shadow price of one named constraint (possibly many rows)."""
        sc = h.scale
        blk = h.block
        if blk.rows is None:
            expr = np.atleast_1d(h.fixed_value)
            lam = np.zeros_like(expr)
            g = expr / sc
            ids = ()
        else:
            g = g_all[blk.rows]
            lam = lam_all[blk.rows]
            expr = g * sc
            ids = tuple((h.constraint.kind, blk.point, i) for i in range(g.size))
        i, active, lam_sum, slack = activity(g, h.bound / sc, blk.upper, lam, optimal)
        # moving the bound moves every row: dJ*/d(bound) = Σ λ_i J_ref / scale (sign flips
        # for a lower bound)
        price = lam_sum * J_ref / sc * (1.0 if blk.upper else -1.0)
        rep = ConstraintReport(
            name=h.label, kind=h.constraint.kind, value=float(expr[i]),
            bound=float(h.bound), active=active, shadow_price=price,
            unit=f"{J_unit} per {blk.unit}", violation=float(max(0.0, -slack[i]) * sc),
            multiplier=float(np.max(np.abs(lam))) if lam.size else 0.0, ids=ids)
        if J_unit == "CP":
            rep.shadow_price_power = price * self._cp_to_power
            rep.power_unit = f"W of power per {blk.unit}"
        return rep

    def _failed(self, message, t0):
        n = len(self.points)
        z = np.full(n, np.nan)
        return DesignResult(status="failed", solver_status="evaluation error", iterations=-1,
                            solve_time=time.perf_counter() - t0, objective=float("nan"),
                            chord=np.array([]), twist_deg=np.array([]), pitch_deg=z, rpm=z,
                            phi=[], cp=z, ct=z, power=z, thrust=z, root_flap_moment=z,
                            message=message)
