"""``rotoropt study``: a constraint study (a sweep of a problem) from the command line.

The options map onto :func:`rotoropt.study.driver.run_study`; :func:`main_study` is the
same command on its own (``python -m rotoropt.cli.study STUDY``).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from rotoropt.cli.args import positive_int
from rotoropt.errors import InputError, RotoroptError
from rotoropt.files.outfolder import check_out_arg
from rotoropt.runtime import interrupts
from rotoropt.study.driver import run_study
from rotoropt.study.spec import EXECUTORS

__all__ = ["add_study_parser", "cmd_study", "main_study"]

_DESCRIPTION = ("Solve a base problem along a sweep of one or two of its parameters (e.g. a "
                "cap's bound: the epsilon-constraint Pareto front), by continuation, "
                "optionally in parallel; write study.csv, figures and summary.json to --out "
                "(default results/NAME). A rerun resumes from the points stored in "
                "points.jsonl. Exit 0 only if every point is optimal, 1 if some are not.")


def add_study_parser(subparsers, parents: Sequence[argparse.ArgumentParser] = ()):
    """Add ``study`` to an argparse subparsers object; returns the new parser."""
    p = subparsers.add_parser("study", parents=list(parents),
                              help="run a constraint study (a sweep of a problem)",
                              description=_DESCRIPTION)
    _add_study_arguments(p)
    p.set_defaults(func=cmd_study)
    return p


def _add_study_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", metavar="STUDY", help="study file (.toml)")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/NAME)")
    p.add_argument("--executor", choices=EXECUTORS, default="serial",
                   help="serial (default), process (a process pool) or dask (dask.distributed)")
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="worker processes (default 1 serial, else the CPU count, at most 8)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address (default: a local cluster on 127.0.0.1)")
    p.add_argument("--chunks", type=positive_int, metavar="N",
                   help="contiguous pieces of the sweep, each started cold (default: workers)")
    p.add_argument("--fresh", action="store_true",
                   help="discard the stored points and solve everything again")
    p.add_argument("--cold", action="store_true",
                   help="no continuation: start every point from the reference blade (stored "
                        "apart from the continuation points)")
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that holds files rotoropt did not write (only "
                        "rotoropt's own files are replaced)")
    p.add_argument("--keep-failed", action="store_true",
                   help="reuse stored points that were not optimal (default: solve them again)")


def cmd_study(args) -> int:
    """Run ``rotoropt study`` from parsed arguments; returns the exit code."""
    check_out_arg(args.out)
    if args.executor == "serial" and args.workers is not None and args.workers != 1:
        raise InputError("the serial executor runs one point at a time; --workers needs "
                         "--executor process or dask", field="--workers", value=args.workers)
    workers = args.workers
    if workers is None:
        workers = 1 if args.executor == "serial" else max(1, min(os.cpu_count() or 1, 8))
    outcome = run_study(args.study, args.out, workers=workers, executor=args.executor,
                        scheduler=args.scheduler, progress=not args.quiet, chunks=args.chunks,
                        fresh=args.fresh, figures=False if args.no_figures else None,
                        continuation=not args.cold, force=args.force,
                        keep_failed=args.keep_failed, cli=True)
    try:
        print(outcome.describe(), flush=True)
    except BrokenPipeError:  # pragma: no cover
        pass
    return outcome.exit_code


def main_study(argv: Sequence[str] | None = None) -> int:
    """``python -m rotoropt.cli.study STUDY [options]``: 0 complete, 1 partial/failed, 2 input,
    130 interrupted."""
    parser = argparse.ArgumentParser(prog="python -m rotoropt.cli.study", description=_DESCRIPTION)
    _add_study_arguments(parser)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        with interrupts.handling():
            code = cmd_study(args)
            interrupts.check()
            return code
    except KeyboardInterrupt as exc:
        print("\nrotoropt study: interrupted (finished points are stored; run again to "
              "resume)", file=sys.stderr)
        return interrupts.exit_code(exc if isinstance(exc, interrupts.Interrupted) else None)
    except InputError as exc:
        print(f"rotoropt study: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except RotoroptError as exc:
        print(f"rotoropt study: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main_study())
