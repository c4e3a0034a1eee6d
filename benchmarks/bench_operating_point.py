"""rotoropt alone: time one operating point, a C_P surface and the float reference solve.

Needs no CCBlade. Run ``python benchmarks/bench_operating_point.py`` (``--help`` for the
options; ``--profile`` adds a cProfile breakdown of one operating point and of a small
surface). The functions here are reused by ``bench_vs_ccblade.py``.

Times are wall-clock medians in one process; on a shared 2-core machine the same run
varies by up to 2x minutes apart, so compare only ratios measured in one run. These
are benchmarks, not tests: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import common  # noqa: E402

#: ROSCO's C_P-surface grid: TSR 2…14.5 step 0.5 (26) × pitch −5…30 step 1 (36), at 10 m/s.
ROSCO_TSR = np.arange(2.0, 14.5 + 1e-9, 0.5)
ROSCO_PITCH = np.arange(-5.0, 30.0 + 1e-9, 1.0)
SURFACE_WIND = 10.0
#: The single operating point: CCBlade's example (10 m/s, TSR 7.55, pitch 0).
POINT = dict(U=10.0, tsr=7.55, pitch=0.0)


def point_rpm(model_radius: float, U: float = POINT["U"], tsr: float = POINT["tsr"]) -> float:
    return tsr * U / model_radius / common.RPM


def nrel5mw_model(n: int, *, example: bool = True, airfoils=None, smoothing: float = 0.0):
    """A rotoropt BEMTModel of the NREL 5-MW blade on n stations (build time returned too).

    ``example=True``: CCBlade's example settings (precone 2.5, tilt 5, shear 0.2, hub
    height 90, 4 azimuth sectors); ``False``: flat (no precone, tilt or shear, 1 sector).
    """
    from rotoropt.analysis.operating import BEMTModel

    st0 = common.nrel5mw_stations()
    st = common.resample(st0, n)
    if airfoils is None:
        airfoils = common.rotoropt_airfoils(st0.files)
    kw = settings(example)
    rotor = common.rotoropt_rotor(st, airfoils=airfoils, name=f"NREL 5-MW, {n} stations", **kw)
    t0 = time.perf_counter()
    model = BEMTModel(rotor, common.ccblade_compatible_options(n_sectors=4 if example else None,
                                                               smoothing=smoothing))
    return model, time.perf_counter() - t0


def settings(example: bool) -> dict:
    d = dict(common.NREL5MW)
    if not example:
        d.update(precone=0.0, tilt=0.0, shear=0.0)
    return d


# ------------------------------------------------------------------------- timing


def time_point(model, *, repeats: int, U: float = POINT["U"], pitch: float = POINT["pitch"],
               extra: dict | None = None):
    """Timings (s) of one point: first call (builds the CasADi functions), cold, warm, reference.

    *cold* starts Newton from rotoropt's a = 1/3 guess; *warm* from the solution of the
    neighbouring point of the ROSCO grid (pitch + 1°), as ``surface`` does; *reference*
    is the float bracketing solve ``rotoropt.analysis.reference.solve_phi`` alone (no result).
    ``extra`` callables (e.g. CCBlade's evaluate) are timed in the same rounds.
    """
    from rotoropt.analysis import reference

    rpm = point_rpm(model.rotor_radius, U)
    t0 = time.perf_counter()
    res = model.solve(U, rpm, pitch)
    first = time.perf_counter() - t0
    neighbour = model.solve(U, rpm, pitch + 1.0)
    ctx = model.numeric_context(U, rpm * common.RPM, np.radians(pitch))
    fns = dict(cold=lambda: model.solve(U, rpm, pitch),
               warm=lambda: model.solve(U, rpm, pitch, warm_start=neighbour.phi_points),
               reference=lambda: reference.solve_phi(ctx))
    fns.update(extra or {})
    for fn in fns.values():  # warm-up
        fn()
    return dict(first=first, result=res, **common.interleaved_medians(fns, repeats))


def time_surface(model, *, tsr=ROSCO_TSR, pitch=ROSCO_PITCH, wind: float = SURFACE_WIND):
    """Solve the surface once (``rotoropt.analysis.operating.surface``) and count its flags.

    Verification comes from the result itself: ``surface`` (``solve_many``) marks a point
    converged and windmill only after its roots passed the float residual and the
    largest-root check, or after bracketing re-solved it; ``verified`` counts the points
    with both flags. ``records`` lists the grid's points for :func:`recheck`.
    """
    from rotoropt.analysis.operating import RPM, surface

    t0 = time.perf_counter()
    surf = surface(model, tsr, pitch, wind)
    elapsed = time.perf_counter() - t0
    lam, th = np.meshgrid(tsr, pitch, indexing="ij")
    rpm = lam.ravel() * wind / model.rotor_radius / RPM
    records = [(float(wind), float(r), float(p)) for r, p in zip(rpm, th.ravel())]
    conv = np.asarray(surf.converged, bool)
    wm = np.asarray(surf.windmill, bool)
    return dict(time=elapsed, surface=surf, records=records, n=int(conv.size),
                verified=int((conv & wm).sum()), not_windmill=int((~wm).sum()),
                not_converged=int((~conv).sum()))


def recheck(model, records, k: int, seed: int = 1):
    """Re-solve ``k`` random surface points by ``solve`` and by full float bracketing; max |Δφ|."""
    from rotoropt.analysis import reference

    rng = np.random.default_rng(seed)
    pick = rng.choice(len(records), size=min(k, len(records)), replace=False)
    worst = 0.0
    region_mismatch = 0
    for i in pick:
        U, rpm, pitch = records[i]
        r = model.solve(U, rpm, pitch)
        ref = reference.solve_phi(model.numeric_context(U, rpm * common.RPM, np.radians(pitch)))
        wm = ref.region == reference.WINDMILL
        if wm.any():
            worst = max(worst, float(np.max(np.abs(ref.phi[wm] - r.phi_points[wm]))))
        region_mismatch += r.windmill != bool(wm.all())
    return dict(k=len(pick), max_dphi=worst, region_mismatch=region_mismatch)


# ------------------------------------------------------------------- IEA-15 (bundled)


def iea15_models(*, compile: bool | None = None):
    """The bundled IEA-15-240-RWT (51 interior stations): flat (no tilt, precone or shear,
    1 sector) and as given (tilt 6°, precone 4°, shear, 4 sectors); ``compile=False``
    builds them with the station kernel left to CasADi's virtual machine."""
    import dataclasses

    import rotoropt as ro
    from rotoropt import compiled
    from rotoropt.analysis.operating import AnalysisOptions, BEMTModel

    t = ro.load_turbine("IEA-15-240-RWT")
    compiled.set_enabled(compile)
    try:
        flat = BEMTModel(dataclasses.replace(t, precone_deg=0.0, tilt_deg=0.0),
                         AnalysisOptions(shear=False))
        tilted = BEMTModel(t, AnalysisOptions(n_sectors=4))
        for m in (flat, tilted):  # build the kernel now, under this switch
            m.solve(POINT["U"], point_rpm(m.rotor_radius), 0.0)
    finally:
        compiled.set_enabled(None)
    return {"flat": flat, "tilted 6°/4°, 4 sectors": tilted}


def iea15_section(repeats: int, surfaces: bool = True) -> None:
    """One point (cold, warm; compiled kernel and VM kernel interleaved) and the 26 × 36
    surface on the bundled IEA-15, with the kernel's build/compile time apart."""
    from rotoropt import compiled
    from rotoropt.analysis.operating import surface

    before = compiled.stats()
    t0 = time.perf_counter()
    models = iea15_models()
    after = compiled.stats()
    print(f"\nIEA-15-240-RWT (bundled, 51 interior stations); load average "
          f"{common.load_average()}")
    print(f"  models + first solves {time.perf_counter() - t0:.2f} s, of which kernel "
          f"codegen {after.codegen_time - before.codegen_time:.2f} s, compile "
          f"{after.compile_time - before.compile_time:.2f} s ({after.compiled - before.compiled}"
          f" built), load {after.load_time - before.load_time:.3f} s "
          f"({after.loaded - before.loaded} from the disk cache)")
    vm = iea15_models(compile=False)
    for name, m in models.items():
        rpm = point_rpm(m.rotor_radius)
        nb = m.solve(POINT["U"], rpm, 1.0).phi_points
        v = vm[name]
        t = common.interleaved_medians(dict(
            cold=lambda m=m, rpm=rpm: m.solve(POINT["U"], rpm, 0.0),
            warm=lambda m=m, rpm=rpm, nb=nb: m.solve(POINT["U"], rpm, 0.0, warm_start=nb),
            vm=lambda v=v, rpm=rpm: v.solve(POINT["U"], rpm, 0.0)), repeats)
        line = (f"  {name:24s} point cold {1e3 * t['cold']:.2f} ms, warm {1e3 * t['warm']:.2f} ms,"
                f" VM kernel {1e3 * t['vm']:.2f} ms")
        if surfaces:
            t1 = time.perf_counter()
            s = surface(m, ROSCO_TSR, ROSCO_PITCH, SURFACE_WIND)
            first = time.perf_counter() - t1
            t1 = time.perf_counter()
            surface(m, ROSCO_TSR, ROSCO_PITCH, SURFACE_WIND)
            again = time.perf_counter() - t1
            line += (f"; surface {first:.2f} s first, {again:.2f} s again "
                     f"({int(s.converged.sum())}/{s.converged.size} converged)")
        print(line, flush=True)
    print(f"  load average {common.load_average()}")


# ---------------------------------------------------------------------- profiling


def profile(fn, *, top: int = 12, label: str = "") -> str:
    """cProfile ``fn()``; return the functions with the largest own time and their share."""
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    st = pstats.Stats(pr)
    total = sum(v[2] for v in st.stats.values())  # own time summed = profiled total
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    out = io.StringIO()
    out.write(f"  cProfile {label}: {total:.3f} s profiled (own time, share of total)\n")
    for (file, line, func), (_cc, nc, tt, ct, _callers) in rows:
        where = f"{Path(file).name}:{line}" if line else file
        out.write(f"    {100 * tt / total:5.1f} %  {tt:7.3f} s  {nc:7d} calls  "
                  f"{func} ({where}); cumulative {ct:.3f} s\n")
    inner = [(k, v) for k, v in st.stats.items()
             if "rotoropt" in k[0] and not k[2].startswith("<")]
    inner.sort(key=lambda kv: kv[1][3], reverse=True)
    out.write("  rotoropt functions by cumulative time (share of the profiled total):\n")
    for (file, line, func), (_cc, nc, _tt, ct, _callers) in inner[:top]:
        out.write(f"    {100 * ct / total:5.1f} %  {ct:7.3f} s  {nc:7d} calls  "
                  f"{func} ({Path(file).name}:{line})\n")
    return out.getvalue()


def casadi_breakdown(model, *, repeats: int = 30, U: float = POINT["U"],
                     pitch: float = POINT["pitch"]) -> dict:
    """Median time (s) of each CasADi call one ``solve`` makes, called directly.

    Uses the model's public CasADi functions (``rootfinder``, ``residual_function``,
    ``check_function`` and, if present, ``outputs_function``); ``solve`` = the whole call.
    """

    rpm = point_rpm(model.rotor_radius, U)
    om, th = rpm * common.RPM, np.radians(pitch)
    p = model.parameters(U, om, th)
    g = model.cold_guess(U, om)
    phi = np.array(model.rootfinder(g, p)).ravel()
    iters = model.rootfinder.stats().get("iter_count")
    neighbour = model.solve(U, rpm, pitch + 1.0).phi_points
    model.rootfinder(neighbour, p)
    warm_iters = model.rootfinder.stats().get("iter_count")
    ctx = model.numeric_context(U, om, th)
    out = dict(
        solve=common.median_time(lambda: model.solve(U, rpm, pitch), repeats),
        newton_cold=common.median_time(lambda: model.rootfinder(g, p), repeats),
        newton_iters=iters,
        newton_warm_iters=warm_iters,
        residual=common.median_time(lambda: model.residual_function(phi, p), repeats),
        check=common.median_time(lambda: model.check_function(phi, p), repeats),
        float_state=common.median_time(lambda: ctx.state(phi), repeats),
    )
    if hasattr(model, "outputs_function"):
        out["outputs"] = common.median_time(lambda: model.outputs_function(phi, p), repeats)
    return out


def print_breakdown(n: int, b: dict) -> None:
    parts = [f"Newton (cold, {b['newton_iters']} it; {b['newton_warm_iters']} it warm) "
             f"{1e3 * b['newton_cold']:.2f}",
             f"check_function {1e3 * b['check']:.2f}",
             f"float residual check {1e3 * b['float_state']:.2f}"]
    if "outputs" in b:
        parts.append(f"outputs_function {1e3 * b['outputs']:.2f}")
    known = b["newton_cold"] + b["check"] + b["float_state"] + b.get("outputs", 0.0)
    parts.append(f"rest (Python, result assembly) {1e3 * max(b['solve'] - known, 0.0):.2f}")
    print(f"  N={n:3d}: solve {1e3 * b['solve']:.2f} ms = " + " + ".join(parts)
          + f" ms; one residual evaluation {1e3 * b['residual']:.3f} ms")


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[17, 50, 100, 200])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--flat", action="store_true",
                    help="flat rotor (no precone/tilt/shear, 1 sector) instead of CCBlade's example")
    ap.add_argument("--no-surface", action="store_true", help="skip the 26 x 36 surfaces")
    ap.add_argument("--recheck", type=int, default=40,
                    help="surface points re-solved by float bracketing (default 40)")
    ap.add_argument("--profile", action="store_true", help="cProfile one point and a small surface")
    ap.add_argument("--iea15", action="store_true",
                    help="only the bundled IEA-15 (point and surface, compiled kernel vs VM)")
    args = ap.parse_args(argv)
    if args.iea15:
        iea15_section(args.repeats, surfaces=not args.no_surface)
        return 0
    common.shared("nrel5mw", "blade.csv")
    example = not args.flat
    print(f"rotoropt alone, NREL 5-MW, {'CCBlade example settings (4 sectors)' if example else 'flat'}; "
          f"point U = {POINT['U']} m/s, TSR {POINT['tsr']}, pitch {POINT['pitch']}; "
          f"surface {ROSCO_TSR.size} x {ROSCO_PITCH.size} at {SURFACE_WIND} m/s")
    print(f"{'N':>4} {'build s':>8} {'1st ms':>8} {'cold ms':>8} {'warm ms':>8} {'ref ms':>8} "
          f"{'surface s':>10} {'verified':>8} {'not wm':>8} {'max|dphi|':>10}")
    for n in args.sizes:
        model, build = nrel5mw_model(n, example=example)
        t = time_point(model, repeats=args.repeats)
        line = (f"{n:4d} {build:8.3f} {1e3 * t['first']:8.1f} {1e3 * t['cold']:8.2f} "
                f"{1e3 * t['warm']:8.2f} {1e3 * t['reference']:8.2f}")
        if not args.no_surface:
            s = time_surface(model)
            chk = recheck(model, s["records"], args.recheck)
            line += (f" {s['time']:10.2f} {s['verified']:4d}/{s['n']:<3d} {s['not_windmill']:8d} "
                     f"{chk['max_dphi']:10.1e}")
        print(line, flush=True)
    if args.profile:
        print("\nWhere one operating point's time goes (CasADi calls timed directly):")
        for n in args.sizes:
            model, _ = nrel5mw_model(n, example=example)
            model.solve(POINT["U"], point_rpm(model.rotor_radius), POINT["pitch"])
            print_breakdown(n, casadi_breakdown(model))
        n = args.sizes[0]
        model, _ = nrel5mw_model(n, example=example)
        rpm = point_rpm(model.rotor_radius)
        model.solve(POINT["U"], rpm, 0.0)
        print(profile(lambda: [model.solve(POINT["U"], rpm, 0.0) for _ in range(100)],
                      label=f"100 cold solves, N={n}"))
        from rotoropt.analysis.operating import surface

        print(profile(lambda: surface(model, ROSCO_TSR[::3], ROSCO_PITCH[::3], SURFACE_WIND),
                      label=f"surface {ROSCO_TSR[::3].size} x {ROSCO_PITCH[::3].size}, N={n}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
