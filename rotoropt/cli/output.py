"""What the command line prints and returns: exit codes, stdout and stderr, text tables.

Results go to stdout (:func:`echo`, which survives a closed pipe), notes and progress to
stderr (:func:`info`); :data:`EXIT_OK`, :data:`EXIT_FAILURE` and :data:`EXIT_USAGE` are
the exit codes of every subcommand.
"""

from __future__ import annotations

import io
import math
import os
import sys
from collections.abc import Sequence

__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "PROG", "blend_text", "check_plot", "echo", "info",
           "si", "table"]

PROG = "rotoropt"
EXIT_OK = 0
EXIT_FAILURE = 1  # solver failures, unexpected errors
EXIT_USAGE = 2  # bad options and bad input data


def info(msg: str) -> None:
    """A note for the user, on stderr."""
    print(msg, file=sys.stderr)


def echo(text: str = "") -> None:
    """Print a result to stdout; a closed pipe (``| head``) silences stdout, not the run.

    The command goes on (figures and tables are still written) and exits 0.
    """
    try:
        print(text, flush=True)
    except BrokenPipeError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit


def check_plot(path) -> None:
    if path:
        from rotoropt.plots.operating import check_image_path

        check_image_path(path)


def si(value: float, unit: str, digits: int = 4) -> str:
    for factor, prefix in ((1e-9, "G"), (1e-6, "M"), (1e-3, "k")):
        if abs(value) * factor >= 1.0:
            return f"{value * factor:.{digits}g} {prefix}{unit}"
    return f"{value:.{digits}g} {unit}"


def table(header: Sequence[str], rows: Sequence[Sequence], formats: Sequence[str]) -> str:
    def cell(v, f):
        if not f:
            return str(v)
        if isinstance(v, float) and not math.isfinite(v):
            return "-"
        return format(v, f)

    cells = [[cell(v, f) for v, f in zip(row, formats)] for row in rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(header)]
    lines = ["  ".join(h.rjust(w) if f else h.ljust(w)
                       for h, w, f in zip(header, widths, formats)).rstrip()]
    for r in cells:
        lines.append("  ".join(c.rjust(w) if f else c.ljust(w)
                               for c, w, f in zip(r, widths, formats)).rstrip())
    return "\n".join(lines)


def blend_text(station) -> str:
    if len(station) == 1:
        return station[0][0]
    return " + ".join(f"{w:.3f} {n}" for n, w in station)
