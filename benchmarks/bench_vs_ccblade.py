"""rotoropt against CCBlade (``wisdem.ccblade``): speed and agreement on the same rotors.

Run ``python benchmarks/bench_vs_ccblade.py`` (``--quick`` for a 1-minute version,
``--help`` for the options). Without wisdem it runs the rotoropt parts and says what
it skipped. It prints

1. timings for N = 17, 50, 100, 200 stations of the NREL 5-MW blade (CCBlade's example
   settings: precone 2.5°, tilt 5°, shear 0.2, hub height 90 m, 4 azimuth sectors): one
   operating point (cold and warm-started), the float reference solve, a 26 x 36 ROSCO
   C_P surface at 10 m/s, the same in CCBlade, and the ratios CCBlade / rotoropt; the
   count of surface points whose roots were verified, and the largest |Δφ| of a random
   subset re-solved by the full float bracketing;
2. agreement with CCBlade on the NREL 5-MW operating schedule, (a) flat and (b) with
   the example settings, for rotoropt's own polar fit and for variants that isolate the
   polar fit (CCBlade's smoothed splines fed to rotoropt, C_L or C_D only, rotoropt
   smoothing); and both codes against the schedule's reference P, T, Q;
3. the IEA-15-240-RWT 50-node AeroDyn blade at a few operating points in both codes.

Benchmarks, not tests: no time is asserted. Timings are medians in one process; compare
ratios, not absolute times, across runs (shared 2-core machines vary up to 2x).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_operating_point as bop  # noqa: E402
import common  # noqa: E402

#: the reference thrust of CCBlade's test includes the rotor weight component (see its test)
WEIGHT_THRUST_KN = 110.0 * 9.81 * np.sin(np.radians(5.0))


def hr(title: str) -> None:
    print(f"\n{'=' * 100}\n{title}\n{'=' * 100}", flush=True)


# ------------------------------------------------------------------------- set-up


class Case:
    """The NREL 5-MW airfoils in both codes (built once)."""

    def __init__(self, cc) -> None:
        self.st0 = common.nrel5mw_stations()
        self.raf = common.rotoropt_airfoils(self.st0.files)
        self.tables = {nm: common.read_v13_like_airfoilprep(p) for nm, p in self.st0.files.items()}
        self.cc = cc
        self.afs = common.ccairfoils(self.tables, cc[1]) if cc else None

    def check_tables(self) -> str:
        same = []
        for nm, t in self.tables.items():
            r = common.tables_from_rotoropt(self.raf[nm])
            same.append(t.alpha.size == r.alpha.size and np.array_equal(t.alpha, r.alpha)
                        and np.array_equal(t.cl, r.cl) and np.array_equal(t.cd, r.cd))
        dropped = {nm: t.dropped for nm, t in self.tables.items() if t.dropped}
        return (f"the airfoilprep-style reader and rotoropt's read_aerodyn_polar give "
                f"{'identical' if all(same) else 'DIFFERENT'} tables for all "
                f"{len(self.tables)} airfoils; duplicate α rows dropped: {dropped or 'none'}")

    def ccblade(self, n: int, example: bool, **over):
        kw = bop.settings(example)
        kw.update(over)
        n_sector = kw.pop("n_sector", 4)
        return common.ccblade_rotor(common.resample(self.st0, n), afs=self.afs, CCBlade=self.cc[0],
                                    n_sector=n_sector, **kw)

    def rotoropt(self, n: int, example: bool, airfoils=None, smoothing: float = 0.0):
        return bop.nrel5mw_model(n, example=example, airfoils=airfoils or self.raf,
                                 smoothing=smoothing)[0]

    # polar variants that isolate the fit
    def variants(self, cl_from: str, cd_from: str):
        """rotoropt Airfoils with C_L and C_D each from ``"rotoropt"``'s fit or ``"ccblade"``'s."""
        from rotoropt.polars.table import Airfoil, Polar

        alpha = np.arange(-180.0, 180.0 + 1e-9, 0.25)
        a = np.radians(alpha)
        own = self.rotoropt(17, False).polars  # rotoropt's own fit, one section per station
        out = {}
        for nm in self.raf:
            if nm not in own.labels:
                continue
            j = own.labels.index(nm)
            cl_r, cd_r = own.evaluate(a, sections=np.full(a.size, j))
            cl_c = self.afs[nm].cl_spline.ev(a, 1e6)
            cd_c = self.afs[nm].cd_spline.ev(a, 1e6)
            cl = cl_c if cl_from == "ccblade" else cl_r
            cd = cd_c if cd_from == "ccblade" else cd_r
            out[nm] = Airfoil(nm, (Polar(alpha, cl, np.maximum(cd, 1e-4), re=1e6,
                                         source=f"{nm}: C_L {cl_from}, C_D {cd_from}"),))
        return out


# ------------------------------------------------------------------------ timings


def ccblade_surface(rotor, tsr, pitch, wind):
    """ROSCO/WISDEM style: one ``evaluate`` per grid point."""
    cp = np.zeros((tsr.size, pitch.size))
    t0 = time.perf_counter()
    for i, lam in enumerate(tsr):
        rpm = lam * wind / rotor.rotorR / common.RPM
        for j, th in enumerate(pitch):
            out, _ = rotor.evaluate([wind], [rpm], [th], coefficients=True)
            cp[i, j] = out["CP"][0]
    return cp, time.perf_counter() - t0


def timings(case: Case, sizes, surface_sizes, repeats: int, n_recheck: int, summary: dict):
    hr("1. Timings: NREL 5-MW, CCBlade example settings (precone 2.5, tilt 5, shear 0.2, "
       "4 sectors)")
    U, tsr, pitch = bop.POINT["U"], bop.POINT["tsr"], bop.POINT["pitch"]
    print(f"one point: U = {U} m/s, TSR {tsr}, pitch {pitch}°; surface: TSR "
          f"{bop.ROSCO_TSR[0]:g}..{bop.ROSCO_TSR[-1]:g} step 0.5 x pitch {bop.ROSCO_PITCH[0]:g}.."
          f"{bop.ROSCO_PITCH[-1]:g} step 1 ({bop.ROSCO_TSR.size * bop.ROSCO_PITCH.size} points) at "
          f"{bop.SURFACE_WIND} m/s")
    print("rotoropt: build = BEMTModel(...) (polar fits); 1st = first solve (builds the CasADi "
          "functions); cold = Newton from a = 1/3; warm = from the neighbouring point's φ "
          "(pitch + 1°); ref = float bracketing reference.solve_phi alone. Medians of "
          f"{repeats} repeats; surfaces solved once.")
    rows = []
    for n in sizes:
        load0 = common.load_average()
        model, build = bop.nrel5mw_model(n, example=True, airfoils=case.raf)
        extra = {}
        if case.cc:
            ccr = case.ccblade(n, True)
            rpm = bop.point_rpm(ccr.rotorR)
            extra["ccb_point"] = partial(common.ccblade_point, ccr, U, rpm, pitch)
        t = bop.time_point(model, repeats=repeats, extra=extra)
        row = dict(N=n, build=build, first=t["first"], cold=t["cold"], warm=t["warm"],
                   reference=t["reference"], cp=t["result"].cp)
        if case.cc:
            row["ccb_point"] = t["ccb_point"]
            row["ccb_cp"] = common.ccblade_point(ccr, U, rpm, pitch)["CP"]
        if n in surface_sizes:
            s = bop.time_surface(model)
            chk = bop.recheck(model, s["records"], n_recheck)
            row.update(surface=s["time"], verified=s["verified"], n_points=s["n"],
                       not_windmill=s["not_windmill"],
                       not_converged=s["not_converged"], recheck_k=chk["k"],
                       max_dphi=chk["max_dphi"], region_mismatch=chk["region_mismatch"])
            surf = s["surface"]
            if case.cc:
                cp_c, t_c = ccblade_surface(ccr, bop.ROSCO_TSR, bop.ROSCO_PITCH, bop.SURFACE_WIND)
                row["ccb_surface"] = t_c
                ok = surf.windmill & (cp_c > 0) & (surf.cp > 0)
                d = np.abs(surf.cp - cp_c)
                row["surf_max_dcp"] = float(d[ok].max())
                k = np.unravel_index(np.argmax(np.where(ok, d, -1.0)), d.shape)
                row["surf_max_dcp_at"] = (float(bop.ROSCO_TSR[k[0]]), float(bop.ROSCO_PITCH[k[1]]),
                                          float(surf.cp[k]), float(cp_c[k]))
                i, j = np.unravel_index(np.argmax(surf.cp), surf.cp.shape)
                ic, jc = np.unravel_index(np.argmax(cp_c), cp_c.shape)
                row["cpmax"] = (float(surf.cp[i, j]), float(bop.ROSCO_TSR[i]), float(bop.ROSCO_PITCH[j]))
                row["ccb_cpmax"] = (float(cp_c[ic, jc]), float(bop.ROSCO_TSR[ic]),
                                    float(bop.ROSCO_PITCH[jc]))
        row["load"] = (load0, common.load_average())
        rows.append(row)
        _print_timing_row(row)
    summary["timings"] = rows
    _print_timing_table(rows)


def _print_timing_row(r) -> None:
    msg = (f"  N={r['N']:3d} done: rotoropt cold {1e3 * r['cold']:.2f} ms, warm "
           f"{1e3 * r['warm']:.2f} ms, ref {1e3 * r['reference']:.2f} ms")
    if "ccb_point" in r:
        msg += f"; CCBlade {1e3 * r['ccb_point']:.2f} ms"
    if "surface" in r:
        msg += f"; surfaces rotoropt {r['surface']:.1f} s"
        if "ccb_surface" in r:
            msg += f", CCBlade {r['ccb_surface']:.1f} s"
    if r.get("load") and None not in r["load"]:
        msg += f"  [1-min load average {r['load'][0]:.1f} -> {r['load'][1]:.1f} on {os.cpu_count()} CPUs]"
    print(msg, flush=True)


def _print_timing_table(rows) -> None:
    print("\nTimes (ms for a point, s for a surface); ratio = CCBlade time / rotoropt time")
    head = (f"{'N':>4} {'build s':>7} {'1st ms':>7} {'cold':>7} {'warm':>7} {'ref':>7} "
            f"{'CCBlade':>8} {'x cold':>6} {'x warm':>6} {'x ref':>6} | {'surf s':>7} "
            f"{'CCB s':>7} {'x surf':>6}")
    print(head)
    for r in rows:
        c = r.get("ccb_point")
        line = (f"{r['N']:4d} {r['build']:7.3f} {1e3 * r['first']:7.1f} {1e3 * r['cold']:7.2f} "
                f"{1e3 * r['warm']:7.2f} {1e3 * r['reference']:7.2f} ")
        if c:
            line += (f"{1e3 * c:8.2f} {c / r['cold']:6.1f} {c / r['warm']:6.1f} "
                     f"{c / r['reference']:6.1f} | ")
        else:
            line += f"{'-':>8} {'-':>6} {'-':>6} {'-':>6} | "
        if "surface" in r:
            line += f"{r['surface']:7.2f} "
            if "ccb_surface" in r:
                line += f"{r['ccb_surface']:7.2f} {r['ccb_surface'] / r['surface']:6.1f}"
        print(line)
    print("\nSurface verification (from the result flags: a point is verified when it is converged "
          "and on the windmill branch; solve_many sets them only after the float residual and the "
          "largest-root check, or after re-solving the point by bracketing)")
    for r in rows:
        if "surface" not in r:
            continue
        line = (f"  N={r['N']:3d}: {r['verified']}/{r['n_points']} points verified; "
                f"{r['not_windmill']} not all-windmill, {r['not_converged']} with a "
                f"no-root station; re-solved {r['recheck_k']} random points by full bracketing: "
                f"max |Δφ| = {r['max_dphi']:.1e} rad, region mismatches {r['region_mismatch']}")
        print(line)
        if "surf_max_dcp" in r:
            at = r["surf_max_dcp_at"]
            print(f"         C_P surface vs CCBlade: max |ΔC_P| = {r['surf_max_dcp']:.4f} at TSR "
                  f"{at[0]:g}, pitch {at[1]:g}° ({at[2]:.4f} vs {at[3]:.4f}; windmill points with "
                  f"C_P > 0 in both); C_P,max rotoropt {r['cpmax'][0]:.4f} at "
                  f"TSR {r['cpmax'][1]:g}, pitch {r['cpmax'][2]:g}° / CCBlade {r['ccb_cpmax'][0]:.4f} "
                  f"at TSR {r['ccb_cpmax'][1]:g}, pitch {r['ccb_cpmax'][2]:g}°")


def flat_point_timings(case: Case, sizes, repeats: int, summary: dict) -> None:
    print("\nOne point, flat rotor (no precone/tilt/shear: 1 sector in both codes)")
    print(f"{'N':>4} {'cold ms':>8} {'warm ms':>8} {'ref ms':>8} {'CCBlade ms':>10} {'x cold':>7}")
    out = []
    for n in sizes:
        model = case.rotoropt(n, False)
        extra = {}
        if case.cc:
            ccr = case.ccblade(n, False)
            extra["ccb_point"] = partial(common.ccblade_point, ccr, 10.0, bop.point_rpm(ccr.rotorR),
                                         0.0)
        t = bop.time_point(model, repeats=repeats, extra=extra)
        row = dict(N=n, cold=t["cold"], warm=t["warm"], reference=t["reference"])
        line = f"{n:4d} {1e3 * t['cold']:8.2f} {1e3 * t['warm']:8.2f} {1e3 * t['reference']:8.2f}"
        if case.cc:
            c = t["ccb_point"]
            row["ccb_point"] = c
            line += f" {1e3 * c:10.2f} {c / t['cold']:7.1f}"
        print(line, flush=True)
        out.append(row)
    summary["flat_point_timings"] = out


# ---------------------------------------------------------------------- agreement


def schedule():
    path = common.shared("nrel5mw", "operating_schedule.csv")
    d = np.genfromtxt(path, delimiter=",", names=True)
    return d


def solve_schedule(model, sched):
    res = [model.solve(float(u), float(w), float(p))
           for u, w, p in zip(sched["U_mps"], sched["rotor_speed_rpm"], sched["pitch_deg"])]
    return dict(CP=np.array([r.cp for r in res]), CT=np.array([r.ct for r in res]),
                P=np.array([r.power for r in res]), T=np.array([r.thrust for r in res]),
                Q=np.array([r.torque for r in res]),
                flags=(sum(not r.converged for r in res), sum(not r.windmill for r in res),
                       sum(r.fallback for r in res)))


def ccblade_schedule(rotor, sched):
    out, _ = rotor.evaluate(sched["U_mps"], sched["rotor_speed_rpm"], sched["pitch_deg"],
                            coefficients=True)
    return {k: np.asarray(out[k]) for k in ("CP", "CT", "P", "T", "Q")}


def rel(a, b):
    return 100.0 * (a - b) / np.abs(b)


def agreement(case: Case, smoothing_values, summary: dict) -> None:
    hr("2. Agreement on the NREL 5-MW operating schedule (17 CCBlade stations)")
    sched = schedule()
    U = sched["U_mps"]
    if not case.cc:
        print("[CCBlade not available: rotoropt vs the reference P/T only]")
    summary["agreement"] = {}
    for example in (False, True):
        label = ("(b) CCBlade example settings: precone 2.5, tilt 5, shear 0.2, hub 90 m, 4 sectors"
                 if example else "(a) flat: no precone, tilt or shear (1 sector)")
        print(f"\n{label}")
        model = case.rotoropt(17, example)
        r = solve_schedule(model, sched)
        if r["flags"] != (0, 0, 0):
            print(f"  rotoropt flags: {r['flags'][0]} not converged, {r['flags'][1]} not windmill, "
                  f"{r['flags'][2]} fallbacks")
        block = dict(rotoropt={k: v.tolist() for k, v in r.items() if k != "flags"})
        if case.cc:
            c = ccblade_schedule(case.ccblade(17, example), sched)
            block["ccblade"] = {k: v.tolist() for k, v in c.items()}
            print(f"{'U':>4} {'rpm':>6} {'pitch':>6} | {'CP rot':>7} {'CP CCB':>7} {'dCP %':>6} | "
                  f"{'CT rot':>6} {'CT CCB':>6} {'dCT %':>6} | {'P rot kW':>8} {'P CCB kW':>8} | "
                  f"{'T rot kN':>8} {'T CCB kN':>8}")
            for i in range(U.size):
                print(f"{U[i]:4.0f} {sched['rotor_speed_rpm'][i]:6.3f} {sched['pitch_deg'][i]:6.2f} | "
                      f"{r['CP'][i]:7.4f} {c['CP'][i]:7.4f} {rel(r['CP'][i], c['CP'][i]):6.2f} | "
                      f"{r['CT'][i]:6.4f} {c['CT'][i]:6.4f} {rel(r['CT'][i], c['CT'][i]):6.2f} | "
                      f"{r['P'][i] / 1e3:8.1f} {c['P'][i] / 1e3:8.1f} | "
                      f"{r['T'][i] / 1e3:8.1f} {c['T'][i] / 1e3:8.1f}")
            print("  Isolating the polar fit (rotoropt variant vs CCBlade over the 23 points; "
                  "max |Δ| % of CCBlade, and max |ΔP| kW, |ΔT| kN):")
            variants = [("rotoropt's own fit (interpolating C² spline of the tables)", None, 0.0),
                        ("CCBlade's smoothed splines for C_L and C_D", ("ccblade", "ccblade"), 0.0),
                        ("CCBlade's C_L spline, rotoropt's C_D", ("ccblade", "rotoropt"), 0.0),
                        ("rotoropt's C_L, CCBlade's C_D spline", ("rotoropt", "ccblade"), 0.0)]
            variants += [(f"rotoropt PolarOptions(smoothing={lam:g})", None, lam)
                         for lam in smoothing_values]
            vs = []
            for name, src, lam in variants:
                if src is None and lam == 0.0:
                    rv = r
                else:
                    afs = case.variants(*src) if src else None
                    rv = solve_schedule(case.rotoropt(17, example, airfoils=afs, smoothing=lam), sched)
                d = {k: float(np.max(np.abs(rel(rv[k], c[k])))) for k in ("CP", "CT")}
                dP = float(np.max(np.abs(rv["P"] - c["P"]))) / 1e3
                dT = float(np.max(np.abs(rv["T"] - c["T"]))) / 1e3
                print(f"    {name:<62s} CP {d['CP']:8.2e} %  CT {d['CT']:8.2e} %  "
                      f"P {dP:8.3g} kW  T {dT:8.3g} kN")
                vs.append(dict(name=name, max_dCP_pct=d["CP"], max_dCT_pct=d["CT"], max_dP_kW=dP,
                               max_dT_kN=dT))
            block["variants"] = vs
        summary["agreement"]["example" if example else "flat"] = block
        if example:
            reference_comparison(case, sched, r, summary)


def reference_comparison(case: Case, sched, r, summary) -> None:
    Pref = sched["ref_P_kW"] * 1e3
    Tref = (sched["ref_T_kN"] - WEIGHT_THRUST_KN) * 1e3
    Qref = sched["ref_Q_kNm"] * 1e3
    below = sched["U_mps"] < 15
    print(f"\n  Against the schedule's reference (CCBlade test_thrust_torque; thrust reference minus "
          f"the {WEIGHT_THRUST_KN:.2f} kN rotor-weight component the test removes). The test "
          "asserts U < 15 m/s within 200 kW, 150 kN, 150 kNm.")
    rows = [("rotoropt, example settings (tilt +5, 4 sectors)", r)]
    if case.cc:
        rows.append(("CCBlade, example settings (tilt +5, 4 sectors)",
                     ccblade_schedule(case.ccblade(17, True), sched)))
        rows.append(("CCBlade, its test's settings (tilt -5, nSector 8)",
                     ccblade_schedule(case.ccblade(17, True, tilt=-5.0, n_sector=8), sched)))
    out = []
    for name, v in rows:
        dP, dT, dQ = v["P"] - Pref, v["T"] - Tref, v["Q"] - Qref
        mP = float(np.max(np.abs(dP[below]))) / 1e3
        mT = float(np.max(np.abs(dT[below]))) / 1e3
        mQ = float(np.max(np.abs(dQ[below]))) / 1e3
        aP = float(np.max(np.abs(dP))) / 1e3
        aT = float(np.max(np.abs(dT))) / 1e3
        print(f"    {name:<52s} U<15: max|ΔP| {mP:6.1f} kW, |ΔT| {mT:6.1f} kN, |ΔQ| {mQ:6.1f} kNm; "
              f"all U: |ΔP| {aP:6.1f} kW, |ΔT| {aT:6.1f} kN")
        out.append(dict(name=name, below15_max_dP_kW=mP, below15_max_dT_kN=mT,
                        below15_max_dQ_kNm=mQ, all_max_dP_kW=aP, all_max_dT_kN=aT))
    summary["vs_reference"] = out


# ------------------------------------------------------------------------- IEA-15


#: Illustrative operating points (U m/s, rpm, pitch deg) spanning the IEA-15 envelope
#: (minimum rotor speed 5 rpm, TSR 9 in region 2, rated 7.56 rpm at 10.59 m/s). They are
#: chosen for the comparison, not taken from the published schedule.
IEA15_POINTS = [(5.0, 5.0, 0.0), (8.0, 5.70, 0.0), (10.59, 7.56, 0.0), (13.0, 7.56, 8.0),
                (18.0, 7.56, 15.0), (25.0, 7.56, 22.0)]


def diagnose_precurve(build, ccr) -> None:
    """Re-run rotoropt (CCBlade polars) with the local cone of the precurved blade computed as
    CCBlade does, by swapping ``rotoropt.analysis.operating.curvature`` in this process only.

    CCBlade: cone = atan2(−Δx_az, Δz_az) (segment angles averaged), i.e. precone − atan(dx/ds)
    with x_az = −s sin δ + x cos δ; rotoropt's ``bemt.curvature``: precone + atan(dx/ds).
    """
    import rotoropt.analysis.operating as op

    orig = getattr(op, "curvature", None)
    if orig is None:
        print("  [precurve diagnosis skipped: rotoropt.analysis.operating has no `curvature`]")
        return

    def ccblade_cone(span, precurve, presweep, precone):
        x, y, z, _cone, arc = orig(span, precurve, presweep, precone)
        seg = np.arctan2(-np.diff(x), np.diff(z))
        cone = np.concatenate([[seg[0]], 0.5 * (seg[:-1] + seg[1:]), [seg[-1]]])
        return x, y, z, cone, arc

    op.curvature = ccblade_cone
    try:
        model = build()
    finally:
        op.curvature = orig
    worst_p = worst_t = 0.0
    for U, rpm, pitch in IEA15_POINTS:
        r = model.solve(U, rpm, pitch)
        c = common.ccblade_point(ccr, U, rpm, pitch)
        worst_p = max(worst_p, abs(rel(r.power, c["P"])))
        worst_t = max(worst_t, abs(rel(r.thrust, c["T"])))
    print(f"  diagnosis: rotoropt (CCBlade polars) with CCBlade's local cone from the precurve "
          f"(this process only): max |ΔP| {worst_p:.3f} %, |ΔT| {worst_t:.3f} % over the "
          f"{len(IEA15_POINTS)} points")


def iea15(cc, repeats: int, summary: dict) -> None:
    hr("3. IEA-15-240-RWT: the 50-node AeroDyn v15 blade and its 50 polars in both codes")
    from rotoropt.analysis.operating import BEMTModel

    st, blade, raf = common.iea15_stations()
    Rhub, Rtip = common.IEA15["Rhub"], 120.97
    keep = st.r > Rhub + 1e-9 * Rtip  # node 1 sits on the hub: zero load in both codes
    sti = common.subset(st, keep)
    pc = np.asarray(blade.curve_ac)[keep]
    print(f"{st.n} nodes, span {st.r[0]:.3f}..{st.r[-1]:.5f} m (tip {Rtip} m: the last node is "
          f"{Rtip - st.r[-1]:.1e} m inside it and carries load in both codes); node 1 (at the hub) "
          f"dropped for both codes, so both integrate over the same {sti.n} nodes plus zero-load "
          "hub and tip.")
    print("AeroDyn PreCone -4 / ShftTilt -6 -> CCBlade and rotoropt precone +4, tilt +6 "
          "(both: positive = blades coned upwind, away from the tower of an upwind rotor; "
          "nose up). Prandtl tip + hub loss, drag in the induction, no shear; presweep omitted.")
    tables = {nm: common.read_v15_table(Path(common.shared("iea15-openfast", "Airfoils",
                                                         f"IEA-15-240-RWT_AeroDyn15_{nm}.dat")))
              for nm in raf}
    same = all(np.array_equal(tables[nm].cl, common.tables_from_rotoropt(raf[nm]).cl)
               and np.array_equal(tables[nm].cd, common.tables_from_rotoropt(raf[nm]).cd)
               for nm in raf)
    print(f"independent v15 reader vs rotoropt's: {'identical' if same else 'DIFFERENT'} tables")
    base = dict(B=3, Rhub=Rhub, Rtip=Rtip, hub_height=common.IEA15["hub_height"],
                rho=common.IEA15["rho"], mu=common.IEA15["mu"], shear=0.0)
    configs = [("flat (no cone, tilt; 1 sector)", 0.0, 0.0, False, None),
               ("cone 4, tilt 6 (4 sectors)", 4.0, 6.0, False, 4),
               ("cone 4, tilt 6, prebend BlCrvAC (4 sectors)", 4.0, 6.0, True, 4)]
    afs = common.ccairfoils(tables, cc[1]) if cc else None
    sampled = common.ccblade_sampled_airfoils(afs, 0.25) if cc else None
    out = []

    def models(cone, tilt, curved, nsec, airfoils):
        rot = common.rotoropt_rotor(sti, airfoils=airfoils, precone=cone, tilt=tilt, name="IEA-15",
                                    **base)
        if curved:
            rot = rot.with_blade(precurve=pc)
        return BEMTModel(rot, common.ccblade_compatible_options(n_sectors=nsec))

    for label, cone, tilt, curved, nsec in configs:
        print(f"\n  {label}")
        model = models(cone, tilt, curved, nsec, raf)
        if cc:
            model_s = models(cone, tilt, curved, nsec, sampled)
            ccr = cc[0](sti.r, sti.chord, sti.twist, [afs[nm] for nm in sti.airfoil], Rhub, Rtip, 3,
                        base["rho"], base["mu"], cone, tilt, 0.0, shearExp=0.0,
                        hubHt=base["hub_height"], nSector=nsec or 4,
                        precurve=pc if curved else None,
                        precurveTip=float(pc[-1]) if curved else 0.0, tiploss=True, hubloss=True,
                        wakerotation=True, usecd=True)
            print(f"  coefficients normalised by R = {model.rotor_radius:.3f} m (rotoropt: tip z_az"
                  f" incl. prebend) / {ccr.rotorR:.3f} m (CCBlade: Rtip cos(precone)); "
                  f"C_P factor (R_CCB/R_rot)^2 = {(ccr.rotorR / model.rotor_radius) ** 2:.5f}")
        head = f"  {'U':>6} {'rpm':>5} {'pitch':>5} | {'CP rot':>7} {'CT rot':>7} | "
        if cc:
            head += (f"{'CP CCB':>7} {'CT CCB':>7} | {'dCP %':>6} {'dP %':>6} {'dT %':>6} | "
                     f"CCBlade polars in rotoropt: {'dCP %':>8} {'dP %':>8} {'dT %':>8}")
        print(head)
        for U, rpm, pitch in IEA15_POINTS:
            r = model.solve(U, rpm, pitch)
            row = dict(config=label, U=U, rpm=rpm, pitch=pitch, cp=r.cp, ct=r.ct, P=r.power,
                       T=r.thrust, flags=(r.converged, r.windmill, r.fallback))
            line = f"  {U:6.2f} {rpm:5.2f} {pitch:5.1f} | {r.cp:7.4f} {r.ct:7.4f} | "
            if cc:
                c = common.ccblade_point(ccr, U, rpm, pitch)
                rs = model_s.solve(U, rpm, pitch)
                row.update(ccb_cp=c["CP"], ccb_ct=c["CT"], ccb_P=c["P"], ccb_T=c["T"],
                           ccbpolars_cp=rs.cp, ccbpolars_P=rs.power, ccbpolars_T=rs.thrust)
                line += (f"{c['CP']:7.4f} {c['CT']:7.4f} | {rel(r.cp, c['CP']):6.2f} "
                         f"{rel(r.power, c['P']):6.2f} {rel(r.thrust, c['T']):6.2f} | "
                         f"{'':27s}{rel(rs.cp, c['CP']):8.1e} {rel(rs.power, c['P']):8.1e} "
                         f"{rel(rs.thrust, c['T']):8.1e}")
            if not (r.converged and r.windmill) or r.fallback:
                line += f"  [converged {r.converged}, windmill {r.windmill}, fallback {r.fallback}]"
            print(line)
            out.append(row)
        if cc and curved:
            diagnose_precurve(partial(models, cone, tilt, curved, nsec, sampled), ccr)
        if cc:
            U, rpm, pitch = IEA15_POINTS[1]
            model.solve(U, rpm, pitch)
            med = common.interleaved_medians(
                dict(rot=partial(model.solve, U, rpm, pitch),
                     ccb=partial(common.ccblade_point, ccr, U, rpm, pitch)), repeats)
            tr, tc = med["rot"], med["ccb"]
            print(f"  time of one point (U = {U}): rotoropt {1e3 * tr:.2f} ms, CCBlade "
                  f"{1e3 * tc:.2f} ms, ratio {tc / tr:.1f}")
    summary["iea15"] = out


# ---------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[17, 50, 100, 200])
    ap.add_argument("--surface-sizes", type=int, nargs="*", default=None,
                    help="station counts for which the 26 x 36 surfaces are timed (default: all)")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--recheck", type=int, default=40,
                    help="surface points re-solved by full float bracketing (default 40)")
    ap.add_argument("--smoothing", type=float, nargs="*", default=[1e-5, 1e-4],
                    help="rotoropt PolarOptions(smoothing=...) values tried in the agreement part")
    ap.add_argument("--skip", nargs="*", default=[], choices=["timings", "agreement", "iea15"])
    ap.add_argument("--quick", action="store_true",
                    help="N = 17 and 50, surfaces at 17 only, 5 repeats")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers to this file")
    args = ap.parse_args(argv)
    if args.quick:
        args.sizes, args.surface_sizes, args.repeats = [17, 50], [17], 5
    surface_sizes = args.sizes if args.surface_sizes is None else args.surface_sizes
    common.shared("nrel5mw", "blade.csv")

    import casadi

    import rotoropt

    header = (f"rotoropt vs CCBlade, {_dt.datetime.now().isoformat(timespec='minutes')} on this "
              f"machine ({os.cpu_count()} CPUs, {platform.processor() or platform.machine()}); "
              f"python {platform.python_version()}, numpy {np.__version__}, casadi "
              f"{casadi.__version__}, rotoropt {rotoropt.__version__}")
    cc = common.ccblade_module()
    if cc:
        try:
            import wisdem

            header += f", wisdem {wisdem.__version__}"
        except Exception:  # version only
            pass
    print(header)
    print(f"rotoropt source: {common.source_state()}")
    case = Case(cc)
    print(case.check_tables())
    if cc:
        print("CCBlade airfoils: CCAirfoil(α, [Re], C_L, C_D, C_M) on those tables, which is what "
              "CCBlade's CCAirfoil.initFromAerodynFile built (WISDEM's copy no longer has it): "
              "RectBivariateSpline with smoothing s = 0.01 (C_L) and 0.001 (C_D).")
    summary: dict = dict(date=_dt.date.today().isoformat(), cpus=os.cpu_count())
    if "timings" not in args.skip:
        timings(case, args.sizes, surface_sizes, args.repeats, args.recheck, summary)
        flat_point_timings(case, args.sizes, args.repeats, summary)
    if "agreement" not in args.skip:
        agreement(case, args.smoothing, summary)
    if "iea15" not in args.skip:
        iea15(cc, args.repeats, summary)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=1, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
