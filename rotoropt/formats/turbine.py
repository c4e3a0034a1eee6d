"""One entry point for turbines: a bundled name or a file path.

:func:`load_turbine` accepts

* a bundled name, case-insensitive: the windIO package's example turbines
  (``IEA-15-240-RWT``, ``IEA-22-280-RWT``, read from the installed ``windIO``
  package at run time) and the TOML files in ``problems/turbines/`` (looked up
  beside the rotoropt package, i.e. in the repository, and in the current
  directory);
* a path to a windIO file (``.yaml`` / ``.yml``, v1 or v2 detected), to a
  rotoropt TOML turbine file (``.toml``), to an AeroDyn v15 primary input file
  (``.dat``, with its ElastoDyn file beside it) or to an OpenFAST ``.fst``
  file (:mod:`rotoropt.formats.openfast`).

The windIO examples are offered only when the optional ``windIO`` package is
installed (``pip install "rotoropt[windio]"``); without it the same names
resolve to the bundled TOML files, which give the same rotors.

A name that is both a windIO example and a bundled TOML file (the converter in
:mod:`rotoropt.bundle` writes the IEA turbines as TOML) resolves to the windIO
file, which is the source the TOML was generated from and the only one that
can be resampled with ``n_stations``; the two give the same rotor (tested).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from rotoropt.errors import InputError
from rotoropt.formats.openfast import read_aerodyn_primary, read_openfast
from rotoropt.formats.turbine_toml import read_turbine_toml
from rotoropt.formats.windio import read_windio
from rotoropt.formats.windio_examples import (
    WINDIO_EXAMPLES,
    apply_repository_data,
    windio_example_path,
    windio_examples_dir,
)
from rotoropt.rotor import Rotor

__all__ = [
    "WINDIO_EXAMPLES",
    "bundled_turbine_dirs",
    "list_bundled_turbines",
    "load_turbine",
    "resolve_turbine",
    "windio_example_path",
]

_YAML_SUFFIXES = (".yaml", ".yml")
_TOML_SUFFIXES = (".toml",)
_OPENFAST_SUFFIXES = (".dat", ".fst")


def bundled_turbine_dirs() -> list[Path]:
    """Folders searched for bundled TOML turbines, existing ones only, without repeats.

    ``problems/turbines`` beside the rotoropt package (the repository layout),
    ``problems/turbines`` in the current directory and ``<sys.prefix>/share/rotoropt/
    problems/turbines`` (where ``pip install .`` puts the bundled files).
    """
    candidates = [Path(__file__).resolve().parents[2] / "problems" / "turbines",
                  Path.cwd() / "problems" / "turbines",
                  # a non-editable install puts them here (pyproject's data-files)
                  Path(sys.prefix) / "share" / "rotoropt" / "problems" / "turbines"]
    seen: list[Path] = []
    for c in candidates:
        if c.is_dir() and all(c.resolve() != s.resolve() for s in seen):
            seen.append(c)
    return seen


def _bundled_toml() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for folder in bundled_turbine_dirs():
        for f in sorted(folder.glob("*.toml")):
            found.setdefault(f.stem.lower(), f)
    return found


def list_bundled_turbines() -> tuple[str, ...]:
    """Names :func:`load_turbine` accepts, sorted (windIO examples and bundled TOML files)."""
    names: dict[str, str] = {}
    folder = windio_examples_dir()
    for n in WINDIO_EXAMPLES:
        if folder is not None and (folder / f"{n}.yaml").is_file():
            names[n.lower()] = n
    for key, path in _bundled_toml().items():
        names.setdefault(key, path.stem)
    return tuple(sorted(names.values(), key=str.lower))


def _looks_like_path(spec: str) -> bool:
    p = Path(spec)
    return (p.suffix.lower() in _YAML_SUFFIXES + _TOML_SUFFIXES + _OPENFAST_SUFFIXES
            or os.sep in spec
            or "/" in spec or p.is_file())


def resolve_turbine(spec: str | os.PathLike[str]) -> Path:
    """The file a turbine spec refers to (see :func:`load_turbine`).

    Raises
    ------
    InputError
        For an unknown name (the message lists the known names).
    """
    if isinstance(spec, os.PathLike) or _looks_like_path(str(spec)):
        return Path(spec)
    name = str(spec).strip()
    if name.lower() in (n.lower() for n in WINDIO_EXAMPLES) and windio_examples_dir():
        return windio_example_path(name)
    toml = _bundled_toml().get(name.lower())
    if toml is not None:
        return toml
    known = list_bundled_turbines()
    raise InputError(
        f"unknown turbine '{name}'; known: {', '.join(known) if known else 'none found'} "
        "(or give a path to a windIO .yaml/.yml or a rotoropt .toml file)",
        field="turbine", value=name,
    )


def load_turbine(
    spec: str | os.PathLike[str],
    *,
    n_stations: int | None = None,
    airfoil_blend: str | None = None,
) -> Rotor:
    """Load a turbine by bundled name or file path.

    Parameters
    ----------
    spec
        ``"IEA-15-240-RWT"``, ``"iea-22-280-rwt"``, the stem of a bundled TOML
        file, or a path to a ``.yaml``/``.yml`` (windIO) or ``.toml`` file.
    n_stations
        windIO only: resample the blade at this many stations (default: the
        file's grid). A TOML file lists its own stations and refuses it.
    airfoil_blend
        ``"thickness"`` (default) or ``"nearest"``; see
        :func:`~rotoropt.formats.windio.read_windio` and
        :func:`~rotoropt.formats.turbine_toml.read_turbine_toml`.

    Returns
    -------
    Rotor

    Raises
    ------
    InputError
        Unknown name, unknown file type, or any error of the file's reader.
    """
    path = resolve_turbine(spec)
    suffix = path.suffix.lower()
    if suffix in _YAML_SUFFIXES:
        rotor = read_windio(path, n_stations=n_stations,
                            airfoil_blend=airfoil_blend or "thickness")
        if not (isinstance(spec, os.PathLike) or _looks_like_path(str(spec))):
            # a bundled name: the same environment and control data as the bundled TOML
            rotor = apply_repository_data(rotor, path.stem)
        return rotor
    if suffix in _TOML_SUFFIXES:
        if n_stations is not None:
            raise InputError("n_stations resamples windIO blades only; a TOML turbine file "
                             "lists its own stations", source=os.fspath(path),
                             field="n_stations", value=n_stations)
        return read_turbine_toml(path, airfoil_blend=airfoil_blend)
    if suffix in _OPENFAST_SUFFIXES:
        if n_stations is not None:
            raise InputError("n_stations resamples windIO blades only; an AeroDyn blade file "
                             "lists its own nodes", source=os.fspath(path),
                             field="n_stations", value=n_stations)
        if not path.is_file():
            raise InputError("file not found", source=os.fspath(path), field="turbine")
        return read_openfast(path) if suffix == ".fst" else read_aerodyn_primary(path)
    raise InputError("unknown turbine file type: expected .yaml/.yml (windIO), .toml "
                     "(rotoropt turbine file), .dat (AeroDyn v15 primary file) or .fst "
                     "(OpenFAST)", source=os.fspath(path), field="turbine",
                     value=path.suffix or os.fspath(path))
