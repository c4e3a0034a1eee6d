"""The ``rotoropt`` command line.

Subcommands (each has ``--help``)::

    rotoropt polar FILE      read a polar file, extrapolate, fit, summarise, plot
    rotoropt show TURBINE    print (and plot) a rotor: radii, stations, airfoils
    rotoropt analyze TURBINE one operating point (summary, station table or JSON, plot)
    rotoropt surface TURBINE C_P/C_T/C_Q over tip-speed ratio x pitch (CSV tables, plot)
    rotoropt run PROBLEM     a problem file: a design, a schedule or both
    rotoropt study STUDY     a constraint study: a problem solved along a sweep

TURBINE is a bundled name (``IEA-15-240-RWT``) or a path to a windIO
``.yaml``/``.yml`` or rotoropt ``.toml`` file
(:func:`rotoropt.formats.turbine.load_turbine`).

Every problem with the input (an :class:`~rotoropt.errors.InputError`, a bad
option) ends the run with one line ``rotoropt: error: ...`` on stderr and exit
status 2; a solver failure or an environment fault (a read-only or full disk,
named by its path) with status 1; Ctrl-C with 130 and SIGTERM with 143, leaving
no result behind (:mod:`rotoropt.runtime.interrupts`, :mod:`rotoropt.files.outfolder`). An
unexpected exception also prints one line (``--debug`` shows the traceback).
Progress of long sweeps goes to stderr, results to stdout.

This package holds the parser and :func:`main`; each subcommand lives in its module
(:mod:`~rotoropt.cli.show` for ``polar`` and ``show``, :mod:`~rotoropt.cli.analyze`,
:mod:`~rotoropt.cli.surface`, :mod:`~rotoropt.cli.run`, :mod:`~rotoropt.cli.study`),
with its ``add_..._parser`` and ``cmd_...``; :mod:`~rotoropt.cli.args` has the argument
types, :mod:`~rotoropt.cli.model` the model options, :mod:`~rotoropt.cli.output` what
is printed.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import sys
import traceback
from collections.abc import Sequence

from rotoropt import compiled
from rotoropt.cli.analyze import add_analyze_parser
from rotoropt.cli.args import parse_range
from rotoropt.cli.output import EXIT_FAILURE, EXIT_OK, EXIT_USAGE, PROG
from rotoropt.cli.run import add_run_parser
from rotoropt.cli.show import add_polar_parser, add_show_parser
from rotoropt.cli.surface import add_surface_parser
from rotoropt.errors import EnvironmentFault, InputError, RotoroptError, SolverError
from rotoropt.runtime import interrupts
from rotoropt.version import __version__

__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "PROG", "UsageError", "build_parser", "main",
           "parse_range"]


class UsageError(Exception):
    """A bad command line (raised by the parser instead of exiting)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and never exit the interpreter."""

    def error(self, message: str):  # noqa: D401 - argparse API
        sub = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        where = f"{sub}: " if sub else ""
        raise UsageError(f"{where}{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    """The ``rotoropt`` parser with every subcommand (its errors raise :class:`UsageError`)."""
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of unexpected errors")
    common.add_argument("--no-compile", action="store_true", default=argparse.SUPPRESS,
                        help="use CasADi's virtual machine instead of compiled C functions "
                             "(also ROTOROPT_COMPILE=0)")
    parser = _Parser(
        prog=PROG,
        description="Wind-turbine rotor analysis by blade element momentum theory (BEMT) in CasADi.",
        epilog="Run 'rotoropt COMMAND --help' for the options of a command.",
        parents=[common],
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    add_polar_parser(sub, parents=[common])
    add_show_parser(sub, parents=[common])
    add_analyze_parser(sub, parents=[common])
    add_surface_parser(sub, parents=[common])
    add_run_parser(sub, parents=[common])
    # imported here, not at the top: ``python -m rotoropt.cli.study`` runs that module as
    # __main__, and it must not be imported (as rotoropt.cli.study) before
    from rotoropt.cli.study import add_study_parser

    add_study_parser(sub, parents=[common])
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d)")


def _join_negative_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--pitch -5:30:1`` → ``--pitch=-5:30:1``.

    argparse takes a value that starts with '-' for an option unless it is a
    plain negative number, so ranges such as ``-5:30:1`` would be refused.
    """
    takes_value = set()

    def collect(p):
        for action in p._actions:  # argparse keeps no public list of actions
            if action.option_strings and action.nargs != 0:
                takes_value.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                for child in action.choices.values():
                    collect(child)

    collect(parser)
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok in takes_value and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 solver/unexpected, 2 input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(_join_negative_values(parser, argv))
        if extra:
            cmd = getattr(args, "command", None)
            prog = f"{PROG} {cmd}" if cmd else PROG
            raise UsageError(f"{cmd + ': ' if cmd else ''}unrecognized arguments: "
                             f"{' '.join(extra)} (see '{prog} --help')")
    except UsageError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    debug = debug or getattr(args, "debug", False)
    if getattr(args, "no_compile", False):
        compiled.set_enabled(False)
    if getattr(args, "func", None) is None:
        print(f"{PROG}: error: choose a command: polar, show, analyze, surface, run or study "
              f"(see '{PROG} --help')", file=sys.stderr)
        return EXIT_USAGE
    if _stdout_closed():
        print(f"{PROG}: error: standard output is closed; results would be lost (redirect it "
              "to a file or /dev/null)", file=sys.stderr)
        return EXIT_FAILURE
    with interrupts.handling():
        try:
            code = int(args.func(args))
            interrupts.check()
            return code
        except KeyboardInterrupt as exc:  # Interrupted too
            return _interrupted(exc)
        except InputError as exc:
            _fail(exc, debug)
            return EXIT_USAGE
        except (SolverError, EnvironmentFault) as exc:
            if interrupts.received():
                return _interrupted(exc)
            _fail(exc, debug)
            return EXIT_FAILURE
        except RotoroptError as exc:
            if interrupts.looks_interrupted(exc):
                return _interrupted(exc)
            _fail(exc, debug)
            return EXIT_FAILURE
        except OSError as exc:
            if interrupts.received():
                return _interrupted(exc)
            if debug:
                traceback.print_exc()
            # an environment fault: name the path the operating system refused
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            print(f"{PROG}: error: {where}{exc.strerror or _one_line(exc)}", file=sys.stderr)
            return EXIT_FAILURE
        except MemoryError:
            print(f"{PROG}: error: out of memory (reduce the grid, stations or sectors)",
                  file=sys.stderr)
            return EXIT_FAILURE
        except Exception as exc:  # noqa: BLE001 - the one place that turns bugs into one line
            if interrupts.looks_interrupted(exc):
                # CasADi wraps a Ctrl-C inside a mapped call in a RuntimeError
                return _interrupted(exc)
            if debug:
                traceback.print_exc()
            hint = "" if debug else " (run with --debug to see the traceback)"
            print(f"{PROG}: error: unexpected {type(exc).__name__}: {_one_line(exc)}{hint}",
                  file=sys.stderr)
            return EXIT_FAILURE


def _stdout_closed() -> bool:
    """True when the shell started us with stdout closed (``>&-``)."""
    out = sys.stdout
    if out is None:
        return True
    try:
        fd = out.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return False  # captured (tests) or replaced: writable
    try:
        os.fstat(fd)
    except OSError:
        return True
    return False


def _interrupted(exc: BaseException | None = None) -> int:
    code = interrupts.exit_code(exc if isinstance(exc, interrupts.Interrupted) else None)
    with_what = "SIGTERM" if code == interrupts.EXIT_SIGTERM else "Ctrl-C"
    print(f"\n{PROG}: interrupted ({with_what}); no result was written (a study keeps its "
          "finished points: run again to resume)", file=sys.stderr)
    return code


def _fail(exc: Exception, debug: bool) -> None:
    if debug:
        traceback.print_exc()
    print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
