"""Speed against CCBlade (``wisdem.ccblade``): one operating point and the ROSCO surface.

Cases (issue "one compiled, reusable BEMT/SAND core"):

* IEA-15-240-RWT from its OpenFAST AeroDyn v15 deck (49 nodes inside hub and tip):
  flat (no cone, tilt; 1 sector) and tilt 6° + precone 4° with 4 sectors;
* NREL 5-MW (CCBlade's 17 stations and example settings: precone 2.5°, tilt 5°,
  shear 0.2, 4 sectors).

For each: one operating point (TSR 7.55 at 10 m/s, pitch 0) and the 26 × 36 ROSCO C_P
surface (TSR 2…14.5 × pitch −5…30° at 10 m/s) — CCBlade one ``evaluate`` per grid point
as ROSCO/WISDEM call it, rotoropt ``surface`` (the vectorised float Newton of
``solve_many`` over the whole grid, every root proven the largest-φ windmill root).
Both codes are timed in this process in interleaved rounds (order shuffled per round),
with the 1-minute load average before and after. The first solve and the first surface
of a model (which build, compile or load its CasADi functions; ``rotoropt.compiled.stats()``
splits codegen, compile and load where the installed rotoropt has it) are reported apart
from the timed rounds. Surface verification is read from the result's flags (converged
and windmill at every point).

Run ``python benchmarks/bench_speed.py`` (``--repeats``, ``--surface-rounds``,
``--skip-surface``, ``--cases``, ``--ccblade-stride K``: time CCBlade's surface on every
K-th grid point and scale, as ``run_all.py --quick`` does). :func:`run_cases` returns the
numbers for ``run_all.py``. Benchmarks, not tests: nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_operating_point as bop  # noqa: E402
import common  # noqa: E402


def iea15_case(cc, tilted: bool):
    st, _blade, raf = common.iea15_stations()
    Rhub, Rtip = common.IEA15["Rhub"], 120.97
    sti = common.subset(st, st.r > Rhub + 1e-9 * Rtip)
    cone, tilt, nsec = (4.0, 6.0, 4) if tilted else (0.0, 0.0, None)
    base = dict(B=3, Rhub=Rhub, Rtip=Rtip, hub_height=common.IEA15["hub_height"],
                rho=common.IEA15["rho"], mu=common.IEA15["mu"], shear=0.0)
    t0 = time.perf_counter()
    rot = common.rotoropt_rotor(sti, airfoils=raf, precone=cone, tilt=tilt, name="IEA-15", **base)
    from rotoropt.analysis.operating import BEMTModel

    model = BEMTModel(rot, common.ccblade_compatible_options(n_sectors=nsec))
    build = time.perf_counter() - t0
    ccr = None
    if cc:
        tables = {nm: common.read_v15_table(Path(common.shared(
            "iea15-openfast", "Airfoils", f"IEA-15-240-RWT_AeroDyn15_{nm}.dat"))) for nm in raf}
        afs = common.ccairfoils(tables, cc[1])
        ccr = common.ccblade_rotor(sti, afs=afs, CCBlade=cc[0], precone=cone, tilt=tilt,
                                   n_sector=nsec or 4, **base)
    return model, ccr, build


def nrel5mw_case(cc):
    t0 = time.perf_counter()
    model, _ = bop.nrel5mw_model(17, example=True)
    build = time.perf_counter() - t0
    ccr = None
    if cc:
        st = common.nrel5mw_stations()
        tables = {nm: common.read_v13_like_airfoilprep(p) for nm, p in st.files.items()}
        afs = common.ccairfoils(tables, cc[1])
        ccr = common.ccblade_rotor(st, afs=afs, CCBlade=cc[0], **common.NREL5MW)
    return model, ccr, build


def ccblade_surface(ccr, tsr, pitch, wind):
    """ROSCO/WISDEM style: one ``evaluate`` per grid point."""
    cp = np.zeros((tsr.size, pitch.size))
    for i, lam in enumerate(tsr):
        rpm = lam * wind / ccr.rotorR / common.RPM
        for j, th in enumerate(pitch):
            out, _ = ccr.evaluate([wind], [rpm], [th], coefficients=True)
            cp[i, j] = out["CP"][0]
    return cp


def ccblade_surface_sample(ccr, tsr, pitch, wind, stride: int):
    """Every ``stride``-th point of the flattened grid (one ``evaluate`` each); C_P of those."""
    lam, th = np.meshgrid(tsr, pitch, indexing="ij")
    lam, th = lam.ravel()[::stride], th.ravel()[::stride]
    cp = np.zeros(lam.size)
    for k in range(lam.size):
        rpm = lam[k] * wind / ccr.rotorR / common.RPM
        out, _ = ccr.evaluate([wind], [rpm], [th[k]], coefficients=True)
        cp[k] = out["CP"][0]
    return cp


def run_case(label, model, ccr, build, *, repeats: int = 30, surface_rounds: int = 3,
             skip_surface: bool = False, ccblade_stride: int = 1) -> dict:
    """One case: one operating point and the 26 x 36 surface in both codes; numbers returned.

    The first solve and the first surface (which build, compile or load the CasADi
    functions) are timed on their own; the timed rounds come after them, with both codes
    interleaved in a shuffled order every round. ``ccblade_stride`` > 1 (the quick mode)
    times CCBlade on every stride-th grid point only and scales its time to the 936
    points (CCBlade solves each point on its own, so its time is a sum over points);
    the printout says so.
    """
    from rotoropt.analysis.operating import surface

    print(f"\n{label}: {model.n_interior} stations x {model.n_sectors} sector(s)", flush=True)
    U, tsr, pitch = bop.POINT["U"], bop.POINT["tsr"], bop.POINT["pitch"]
    rpm = tsr * U / model.rotor_radius / common.RPM
    out: dict = dict(label=label, n_stations=int(model.n_interior),
                     n_sectors=int(model.n_sectors), build=build)
    c0 = common.compile_stats()
    t0 = time.perf_counter()
    r = model.solve(U, rpm, pitch)
    first = time.perf_counter() - t0
    cst = common.stats_delta(c0, common.compile_stats())
    out.update(first_solve=first, compile_first=cst, cp=float(r.cp),
               point_ok=bool(r.converged and r.windmill))
    print(f"  build: model {build:.2f} s + first solve {first:.2f} s ({common.describe_compile(cst)})")
    fns = {"rotoropt": lambda: model.solve(U, rpm, pitch)}
    if ccr is not None:
        rpm_c = tsr * U / ccr.rotorR / common.RPM
        fns["CCBlade"] = lambda: common.ccblade_point(ccr, U, rpm_c, pitch)
        out["ccb_cp"] = common.ccblade_point(ccr, U, rpm_c, pitch)["CP"]
        print(f"  C_P: rotoropt {r.cp:.5f}, CCBlade {out['ccb_cp']:.5f}; rotoropt point "
              f"converged and windmill: {out['point_ok']}")
    for fn in fns.values():
        fn()
    la0 = common.load_average()
    med = common.interleaved_medians(fns, repeats)
    la1 = common.load_average()
    out["point"] = dict(rotoropt=med["rotoropt"], ccblade=med.get("CCBlade"),
                        ratio=med["CCBlade"] / med["rotoropt"] if "CCBlade" in med else None,
                        load=(la0, la1), rounds=repeats)
    line = f"  one point: rotoropt {1e3 * med['rotoropt']:.3f} ms"
    if "CCBlade" in med:
        line += f", CCBlade {1e3 * med['CCBlade']:.3f} ms, ratio {out['point']['ratio']:.1f}x"
    print(line + f"  [{common.load_text(la0, la1)}, {repeats} rounds]", flush=True)
    if skip_surface:
        return out
    grid = (bop.ROSCO_TSR, bop.ROSCO_PITCH, bop.SURFACE_WIND)
    c0 = common.compile_stats()
    t0 = time.perf_counter()
    surf = surface(model, *grid)
    first_surface = time.perf_counter() - t0
    cst = common.stats_delta(c0, common.compile_stats())
    # verification from the result's own flags: a point counts as verified when it is
    # converged and on the windmill branch (solve_many accepts a root only after the float
    # residual and the largest-root check, else re-solves it by bracketing)
    conv = np.asarray(surf.converged, bool)
    wm = np.asarray(surf.windmill, bool)
    n = int(conv.size)
    out["surface_check"] = dict(n=n, verified=int((conv & wm).sum()),
                                not_converged=int((~conv).sum()), not_windmill=int((~wm).sum()))
    sfns = {"rotoropt": lambda: surface(model, *grid)}
    if ccr is not None:
        cp_c = ccblade_surface(ccr, *grid)
        ok = conv & wm & (cp_c > 0) & (surf.cp > 0)
        out["surface_check"]["max_dcp_vs_ccblade"] = (float(np.max(np.abs(surf.cp - cp_c)[ok]))
                                                      if ok.any() else None)
        if ccblade_stride > 1:
            n_sample = ccblade_surface_sample(ccr, *grid, ccblade_stride).size
            scale = n / n_sample
            sfns["CCBlade"] = lambda: ccblade_surface_sample(ccr, *grid, ccblade_stride)
        else:
            scale, n_sample = 1.0, n
            sfns["CCBlade"] = lambda: ccblade_surface(ccr, *grid)
    la0 = common.load_average()
    med = common.interleaved_medians(sfns, surface_rounds)
    la1 = common.load_average()
    if "CCBlade" in med:
        med["CCBlade"] *= scale
    out["surface"] = dict(ccblade_points_timed=n_sample if ccr is not None else 0,
                          rotoropt=med["rotoropt"], ccblade=med.get("CCBlade"),
                          ratio=med["CCBlade"] / med["rotoropt"] if "CCBlade" in med else None,
                          load=(la0, la1), rounds=surface_rounds, first=first_surface,
                          compile_first=cst)
    print(f"  surface build: first surface {first_surface:.2f} s ({common.describe_compile(cst)})")
    line = f"  26 x 36 surface: rotoropt {med['rotoropt']:.3f} s"
    if "CCBlade" in med:
        line += f", CCBlade {med['CCBlade']:.3f} s, ratio {out['surface']['ratio']:.1f}x"
        if n_sample != n:
            line += f" (CCBlade timed on {n_sample} of the {n} points, scaled)"
    print(line + f"  [{common.load_text(la0, la1)}, {surface_rounds} rounds]")
    sc = out["surface_check"]
    msg = (f"    verified (converged and windmill, from the result flags): {sc['verified']}/{n}; "
           f"{sc['not_converged']} not converged, {sc['not_windmill']} not all-windmill")
    if sc.get("max_dcp_vs_ccblade") is not None:
        msg += f"; max |dC_P| vs CCBlade {sc['max_dcp_vs_ccblade']:.4f} (own polar fits)"
    print(msg, flush=True)
    return out


CASES = ("iea15-flat", "iea15-tilted", "nrel5mw")


def run_cases(cases, cc, *, repeats: int, surface_rounds: int, skip_surface: bool = False,
              ccblade_stride: int = 1) -> dict:
    """The named cases (see :data:`CASES`) in order; their numbers by name."""
    out = {}
    kw = dict(repeats=repeats, surface_rounds=surface_rounds, skip_surface=skip_surface,
              ccblade_stride=ccblade_stride)
    for case in cases:
        if case == "iea15-flat":
            out[case] = run_case("IEA-15 (OpenFAST deck), flat", *iea15_case(cc, False), **kw)
        elif case == "iea15-tilted":
            out[case] = run_case("IEA-15 (OpenFAST deck), tilt 6 + precone 4, 4 sectors",
                                 *iea15_case(cc, True), **kw)
        elif case == "nrel5mw":
            out[case] = run_case("NREL 5-MW, CCBlade example settings (4 sectors)",
                                 *nrel5mw_case(cc), **kw)
        else:
            raise SystemExit(f"bench_speed: unknown case {case!r}; known: {', '.join(CASES)}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--surface-rounds", type=int, default=3)
    ap.add_argument("--skip-surface", action="store_true")
    ap.add_argument("--ccblade-stride", type=int, default=1,
                    help="time CCBlade's surface on every k-th grid point, scaled (default 1: all)")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=CASES)
    args = ap.parse_args(argv)
    import casadi

    import rotoropt

    print(f"rotoropt {rotoropt.__version__} ({common.source_state()}), casadi {casadi.__version__}, "
          f"{os.cpu_count()} CPUs, load average {common.load_average()}")
    cc = common.ccblade_module()
    run_cases(args.cases, cc, repeats=args.repeats, surface_rounds=args.surface_rounds,
              skip_surface=args.skip_surface, ccblade_stride=args.ccblade_stride)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
