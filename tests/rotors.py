"""Rotors for the physics and solver tests (a helper module, import it: ``from rotors import ...``).

* :func:`thin_airfoil_polar` — a synthetic full-range (−180…180°) table: thin-aerofoil
  lift C_L = 2π α blended smoothly into flat-plate post-stall lift 2 sin α cos α, and a
  small profile drag plus flat-plate drag 2 sin²α post-stall. It needs no extrapolation.
* :func:`synthetic_rotor` — a small three-bladed rotor on that polar, built from the
  Rotor/Blade/Airfoil/Polar classes only (no file readers).
* :func:`nrel5mw_rotor` — the NREL 5-MW rotor (17 CCBlade stations, AeroDyn v13 polars
  from ``../shared/data/nrel5mw``); skips the calling test when the data are absent.
* :func:`station_namespace` — the station record :func:`rotoropt.bemt.station_state`
  reads, for unit tests of the closure without a rotor.
"""

from __future__ import annotations

import csv
import dataclasses
from functools import lru_cache

import numpy as np
from conftest import shared_path

from rotoropt.analysis.operating import Stations
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Blade, Rotor

NREL5MW_HUB_RADIUS = 1.5
NREL5MW_TIP_RADIUS = 63.0
NREL5MW_PRECONE_DEG = 2.5
NREL5MW_HUB_HEIGHT = 90.0


def thin_airfoil_polar(*, stall_deg: float = 14.0, width_deg: float = 2.0, cd0: float = 0.008,
                       step_deg: float = 1.0, name: str = "thin", re: float | None = 1e6) -> Polar:
    """Full-range synthetic polar: C_L = 2πα pre-stall, flat plate post-stall (periodic at ±180°)."""
    alpha_deg = np.arange(-180.0, 180.0 + 1e-9, step_deg)
    a = np.radians(alpha_deg)
    # attached-flow weight: 1 around α = 0, 0 beyond the stall angle (either sign)
    w = 1.0 / (1.0 + np.exp((np.abs(alpha_deg) - stall_deg) / width_deg))
    cl = w * 2.0 * np.pi * a + (1.0 - w) * 2.0 * np.sin(a) * np.cos(a)
    cd = cd0 + (1.0 - w) * 2.0 * np.sin(a) ** 2
    return Polar(alpha_deg, cl, cd, re=re, source=f"synthetic:{name}")


def linear_lift_polar(*, cd0: float = 0.0, name: str = "linear") -> Polar:
    """C_L = 2π α over −30…30° (constant slope, for the ideal-rotor checks), flat plate beyond."""
    return thin_airfoil_polar(stall_deg=40.0, width_deg=1.5, cd0=cd0, step_deg=0.5, name=name)


def synthetic_rotor(*, n_stations: int = 20, hub_radius: float = 2.0, tip_radius: float = 40.0,
                    precone_deg: float = 0.0, tilt_deg: float = 0.0, n_blades: int = 3,
                    design_tsr: float = 7.0, design_alpha_deg: float = 6.0,
                    span: np.ndarray | None = None, with_end_stations: bool = False,
                    polar: Polar | None = None, name: str = "synthetic") -> Rotor:
    """A three-bladed rotor with a roughly optimal planform on :func:`thin_airfoil_polar`.

    Chord and twist follow the Betz/Glauert design at ``design_tsr`` (a = 1/3, wake
    rotation neglected) for C_L = 2π α at ``design_alpha_deg``, with the chord capped
    inboard. ``with_end_stations`` adds stations exactly at the hub and tip radii
    (as AeroDyn blade files have) repeating the neighbouring chord and twist.
    """
    polar = polar or thin_airfoil_polar()
    R, Rh = float(tip_radius), float(hub_radius)
    if span is None:
        # stations strictly inside (R_hub, R), clustered toward the tip
        t = (np.arange(n_stations) + 0.5) / n_stations
        span = Rh + (R - Rh) * np.sin(0.5 * np.pi * t)
    s = np.asarray(span, float)
    lam_r = design_tsr * s / R
    phi = np.arctan2(2.0 / 3.0, lam_r)
    cl_d = 2.0 * np.pi * np.radians(design_alpha_deg)
    chord = 8.0 * np.pi * s * (1.0 - np.cos(phi)) / (n_blades * cl_d)
    chord = np.minimum(chord, 0.08 * R)
    twist = np.degrees(phi) - design_alpha_deg
    if with_end_stations:
        s = np.concatenate([[Rh], s, [R]])
        chord = np.concatenate([[chord[0]], chord, [chord[-1]]])
        twist = np.concatenate([[twist[0]], twist, [twist[-1]]])
    blade = Blade(span=s, chord=chord, twist_deg=twist,
                  airfoils=tuple((("thin", 1.0),) for _ in s), source=f"<{name}>")
    airfoil = Airfoil("thin", (polar,), relative_thickness=0.12, source=polar.source)
    return Rotor(n_blades=n_blades, hub_radius=Rh, tip_radius=R, blade=blade,
                 airfoils={"thin": airfoil}, precone_deg=precone_deg, tilt_deg=tilt_deg,
                 hub_height=1.5 * R, name=name, source=f"<{name}>")


@lru_cache(maxsize=4)
def _nrel5mw_cached(tilt_deg: float) -> Rotor:
    from rotoropt.formats.aerodyn_polar import read_aerodyn_polar

    blade_csv = shared_path("nrel5mw", "blade.csv")
    base = blade_csv.parent
    with open(blade_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    airfoils: dict[str, Airfoil] = {}
    names = []
    for row in rows:
        rel = row["airfoil_file"]
        nm = rel.rsplit("/", 1)[-1].removesuffix(".dat")
        if nm not in airfoils:
            airfoils[nm] = read_aerodyn_polar(base / rel, name=nm)
        names.append(nm)
    blade = Blade(
        span=[float(r["r"]) for r in rows],
        chord=[float(r["chord"]) for r in rows],
        twist_deg=[float(r["twist_deg"]) for r in rows],
        airfoils=tuple(((nm, 1.0),) for nm in names),
        source="nrel5mw/blade.csv",
    )
    return Rotor(n_blades=3, hub_radius=NREL5MW_HUB_RADIUS, tip_radius=NREL5MW_TIP_RADIUS,
                 blade=blade, airfoils=airfoils, precone_deg=NREL5MW_PRECONE_DEG,
                 tilt_deg=tilt_deg, hub_height=NREL5MW_HUB_HEIGHT, name="NREL 5-MW",
                 source="nrel5mw/blade.csv")


def nrel5mw_rotor(*, tilt_deg: float = 5.0) -> Rotor:
    """The NREL 5-MW rotor of ``../shared/data/nrel5mw`` (B = 3, R_hub 1.5 m, R 63 m,
    precone 2.5°, hub height 90 m; shaft tilt 5° as in CCBlade's example, ``tilt_deg=0``
    for an axisymmetric rotor). Skips the calling test if the data are absent.
    """
    shared_path("nrel5mw", "blade.csv")  # skip early, outside the cache
    return _nrel5mw_cached(float(tilt_deg))


def station_namespace(*, s, chord, twist=0.0, B: int = 3, R: float = 1.0, R_hub: float = 0.0,
                      cone=0.0, alpha_stall=0.25, **extra) -> Stations:
    """The station record :func:`rotoropt.bemt.station_state` reads (``sigma = B c / (2π s)``).

    ``alpha_stall`` (rad, default 0.25 ≈ 14°) only matters for Xu's tip loss.

    Per-station fields of :class:`rotoropt.analysis.operating.Stations` not named here (and not
    in ``extra``) are zero.
    """
    s = np.atleast_1d(np.asarray(s, float))
    n = s.size

    def col(x):
        return np.broadcast_to(np.asarray(x, float), (n,)).copy()

    chord = col(chord)
    kw = dict(B=B, R=R, R_hub=R_hub, s=s, chord=chord, twist=col(twist),
              elastic_twist=np.zeros(n), sigma=B * chord / (2.0 * np.pi * s),
              cone=col(cone), alpha_stall=col(alpha_stall))
    kw.update({k: col(v) for k, v in extra.items()})
    for f in dataclasses.fields(Stations):
        kw.setdefault(f.name, np.zeros(n))
    return Stations(**kw)


def read_aerodyn_rows(path) -> np.ndarray:
    """Rows of exactly four numbers (alpha, cl, cd, cm) of an AeroDyn v13 file.

    A reader independent of rotoropt's, for tests that need real polar numbers."""
    rows = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) != 4:
            continue
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            continue
    return np.array(rows)


PHASE6_HUB_RADIUS = 0.432
PHASE6_TIP_RADIUS = 5.029
PHASE6_RPM = 71.9
PHASE6_PITCH_DEG = 4.815  # the "3 deg tip pitch" configuration (twist -1.815 deg at the tip)
PHASE6_RHO = 1.246


@lru_cache(maxsize=1)
def _phase6_cached() -> Rotor:
    from rotoropt.formats.aerodyn_polar import read_aerodyn_polar
    from rotoropt.rotor import Environment

    blade_csv = shared_path("phase6", "blade.csv")
    with open(blade_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    s809 = read_aerodyn_polar(blade_csv.parent / "S809.dat", name="S809")
    a = np.arange(-180.0, 180.1, 10.0)
    cyl = Airfoil("cylinder", (Polar(a, 0.0 * a, 0.5 + 0.0 * a, source="cylinder"),),
                  relative_thickness=1.0, source="cylinder")
    # the cylinder and transition sections carry no lift (as in the public FAST model's root)
    names = tuple((("S809" if r["section"] == "S809" else "cylinder", 1.0),) for r in rows)
    blade = Blade(span=[float(r["r_m"]) for r in rows], chord=[float(r["chord_m"]) for r in rows],
                  twist_deg=[float(r["twist_deg"]) for r in rows], airfoils=names,
                  source="phase6/blade.csv")
    return Rotor(n_blades=2, hub_radius=PHASE6_HUB_RADIUS, tip_radius=PHASE6_TIP_RADIUS,
                 blade=blade, airfoils={"S809": s809, "cylinder": cyl}, hub_height=12.2,
                 environment=Environment(rho=PHASE6_RHO), name="NREL Phase VI",
                 source="phase6/blade.csv")


def phase6_rotor() -> Rotor:
    """NREL Phase VI (``../shared/data/phase6``): 2 blades, R 5.029 m, hub 0.432 m, S809 from
    r/R 0.25, ρ 1.246; run it at 71.9 rpm and pitch 4.815° (tip at 3°). Skips when absent."""
    shared_path("phase6", "blade.csv")
    return _phase6_cached()


def iea15_flat_model(n_stations: int = 20):
    """The bundled IEA-15-240-RWT at ``n_stations``, tilt and shear off (the schedule
    tests' model); skips the test when the windIO package is not installed."""
    import pytest

    from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
    from rotoropt.errors import InputError
    from rotoropt.formats.turbine import load_turbine

    try:
        rotor = load_turbine("IEA-15-240-RWT", n_stations=n_stations)
    except InputError as exc:  # windIO not installed
        pytest.skip(f"IEA-15-240-RWT not available: {exc}")
    return BEMTModel(rotor, AnalysisOptions(tilt=False, shear=False))
