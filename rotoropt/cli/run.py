"""``rotoropt run``: a problem file end to end (a design, a schedule or a design+schedule)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from rotoropt.cli.args import FORCE_HELP
from rotoropt.cli.output import echo, info
from rotoropt.runtime import interrupts

__all__ = ["add_run_parser", "cmd_run"]


def cmd_run(args) -> int:
    """Run a problem file: a design, a schedule or a design+schedule (its ``kind``)."""
    from rotoropt.files.outfolder import check_out_arg
    from rotoropt.runs.design import run_problem

    check_out_arg(args.out)
    published = None
    if getattr(args, "reference", None):
        from rotoropt.plots.schedule import read_reference_curve

        published = read_reference_curve(args.reference)  # a bad file fails before the solve
    say = None if args.quiet else info

    def progress(text: str) -> None:
        interrupts.check()  # stop at the next step after a Ctrl-C that CasADi swallowed
        if say:
            say(text)

    outcome = run_problem(args.problem, args.out, progress=progress, published=published,
                          force=args.force, cli=True)
    echo(outcome.describe())
    return outcome.exit_code


def add_run_parser(sub, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add ``run`` to an argparse subparsers object; returns the new parser."""
    parents = list(parents)
    p = sub.add_parser("run", parents=parents,
                       help="run a problem file (design, schedule or design+schedule)",
                       description="Solve the problem a TOML file states and write summary.json, "
                                   "tables, blade or schedule files and figures to --out "
                                   "(default results/NAME). kind = \"design\" (the default): "
                                   "chord/twist at operating points; kind = \"schedule\": the "
                                   "optimal rotor-speed and pitch schedule from cut-in to "
                                   "cut-out with AEP, shadow prices and a ROSCO Cp_Ct_Cq.txt; "
                                   "kind = \"design+schedule\": chord, twist and schedule for "
                                   "maximum AEP. Exit 0 only if the result is optimal and its "
                                   "re-analysis by the float solver agrees (for a schedule: at "
                                   "every wind speed).",
                       epilog="Every key of a problem file: docs/reference/problem-file.md")
    p.add_argument("problem", metavar="PROBLEM", help="problem file (.toml)")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/NAME)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--reference", metavar="CSV",
                   help="schedule problems: draw a published curve on the power, speed/pitch "
                        "and thrust figures (CSV with a wind column such as wind_m_s or U_mps "
                        "and any of P_kW, power_W, thrust_kN, rotor_speed_rpm, pitch_deg, tsr, "
                        "tip_speed_m_s, CP, CT; units in the header)")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.set_defaults(func=cmd_run)
    return p
