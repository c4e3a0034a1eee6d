"""The schema of rotoropt's turbine file (``format_version = 1``): every table and key.

:func:`rotoropt.formats.turbine_toml.read_turbine_toml` checks a file against
:class:`TurbineFile` (:func:`rotoropt.files.schema.validate`), then the files it names
and the stations; ``docs/reference/turbine-file.md`` is written from these declarations.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import model_validator

from rotoropt.files.schema import Invalid, Num, Str, Table, checked, key

__all__ = [
    "FORMAT_VERSION",
    "AirfoilTable",
    "BladeTable",
    "EnvironmentTable",
    "RotorTable",
    "TurbineFile",
]

FORMAT_VERSION = 1


def _blades(value: Any) -> int:
    # a whole number, also written 3.0
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not float(value).is_integer() or value < 1:
        raise Invalid("must be a whole number >= 1")
    return int(value)


def _version(value: Any) -> int:
    if isinstance(value, bool) or value != FORMAT_VERSION:
        raise Invalid(f"unsupported format_version; this rotoropt reads {FORMAT_VERSION}")
    return FORMAT_VERSION


Blades = Annotated[Any, checked(_blades)]
Version = Annotated[Any, checked(_version)]


class RotorTable(Table):
    """``[rotor]``: blade count and the rotor's geometry."""

    blades: Blades = key(..., "Number of blades (a whole number >= 1)", kind="integer",
                         example=3)
    hub_radius: Num = key(..., "Hub radius (span of the blade root)", unit="m", example=1.5,
                          ge=0.0)
    tip_radius: Num | None = key(None, "Tip radius", unit="m",
                                 default_text="the last station's span", example=63.0)
    precone_deg: Num | None = key(None, "Precone, CCBlade's sign (the NREL 5-MW: 2.5)",
                                  unit="deg", default_text="`0.0`", example=2.5)
    tilt_deg: Num | None = key(None, "Shaft tilt, CCBlade's sign (positive nose-up)",
                               unit="deg", default_text="`0.0`", example=5.0)
    openfast_precone_deg: Num | None = key(
        None, "Instead of precone_deg: ElastoDyn's PreCone as it is (the sign is changed)",
        unit="deg", example=-2.5)
    openfast_shaft_tilt_deg: Num | None = key(
        None, "Instead of tilt_deg: ElastoDyn's ShftTilt as it is (the sign is changed)",
        unit="deg", example=-5.0)
    hub_height: Num | None = key(None, "Hub height (used with shear)", unit="m",
                                 default_text="`100.0`", example=90.0, gt=0.0)

    @model_validator(mode="after")
    def _angles(self):
        for ours, openfast, label in (("precone_deg", "openfast_precone_deg", "precone"),
                                      ("tilt_deg", "openfast_shaft_tilt_deg", "tilt")):
            mine, theirs = getattr(self, ours), getattr(self, openfast)
            if mine is not None and theirs is not None:
                raise Invalid(f"give the {label} once: rotor.{ours} or rotor.{openfast}, not "
                              "both", openfast, theirs)
            given, name = (theirs, openfast) if theirs is not None else (mine, ours)
            if given is not None and abs(given) >= 45.0:
                raise Invalid("must be within ±45 deg", name, given)
        return self

    def angle(self, ours: str, openfast: str) -> float:
        """The angle in CCBlade's sign (0 when neither key is given)."""
        theirs = getattr(self, openfast)
        if theirs is not None:
            return -theirs
        mine = getattr(self, ours)
        return 0.0 if mine is None else mine


class EnvironmentTable(Table):
    """``[environment]``: air properties and wind shear."""

    rho: Num | None = key(None, "Air density", unit="kg/m^3", default_text="`1.225`",
                          example=1.225, gt=0.0)
    mu: Num | None = key(None, "Dynamic viscosity of air", unit="kg/(m s)",
                         default_text="`1.81206e-05`", example=1.81206e-5, gt=0.0)
    shear_exponent: Num | None = key(None, "Power-law wind-shear exponent", unit="-",
                                     default_text="`0.0`", example=0.14, gt=-1.0, lt=1.0)

    def given_values(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in type(self).model_fields if k in self.given()}


class BladeTable(Table):
    """``[blade]``: an AeroDyn v15 blade file with its polar files, or the stations inline
    (one value per station)."""

    aerodyn_blade: Str | None = key(
        None, "AeroDyn v15 blade file (span s = hub_radius + BlSpn, precurve = BlCrvAC, "
        "presweep = BlSwpAC, twist = BlTwist, chord = BlChord)",
        example="NRELOffshrBsline5MW_AeroDyn_blade.dat")
    airfoil_files: list[Any] | None = key(
        None, "With aerodyn_blade: the polar files in BlAFID order (AeroDyn v15/v13 or CSV; "
        "each airfoil named after its file's stem)", kind="array of strings",
        example=["Cylinder1.dat", "DU40_A17.dat"])
    span: list[Num] | None = key(None, "Station span from the rotor centre, strictly "
                                 "increasing, within [hub_radius, tip_radius]", unit="m",
                                 example=[2.0, 10.0, 25.0, 40.0])
    chord: list[Num] | None = key(None, "Chord at each station, > 0", unit="m",
                                  example=[2.0, 3.0, 2.0, 1.0])
    twist_deg: list[Num] | None = key(None, "Twist at each station, positive toward feather",
                                      unit="deg", example=[15.0, 10.0, 3.0, 0.0])
    precurve: list[Num] | None = key(None, "Out-of-plane offset, positive downwind",
                                     unit="m", default_text="zeros",
                                     example=[0.0, 0.0, -0.5, -2.0])
    presweep: list[Num] | None = key(None, "In-plane offset, toward the trailing edge",
                                     unit="m", default_text="zeros",
                                     example=[0.0, 0.0, 0.0, 0.1])
    relative_thickness: list[Num] | None = key(
        None, "t/c of each station, fractions in (0, 1]", unit="-",
        default_text="the airfoils'", example=[1.0, 0.4, 0.3, 0.21])
    airfoil: list[Any] | None = key(
        None, "The airfoil of each station: a name, or a blend {name = weight, ...} with "
        "weights >= 0 summing to 1", kind="array of strings or tables",
        example=["circular", {"circular": 0.25, "FFA-W3-301": 0.75}])


class AirfoilTable(Table):
    """``[[airfoils]]``: one airfoil named in ``blade.airfoil`` (inline stations)."""

    name: Str = key(..., "The name blade.airfoil uses", example="SNL-FFA-W3-500")
    file: Any = key(..., "Polar file (AeroDyn v15/v13 or CSV), relative to the TOML file",
                    kind="string", example="../../airfoils/IEA-15-240-RWT/SNL-FFA-W3-500.dat")
    relative_thickness: Num | None = key(None, "Relative thickness t/c, a fraction in (0, 1]",
                                         unit="-", default_text="the polar file's",
                                         example=0.5, gt=0.0, le=1.0)


class TurbineFile(Table):
    """A rotoropt turbine file."""

    format_version: Version | None = key(None, f"Format version; {FORMAT_VERSION} is the "
                                         "only one", kind="integer",
                                         default_text=f"`{FORMAT_VERSION}`",
                                         example=FORMAT_VERSION)
    name: Str | None = key(None, "Rotor name", default_text="the file stem",
                           example="NREL 5-MW")
    description: Str | None = key(None, "Free text", example="CCBlade's example rotor")
    rotor: RotorTable = key(..., "[rotor] below")
    environment: EnvironmentTable = key(default_factory=EnvironmentTable,
                                        doc="[environment] below")
    blade: BladeTable = key(..., "[blade] below")
    airfoils: list[AirfoilTable] | None = key(None, "[[airfoils]] below (inline stations)")
    polars: dict[str, Any] | None = key(None, "How the tables become the solver's polars: "
                                        "keys of rotoropt.sections.PolarOptions (see below)")
    info: dict[str, Any] | None = key(None, "Free-form, copied into Rotor.info")

