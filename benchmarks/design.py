"""Design benchmark: the IEA-15-240-RWT maximum-C_P blade, rotoropt's SAND NLP against nested CCBlade.

Run ``python benchmarks/design.py`` (under a minute on a quiet 2-core machine; ``--quick``
for N = 25, 50 only; ``--help`` for the options). Without wisdem it runs the rotoropt
part and says what it skipped.

The problem (the same in both codes)
    IEA-15-240-RWT from its windIO file, resampled to N stations; design tip-speed
    ratio 9.0 (windIO ``control.optimal_tsr``), wind 10 m/s, pitch 0; maximise C_P over
    8 chord + 8 twist control points of the clamped cubic B-spline of
    :func:`rotoropt.nlp.spec.bspline_basis` on the interior stations; control-point bounds
    chord 0.05..20 m, twist -20..45 deg (``DesignVariables`` defaults); the root chord
    control point frozen at its reference value (``freeze_root_chord``, rotoropt's
    default); chord <= the reference maximum chord at every station.

The model (chosen so both codes solve exactly the same equations)
    Axisymmetric inflow, one azimuth sector: precone, shaft tilt, shear and precurve are
    all switched off (the windIO rotor has precone 4 deg, tilt 6 deg and 4 m of
    prebend). Prandtl tip and hub loss, Buhl's heavy-loading correction, drag in the
    induction (``Closure(drag_in_induction=True, precone_closure="ccblade")``; CCBlade
    ``usecd=True``). Loads are integrated by the trapezoid rule over hub, interior
    stations, tip with zero load at both ends in both codes: the station at the hub and
    the one at the tip are not given to CCBlade (it would move them inward and load
    them).

The polars
    CCBlade gets rotoropt's fitted, thickness-blended station polars
    (``model.polars.evaluate``) tabulated every 0.25 deg over -180..180 deg, one
    ``CCAirfoil(alpha_deg, [Re], cl, cd)`` per station. CCAirfoil fits them with a
    *smoothing* spline (s = 0.01 on C_L, 0.001 on C_D), which moves C_L by up to ~0.02
    near stall and C_P by ~1e-3; by default the script then replaces its two splines by
    interpolating ones (s = 0, same spline type and degree), so that CCBlade and
    rotoropt evaluate the same curve. ``--ccairfoil-smoothing`` keeps CCAirfoil's own.
    The reference blade's C_P in both codes is printed as a check.

The nested optimiser
    ``scipy.optimize.minimize(method="SLSQP")`` over the 15 free control points (scaled
    as rotoropt scales them), CCBlade's analytic gradients
    (``CCBlade(..., derivatives=True)``: dCP/dchord per station and dCP/dtheta per
    station, the latter per degree) chained through the basis; the chord cap as linear
    inequalities with their exact Jacobian; a new ``CCBlade`` per design evaluation.
    rotoropt's problem also carries its default a <= 0.5 bound (``SolverSettings.a_max``,
    which SLSQP does not have); the script prints the largest induction of both optima
    (it does not bind at N <= 50, it does at the last interior station from N = 100 on),
    and section 1 also solves the sweep without it.

What is timed
    rotoropt: ``SANDProblem(...).solve()`` end to end (``DesignResult.solve_time``: NLP
    assembly, the reference analysis that seeds φ, CasADi's derivative generation and
    IPOPT). CCBlade: the ``minimize`` call. Neither includes fitting the polars
    (``BEMTModel``) or building the CCAirfoils. Wall and CPU (process) time are both
    printed: the shared machines vary up to 2x from one run to the next, so compare the
    ratios measured in one process, not absolute times across runs.

Each optimum is re-analysed by its own code (rotoropt: a fresh ``BEMTModel`` of the
designed blade solved with the verified Newton analysis) and by the other code.
Benchmarks, not tests: no time is asserted.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402

from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel  # noqa: E402
from rotoropt.bemt import Closure  # noqa: E402
from rotoropt.formats.turbine import load_turbine  # noqa: E402
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec, SolverSettings  # noqa: E402
from rotoropt.nlp.sand import bspline_basis  # noqa: E402
from rotoropt.nlp.spec import SANDProblem  # noqa: E402

TURBINE = "IEA-15-240-RWT"
WIND = 10.0
PITCH = 0.0
N_CTRL = 8
ALPHA_STEP_DEG = 0.25
SIZES = (25, 50, 100, 200, 400)
CCBLADE_SIZES = (25, 50)


def hr(title: str) -> None:
    print(f"\n{'=' * 96}\n{title}\n{'=' * 96}", flush=True)


# ------------------------------------------------------------------------ set-up


def options() -> AnalysisOptions:
    """CCBlade-compatible closure, no tilt, shear or precurve: one azimuth sector."""
    return AnalysisOptions(closure=Closure(drag_in_induction=True, precone_closure="ccblade"),
                           tilt=False, shear=False, precurve=False, n_sectors=1)


class Case:
    """The IEA-15 rotor at N stations, its rotoropt model and the design problem's data."""

    def __init__(self, n: int) -> None:
        rotor0 = load_turbine(TURBINE, n_stations=n)
        self.tsr = float((rotor0.control or {}).get("optimal_tsr", 9.0))
        self.rotor = rotor0.replace(precone_deg=0.0, tilt_deg=0.0)
        t0 = time.perf_counter()
        self.model = BEMTModel(self.rotor, options())
        self.build_time = time.perf_counter() - t0
        m = self.model
        self.n = n
        self.idx = np.flatnonzero(m.interior)
        b = self.rotor.blade
        self.x = b.span[self.idx]
        self.chord_ref = b.chord[self.idx]
        self.twist_ref_deg = b.twist_deg[self.idx]
        self.max_chord = float(b.chord.max())
        self.rpm = self.tsr * WIND / m.rotor_radius / RPM
        self.variables = DesignVariables(chord_points=N_CTRL, twist_points=N_CTRL)

    def problem(self, a_max: float | None = SolverSettings.a_max,
                thrust_cap: float | None = None) -> SANDProblem:
        """The design problem; ``a_max`` is rotoropt's default induction bound (None: none);
        ``thrust_cap`` (N) adds thrust <= that cap."""
        cons = [Constraint("max_chord", self.max_chord)]
        if thrust_cap is not None:
            cons.append(Constraint("thrust", float(thrust_cap)))
        return SANDProblem(self.model, [OperatingSpec(WIND, tsr=self.tsr, pitch_deg=PITCH)],
                           self.variables, "max_cp", cons, SolverSettings(a_max=a_max))

    def reference_thrust(self) -> float:
        """Thrust (N) of the reference blade at the design point (rotoropt's verified solve)."""
        return float(self.model.solve(WIND, self.rpm, PITCH).thrust)

    # re-analysis of a design in rotoropt
    def rotoropt_cp(self, chord, twist_deg) -> tuple[float, float]:
        """C_P and max a of a blade (interior chord, twist) by a fresh model's verified solve."""
        b = self.rotor.blade
        c = b.chord.copy()
        t = b.twist_deg.copy()
        c[self.idx] = chord
        t[self.idx] = twist_deg
        model = BEMTModel(self.rotor.with_blade(chord=c, twist_deg=t), options())
        r = model.solve(WIND, self.rpm, PITCH)
        a = r.stations.a[self.idx]
        return float(r.cp), float(a.max()), bool(r.converged and r.windmill)


# ----------------------------------------------------------------------- rotoropt


def run_rotoropt(case: Case, repeats: int = 1, variant: bool = False) -> dict:
    """Solve the design ``repeats`` times on the case's model; times of the first and the rest.

    The first solve also builds the model's CasADi functions (cached on the model), as a
    one-shot design does; later solves reuse them. ``variant``: solve once more without
    rotoropt's default bound a <= 0.5 (``SolverSettings(a_max=None)``).
    """
    walls, cpus, res = [], [], None
    for _ in range(max(1, repeats)):
        pr = case.problem()
        c0 = time.process_time()
        r = pr.solve()
        cpus.append(time.process_time() - c0)
        walls.append(r.solve_time)
        res = res or r
    cp_own, a_max, ok = case.rotoropt_cp(res.chord, res.twist_deg)
    chord_cap = next((c for c in res.constraints if c.kind == "max_chord"), None)
    again = walls[1:] or walls
    free = None
    if variant:
        f = case.problem(a_max=None).solve()
        cp_f, a_f, _ = case.rotoropt_cp(f.chord, f.twist_deg)
        free = dict(status=f.status, iterations=f.iterations, time=f.solve_time, cp=cp_f, a_max=a_f)
    return dict(N=case.n, n_int=case.idx.size, status=res.status, solver_status=res.solver_status,
                iterations=res.iterations, time=walls[0], cpu=cpus[0],
                time_again=float(np.median(again)), cpu_again=float(np.median(cpus[1:] or cpus)),
                n_again=len(walls) - 1, cp=float(res.cp[0]),
                cp_reanalysed=cp_own, a_max=a_max, reanalysis_ok=ok, chord=res.chord,
                twist_deg=res.twist_deg, chord_cap_active=bool(chord_cap and chord_cap.active),
                chord_cap_price=chord_cap.shadow_price if chord_cap else float("nan"),
                build=case.build_time, free=free)


def print_rotoropt_table(rows) -> None:
    print("\nrotoropt SAND (IPOPT), max C_P. 1st = the first solve on a new BEMTModel (builds its "
          "CasADi functions); again = median of the later solves on the same model; wall "
          "DesignResult.solve_time, end to end")
    print(f"{'N':>4} {'interior':>8} {'status':>8} {'iter':>5} {'1st s':>7} {'again s':>7} "
          f"{'CPU s':>6} {'ms/N':>6} {'us/(it N)':>9} {'C_P (NLP)':>10} {'C_P re-an.':>10} "
          f"{'max a':>6} {'cap':>4} {'setup s':>7}")
    for r in rows:
        t = r["time_again"]
        print(f"{r['N']:4d} {r['n_int']:8d} {r['status']:>8} {r['iterations']:5d} "
              f"{r['time']:7.2f} {t:7.2f} {r['cpu_again']:6.2f} {1e3 * t / r['N']:6.2f} "
              f"{1e6 * t / (r['N'] * max(r['iterations'], 1)):9.1f} {r['cp']:10.6f} "
              f"{r['cp_reanalysed']:10.6f} {r['a_max']:6.3f} "
              f"{'on' if r['chord_cap_active'] else 'off':>4} {r['build']:7.2f}")
    if len(rows) >= 2:
        n = np.array([r["N"] for r in rows], float)
        t = np.array([r["time_again"] for r in rows])
        t1 = np.array([r["time"] for r in rows])
        it = np.array([max(r["iterations"], 1) for r in rows], float)

        def slope(y):
            return np.polyfit(np.log(n), np.log(y), 1)[0]

        print(f"log-log slopes over N = {int(n[0])}..{int(n[-1])} (1.00 = linear): 'again' time "
              f"~ N^{slope(t):.2f}, 1st ~ N^{slope(t1):.2f}, time per iteration ~ "
              f"N^{slope(t / it):.2f}, iterations ~ N^{slope(it):.2f}")
    free = [r for r in rows if r.get("free")]
    if free:
        print("\nThe same without rotoropt's default bound a <= 0.5 (SolverSettings(a_max=None)); "
              "one solve on the same model (compare with 'again')")
        print(f"{'N':>4} {'status':>8} {'iter':>5} {'time s':>7} {'ms/N':>6} {'C_P':>10} "
              f"{'max a':>6} | {'dC_P vs a<=0.5':>14}")
        for r in free:
            f = r["free"]
            print(f"{r['N']:4d} {f['status']:>8} {f['iterations']:5d} {f['time']:7.2f} "
                  f"{1e3 * f['time'] / r['N']:6.2f} {f['cp']:10.6f} {f['a_max']:6.3f} | "
                  f"{f['cp'] - r['cp_reanalysed']:+14.2e}")
        if len(free) >= 2:
            n = np.array([r["N"] for r in free], float)
            t = np.array([r["free"]["time"] for r in free])
            print(f"time ~ N^{np.polyfit(np.log(n), np.log(t), 1)[0]:.2f} without the bound")
    print("ms/N and us/(it N) from 'again'; CPU = process time of 'again'; setup = BEMTModel(...) "
          "(polar fits), in no time column; cap = the chord cap is active; max a and C_P re-an. "
          "from a fresh model's verified analysis of the optimum.")


# ------------------------------------------------------------------------ CCBlade


def ccblade_module():
    try:
        from wisdem.ccblade.ccblade import CCAirfoil, CCBlade
    except Exception as exc:  # ImportError, or a broken compiled extension
        print(f"[wisdem's CCBlade is not available ({type(exc).__name__}: {exc}); skipping the "
              "nested SLSQP + CCBlade comparison. Install with `pip install wisdem`.]")
        return None
    return CCBlade, CCAirfoil


def ccairfoils(case: Case, CCAirfoil, smoothing: bool) -> list:
    """One CCAirfoil per interior station from rotoropt's fitted station polars."""
    from scipy.interpolate import RectBivariateSpline

    alpha = np.arange(-180.0, 180.0 + 1e-9, ALPHA_STEP_DEG)
    a = np.radians(alpha)
    out = []
    for i in case.idx:
        cl, cd = case.model.polars.evaluate(a, sections=np.full(a.size, i))
        af = CCAirfoil(alpha, [1e6], cl, cd)
        if not smoothing:
            # same construction as CCAirfoil's (cubic in α, linear in the duplicated Re),
            # interpolating instead of smoothing
            re = [1e1, 1e15]
            af.cl_spline = RectBivariateSpline(a, re, np.c_[cl, cl], kx=3, ky=1, s=0)
            af.cd_spline = RectBivariateSpline(a, re, np.c_[cd, cd], kx=3, ky=1, s=0)
        out.append(af)
    return out


def polar_mismatch(case: Case, afs) -> float:
    """Largest |ΔC_L| between CCBlade's airfoils and rotoropt's fit for α in −10..25°."""
    a = np.radians(np.linspace(-10.0, 25.0, 701))
    worst = 0.0
    for k, i in enumerate(case.idx):
        cl, _ = case.model.polars.evaluate(a, sections=np.full(a.size, i))
        worst = max(worst, float(np.max(np.abs(afs[k].cl_spline.ev(a, 1e6) - cl))))
    return worst


class Nested:
    """Max C_P by SLSQP over the control points, CCBlade with analytic gradients inside."""

    def __init__(self, case: Case, CCBlade, afs, thrust_cap: float | None = None) -> None:
        self.case = case
        self.thrust_cap = thrust_cap
        self.CCBlade = CCBlade
        self.afs = afs
        x = case.x
        self.Bc = bspline_basis(x, N_CTRL)
        self.Bt = bspline_basis(x, N_CTRL)
        # the same start, scaling and frozen root chord as rotoropt's _Distribution
        self.c0, *_ = np.linalg.lstsq(self.Bc, case.chord_ref, rcond=None)
        self.t0, *_ = np.linalg.lstsq(self.Bt, np.radians(case.twist_ref_deg), rcond=None)
        self.c_scale = float(np.max(np.abs(case.chord_ref)))
        self.t_scale = float(np.max(np.abs(np.radians(case.twist_ref_deg))))
        self.n_c = N_CTRL - 1  # the root chord control point is frozen
        self._cache = None
        self.n_eval = 0

    # design vector z (scaled) <-> control points
    def ctrl(self, z):
        c = np.concatenate([[self.c0[0]], z[:self.n_c] * self.c_scale])
        t = z[self.n_c:] * self.t_scale
        return c, t

    def z0(self):
        return np.concatenate([self.c0[1:] / self.c_scale, self.t0 / self.t_scale])

    def blade(self, z):
        c, t = self.ctrl(z)
        return self.Bc @ c, np.degrees(self.Bt @ t)

    def rotor(self, chord, twist_deg, derivatives):
        case = self.case
        r = case.rotor
        return self.CCBlade(case.x, chord, twist_deg, self.afs, r.hub_radius, r.tip_radius,
                            r.n_blades, case.model.rho, r.environment.mu, 0.0, 0.0, 0.0,
                            shearExp=0.0, hubHt=r.hub_height, nSector=1, tiploss=True,
                            hubloss=True, wakerotation=True, usecd=True, derivatives=derivatives)

    def cp(self, chord, twist_deg) -> float:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            out, _ = self.rotor(chord, twist_deg, False).evaluate([WIND], [self.case.rpm], [PITCH],
                                                                  coefficients=True)
        return float(out["CP"][0])

    def _eval(self, z):
        if self._cache is not None and np.array_equal(self._cache[0], z):
            return self._cache[1], self._cache[2]
        chord, twist = self.blade(z)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # CCBlade divides by the (zero) side force when it normalises dCY: harmless here
            warnings.simplefilter("ignore")
            out, d = self.rotor(chord, twist, True).evaluate([WIND], [self.case.rpm], [PITCH],
                                                             coefficients=True)
        self.n_eval += 1
        cp = float(out["CP"][0])
        grad = self._chain(d["dCP"])
        thrust = float(out["T"][0])
        grad_t = self._chain(d["dT"])
        self._cache = (z.copy(), cp, grad, thrust, grad_t)
        return cp, grad

    def _chain(self, dq) -> np.ndarray:
        """d(quantity)/dz from CCBlade's per-station derivatives (dtheta is per degree)."""
        dc = np.asarray(dq["dchord"])[0]  # per m
        dt = np.asarray(dq["dtheta"])[0]  # per degree of twist
        g_c = (dc @ self.Bc)[1:] * self.c_scale
        g_t = (dt @ self.Bt) * np.degrees(1.0) * self.t_scale
        return np.concatenate([g_c, g_t])

    def thrust(self, z):
        self._eval(z)
        return self._cache[3], self._cache[4]

    def objective(self, z):
        return -self._eval(z)[0]

    def gradient(self, z):
        return -self._eval(z)[1]

    def gradient_check(self, h: float = 1e-6) -> float:
        """Largest |analytic − central difference| / max |gradient| at the start."""
        z = self.z0()
        g = self.gradient(z)
        fd = np.zeros_like(g)
        for j in range(z.size):
            e = np.zeros_like(z)
            e[j] = h
            fd[j] = (self.objective(z + e) - self.objective(z - e)) / (2 * h)
        self._cache = None
        return float(np.max(np.abs(g - fd)) / np.max(np.abs(fd)))

    def solve(self, maxiter: int = 300, ftol: float = 1e-10) -> dict:
        from scipy.optimize import minimize

        nc = self.n_c
        lo_c, hi_c = self.case.variables.chord_bounds
        lo_t, hi_t = np.radians(self.case.variables.twist_bounds_deg)
        bounds = ([(lo_c / self.c_scale, hi_c / self.c_scale)] * nc
                  + [(lo_t / self.t_scale, hi_t / self.t_scale)] * N_CTRL)
        # chord <= cap at every interior station, scaled like rotoropt's: (cap − B c)/c_scale >= 0
        A = np.hstack([self.Bc[:, 1:], np.zeros((self.Bc.shape[0], N_CTRL))])
        fixed = self.Bc[:, 0] * self.c0[0]
        cap = self.case.max_chord
        cons = [dict(type="ineq", fun=lambda z: (cap - fixed - self.c_scale * (A @ z)) / self.c_scale,
                     jac=lambda z: -A)]
        if self.thrust_cap is not None:
            # thrust <= cap, scaled by the cap; CCBlade's analytic dT chained like dC_P
            tc = float(self.thrust_cap)
            cons.append(dict(type="ineq", fun=lambda z: (tc - self.thrust(z)[0]) / tc,
                             jac=lambda z: -self.thrust(z)[1] / tc))
        self._cache = None
        self.n_eval = 0
        w0, c0 = time.perf_counter(), time.process_time()
        res = minimize(self.objective, self.z0(), jac=self.gradient, method="SLSQP", bounds=bounds,
                       constraints=cons, options=dict(maxiter=maxiter, ftol=ftol))
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        chord, twist = self.blade(res.x)
        self._cache = None
        thrust_opt = self.thrust(res.x)[0]
        return dict(success=bool(res.success), message=str(res.message), nit=int(res.nit),
                    thrust=thrust_opt,
                    nfev=int(res.nfev), njev=int(res.njev), n_eval=self.n_eval, time=wall,
                    cpu=cpu, cp=-float(res.fun), chord=chord, twist_deg=twist,
                    max_chord=float(chord.max()))


def run_comparison(n: int, cc, smoothing: bool, repeats: int) -> dict:
    """Both optimisers on one case, in this process, their solves interleaved."""
    CCBlade, CCAirfoil = cc
    case = Case(n)
    afs = ccairfoils(case, CCAirfoil, smoothing)
    nested = Nested(case, CCBlade, afs)
    ref_rot = case.model.solve(WIND, case.rpm, PITCH).cp
    ref_ccb = nested.cp(case.chord_ref, case.twist_ref_deg)
    gcheck = nested.gradient_check()
    rot = run_rotoropt(case, 1)  # the first (one-shot) solve on a new model
    rot_again, ccb_runs = [], []
    for _ in range(max(1, repeats)):
        ccb_runs.append(nested.solve())
        pr = case.problem()
        c0 = time.process_time()
        r = pr.solve()
        rot_again.append((r.solve_time, time.process_time() - c0))
    ccb = ccb_runs[0]
    ccb_time = float(np.median([c["time"] for c in ccb_runs]))
    ccb_cpu = float(np.median([c["cpu"] for c in ccb_runs]))
    rot["time_again"] = float(np.median([t for t, _ in rot_again]))
    rot["cpu_again"] = float(np.median([c for _, c in rot_again]))
    rot["n_again"] = len(rot_again)
    cp_ccb_own = nested.cp(ccb["chord"], ccb["twist_deg"])
    cp_rot_in_ccb = nested.cp(rot["chord"], rot["twist_deg"])
    cp_ccb_in_rot, a_ccb, ok_ccb = case.rotoropt_cp(ccb["chord"], ccb["twist_deg"])
    return dict(N=n, rot=rot, ccb=ccb, ccb_time=ccb_time, ccb_cpu=ccb_cpu, repeats=len(ccb_runs),
                ref_rot=float(ref_rot), ref_ccb=ref_ccb, dcl=polar_mismatch(case, afs),
                gcheck=gcheck, cp_ccb_own=cp_ccb_own, cp_rot_in_ccb=cp_rot_in_ccb,
                cp_ccb_in_rot=cp_ccb_in_rot, a_ccb=a_ccb, ok_ccb=ok_ccb,
                d_chord=float(np.max(np.abs(ccb["chord"] - rot["chord"]))),
                d_twist=float(np.max(np.abs(ccb["twist_deg"] - rot["twist_deg"]))))


def print_comparison(rows, smoothing: bool) -> None:
    print("\nNested CCBlade + SLSQP vs rotoropt SAND: same problem, same process, solves interleaved")
    print(f"polars: rotoropt's station fits tabulated every {ALPHA_STEP_DEG} deg, CCAirfoil "
          + ("with its own smoothing splines" if smoothing else "with interpolating splines (s=0)"))
    for c in rows:
        r, s = c["rot"], c["ccb"]
        print(f"\nN = {c['N']} ({r['n_int']} interior stations); times: rotoropt 1st solve, and "
              f"medians of {c['repeats']} solves each")
        print(f"  check: reference blade C_P rotoropt {c['ref_rot']:.6f}, CCBlade {c['ref_ccb']:.6f} "
              f"(diff {c['ref_ccb'] - c['ref_rot']:+.1e}); max |dC_L| of the polars in -10..25 deg "
              f"{c['dcl']:.1e}; CCBlade gradient vs central differences {c['gcheck']:.1e} (rel.)")
        print(f"  {'':22} {'1st s':>6} {'time s':>7} {'CPU s':>6} {'iter':>5} {'evals':>6} "
              f"{'C_P own':>9} {'C_P other':>9} {'max a':>6}  status")
        print(f"  {'rotoropt SAND (IPOPT)':22} {r['time']:6.2f} {r['time_again']:7.2f} "
              f"{r['cpu_again']:6.2f} {r['iterations']:5d} {'':>6} {r['cp_reanalysed']:9.6f} "
              f"{c['cp_rot_in_ccb']:9.6f} {r['a_max']:6.3f}  {r['status']} ({r['solver_status']})")
        print(f"  {'CCBlade + SLSQP':22} {s['time']:6.2f} {c['ccb_time']:7.2f} {c['ccb_cpu']:6.2f} "
              f"{s['nit']:5d} {s['n_eval']:6d} {c['cp_ccb_own']:9.6f} {c['cp_ccb_in_rot']:9.6f} "
              f"{c['a_ccb']:6.3f}  {'success' if s['success'] else 'FAILED'} ({s['message']})")
        print(f"  ratio CCBlade+SLSQP / rotoropt (medians): wall {c['ccb_time'] / r['time_again']:.1f}x, "
              f"CPU {c['ccb_cpu'] / r['cpu_again']:.1f}x; against rotoropt's 1st solve "
              f"{c['ccb_time'] / r['time']:.1f}x")
        print(f"  C_P: rotoropt optimum {r['cp_reanalysed']:.6f} (rotoropt) / "
              f"{c['cp_rot_in_ccb']:.6f} (CCBlade); CCBlade optimum {c['cp_ccb_own']:.6f} "
              f"(CCBlade) / {c['cp_ccb_in_rot']:.6f} (rotoropt)")
        print(f"       rotoropt optimum - CCBlade optimum: {r['cp_reanalysed'] - c['cp_ccb_in_rot']:+.1e} "
              f"(both in rotoropt), {c['cp_rot_in_ccb'] - c['cp_ccb_own']:+.1e} (both in CCBlade)")
        if r["a_max"] > SolverSettings.a_max - 1e-4:
            print(f"  NOTE: rotoropt's default bound a <= {SolverSettings.a_max} binds at this N; SLSQP "
                  "has no such bound, so the two optima are not of the same problem")
        print(f"  designs differ by max |d chord| {c['d_chord']:.4f} m, max |d twist| "
              f"{c['d_twist']:.4f} deg; max chord SLSQP {s['max_chord']:.4f} m, rotoropt "
              f"{r['chord'].max():.4f} m")
    print("\nC_P own = the optimum re-analysed by its own code (rotoropt: fresh BEMTModel, "
          "verified solve); C_P other = the same blade in the other code.")


# ------------------------------------------------------------- the aim's case


def rotoropt_design(case: Case, thrust_cap: float | None, cpu: list | None = None):
    """One design solve as a user makes it: a new SANDProblem, solved; (result, wall s).

    ``cpu``, if given, gets the process CPU time of the solve appended.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    r = case.problem(thrust_cap=thrust_cap).solve()
    if cpu is not None:
        cpu.append(time.process_time() - c0)
    return r, time.perf_counter() - t0


def aim_design(n: int, cc, *, rounds: int = 3, thrust_fraction: float | None = 0.8,
               seed: int = 12345, solves_per_round: int = 5) -> dict:
    """The aim's design case: rotoropt SAND against CCBlade + SLSQP in interleaved rounds.

    Thrust <= ``thrust_fraction`` x the reference blade's thrust at the design point
    (rotoropt's verified solve of the reference blade gives the one number both codes
    use). rotoropt's first solve on a new model (symbolic build, compile or cache load,
    solve) is timed on its own; each round then times ``solves_per_round`` rotoropt
    re-solves and one SLSQP run, in a shuffled order, and each code's time is the median
    of its runs. One SLSQP run takes ~10 s, a re-solve ~0.1 s: on a shared machine whose
    speed drifts by up to 2x within a minute, one re-solve per round samples a moment,
    several sample the round. C_P of both optima is printed in both codes.
    """
    CCBlade, CCAirfoil = cc
    case = Case(n)
    cap = None if thrust_fraction is None else thrust_fraction * case.reference_thrust()
    afs = ccairfoils(case, CCAirfoil, False)
    nested = Nested(case, CCBlade, afs, thrust_cap=cap)
    c0 = common.compile_stats()
    first, t_first = rotoropt_design(case, cap)
    compile_first = common.stats_delta(c0, common.compile_stats())
    rng = np.random.default_rng(seed)
    t_rot, t_ccb, rot, ccb = [], [], first, None
    cpu_rot, cpu_ccb = [], []
    la0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    for _ in range(max(1, rounds)):
        for k in rng.permutation(2):
            if k == 0:
                for _ in range(max(1, solves_per_round)):
                    rot, t = rotoropt_design(case, cap, cpu_rot)
                    t_rot.append(t)
            else:
                ccb = nested.solve()
                t_ccb.append(ccb["time"])
                cpu_ccb.append(ccb["cpu"])
    la1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    cp_rot_own, a_rot, ok_rot = case.rotoropt_cp(rot.chord, rot.twist_deg)
    cp_ccb_own = nested.cp(ccb["chord"], ccb["twist_deg"])
    cp_rot_in_ccb = nested.cp(rot.chord, rot.twist_deg)
    cp_ccb_in_rot, a_ccb, _ = case.rotoropt_cp(ccb["chord"], ccb["twist_deg"])
    tr, tc = float(np.median(t_rot)), float(np.median(t_ccb))
    return dict(N=n, n_int=int(case.idx.size), thrust_cap=cap, thrust_fraction=thrust_fraction,
                status=rot.status, iterations=int(rot.iterations), first=t_first,
                first_build_time=float(first.build_time),
                compile_first=compile_first, rotoropt=tr, ccblade=tc, ratio=tc / tr,
                cpu_rotoropt=float(np.median(cpu_rot)), cpu_ccblade=float(np.median(cpu_ccb)),
                rounds=len(t_ccb), rotoropt_runs=len(t_rot), load=(la0, la1),
                slsqp_success=ccb["success"],
                slsqp_message=ccb["message"], slsqp_iterations=ccb["nit"],
                ccblade_evals=ccb["n_eval"], cp_rot_own=cp_rot_own, cp_ccb_own=cp_ccb_own,
                cp_rot_in_ccb=cp_rot_in_ccb, cp_ccb_in_rot=cp_ccb_in_rot,
                thrust_rot=float(rot.thrust[0]), thrust_ccb=float(ccb["thrust"]),
                a_max_rot=a_rot, a_max_ccb=a_ccb, reanalysis_ok=ok_rot)


def print_aim_design(d: dict) -> None:
    cap = ("no thrust cap" if d["thrust_cap"] is None else
           f"thrust <= {d['thrust_fraction']:g} x reference = {d['thrust_cap'] / 1e3:.1f} kN")
    print(f"\nDesign, N = {d['N']} ({d['n_int']} interior stations), {cap}")
    print(f"  rotoropt build: first solve on a new model {d['first']:.2f} s (the symbolic build, "
          f"then {common.describe_compile(d['compile_first'])})")
    print(f"  rotoropt SAND re-solve {d['rotoropt']:.3f} s ({d['status']}, {d['iterations']} "
          f"IPOPT iterations); CCBlade + SLSQP {d['ccblade']:.3f} s ({d['slsqp_iterations']} "
          f"iterations, {d['ccblade_evals']} CCBlade evaluations with gradients, "
          f"{'success' if d['slsqp_success'] else 'FAILED: ' + d['slsqp_message']}); ratio "
          f"{d['ratio']:.1f}x  [load {d['load'][0]:.1f} -> {d['load'][1]:.1f}, {d['rounds']} "
          f"interleaved rounds, medians of {d['rotoropt_runs']} re-solves and "
          f"{d['rounds']} SLSQP runs]")
    print(f"  process CPU time: rotoropt {d['cpu_rotoropt']:.3f} s, CCBlade + SLSQP "
          f"{d['cpu_ccblade']:.3f} s, ratio {d['cpu_ccblade'] / d['cpu_rotoropt']:.1f}x (less "
          "sensitive to the machine's load than wall time)")
    print(f"  C_P: rotoropt optimum {d['cp_rot_own']:.6f} (rotoropt) / {d['cp_rot_in_ccb']:.6f} "
          f"(CCBlade); CCBlade optimum {d['cp_ccb_own']:.6f} (CCBlade) / "
          f"{d['cp_ccb_in_rot']:.6f} (rotoropt); thrust rotoropt {d['thrust_rot'] / 1e3:.1f} kN, "
          f"CCBlade {d['thrust_ccb'] / 1e3:.1f} kN; max a {d['a_max_rot']:.3f} / {d['a_max_ccb']:.3f}")


def sweep(sizes, *, repeats: int = 2, thrust_fraction: float | None = 0.8,
          seed: int = 12345) -> dict:
    """rotoropt's design at each N: first solve, median re-solve, iterations; fitted exponents.

    Every size's first solve (build, compile or cache load) comes first; the re-solves are
    then timed in ``repeats`` rounds of one re-solve per size, in a shuffled order per round,
    so that all sizes share the machine's load of the same minutes (timed one size after
    the other, a slow minute at one end of the range tilts the fitted exponent).
    """
    cases = []
    for n in sizes:
        case = Case(n)
        cap = None if thrust_fraction is None else thrust_fraction * case.reference_thrust()
        first, t_first = rotoropt_design(case, cap)
        cases.append((n, case, cap, first, t_first))
        print(f"  N={n:4d}: first solve {t_first:.2f} s ({first.status})", flush=True)
    times: list[list[float]] = [[] for _ in cases]
    last = [first for *_, first, _t in cases]
    rng = np.random.default_rng(seed)
    for _ in range(max(1, repeats)):
        for i in rng.permutation(len(cases)):
            _n, case, cap, _f, _t = cases[i]
            last[i], t = rotoropt_design(case, cap)
            times[i].append(t)
    rows = []
    for (n, _case, _cap, _first, t_first), ts, r in zip(cases, times, last):
        t = float(np.median(ts))
        rows.append(dict(N=n, first=t_first, time=t, times=[float(v) for v in ts],
                         iterations=int(r.iterations), status=r.status, cp=float(r.cp[0]),
                         setup=float(r.build_time)))
        print(f"  N={n:4d}: {r.status}, {r.iterations} iterations, re-solve {t:.3f} s (median "
              f"of {len(ts)}, range {min(ts):.3f}-{max(ts):.3f}; of it set-up before IPOPT "
              f"{r.build_time:.3f} s), C_P {float(r.cp[0]):.6f}", flush=True)
    out = dict(rows=rows, exponent=None, exponent_iterations=None, exponent_per_iteration=None)
    if len(rows) >= 2:
        nn = np.log([r["N"] for r in rows])
        tt = np.array([r["time"] for r in rows])
        it = np.array([max(r["iterations"], 1) for r in rows], float)
        out["exponent"] = float(np.polyfit(nn, np.log(tt), 1)[0])
        out["exponent_iterations"] = float(np.polyfit(nn, np.log(it), 1)[0])
        out["exponent_per_iteration"] = float(np.polyfit(nn, np.log(tt / it), 1)[0])
        print(f"  log-log least squares over N = {rows[0]['N']}..{rows[-1]['N']}: re-solve time "
              f"~ N^{out['exponent']:.2f}, iterations ~ N^{out['exponent_iterations']:.2f}, "
              f"time per iteration ~ N^{out['exponent_per_iteration']:.2f}")
    return out


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES),
                    help="station counts of the rotoropt sweep (default: %(default)s)")
    ap.add_argument("--ccblade-sizes", type=int, nargs="*", default=list(CCBLADE_SIZES),
                    help="station counts of the CCBlade + SLSQP comparison (default: %(default)s)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="solves per timing, medians reported (default: %(default)s)")
    ap.add_argument("--quick", action="store_true", help="N = 25, 50 only, 2 repeats")
    ap.add_argument("--no-ccblade", action="store_true", help="skip the CCBlade comparison")
    ap.add_argument("--no-variant", action="store_true",
                    help="skip the sweep without rotoropt's default a <= 0.5 bound")
    ap.add_argument("--ccairfoil-smoothing", action="store_true",
                    help="keep CCAirfoil's smoothing splines (default: interpolating, s = 0)")
    args = ap.parse_args(argv)
    sizes = [25, 50] if args.quick else args.sizes
    repeats = 2 if args.quick else args.repeats
    import casadi

    print(f"rotoropt design benchmark, {_dt.date.today().isoformat()}, python "
          f"{platform.python_version()}, casadi {casadi.__version__}, {platform.machine()}, "
          f"load average {os.getloadavg()[0]:.2f} at start")
    print(f"{TURBINE}, wind {WIND} m/s, pitch {PITCH} deg, {N_CTRL} chord + {N_CTRL} twist "
          "control points (root chord frozen), chord <= reference max chord")
    print("model: precone 0, tilt 0, shear 0, no precurve (one azimuth sector), Prandtl tip + hub, "
          "Buhl, drag in the induction")

    hr("1. rotoropt SAND: time against the station count")
    rows = []
    for n in sizes:
        case = Case(n)
        if n == sizes[0]:
            print(f"design TSR {case.tsr:g} (windIO control.optimal_tsr), {case.rpm:.4f} rpm, "
                  f"R = {case.model.rotor_radius:g} m; {repeats} solves per N")
        row = run_rotoropt(case, repeats, variant=not args.no_variant)
        rows.append(row)
        print(f"  N={n:4d}: {row['status']}, {row['iterations']} iterations, 1st {row['time']:.2f} s, "
              f"again {row['time_again']:.2f} s, C_P {row['cp']:.6f}", flush=True)
    print_rotoropt_table(rows)

    hr("2. The same problem nested: CCBlade inside scipy SLSQP")
    cc = None if args.no_ccblade else ccblade_module()
    if args.no_ccblade:
        print("[--no-ccblade: skipped]")
    comp = []
    if cc is not None:
        for n in args.ccblade_sizes:
            comp.append(run_comparison(n, cc, args.ccairfoil_smoothing, repeats))
            print(f"  N={n}: done", flush=True)
        print_comparison(comp, args.ccairfoil_smoothing)

    hr("Summary (wall times in s; C_P re-analysed by the optimiser's own code)")
    print(f"{'N':>4} {'SAND 1st':>8} {'again':>6} {'iter':>5} {'C_P':>9} {'ms/N':>6} | "
          f"{'SAND':>6} {'SLSQP':>6} {'iter':>5} {'C_P':>9} {'ratio':>6}")
    by_n = {c["N"]: c for c in comp}
    for r in rows:
        line = (f"{r['N']:4d} {r['time']:8.2f} {r['time_again']:6.2f} {r['iterations']:5d} "
                f"{r['cp_reanalysed']:9.6f} {1e3 * r['time_again'] / r['N']:6.2f} |")
        c = by_n.pop(r["N"], None)
        if c:
            line += (f" {c['rot']['time_again']:6.2f} {c['ccb_time']:6.2f} {c['ccb']['nit']:5d} "
                     f"{c['cp_ccb_own']:9.6f} {c['ccb_time'] / c['rot']['time_again']:6.1f}")
        print(line)
    for n, c in by_n.items():
        print(f"{n:4d} {'':>36} | {c['rot']['time_again']:6.2f} {c['ccb_time']:6.2f} "
              f"{c['ccb']['nit']:5d} {c['cp_ccb_own']:9.6f} {c['ccb_time'] / c['rot']['time_again']:6.1f}")
    if comp:
        print("left: the sweep of section 1; right: section 2, medians of solves interleaved in one "
              "process; ratio = SLSQP / SAND")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
