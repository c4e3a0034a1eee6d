"""Regenerate the turbine data bundled with rotoropt from the windIO package.

Run from anywhere::

    python -m rotoropt.bundle

It needs the optional windIO package (``pip install -e ".[windio]"``), the one
place rotoropt uses it besides the schema validator. It reads the windIO package's
IEA-15-240-RWT and IEA-22-280-RWT example files
with :func:`~rotoropt.formats.windio.read_windio`, and writes, in the
repository beside the rotoropt package,

* ``airfoils/<turbine>/<airfoil>.dat``: each airfoil's ``default`` polars as an
  AeroDyn v15 file (:func:`~rotoropt.formats.aerodyn.write_aerodyn_v15`, exact
  to the last bit);
* ``problems/turbines/<turbine>.toml``: a rotoropt turbine file with the
  stations inline (span, chord, twist, precurve, presweep, relative thickness,
  per-station airfoil blend) that refers to those airfoil files.

So the bundled problems run on files the project's own readers and writers
produced, and ``load_turbine("problems/turbines/IEA-15-240-RWT.toml")`` gives
the same rotor as reading the windIO YAML directly (a test checks this). The
command prints every file it writes. Nothing in the written files depends on
the machine (paths are relative; the windIO source is named by its place in
the package).
"""

from __future__ import annotations

import os
import re
import sys
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from rotoropt.errors import RotoroptError
from rotoropt.formats.aerodyn import write_aerodyn_v15
from rotoropt.formats.turbine import WINDIO_EXAMPLES, windio_example_path
from rotoropt.formats.turbine_toml import write_turbine_toml
from rotoropt.formats.windio import read_windio
from rotoropt.rotor import Environment, Rotor

__all__ = ["BUNDLED_TURBINES", "main", "repository_root", "write_bundled_turbine"]

#: The turbines ``python -m rotoropt.bundle`` regenerates.
BUNDLED_TURBINES = WINDIO_EXAMPLES


@dataclass(frozen=True)
class RepositoryData:
    """What a turbine's own repository states and the windio package's example lacks.

    ``environment`` fills the turbine's ``[environment]`` when the windIO example
    has no ``environment`` block (a block in the example wins); ``control`` adds
    ``max_tip_speed`` (m/s) and ``generator_efficiency`` to the written ``[info]``,
    where ``from_turbine = true`` problem files read them. ``source`` is written
    into the file beside the values.
    """

    source: str
    environment: tuple[tuple[str, float], ...] = ()
    control: tuple[tuple[str, float], ...] = ()


#: Per bundled turbine. IEA-15-240-RWT: its repository's windIO file
#: (IEAWindTask37/IEA-15-240-RWT, WT_Ontology/IEA-15-240-RWT.yaml) has
#: ``environment: air_density 1.225, air_dyn_viscosity 1.81206e-5, shear_exp 0.12`` and
#: ``control: supervisory: maxTS 95``; the generator efficiency 95.756 % is the one its
#: published steady performance table was computed with (performance/
#: performance_ccblade.dat: 15.000 MW electrical for 15.665 MW aerodynamic above rated)
#: and its OpenFAST ServoDyn file's ``GenEff``. (The definition report, NREL/TP-5000-75698
#: Table 1, states 96.55 %.) The gearbox efficiency is read from the windio example
#: itself (``components.drivetrain.gearbox.efficiency``).
REPOSITORY_DATA = {
    "IEA-15-240-RWT": RepositoryData(
        source="the IEA-15-240-RWT repository's windIO file (IEAWindTask37/IEA-15-240-RWT, "
               "WT_Ontology/IEA-15-240-RWT.yaml: environment.air_density, air_dyn_viscosity, "
               "shear_exp; control.supervisory.maxTS) and its published performance table "
               "(performance/performance_ccblade.dat; OpenFAST ServoDyn GenEff) for the "
               "generator efficiency",
        environment=(("rho", 1.225), ("mu", 1.81206e-5), ("shear_exponent", 0.12)),
        control=(("max_tip_speed", 95.0), ("generator_efficiency", 0.95756)),
    ),
}

_SAFE = re.compile(r"[^A-Za-z0-9._-]+")
# Rotor.info entries worth carrying into the TOML [info] table (plain metadata).
_INFO_KEYS = ("windio_version", "rotor_orientation", "rated_power", "cut_in_wind_speed",
              "cut_out_wind_speed", "rotor_diameter", "turbine_class", "turbulence_class",
              "drivetrain", "hub_diameter", "cone_angle_deg_windio", "uptilt_deg_windio",
              "reference_axis_arc_length", "airfoil_blend", "polar_configuration")


def apply_repository_data(rotor: Rotor, name: str) -> Rotor:
    """``rotor`` with :data:`REPOSITORY_DATA` of turbine ``name`` filled in.

    The environment replaces the default one (a windIO file without an
    ``environment`` block); the control values go into ``info`` beside their
    source. Turbines without repository data are returned unchanged.
    """
    extra = REPOSITORY_DATA.get(name)
    if extra is None:
        return rotor
    info = dict(rotor.info)
    if extra.environment and rotor.environment == Environment():
        rotor = replace(rotor, environment=Environment(**dict(extra.environment)))
        info["environment_source"] = extra.source
    for key, value in extra.control:
        info[key] = value
    if extra.control:
        info["control_source"] = extra.source
    return replace(rotor, info=info)


def repository_root() -> Path:
    """The folder holding the rotoropt package (the repository in a source checkout)."""
    return Path(__file__).resolve().parents[1]


def _file_name(airfoil_name: str) -> str:
    return _SAFE.sub("_", airfoil_name).strip("_") + ".dat"


def write_bundled_turbine(
    name: str,
    out_dir_airfoils: str | os.PathLike[str] = "airfoils",
    out_dir_turbines: str | os.PathLike[str] = "problems/turbines",
) -> list[Path]:
    """Convert one windIO example turbine into AeroDyn polars and a TOML turbine file.

    Parameters
    ----------
    name
        A windIO example, ``"IEA-15-240-RWT"`` or ``"IEA-22-280-RWT"``.
    out_dir_airfoils
        Folder for the polars; they go to ``<out_dir_airfoils>/<name>/``.
    out_dir_turbines
        Folder for ``<name>.toml``.

    Returns
    -------
    list of Path
        The files written, polars first, the TOML file last.
    """
    yaml_path = windio_example_path(name)
    canonical = yaml_path.stem
    where = f"the windIO package's examples/turbine/{yaml_path.name}"
    rotor = apply_repository_data(read_windio(yaml_path), canonical)
    with open(yaml_path, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    af_dir = Path(out_dir_airfoils) / canonical
    af_dir.mkdir(parents=True, exist_ok=True)
    tdir = Path(out_dir_turbines)
    tdir.mkdir(parents=True, exist_ok=True)

    written: list[Path] = []
    files: dict[str, Path] = {}
    used = set()
    for af_name in rotor.blade.airfoil_names:
        af = rotor.airfoils[af_name]
        fname = _file_name(af_name)
        if fname.lower() in used:
            raise ValueError(f"two airfoils of {canonical} map to the file name {fname}")
        used.add(fname.lower())
        tc = "unknown" if af.relative_thickness is None else f"{af.relative_thickness:g}"
        comment = (f"Generated by `python -m rotoropt.bundle` from {where}\n"
                   f"(windIO {rotor.info.get('windio_version')}, airfoil '{af_name}', polar "
                   f"configuration '{rotor.info.get('polar_configuration')}'); relative "
                   f"thickness {tc}.")
        files[af_name] = write_aerodyn_v15(af, af_dir / fname, comment=comment)
        written.append(files[af_name])
    stale = sorted(p.name for p in af_dir.glob("*.dat") if p.name.lower() not in used)
    if stale:
        print(f"note: {af_dir} also holds files this run did not write: {', '.join(stale)}",
              file=sys.stderr)

    info = {k: rotor.info[k] for k in _INFO_KEYS if rotor.info.get(k) is not None}
    info["converted_from"] = f"windIO package examples/turbine/{yaml_path.name}"
    info["generated_by"] = "python -m rotoropt.bundle"
    if isinstance(rotor.control, dict):
        info["control"] = rotor.control
    gearbox = (((doc.get("components") or {}).get("drivetrain") or {}).get("gearbox") or {})
    if isinstance(gearbox.get("efficiency"), (int, float)):
        info["gearbox_efficiency"] = float(gearbox["efficiency"])
    env_note = ""
    for key in ("max_tip_speed", "generator_efficiency", "control_source",
                "environment_source"):
        if key in rotor.info:
            info[key] = rotor.info[key]
    if "environment_source" in rotor.info:
        env_note = "\n" + "\n".join(textwrap.wrap(
            "[environment] is not in the windIO example; it is taken from "
            + rotor.info["environment_source"] + ".", 88))
    header = (f"{canonical}: rotoropt turbine file generated by `python -m rotoropt.bundle`\n"
              f"from {where} (windIO {rotor.info.get('windio_version')}).\n"
              "Do not edit by hand: rerun the command instead.\n"
              "Stations are the windIO chord grid; span s = hub radius + reference-axis z.\n"
              "precone_deg / tilt_deg in CCBlade's sign (= windIO cone_angle / uptilt for an\n"
              "upwind rotor); precurve = reference-axis x (positive downwind).\n"
              "Per-station airfoils: a name, or {name = weight, ...} blended by relative\n"
              "thickness between the two neighbouring windIO airfoil positions."
              + env_note)
    toml_path = write_turbine_toml(rotor, tdir / f"{canonical}.toml", airfoil_files=files,
                                   info=info, header=header)
    written.append(toml_path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate every bundled turbine in the repository; print what was written.

    Optional arguments are turbine names to restrict the run to.
    """
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m rotoropt.bundle",
        description="Regenerate the bundled airfoil files (airfoils/) and turbine files "
                    "(problems/turbines/) from the windio package's reference turbines.")
    parser.add_argument("names", nargs="*", metavar="TURBINE",
                        help=f"turbines to regenerate (default: {', '.join(BUNDLED_TURBINES)})")
    args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    root = repository_root()
    try:
        for name in args.names or list(BUNDLED_TURBINES):
            paths = write_bundled_turbine(name, root / "airfoils", root / "problems" / "turbines")
            for p in paths:
                print(f"wrote {p.relative_to(root).as_posix()}")
    except RotoroptError as exc:
        print(f"rotoropt.bundle: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover - exercised by running the module
    raise SystemExit(main())
