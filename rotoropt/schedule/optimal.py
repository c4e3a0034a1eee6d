"""Optimal operating schedules: rotor speed Ω(V) and pitch θ(V) from cut-in to cut-out.

At every wind speed the problem is

    maximise  P(Ω, θ)  subject to  BEMT residual R(φ; V, Ω, θ) = 0,
              P ≤ P_rated / η,  Ω_min ≤ Ω ≤ min(Ω_max, v_tip / R),
              θ_min ≤ θ ≤ θ_max,  [T ≤ T_cap],  a ≤ a_max,

with the inflow angles φ of every station as variables: the design NLP of
:mod:`rotoropt.nlp.spec` with the blade frozen (chord and twist are parameters), built
once per model and re-solved for each wind speed with new parameters and bounds,
warm-started in primal and dual from a prediction out of its neighbours on the side it is
reached from (continuation, :meth:`ScheduleOptimizer.predict`): the line through the last
two solutions of one control regime in the NLP's own variables (the tip-speed ratio where
Ω is free: region 2 is then exact), and at the first rated wind speeds a start on the
rated-power contour found by a float-free Newton on the pitch
(:meth:`ScheduleOptimizer.contour_start`). The prediction changes where IPOPT starts,
never what it solves. Every point is re-analysed afterwards by the float solver, all
points in one batch (:meth:`ScheduleOptimizer.verify_points`).

Above rated the maximum is degenerate (every (Ω, θ) on the rated-power contour
is optimal). The tie-break that makes it unique is documented and explicit:

* the objective gets ``+ TIE_BREAK · Ω/Ω_max`` (prefer the highest rotor speed,
  i.e. hold Ω at its limit and regulate with pitch, as controllers do); below
  rated this moves the optimum by a negligible amount (TIE_BREAK = 1e-6 of rated
  power);
* the regulation branch is chosen explicitly: on ``feather`` (the default) the
  pitch at each wind speed above rated may not fall below the previous one's,
  on ``stall`` it may not rise above it — so a solve cannot jump branches.

Continuation starts at a region-2 wind speed (Ω free) from the maximum of a
coarse C_P surface and proceeds outward in both directions; this avoids the
inferior local optima that cold solves find at low wind.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from rotoropt.analysis.operating import RPM, BEMTModel, surface
from rotoropt.errors import InputError
from rotoropt.nlp.records import (
    Constraint,
    DesignVariables,
    OperatingSpec,
    SolverSettings,
    ipopt_verdict,
)
from rotoropt.nlp.spec import SANDProblem

TIE_BREAK = 1e-6
#: IPOPT options of a warm solve past the first rated point. Under the adaptive barrier
#: such a solve takes 3 iterations even from an exact start: its first μ (about 1e-10)
#: pushes λ about 1e-3 off its bound, whose multiplier (the tie-break's) is tiny. A
#: monotone μ from 1e-11 stays there (129 → 101 iterations on the IEA-15 schedule, the
#: same optimum); below rated it is worse (6.5 m/s: 22 iterations).
RATED_WARM_OPTIONS = {"mu_strategy": "monotone", "mu_init": 1e-11}
#: The largest pitch step (rad) of the Newton that starts a point on the rated-power contour.
RATED_STEP = float(np.radians(2.0))
BRANCHES = ("feather", "stall")


@dataclass(frozen=True)
class ControlSpec:
    """What the controller may do.

    rated_power
        Rated power (W); electrical if ``efficiency`` < 1 (P_aero · η ≤ P_rated).
    rpm_min, rpm_max
        Rotor speed limits (rpm).
    max_tip_speed
        Tip-speed limit (m/s) or ``None``.
    cut_in, cut_out
        Wind speeds (m/s).
    pitch_min_deg, pitch_max_deg
        Pitch bounds (deg); the fine pitch is the lower bound of the feather branch.
    branch
        ``feather`` (default) or ``stall``.
    thrust_cap
        Absolute thrust limit (N) or ``None``.
    peak_shaving
        Thrust cap as a fraction of the unconstrained peak thrust (e.g. 0.8), or ``None``.
    a_max
        Upper bound on the axial induction (keeps the optimiser off the
        empirical heavy-loading branch), ``None`` for none.
    """

    rated_power: float
    rpm_min: float
    rpm_max: float
    cut_in: float = 3.0
    cut_out: float = 25.0
    max_tip_speed: float | None = None
    pitch_min_deg: float = -5.0
    pitch_max_deg: float = 45.0
    efficiency: float = 1.0
    branch: str = "feather"
    thrust_cap: float | None = None
    peak_shaving: float | None = None
    a_max: float | None = 0.5

    def __post_init__(self) -> None:
        checks = [
            (self.rated_power > 0, "rated_power", "must be > 0 W"),
            (0 <= self.rpm_min <= self.rpm_max, "rpm_min/rpm_max", "need 0 <= rpm_min <= rpm_max"),
            (0 < self.cut_in < self.cut_out, "cut_in/cut_out", "need 0 < cut_in < cut_out"),
            (self.pitch_min_deg < self.pitch_max_deg, "pitch_min_deg/pitch_max_deg",
             "need pitch_min < pitch_max"),
            (0 < self.efficiency <= 1, "efficiency", "must lie in (0, 1]"),
            (self.branch in BRANCHES, "branch", f"must be one of {', '.join(BRANCHES)}"),
            (self.thrust_cap is None or self.thrust_cap > 0, "thrust_cap", "must be > 0 N"),
            (self.peak_shaving is None or 0 < self.peak_shaving <= 1, "peak_shaving",
             "must be a fraction in (0, 1]"),
            (self.max_tip_speed is None or self.max_tip_speed > 0, "max_tip_speed",
             "must be > 0 m/s"),
        ]
        for ok, fld, msg in checks:
            if not ok:
                raise InputError(msg, field=f"control.{fld}", value=getattr(self, fld.split("/")[0]))
        if self.thrust_cap is not None and self.peak_shaving is not None:
            raise InputError("give thrust_cap or peak_shaving, not both",
                             field="control.thrust_cap/peak_shaving")


@dataclass
class SchedulePoint:
    wind: float
    status: str
    solver_status: str
    iterations: int
    rpm: float
    pitch_deg: float
    tsr: float
    tip_speed: float
    power: float
    thrust: float
    torque: float
    cp: float
    ct: float
    cq: float
    root_flap_moment: float
    region: str
    active: list = field(default_factory=list)
    thrust_price: float = 0.0  # W of power per N of thrust cap
    tip_speed_price: float = 0.0  # W of power per m/s of tip-speed limit
    verified: bool = False
    phi: np.ndarray | None = None

    def row(self) -> dict:
        return {
            "wind_m_s": self.wind, "region": self.region, "status": self.status,
            "rotor_speed_rpm": self.rpm, "pitch_deg": self.pitch_deg, "tsr": self.tsr,
            "tip_speed_m_s": self.tip_speed, "power_W": self.power, "thrust_N": self.thrust,
            "torque_Nm": self.torque, "CP": self.cp, "CT": self.ct, "CQ": self.cq,
            "root_flap_moment_Nm": self.root_flap_moment,
            "active_constraints": ";".join(self.active), "iterations": self.iterations,
        }


@dataclass
class Schedule:
    points: list
    spec: ControlSpec
    thrust_cap: float | None
    solve_time: float

    @property
    def wind(self) -> np.ndarray:
        return np.array([p.wind for p in self.points])

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p, name) for p in self.points], float)

    @property
    def ok(self) -> bool:
        return all(p.status == "optimal" for p in self.points)

    @property
    def rated_wind(self) -> float | None:
        """The lowest wind speed at which the rated-power constraint is active."""
        for p in self.points:
            if "rated power" in p.active:
                return p.wind
        return None


@dataclass(frozen=True)
class PointSolve:
    """One IPOPT solve of the schedule problem at one wind speed.

    ``x`` = (φ of every station, Ω rad/s, θ rad); ``lam`` = (λ_x, λ_g) IPOPT's multipliers
    (the next speed's warm start); ``stats`` IPOPT's statistics; ``totals`` = (T, Q, P,
    M_flap); ``n`` the number of φ; ``bounds`` = (lower x, upper x, scaled power cap,
    scaled thrust cap).
    """

    x: np.ndarray
    lam: tuple[np.ndarray, np.ndarray]
    stats: dict
    totals: np.ndarray
    n: int
    bounds: tuple


def omega_limits(model: BEMTModel, spec: ControlSpec) -> tuple[float, float, bool]:
    """(Ω_min, Ω_max) in rad/s, Ω_max = min(rpm_max, v_tip / R_tip), and whether the tip
    speed sets Ω_max.

    The tip speed is Ω times the blade's tip radius (``Rotor.tip_radius``, along the
    blade), as WISDEM and ROSCO take it: the IEA-15's published rated speed 7.4992 rpm
    is its 95 m/s over 120.97 m, not over the 120.40 m rotor-plane radius of a coned,
    prebent blade.
    """
    rpm_max = spec.rpm_max * RPM
    om_max = rpm_max
    if spec.max_tip_speed is not None:
        om_max = min(om_max, spec.max_tip_speed / model.rotor.tip_radius)
    tip = spec.max_tip_speed is not None and om_max < rpm_max - 1e-12
    return spec.rpm_min * RPM, om_max, tip


def control_region(active: list[str]) -> str:
    """The control region ("1.5", "2", "2.5", "3", with " (thrust cap)" where the
    cap binds below rated) from a point's active constraints."""
    if "rated power" in active:
        region = "3"
    elif "min rotor speed" in active:
        region = "1.5"
    elif "max rotor speed" in active or "tip speed" in active:
        region = "2.5"
    else:
        region = "2"
    if "thrust cap" in active and region != "3":
        region += " (thrust cap)"
    return region


class ScheduleOptimizer:
    """One parametric IPOPT problem, built once, re-solved along the wind speeds."""

    def __init__(self, model: BEMTModel, spec: ControlSpec, *, tol: float = 1e-10,
                 max_iter: int = 300) -> None:
        if model.rotor.n_blades < 1:
            raise InputError("rotor has no blades")
        self.model = model
        self.spec = spec
        self.tol = tol
        self.max_iter = max_iter
        om_min, om_max, self._tip_limited = omega_limits(model, spec)
        self.omega_bounds = (om_min, om_max)
        if self.omega_bounds[0] > self.omega_bounds[1] + 1e-12:
            raise InputError("the tip-speed limit is below the minimum rotor speed",
                             field="control.max_tip_speed", value=spec.max_tip_speed)
        self.P_scale = spec.rated_power
        #: start each solve from the extrapolation of the last two (False: the last one)
        self.extrapolate = True
        #: start the first ``rated_points`` rated wind speeds on the rated-power contour
        #: (:meth:`contour_start`: Newton on the pitch, ``rated_evals`` steps at most, to
        #: ``rated_rel`` of the cap); False: from the extrapolation alone
        self.rated_start = True
        self.rated_points = 3
        self.rated_rel = 1e-3
        self.rated_evals = 6
        self.T_scale = 0.5 * model.rho * model.area * 11.0**2  # thrust at ~rated wind, CT = 1
        self._row_bounds_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    @cached_property
    def _problem(self):
        """The design NLP of :mod:`rotoropt.nlp.spec` with the blade frozen: one point, λ and θ
        free, objective P/P_rated + tie-break, rated power, thrust cap and a ≤ a_max rows."""
        m = self.model
        s = self.spec
        cons = [Constraint("power_max", s.rated_power / s.efficiency, name="rated power"),
                Constraint("thrust", 1.0, name="thrust cap")]
        point = OperatingSpec(wind=10.0, tsr_bounds=(1.0, 2.0), pitch_deg=s.pitch_min_deg,
                              pitch_bounds=(s.pitch_min_deg, s.pitch_max_deg))
        settings = SolverSettings(max_iter=self.max_iter, tol=self.tol, print_level=0,
                                  a_max=s.a_max, tie_break=TIE_BREAK)
        prob = SANDProblem(m, [point], DesignVariables(chord_points=0, twist_points=0),
                           "max_power", cons, settings, bound_rows=False)
        b = prob.built()
        p = np.zeros(b.p.shape[0])
        p[b.ps["chord"]] = prob.chord.ref
        p[b.ps["twist"]] = prob.twist.ref
        p[b.ps["rowscale0"]] = 1.0
        p[b.ps["w0"]] = 1.0
        p[b.ps["P_ref"]] = self.P_scale
        p[b.ps["T_ref"]] = self.T_scale
        p[b.ps["M_ref"]] = p[b.ps["E_ref"]] = 1.0
        p[b.ps["tie_break"]] = TIE_BREAK
        rows = {k: b.rows(k) for k in ("power_max", "thrust", "max_induction")}
        return b, p, rows

    def _x(self, V, x_old):
        """The NLP's variables (λ, θ, φ) from the schedule's (φ, Ω, θ) at wind speed V."""
        b = self._problem[0]
        n = b.n_phi
        x = np.empty(n + 2)
        x[b.xs["tsr0"]] = x_old[n] * self.model.rotor_radius / V
        x[b.xs["pitch0"]] = x_old[n + 1]
        x[b.xs["phi0"]] = x_old[:n]
        return x

    def solve_point(self, V: float, x0: np.ndarray, lam0: tuple | None = None,
                    pitch_bounds: tuple[float, float] | None = None,
                    thrust_cap: float | None = None, options: dict | None = None
                    ) -> PointSolve:
        """Re-solve the built problem at wind speed V from x0 = (φ, Ω, θ) (and multipliers);
        ``options``: IPOPT options of this solve (:data:`RATED_WARM_OPTIONS`)."""
        b = self._problem[0]
        n = b.n_phi
        R = self.model.rotor_radius
        lbx0, ubx0, p_cap = self._bounds_template
        th_lo, th_hi = pitch_bounds or (lbx0[-1], ubx0[-1])
        p = self._parameters(V)
        lbx, ubx = self._x(V, lbx0), self._x(V, ubx0)
        lbx[b.xs["pitch0"]], ubx[b.xs["pitch0"]] = th_lo, th_hi
        t_cap = np.inf if thrust_cap is None else thrust_cap / self.T_scale
        lbg, ubg = self._row_bounds(t_cap)
        args = dict(x0=self._x(V, x0), p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if lam0 is not None:
            args.update(lam_x0=lam0[0], lam_g0=lam0[1])
        solver = b.solver(warm=True, options=options)
        sol = solver.evaluate(args)
        st = solver.stats()
        xn = sol["x"]
        x = np.concatenate([xn[b.xs["phi0"]], xn[b.xs["tsr0"]] * V / R, xn[b.xs["pitch0"]]])
        lam = (sol["lam_x"], sol["lam_g"])
        lo, hi = lbx0.copy(), ubx0.copy()
        lo[-1], hi[-1] = th_lo, th_hi
        totals = b.totals(xn, p)
        return PointSolve(x=x, lam=lam, stats=st, totals=totals, n=n,
                          bounds=(lo, hi, p_cap, t_cap))

    @cached_property
    def _bounds_template(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Bounds on (φ, Ω, θ) (the pitch's before the branch rule) and the scaled power cap."""
        s = self.spec
        n = self._problem[0].n_phi
        lo = np.concatenate([np.full(n, 1e-4), [self.omega_bounds[0], np.radians(s.pitch_min_deg)]])
        hi = np.concatenate([np.full(n, np.pi / 2),
                             [self.omega_bounds[1], np.radians(s.pitch_max_deg)]])
        return lo, hi, s.rated_power / s.efficiency / self.P_scale

    def _row_bounds(self, t_cap: float) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of the rows at a scaled thrust cap (kept per cap: the same every solve)."""
        cache = self._row_bounds_cache
        if t_cap not in cache:
            b, _p, rows = self._problem
            ng = b.g.shape[0]
            lbg, ubg = np.zeros(ng), np.zeros(ng)
            a_max = np.inf if self.spec.a_max is None else self.spec.a_max
            for k, cap in (("power_max", self._bounds_template[2]), ("thrust", t_cap),
                           ("max_induction", a_max)):
                lbg[rows[k]], ubg[rows[k]] = -np.inf, cap
            cache[t_cap] = (lbg, ubg)
        return cache[t_cap]

    def _point(self, V: float, sol: PointSolve) -> SchedulePoint:
        m = self.model
        b, _p, rows = self._problem
        x, lam, st, n = sol.x, sol.lam, sol.stats, sol.n
        lbx, ubx, p_cap, t_cap = sol.bounds
        status_raw = str(st.get("return_status", "unknown"))
        status = ipopt_verdict(status_raw)
        T, Q, P, Mf = (float(v) for v in sol.totals)
        om, th = x[n], x[n + 1]
        R = m.rotor_radius
        cp, ct, cq = m.coefficients(P, T, Q, V)
        active = []
        tol = 1e-7
        lam_x, lam_g = lam
        # the 1e-6 tie-break holds Ω ~1e-5 (relative) inside its bound under IPOPT's barrier
        om_tol = 1e-4 * ubx[n]
        if om <= lbx[n] + om_tol:
            active.append("min rotor speed")
        if om >= ubx[n] - om_tol:
            active.append("tip speed" if self._tip_limited else "max rotor speed")
        if th <= lbx[n + 1] + tol:
            active.append("min pitch")
        if th >= ubx[n + 1] - tol:
            active.append("max pitch")
        if P / self.P_scale >= p_cap - 1e-7:
            active.append("rated power")
        if self.spec.a_max is not None and np.any(np.abs(lam_g[rows["max_induction"]]) > 1e-9):
            active.append("induction bound")
        thrust_price = 0.0
        if np.isfinite(t_cap) and T / self.T_scale >= t_cap - 1e-7:
            active.append("thrust cap")
            # d(P/P_s)/d(T_cap/T_s) = λ  →  dP/dT_cap = λ P_s / T_s
            thrust_price = abs(float(lam_g[rows["thrust"]][0])) * self.P_scale / self.T_scale
        tip_price = 0.0
        if "tip speed" in active or "max rotor speed" in active:
            # the bound's multiplier (on λ = ΩR/V: per rad/s of Ω multiply by R/V) is
            # dP/dΩ_max / P_s plus the tie-break's own share TIE_BREAK / Ω_max (which is
            # no power); per m/s of tip speed divide by the tip radius (v_tip = Ω R_tip)
            mult = abs(float(lam_x[b.xs["tsr0"]][0])) * R / V
            net = mult - TIE_BREAK / self.omega_bounds[1]
            tip_price = max(0.0, net) * self.P_scale / m.rotor.tip_radius
            if net < 1e-3 * TIE_BREAK / self.omega_bounds[1]:
                tip_price = 0.0  # what is left of the tie-break's share is IPOPT's tolerance
        region = control_region(active)
        pt = SchedulePoint(
            wind=V, status=status, solver_status=status_raw, iterations=int(st.get("iter_count", -1)),
            rpm=om / RPM, pitch_deg=float(np.degrees(th)), tsr=om * R / V, tip_speed=om * m.rotor.tip_radius,
            power=P, thrust=T, torque=Q, cp=cp, ct=ct, cq=cq,
            root_flap_moment=Mf, region=region, active=active, thrust_price=thrust_price,
            tip_speed_price=tip_price, phi=x[:n].copy(),
        )
        return pt

    def verify(self, pt: SchedulePoint, tol: float = 1e-6) -> None:
        """Re-analyse one point with the float solver (:meth:`verify_points` of one point)."""
        self.verify_points([pt], tol)

    def verify_points(self, pts: list[SchedulePoint], tol: float = 1e-6) -> None:
        """Re-analyse the points with the float solver, all in one batch; a mismatch fails one.

        :meth:`BEMTModel.solve_many <rotoropt.analysis.operating.BEMTModel.solve_many>` solves
        every point's (V, Ω, θ) afresh, independently of the NLP: vectorised float Newton from
        the NLP's φ (a start only), each root proven the largest-φ windmill root on the bracketing
        grid (:func:`rotoropt.analysis.reference.largest_root_check`), points that fail it
        bracketed. A point fails when a station has no windmill root or its C_P differs
        from the NLP's by more than ``tol`` (a spurious NLP root gives another C_P).
        """
        pts = [p for p in pts if p.phi is not None]
        valid = [bool(np.isfinite([p.wind, p.rpm, p.pitch_deg]).all() and p.wind > 0
                      and p.rpm >= 0 and abs(p.pitch_deg) <= 180) for p in pts]
        for p, ok in zip(pts, valid):
            if not ok:  # the last iterate of a failed solve: nothing to re-analyse
                self._fail(p, "re-analysis: a station has no windmill root")
        pts = [p for p, ok in zip(pts, valid) if ok]
        if not pts:
            return
        # Newton starts from the NLP's φ; the proof and the fallbacks do not depend on it
        m = self.model.stations.s.size
        phi0 = (np.stack([p.phi for p in pts]) if all(np.size(p.phi) == m for p in pts)
                else None)
        ref = self.model.solve_many(np.array([p.wind for p in pts]),
                                    np.array([p.rpm for p in pts]),
                                    np.array([p.pitch_deg for p in pts]), initial=phi0)
        for k, pt in enumerate(pts):
            if not (ref.converged[k] and ref.windmill[k]):
                self._fail(pt, "re-analysis: a station has no windmill root")
                continue
            dcp = abs(float(ref.cp[k]) - pt.cp)
            pt.verified = bool(dcp <= tol)
            if not pt.verified:
                self._fail(pt, f"re-analysis mismatch dCP={dcp:.2e}")

    @staticmethod
    def _fail(pt: SchedulePoint, why: str) -> None:
        pt.verified = False
        if pt.status == "optimal":
            pt.status = "failed"
        pt.active.append(why)

    def _start(self, winds):
        """(index, x0) of a region-2 start from the maximum of a coarse C_P surface (11 × 3)."""
        m = self.model
        s = self.spec
        V_mid = float(np.clip(0.5 * (s.cut_in + winds.max()), s.cut_in, 8.0))
        # λ every 1, three pitches: the region-2 optimum sits near the fine pitch, and the
        # start only has to lie in its basin (one batched solve of 33 points)
        tsr = np.linspace(4.0, 14.0, 11)
        pitch = np.linspace(max(s.pitch_min_deg, -4.0), min(s.pitch_max_deg, 6.0), 3)
        surf = surface(m, tsr, pitch, V_mid)
        cp = np.where(surf.windmill, surf.cp, -np.inf)
        i, j = np.unravel_index(np.argmax(cp), cp.shape)
        lam, th = tsr[i], pitch[j]
        # the wind speed closest to where λ* needs Ω inside its bounds
        om_lo, om_hi = self.omega_bounds
        R = m.rotor_radius
        free = [(k, V) for k, V in enumerate(winds) if om_lo < lam * V / R < om_hi]
        k0 = free[len(free) // 2][0] if free else int(np.argmin(np.abs(winds - V_mid)))
        V0 = winds[k0]
        om0 = float(np.clip(lam * V0 / R, om_lo, om_hi))
        r = m.solve(V0, om0 / RPM, th)
        return k0, np.concatenate([r.phi_points, [om0, np.radians(th)]])

    def _branch_bounds(self, theta_ref):
        """Pitch bounds (rad) that keep a solve on the chosen regulation branch."""
        lo, hi = np.radians(self.spec.pitch_min_deg), np.radians(self.spec.pitch_max_deg)
        if theta_ref is None:
            return None
        # the reference may sit up to IPOPT's bound relaxation outside [lo, hi]: the
        # branch bound stays inside them (lo == hi then fixes the pitch at its limit)
        if self.spec.branch == "feather":
            return (min(hi, max(lo, theta_ref - 1e-9)), hi)
        return (lo, max(lo, min(hi, theta_ref + 1e-9)))

    def run(self, winds: ArrayLike, *, progress: Callable[[int, int], None] | None = None,
            thrust_cap: float | None = None) -> Schedule:
        """Solve every wind speed by continuation outward from a region-2 start.

        Each solve starts from the prediction (primal and dual, :meth:`predict`) out of the
        last optimal solutions of its pass; a warm solve that does not end optimal is
        retried from the last solution without multipliers. Every point is re-analysed at
        the end in one batch (:meth:`verify_points`).
        """
        t0 = time.perf_counter()
        winds = np.asarray(winds, float)
        if winds.ndim != 1 or winds.size == 0 or np.any(np.diff(winds) <= 0) or winds[0] <= 0:
            raise InputError("wind speeds must be a positive increasing list", field="wind_speeds")
        if thrust_cap is None:
            thrust_cap = self.spec.thrust_cap
        k0, x_start = self._start(winds)
        pts: dict[int, SchedulePoint] = {}
        first = None  # the solution at the start's wind speed (the downward pass starts there)
        done = 0
        for direction in (1, -1):
            # the last two optimal solutions of this pass: (V, PointSolve)
            hist: list[tuple[float, PointSolve]] = []
            # the branch reference: the pitch of the last optimal point below rated; above it
            # the stall branch may not pitch above it, and past the first rated point the
            # feather branch not below it. Not before: in region 2.5 the best pitch can fall
            # with the wind, and the first rated point is reached from its warm start, on the
            # feather side of the power maximum
            theta_ref = None
            rated_seen = False
            ks = range(k0, winds.size) if direction == 1 else range(k0 - 1, -1, -1)
            if direction == -1 and first is not None and self.extrapolate:
                hist = [(float(winds[k0]), first)]
            for k in ks:
                V = float(winds[k])
                bounded = direction == 1 and (rated_seen or self.spec.branch == "stall")
                pb = self._branch_bounds(theta_ref) if bounded else None
                if hist:
                    x0, lam0 = self.predict(hist, V, pb)
                else:
                    x0, lam0 = x_start, None
                opts = RATED_WARM_OPTIONS if (rated_seen and lam0 is not None) else None
                sol = self.solve_point(V, x0, lam0, pb, thrust_cap, opts)
                pt = self._point(V, sol)
                if pt.status != "optimal" and lam0 is not None:
                    # retry cold from the last solution: the (predicted) multipliers can mislead
                    sol = self.solve_point(V, hist[-1][1].x, None, pb, thrust_cap)
                    pt = self._point(V, sol)
                pts[k] = pt
                done += 1
                if progress is not None:
                    progress(done, winds.size)
                if pt.status == "optimal":
                    hist = [*hist[-2:], (V, sol)]
                    if k == k0:
                        first = sol
                    if "rated power" not in pt.active:
                        theta_ref = sol.x[sol.n + 1]
                    else:
                        rated_seen = True
        ordered = [pts[k] for k in range(winds.size)]
        self.verify_points(ordered)
        return Schedule(points=ordered, spec=self.spec, thrust_cap=thrust_cap,
                        solve_time=time.perf_counter() - t0)

    def regime(self, sol: PointSolve) -> tuple:
        """The active set of a solution, coarsely: (rated power active, Ω at its lower (-1) /
        upper (+1) bound or free (0), θ at a bound, thrust cap active). Solutions of one
        regime lie on one smooth branch of the optimum, which a polynomial through them
        extrapolates; across a change of regime it does not."""
        n = sol.n
        lbx, ubx, p_cap, t_cap = sol.bounds
        om, th = sol.x[n], sol.x[n + 1]
        T, _Q, P, _M = sol.totals
        om_tol = 1e-4 * ubx[n]
        om_at = -1 if om <= lbx[n] + om_tol else (1 if om >= ubx[n] - om_tol else 0)
        th_at = bool(th <= lbx[n + 1] + 1e-7 or th >= ubx[n + 1] - 1e-7)
        return (bool(P / self.P_scale >= p_cap - 1e-7), om_at, th_at,
                bool(np.isfinite(t_cap) and T / self.T_scale >= t_cap - 1e-7))

    def predict(self, hist: list[tuple[float, PointSolve]], V: float,
                pitch_bounds: tuple[float, float] | None = None) -> tuple[np.ndarray, tuple]:
        """The start (φ, Ω, θ) and multipliers at V from the last optimal solutions ``hist``
        ((V, PointSolve), oldest first).

        The line (:func:`lagrange_weights`) through the last two solutions if both are of
        the last one's :meth:`regime` or the last is the only one of its regime (the
        first after a change), in the NLP's own variables: the tip-speed ratio λ = ΩR/V
        where Ω is free (on region 2 the optimum (φ, λ, θ) does not depend on V: the
        prediction is exact), Ω where it sits at a bound; the multipliers as they are at
        rated power (there the objective is the capped power itself), divided by V³ below
        it (at fixed (φ, λ, θ) the objective P/P_rated grows as V³, so do its
        multipliers). A quadratic through three was measured no better. The start is
        kept inside the bounds and a multiplier that would change sign starts at zero
        (:func:`extrapolate_multipliers`).

        Where rated power may take over (the last power times (V/V_last)³ exceeds the
        cap) and at the first ``rated_points`` rated wind speeds (where the pitch rises as
        a square root of V − V_rated and no line predicts it) the start is
        :meth:`contour_start`'s, with the rated multipliers (:meth:`_rated_multipliers`);
        where that start is refused but the NLP's power at the prediction exceeds the cap,
        the multiplier of the cap starts at 1 and the pitch's at 0. Where Ω takes over a
        limit, the pitch's bound multiplier starts at 0. With ``extrapolate`` False: the
        last solution as it is.
        """
        V2, s2 = hist[-1]
        if not self.extrapolate:
            return s2.x, s2.lam
        reg = self.regime(s2)
        same = [hist[-1]]
        for h in reversed(hist[:-1]):
            if len(same) == 2 or self.regime(h[1]) != reg:
                break
            same.insert(0, h)
        if len(same) == 1 and len(hist) > 1:
            same = hist[-2:]  # the first of a regime: the line through the last two
        Vs = np.array([v for v, _ in same])
        w = lagrange_weights(Vs, V)
        n = s2.n
        R = self.model.rotor_radius
        lo, hi = s2.bounds[0].copy(), s2.bounds[1].copy()
        if pitch_bounds is not None:
            lo[-1], hi[-1] = pitch_bounds
        xs = np.stack([s.x for _, s in same])
        x = w @ xs
        if reg[1] == 0:  # Ω free: extrapolate λ
            x[n] = float(w @ (xs[:, n] * R / Vs)) * V / R
        om = x[n]
        x = np.clip(x, lo, hi)
        scale = np.ones(len(same)) if reg[0] else (V / Vs) ** 3
        lam_x, lam_g = (extrapolate_multipliers(np.stack([s.lam[i] for _, s in same]) * scale[:, None], w)
                        for i in (0, 1))
        b, _p, rows = self._problem
        P_cap = s2.bounds[2] * self.P_scale
        # rated power may take over (at fixed (φ, λ, θ) the power grows as V³: short of
        # the cap then, nothing reaches it), or has just taken over: there the pitch rises
        # as a square root of V − V_rated, which no line through the last two predicts
        near = not reg[0] and s2.totals[2] * (V / V2) ** 3 > P_cap
        if near or (reg[0] and self._rated_count(hist) < self.rated_points):
            # the Newton succeeds only where the cap can be held: then the point is rated
            x_rated = (self.contour_start(V, x, lo, hi, s2.bounds[3] * self.T_scale)
                       if self.rated_start else None)
            if x_rated is not None:
                x = x_rated
                lam_x, lam_g = self._rated_multipliers(V, x[n] >= hi[n] * (1 - 1e-4), lam_x,
                                                       lam_g)
            elif near and self._power(V, x) > P_cap:
                # the objective is now the capped power itself: the multiplier of
                # P <= P_rated is 1 (less the tie-break's share), not 0, and the pitch
                # leaves its bound
                lam_g[rows["power_max"]] = 1.0
                lam_x[b.xs["pitch0"]] = 0.0
        elif reg[1] == 0 and not lo[n] <= om <= hi[n]:
            # Ω takes over a limit (regions 1.5 and 2.5): the pitch leaves its bound and
            # regulates (its multiplier ends at zero); starting the released multiplier at
            # its old value costs IPOPT 5-10 iterations of tiny steps
            lam_x[b.xs["pitch0"]] = 0.0
        return x, (lam_x, lam_g)

    def _rated_count(self, hist) -> int:
        return sum(1 for _, s in hist if self.regime(s)[0])

    def contour_start(self, V: float, x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     thrust_cap: float = np.inf) -> np.ndarray | None:
        """A start (φ, Ω, θ) on the rated-power contour: Ω at its limit (the tie-break's
        choice), the pitch at which the BEMT power there is the cap (to ``rated_rel``), and
        the φ of that point.

        Newton on the pitch from the predicted one, each step one call of
        :attr:`_pitch_power` (the float-free Newton solve of φ from the predicted φ, the
        power and dP/dθ through it). Only a start: IPOPT solves the point and the
        re-analysis proves its roots. None where a step fails (non-finite, no slope, φ far
        from the prediction), where the cap cannot be held at Ω's limit on the branch's
        side of the power maximum within the pitch bounds, or only above the thrust cap.
        """
        m = self.model
        n = x.size - 2
        P_cap = self._bounds_template[2] * self.P_scale
        om, th = hi[n], float(x[n + 1])
        side = 1.0 if self.spec.branch == "feather" else -1.0  # where the pitch regulates
        for _ in range(self.rated_evals):
            phi, T, P, dP = self._pitch_power(x[:n], m.parameters(V, om, th))
            T, P, dP = float(T), float(P), float(dP)
            if not (np.isfinite(P) and np.isfinite(dP) and dP != 0.0):
                return None
            if abs(P - P_cap) <= self.rated_rel * P_cap:
                phi = flat(phi)
                if (T > thrust_cap or not np.all(np.isfinite(phi))
                        or np.max(np.abs(phi - x[:n])) > 0.2):
                    return None
                return np.concatenate([np.clip(phi, lo[:n], hi[:n]), [om, th]])
            if dP * side >= 0.0:
                # on the far side of the power's maximum over the pitch: step onto the
                # branch's side if the power is above the cap, else it cannot be held
                if P <= P_cap:
                    return None
                step = side * RATED_STEP
            else:
                # near that maximum (where rated power is first reached) the slope is
                # small: a step of at most 2° keeps Newton on the branch's side
                step = float(np.clip(-(P - P_cap) / dP, -RATED_STEP, RATED_STEP))
            th_new = float(np.clip(th + step, lo[n + 1], hi[n + 1]))
            if th_new == th:
                return None
            th = th_new
        return None

    @cached_property
    def _pitch_power(self) -> ca.Function:
        """(φ guess, p) → φ(p), thrust, power and dP/dθ at the BEMT root φ(p): the model's
        ``rootfinder`` and ``totals_function``, one forward derivative through them (the
        implicit-function theorem), rather than its ``sensitivity_function``'s whole
        Jacobian in p."""
        m = self.model
        phi0 = ca.MX.sym("phi0", self._problem[0].n_phi)
        p = ca.MX.sym("p", m.parameters(1.0, 1.0, 0.0).size)
        phi = m.rootfinder(phi0, p)
        tot = m.totals_function.call({"phi": phi, "p": p})
        seed = np.zeros(p.shape[0])
        seed[2] = 1.0  # p = (V, Ω, θ, chord, twist)
        return ca.Function("pitch_power", [phi0, p],
                           [phi, tot["thrust"], tot["power"],
                            ca.jtimes(tot["power"], p, ca.DM(seed))])

    def _parameters(self, V: float) -> np.ndarray:
        """The built problem's parameters at wind speed V."""
        b, p0, _ = self._problem
        p = p0.copy()
        p[b.ps["V0"]] = V
        p[b.ps["inv_tsr_hi0"]] = V / (self.omega_bounds[1] * self.model.rotor_radius)
        return p

    def _power(self, V: float, x: np.ndarray) -> float:
        """The NLP's rotor power (W) at wind speed V and x = (φ, Ω, θ)."""
        return float(self._problem[0].totals(self._x(V, x), self._parameters(V))[2])

    def _rated_multipliers(self, V: float, at_max: bool, lam_x: np.ndarray,
                           lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The multipliers at rated power: 1 on P <= P_rated, 0 on the BEMT rows, the
        induction bound and the pitch bound (the capped power has no gradient left to
        balance them); on Ω_max, if Ω sits there, the tie-break's own gradient."""
        b, _p, rows = self._problem
        lam_x, lam_g = np.zeros_like(lam_x), np.zeros_like(lam_g)
        lam_g[rows["power_max"]] = 1.0
        if at_max:
            # f = -P/P_s - TIE_BREAK λ V/(Ω_max R): the upper bound on λ carries its slope
            lam_x[b.xs["tsr0"]] = TIE_BREAK * V / (self.omega_bounds[1] * self.model.rotor_radius)
        return lam_x, lam_g


def flat(v) -> np.ndarray:
    """A solver output as a flat float array: a dense DM through its nonzeros (several times
    cheaper than numpy's conversion, which goes through the DM's shape and a full copy)."""
    if hasattr(v, "nonzeros") and v.nnz() == v.numel():
        return np.fromiter(v.nonzeros(), float, v.nnz())
    return np.asarray(v, float).ravel()


def lagrange_weights(Vs: np.ndarray, V: float) -> np.ndarray:
    """Weights w with Σ w_i y_i the polynomial through (Vs_i, y_i) at V (Lagrange's basis)."""
    w = np.ones(len(Vs))
    for i in range(len(Vs)):
        for j in range(len(Vs)):
            if j != i:
                w[i] *= (V - Vs[j]) / (Vs[i] - Vs[j])
    return w


def extrapolate_multipliers(ls: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Σ w_i ls_i (rows of ``ls`` oldest first, :func:`lagrange_weights`), with every
    multiplier that would change sign against the newest set to zero (a constraint leaving
    its bound: its multiplier ends at zero, not beyond)."""
    last = ls[-1]
    lam = w @ ls
    return np.where(lam * last < 0, 0.0, lam)
