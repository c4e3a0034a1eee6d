"""A designed blade as a full windIO turbine: the input turbine with its outer shape replaced.

:func:`write_windio_turbine` loads the windIO file a rotor was read from,
replaces the blade's chord and twist (``components.blade.outer_shape`` in v2,
twist in degrees; ``outer_shape_bem`` in v1, twist in radians) by the rotor's
stations, and writes the whole document again. The stations' non-dimensional
positions are found on the file's own reference axis (``grid`` where
``reference_axis.z = span − hub radius``), so reading the written file with
:func:`~rotoropt.formats.windio.read_windio` gives the rotor's chord and twist
back at its stations. Everything else (airfoils, structure, tower, control)
is kept as the input file has it; comments and YAML anchors are not.

:func:`validate_windio` runs the ``windIO`` package's own schema validator
(``windIO.validate(..., "turbine/turbine_schema")``) when that optional
package is installed (``pip install "rotoropt[windio]"``).
"""

from __future__ import annotations

import copy
import importlib.util
import os
from pathlib import Path

import numpy as np
import yaml

from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.formats.windio import windio_version
from rotoropt.formats.windio_examples import windio_example_path
from rotoropt.formats.windio_yaml import load_yaml, plain
from rotoropt.rotor import Rotor

__all__ = ["windio_available", "validate_windio", "windio_source", "write_windio_turbine"]


def windio_available() -> bool:
    """True if the optional ``windIO`` package is installed (its validator can run)."""
    return importlib.util.find_spec("windIO") is not None


def windio_source(rotor: Rotor) -> Path | None:
    """The windIO file the rotor was read from, if it was and the file still exists.

    A bundled TOML turbine converted from a windIO example (``python -m
    rotoropt.bundle``) names its source; that example is used when the windIO
    package is installed.
    """
    if not isinstance(rotor.info, dict) or rotor.info.get("windio_version") is None:
        return None
    p = Path(str(rotor.source))
    if p.is_file() and p.suffix.lower() in (".yaml", ".yml"):
        return p
    origin = str(rotor.info.get("converted_from", ""))
    prefix = "windIO package examples/turbine/"
    if origin.startswith(prefix) and windio_available():
        try:
            return windio_example_path(Path(origin[len(prefix):]).stem)
        except InputError:
            return None
    return None


def write_windio_turbine(rotor: Rotor, source: str | os.PathLike[str],
                         path: str | os.PathLike[str], *, name: str | None = None,
                         comment: str = "") -> Path:
    """Write ``source`` (a windIO turbine) with the blade's chord and twist taken from ``rotor``.

    Parameters
    ----------
    rotor
        The rotor whose chord and twist are written (its stations must lie on
        the source blade, e.g. a design of a rotor read from ``source``).
    source
        The windIO file to start from.
    path
        Output ``.yaml``.
    name
        The document's ``name`` (default: unchanged).
    comment
        Comment lines for the top of the file.
    """
    src = os.fspath(source)
    data = copy.deepcopy(load_yaml(source, source=src))
    version = windio_version(data, source=src)
    try:
        blade = data["components"]["blade"]
        shape = blade["outer_shape"] if version == 2 else blade["outer_shape_bem"]
        axis = blade["reference_axis"] if version == 2 else shape["reference_axis"]
        zg = np.asarray(axis["z"]["grid"], float)
        zv = np.asarray(axis["z"]["values"], float)
        hub_d = float(data["components"]["hub"]["diameter"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"not a windIO turbine with a blade outer shape ({exc})",
                         source=src, field="components.blade") from None
    z = rotor.blade.span - 0.5 * hub_d
    tol = 1e-9 * max(float(zv[-1]), 1.0)
    if z[0] < zv[0] - tol or z[-1] > zv[-1] + tol:
        raise InputError("the rotor's stations do not lie on this file's blade (span "
                         f"{rotor.blade.span[0]:g}..{rotor.blade.span[-1]:g} m)", source=src,
                         field="components.blade.reference_axis.z")
    grid = np.clip(np.interp(z, zv, zg), 0.0, 1.0)
    twist = rotor.blade.twist_deg if version == 2 else np.radians(rotor.blade.twist_deg)
    shape["chord"] = {"grid": plain(grid), "values": plain(rotor.blade.chord)}
    shape["twist"] = {"grid": plain(grid), "values": plain(twist)}
    if name is not None:
        data["name"] = name
    head = "".join(f"# {c}\n" if c else "#\n" for c in comment.splitlines())
    text = head + yaml.safe_dump(plain(data), sort_keys=False, default_flow_style=None,
                                 width=100)
    atomic_write_text(path, text)
    return Path(path)


def validate_windio(path: str | os.PathLike[str]) -> None:
    """Validate a windIO turbine file with the windIO package's schema.

    Raises
    ------
    InputError
        If ``windIO`` is not installed, or naming the first schema violation.
    """
    if not windio_available():
        raise InputError("the windIO package is not installed (pip install "
                         "\"rotoropt[windio]\")", source=os.fspath(path), field="windIO")
    import jsonschema
    import windIO

    try:
        windIO.validate(os.fspath(path), schema_type="turbine/turbine_schema")
    except jsonschema.exceptions.ValidationError as exc:
        where = ".".join(str(p) for p in exc.absolute_path) or "(document)"
        raise InputError(f"windIO schema: {exc.message[:200]}", source=os.fspath(path),
                         field=where) from None
