"""Shared builders for the benchmarks: the same rotor in rotoropt and in CCBlade.

Everything is read at run time from the public reference data beside the checkout
(``../shared/data``, see its README); nothing is copied into the repository.

* :func:`nrel5mw_stations` / :func:`resample` — the 17 CCBlade stations of the NREL
  5-MW blade, or N stations with chord and twist interpolated linearly and the airfoil
  of the nearest original station.
* :func:`nrel5mw_rotoropt` / :func:`nrel5mw_ccblade` — that blade as a rotoropt
  :class:`~rotoropt.rotor.Rotor` and as a ``wisdem.ccblade`` ``CCBlade`` with the same
  settings (precone, tilt, shear, hub height, ρ, μ, Prandtl tip and hub loss, drag in
  the induction).
* :func:`iea15_stations` — the 50-node IEA-15-240-RWT AeroDyn v15 blade and its polars.
* :func:`read_v13_like_airfoilprep` — an independent AeroDyn v13 reader that follows
  CCBlade's ``airfoilprep.Airfoil.initFromAerodynFile`` + ``createDataGrid`` (WISDEM's
  copy of CCBlade no longer ships ``CCAirfoil.initFromAerodynFile``).

Sign conventions (checked against CCBlade's Fortran ``defineCurvature`` /
``windComponents``, which rotoropt's :func:`rotoropt.bemt.curvature` and
:func:`rotoropt.bemt.wind_components` copy term by term): rotoropt's ``precone_deg`` and
``tilt_deg`` are passed to CCBlade unchanged. AeroDyn/ElastoDyn write both with the
opposite sign (NREL 5-MW: PreCone −2.5, ShftTilt −5 ↔ CCBlade 2.5, 5; IEA-15: −4, −6 ↔
4, 6).
"""

from __future__ import annotations

import csv
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"

# The benchmarks time the compiled core: IPOPT's NLP functions compiled before the first
# solve (the untimed first run compiles them or loads them from the cache), not from a
# problem's third solve on (rotoropt.nlp.sand.COMPILE_NLP). ROTOROPT_COMPILE_NLP=0
# times CasADi's VM instead.
os.environ.setdefault("ROTOROPT_COMPILE_NLP", "1")

#: NREL 5-MW settings of CCBlade's ``docs/examples/example.py``.
NREL5MW = dict(B=3, Rhub=1.5, Rtip=63.0, precone=2.5, tilt=5.0, hub_height=90.0, rho=1.225,
               mu=1.81206e-5, shear=0.2)
#: IEA-15-240-RWT as its OpenFAST model gives it (AeroDyn signs flipped to CCBlade's).
IEA15 = dict(B=3, Rhub=3.97, precone=4.0, tilt=6.0, hub_height=150.0, rho=1.225, mu=1.81206e-5)

RPM = np.pi / 30.0


# ----------------------------------------------------------------- environment checks


def shared(*parts: str) -> Path:
    """A path in ``../shared/data``; exit with a clear message if it is absent."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        sys.exit(f"benchmarks: reference data not found: {path}\n"
                 "  (the public data set ../shared/data must sit beside the checkout; "
                 "see ../shared/data/README.md)")
    return path


def ccblade_module():
    """``(CCBlade, CCAirfoil)`` from wisdem, or ``None`` with the reason printed once."""
    try:
        from wisdem.ccblade.ccblade import CCAirfoil, CCBlade
    except Exception as exc:  # ImportError, or a broken compiled extension
        print(f"[CCBlade not available ({type(exc).__name__}: {exc}); "
              "skipping every CCBlade part. Install with `pip install wisdem`.]")
        return None
    return CCBlade, CCAirfoil


def source_state() -> str:
    """The checkout's commit and any uncommitted change under ``rotoropt/`` (read-only git)."""
    import subprocess

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "rotoropt"], cwd=REPO,
                               text=True, capture_output=True, timeout=10).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return "commit unknown"
    changed = [ln[3:] for ln in dirty if ln.strip()]
    return f"commit {head or 'unknown'}" + (
        f" + uncommitted changes in {', '.join(changed)}" if changed else "")


# ----------------------------------------------------------------------------- timing


def median_time(fn, repeats: int, *, min_time: float = 0.0) -> float:
    """Median wall time (s) of ``fn()`` over ``repeats`` calls (at least ``min_time`` s total)."""
    times = []
    t_start = time.perf_counter()
    while len(times) < repeats or (time.perf_counter() - t_start < min_time and len(times) < 10000):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def interleaved_medians(fns: dict, repeats: int) -> dict:
    """Median wall time (s) of each callable, timed round-robin (one call of each per round).

    Interleaving makes the codes compared share whatever load the machine has at the
    time, so that their ratio is steadier than that of two separate timing loops. The
    order is shuffled every round (fixed seed): a call that follows a heavy one runs with
    colder caches, which otherwise biases whichever callable comes first.
    """
    times: dict = {k: [] for k in fns}
    rng = np.random.default_rng(12345)
    keys = list(fns)
    for _ in range(repeats):
        for i in rng.permutation(len(keys)):
            k, fn = keys[i], fns[keys[i]]
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return {k: float(np.median(v)) for k, v in times.items()}


def load_average() -> float | None:
    """The 1-minute load average (None where the OS does not report it)."""
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return None


# ------------------------------------------------------------- compiled-function stats


def compile_stats() -> dict | None:
    """``rotoropt.compiled.stats()`` as a dict (None where the module or a field is missing)."""
    try:
        from rotoropt import compiled

        s = compiled.stats()
    except Exception:  # the module is optional for a benchmark: report what is there
        return None
    out = {}
    for k in ("codegen_time", "compile_time", "load_time", "compiled", "loaded", "rebuilt",
              "fallbacks"):
        v = getattr(s, k, None)
        if v is not None:
            out[k] = float(v)
    return out


def stats_delta(a: dict | None, b: dict | None) -> dict | None:
    if a is None or b is None:
        return None
    return {k: b[k] - a.get(k, 0.0) for k in b}


def describe_compile(d: dict | None) -> str:
    if d is None:
        return "compile stats unavailable"
    t = d.get("codegen_time", 0.0) + d.get("compile_time", 0.0) + d.get("load_time", 0.0)
    return (f"codegen {d.get('codegen_time', 0.0):.2f} s + compile {d.get('compile_time', 0.0):.2f} s"
            f" + load {d.get('load_time', 0.0):.3f} s = {t:.2f} s; libraries compiled "
            f"{int(d.get('compiled', 0))}, loaded from cache {int(d.get('loaded', 0))}, "
            f"VM fallbacks {int(d.get('fallbacks', 0))}")


def load_text(la0, la1) -> str:
    if la0 is None or la1 is None:
        return "load n/a"
    return f"load {la0:.1f} -> {la1:.1f}, {os.cpu_count()} CPUs"


# ------------------------------------------------------------------------ the 5-MW blade


@dataclass(frozen=True)
class Stations:
    """Blade stations common to both codes (r from the rotor centre, m; twist deg)."""

    r: np.ndarray
    chord: np.ndarray
    twist: np.ndarray
    airfoil: tuple[str, ...]  # airfoil name per station
    files: dict  # name -> polar file path

    @property
    def n(self) -> int:
        return int(self.r.size)


def nrel5mw_stations() -> Stations:
    """The 17 stations of ``nrel5mw/blade.csv`` (CCBlade's example)."""
    path = shared("nrel5mw", "blade.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    names, files = [], {}
    for row in rows:
        rel = row["airfoil_file"]
        nm = rel.rsplit("/", 1)[-1].removesuffix(".dat")
        files.setdefault(nm, path.parent / rel)
        names.append(nm)
    return Stations(r=np.array([float(x["r"]) for x in rows]),
                    chord=np.array([float(x["chord"]) for x in rows]),
                    twist=np.array([float(x["twist_deg"]) for x in rows]),
                    airfoil=tuple(names), files=files)


def resample(st: Stations, n: int) -> Stations:
    """``n`` equally spaced stations over the span of ``st`` (same first and last station).

    Chord and twist are interpolated linearly; each new station takes the airfoil of
    the nearest original station. ``n`` equal to the original count returns ``st``.
    """
    if n == st.n:
        return st
    r = np.linspace(st.r[0], st.r[-1], n)
    nearest = np.argmin(np.abs(r[:, None] - st.r[None, :]), axis=1)
    return Stations(r=r, chord=np.interp(r, st.r, st.chord), twist=np.interp(r, st.r, st.twist),
                    airfoil=tuple(st.airfoil[i] for i in nearest), files=st.files)


# -------------------------------------------------------------------------- polar tables


@dataclass(frozen=True)
class Table:
    """One polar table: α (deg), C_L, C_D, C_M, Re."""

    alpha: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    re: float
    dropped: int = 0  # duplicate α rows removed


def read_v13_like_airfoilprep(path: Path) -> Table:
    """Read an AeroDyn v13 file the way CCBlade's airfoilprep does (first table only).

    Three header lines, the table count, then per table the Reynolds number (millions),
    eight parameter lines and rows ``α C_L C_D C_M`` up to ``EOT`` or the end of the
    file. A repeated α (``DU25_A17.dat`` has one) is dropped, keeping the first row, as
    ``np.union1d`` in airfoilprep's grid does; a spline needs increasing α.
    """
    lines = Path(path).read_text().splitlines()
    i = 3
    n_tables = int(lines[i].split()[0])
    if n_tables < 1:
        raise ValueError(f"{path}: no table")
    i += 1
    re = float(lines[i].split()[0]) * 1e6
    i += 9
    rows = []
    while i < len(lines):
        s = lines[i].strip()
        i += 1
        if not s:
            continue
        if "EOT" in s:
            break
        rows.append([float(x) for x in s.split()[:4]])
    data = np.array(rows)
    _, keep = np.unique(data[:, 0], return_index=True)
    keep = np.sort(keep)
    d = data[keep]
    return Table(d[:, 0], d[:, 1], d[:, 2], d[:, 3], re, dropped=len(data) - len(d))


def read_v15_table(path: Path) -> Table:
    """Read the first table of an AeroDyn v15 polar independently of rotoropt's reader.

    Takes ``Re`` (millions) and ``NumAlf`` from their keyword lines and the next
    ``NumAlf`` numeric rows ``α C_L C_D [C_M]`` (comment lines start with ``!``).
    WISDEM's own ``Polar`` reader fails on this pandas version, so the benchmark reads
    the tables itself and checks them against rotoropt's reader.
    """
    lines = Path(path).read_text().splitlines()
    re = 1e6
    n = None
    i = 0
    while i < len(lines):
        tok = lines[i].split()
        i += 1
        if len(tok) >= 2 and tok[1].lower() == "re" and n is None:
            re = float(tok[0]) * 1e6
        if len(tok) >= 2 and tok[1].lower() == "numalf":
            n = int(tok[0])
            break
    if n is None:
        raise ValueError(f"{path}: no NumAlf line")
    rows = []
    while i < len(lines) and len(rows) < n:
        s = lines[i].strip()
        i += 1
        if not s or s.startswith("!"):
            continue
        rows.append([float(x) for x in s.split()[:4]])
    d = np.array(rows)
    cm = d[:, 3] if d.shape[1] > 3 else np.zeros(len(d))
    return Table(d[:, 0], d[:, 1], d[:, 2], cm, re)


def tables_from_rotoropt(airfoil) -> Table:
    """The first (only) table of a rotoropt :class:`~rotoropt.polars.table.Airfoil` as a :class:`Table`."""
    p = airfoil.polars[0]
    cm = p.cm if p.cm is not None else np.zeros_like(p.cl)
    return Table(np.asarray(p.alpha_deg), np.asarray(p.cl), np.asarray(p.cd), np.asarray(cm),
                 float(p.re or 1e6))


# --------------------------------------------------------------------------- rotoropt


def rotoropt_airfoils(files: dict):
    """rotoropt Airfoils read by :func:`rotoropt.formats.aerodyn_polar.read_aerodyn_polar`."""
    from rotoropt.formats.aerodyn_polar import read_aerodyn_polar

    return {nm: read_aerodyn_polar(p, name=nm) for nm, p in files.items()}


def ccblade_sampled_airfoils(ccairfoils: dict, step_deg: float = 0.25):
    """rotoropt Airfoils whose tables are CCBlade's fitted splines sampled every ``step_deg``.

    Run through rotoropt (which interpolates its tables with a cubic spline), these give
    rotoropt CCBlade's smoothed polars to ~1e-5, which isolates every other difference.
    """
    from rotoropt.polars.table import Airfoil, Polar

    alpha = np.arange(-180.0, 180.0 + 1e-9, step_deg)
    out = {}
    for nm, af in ccairfoils.items():
        a = np.radians(alpha)
        cl = af.cl_spline.ev(a, 1e6)
        cd = af.cd_spline.ev(a, 1e6)
        out[nm] = Airfoil(nm, (Polar(alpha, cl, np.maximum(cd, 1e-4), re=1e6,
                                     source=f"CCBlade spline of {nm}"),),
                          source=f"CCBlade spline of {nm}")
    return out


def rotoropt_rotor(st: Stations, *, airfoils: dict, B: int, Rhub: float, Rtip: float,
                   precone: float, tilt: float, hub_height: float, rho: float, mu: float,
                   shear: float, name: str = "rotor"):
    from rotoropt.rotor import Blade, Environment, Rotor

    blade = Blade(span=st.r, chord=st.chord, twist_deg=st.twist,
                  airfoils=tuple(((nm, 1.0),) for nm in st.airfoil), source=f"<{name}>")
    used = {nm: airfoils[nm] for nm in blade.airfoil_names}
    return Rotor(n_blades=B, hub_radius=Rhub, tip_radius=Rtip, blade=blade, airfoils=used,
                 precone_deg=precone, tilt_deg=tilt, hub_height=hub_height, name=name,
                 source=f"<{name}>", environment=Environment(rho=rho, mu=mu, shear_exponent=shear))


def ccblade_compatible_options(*, n_sectors: int | None, smoothing: float = 0.0):
    """rotoropt options that match CCBlade's defaults (Prandtl tip + hub, Buhl, usecd=True)."""
    from rotoropt.analysis.operating import AnalysisOptions
    from rotoropt.bemt import Closure
    from rotoropt.polars.options import PolarOptions

    return AnalysisOptions(closure=Closure(drag_in_induction=True, precone_closure="ccblade"),
                           n_sectors=n_sectors, polars=PolarOptions(smoothing=smoothing))


# ---------------------------------------------------------------------------- CCBlade


def ccairfoils(tables: dict, CCAirfoil) -> dict:
    """CCAirfoil per name from :class:`Table` s (what ``initFromAerodynFile`` builds)."""
    return {nm: CCAirfoil(t.alpha, [t.re], t.cl, t.cd, t.cm, AFName=nm) for nm, t in tables.items()}


def ccblade_rotor(st: Stations, *, afs: dict, CCBlade, B: int, Rhub: float, Rtip: float,
                  precone: float, tilt: float, hub_height: float, rho: float, mu: float,
                  shear: float, n_sector: int = 4):
    af = [afs[nm] for nm in st.airfoil]
    return CCBlade(st.r, st.chord, st.twist, af, Rhub, Rtip, B, rho, mu, precone, tilt, 0.0,
                   shearExp=shear, hubHt=hub_height, nSector=n_sector, tiploss=True, hubloss=True,
                   wakerotation=True, usecd=True)


def ccblade_point(rotor, U: float, rpm: float, pitch: float) -> dict:
    """P, T, Q, CP, CT, CQ of one point: ``evaluate([U], [Ω], [θ], coefficients=True)``."""
    out, _ = rotor.evaluate([U], [rpm], [pitch], coefficients=True)
    return {k: float(out[k][0]) for k in ("P", "T", "Q", "CP", "CT", "CQ")}


# ------------------------------------------------------------------------ the IEA-15 blade


def iea15_stations():
    """The 50-node IEA-15 AeroDyn v15 blade: all nodes, and the rotoropt airfoils by node.

    Returns ``(stations, Rtip, precurve, presweep, airfoils)``; ``stations.r`` is
    BlSpn + R_hub. Node 1 sits exactly at the hub and node 50 at (or within 1e-4 m of)
    the tip: :func:`interior` drops them for both codes.
    """
    from rotoropt.formats.aerodyn_blade import read_aerodyn_blade
    from rotoropt.formats.aerodyn_polar import read_aerodyn_polar

    base = shared("iea15-openfast")
    blade = read_aerodyn_blade(base / "IEA-15-240-RWT_AeroDyn15_blade.dat")
    files = sorted((base / "Airfoils").glob("IEA-15-240-RWT_AeroDyn15_Polar_*.dat"))
    if len(files) < int(blade.af_id.max()):
        sys.exit(f"benchmarks: {base / 'Airfoils'} has {len(files)} polars, the blade needs "
                 f"{int(blade.af_id.max())}")
    names = [f"Polar_{i - 1:02d}" for i in blade.af_id]
    airfoils = {}
    for nm in set(names):
        airfoils[nm] = read_aerodyn_polar(base / "Airfoils" / f"IEA-15-240-RWT_AeroDyn15_{nm}.dat",
                                          name=nm)
    r = np.asarray(blade.span) + IEA15["Rhub"]
    st = Stations(r=r, chord=np.asarray(blade.chord), twist=np.asarray(blade.twist_deg),
                  airfoil=tuple(names), files={})
    return st, blade, airfoils


def subset(st: Stations, mask) -> Stations:
    mask = np.asarray(mask)
    return Stations(r=st.r[mask], chord=st.chord[mask], twist=st.twist[mask],
                    airfoil=tuple(a for a, m in zip(st.airfoil, mask) if m), files=st.files)
