"""The files of one design: blade tables, OpenFAST and windIO blades, figures.

:func:`write_design` writes what :mod:`rotoropt.runs.design` documents for an optimal or
acceptable design (``blade.csv`` with :data:`BLADE_COLUMNS`, the OpenFAST set of
:func:`~rotoropt.formats.openfast_writer.write_openfast_set`, ``blade_windio.yaml`` from
:func:`windio_outer_shape_text`, ``turbine_windio.yaml``, the four figures), each file
through the atomic writer.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rotoropt.analysis.operating import BEMTModel
from rotoropt.analysis.results import OperatingPointResult
from rotoropt.files.atomicfile import atomic_write_text, write_csv
from rotoropt.formats.openfast_writer import write_openfast_set
from rotoropt.formats.windio_writer import windio_source, write_windio_turbine
from rotoropt.problem.records import Problem
from rotoropt.rotor import Rotor
from rotoropt.runs.records import DesignRecord

__all__ = ["BLADE_COLUMNS", "windio_outer_shape_text", "write_design"]

BLADE_COLUMNS = ("r_m", "chord_m", "twist_deg", "a", "a_prime", "phi_deg", "alpha_deg", "cl",
                 "cd", "F", "stall_margin_deg", "Np_N_m", "Tp_N_m", "region")


def windio_outer_shape_text(rotor: Rotor, *, comment: str = "") -> str:
    """The blade's chord and twist as windIO v2 ``outer_shape`` arrays (YAML text).

    ``grid`` is the non-dimensional span (s − R_hub)/(R − R_hub) (windIO uses the
    arc length along the reference axis; the two agree for a straight blade), twist
    in degrees (windIO v2; v1 used radians).
    """
    b = rotor.blade
    grid = (b.span - rotor.hub_radius) / (rotor.tip_radius - rotor.hub_radius)

    def arr(x):
        return "[" + ", ".join(repr(float(v)) for v in x) + "]"

    lines = [f"# {c}" if c else "#" for c in comment.splitlines()]
    lines += [
        "# windIO v2 outer-shape arrays of the blade (not a complete turbine file):",
        "# grid = (span - hub radius) / (tip radius - hub radius); twist in degrees.",
        "windIO_version: '2.0'",
        f"name: {json.dumps(rotor.name)}",
        "components:",
        "    blade:",
        "        outer_shape:",
        "            chord:",
        f"                grid: {arr(grid)}",
        f"                values: {arr(b.chord)}",
        "            twist:",
        f"                grid: {arr(grid)}",
        f"                values: {arr(b.twist_deg)}",
    ]
    return "\n".join(lines) + "\n"


def _blade_rows(rotor: Rotor, res: OperatingPointResult, alpha_stall: np.ndarray):
    s = res.stations
    b = rotor.blade
    rows = []
    for i in range(b.n_stations):
        rows.append([float(s.r[i]), float(b.chord[i]), float(b.twist_deg[i]),
                     float(s.a[i]), float(s.ap[i]), math.degrees(s.phi[i]),
                     math.degrees(s.alpha[i]), float(s.cl[i]), float(s.cd[i]),
                     float(s.F[i]), math.degrees(alpha_stall[i] - s.alpha[i]),
                     float(s.Np[i]), float(s.Tp[i]), str(s.region[i])])
    return rows


def write_design(rec: DesignRecord, problem: Problem, rotor: Rotor, model: BEMTModel,
                 folder: Path) -> None:
    """Write the files of an optimal or acceptable design into ``folder``.

    The blade tables of ``rec.analyses`` (the fresh model's, one per operating point),
    the OpenFAST set, the windIO outer shape (and the whole windIO turbine when the
    turbine came from one) and, with ``problem.figures``, the figures; ``rec.folder``,
    ``rec.files`` and ``rec.aerodyn_airfoils`` say what was written.
    """
    folder.mkdir(parents=True, exist_ok=True)
    rec.folder = folder
    opt = rec.rotor
    alpha_stall = model.polars.alpha_stall
    for k, res in enumerate(rec.analyses):
        name = "blade.csv" if k == 0 else f"blade_point{k}.csv"
        write_csv(folder / name, list(BLADE_COLUMNS), _blade_rows(opt, res, alpha_stall))
        rec.files.append(name)
    # the station polars a fresh analysis of the optimised rotor uses (blade.csv's)
    of = write_openfast_set(opt, folder, stem="design", options=model.polar_options,
                            closure=model.options.closure, blade_file="blade_aerodyn15.dat",
                            title=f"{problem.name}: {rotor.name}, optimised by rotoropt")
    rec.files += [of.blade.name, of.primary.name, of.elastodyn.name]
    rec.files += [f"Airfoils/{p.name}" for p in of.airfoils]
    rec.aerodyn_airfoils = tuple(p.stem for p in of.airfoils)
    atomic_write_text(folder / "blade_windio.yaml", windio_outer_shape_text(
        opt, comment=f"{problem.name}: optimised blade of {rotor.name} (rotoropt)"))
    rec.files.append("blade_windio.yaml")
    source = windio_source(rotor)
    if source is not None:
        write_windio_turbine(opt, source, folder / "turbine_windio.yaml",
                             comment=f"{problem.name}: {rotor.name} with the blade optimised "
                                     f"by rotoropt (chord and twist replaced)")
        rec.files.append("turbine_windio.yaml")
    if problem.figures:
        from rotoropt.plots import design as dp

        b0, b1 = rotor.blade, opt.blade
        labels = [problem.point_names[k] for k in rec.point_indices]
        dv = problem.design
        dp.plot_planform(b0.span, b0.chord, b1.chord, b0.twist_deg, b1.twist_deg,
                         folder / "planform.png", title=f"{problem.name}: planform",
                         interior=model.interior, chord_points=dv.chord_points,
                         twist_points=dv.twist_points, chord_bounds=dv.chord_bounds,
                         twist_bounds_deg=dv.twist_bounds_deg)
        dp.plot_induction(rec.analyses, folder / "induction.png", reference=rec.reference,
                          labels=labels, title=f"{problem.name}: induction")
        dp.plot_alpha_stall(rec.analyses, np.degrees(alpha_stall), folder / "alpha_stall.png",
                            reference=rec.reference, labels=labels,
                            title=f"{problem.name}: angle of attack and stall angle")
        dp.plot_spanwise_loads(rec.analyses, folder / "loads.png", reference=rec.reference,
                               labels=labels, title=f"{problem.name}: spanwise loads")
        rec.files += ["planform.png", "induction.png", "alpha_stall.png", "loads.png"]
