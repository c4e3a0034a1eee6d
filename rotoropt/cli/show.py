"""``rotoropt polar`` and ``rotoropt show``: read an input file and say what rotoropt sees.

``polar`` reads a polar file, extends it to ±180 deg if needed, fits the spline the
solver uses and prints the stall angle and C_D,min; ``show`` prints a rotor's data and
station table. Both can plot what they print.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rotoropt.cli.args import (
    EXTRAPOLATIONS,
    add_turbine,
    aspect_ratio_value,
    smoothing_value,
    stall_window,
)
from rotoropt.cli.model import load_rotor
from rotoropt.cli.output import EXIT_OK, blend_text, check_plot, echo, info, table
from rotoropt.errors import InputError

__all__ = ["add_polar_parser", "add_show_parser", "cmd_polar", "cmd_show"]


def cmd_polar(args) -> int:
    check_plot(args.plot)
    from rotoropt.formats.polarfile import detect_polar_format, load_text, read_polar_file
    from rotoropt.polars import poststall
    from rotoropt.polars.fit import STALL_SEARCH_DEG, SplineTable

    airfoil = read_polar_file(args.file)
    fmt = {"aerodyn15": "AeroDyn v15", "aerodyn13": "AeroDyn v13", "csv": "CSV"}.get(
        "csv" if Path(args.file).suffix.lower() == ".csv" else
        detect_polar_format(load_text(args.file)) or "", "unknown")
    raws, exts, fits, lines = [], [], [], []
    tc = (f", t/c {100 * airfoil.relative_thickness:.1f} %"
          if airfoil.relative_thickness else "")
    lines.append(f"{airfoil.name}  ({fmt}, {len(airfoil.polars)} table"
                 f"{'s' if len(airfoil.polars) > 1 else ''}{tc})")
    lines.append(f"  file: {args.file}")
    for k, p in enumerate(airfoil.polars, 1):
        a = p.alpha_deg
        re_text = f"Re = {p.re:.4g}" if p.re else "Re not given"
        lines.append(f"  table {k}: {re_text}, {a.size} rows, alpha {a[0]:g} .. {a[-1]:g} deg"
                     f"{', with cm' if p.cm is not None else ''}")
        if p.is_full_range:
            ext = p
            lines.append("    covers -180..180 deg: no extrapolation needed")
        elif args.extrapolation == "none":
            raise InputError(
                f"table {k} covers only {a[0]:g}..{a[-1]:g} deg and --extrapolation none was "
                "given; the fit needs -180..180 deg (use --extrapolation viterna or flat-plate)",
                source=args.file, field="alpha", value=(float(a[0]), float(a[-1])))
        elif args.extrapolation == "viterna":
            ext = poststall.viterna_extrapolate(p, aspect_ratio=args.aspect_ratio)
            cdmax = poststall.viterna_cd_max(args.aspect_ratio)
            ar = f"aspect ratio {args.aspect_ratio:g}" if args.aspect_ratio else "2-D (no AR)"
            lines.append(f"    extended to -180..180 deg by Viterna-Corrigan, {ar}, "
                         f"C_D,max = {cdmax:.3f}; {ext.alpha_deg.size} rows")
        else:
            if args.aspect_ratio is not None:
                info("rotoropt: note: --aspect-ratio is used by Viterna only; ignored")
            ext = poststall.flat_plate_extrapolate(p)
            lines.append(f"    extended to -180..180 deg by flat-plate theory; "
                         f"{ext.alpha_deg.size} rows")
        fit = SplineTable.from_polar(ext, smoothing=args.smoothing, label=f"table {k}")
        lo, hi = args.stall_window or STALL_SEARCH_DEG
        if (lo, hi) != tuple(fit.stall_search_deg):
            fit = dataclasses.replace(fit, stall_search_deg=(lo, hi), alpha_stall=None)
        a_s = float(np.degrees(fit.alpha_stall[0]))
        cl_max = float(fit.cl(np.radians([a_s]), np.array([0]))[0])
        win = (a >= -30.0) & (a <= 30.0)
        if win.any():
            i = int(np.flatnonzero(win)[np.argmin(p.cd[win])])
        else:
            i = int(np.argmin(p.cd))
        lines.append(f"    stall angle {a_s:.2f} deg, C_L,max = {cl_max:.4f} "
                     f"(the largest C_L of the fitted spline in {lo:g}..{hi:g} deg; "
                     f"--stall-window, or [polars] stall_angle_deg per airfoil)")
        lines.append(f"    C_D,min = {p.cd[i]:.5f} at {a[i]:g} deg (table"
                     f"{', -30..30 deg' if win.any() else ''})")
        fit_txt = f"smoothing spline, lambda = {args.smoothing:g}" if args.smoothing > 0 else \
            "interpolating spline"
        lines.append(f"    fit: cubic B-spline of C_L and ln C_D ({fit_txt}), "
                     f"{fit.alpha_nodes_deg.size} nodes")
        raws.append(p)
        exts.append(None if ext is p else ext)
        fits.append(fit)
    if airfoil.notes:
        lines.append("  notes from the reader:")
        lines.extend(f"    - {n}" for n in airfoil.notes)
    echo("\n".join(lines))
    if args.plot:
        from rotoropt.plots.operating import plot_polar

        path = plot_polar(raws, args.plot, extended=exts, fit=fits,
                          title=f"{airfoil.name}: data, "
                                + ("extrapolation " if any(e is not None for e in exts) else "")
                                + "and spline fit")
        info(f"wrote {path}")
    return EXIT_OK


def cmd_show(args) -> int:
    check_plot(args.plot)
    rotor = load_rotor(args)
    b = rotor.blade
    env = rotor.environment
    out = [rotor.name]
    rows = [
        ("source", rotor.source),
        ("blades", f"{rotor.n_blades}"),
        ("hub radius", f"{rotor.hub_radius:.3f} m"),
        ("tip radius", f"{rotor.tip_radius:.3f} m (in the rotor plane {rotor.rotor_radius:.3f} m)"),
        ("precone", f"{rotor.precone_deg:g} deg (CCBlade's sign: positive moves the tips upwind)"),
        ("tilt", f"{rotor.tilt_deg:g} deg (positive nose up)"),
        ("hub height", f"{rotor.hub_height:g} m"),
        ("air", f"rho {env.rho:g} kg/m^3, mu {env.mu:.4g} kg/(m s), "
                f"shear exponent {env.shear_exponent:g}"),
        ("swept area", f"{rotor.swept_area:.6g} m^2 = pi R_p^2, R_p = R cos(precone) + "
                       f"precurve_tip sin(precone) = {rotor.rotor_radius:.4f} m (CCBlade's "
                       f"rotorR; the area of every C_P, C_T and C_Q)"),
        ("stations", f"{b.n_stations}"),
    ]
    w = max(len(k) for k, _ in rows)
    out += [f"  {k.ljust(w)}  {v}" for k, v in rows]
    out.append(f"  {'airfoils'.ljust(w)}  {len(rotor.airfoils)}")
    for nm in list(b.airfoil_names) + [n for n in rotor.airfoils if n not in b.airfoil_names]:
        af = rotor.airfoils[nm]
        tcs = f"t/c {100 * af.relative_thickness:.1f} %" if af.relative_thickness else "t/c ?"
        res = ", ".join(f"{p.re:.3g}" if p.re else "?" for p in af.polars)
        n_rows = "/".join(str(p.alpha_deg.size) for p in af.polars)
        rng = af.polars[0].alpha_deg
        out.append(f"    {nm}: {tcs}, Re {res}, {n_rows} rows, alpha {rng[0]:g}..{rng[-1]:g} deg")
    header = ["#", "span_m", "r/R", "chord_m", "twist_deg", "t/c", "precurve_m", "airfoils"]
    fmts = ["d", ".3f", ".4f", ".4f", ".3f", ".4f", ".4f", ""]

    tc = rotor.station_thickness()
    tc = np.full(b.n_stations, np.nan) if tc is None else tc
    trows = [[i + 1, b.span[i], b.span[i] / rotor.tip_radius, b.chord[i], b.twist_deg[i], tc[i],
              b.precurve[i], blend_text(b.airfoils[i])] for i in range(b.n_stations)]
    out.append("")
    out.append(table(header, trows, fmts))
    echo("\n".join(out))
    if args.plot:
        from rotoropt.plots.operating import plot_rotor

        path = plot_rotor(rotor, args.plot)
        info(f"wrote {path}")
    return EXIT_OK


def add_polar_parser(sub, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add ``polar`` to an argparse subparsers object; returns the new parser."""
    parents = list(parents)
    p = sub.add_parser("polar", parents=parents, help="read, extrapolate, fit and plot a polar file",
                       description="Read a polar file (AeroDyn v15/v13 or CSV), extend it to "
                                   "-180..180 deg if needed, fit the spline the solver uses and "
                                   "print a summary.")
    p.add_argument("file", metavar="FILE", help="polar file (AeroDyn v15, AeroDyn v13 or CSV)")
    p.add_argument("--extrapolation", choices=EXTRAPOLATIONS, default="viterna",
                   help="extension of tables that do not cover ±180 deg (default viterna)")
    p.add_argument("--aspect-ratio", type=aspect_ratio_value, metavar="AR",
                   help="aspect ratio for Viterna's C_D,max = 1.11 + 0.018 AR (default: 2-D, 2.01)")
    p.add_argument("--smoothing", type=smoothing_value, default=0.0, metavar="LAM",
                   help="smoothing-spline lambda (default 0: interpolate the table)")
    p.add_argument("--stall-window", type=stall_window, metavar="LO:HI",
                   help="angles (deg) in which the stall angle is the angle of maximum C_L "
                        "(default 0:30)")
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of data, table and fit")
    p.set_defaults(func=cmd_polar)
    return p


def add_show_parser(sub, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add ``show`` to an argparse subparsers object; returns the new parser."""
    parents = list(parents)
    p = sub.add_parser("show", parents=parents, help="print (and plot) a rotor",
                       description="Print a rotor's data and stations; --plot draws the planform "
                                   "and the airfoil polars.")
    add_turbine(p)
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of planform and polars")
    p.set_defaults(func=cmd_show)
    return p
