"""The operating schedule of the IEA-15-240-RWT: rotoropt's continuation against a nested
CCBlade + SLSQP solve of the same specification, in one process.

Run ``python benchmarks/schedule.py`` (``--help`` for the options; ``--no-ccblade`` for the
rotoropt part only). It prints

1. rotoropt: the schedule on 45 wind speeds (3–25 m/s) at N = 30 stations
   (:class:`rotoropt.schedule.optimal.ScheduleOptimizer`, one parametric IPOPT problem re-solved
   along the wind speeds): the cold run (building the CasADi/IPOPT problem included)
   and the median of warm runs; total IPOPT iterations; the time per wind speed split
   into IPOPT and re-analysis; and a cProfile of one warm run (top functions);
2. CCBlade (``wisdem.ccblade``) on the same rotor: airfoils tabulated from the very
   station polars rotoropt fitted (``model.polars.evaluate`` on a 0.25° grid per
   station → ``CCAirfoil``), the same geometry (interior stations, precone, precurve,
   one azimuth sector), the same closure (Prandtl tip and hub loss, drag in the
   induction, CCBlade's precone closure); for each wind speed SLSQP maximises
   P(Ω, θ) + 1e-6 P_rated Ω/Ω_max (rotoropt's tie-break) subject to P ≤ P_rated and the
   bounds on Ω and θ, with CCBlade's analytic gradients, from the previous wind
   speed's solution and from a fresh start, the better kept; above rated the pitch
   may not fall below the previous point's (rotoropt's feather rule);
3. the time ratio and the differences: power curve, rotor speed, pitch, AEP
   (Rayleigh, mean 10 m/s, :mod:`rotoropt.schedule.aep`), and CCBlade evaluated at rotoropt's
   (Ω, θ) to separate the model difference from the optimiser difference.

A benchmark, not a test: no time is asserted. Shared 2-core machines vary up to 2x
between runs; compare ratios measured in one process.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import datetime as _dt
import io
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import common  # noqa: E402

from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel  # noqa: E402
from rotoropt.bemt import Closure  # noqa: E402
from rotoropt.formats.turbine import load_turbine  # noqa: E402
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata  # noqa: E402
from rotoropt.schedule.aep import Rayleigh, annual_energy  # noqa: E402
from rotoropt.schedule.optimal import TIE_BREAK, ControlSpec, ScheduleOptimizer  # noqa: E402


def hr(title: str) -> None:
    print(f"\n{'=' * 96}\n{title}\n{'=' * 96}", flush=True)


# ------------------------------------------------------------------------------ rotoropt


class TimedOptimizer(ScheduleOptimizer):
    """ScheduleOptimizer that records, per wind speed, the IPOPT and re-analysis time."""

    def __init__(self, *args, **kw) -> None:
        super().__init__(*args, **kw)
        self.reset()

    def reset(self) -> None:
        self.ipopt = {}  # V -> [wall time, iterations, calls, time in IPOPT's NLP functions]
        self.verify_time = {}
        self.predict_time = 0.0
        self.solves = []  # (V, args, keywords, PointSolve) of every solve of the last run

    def solve_point(self, V, *args, **kw):
        t0 = time.perf_counter()
        out = super().solve_point(V, *args, **kw)
        self.solves.append((V, args, kw, out))
        rec = self.ipopt.setdefault(float(V), [0.0, 0, 0, 0.0])
        rec[0] += time.perf_counter() - t0
        rec[1] += int(out.stats.get("iter_count", 0))
        rec[2] += 1
        # IPOPT's own account of its calls of f, g, their derivatives and the Hessian
        rec[3] += sum(v for k, v in out.stats.items() if k.startswith("t_wall_nlp_"))
        return out

    def predict(self, *args, **kw):
        # the predictor (extrapolation, and the float Newton of the rated-contour start)
        t0 = time.perf_counter()
        out = super().predict(*args, **kw)
        self.predict_time += time.perf_counter() - t0
        return out

    def verify_points(self, pts, *args, **kw):
        # one batch for the whole schedule: its time is shared out evenly over the points
        t0 = time.perf_counter()
        super().verify_points(pts, *args, **kw)
        dt = (time.perf_counter() - t0) / max(1, len(pts))
        for pt in pts:
            self.verify_time[float(pt.wind)] = self.verify_time.get(float(pt.wind), 0.0) + dt


def build_model(n_stations: int, closure: str, precurve: bool) -> BEMTModel:
    rotor = load_turbine("IEA-15-240-RWT", n_stations=n_stations)
    cl = (Closure(drag_in_induction=True, precone_closure="ccblade") if closure == "ccblade"
          else Closure())
    return BEMTModel(rotor, AnalysisOptions(closure=cl, tilt=False, shear=False,
                                            precurve=precurve))


def make_spec(model: BEMTModel) -> ControlSpec:
    return control_spec_from_turbine(turbine_metadata(model.rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None)


def run_rotoropt(model, spec, winds, repeats: int, top: int):
    hr(f"1. rotoropt: IEA-15-240-RWT schedule, {winds.size} wind speeds "
       f"{winds[0]:g}-{winds[-1]:g} m/s, N = {model.rotor.blade.n_stations} stations "
       f"({model.n_interior} interior), {model.n_sectors} sector")
    opt = TimedOptimizer(model, spec)
    t0 = time.perf_counter()
    opt.run(winds)
    t_cold = time.perf_counter() - t0
    runs = []  # (total time, schedule, per-point IPOPT records, per-point re-analysis times)
    for _ in range(max(1, repeats)):
        opt.reset()
        t0 = time.perf_counter()
        sched = opt.run(winds)
        runs.append((time.perf_counter() - t0, sched, opt.ipopt, opt.verify_time, opt.predict_time))
    # the breakdown below is that of the median run (one run: its parts add up)
    runs.sort(key=lambda r: r[0])
    t_warm, sched, opt.ipopt, opt.verify_time, opt.predict_time = runs[len(runs) // 2]
    iters = sum(r[1] for r in opt.ipopt.values())
    calls = sum(r[2] for r in opt.ipopt.values())
    t_ipopt = sum(r[0] for r in opt.ipopt.values())
    t_ver = sum(opt.verify_time.values())
    t_fun = sum(r[3] for r in opt.ipopt.values())
    n_ok = sum(p.status == "optimal" for p in sched.points)
    n_ver = sum(p.verified for p in sched.points)
    print(f"cold run (problem built, first solve): {t_cold:.3f} s")
    print(f"warm run, median of {len(runs)} (range {runs[0][0]:.3f}-{runs[-1][0]:.3f} s): "
          f"{t_warm:.3f} s  "
          f"({1e3 * t_warm / winds.size:.1f} ms per wind speed; load average "
          f"{common.load_average() or float('nan'):.1f})")
    print(f"  IPOPT: {t_ipopt:.3f} s in {calls} solves, {iters} iterations "
          f"({iters / winds.size:.1f} per wind speed, {1e3 * t_ipopt / max(iters, 1):.2f} ms per "
          f"iteration)")
    print(f"    in IPOPT's NLP functions (sum of t_wall_nlp_*): {t_fun:.3f} s; the rest "
          f"(IPOPT + MUMPS, the interface, the per-solve Python): {t_ipopt - t_fun:.3f} s "
          f"({1e3 * (t_ipopt - t_fun) / max(iters, 1):.2f} ms per iteration)")
    print(f"  predictor (extrapolation, rated-contour Newton): {opt.predict_time:.3f} s")
    print(f"  re-analysis (one batched float solve of every point): {t_ver:.3f} s")
    print(f"  start (coarse 11 x 3 C_P surface) and bookkeeping: "
          f"{t_warm - t_ipopt - t_ver - opt.predict_time:.3f} s")
    print(f"  {n_ok}/{winds.size} optimal, {n_ver}/{winds.size} verified; rated at "
          f"{sched.rated_wind} m/s")
    print("\n   V m/s  region  Ω rpm   θ deg    P MW     T MN   iter  IPOPT ms  verify ms")
    for p in sched.points:
        t_i, it, _, _ = opt.ipopt[float(p.wind)]
        print(f"  {p.wind:6.2f}  {p.region:6s} {p.rpm:6.3f} {p.pitch_deg:7.3f} {p.power / 1e6:8.4f} "
              f"{p.thrust / 1e6:7.4f} {it:5d} {1e3 * t_i:9.1f} {1e3 * opt.verify_time[p.wind]:9.1f}")

    floor(opt, winds.size)

    # profile one warm run
    prof = cProfile.Profile()
    prof.enable()
    opt.run(winds)
    prof.disable()
    hr(f"cProfile of one warm run: top {top} functions by own time, then by cumulative time")
    for key in ("tottime", "cumulative"):
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats(key).print_stats(top)
        text = buf.getvalue()
        start = text.find("   ncalls")
        print(text[start:].rstrip() + "\n")
    return sched, t_warm, iters


def ipopt_fixed_cost(repeats: int = 300) -> float:
    """Wall time (s) of one IPOPT solve of a two-variable NLP through CasADi, called as
    rotoropt calls its solvers (:class:`rotoropt.nlp.parametric.ParametricFunction` on a
    function buffer, statistics read after each call), with the options of a schedule's
    warm solves: what IPOPT, MUMPS and the interface cost per solve whatever the size."""
    import casadi as ca

    from rotoropt.nlp.parametric import ParametricFunction
    from rotoropt.nlp.sand import WARM_START

    x, p = ca.MX.sym("x", 2), ca.MX.sym("p")
    nlp = {"x": x, "p": p, "f": (x[0] - p) ** 2 + (x[1] - 1) ** 2, "g": x[0] + x[1]}
    solver = ParametricFunction(ca.nlpsol("tiny", "ipopt", nlp, {
        "print_time": False, "error_on_fail": False, "calc_lam_p": False,
        "ipopt": {"sb": "yes", "print_level": 0, "mu_strategy": "adaptive", **WARM_START}}),
        1, ca.DM.zeros(0, 1))
    args = {"x0": [0.9, 1.0], "p": [1.0], "lbx": [-10.0, -10.0], "ubx": [10.0, 10.0],
            "lbg": [-10.0], "ubg": [10.0]}
    solver.evaluate(args)
    t0 = time.perf_counter()
    for _ in range(repeats):
        solver.evaluate(args)
    return (time.perf_counter() - t0) / repeats


def floor(opt: TimedOptimizer, n_winds: int) -> None:
    """What bounds the schedule's time from below on this machine: IPOPT's fixed cost per
    solve, and every wind speed re-solved from its own optimum (primal and dual: a perfect
    predictor), against the continuation's solves of the last run."""
    fixed = ipopt_fixed_cost()
    solves = list(opt.solves)
    t_run = sum(r[0] for r in opt.ipopt.values())
    it_run = sum(r[1] for r in opt.ipopt.values())
    opt.reset()
    t0 = time.perf_counter()
    for V, args, kw, out in solves:
        rest = args[2:]  # x0, lam0 replaced by the solve's own optimum
        opt.solve_point(V, out.x, out.lam, *rest, **kw)
    t_opt = time.perf_counter() - t0
    it_opt = sum(r[1] for r in opt.ipopt.values())
    print(f"\n  floor: IPOPT's fixed cost per solve (a two-variable NLP, same interface and "
          f"options) {1e3 * fixed:.2f} ms, x {len(solves)} solves = {fixed * len(solves):.3f} s")
    print(f"         the {len(solves)} solves from their own optimum (a perfect predictor): "
          f"{t_opt:.3f} s, {it_opt} iterations; the run's: {t_run:.3f} s, {it_run} iterations "
          f"({n_winds} wind speeds)")


# ------------------------------------------------------------------------------- CCBlade


def ccblade_rotor(model: BEMTModel, CCBlade, CCAirfoil, *, interpolating: bool = True,
                  step_deg: float = 0.25):
    """CCBlade on rotoropt's geometry, with airfoils tabulated from rotoropt's station polars.

    ``CCAirfoil`` fits its table with a smoothing spline (``s = 0.01`` on C_L, ``0.001`` on
    C_D, absolute sums of squares over the whole ±180° table); ``interpolating`` replaces
    the two splines by interpolating ones (``s = 0``) through the same table, so that CCBlade
    sees rotoropt's polars to the tabulation error (cubic spline of a 0.25° table).
    Precurve and presweep are passed only if the rotoropt model uses them.
    """
    from scipy.interpolate import RectBivariateSpline

    rotor = model.rotor
    b = rotor.blade
    idx = np.flatnonzero(model.interior)
    alpha = np.arange(-180.0, 180.0 + 1e-9, step_deg)
    a = np.radians(alpha)
    afs = []
    for j in idx:
        cl, cd = (np.asarray(v) for v in model.polars.evaluate(a, sections=np.full(a.shape, j)))
        af = CCAirfoil(alpha, [1e6], cl, cd, AFName=f"station {j}")
        if interpolating:
            re = [1e1, 1e15]  # CCAirfoil's own stand-in for "one Reynolds number"
            af.cl_spline = RectBivariateSpline(a, re, np.c_[cl, cl], kx=3, ky=1, s=0)
            af.cd_spline = RectBivariateSpline(a, re, np.c_[cd, cd], kx=3, ky=1, s=0)
        afs.append(af)
    twist = b.twist_deg + (b.elastic_twist_deg if b.elastic_twist_deg is not None else 0.0)
    curved = model.options.precurve
    pc = b.precurve if (b.precurve is not None and curved) else np.zeros(b.span.size)
    sw = b.presweep if (b.presweep is not None and curved) else np.zeros(b.span.size)
    R = rotor.tip_radius
    return CCBlade(b.span[idx], b.chord[idx], twist[idx], afs, rotor.hub_radius, R,
                   B=rotor.n_blades, rho=model.rho, mu=rotor.environment.mu,
                   precone=rotor.precone_deg, tilt=0.0, yaw=0.0, shearExp=0.0,
                   hubHt=rotor.hub_height, nSector=1,
                   precurve=pc[idx], precurveTip=float(np.interp(R, b.span, pc)),
                   presweep=sw[idx], presweepTip=float(np.interp(R, b.span, sw)),
                   tiploss=True, hubloss=True, wakerotation=True, usecd=True, derivatives=True)


class CCBladeSchedule:
    """Per wind speed: maximise P + tie-break over (Ω, θ) with SLSQP, P ≤ rated (nested)."""

    def __init__(self, cc, spec: ControlSpec, om_max_rpm: float, tsr_guess: float,
                 radius: float) -> None:
        self.cc = cc
        self.spec = spec
        self.om_max = om_max_rpm
        self.tsr_guess = tsr_guess
        self.R = radius
        self.n_eval = 0
        self.n_loads = 0
        self.n_iter = 0
        self._cache = {}
        self._loads = {}

    def _eval(self, V, x):
        key = (V, float(x[0]), float(x[1]))
        if key not in self._cache:
            rpm, pitch = x[0] * self.om_max, x[1] * 10.0
            out, der = self.cc.evaluate([V], [rpm], [pitch])
            self.n_eval += 1
            P = float(out["P"][0])
            dP = np.array([der["dP"]["dOmega"][0, 0] * self.om_max,
                           der["dP"]["dpitch"][0, 0] * 10.0])
            self._cache = {key: (P, dP, float(out["T"][0]))}  # keep the last point only
        return self._cache[key]

    def _induction(self, V, x):
        key = (V, float(x[0]), float(x[1]))
        if key not in self._loads:
            loads, _ = self.cc.distributedAeroLoads(V, x[0] * self.om_max, x[1] * 10.0, 0.0)
            self.n_loads += 1
            self._loads = {key: np.asarray(loads["a"], float)}
        return self._loads[key]

    def solve(self, V, x0, pitch_lo_deg):
        """One SLSQP solve at wind speed V from x0 = (Ω/Ω_max, θ/10°)."""
        from scipy.optimize import minimize

        Pr = self.spec.rated_power / self.spec.efficiency

        def f(x):
            P, _, _ = self._eval(V, x)
            return -(P / Pr + TIE_BREAK * x[0])

        def df(x):
            _, dP, _ = self._eval(V, x)
            return -(dP / Pr + np.array([TIE_BREAK, 0.0]))

        def g(x):
            return np.array([1.0 - self._eval(V, x)[0] / Pr])

        def dg(x):
            return -self._eval(V, x)[1][None, :] / Pr

        bounds = [(self.spec.rpm_min / self.om_max, 1.0),
                  (pitch_lo_deg / 10.0, self.spec.pitch_max_deg / 10.0)]
        x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
        cons = [{"type": "ineq", "fun": g, "jac": dg}]
        if self.spec.a_max is not None:
            # a ≤ a_max at every station (rotoropt's bound); CCBlade has no derivative of a:
            # SLSQP differences it (2-point)
            cons.append({"type": "ineq", "fun": lambda x: self.spec.a_max - self._induction(V, x)})
        res = minimize(f, x0, jac=df, bounds=bounds, method="SLSQP", constraints=cons,
                       options={"ftol": 1e-10, "maxiter": 200})
        self.n_iter += int(res.nit)
        P, _, T = self._eval(V, res.x)
        feasible = P <= Pr * (1 + 1e-6)
        if self.spec.a_max is not None:
            feasible = feasible and bool(np.all(self._induction(V, res.x) <= self.spec.a_max + 1e-6))
        return res, P, T, feasible

    def _point(self, V, starts, lo):
        best = None
        for x0 in starts:
            res, P, T, ok = self.solve(float(V), x0, lo)
            score = (ok, -res.fun)
            if best is None or score > best[0]:
                best = (score, res, P, T, ok)
        _, res, P, T, ok = best
        return res, dict(wind=float(V), rpm=res.x[0] * self.om_max, pitch=res.x[1] * 10.0,
                         power=P, thrust=T, success=bool(res.success and ok), message=res.message)

    def run(self, winds):
        """Continuation outward from a region-2 wind speed (as rotoropt), each point from
        its neighbour's solution and from a fresh start (Ω = λ_guess V / R, fine pitch)."""
        s = self.spec
        Pr = s.rated_power / s.efficiency
        winds = np.asarray(winds, float)

        def fresh(V, lo):
            om = np.clip(self.tsr_guess * V / self.R / RPM, s.rpm_min, self.om_max)
            return np.array([om / self.om_max, lo / 10.0])

        free = [k for k, V in enumerate(winds)
                if s.rpm_min < self.tsr_guess * V / self.R / RPM < self.om_max]
        k0 = free[len(free) // 2] if free else winds.size // 2
        rows = {}
        x_k0 = None
        for ks in (range(k0, winds.size), range(k0 - 1, -1, -1)):
            prev = x_k0  # the downward pass starts from the solution at k0
            rated_pitch = None
            for k in ks:
                V = winds[k]
                # feather rule above rated, as rotoropt: pitch ≥ the previous rated point's
                lo = s.pitch_min_deg if rated_pitch is None else rated_pitch
                starts = ([prev] if prev is not None else []) + [fresh(V, lo)]
                res, row = self._point(V, starts, lo)
                rows[k] = row
                prev = res.x.copy()
                if k == k0:
                    x_k0 = prev
                if row["power"] >= Pr * (1 - 1e-6):
                    rated_pitch = row["pitch"]
        return [rows[k] for k in range(winds.size)]


def _rel(a, b):
    return (np.asarray(a, float) - np.asarray(b, float)) / np.asarray(b, float)


def model_differences(model, ro_sched, CCBlade, CCAirfoil):
    """CCBlade vs rotoropt at rotoropt's schedule points (V, Ω, θ): the model alone.

    Returns ΔP/P per point for (a) the benchmark's CCBlade (interpolating splines),
    (b) CCAirfoil's own smoothing splines, (c) both codes with the blade's precurve
    (and its precone), rotoropt re-solved at each point.
    """
    pts = [(p.wind, p.rpm, p.pitch_deg) for p in ro_sched.points]
    P_ro = ro_sched.column("power")
    out = {}
    for key, interp in (("interpolating", True), ("smoothing", False)):
        cc = ccblade_rotor(model, CCBlade, CCAirfoil, interpolating=interp)
        out[key] = _rel([float(cc.evaluate([V], [w], [t])[0]["P"][0]) for V, w, t in pts], P_ro)
    other = not model.options.precurve
    m2 = BEMTModel(model.rotor, dataclasses.replace(model.options, precurve=other))
    cc2 = ccblade_rotor(m2, CCBlade, CCAirfoil, interpolating=True)
    P2 = np.array([m2.solve(V, w, t).power for V, w, t in pts])
    out["precurve" if other else "straight"] = _rel(
        [float(cc2.evaluate([V], [w], [t])[0]["P"][0]) for V, w, t in pts], P2)
    return out


def run_ccblade(model, spec, winds, ro_sched, t_ro):
    cc_mod = common.ccblade_module()
    if cc_mod is None:
        return
    CCBlade, CCAirfoil = cc_mod
    hr("2. CCBlade + SLSQP, nested per wind speed, same specification (see the docstring)")
    t0 = time.perf_counter()
    cc = ccblade_rotor(model, CCBlade, CCAirfoil, interpolating=True)
    t_build = time.perf_counter() - t0
    print(f"CCBlade rotor and {model.n_interior} CCAirfoils (interpolating splines) built from "
          f"rotoropt's station polars in {t_build:.2f} s (not counted below)")
    om_max_rpm = ScheduleOptimizer(model, spec).omega_bounds[1] / RPM
    tsr_guess = float(model.rotor.control.get("optimal_tsr", 9.0))
    nested = CCBladeSchedule(cc, spec, om_max_rpm, tsr_guess, model.rotor_radius)
    t0 = time.perf_counter()
    rows = nested.run(winds)
    t_cc = time.perf_counter() - t0
    n_ok = sum(r["success"] for r in rows)
    print(f"total {t_cc:.2f} s ({1e3 * t_cc / winds.size:.0f} ms per wind speed), "
          f"{nested.n_iter} SLSQP iterations (both starts), {nested.n_eval} CCBlade evaluations "
          f"with gradients, {nested.n_loads} distributed-load evaluations (a ≤ {spec.a_max}); "
          f"{n_ok}/{winds.size} successful")
    diffs = model_differences(model, ro_sched, CCBlade, CCAirfoil)
    curved_key = "precurve" if "precurve" in diffs else "straight"

    P_ro = ro_sched.column("power")
    P_cc = np.array([r["power"] for r in rows])
    rpm_cc = np.array([r["rpm"] for r in rows])
    pitch_cc = np.array([r["pitch"] for r in rows])
    T_cc = np.array([r["thrust"] for r in rows])
    rel = _rel(P_cc, P_ro)

    hr("3. rotoropt vs CCBlade + SLSQP")
    print(f"time: CCBlade + SLSQP {t_cc:.2f} s / rotoropt {t_ro:.3f} s (warm median) = "
          f"{t_cc / t_ro:.1f}x")
    print("\n   schedules (each code's optimum)                                          | "
          "model alone: CCBlade at rotoropt's (Ω, θ), ΔP/P")
    print("   V m/s   P_ro MW   P_cc MW   ΔP/P      Ω_ro    Ω_cc    θ_ro     θ_cc    T_cc/T_ro | "
          f"interpolating  CCAirfoil-smoothing  {curved_key} (both)")
    T_ro = ro_sched.column("thrust")
    for i, p in enumerate(ro_sched.points):
        print(f"  {p.wind:6.2f} {P_ro[i] / 1e6:9.4f} {P_cc[i] / 1e6:9.4f} {rel[i]:+9.2e} "
              f"{p.rpm:7.3f} {rpm_cc[i]:7.3f} {p.pitch_deg:7.3f} {pitch_cc[i]:8.3f} "
              f"{T_cc[i] / T_ro[i]:9.4f}  | {diffs['interpolating'][i]:+12.2e} "
              f"{diffs['smoothing'][i]:+18.2e} {diffs[curved_key][i]:+16.2e}"
              + ("" if rows[i]["success"] else f"  [{rows[i]['message']}]"))
    below = ro_sched.wind < (ro_sched.rated_wind or np.inf)
    dist = Rayleigh(10.0)
    aep_ro = annual_energy(winds, P_ro, dist)
    aep_cc = annual_energy(winds, P_cc, dist)
    dth = np.abs(pitch_cc - ro_sched.column("pitch_deg"))
    print(f"\npower curve: max |ΔP|/P below rated {np.max(np.abs(rel[below])):.2e}, above rated "
          f"{np.max(np.abs(rel[~below])) if (~below).any() else 0:.2e}; max |ΔP| "
          f"{np.max(np.abs(P_cc - P_ro)) / 1e3:.2f} kW")
    print(f"rotor speed: max |ΔΩ| below rated {np.max(np.abs(rpm_cc - ro_sched.column('rpm'))[below]):.4f}"
          f" rpm, above rated {np.max(np.abs(rpm_cc - ro_sched.column('rpm'))[~below]):.4f} rpm "
          "(above rated only the 1e-6 tie-break fixes Ω)")
    print(f"pitch: max |Δθ| below rated {np.max(dth[below]):.4f}°, above rated "
          f"{np.max(dth[~below]):.4f}°")
    print(f"AEP (Rayleigh 10 m/s): rotoropt {aep_ro / 1e9:.5f} GWh, CCBlade + SLSQP "
          f"{aep_cc / 1e9:.5f} GWh ({(aep_cc - aep_ro) / aep_ro:+.2e})")
    for k, label in (("interpolating", "the benchmark's CCBlade (interpolating splines)"),
                     ("smoothing", "CCAirfoil's smoothing splines (s = 0.01 C_L, 0.001 C_D)"),
                     (curved_key, f"both codes {'with' if curved_key == 'precurve' else 'without'}"
                                  " the blade's precurve")):
        d = diffs[k]
        print(f"model alone, {label}: max |ΔP|/P {np.max(np.abs(d)):.2e} "
              f"(below rated {np.max(np.abs(d[below])):.2e})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-stations", type=int, default=30)
    ap.add_argument("--n-winds", type=int, default=45)
    ap.add_argument("--repeats", type=int, default=3, help="warm rotoropt runs (median)")
    ap.add_argument("--top", type=int, default=15, help="profile entries")
    ap.add_argument("--closure", choices=("ccblade", "default"), default="ccblade",
                    help="rotoropt closure: CCBlade's (drag in the induction, κ = 1; the "
                         "default, matches the CCBlade part) or rotoropt's default")
    ap.add_argument("--precurve", action="store_true",
                    help="include the blade's precurve in both codes (default: straight blade; "
                         "the two codes then differ by ~2 %% in power, see the README)")
    ap.add_argument("--no-ccblade", action="store_true")
    args = ap.parse_args(argv)

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"benchmarks/schedule.py, {_dt.date.today().isoformat()}, python "
          f"{platform.python_version()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"load average {load:.1f} at start")
    winds = np.linspace(3.0, 25.0, args.n_winds)
    model = build_model(args.n_stations, args.closure, args.precurve)
    spec = make_spec(model)
    print(f"spec: rated {spec.rated_power / 1e6:g} MW, Ω {spec.rpm_min:.3f}-{spec.rpm_max:.3f} rpm, "
          f"pitch {spec.pitch_min_deg:g}-{spec.pitch_max_deg:.1f}°, branch {spec.branch}, "
          f"a_max {spec.a_max}; closure: {args.closure}; precurve: {args.precurve}")
    sched, t_ro, _ = run_rotoropt(model, spec, winds, args.repeats, args.top)
    if not args.no_ccblade:
        run_ccblade(model, spec, winds, sched, t_ro)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
