"""``rotoropt surface``: C_P, C_T and C_Q over a grid of tip-speed ratio x pitch at one
wind speed (CSV tables, a figure, optionally a ROSCO performance file)."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rotoropt.cli.args import (
    FORCE_HELP,
    MAX_GRID_POINTS,
    MAX_TSR,
    add_model_options,
    add_turbine,
    parse_range,
    wind_speed,
)
from rotoropt.cli.model import analysis_options, describe_model, load_rotor
from rotoropt.cli.output import EXIT_OK, PROG, echo, info
from rotoropt.errors import InputError, SolverError
from rotoropt.files.atomicfile import write_csv
from rotoropt.runtime.progress import Progress

__all__ = ["add_surface_parser", "cmd_surface"]


def _write_grid(path: Path, tsr, pitch, values) -> None:
    """One quantity over the grid: rows TSR, columns pitch (the writer gives the usual mode)."""
    header = ["tsr\\pitch_deg"] + [f"{p:g}" for p in pitch]
    rows = [[float(t)] + [float(v) for v in row] for t, row in zip(tsr, values)]
    write_csv(path, header, rows)


def cmd_surface(args) -> int:
    from rotoropt.analysis.operating import BEMTModel, surface
    from rotoropt.files.outfolder import check_out_arg, open_folder
    from rotoropt.plots.operating import plot_surface, surface_maximum

    check_out_arg(args.out)
    out = Path(args.out)
    rotor = load_rotor(args)
    model = BEMTModel(rotor, analysis_options(args, rotor))
    tsr, pitch = args.tsr, args.pitch
    if np.any(tsr < 0) or np.any(tsr > MAX_TSR):
        raise InputError(f"tip-speed ratios must lie in 0..{MAX_TSR:g}", field="--tsr",
                         value=float(tsr.min() if np.any(tsr < 0) else tsr.max()))
    if np.any(np.abs(pitch) > 180):
        raise InputError("pitch must lie within ±180 deg", field="--pitch",
                         value=float(np.max(np.abs(pitch))))
    total = tsr.size * pitch.size
    if total > MAX_GRID_POINTS:
        raise InputError(f"the grid has {total} points (at most {MAX_GRID_POINTS})",
                         field="--tsr/--pitch", value=total)
    # one writer per folder, checked before the solve; nothing is written if it fails
    with open_folder(out, force=args.force):
        progress = Progress(f"surface {tsr.size}x{pitch.size}", total, enabled=not args.quiet)
        try:
            surf = surface(model, tsr, pitch, args.wind, progress=progress)
        finally:
            progress.close()
        written = []
        for name, values in (("cp", surf.cp), ("ct", surf.ct), ("cq", surf.cq)):
            path = out / f"{name}.csv"
            _write_grid(path, surf.tsr, surf.pitch_deg, values)
            written.append(path)
        if not args.no_plot:
            written.append(plot_surface(surf, out / "surface.png", title=rotor.name))
        if args.rosco:
            import warnings

            from rotoropt.formats.rosco import surface_to_rosco

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                surface_to_rosco(surf, args.rosco, title=rotor.name)
            for w in caught:
                info(f"{PROG}: warning: {args.rosco}: {w.message}")
            written.append(Path(args.rosco))
    best = surface_maximum(surf)
    n_bad = int(np.count_nonzero(~surf.converged))
    n_brake = int(np.count_nonzero(surf.converged & ~surf.windmill))
    echo(f"{rotor.name}: C_P/C_T/C_Q surface at V = {surf.wind:g} m/s, "
          f"{tsr.size} tip-speed ratios x {pitch.size} pitch angles, {surf.solve_time:.1f} s")
    echo(f"  model: {describe_model(args, model)}")
    if best is None:
        echo("  no converged point")
    else:
        i, j = best
        rpm = surf.tsr[i] * surf.wind / model.rotor_radius * 60.0 / (2.0 * np.pi)
        echo(f"  max C_P = {surf.cp[i, j]:.5f} at tip-speed ratio {surf.tsr[i]:g}, pitch "
              f"{surf.pitch_deg[j]:g} deg ({rpm:.3f} rpm; C_T {surf.ct[i, j]:.4f})")
    if n_brake:
        echo(f"  {n_brake} point(s) have stations outside the windmill state")
    if n_bad:
        echo(f"  {n_bad} point(s) without a BEMT solution at some station (crossed out in the plot)")
    for p in written:
        echo(f"  wrote {p}")
    if best is None:
        raise SolverError("no point of the surface converged")
    return EXIT_OK


def add_surface_parser(sub, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add ``surface`` to an argparse subparsers object; returns the new parser."""
    parents = list(parents)
    p = sub.add_parser("surface", parents=parents, help="C_P/C_T/C_Q over tip-speed ratio and pitch",
                       description="Solve a grid of tip-speed ratio x pitch at one wind speed; "
                                   "write cp.csv, ct.csv, cq.csv (rows: TSR, columns: pitch) "
                                   "and surface.png.")
    add_turbine(p)
    g = p.add_argument_group("grid")
    g.add_argument("--tsr", type=parse_range, required=True, metavar="START:STOP:STEP",
                   help="tip-speed ratios (stop included when on the grid; or a,b,c or one value)")
    g.add_argument("--pitch", type=parse_range, required=True, metavar="START:STOP:STEP",
                   help="pitch angles (deg), same syntax")
    g.add_argument("--wind", type=wind_speed, default=10.0, metavar="M_S",
                   help="hub-height wind speed (m/s, default 10)")
    add_model_options(p)
    p.add_argument("--out", default=os.path.join("results", "surface"), metavar="DIR",
                   help="output folder (default results/surface)")
    p.add_argument("--no-plot", action="store_true", help="do not write surface.png")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument("--rosco", metavar="FILE",
                   help="also write the surface as ROSCO's rotor-performance file "
                        "(Cp_Ct_Cq.txt layout: pitch columns, TSR rows, at --wind); grid "
                        "values keep 4 significant digits there")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_surface)
    return p
