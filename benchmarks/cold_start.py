"""Cold start: the first run on a fresh machine (empty compile cache) against a warm second run.

Each command runs in its own subprocess (``python -m rotoropt ...``) with
``ROTOROPT_CACHE_DIR`` pointing at a new empty temporary folder: the first run
generates, compiles and caches every compiled function it needs (what a new user
waits for once), the second run with the same folder loads them. Wall times of the
whole process (Python start and imports included) are printed for both, with the
number of cache files the first run left behind.

Run ``python benchmarks/cold_start.py`` (``--only run`` / ``--only readme``).
A benchmark, not a test: nothing is asserted, but a command that fails stops the
script with its output.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: The bundled main problem: the IEA-15 maximum-C_P chord/twist design.
MAIN_PROBLEM = "problems/iea15_max_cp.toml"


def commands(out: Path) -> dict[str, list[list[str]]]:
    """Named command sequences (each a list of ``rotoropt`` argument lists)."""
    return {
        "run": [["run", MAIN_PROBLEM, "--out", str(out / "run")]],
        # the README's first command line: one operating point and the C_P surface
        "readme": [["analyze", "IEA-15-240-RWT", "--wind", "10.59", "--rpm", "7.56", "--pitch", "0"],
                   ["surface", "IEA-15-240-RWT", "--tsr", "2:14:0.5", "--pitch", "-5:30:1",
                    "--wind", "10", "--out", str(out / "surface"), "--quiet"]],
    }


def _run(args: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "rotoropt", *args], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=1800)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"`rotoropt {' '.join(args)}` exited with {p.returncode}:\n"
                           f"{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return wall


def measure(which=("run", "readme")) -> dict:
    """Cold and warm wall time (s) of each named command sequence; cache files counted."""
    out = {}
    for name in which:
        with tempfile.TemporaryDirectory(prefix="rotoropt-cold-") as tmp:
            tmp = Path(tmp)
            cache = tmp / "cache"
            cache.mkdir()
            env = dict(os.environ, ROTOROPT_CACHE_DIR=str(cache), MPLBACKEND="Agg")
            # a user's defaults: the other benchmarks force the NLP functions compiled
            env.pop("ROTOROPT_COMPILE", None)
            env.pop("ROTOROPT_COMPILE_NLP", None)
            seq = commands(tmp)[name]
            la0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
            cold = sum(_run(a, env) for a in seq)
            files = sum(1 for f in cache.rglob("*") if f.is_file())
            warm = sum(_run(a, env) for a in seq)
            la1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
            out[name] = dict(commands=[" ".join(["rotoropt", *a]).replace(str(tmp), "TMP")
                                       for a in seq],
                             cold=cold, warm=warm, cache_files=files, load=(la0, la1))
    return out


def print_results(res: dict) -> None:
    for r in res.values():
        print(f"  {' && '.join(r['commands'])}")
        la = r["load"]
        load = f"load {la[0]:.1f} -> {la[1]:.1f}" if None not in la else "load n/a"
        print(f"    fresh cache (first run on a new machine): {r['cold']:.1f} s; second run, cache "
              f"warm: {r['warm']:.1f} s; {r['cache_files']} files in the cache after the first "
              f"run  [{load}, {os.cpu_count()} CPUs]", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=("run", "readme"), nargs="*", default=["run", "readme"])
    args = ap.parse_args(argv)
    print_results(measure(args.only))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
