"""Polar files of any supported format: one entry point.

:func:`read_polar_file` is the one entry point the rest of rotoropt uses for a
user's polar: it picks the CSV or AeroDyn (v15 / v13) reader from the file's
extension and content (:func:`~rotoropt.formats.polarformat.detect_polar_format`),
and refuses anything else with one clear :class:`~rotoropt.errors.InputError`.
The text handling the readers share is in :mod:`rotoropt.formats.textfile`.
"""

from __future__ import annotations

import os
from pathlib import Path

from rotoropt.errors import InputError
from rotoropt.formats.aerodyn_polar import read_v13_text, read_v15_text
from rotoropt.formats.csvpolar import read_csv_text
from rotoropt.formats.polarformat import detect_polar_format
from rotoropt.formats.textfile import load_text
from rotoropt.polars.table import Airfoil

# detect_polar_format and load_text are imported from here by the CLI's polar command.
__all__ = ["detect_polar_format", "load_text", "read_polar_file"]


def read_polar_file(
    path: str | os.PathLike[str],
    *,
    name: str | None = None,
    duplicates: str = "drop",
    re: float | None = None,
) -> Airfoil:
    """Read a polar file in any supported format.

    ``.csv`` files go to :func:`~rotoropt.formats.csvpolar.read_csv_polar`;
    anything else is recognised by content (AeroDyn v15, AeroDyn v13, or a
    CSV-style table with a header line).

    Parameters
    ----------
    path
        The polar file.
    name
        Airfoil name; default the file stem.
    duplicates
        ``"drop"`` (default) removes exact duplicate rows with a note;
        ``"error"`` refuses them.
    re
        Reynolds number (absolute) for a CSV table, which carries none.
        AeroDyn files carry their own, so giving one for them is an error.

    Returns
    -------
    Airfoil

    Raises
    ------
    InputError
        For an unreadable file, an unknown format or any bad value.
    """
    text = load_text(path)
    if Path(path).suffix.lower() == ".csv":
        fmt = "csv"
    else:
        fmt = detect_polar_format(text)
    if fmt is None:
        raise InputError(
            "unknown polar format: expected an AeroDyn v15 file (NumTabs / NumAlf keywords), "
            "an AeroDyn v13 file ('Number of airfoil tables' line) or a CSV table with a "
            "header naming alpha_deg, cl, cd",
            source=text.source,
        )
    if fmt == "csv":
        return read_csv_text(text, name=name, re=re, duplicates=duplicates)
    if re is not None:
        raise InputError("an AeroDyn polar carries its own Reynolds numbers; do not pass re",
                         source=text.source, field="re", value=re)
    if fmt == "aerodyn15":
        return read_v15_text(text, name=name, duplicates=duplicates)
    return read_v13_text(text, name=name, duplicates=duplicates)
