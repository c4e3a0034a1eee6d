"""The windIO package's example turbines: where they are, and what their repositories add.

The optional ``windIO`` package ships the IEA-15-240-RWT and IEA-22-280-RWT as example
YAML files; :func:`windio_example_path` finds them without importing the package.
Some values a turbine's own repository states are missing from those examples (the
IEA-15's air density, tip-speed limit, generator efficiency); :data:`REPOSITORY_DATA`
holds them with their source and :func:`apply_repository_data` fills them in, so that a
turbine loaded by name and the bundled TOML file written from it
(``python -m rotoropt.bundle``) are the same rotor.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, replace
from pathlib import Path

from rotoropt.errors import InputError
from rotoropt.rotor import Environment, Rotor

__all__ = [
    "REPOSITORY_DATA",
    "WINDIO_EXAMPLES",
    "RepositoryData",
    "apply_repository_data",
    "windio_example_path",
    "windio_examples_dir",
]

#: windIO example turbines offered by name (file names in ``windIO/examples/turbine``).
WINDIO_EXAMPLES = ("IEA-15-240-RWT", "IEA-22-280-RWT")


def windio_examples_dir() -> Path | None:
    """The installed windIO package's ``examples/turbine`` folder, or ``None`` without windIO."""
    # find_spec locates the package without importing it: importing windIO
    # pulls in xarray and jsonschema, which a reader of two YAML files does not need.
    spec = importlib.util.find_spec("windIO")
    if spec is None or not spec.submodule_search_locations:
        return None
    folder = Path(next(iter(spec.submodule_search_locations))) / "examples" / "turbine"
    return folder if folder.is_dir() else None


def windio_example_path(name: str) -> Path:
    """The installed windIO package's example YAML for a turbine name.

    Raises
    ------
    InputError
        If windIO is not installed or has no such example.
    """
    folder = windio_examples_dir()
    if folder is None:
        raise InputError("the windIO package is not installed (it is optional: pip install "
                         "\"rotoropt[windio]\" or pip install windIO)",
                         field="turbine", value=name)
    for known in WINDIO_EXAMPLES:
        if known.lower() == name.lower():
            path = folder / f"{known}.yaml"
            if path.is_file():
                return path
    raise InputError(f"the windIO package has no example turbine '{name}' (known: "
                     f"{', '.join(WINDIO_EXAMPLES)})", field="turbine", value=name)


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
