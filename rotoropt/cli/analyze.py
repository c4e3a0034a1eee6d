"""``rotoropt analyze``: one operating point (summary, station table, JSON, plot), or
every row of a CSV table in one batch solve (``--table``)."""

from __future__ import annotations

import argparse
import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rotoropt.cli.args import (
    MAX_TSR,
    add_model_options,
    add_turbine,
    nonnegative_number,
    pitch_angle,
    rotor_speed,
    wind_speed,
)
from rotoropt.cli.model import analysis_options, describe_model, load_rotor, model_options_dict
from rotoropt.cli.output import EXIT_FAILURE, EXIT_OK, PROG, check_plot, echo, info, si, table
from rotoropt.errors import InputError
from rotoropt.files.jsonsafe import json_safe
from rotoropt.runtime.progress import Progress

__all__ = ["add_analyze_parser", "cmd_analyze", "cmd_analyze_table"]


def _state_text(result) -> str:
    """What the operating point is: the windmill branch at every station is not a
    windmill if the rotor as a whole takes power or pushes the air upwind."""
    if not result.windmill:
        return ""
    if result.ct < 0.0 or result.cp < 0.0:
        what = " and ".join(t for t, bad in (("C_T < 0 (the rotor pushes the air upwind)",
                                              result.ct < 0.0),
                                             ("C_P < 0 (it takes power from the shaft)",
                                              result.cp < 0.0)) if bad)
        return (f"every station on the windmill branch of the BEMT equations, but {what}: "
                "not a power-producing windmill state")
    return "windmill state at every station"


def _check_point_options(args) -> None:
    """--table excludes the single-point options; without it --wind, --pitch and --rpm/--tsr."""
    if getattr(args, "table", None):
        given = [f"--{k}" for k in ("wind", "rpm", "tsr", "pitch", "plot")
                 if getattr(args, k, None) is not None]
        if given:
            raise InputError(f"--table gives the operating points; {', '.join(given)} cannot "
                             "be combined with it (see 'rotoropt analyze --help')",
                             field="--table")
        return
    if getattr(args, "out", None):
        raise InputError("--out goes with --table (see 'rotoropt analyze --help')",
                         field="--out")
    missing = [k for k, v in (("--wind", args.wind), ("--pitch", args.pitch)) if v is None]
    if args.rpm is None and args.tsr is None:
        missing.append("--rpm or --tsr")
    if missing:
        raise InputError(f"the following arguments are required: {', '.join(missing)} (or "
                         "--table; see 'rotoropt analyze --help')", field="analyze")


def cmd_analyze_table(args) -> int:
    """``analyze --table``: every row solved by one batch solve, totals to CSV or JSON."""
    from rotoropt.analysis.operating import BEMTModel
    from rotoropt.files.atomicfile import atomic_write_text, write_csv
    from rotoropt.formats.operating_table import read_operating_table, totals_table

    out = Path(args.out) if args.out else None
    if out is not None and out.suffix.lower() not in (".csv", ".json"):
        raise InputError("--out must end in .csv or .json", field="--out", value=args.out)
    table = read_operating_table(args.table)
    rotor = load_rotor(args)
    model = BEMTModel(rotor, analysis_options(args, rotor))
    rpm = table.rotor_speed_rpm(model.rotor_radius)
    progress = Progress(f"analyze {len(table.lines)} points", len(table.lines),
                        enabled=len(table.lines) > 1)
    try:
        batch = model.solve_many(table.wind, rpm, table.pitch_deg, progress=progress)
    finally:
        progress.close()
    header, rows = totals_table(table, batch, model.rotor_radius)
    as_json = args.json or (out is not None and out.suffix.lower() == ".json")
    if as_json:
        record = {"turbine": rotor.name, "table": args.table, "columns_read": table.columns,
                  "model": model_options_dict(args, model),
                  "points": [dict(zip(header, r)) for r in rows]}
        text = json.dumps(json_safe(record), indent=2, allow_nan=False) + "\n"
    if out is not None:
        try:
            if as_json:
                atomic_write_text(out, text)
            else:
                write_csv(out, header, rows)
        except OSError as exc:
            raise InputError(f"cannot write the file ({exc.strerror or exc})",
                             source=args.out, field="--out") from None
        info(f"wrote {out} ({len(rows)} points; columns read: "
              + ", ".join(f"{k} <- '{v}'" for k, v in table.columns.items()) + ")")
    elif as_json:
        echo(text.rstrip("\n"))
    else:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        w.writerows([[f"{v:.10g}" if isinstance(v, float) else v for v in r] for r in rows])
        echo(buf.getvalue().rstrip("\n"))
    bad = [table.lines[k] for k in np.flatnonzero(~batch.converged)]
    if bad:
        info(f"{PROG}: error: no BEMT solution at {len(bad)} row(s) of {args.table} (lines "
              f"{', '.join(map(str, bad[:10]))}{' ...' if len(bad) > 10 else ''}); their "
              "converged column is false")
        return EXIT_FAILURE
    return EXIT_OK


def cmd_analyze(args) -> int:
    _check_point_options(args)
    if args.table:
        return cmd_analyze_table(args)
    check_plot(args.plot)
    from rotoropt.analysis.operating import RPM, BEMTModel
    from rotoropt.analysis.results import stations_table

    rotor = load_rotor(args)
    model = BEMTModel(rotor, analysis_options(args, rotor))
    rpm = args.rpm if args.rpm is not None else args.tsr * args.wind / model.rotor_radius / RPM
    tsr = rpm * RPM * model.rotor_radius / args.wind
    if tsr > MAX_TSR:
        raise InputError(f"gives a tip-speed ratio of {tsr:.4g} at {args.wind:g} m/s on this "
                         f"rotor (R = {model.rotor_radius:.4g} m); at most {MAX_TSR:g}",
                         field="--rpm" if args.rpm is not None else "--tsr",
                         value=args.rpm if args.rpm is not None else args.tsr)
    result = model.solve(args.wind, rpm, args.pitch)
    if args.json:
        record = {"turbine": rotor.name, **result.to_dict(),
                  "model": model_options_dict(args, model)}
        echo(json.dumps(json_safe(record), indent=2, allow_nan=False))
    else:
        conv = "yes" if result.converged else "NO"
        state = _state_text(result)
        if not result.windmill:
            counts: dict[str, int] = {}
            for _, g in result.failed_stations():
                counts[g] = counts.get(g, 0) + 1
            state = "stations not in the windmill state: " + ", ".join(
                f"{n} {g}" for g, n in counts.items())
        lines = [
            f"{rotor.name}: V = {result.wind:g} m/s, {result.rotor_speed_rpm:g} rpm, "
            f"pitch {result.pitch_deg:g} deg, tip-speed ratio {result.tsr:.3f}",
            f"  power             {si(result.power, 'W', 5)}",
            f"  thrust            {si(result.thrust, 'N', 5)}",
            f"  torque            {si(result.torque, 'N m', 5)}",
            f"  root flap moment  {si(result.root_flap_moment, 'N m', 5)}",
            f"  CP {result.cp:.5f}   CT {result.ct:.5f}   CQ {result.cq:.5f}",
            f"  converged {conv}, {state}, solved in {result.solve_time:.3f} s"
            + (" (bracketing fallback used)" if result.fallback else ""),
            f"  model: {describe_model(args, model)}",
            "",
        ]
        header, rows = stations_table(result)
        keep = ["r_m", "a", "a_prime", "phi_deg", "alpha_deg", "cl", "cd", "F", "W_m_s",
                "Np_N_m", "Tp_N_m", "region"]
        idx = [header.index(k) for k in keep]
        fmt = {"r_m": ".3f", "a": ".4f", "a_prime": ".4f", "phi_deg": ".3f", "alpha_deg": ".3f",
               "cl": ".4f", "cd": ".5f", "F": ".4f", "W_m_s": ".2f", "Np_N_m": ".1f",
               "Tp_N_m": ".1f", "region": ""}
        lines.append(table(keep, [[r[i] for i in idx] for r in rows], [fmt[k] for k in keep]))
        echo("\n".join(lines))
    if args.plot:
        from rotoropt.plots.operating import plot_operating_point

        path = plot_operating_point(result, args.plot, title=rotor.name, rotor=rotor)
        info(f"wrote {path}")
    if not result.converged:
        failed = [f"{r:.2f}" for r, g in result.failed_stations() if g == "no-root"]
        info(f"{PROG}: error: no BEMT solution at {len(failed)} station(s) "
              f"(r = {', '.join(failed)} m); results there are not valid")
        return EXIT_FAILURE
    return EXIT_OK


def add_analyze_parser(sub, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add ``analyze`` to an argparse subparsers object; returns the new parser."""
    parents = list(parents)
    p = sub.add_parser("analyze", parents=parents, help="analyse one operating point",
                       description="Solve the BEMT equations at one operating point and print "
                                   "the rotor totals and the station table (or JSON).")
    add_turbine(p)
    g = p.add_argument_group("operating point (or --table)")
    g.add_argument("--wind", type=wind_speed, metavar="M_S",
                   help="hub-height wind speed (m/s, > 0)")
    speed = g.add_mutually_exclusive_group()
    speed.add_argument("--rpm", type=rotor_speed, metavar="RPM", help="rotor speed (rpm, >= 0)")
    speed.add_argument("--tsr", type=nonnegative_number, metavar="TSR",
                       help="tip-speed ratio (>= 0) instead of --rpm: rotor speed = "
                            "TSR x wind / rotor-plane tip radius")
    g.add_argument("--pitch", type=pitch_angle, metavar="DEG",
                   help="blade pitch (deg, positive toward feather)")
    t = p.add_argument_group("batch analysis")
    t.add_argument("--table", metavar="CSV",
                   help="analyse every row of a CSV table in one run (instead of --wind/--rpm/"
                        "--pitch); header names, case-insensitive, unit after '_' or in "
                        "brackets: wind (wind, wind_speed, v, u, ws; m_s/mps), rotor speed "
                        "(rpm, rotor_speed, omega; rpm or rad_s) or tip-speed ratio (tsr, "
                        "lambda, tip_speed_ratio), pitch (pitch, blade_pitch, theta; deg or "
                        "rad), e.g. 'wind_m_s,rpm,pitch_deg' or 'U_mps,rotor_speed_rpm,"
                        "pitch_deg'; other columns are ignored")
    t.add_argument("--out", metavar="FILE",
                   help="with --table: write the totals to FILE (.csv or .json; default: CSV "
                        "on stdout, or JSON with --json). Columns: row (line in the table), "
                        "wind_m_s, rotor_speed_rpm, tsr, pitch_deg, power_W, thrust_N, "
                        "torque_Nm, root_flap_moment_Nm, CP, CT, CQ, converged, windmill (as the "
                        "single-point JSON)")
    add_model_options(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (totals and stations; with --table: the rows) "
                        "instead of tables")
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of the spanwise results")
    p.set_defaults(func=cmd_analyze)
    return p
