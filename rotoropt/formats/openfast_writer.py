"""A rotor as OpenFAST files: AeroDyn 15 blade, one polar per distinct station polar, primary file.

:func:`write_openfast_set` writes, into one folder,

* ``<stem>_AeroDyn15.dat``: an AeroDyn v15 primary input file (OpenFAST 3.5
  layout) naming the blade and polar files, with ρ, ν and the BEMT switches
  of the analysis (Prandtl tip/hub loss, drag in the induction);
* ``<stem>_AeroDyn15_blade.dat``: the blade (:mod:`.aerodyn_blade`);
* ``Airfoils/<stem>_AeroDyn15_Polar_NN.dat``: one AeroDyn v15 polar per
  *distinct station polar* (with the station's t/c as ``RelThickness`` when the
  blade gives one) — the full-range table the solver fits at that
  station, after Reynolds selection, aspect-ratio and 3-D stall-delay
  corrections, extrapolation and the relative-thickness blend. Stations whose
  tables are equal share a file. The table is tabulated on the solver's own α
  nodes (the union of every input table's angles plus a 5° fill, see
  :func:`rotoropt.polars.fit.union_grid`), which are the nodes of the spline the
  solver uses, so nothing between nodes is lost when rotoropt reads it back;
* ``<stem>_ElastoDyn_rotor.dat``: *not* a complete ElastoDyn file but the
  ElastoDyn lines that define the rotor (``NumBl``, ``TipRad``, ``HubRad``,
  ``PreCone(1..3)``, ``ShftTilt``, and ``TowerHt`` = hub height with
  ``Twr2Shft`` = ``OverHang`` = 0), in ElastoDyn's syntax and signs, to copy
  into a turbine's ElastoDyn file; the reader of :mod:`.openfast` finds it.

Reading the primary file back (:func:`rotoropt.formats.openfast.read_aerodyn_primary`)
gives a rotor whose station polars are the written tables: with the default
polar options (no stall delay, no aspect-ratio correction — the written
tables already contain them, and are full range, so no extrapolation is
applied) it reproduces C_P to rounding (tested to 1e-6). Running it with a
stall-delay model again would apply the correction twice; the polar files
say so in their header.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from rotoropt.bemt import Closure
from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.formats.aerodyn_blade import write_aerodyn_blade
from rotoropt.formats.aerodyn_polar import write_aerodyn_v15
from rotoropt.formats.textfile import keyword_line
from rotoropt.polars.fit import SplineTable
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Rotor
from rotoropt.sections import station_polars

__all__ = ["OpenFASTSet", "StationPolar", "station_polar_tables", "write_openfast_set"]


@dataclass(frozen=True)
class StationPolar:
    """One distinct station polar: its table and the stations (0-based) that use it."""

    alpha_deg: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    label: str
    stations: tuple[int, ...]
    re: float
    relative_thickness: float | None = None


@dataclass(frozen=True)
class OpenFASTSet:
    """The files :func:`write_openfast_set` wrote."""

    primary: Path
    blade: Path
    airfoils: tuple[Path, ...]
    elastodyn: Path
    af_id: tuple[int, ...]  # BlAFID of every station (1-based into ``airfoils``)
    inflowwind: Path | None = None

    @property
    def files(self) -> tuple[Path, ...]:
        extra = (self.inflowwind,) if self.inflowwind is not None else ()
        return (self.primary, self.blade, self.elastodyn) + extra + self.airfoils


def _station_reynolds(rotor: Rotor, options) -> np.ndarray:
    """The design Reynolds number of each station, as :func:`station_polars` estimates it."""
    b = rotor.blade
    if options.reynolds_number is not None:
        return np.full(b.n_stations, float(options.reynolds_number))
    omega = options.design_tsr * options.design_wind / rotor.rotor_radius
    w = np.hypot(options.design_wind, omega * b.span)
    return rotor.environment.rho * w * b.chord / rotor.environment.mu


def station_polar_tables(rotor: Rotor, options: PolarOptions | None = None, *,
                         polars: SplineTable | None = None) -> list[StationPolar]:
    """The distinct station polars the solver uses, tabulated on its α nodes.

    Parameters
    ----------
    rotor
        The rotor.
    options
        :class:`~rotoropt.sections.PolarOptions`; default the rotor file's
        ``[polars]`` table, else the defaults (as :class:`~rotoropt.analysis.operating.BEMTModel`).
    polars
        A :class:`~rotoropt.polars.fit.SplineTable` with one section per station
        to write instead of fitting (e.g. ``model.polars`` of a design run).
    """
    if options is None:
        options = rotor.polar_options or PolarOptions()
    table = polars if polars is not None else station_polars(rotor, options)
    n = rotor.blade.n_stations
    if table.n_sections != n:
        raise InputError(f"the polar table has {table.n_sections} sections, the blade "
                         f"{n} stations", field="polars", value=table.n_sections)
    grid = np.asarray(table.alpha_nodes_deg, float)
    a = np.radians(grid)
    res = _station_reynolds(rotor, options)
    tc = rotor.blade.relative_thickness
    out: list[StationPolar] = []
    seen: dict[bytes, int] = {}
    for j in range(n):
        sec = np.full(a.shape, j)
        cl = table.cl(a, sec)
        cd = table.cd(a, sec)
        cm = table.cm(a, sec)
        t = None if tc is None else float(tc[j])
        # the station's t/c goes into the file too (RelThickness), so it is part of the key
        key = cl.tobytes() + cd.tobytes() + cm.tobytes() + repr(t).encode()
        if key in seen:
            k = seen[key]
            prev = out[k]
            out[k] = replace(prev, stations=prev.stations + (j,))
            continue
        seen[key] = len(out)
        out.append(StationPolar(grid, cl, cd, cm, table.labels[j], (j,), float(res[j]), t))
    return out


def _describe_options(options) -> str:
    delay = type(options.stall_delay).__name__ if options.stall_delay is not None else "none"
    if options.stall_delay is not None:
        delay += f" at the design TSR {options.design_tsr:g}"
    return (f"extrapolation {options.extrapolation}, stall delay {delay}, aspect-ratio "
            f"correction {'on' if options.aspect_ratio_correction else 'off'}, Reynolds "
            f"{options.reynolds}, blend {options.blend}")


def _primary_text(rotor: Rotor, title: str, blade_file: str, af_files: list[str],
                  closure) -> str:
    env = rotor.environment
    tip = hub = True
    drag = False
    if closure is not None:
        loss = closure.loss
        tip = bool(getattr(loss, "tip", False))
        hub = bool(getattr(loss, "hub", False))
        if type(loss).__name__ not in ("Prandtl", "NoLoss"):
            title += f" (rotoropt used {type(loss).__name__} tip loss; AeroDyn has Prandtl's)"
        drag = bool(closure.drag_in_induction)

    def flag(v: bool) -> str:
        return "True" if v else "False"

    def kw(value: str, key: str, text: str) -> str:
        return keyword_line(value, key, text, widths=(13, 18))

    q = '"{}"'.format

    def sec(name: str, note: str = "") -> str:
        return f"======  {name}  ".ljust(100, "=") + (f" {note}" if note else "")

    lines = [
        "------- AERODYN v15 for OpenFAST INPUT FILE -----------------------------------------------",
        " ".join(title.split()) or f"{rotor.name}, written by rotoropt",
        sec("General Options"),
        kw("False", "Echo", "Echo the input to \"<rootname>.AD.ech\"?  (flag)"),
        kw('"default"', "DTAero", "Time interval for aerodynamic calculations {or \"default\"} (s)"),
        kw("1", "WakeMod", "Type of wake/induction model (switch) {0=none, 1=BEMT, 2=DBEMT, 3=OLAF}"),
        kw("1", "AFAeroMod", "Type of blade airfoil aerodynamics model (switch) {1=steady model, "
           "2=Beddoes-Leishman unsteady model} (the polars carry no unsteady-aero data)"),
        kw("0", "TwrPotent", "Type tower influence on wind based on potential flow around the "
           "tower (switch) {0=none, 1=baseline potential flow, 2=potential flow with Bak correction}"),
        kw("0", "TwrShadow", "Calculate tower influence on wind based on downstream tower shadow? "
           "(switch) {0=none, 1=Powles model, 2=Eames model}"),
        kw("False", "TwrAero", "Calculate tower aerodynamic loads? (flag)"),
        kw("False", "FrozenWake", "Assume frozen wake during linearization? (flag)"),
        kw("False", "CavitCheck", "Perform cavitation check? (flag)"),
        kw("False", "Buoyancy", "Include buoyancy effects? (flag)"),
        kw("False", "CompAA", "Flag to compute AeroAcoustics calculation"),
        kw('"unused"', "AA_InputFile", "AeroAcoustics input file [used only when CompAA=true]"),
        sec("Environmental Conditions"),
        kw(repr(float(env.rho)), "AirDens", "Air density (kg/m^3)"),
        kw(repr(float(env.mu / env.rho)), "KinVisc", "Kinematic viscosity of working fluid (m^2/s)"),
        kw('"default"', "SpdSound", "Speed of sound in working fluid (m/s)"),
        kw('"default"', "Patm", "Atmospheric pressure (Pa) [used only when CavitCheck=True]"),
        kw('"default"', "Pvap", "Vapour pressure of working fluid (Pa) [used only when CavitCheck=True]"),
        sec("Blade-Element/Momentum Theory Options", "[unused when WakeMod=0 or 3]"),
        kw("2", "SkewMod", "Type of skewed-wake correction model (switch) {1=uncoupled, "
           "2=Pitt/Peters, 3=coupled}"),
        kw('"default"', "SkewModFactor", "Constant used in Pitt/Peters skewed wake model "
           "{or \"default\" is 15/32*pi} (-)"),
        kw(flag(tip), "TipLoss", "Use the Prandtl tip-loss model? (flag)"),
        kw(flag(hub), "HubLoss", "Use the Prandtl hub-loss model? (flag)"),
        kw("True", "TanInd", "Include tangential induction in BEMT calculations? (flag)"),
        kw(flag(drag), "AIDrag", "Include the drag term in the axial-induction calculation? (flag)"),
        kw(flag(drag), "TIDrag", "Include the drag term in the tangential-induction calculation? (flag)"),
        kw('"Default"', "IndToler", "Convergence tolerance for BEMT nonlinear solve residual "
           "equation {or \"default\"} (-)"),
        kw("100", "MaxIter", "Maximum number of iteration steps (-)"),
        sec("Dynamic Blade-Element/Momentum Theory Options", "[used only when WakeMod=2]"),
        kw("2", "DBEMT_Mod", "Type of dynamic BEMT (DBEMT) model {1=constant tau1, "
           "2=time-dependent tau1, 3=constant tau1 with continuous formulation} (-)"),
        kw("4", "tau1_const", "Time constant for DBEMT (s) [used only when WakeMod=2 and "
           "DBEMT_Mod=1 or 3]"),
        sec("OLAF -- cOnvecting LAgrangian Filaments (Free Vortex Wake) Theory Options",
            "[used only when WakeMod=3]"),
        kw('"unused"', "OLAFInputFileName", "Input file for OLAF [used only when WakeMod=3]"),
        sec("Beddoes-Leishman Unsteady Airfoil Aerodynamics Options", "[used only when AFAeroMod=2]"),
        kw("3", "UAMod", "Unsteady Aero Model Switch (switch) [used only when AFAeroMod=2]"),
        kw("True", "FLookup", "Flag to indicate whether a lookup for f' will be calculated "
           "(flag) [used only when AFAeroMod=2]"),
        kw("0", "UAStartRad", "Starting radius for dynamic stall (fraction of rotor radius) "
           "[used only when AFAeroMod=2]"),
        kw("1", "UAEndRad", "Ending radius for dynamic stall (fraction of rotor radius) "
           "[used only when AFAeroMod=2]"),
        sec("Airfoil Information"),
        kw("1", "AFTabMod", "Interpolation method for multiple airfoil tables {1=1D interpolation "
           "on AoA (first table only); 2=2D on AoA and Re; 3=2D on AoA and UserProp} (-)"),
        kw("1", "InCol_Alfa", "The column in the airfoil tables that contains the angle of attack (-)"),
        kw("2", "InCol_Cl", "The column in the airfoil tables that contains the lift coefficient (-)"),
        kw("3", "InCol_Cd", "The column in the airfoil tables that contains the drag coefficient (-)"),
        kw("4", "InCol_Cm", "The column in the airfoil tables that contains the pitching-moment "
           "coefficient; use zero if there is no Cm column (-)"),
        kw("0", "InCol_Cpmin", "The column in the airfoil tables that contains the Cpmin "
           "coefficient; use zero if there is no Cpmin column (-)"),
        kw(str(len(af_files)), "NumAFfiles", "Number of airfoil files used (-)"),
        f"{q(af_files[0]):<40s} AFNames            - Airfoil file names (NumAFfiles lines) "
        "(quoted strings)",
    ]
    lines += [q(a) for a in af_files[1:]]
    lines += [
        sec("Rotor/Blade Properties"),
        kw("False", "UseBlCm", "Include aerodynamic pitching moment in calculations?  (flag)"),
    ]
    for k in (1, 2, 3):
        lines.append(f"{q(blade_file):<40s} ADBlFile({k})        - Name of file containing "
                     f"distributed aerodynamic properties for Blade #{k} (-)")
    lines += [
        sec("Hub Properties",
            "[used only when Buoyancy=True]"),
        kw("0.0", "VolHub", "Hub volume (m^3)"),
        kw("0.0", "HubCenBx", "Hub center of buoyancy x direction offset (m)"),
        sec("Nacelle Properties",
            "[used only when Buoyancy=True]"),
        kw("0.0", "VolNac", "Nacelle volume (m^3)"),
        kw("0,0,0", "NacCenB", "Position of nacelle center of buoyancy from yaw bearing in "
           "nacelle coordinates (m)"),
        sec("Tail fin Aerodynamics"),
        kw("False", "TFinAero", "Calculate tail fin aerodynamics model (flag)"),
        kw('"unused"', "TFinFile", "Input file for tail fin aerodynamics [used only when "
           "TFinAero=True]"),
        sec("Tower Influence and Aerodynamics",
            "[used only when TwrPotent/=0, TwrShadow/=0, TwrAero=True, or Buoyancy=True]"),
        kw("0", "NumTwrNds", "Number of tower nodes used in the analysis  (-) (add the tower "
           "to use tower influence)"),
        "TwrElev        TwrDiam        TwrCd          TwrTI          TwrCb",
        "(m)              (m)           (-)            (-)           (-)",
        sec("Outputs"),
        kw("True", "SumPrint", "Generate a summary file listing input options and interpolated "
           "properties to \"<rootname>.AD.sum\"?  (flag)"),
        kw("0", "NBlOuts", "Number of blade node outputs [0 - 9] (-)"),
        kw("1", "BlOutNd", "Blade nodes whose values will be output  (-)"),
        kw("0", "NTwOuts", "Number of tower node outputs [0 - 9]  (-)"),
        kw("1", "TwOutNd", "Tower nodes whose values will be output  (-)"),
        "              OutList             - The next line(s) contains a list of output "
        "parameters.  See OutListParameters.xlsx for a listing of available output channels, (-)",
        '"RtAeroCp"',
        '"RtAeroCt"',
        '"RtAeroPwr"',
        '"RtAeroFxh"',
        'END of OutList section (the word "END" must appear in the first 3 columns of the last '
        "OutList line)",
        "=" * 100,
    ]
    return "\n".join(lines) + "\n"


def _number_line(value: float | int, key: str, text: str) -> str:
    """One ``value key - text`` line of an OpenFAST input file (floats exact by repr)."""
    v = str(value) if isinstance(value, int) else repr(float(value))
    return keyword_line(v, key, text)


def _elastodyn_text(rotor: Rotor) -> str:
    kw = _number_line
    pc = -rotor.precone_deg
    return "\n".join([
        "------- ELASTODYN ROTOR LINES written by rotoropt -------------------------------------",
        f"{rotor.name}: NOT a complete ElastoDyn file, only the lines that define the rotor "
        "(copy them into the turbine's ElastoDyn file)",
        "---------------------- TURBINE CONFIGURATION -----------------------------------",
        kw(int(rotor.n_blades), "NumBl", "Number of blades (-)"),
        kw(rotor.tip_radius, "TipRad", "The distance from the rotor apex to the blade tip (meters)"),
        kw(rotor.hub_radius, "HubRad", "The distance from the rotor apex to the blade root (meters)"),
        kw(pc, "PreCone(1)", "Blade 1 cone angle (degrees) (ElastoDyn sign: -precone of CCBlade)"),
        kw(pc, "PreCone(2)", "Blade 2 cone angle (degrees)"),
        kw(pc, "PreCone(3)", "Blade 3 cone angle (degrees) [unused for 2 blades]"),
        kw(-rotor.tilt_deg, "ShftTilt", "Rotor shaft tilt angle (degrees) (ElastoDyn sign)"),
        kw(0.0, "OverHang", "Distance from yaw axis to rotor apex (meters) (0 here: the hub "
           "height is TowerHt)"),
        kw(0.0, "Twr2Shft", "Vertical distance from the tower-top to the rotor shaft (meters)"),
        kw(rotor.hub_height, "TowerHt", "Height of tower above ground level (meters) (here: the "
           "hub height, HubHt = TowerHt + Twr2Shft + OverHang sin(ShftTilt))"),
    ]) + "\n"


def _inflowwind_text(rotor: Rotor) -> str:
    # wind shear is InflowWind's in OpenFAST (steady power law, WindType = 1)
    kw = _number_line
    return "\n".join([
        "------- INFLOWWIND LINES written by rotoropt -------------------------------------------",
        f"{rotor.name}: NOT a complete InflowWind file, only the lines of the steady power-law "
        "wind rotoropt analyses (copy them into the turbine's InflowWind file)",
        "================== Parameters for Steady Wind Conditions [used only for WindType = 1] ==",
        kw(1, "WindType", "switch for wind file type (1=steady)"),
        kw(rotor.hub_height, "RefHt", "Reference height for horizontal wind speed (m) (the hub "
           "height)"),
        kw(rotor.environment.shear_exponent, "PLExp", "Power law exponent (-)"),
    ]) + "\n"


def write_openfast_set(
    rotor: Rotor,
    folder: str | os.PathLike[str],
    *,
    stem: str | None = None,
    options: PolarOptions | None = None,
    polars: SplineTable | None = None,
    closure: Closure | None = None,
    title: str = "",
    blade_file: str | None = None,
) -> OpenFASTSet:
    """Write a rotor as AeroDyn 15 primary + blade + polar files and the ElastoDyn rotor lines
    (and, for a sheared inflow, the InflowWind lines with ``PLExp``).

    Parameters
    ----------
    rotor
        Any rotor (bundled, read or designed).
    folder
        Output folder (created); polars go to ``folder/Airfoils``.
    stem
        File-name stem; default the stem of the file the rotor was read from
        (else its name).
    options
        The :class:`~rotoropt.sections.PolarOptions` whose station polars are
        written (default: the rotor's own, else the defaults).
    polars
        A ready :class:`~rotoropt.polars.fit.SplineTable` (one section per
        station) to write instead, e.g. the polars a design was optimised with.
    closure
        The analysis :class:`~rotoropt.bemt.Closure`, for the primary file's
        ``TipLoss``/``HubLoss``/``AIDrag``/``TIDrag``; default Prandtl tip and
        hub loss, no drag in the induction.
    title
        The primary and blade files' title line.
    blade_file
        Blade file name (default ``<stem>_AeroDyn15_blade.dat``).
    """
    out = Path(folder)
    if not stem:
        src = str(rotor.source)
        stem = Path(src).stem if not src.startswith("<") else "_".join(rotor.name.split())
    stem = stem or "rotor"
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)
    try:
        (out / "Airfoils").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder ({exc.strerror or exc})",
                         source=os.fspath(out)) from exc
    for old in (out / "Airfoils").glob(f"{stem}_AeroDyn15_Polar_*.dat"):
        old.unlink(missing_ok=True)  # a previous set may have had more distinct polars
    opts = options or rotor.polar_options or PolarOptions()
    if opts.stall_delay is not None and opts.stall_delay_form != "preprocessed":
        # a table cannot follow the operating point: AeroDyn gets the correction at the
        # design tip-speed ratio (for Snel, which follows c/r only, the same correction)
        opts = replace(opts, stall_delay_form="preprocessed")
    tables = station_polar_tables(rotor, opts, polars=polars)
    af_id = np.zeros(rotor.blade.n_stations, dtype=int)
    af_paths: list[Path] = []
    rel: list[str] = []
    how = _describe_options(opts)
    for k, sp in enumerate(tables, 1):
        af_id[list(sp.stations)] = k
        path = out / "Airfoils" / f"{stem}_AeroDyn15_Polar_{k:02d}.dat"
        spans = ", ".join(f"{rotor.blade.span[j]:.3f}" for j in sp.stations)
        comment = (f"Station polar of {rotor.name}: {sp.label}; used at span {spans} m.\n"
                   f"The full-range table rotoropt's solver fits here ({how});\n"
                   "3-D corrections are already applied: do not apply them again.\n"
                   "Re is the station's design Reynolds number (AFTabMod = 1 uses this table).")
        af = Airfoil(name=path.stem, polars=(Polar(sp.alpha_deg, sp.cl, sp.cd, sp.cm, re=sp.re,
                                                   source=os.fspath(path)),),
                     relative_thickness=sp.relative_thickness, source=os.fspath(path))
        write_aerodyn_v15(af, path, comment=comment, relative_thickness=True)
        af_paths.append(path)
        rel.append(f"Airfoils/{path.name}")
    b = rotor.blade
    head = title or f"{rotor.name}, written by rotoropt"
    blade_name = blade_file or f"{stem}_AeroDyn15_blade.dat"
    blade_path = write_aerodyn_blade(out / blade_name, bl_span=b.span - rotor.hub_radius,
                                     chord=b.chord, twist_deg=b.twist_deg, af_id=af_id,
                                     curve_ac=b.precurve, sweep_ac=b.presweep, title=head)
    primary = out / f"{stem}_AeroDyn15.dat"
    atomic_write_text(primary, _primary_text(rotor, head, blade_name, rel, closure))
    ed = out / f"{stem}_ElastoDyn_rotor.dat"
    atomic_write_text(ed, _elastodyn_text(rotor))
    iw = None
    if rotor.environment.shear_exponent != 0.0:
        iw = out / f"{stem}_InflowWind_shear.dat"
        atomic_write_text(iw, _inflowwind_text(rotor))
    return OpenFASTSet(primary=primary, blade=blade_path, airfoils=tuple(af_paths), elastodyn=ed,
                       af_id=tuple(int(x) for x in af_id), inflowwind=iw)
