"""Every speed benchmark of the issue "one compiled, reusable BEMT/SAND core", one summary table.

Run from the repository root::

    python benchmarks/run_all.py                 # everything, ~10-15 min on 2 shared cores
    python benchmarks/run_all.py --quick         # fewer rounds and sizes, ~3-5 min
    python benchmarks/run_all.py --json results/bench/all.json
    python benchmarks/run_all.py --only point design   # some parts (point, design, sweep,
                                                       # schedule, study, cold)

The cases, each printing CCBlade's time, rotoropt's and the ratio measured in this
process in interleaved rounds (order shuffled per round), with the 1-minute load
average at the start and end, and rotoropt's build/compile time apart from its solve
time (``rotoropt.compiled.stats()`` where the installed rotoropt has it):

* ``point``: one operating point and the 26 x 36 ROSCO C_P surface
  (:mod:`bench_speed`): IEA-15 from its OpenFAST deck, flat and tilt 6 + precone 4
  with 4 sectors, and the NREL 5-MW; CCBlade ``evaluate`` per point in a loop as ROSCO
  calls it, rotoropt ``surface`` (``solve_many``);
* ``design``: the IEA-15 chord/twist design (8 + 8 control points, thrust <= 0.8 x the
  reference blade's, N = 50) against CCBlade in SciPy SLSQP with CCBlade's analytic
  gradients (:func:`design.aim_design`), C_P of both optima in both codes;
* ``sweep``: that design at N = 25, 50, 100, 200, 400 and the log-log least-squares
  exponent of rotoropt's re-solve time (and of its iterations);
* ``schedule``: the 45-speed IEA-15 schedule at N = 30 (:mod:`schedule`), rotoropt's
  ``ScheduleOptimizer.run`` against the nested CCBlade + SLSQP schedule;
* ``study``: the 100-point thrust-cap study, serial with continuation (:mod:`study`);
  it has no CCBlade counterpart (its aim is an absolute time);
* ``cold``: the first run on a fresh machine (empty compile cache) against a second run
  with the cache warm (:mod:`cold_start`).

The summary puts each aim next to its measurement with "met" / "not met" ("n/a" when
the part was skipped or CCBlade is not installed). Benchmarks, not tests: nothing is
asserted about time, but a case that breaks stops the run with its traceback.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aims  # noqa: E402
import common  # noqa: E402

PARTS = ("point", "design", "sweep", "schedule", "study", "cold")


def hr(title: str) -> None:
    print(f"\n{'=' * 100}\n{title}\n{'=' * 100}", flush=True)


def _load():
    return common.load_average()


# ------------------------------------------------------------------------------- parts


def part_point(cc, quick: bool) -> dict:
    import bench_speed

    hr("One operating point and the 26 x 36 ROSCO C_P surface")
    return bench_speed.run_cases(bench_speed.CASES, cc, repeats=10 if quick else 30,
                                 surface_rounds=1 if quick else 2, ccblade_stride=8 if quick else 1)


def part_design(cc, quick: bool) -> dict | None:
    import design

    hr("Chord/twist design, IEA-15, N = 50, thrust <= 0.8 x reference: rotoropt SAND vs "
       "CCBlade + SLSQP")
    if cc is None:
        print("[CCBlade not available: design comparison skipped]")
        return None
    d = design.aim_design(50, cc, rounds=1 if quick else 5, thrust_fraction=0.8)
    design.print_aim_design(d)
    return d


def part_sweep(quick: bool) -> dict:
    import design

    sizes = (25, 50, 100) if quick else (25, 50, 100, 200, 400)
    hr(f"Design cost against N = {', '.join(map(str, sizes))} (thrust <= 0.8 x reference)")
    return design.sweep(sizes, repeats=2 if quick else 5, thrust_fraction=0.8)


def part_schedule(cc, quick: bool) -> dict:
    import schedule as sch

    from rotoropt.analysis.operating import RPM
    from rotoropt.schedule.optimal import ScheduleOptimizer

    hr("45-speed IEA-15 schedule, N = 30: rotoropt ScheduleOptimizer vs nested CCBlade + SLSQP")
    winds = np.linspace(3.0, 25.0, 45)
    t0 = time.perf_counter()
    model = sch.build_model(30, "ccblade", False)
    spec = sch.make_spec(model)
    build = time.perf_counter() - t0
    opt = ScheduleOptimizer(model, spec)
    c0 = common.compile_stats()
    t0 = time.perf_counter()
    first = opt.run(winds)
    t_first = time.perf_counter() - t0
    cst = common.stats_delta(c0, common.compile_stats())
    nested = None
    if cc is not None and quick:
        print("  [--quick: the nested CCBlade + SLSQP schedule (~15-50 s) is skipped; the aim is "
              "rotoropt's absolute time]")
    elif cc is not None:
        ccr = sch.ccblade_rotor(model, cc[0], cc[1], interpolating=True)
        bounds = getattr(opt, "omega_bounds", None)  # the spec's rpm_max when not exposed
        om_max_rpm = bounds[1] / RPM if bounds is not None else spec.rpm_max
        tsr_guess = float((model.rotor.control or {}).get("optimal_tsr", 9.0))
        nested = sch.CCBladeSchedule(ccr, spec, om_max_rpm, tsr_guess, model.rotor_radius)
    rounds = 1 if quick else 2
    rng = np.random.default_rng(12345)
    t_rot, t_ccb, rows = [], [], None
    la0 = _load()
    for _ in range(rounds):
        for k in rng.permutation(2):
            if k == 0:
                for _ in range(3):  # rotoropt is cheap: three runs per round
                    t0 = time.perf_counter()
                    sched = opt.run(winds)
                    t_rot.append(time.perf_counter() - t0)
            elif nested is not None:
                t0 = time.perf_counter()
                rows = nested.run(winds)
                t_ccb.append(time.perf_counter() - t0)
    la1 = _load()
    pts = sched.points
    out = dict(build=build, first=t_first, compile_first=cst, rotoropt=float(np.median(t_rot)),
               ccblade=float(np.median(t_ccb)) if t_ccb else None, load=(la0, la1),
               rounds=rounds, runs=len(t_rot), optimal=sum(p.status == "optimal" for p in pts),
               verified=sum(bool(p.verified) for p in pts), n=len(pts),
               rated_wind=sched.rated_wind)
    out["ratio"] = out["ccblade"] / out["rotoropt"] if out["ccblade"] else None
    print(f"  rotoropt build: model {build:.2f} s; first run {t_first:.2f} s "
          f"(problem built; {common.describe_compile(cst)})")
    print(f"  rotoropt warm run: {out['rotoropt']:.3f} s (median of {len(t_rot)}); "
          f"{out['optimal']}/{out['n']} optimal, {out['verified']}/{out['n']} verified, rated at "
          f"{sched.rated_wind} m/s; first run's {sum(p.status == 'optimal' for p in first.points)}"
          f"/{len(first.points)} optimal")
    if rows is not None:
        ok = sum(r["success"] for r in rows)
        P_ro = np.array([p.power for p in pts])
        P_cc = np.array([r["power"] for r in rows])
        print(f"  CCBlade + SLSQP: {out['ccblade']:.2f} s ({ok}/{len(rows)} successful); ratio "
              f"{out['ratio']:.1f}x; max |dP|/P rated {np.max(np.abs(P_cc - P_ro)) / spec.rated_power:.1e}")
    print(f"  [{_load_text(la0, la1)}, {rounds} interleaved round(s)]", flush=True)
    return out


def part_study(quick: bool) -> dict:
    import tempfile

    import study

    hr("100-point thrust-cap study, serial with continuation (no CCBlade counterpart)")
    st = study.make_study(100)
    runs = []
    la0 = _load()
    with tempfile.TemporaryDirectory(prefix="rotoropt-study-") as tmp:
        for k in range(1 if quick else 2):
            r = study.run(st, Path(tmp) / f"s{k}")
            runs.append(r)
            print(f"  run {k + 1}: wall {r['wall']:.2f} s (points' solve time {r['solve']:.2f} s, "
                  f"{r['iterations']} IPOPT iterations), {r['optimal']}/{r['n']} optimal, "
                  f"monotone {r['monotone']}", flush=True)
    la1 = _load()
    out = dict(first=runs[0]["wall"], rotoropt=min(r["wall"] for r in runs), runs=len(runs),
               optimal=runs[-1]["optimal"], n=runs[-1]["n"], iterations=runs[-1]["iterations"],
               load=(la0, la1))
    print(f"  study wall time: first run {out['first']:.2f} s (builds the problem), best "
          f"{out['rotoropt']:.2f} s  [{_load_text(la0, la1)}]")
    return out


def part_cold(quick: bool) -> dict:
    import cold_start

    hr("Cold start: fresh compile cache (first run on a new machine) vs the cache warm")
    res = cold_start.measure(("run",) if quick else ("run", "readme"))
    cold_start.print_results(res)
    return res


# ------------------------------------------------------------------------------ helpers


def _load_text(la0, la1) -> str:
    if la0 is None or la1 is None:
        return "load n/a"
    return f"load {la0:.1f} -> {la1:.1f}, {os.cpu_count()} CPUs"


def _fmt_t(t, unit="s"):
    if t is None:
        return "-"
    if unit == "ms":
        return f"{1e3 * t:.3f} ms"
    return f"{t:.3f} s"


def summary_rows(res: dict) -> list[dict]:
    """One row per aim (and per case) with its measurement and verdict."""
    rows = []
    pt = res.get("point") or {}
    for key, case, label in (("point_flat", "iea15-flat", "IEA-15 flat"),
                             ("point_tilted", "iea15-tilted", "IEA-15 tilt+cone, 4 sectors"),
                             ("point_tilted", "nrel5mw", "NREL 5-MW example, 4 sectors")):
        c = pt.get(case)
        if c:
            p = c["point"]
            rows.append(dict(aim=key, case=f"one point, {label}", ccblade=_fmt_t(p["ccblade"], "ms"),
                             rotoropt=_fmt_t(p["rotoropt"], "ms"), value=p["ratio"], load=p["load"],
                             build=c["first_solve"]))
    for case, label in (("iea15-flat", "IEA-15 flat"), ("iea15-tilted", "IEA-15 tilt+cone"),
                        ("nrel5mw", "NREL 5-MW example")):
        c = pt.get(case)
        if c and "surface" in c:
            s = c["surface"]
            chk = c["surface_check"]
            rows.append(dict(aim="surface", case=f"26x36 surface, {label} "
                                                 f"({chk['verified']}/{chk['n']} verified)",
                             ccblade=_fmt_t(s["ccblade"]), rotoropt=_fmt_t(s["rotoropt"]),
                             value=s["ratio"], load=s["load"], build=s["first"]))
    d = res.get("design")
    if d:
        same = d["cp_rot_own"] >= d["cp_ccb_own"] - aims.CP_TOLERANCE
        rows.append(dict(aim="design", case=f"design N=50, C_P {d['cp_rot_own']:.6f} vs "
                                            f"{d['cp_ccb_own']:.6f}",
                         ccblade=_fmt_t(d["ccblade"]), rotoropt=_fmt_t(d["rotoropt"]),
                         value=d["ratio"], load=d["load"], build=d["first"], extra_ok=same))
    sw = res.get("sweep")
    if sw:
        n0, n1 = sw["rows"][0]["N"], sw["rows"][-1]["N"]
        it = sw.get("exponent_iterations")
        rows.append(dict(aim="exponent", case=f"design N={n0}..{n1} (iterations ~ N^"
                                              f"{it:.2f})" if it is not None else "design sweep",
                         ccblade="-", rotoropt=" / ".join(f"{r['time']:.2f}" for r in sw["rows"]),
                         value=sw["exponent"], load=None, build=None))
    s = res.get("schedule")
    if s:
        rows.append(dict(aim="schedule", case=f"schedule 45 speeds, N=30 ({s['optimal']}/{s['n']} "
                                              "optimal)",
                         ccblade=_fmt_t(s["ccblade"]), rotoropt=_fmt_t(s["rotoropt"]),
                         value=s["rotoropt"], ratio=s["ratio"], load=s["load"], build=s["first"]))
    st = res.get("study")
    if st:
        rows.append(dict(aim="study", case=f"study 100 points serial ({st['optimal']}/{st['n']} "
                                           "optimal)",
                         ccblade="-", rotoropt=_fmt_t(st["rotoropt"]), value=st["rotoropt"],
                         load=st["load"], build=st["first"]))
    return rows


def print_summary(res: dict) -> list[dict]:
    hr("Summary: the aims next to the measurements (compile time excluded from the timed rounds)")
    rows = summary_rows(res)
    print(f"{'case':<52} {'CCBlade':>11} {'rotoropt':>22} {'measured':>9} {'aim':>8} "
          f"{'verdict':>8} {'1st run s':>9} {'load start->end':>15}")
    for r in rows:
        a = aims.AIMS[r["aim"]]
        v = r["value"]
        r["verdict"] = a.verdict(v, extra_ok=r.get("extra_ok", True))
        if v is None:
            meas = "-"
        elif a.kind == "ratio":
            meas = f"{v:.1f}x"
        elif a.kind == "time":
            meas = f"{v:.3f} s"
        else:
            meas = f"N^{v:.2f}"
        if r.get("ratio"):
            meas += f" ({r['ratio']:.0f}x)"
        la = r.get("load")
        load = f"{la[0]:.1f} -> {la[1]:.1f}" if la and None not in la else "-"
        b = f"{r['build']:.2f}" if r.get("build") is not None else "-"
        print(f"{r['case']:<52} {r['ccblade']:>11} {r['rotoropt']:>22} {meas:>9} "
              f"{a.target_text():>8} {r['verdict']:>8} {b:>9} {load:>15}")
    cold = res.get("cold")
    if cold:
        for name, c in cold.items():
            print(f"cold start ({name}): fresh cache {c['cold']:.1f} s, warm cache {c['warm']:.1f} s, "
                  f"{c['cache_files']} cache files  ({' && '.join(c['commands'])})")
    print("ratio = CCBlade time / rotoropt time, medians of interleaved rounds; '1st run' = "
          "rotoropt's first call on a new model (build, compile or cache load, solve), not in "
          "the ratio; design verdict also needs rotoropt's C_P >= CCBlade's - "
          f"{aims.CP_TOLERANCE:g} (each optimum analysed by its own code); schedule: measured = "
          "rotoropt's time (ratio to CCBlade + SLSQP in brackets)")
    return rows


# --------------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer rounds, design sweep N = 25, 50, 100 (under ~3 min)")
    ap.add_argument("--only", nargs="*", choices=PARTS, default=list(PARTS))
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers to this file")
    args = ap.parse_args(argv)
    common.shared("iea15-openfast")
    common.shared("nrel5mw")
    import casadi

    import rotoropt

    t_start = time.perf_counter()
    print(f"rotoropt benchmarks, {_dt.datetime.now().isoformat(timespec='minutes')}; rotoropt "
          f"{rotoropt.__version__} ({common.source_state()}); python {platform.python_version()}, "
          f"numpy {np.__version__}, casadi {casadi.__version__}, {os.cpu_count()} CPUs "
          f"({platform.machine()}); load average {_load()} at start; "
          f"{'quick' if args.quick else 'full'} run")
    try:
        from rotoropt import compiled

        print(f"compiled functions: {'on' if compiled.enabled() else 'OFF'}, cache "
              f"{compiled.cache_dir()}")
    except Exception as exc:  # older rotoropt: no compiled module
        print(f"[rotoropt.compiled not available: {type(exc).__name__}: {exc}]")
    cc = common.ccblade_module()
    if cc:
        try:
            import wisdem

            print(f"CCBlade from wisdem {wisdem.__version__}")
        except Exception:  # version only
            pass
    res: dict = dict(date=_dt.date.today().isoformat(), cpus=os.cpu_count(),
                     source=common.source_state(), quick=args.quick)
    if "point" in args.only:
        res["point"] = part_point(cc, args.quick)
    if "design" in args.only:
        res["design"] = part_design(cc, args.quick)
    if "sweep" in args.only:
        res["sweep"] = part_sweep(args.quick)
    if "schedule" in args.only:
        res["schedule"] = part_schedule(cc, args.quick)
    if "study" in args.only:
        res["study"] = part_study(args.quick)
    if "cold" in args.only:
        res["cold"] = part_cold(args.quick)
    res["summary"] = print_summary(res)
    res["wall_time"] = time.perf_counter() - t_start
    print(f"total wall time {res['wall_time']:.0f} s; load average at the end {_load()}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=1, default=_json_default))
        print(f"wrote {args.json}")
    return 0


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


if __name__ == "__main__":
    raise SystemExit(main())
