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
with the 1-minute load average before and after. The first run of a model (build and
first solve) is reported separately as the cold start.

Run ``python benchmarks/bench_speed.py`` (``--repeats``, ``--surface-rounds``,
``--skip-surface``). Benchmarks, not tests: nothing is asserted.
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
    cp = np.zeros((tsr.size, pitch.size))
    for i, lam in enumerate(tsr):
        rpm = lam * wind / ccr.rotorR / common.RPM
        for j, th in enumerate(pitch):
            out, _ = ccr.evaluate([wind], [rpm], [th], coefficients=True)
            cp[i, j] = out["CP"][0]
    return cp


def run_case(label, model, ccr, build, args):
    from rotoropt import compiled
    from rotoropt.analysis.operating import surface

    print(f"\n{label}: {model.n_interior} stations x {model.n_sectors} sector(s)")
    U, tsr, pitch = bop.POINT["U"], bop.POINT["tsr"], bop.POINT["pitch"]
    rpm = tsr * U / model.rotor_radius / common.RPM
    c0 = compiled.stats()
    t0 = time.perf_counter()
    r = model.solve(U, rpm, pitch)
    first = time.perf_counter() - t0
    c1 = compiled.stats()
    print(f"  cold start: build {build:.2f} s + first solve {first:.2f} s (CasADi functions; "
          f"compile/load {c1.build_time - c0.build_time:.2f} s of it)  C_P {r.cp:.4f}")
    fns = {"rotoropt": lambda: model.solve(U, rpm, pitch)}
    if ccr is not None:
        rpm_c = tsr * U / ccr.rotorR / common.RPM
        fns["CCBlade"] = lambda: common.ccblade_point(ccr, U, rpm_c, pitch)
        print(f"  C_P: rotoropt {r.cp:.4f}, CCBlade {common.ccblade_point(ccr, U, rpm_c, pitch)['CP']:.4f}")
    for fn in fns.values():
        fn()
    la0 = common.load_average()
    med = common.interleaved_medians(fns, args.repeats)
    la1 = common.load_average()
    line = f"  one point: rotoropt {1e3 * med['rotoropt']:.2f} ms"
    if "CCBlade" in med:
        line += (f", CCBlade {1e3 * med['CCBlade']:.2f} ms, ratio "
                 f"{med['CCBlade'] / med['rotoropt']:.1f}x")
    print(line + f"  [load {la0:.1f} -> {la1:.1f}, {os.cpu_count()} CPUs, {args.repeats} rounds]")
    if args.skip_surface:
        return
    surface(model, bop.ROSCO_TSR[:2], bop.ROSCO_PITCH[:2], bop.SURFACE_WIND)  # map functions
    info = bop.time_surface(model)
    sfns = {"rotoropt": lambda: surface(model, bop.ROSCO_TSR, bop.ROSCO_PITCH, bop.SURFACE_WIND)}
    if ccr is not None:
        sfns["CCBlade"] = lambda: ccblade_surface(ccr, bop.ROSCO_TSR, bop.ROSCO_PITCH,
                                                  bop.SURFACE_WIND)
    la0 = common.load_average()
    med = common.interleaved_medians(sfns, args.surface_rounds)
    la1 = common.load_average()
    line = f"  26 x 36 surface: rotoropt {med['rotoropt']:.2f} s"
    if "CCBlade" in med:
        line += f", CCBlade {med['CCBlade']:.2f} s, ratio {med['CCBlade'] / med['rotoropt']:.1f}x"
    print(line + f"  [load {la0:.1f} -> {la1:.1f}, {args.surface_rounds} rounds]")
    print(f"    {info['accept_calls']}/{info['n']} points accepted by the batch check, "
          f"{info['rejected']} re-solved with bracketing; {info['not_windmill']} not all-windmill")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--surface-rounds", type=int, default=3)
    ap.add_argument("--skip-surface", action="store_true")
    ap.add_argument("--cases", nargs="*", default=["iea15-flat", "iea15-tilted", "nrel5mw"])
    args = ap.parse_args(argv)
    import casadi

    import rotoropt

    print(f"rotoropt {rotoropt.__version__} ({common.source_state()}), casadi {casadi.__version__}, "
          f"{os.cpu_count()} CPUs, load average {common.load_average()}")
    cc = common.ccblade_module()
    for case in args.cases:
        if case == "iea15-flat":
            run_case("IEA-15 (OpenFAST deck), flat", *iea15_case(cc, False), args)
        elif case == "iea15-tilted":
            run_case("IEA-15 (OpenFAST deck), tilt 6 + precone 4, 4 sectors",
                     *iea15_case(cc, True), args)
        elif case == "nrel5mw":
            run_case("NREL 5-MW, CCBlade example settings", *nrel5mw_case(cc), args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
