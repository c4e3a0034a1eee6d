"""Benchmark: the IEA-15 thrust-cap study, cold starts against continuation against a process pool.

Run ``python benchmarks/study.py`` from the repository root (about two minutes on a quiet
2-core machine); ``--points 20`` for one size, ``--dask`` to add a Dask LocalCluster on
127.0.0.1, ``--help`` for the options. It asserts nothing about time.

The study
    ``problems/iea15_thrust_cap_study.toml``: the IEA-15-240-RWT maximum-C_P problem
    (``iea15_max_cp.toml``: V = 10 m/s, TSR 9, pitch 0, 8 + 8 B-spline control points,
    chord <= the reference maximum, a <= 0.5) at N = 30 stations, tilt off, one azimuth
    sector, with a thrust cap swept from 100 % to 60 % of the unconstrained optimum's
    thrust. The benchmark replaces the sweep's 21 points by ``--points`` (default 20 and
    100) evenly spaced fractions.

The three ways (each in a fresh results folder, figures off)
    * **serial, cold** — ``run_study(..., continuation=False)``: every point starts from
      the reference blade (the way a loop of independent design runs would solve it);
    * **serial, continuation** — one chunk, each point warm-started from its neighbour
      (the first from the unconstrained optimum);
    * **process pool, 2 workers** — two contiguous chunks on a spawn-context
      ``ProcessPoolExecutor``, each continued internally;
    * (``--dask``) **Dask LocalCluster, 2 workers** — the same two chunks.

    All include the one unconstrained solve per process that sets the caps (the
    anchor) and, for the pool and Dask, starting the workers (importing CasADi,
    building the model in each). "wall" is ``run_study``'s wall time, "solve" the sum of
    the points' ``solve_time`` (NLP assembly + IPOPT), "iterations" the points' IPOPT
    iterations (the anchor's not counted).

``--split`` (serial runs only) also splits each run's wall time: IPOPT's NLP function
evaluations (the sum of its ``t_wall_nlp_*`` statistics), IPOPT itself (the solver calls
less those; both over every solve, the anchor's included) and everything else (problem
files, building the problems, assembling and polishing each solve, the float
verification, the store, the table), of which it names the float verification of the
designs and the set-up (reading the turbine, building the model, the reference
analyses).

Also printed: how far the cold-start front lies from the continuation front
(max |dC_P|: the problem has nearby local optima), whether each front is monotone,
and the largest difference between the shadow price and the central finite-difference
slope of the front, relative to the slope ("price/FD"; large next to the unconstrained
end, where the price goes to zero) and to the largest price of the front ("of max"),
and every point that is not optimal.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
STUDY = REPO / "problems" / "iea15_thrust_cap_study.toml"


def make_study(n_points: int):
    from rotoropt.files.tomlfile import read_toml
    from rotoropt.study.spec import study_from_dict

    doc = read_toml(STUDY, what="study file")
    doc["sweep"][0]["num"] = n_points
    doc["name"] = f"bench_thrust_cap_{n_points}"
    return study_from_dict(doc, source=os.fspath(STUDY), folder=STUDY.parent,
                           default_name=doc["name"])


class _Timed:
    """An IPOPT solver whose calls are timed and whose statistics are kept (``--split``).

    Called directly or through ``evaluate`` (the numpy-buffer call, where the solver has
    one). A solver's ``stats()`` may describe its last call only once, so the statistics
    read here are what this wrapper's ``stats()`` returns next."""

    calls: list[dict] = []

    def __init__(self, solver):
        self.solver = solver
        self._stats = None

    def _timed(self, call, *a, **kw):
        t0 = time.perf_counter()
        out = call(*a, **kw)
        dt = time.perf_counter() - t0
        stats = self.solver.stats() if hasattr(self.solver, "stats") else {}
        self._stats = stats
        fn = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
        self.calls.append({"call": dt, "functions": fn})
        return out

    def __call__(self, *a, **kw):
        return self._timed(self.solver, *a, **kw)

    def evaluate(self, *a, **kw):
        return self._timed(self.solver.evaluate, *a, **kw)

    def stats(self):
        st, self._stats = self._stats, None
        return st if st is not None else self.solver.stats()

    def __getattr__(self, name):
        return getattr(self.solver, name)


#: Seconds spent in the parts of "everything else" that ``--split`` names.
_PARTS: dict[str, float] = {}


def _timed_part(owner, name: str, part: str) -> None:
    """Replace ``owner.name`` by a wrapper that adds its wall time to ``_PARTS[part]``."""
    real = getattr(owner, name)
    if getattr(real, "timed", False):
        return

    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        try:
            return real(*a, **kw)
        finally:
            _PARTS[part] = _PARTS.get(part, 0.0) + time.perf_counter() - t0

    wrapper.timed = True
    setattr(owner, name, wrapper)


def _time_solvers() -> None:
    """Wrap BuiltProblem.solver so that every IPOPT call of this process is timed, and
    the study's float verification and model set-up (turbine, model, reference
    analyses) as the point solver calls them."""
    from rotoropt.nlp import sand
    from rotoropt.study import driver, points

    _timed_part(points, "verify_design", "verification")
    for name in ("build_model", "reference_analyses"):
        _timed_part(points, name, "set-up")
    _timed_part(driver, "load_turbine", "set-up")
    real = sand.BuiltProblem.solver
    if getattr(real, "timed", False):
        return

    def solver(self, *a, **kw):
        return _Timed(real(self, *a, **kw))

    solver.timed = True
    sand.BuiltProblem.solver = solver


def run(study, out: Path, split: bool = False, **kw):
    from rotoropt.study.driver import run_study

    _Timed.calls.clear()
    _PARTS.clear()
    t0 = time.perf_counter()
    o = run_study(study, out, figures=False, fresh=True, **kw)
    wall = time.perf_counter() - t0
    calls = list(_Timed.calls) if split else []
    s = o.summary
    cp = np.array([r["objective"] if r and r["status"] == "optimal" else np.nan
                   for r in o.records])
    bad = [(p["index"], p["status"], p["solver_status"]) for p in s["not_optimal"]]
    return {"wall": wall, "solve": s["solve_time_s_total"], "iterations": s["iterations_total"],
            "bad": bad,
            "optimal": s["counts"]["optimal"], "n": s["n_points"], "cp": cp,
            "monotone": s["front"]["checks"]["monotone"],
            "fd": s["front"]["checks"]["price_vs_fd_max_rel_diff"],
            "fd_abs": s["front"]["checks"]["price_vs_fd_max_diff_per_max_price"],
            "split": None if not calls else {
                "functions": sum(c["functions"] for c in calls),
                "ipopt": sum(c["call"] - c["functions"] for c in calls),
                "solves": len(calls), **_PARTS}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, nargs="+", default=[20, 100],
                    help="study sizes (default 20 100)")
    ap.add_argument("--workers", type=int, default=2, help="pool / Dask workers (default 2)")
    ap.add_argument("--dask", action="store_true", help="also run on a Dask LocalCluster")
    ap.add_argument("--serial-only", action="store_true",
                    help="only the serial runs (cold starts and continuation)")
    ap.add_argument("--continuation-only", action="store_true",
                    help="only the serial run with continuation (the aim's case)")
    ap.add_argument("--split", action="store_true",
                    help="split the serial runs' wall time: NLP functions, IPOPT, the rest")
    args = ap.parse_args(argv)
    if args.split:
        _time_solvers()

    import casadi

    print(f"rotoropt study benchmark, {time.strftime('%Y-%m-%d')}: Python "
          f"{platform.python_version()}, casadi {casadi.__version__}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")
    ways = [("serial, cold starts", dict(continuation=False)),
            ("serial, continuation", dict()),
            (f"process pool, {args.workers} workers", dict(executor="process",
                                                           workers=args.workers))]
    if args.serial_only:
        ways = ways[:2]
    if args.continuation_only:
        ways = ways[1:2]
    if args.dask:
        ways.append((f"Dask LocalCluster, {args.workers} workers",
                     dict(executor="dask", workers=args.workers)))
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.points:
            study = make_study(n)
            print(f"\n{n} points (thrust cap 100 % .. 60 % of the unconstrained thrust), "
                  f"N = 30 stations, 1 sector")
            print(f"  {'':32s} {'wall s':>7s} {'solve s':>8s} {'iters':>6s} {'it/pt':>6s} "
                  f"{'optimal':>8s} {'monotone':>8s} {'price/FD':>9s} {'(of max)':>9s} "
                  f"{'max|dC_P| vs cont.':>19s}")
            res = {}
            for label, kw in ways:
                r = run(study, Path(tmp) / f"{n}_{len(res)}",
                        split=args.split and kw.get("executor", "serial") == "serial", **kw)
                res[label] = r
            ref = res["serial, continuation"]["cp"]
            for label, r in res.items():
                d = np.nanmax(np.abs(r["cp"] - ref))
                fd = f"{100 * r['fd']:.2f} %" if r["fd"] is not None else "-"
                fda = f"{100 * r['fd_abs']:.2f} %" if r["fd_abs"] is not None else "-"
                print(f"  {label:32s} {r['wall']:7.2f} {r['solve']:8.2f} {r['iterations']:6d} "
                      f"{r['iterations'] / r['n']:6.1f} {r['optimal']:4d}/{r['n']:<3d} "
                      f"{'yes' if r['monotone'] else 'NO':>8s} {fd:>9s} {fda:>9s} {d:19.2e}")
            for label, r in res.items():
                sp = r["split"]
                if sp:
                    print(f"  {label}: NLP functions {sp['functions']:.2f} s, IPOPT "
                          f"{sp['ipopt']:.2f} s ({1e3 * sp['ipopt'] / sp['solves']:.1f} ms a "
                          f"solve, {sp['solves']} solves with the anchor's), everything else "
                          f"{r['wall'] - sp['functions'] - sp['ipopt']:.2f} s, of which the "
                          f"float verification {sp.get('verification', 0.0):.2f} s and the "
                          f"turbine, model and reference analyses {sp.get('set-up', 0.0):.2f} s")
            for label, r in res.items():
                for i, st, solver in r["bad"]:
                    print(f"  {label}: point {i} {st} ({solver})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
