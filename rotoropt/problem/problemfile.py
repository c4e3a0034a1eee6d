"""Problem files: a TOML file that states one design, schedule or design+schedule run.

:func:`load_problem` reads and checks the whole file before anything is solved:
an unknown key (at any level), a value of the wrong type or unit, or an
impossible combination is an :class:`~rotoropt.errors.InputError` naming the
problem file and the key (``constraints[1].bound``). :func:`run_problem
<rotoropt.runs.design.run_problem>` then builds the rotor and solves.

Format
------
.. code-block:: toml

    name = "iea15_max_cp"           # optional, default the file stem; names results/<name>
    description = "..."             # optional
    turbine = "IEA-15-240-RWT"      # bundled name, or a windIO .yaml / rotoropt .toml file
                                    # (a path is relative to this problem file)
    n_stations = 53                 # optional, windIO turbines only: resample the blade

    [model]                         # analysis options, all optional
    preset = "ccblade"              # ccblade (CCBlade/WISDEM/AeroDyn) | seed (the seed's reading)
    loss = "prandtl"                # prandtl | xu | none (tip loss)
    hub_loss = true
    momentum = "wilson-walker"      # wilson-walker | classical
    heavy_loading = true            # false: pure momentum (no a_c correction)
    a_c = 0.4                       # onset of the heavy-loading correction
    drag_in_induction = true        # default: the preset's (ccblade true, seed false)
    precone_closure = "ccblade"     # ccblade | seed; default: the preset's
    integration = "trapezoid"       # trapezoid (CCBlade) | simpson
    wake_rotation = true
    cascade = false
    tilt = true                     # shaft tilt of the turbine file
    shear = true                    # the turbine's shear exponent
    precurve = true                 # prebend / presweep
    n_sectors = 4                   # azimuth sectors (default 1 axisymmetric, 4 otherwise)
    yaw_deg = 0.0
    shear_exponent = 0.14           # overrides the turbine's
    rho = 1.225                     # overrides the turbine's
    hub_height = 150.0              # m, overrides the turbine's (shear profile)
    # 3-D stall delay: [polars] stall_delay = "none" | "snel" | "du-selig" | "du-selig-eggers",
    # stall_delay_form = "operating-point" (default) | "preprocessed"

    [polars]                        # optional: keys of a turbine file's [polars], applied on
    frictionless = false            # top of the turbine's own [polars] table

    [[points]]                      # one table per operating point, at least one
    wind = 10.0                     # m/s, > 0
    tsr = 9.0                       # or rpm = 7.5; tsr_bounds = [lo, hi] frees the rotor speed
    pitch_deg = 0.0                 # pitch_bounds = [lo, hi] (deg) frees the pitch
    weight = 1.0                    # weight in a multi-point objective
    name = "design point"           # optional label

    [design]                        # optional
    chord_points = 8                # B-spline control points: 0 frozen, >= 4, or "per-station"
    twist_points = 8
    chord_bounds = [0.3, 10.0]      # m, 0 < lo < hi
    twist_bounds_deg = [-10.0, 30.0]
    freeze_root_chord = true
    freeze_root_twist = false

    [objective]
    kind = "max_cp"                 # max_cp | max_power | max_energy | min_thrust |
                                    # min_root_flap_moment (max_energy: weights in hours)
    each_point = false              # true: one design per operating point (a sweep) instead of
                                    # one blade for the weighted sum over the points

    [[constraints]]                 # zero or more
    kind = "thrust"                 # see rotoropt.nlp.spec.CONSTRAINT_KINDS
    bound = 2.0e6                   # in the kind's unit (N, m, deg, ...), or instead:
    # bound_fraction_of_reference = 0.9    × the reference blade's value at the point
    # bound_fraction_of_unconstrained = 0.9  × the value of the design solved without
    #                                        this constraint (two solves)
    point = 0                       # the operating point a load constraint applies to
    name = "thrust cap"             # optional, default the kind (+ the point)

    [solver]                        # optional
    max_iter = 500
    tol = 1e-9
    a_max = 0.5                     # a <= a_max at every station (reported as the constraint
                                    # "induction safeguard"); false switches it off
    print_level = 0
    tie_break = 0.0                 # see rotoropt.nlp.spec.SolverSettings

    [output]                        # optional
    figures = true

Schedule problems
-----------------
``kind = "schedule"`` states an operating schedule of the turbine's blade (rotor speed
and pitch at every wind speed, :mod:`rotoropt.schedule.optimal`), ``kind = "design+schedule"``
chord/twist and that schedule in one NLP maximising the AEP (:mod:`rotoropt.schedule.codesign`).
Both are run by :mod:`rotoropt.runs.schedule`. ``name``, ``description``, ``turbine``,
``n_stations``, ``[model]``, ``[polars]`` and ``[output]`` are as above; ``[[points]]``
and ``[objective]`` are refused (the objective is the AEP), ``[design]`` and
``[[constraints]]`` belong to design+schedule only.

.. code-block:: toml

    kind = "schedule"               # or "design+schedule"

    [control]                       # required
    from_turbine = true             # rated power, rotor-speed limits (min_rotor_speed,
                                    # rated_rotor_speed), fine pitch and max_pitch_limit of
                                    # the windIO control section, cut-in/out of the assembly;
                                    # keys given here win over the file's
    rated_power = 15.0e6            # W (required without from_turbine); electrical if
    efficiency = 1.0                # efficiency < 1: P_aero x efficiency <= rated_power
    rpm_min = 5.0                   # rpm (required without from_turbine)
    rpm_max = 7.56                  # rpm (required without from_turbine)
    max_tip_speed = 95.0            # m/s, optional
    cut_in = 3.0                    # m/s (default 3, or the turbine file's)
    cut_out = 25.0                  # m/s (default 25, or the turbine file's)
    pitch_min_deg = 0.0             # deg (default -5, or the fine pitch)
    pitch_max_deg = 45.0            # deg (default 45, or max_pitch_limit)
    branch = "feather"              # feather | stall (stall: continuation mode only)
    thrust_cap = 1.6e6              # N, or instead:
    # peak_shaving = 0.8            # cap = fraction x the unconstrained schedule's peak
                                    # thrust (design+schedule: the reference blade's)
    a_max = 0.5                     # a <= a_max at every station; false: no bound

    [wind]                          # optional: start..stop by step (default cut-in to
    start = 3.0                     # cut-out by 0.5 m/s; stop - start a whole number of
    stop = 25.0                     # steps), or a list:
    step = 0.5
    # speeds = [3.0, 4.0, 6.0, ...] # m/s, strictly increasing, within cut-in..cut-out

    [energy]                        # the AEP's wind-speed distribution; default: the IEC
    distribution = "weibull"        # class of the turbine file. weibull (k, and A or mean)
    k = 2.0                         # | rayleigh (mean), or instead
    mean = 9.0                      # m/s
    # iec_class = "I"               # I | II | III | IV (Rayleigh, mean 0.2 V_ref)
    availability = 1.0              # in [0, 1]
    losses = 0.0                    # in [0, 1)

    [schedule]                      # kind = "schedule" only
    mode = "continuation"           # continuation: one NLP per wind speed, warm-started
                                    # | joint: one NLP over all wind speeds

    [surface]                       # the C_P/C_T/C_Q grid of Cp_Ct_Cq.txt and cp_surface.png
    enabled = true
    wind = 8.0                      # m/s
    tsr_range = [2.0, 14.5, 0.5]    # [start, stop, step] (default), or tsr = [list]
    pitch_range = [-5.0, 30.0, 1.0] # deg (default), or pitch_deg = [list]

    [solver]                        # optional: max_iter, tol (schedule: 300, 1e-10;
    max_iter = 300                  # design+schedule: 500, 1e-9 and print_level)

A design+schedule problem's ``[design]`` is that of a design problem, except that the
root twist is held by default (pitch and twist share a gauge) and a free twist with
``freeze_root_twist = false`` is refused. Its ``[[constraints]]`` take no ``point``
(load constraints hold at every wind speed) and are of the kinds
:data:`CODESIGN_CONSTRAINT_KINDS`; ``bound_fraction_of_reference`` works for
max_chord, min_chord (the reference blade's chord) and root_flap_moment (the
reference blade's largest root flap moment on its own optimal schedule).

Limits that depend on the turbine file (``from_turbine``) are checked when the run
loads it, still before any solve, with errors naming the problem file and the key.

**Units of the bounds**: thrust N, ct -, root_flap_moment N m, power_min W (a lower
bound), power_max W, max_chord / min_chord m, chord_slope m per m of span, twist_slope
deg per m, stall_margin deg (α ≤ α_stall − margin at the lifting stations),
max_induction -, tip_speed m/s, solidity_max / solidity_min -. ``chord_monotonic`` and
``pitch_monotonic`` (θ non-decreasing from operating point ``point`` on) take no bound.

**Reference fractions** (``bound_fraction_of_reference``): thrust, ct and
root_flap_moment take the reference blade's value at the constraint's point (its
given tsr/rpm and pitch), power_min / power_max its power there, tip_speed its tip
speed;
max_chord / min_chord the largest / smallest chord of the reference blade.

**Fractions of the unconstrained optimum** (``bound_fraction_of_unconstrained``,
thrust, ct and root_flap_moment only): the problem is first solved without every
such constraint (the other constraints kept), then again with the cap set to the
fraction times the unconstrained optimum's value at the constraint's point. Both
solves are reported.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.analysis import limits
from rotoropt.analysis.operating import AnalysisOptions
from rotoropt.bemt import (
    INTEGRATIONS,
    LOSS_MODELS,
    MODEL_PRESETS,
    MOMENTUM_MODELS,
    PRECONE_CLOSURES,
    Classical,
    Closure,
    NoLoss,
    Prandtl,
    WilsonWalker,
    Xu,
)
from rotoropt.errors import InputError
from rotoropt.files.tomlfile import read_toml
from rotoropt.nlp.spec import (
    CONSTRAINT_KINDS,
    OBJECTIVES,
    Constraint,
    DesignVariables,
    OperatingSpec,
    SolverSettings,
)
from rotoropt.schedule.optimal import BRANCHES
from rotoropt.sections import PolarOptions, polar_options_from_table

__all__ = [
    "KINDS",
    "PER_STATION",
    "ControlInput",
    "EnergySpec",
    "SurfaceSpec",
    "WindSpec",
    "ConstraintSpec",
    "ModelSpec",
    "Problem",
    "load_problem",
    "problem_from_dict",
]

#: ``chord_points = "per-station"``: more control points than any blade has stations,
#: which :class:`~rotoropt.nlp.spec.DesignVariables` turns into one variable per station.
PER_STATION = 1_000_000

KINDS = ("design", "schedule", "design+schedule")
_COMMON_KEYS = ("name", "description", "kind", "turbine", "n_stations", "model", "polars",
                "solver", "output")
_TOP_KEYS = _COMMON_KEYS + ("points", "design", "objective", "constraints")
_SCHEDULE_TOP_KEYS = _COMMON_KEYS + ("control", "wind", "energy", "schedule", "surface")
_CODESIGN_TOP_KEYS = _COMMON_KEYS + ("control", "wind", "energy", "surface", "design",
                                     "constraints")
#: The top-level keys of each problem kind.
KIND_KEYS = {"design": _TOP_KEYS, "schedule": _SCHEDULE_TOP_KEYS,
             "design+schedule": _CODESIGN_TOP_KEYS}
_CONTROL_KEYS = ("from_turbine", "rated_power", "efficiency", "rpm_min", "rpm_max",
                 "max_tip_speed", "cut_in", "cut_out", "pitch_min_deg", "pitch_max_deg",
                 "branch", "thrust_cap", "peak_shaving", "a_max")
_WIND_KEYS = ("start", "stop", "step", "speeds")
_ENERGY_KEYS = ("distribution", "k", "A", "mean", "iec_class", "availability", "losses")
_SCHEDULE_KEYS = ("mode",)
_SURFACE_KEYS = ("enabled", "wind", "tsr", "tsr_range", "pitch_deg", "pitch_range")
_SCHEDULE_SOLVER_KEYS = ("max_iter", "tol", "compile")
_CODESIGN_SOLVER_KEYS = ("max_iter", "tol", "print_level", "compile")
SCHEDULE_MODES = ("continuation", "joint")
DISTRIBUTIONS = ("weibull", "rayleigh")
#: Constraint kinds a design+schedule problem accepts; each applies at every wind speed
#: (loads) or to the blade.
CODESIGN_CONSTRAINT_KINDS = ("max_chord", "min_chord", "chord_monotonic", "chord_slope",
                             "twist_slope", "solidity_max", "solidity_min", "stall_margin",
                             "max_induction", "root_flap_moment")
#: ... and those of them that take ``bound_fraction_of_reference`` (root_flap_moment: of the
#: reference blade's largest root flap moment on its own optimal schedule).
CODESIGN_REFERENCE_KINDS = ("max_chord", "min_chord", "root_flap_moment")
#: Defaults of the schedule tables (the surface: TSR 2..14.5 step 0.5, pitch -5..30 step 1).
DEFAULT_WIND_STEP = 0.5
DEFAULT_SURFACE_WIND = 8.0
DEFAULT_TSR_RANGE = (2.0, 14.5, 0.5)
DEFAULT_PITCH_RANGE = (-5.0, 30.0, 1.0)
_MODEL_KEYS = ("loss", "hub_loss", "momentum", "heavy_loading", "a_c", "drag_in_induction",
               "precone_closure", "wake_rotation", "cascade", "tilt", "shear", "precurve",
               "n_sectors", "yaw_deg", "shear_exponent", "rho", "preset", "integration",
               "hub_height")
_POINT_KEYS = ("wind", "tsr", "rpm", "tsr_bounds", "pitch_deg", "pitch_bounds", "weight", "name")
_DESIGN_KEYS = ("chord_points", "twist_points", "chord_bounds", "twist_bounds_deg",
                "freeze_root_chord", "freeze_root_twist")
_OBJECTIVE_KEYS = ("kind", "each_point")
_CONSTRAINT_KEYS = ("kind", "bound", "bound_fraction_of_reference",
                    "bound_fraction_of_unconstrained", "point", "name")
_SOLVER_KEYS = ("max_iter", "tol", "a_max", "print_level", "tie_break", "compile")
_OUTPUT_KEYS = ("figures",)

LOSSES = LOSS_MODELS
MOMENTUM = MOMENTUM_MODELS
PRESETS = tuple(MODEL_PRESETS)

#: Constraints that act on an operating point (may name one with ``point``).
POINT_KINDS = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "tip_speed",
               "stall_margin", "max_induction", "pitch_monotonic")
#: Constraints without a bound.
UNBOUNDED_KINDS = ("chord_monotonic", "pitch_monotonic")
#: Kinds that accept ``bound_fraction_of_reference`` / ``bound_fraction_of_unconstrained``.
REFERENCE_KINDS = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "tip_speed",
                   "max_chord", "min_chord")
UNCONSTRAINED_KINDS = ("thrust", "ct", "root_flap_moment")
#: Unit of each kind's bound, for messages and reports.
BOUND_UNITS = {"thrust": "N", "ct": "-", "root_flap_moment": "N m", "power_min": "W",
               "power_max": "W", "pitch_monotonic": "-",
               "max_chord": "m", "min_chord": "m", "chord_monotonic": "-",
               "chord_slope": "m/m", "twist_slope": "deg/m", "stall_margin": "deg",
               "max_induction": "-", "tip_speed": "m/s", "solidity_max": "-",
               "solidity_min": "-"}
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


# --------------------------------------------------------------------------- records


@dataclass(frozen=True)
class ModelSpec:
    """The ``[model]`` table: closure and analysis options (see :mod:`rotoropt.bemt`)."""

    loss: str = "prandtl"
    hub_loss: bool = True
    momentum: str = "wilson-walker"
    heavy_loading: bool = True
    a_c: float = 0.4
    drag_in_induction: bool | None = None  # None: the preset's
    precone_closure: str | None = None  # None: the preset's
    wake_rotation: bool = True
    cascade: bool = False
    tilt: bool = True
    shear: bool = True
    precurve: bool = True
    n_sectors: int | None = None
    yaw_deg: float = 0.0
    shear_exponent: float | None = None
    rho: float | None = None
    preset: str = "ccblade"
    integration: str | None = None  # None: the preset's
    hub_height: float | None = None

    def closure(self) -> Closure:
        a_c = self.a_c if self.heavy_loading else None
        momentum = Classical(a_c=a_c) if self.momentum == "classical" else WilsonWalker(a_c=a_c)
        if self.loss == "prandtl":
            loss = Prandtl(tip=True, hub=self.hub_loss)
        elif self.loss == "xu":
            loss = Xu(tip=True, hub=self.hub_loss)
        else:
            loss = Prandtl(tip=False, hub=True) if self.hub_loss else NoLoss()
        from rotoropt.bemt import model_preset

        base = model_preset(self.preset).closure

        def pick(v, d):
            return d if v is None else v

        return replace(
            base, momentum=momentum, loss=loss,
            drag_in_induction=pick(self.drag_in_induction, base.drag_in_induction),
            precone_closure=pick(self.precone_closure, base.precone_closure),
            integration=pick(self.integration, base.integration),
            wake_rotation=self.wake_rotation, cascade=self.cascade)

    def analysis_options(self, polars: PolarOptions | None = None) -> AnalysisOptions:
        return AnalysisOptions(closure=self.closure(), yaw_deg=self.yaw_deg,
                               n_sectors=self.n_sectors, tilt=self.tilt, shear=self.shear,
                               precurve=self.precurve, shear_exponent=self.shear_exponent,
                               rho=self.rho, polars=polars, hub_height=self.hub_height)

    def describe(self) -> str:
        loss = {"prandtl": "Prandtl", "xu": "Xu", "none": "no"}[self.loss] + " tip loss"
        heavy = f"heavy loading a_c = {self.a_c:g}" if self.heavy_loading else "no heavy loading"
        cl = self.closure()
        return (f"preset '{self.preset}', precone closure '{cl.precone_closure}', "
                f"{cl.integration} rule, "
                f"{self.momentum} momentum, {loss}, {'hub loss' if self.hub_loss else 'no hub loss'}"
                f", {heavy}, drag in induction {'on' if cl.drag_in_induction else 'off'}, "
                f"tilt {'on' if self.tilt else 'off'}, shear {'on' if self.shear else 'off'}, "
                f"precurve {'on' if self.precurve else 'off'}")


@dataclass(frozen=True)
class ConstraintSpec:
    """One ``[[constraints]]`` table, before its bound is resolved.

    ``bound_from`` is ``"value"`` (``bound`` given), ``"reference"`` or
    ``"unconstrained"`` (``fraction`` times the reference blade's value or the
    unconstrained optimum's). ``key`` is the table's place in the file
    (``constraints[1]``), used in messages.
    """

    kind: str
    name: str
    bound: float | None = None
    bound_from: str = "value"
    fraction: float | None = None
    point: int | None = None
    key: str = ""

    def constraint(self, bound: float | None = None, *, point: int | None | str = "same"
                   ) -> Constraint:
        """The :class:`~rotoropt.nlp.spec.Constraint` with a resolved bound (and point)."""
        b = self.bound if bound is None else bound
        if b is None:
            b = 0.0
        return Constraint(kind=self.kind, bound=float(b), name=self.name,
                          point=self.point if point == "same" else point)

    def describe_bound(self) -> str:
        if self.bound_from == "value":
            return "given"
        what = "the reference blade" if self.bound_from == "reference" else \
            "the unconstrained optimum"
        return f"{self.fraction:g} x the value of {what}"


@dataclass(frozen=True)
class Problem:
    """A checked design problem (see the module docstring for the file format)."""

    name: str
    source: str
    turbine: str
    points: tuple[OperatingSpec, ...]
    objective: str
    design: DesignVariables = field(default_factory=DesignVariables)
    constraints: tuple[ConstraintSpec, ...] = ()
    solver: SolverSettings = field(default_factory=SolverSettings)
    model: ModelSpec = field(default_factory=ModelSpec)
    polars: tuple[tuple[str, Any], ...] = ()
    each_point: bool = False
    figures: bool = True
    description: str = ""
    n_stations: int | None = None
    turbine_path: str | None = None
    point_names: tuple[str, ...] = ()
    #: ``design`` (chord/twist at operating points), ``schedule`` (Ω(V), θ(V) of the
    #: given blade) or ``design+schedule`` (chord/twist and the schedule, maximum AEP).
    kind: str = "design"
    control: ControlInput | None = None
    wind: WindSpec | None = None
    energy: EnergySpec | None = None
    #: ``continuation`` (one NLP per wind speed, warm-started) or ``joint`` (one NLP).
    schedule_mode: str = "continuation"
    surface: SurfaceSpec | None = None

    # ------------------------------------------------------------------ helpers
    @property
    def turbine_spec(self) -> str:
        """What :func:`~rotoropt.formats.turbine.load_turbine` is given."""
        return self.turbine_path or self.turbine

    def polar_options(self, base: PolarOptions | None) -> PolarOptions | None:
        """The turbine's polar options with this problem's ``[polars]`` keys applied on top."""
        if not self.polars:
            return base
        table = dict(self.polars)
        parsed = polar_options_from_table(table, source=self.source, prefix="polars")
        return replace(base or PolarOptions(), **{k: getattr(parsed, k) for k in table})

    def design_points(self) -> list[list[int]]:
        """The operating points of each design: all together, or one design per point."""
        n = len(self.points)
        return [[k] for k in range(n)] if self.each_point else [list(range(n))]


def _grid(start: float, stop: float, step: float) -> np.ndarray:
    """start, start + step, ..., stop; None if (stop - start) is not a whole number of steps."""
    n = (stop - start) / step
    k = round(n)
    if abs(n - k) > 1e-9 * max(1.0, abs(n)):
        return None
    return start + step * np.arange(k + 1)


@dataclass(frozen=True)
class ControlInput:
    """The ``[control]`` table as given: ``from_turbine`` and the keys the file sets.

    :meth:`spec` resolves it against the turbine file (its windIO ``control``
    section and the assembly's cut-in and cut-out) into a
    :class:`~rotoropt.schedule.optimal.ControlSpec`; keys given in the problem file win over
    the turbine file's values. ``a_max = false`` is stored as ``None``.
    """

    from_turbine: bool = False
    values: tuple[tuple[str, Any], ...] = ()

    def given(self) -> dict:
        return dict(self.values)

    def turbine_values(self, info: Mapping | None, source: str) -> dict:
        """rated_power, rpm_min, rpm_max, pitch limits, cut_in, cut_out of the turbine file."""
        info = info if isinstance(info, Mapping) else {}
        control = info.get("control")
        if not isinstance(control, Mapping):
            raise InputError("from_turbine = true, but the turbine file has no windIO control "
                             "section; give rated_power, rpm_min and rpm_max", source=source,
                             field="control.from_turbine", value=True)
        out = {}
        for key, name in (("rated_power", "rated_power"), ("rpm_min", "min_rotor_speed"),
                          ("rpm_max", "rated_rotor_speed"), ("pitch_min_deg", "fine_pitch"),
                          ("pitch_max_deg", "max_pitch_limit")):
            if name in control:
                out[key] = float(control[name])
        for key, name in (("cut_in", "cut_in_wind_speed"), ("cut_out", "cut_out_wind_speed"),
                          ("max_tip_speed", "max_tip_speed")):
            if info.get(name) is not None:
                out[key] = float(info[name])
        # drivetrain efficiency = gearbox x generator, as the turbine file states them
        # (the bundled IEA-15: gearbox 1.0 from windIO, generator 0.95756 from its published table)
        effs = [float(info[k]) for k in ("gearbox_efficiency", "generator_efficiency")
                if isinstance(info.get(k), (int, float))]
        if "generator_efficiency" in info and effs:
            out["efficiency"] = float(np.prod(effs))
        missing = [k for k in ("rated_power", "rpm_min", "rpm_max") if k not in out
                   and k not in self.given()]
        if missing:
            raise InputError(f"from_turbine = true, but the turbine file's control section "
                             f"lacks {', '.join(missing)}; give them in [control]",
                             source=source, field=f"control.{missing[0]}")
        return out

    def resolve(self, info: Mapping | None, source: str) -> tuple[dict, dict]:
        """(ControlSpec keywords, where each came from: problem file, turbine file, default)."""
        base = self.turbine_values(info, source) if self.from_turbine else {}
        kw = dict(base)
        origin = {k: "turbine file" for k in base}
        for k, v in self.values:
            kw[k] = v
            origin[k] = "problem file"
        for k in ("rated_power", "rpm_min", "rpm_max"):
            if k not in kw:  # pragma: no cover - the reader requires them without from_turbine
                raise InputError("missing key", source=source, field=f"control.{k}")
        return kw, origin

    def spec(self, info: Mapping | None, source: str):
        """The :class:`~rotoropt.schedule.optimal.ControlSpec`; errors name the problem file."""
        from rotoropt.schedule.optimal import ControlSpec

        kw, _ = self.resolve(info, source)
        try:
            return ControlSpec(**kw)
        except InputError as exc:
            field_ = exc.field or "control"
            # ControlSpec names pairs ('control.rpm_min/rpm_max'): name the one key of the
            # pair the problem file set, else the first
            if "/" in field_:
                head, pair = field_.rsplit(".", 1)
                keys = pair.split("/")
                given = [k for k in keys if k in self.given()]
                field_ = f"{head}.{given[0] if len(given) == 1 else keys[0]}"
            where = " (values from the turbine file and the problem file)" \
                if self.from_turbine else ""
            raise InputError(exc.message + where, source=source, field=field_,
                             value=exc.value) from None


@dataclass(frozen=True)
class WindSpec:
    """The ``[wind]`` table: ``speeds``, or ``start``/``stop``/``step`` (default cut-in to
    cut-out by 0.5 m/s)."""

    start: float | None = None
    stop: float | None = None
    step: float = DEFAULT_WIND_STEP
    speeds: tuple[float, ...] | None = None

    def grid(self, cut_in: float, cut_out: float, source: str) -> np.ndarray:
        """The wind speeds (m/s); every one within [cut_in, cut_out]."""
        if self.speeds is not None:
            V = np.array(self.speeds, float)
            key = "wind.speeds"
            lo_key = hi_key = key
        else:
            start = cut_in if self.start is None else self.start
            stop = cut_out if self.stop is None else self.stop
            lo_key, hi_key = "wind.start", "wind.stop"
            if not start < stop:
                raise InputError(f"start ({start:g} m/s) must be below stop ({stop:g} m/s)"
                                 + ("" if self.start is not None and self.stop is not None
                                    else " (a missing start/stop is the cut-in/cut-out)"),
                                 source=source, field="wind.stop" if self.stop is not None
                                 else "wind.start", value=stop)
            V = _grid(start, stop, self.step)
            if V is None:
                raise InputError(f"stop - start = {stop - start:g} m/s is not a whole number of "
                                 f"steps of {self.step:g} m/s", source=source, field="wind.step",
                                 value=self.step)
        tol = 1e-9
        if V[0] < cut_in - tol:
            raise InputError(f"wind speed {V[0]:g} m/s is below the cut-in {cut_in:g} m/s",
                             source=source, field=lo_key, value=float(V[0]))
        if V[-1] > cut_out + tol:
            raise InputError(f"wind speed {V[-1]:g} m/s is above the cut-out {cut_out:g} m/s",
                             source=source, field=hi_key, value=float(V[-1]))
        return V


@dataclass(frozen=True)
class EnergySpec:
    """The ``[energy]`` table: the wind-speed distribution of the AEP and the loss factors.

    ``distribution`` is ``weibull`` (``k`` and ``A`` or ``mean``), ``rayleigh``
    (``mean``), ``iec`` (``iec_class``) or ``turbine`` (the IEC class of the turbine
    file, the default when the table names none).
    """

    distribution: str = "turbine"
    k: float | None = None
    A: float | None = None
    mean: float | None = None
    iec_class: str | None = None
    availability: float = 1.0
    losses: float = 0.0

    def build(self, info: Mapping | None = None, source: str = "<problem>"):
        """The distribution object of :mod:`rotoropt.schedule.aep`."""
        from rotoropt.schedule import aep

        if self.distribution == "weibull":
            return (aep.Weibull(self.k, self.A) if self.A is not None
                    else aep.Weibull.from_mean(self.k, self.mean))
        if self.distribution == "rayleigh":
            return aep.Rayleigh(self.mean)
        if self.distribution == "iec":
            return aep.iec_class(self.iec_class, self.mean)
        cls = info.get("turbine_class") if isinstance(info, Mapping) else None
        if not cls:
            raise InputError("no wind-speed distribution: give [energy] distribution or "
                             "iec_class (the turbine file has no IEC class to default to)",
                             source=source, field="energy.distribution")
        try:
            return aep.iec_class(str(cls))
        except InputError as exc:
            raise InputError(f"the turbine file's IEC class: {exc.message}", source=source,
                             field="energy.iec_class", value=cls) from None

    def describe(self, info: Mapping | None = None) -> dict:
        d = self.build(info)
        out = {"kind": self.distribution, "shape_k": d.k, "scale_A_m_s": d.A,
               "mean_m_s": d.mean, "availability": self.availability, "losses": self.losses}
        if self.distribution in ("iec", "turbine"):
            out["iec_class"] = self.iec_class if self.distribution == "iec" else \
                str(info.get("turbine_class"))
            out["text"] = f"IEC class {out['iec_class']}: Rayleigh, mean {d.mean:g} m/s"
        elif self.distribution == "rayleigh":
            out["text"] = f"Rayleigh, mean {d.mean:g} m/s"
        else:
            out["text"] = f"Weibull k = {d.k:g}, A = {d.A:.4g} m/s (mean {d.mean:.4g} m/s)"
        return out


@dataclass(frozen=True)
class SurfaceSpec:
    """The ``[surface]`` table: the C_P/C_T/C_Q grid of ``Cp_Ct_Cq.txt`` and the contour."""

    enabled: bool = True
    wind: float = DEFAULT_SURFACE_WIND
    tsr: tuple[float, ...] = tuple(_grid(*DEFAULT_TSR_RANGE).tolist())
    pitch_deg: tuple[float, ...] = tuple(_grid(*DEFAULT_PITCH_RANGE).tolist())


# --------------------------------------------------------------------------- reader


class _Reader:
    """Typed access to the parsed TOML; every error names the file and the key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, message: str, key: str, value: Any = None) -> InputError:
        return InputError(message, source=self.source, field=key, value=value)

    @staticmethod
    def where(prefix: str, key: str) -> str:
        return f"{prefix}.{key}" if prefix else key

    def check_keys(self, table: Mapping, known: Sequence[str], prefix: str) -> None:
        for key in table:
            if key not in known:
                where = self.where(prefix, key)
                raise self.error(f"unknown key '{where}'; known: {', '.join(known)}", where)

    def table(self, doc: Mapping, key: str) -> dict:
        if key not in doc:
            return {}
        value = doc[key]
        if not isinstance(value, dict):
            raise self.error(f"[{key}] must be a table", key, value)
        return value

    def tables(self, doc: Mapping, key: str) -> list[dict]:
        if key not in doc:
            return []
        value = doc[key]
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            raise self.error(f"must be an array of tables [[{key}]]", key, value)
        return value

    def number(self, table: Mapping, key: str, prefix: str, default: float | None = None
               ) -> float | None:
        if key not in table:
            return default
        value = table[key]
        where = self.where(prefix, key)
        # TOML gives int or float; a bool or a quoted "1.5" is a mistake worth naming.
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error("must be a number", where, value)
        out = float(value)
        if not np.isfinite(out):
            raise self.error("must be a finite number", where, value)
        return out

    def integer(self, table: Mapping, key: str, prefix: str, default: int | None = None
                ) -> int | None:
        if key not in table:
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error("must be a whole number", self.where(prefix, key), value)
        return int(value)

    def boolean(self, table: Mapping, key: str, prefix: str, default: bool) -> bool:
        if key not in table:
            return default
        value = table[key]
        if not isinstance(value, bool):
            raise self.error("must be true or false", self.where(prefix, key), value)
        return value

    def string(self, table: Mapping, key: str, prefix: str, default: str | None = None,
               choices: Sequence[str] | None = None) -> str | None:
        if key not in table:
            return default
        value = table[key]
        where = self.where(prefix, key)
        if not isinstance(value, str):
            raise self.error("must be a string", where, value)
        if choices is not None and value not in choices:
            raise self.error(f"must be one of {', '.join(choices)}", where, value)
        return value

    def pair(self, table: Mapping, key: str, prefix: str, *, strict: bool = True
             ) -> tuple[float, float] | None:
        """[lo, hi] with lo < hi (``strict``) or lo <= hi."""
        if key not in table:
            return None
        value = table[key]
        where = self.where(prefix, key)
        if not isinstance(value, list) or len(value) != 2 or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise self.error("must be two numbers [low, high]", where, value)
        lo, hi = float(value[0]), float(value[1])
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise self.error("must be finite numbers", where, value)
        if lo > hi or (strict and lo == hi):
            raise self.error("bounds are reversed: need [low, high] with low < high", where,
                             value)
        return lo, hi

    def positive(self, value: float | None, where: str, what: str = "must be > 0") -> None:
        if value is not None and not value > 0:
            raise self.error(what, where, value)

    def at_most(self, value: float | None, where: str, top: float, unit: str = "") -> None:
        """The documented upper bounds (:mod:`rotoropt.analysis.limits`)."""
        if value is not None and value > top:
            raise self.error(f"must be at most {top:g}{unit} (rotoropt.analysis.limits)", where, value)


def _read_points(rd: _Reader, doc: Mapping) -> tuple[list[OperatingSpec], list[str]]:
    if "points" not in doc:
        raise rd.error("missing [[points]]: a design needs at least one operating point",
                       "points")
    tables = rd.tables(doc, "points")
    if not tables:
        raise rd.error("needs at least one [[points]] table", "points")
    points, names = [], []
    for i, t in enumerate(tables):
        pre = f"points[{i}]"
        rd.check_keys(t, _POINT_KEYS, pre)
        if "wind" not in t:
            raise rd.error("missing key (the hub-height wind speed, m/s)", f"{pre}.wind")
        wind = rd.number(t, "wind", pre)
        rd.positive(wind, f"{pre}.wind", "wind speed must be > 0 m/s")
        tsr = rd.number(t, "tsr", pre)
        rpm = rd.number(t, "rpm", pre)
        tsr_bounds = rd.pair(t, "tsr_bounds", pre)
        if tsr is not None and rpm is not None:
            raise rd.error("give tsr or rpm, not both", f"{pre}.rpm", rpm)
        if tsr is None and rpm is None and tsr_bounds is None:
            raise rd.error("an operating point needs tsr, rpm or tsr_bounds", f"{pre}.tsr")
        rd.positive(tsr, f"{pre}.tsr", "tip-speed ratio must be > 0")
        rd.positive(rpm, f"{pre}.rpm", "rotor speed must be > 0 rpm")
        rd.at_most(wind, f"{pre}.wind", limits.MAX_WIND, " m/s")
        rd.at_most(tsr, f"{pre}.tsr", limits.MAX_TSR)
        rd.at_most(rpm, f"{pre}.rpm", limits.MAX_RPM, " rpm")
        if tsr_bounds is not None:
            if tsr_bounds[0] <= 0:
                raise rd.error("tip-speed ratio bounds must be > 0", f"{pre}.tsr_bounds",
                               list(tsr_bounds))
            if tsr is not None and not tsr_bounds[0] <= tsr <= tsr_bounds[1]:
                raise rd.error("the starting tsr lies outside tsr_bounds", f"{pre}.tsr", tsr)
        pitch = rd.number(t, "pitch_deg", pre, 0.0)
        if abs(pitch) > 90.0:
            raise rd.error("pitch must lie within ±90 deg", f"{pre}.pitch_deg", pitch)
        pitch_bounds = rd.pair(t, "pitch_bounds", pre)
        if pitch_bounds is not None:
            if pitch_bounds[0] < -90.0 or pitch_bounds[1] > 90.0:
                raise rd.error("pitch bounds must lie within ±90 deg", f"{pre}.pitch_bounds",
                               list(pitch_bounds))
            if not pitch_bounds[0] <= pitch <= pitch_bounds[1]:
                raise rd.error("the starting pitch_deg lies outside pitch_bounds",
                               f"{pre}.pitch_deg", pitch)
        weight = rd.number(t, "weight", pre, 1.0)
        if weight < 0:
            raise rd.error("weight must be >= 0", f"{pre}.weight", weight)
        names.append(rd.string(t, "name", pre, f"point {i}"))
        try:
            points.append(OperatingSpec(wind=wind, tsr=tsr, rpm=rpm, pitch_deg=pitch,
                                        tsr_bounds=tsr_bounds, pitch_bounds=pitch_bounds,
                                        weight=weight))
        except InputError as exc:  # pragma: no cover - the checks above come first
            raise rd.error(exc.message, f"{pre}.{exc.field}", exc.value) from None
    return points, names


def _control_points(rd: _Reader, table: Mapping, key: str, default: int) -> int:
    where = f"design.{key}"
    if key not in table:
        return default
    value = table[key]
    if value == "per-station":
        return PER_STATION
    if isinstance(value, bool) or not isinstance(value, int):
        raise rd.error('must be a whole number (0 frozen, >= 4) or "per-station"', where, value)
    if value < 0 or value in (1, 2, 3):
        raise rd.error("control points must be 0 (frozen) or >= 4 (a cubic B-spline)", where,
                       value)
    return value


def _read_control(rd: _Reader, doc: Mapping) -> ControlInput:
    if "control" not in doc:
        raise rd.error("missing table [control] (from_turbine = true, or rated_power, rpm_min "
                       "and rpm_max)", "control")
    t = rd.table(doc, "control")
    rd.check_keys(t, _CONTROL_KEYS, "control")
    pre = "control"
    from_turbine = rd.boolean(t, "from_turbine", pre, False)
    values: dict[str, Any] = {}
    checks = {
        "rated_power": (lambda v: v > 0, "rated power must be > 0 W"),
        "efficiency": (lambda v: 0 < v <= 1, "efficiency must lie in (0, 1]"),
        "rpm_min": (lambda v: v >= 0, "rotor speed must be >= 0 rpm"),
        "rpm_max": (lambda v: v > 0, "rotor speed must be > 0 rpm"),
        "max_tip_speed": (lambda v: v > 0, "tip speed must be > 0 m/s"),
        "cut_in": (lambda v: v > 0, "cut-in must be > 0 m/s"),
        "cut_out": (lambda v: v > 0, "cut-out must be > 0 m/s"),
        "pitch_min_deg": (lambda v: abs(v) <= 90, "pitch must lie within ±90 deg"),
        "pitch_max_deg": (lambda v: abs(v) <= 90, "pitch must lie within ±90 deg"),
        "thrust_cap": (lambda v: v > 0, "thrust cap must be > 0 N"),
        "peak_shaving": (lambda v: 0 < v <= 1,
                         "peak_shaving is the cap as a fraction of the unconstrained peak "
                         "thrust, in (0, 1]"),
    }
    for key, (ok, msg) in checks.items():
        v = rd.number(t, key, pre)
        if v is not None:
            if not ok(v):
                raise rd.error(msg, f"{pre}.{key}", v)
            values[key] = v
    if "branch" in t:
        values["branch"] = rd.string(t, "branch", pre, choices=BRANCHES)
    if "a_max" in t:
        if t["a_max"] is False:
            values["a_max"] = None
        else:
            a_max = rd.number(t, "a_max", pre)
            if not 0.0 < a_max <= 1.0:
                raise rd.error("a_max must lie in (0, 1] (or false to switch it off)",
                               f"{pre}.a_max", a_max)
            values["a_max"] = a_max
    if not from_turbine:
        for key in ("rated_power", "rpm_min", "rpm_max"):
            if key not in values:
                raise rd.error("missing key (or from_turbine = true to take the turbine "
                               "file's control section)", f"{pre}.{key}")
    for lo, hi, strict in (("rpm_min", "rpm_max", False), ("cut_in", "cut_out", True),
                           ("pitch_min_deg", "pitch_max_deg", True)):
        if lo in values and hi in values:
            bad = values[lo] >= values[hi] if strict else values[lo] > values[hi]
            if bad:
                raise rd.error(f"{lo} = {values[lo]:g} must be {'below' if strict else 'at most'}"
                               f" {hi} = {values[hi]:g}", f"{pre}.{hi}", values[hi])
    if "thrust_cap" in values and "peak_shaving" in values:
        raise rd.error("give thrust_cap (N) or peak_shaving (a fraction of the unconstrained "
                       "peak thrust), not both", f"{pre}.peak_shaving", values["peak_shaving"])
    ctl = ControlInput(from_turbine=from_turbine, values=tuple(values.items()))
    if not from_turbine:
        ctl.spec(None, rd.source)  # every combination with the defaults, checked now
    return ctl


def _read_numbers(rd: _Reader, table: Mapping, key: str, prefix: str) -> tuple[float, ...]:
    where = rd.where(prefix, key)
    value = table[key]
    if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                          for v in value):
        raise rd.error("must be a list of numbers", where, value)
    out = np.array(value, float)
    if not np.all(np.isfinite(out)):
        raise rd.error("must be finite numbers", where, value)
    if out.size < 2:
        raise rd.error("needs at least two values", where, value)
    bad = np.flatnonzero(np.diff(out) <= 0)
    if bad.size:
        i = int(bad[0])
        raise rd.error(f"must be strictly increasing (entries {i} and {i + 1}: {out[i]:g}, "
                       f"{out[i + 1]:g})", where, value)
    return tuple(out.tolist())


def _read_range(rd: _Reader, table: Mapping, key: str, prefix: str) -> tuple[float, ...]:
    """``[start, stop, step]`` → the grid start..stop (both included)."""
    where = rd.where(prefix, key)
    value = table[key]
    if not isinstance(value, list) or len(value) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise rd.error("must be [start, stop, step]", where, value)
    start, stop, step = (float(v) for v in value)
    if not all(np.isfinite((start, stop, step))):
        raise rd.error("must be finite numbers", where, value)
    if not step > 0:
        raise rd.error("the step must be > 0", where, value)
    if not start < stop:
        raise rd.error("need start < stop", where, value)
    g = _grid(start, stop, step)
    if g is None:
        raise rd.error("stop - start is not a whole number of steps", where, value)
    return tuple(g.tolist())


def _read_wind(rd: _Reader, doc: Mapping, control: ControlInput) -> WindSpec:
    t = rd.table(doc, "wind")
    rd.check_keys(t, _WIND_KEYS, "wind")
    if "speeds" in t:
        other = [k for k in ("start", "stop", "step") if k in t]
        if other:
            raise rd.error("give speeds or start/stop/step, not both", f"wind.{other[0]}")
        speeds = _read_numbers(rd, t, "speeds", "wind")
        if speeds[0] <= 0:
            raise rd.error("wind speeds must be > 0 m/s", "wind.speeds", speeds[0])
        w = WindSpec(speeds=speeds)
    else:
        start = rd.number(t, "start", "wind")
        stop = rd.number(t, "stop", "wind")
        step = rd.number(t, "step", "wind", DEFAULT_WIND_STEP)
        rd.positive(start, "wind.start", "wind speed must be > 0 m/s")
        rd.positive(stop, "wind.stop", "wind speed must be > 0 m/s")
        rd.positive(step, "wind.step", "the step must be > 0 m/s")
        rd.at_most(stop, "wind.stop", limits.MAX_WIND, " m/s")
        if start is not None and stop is not None and not start < stop:
            raise rd.error(f"stop must be above start ({start:g} m/s)", "wind.stop", stop)
        w = WindSpec(start=start, stop=stop, step=step)
    if not control.from_turbine:
        spec = control.spec(None, rd.source)
        w.grid(spec.cut_in, spec.cut_out, rd.source)
    return w


def _read_energy(rd: _Reader, doc: Mapping) -> EnergySpec:
    from rotoropt.schedule import aep

    t = rd.table(doc, "energy")
    rd.check_keys(t, _ENERGY_KEYS, "energy")
    pre = "energy"
    dist = rd.string(t, "distribution", pre, None, DISTRIBUTIONS)
    iec = rd.string(t, "iec_class", pre)
    k = rd.number(t, "k", pre)
    A = rd.number(t, "A", pre)
    mean = rd.number(t, "mean", pre)
    for key, v in (("k", k), ("A", A), ("mean", mean)):
        rd.positive(v, f"{pre}.{key}", f"{key} must be > 0")
    availability = rd.number(t, "availability", pre, 1.0)
    if not 0.0 <= availability <= 1.0:
        raise rd.error("availability must lie in [0, 1]", f"{pre}.availability", availability)
    losses = rd.number(t, "losses", pre, 0.0)
    if not 0.0 <= losses < 1.0:
        raise rd.error("losses must lie in [0, 1)", f"{pre}.losses", losses)
    if dist is not None and iec is not None:
        raise rd.error("give distribution or iec_class, not both", f"{pre}.iec_class", iec)
    if dist == "weibull":
        if k is None:
            raise rd.error("a Weibull distribution needs the shape factor k", f"{pre}.k")
        if (A is None) == (mean is None):
            raise rd.error("a Weibull distribution needs the scale factor A or the mean wind "
                           "speed (one of them)", f"{pre}.mean" if A is not None else f"{pre}.A")
        kind = "weibull"
    elif dist == "rayleigh":
        for key, v in (("k", k), ("A", A)):
            if v is not None:
                raise rd.error("a Rayleigh distribution takes the mean only (it is the Weibull "
                               "with k = 2)", f"{pre}.{key}", v)
        if mean is None:
            raise rd.error("a Rayleigh distribution needs the mean wind speed", f"{pre}.mean")
        kind = "rayleigh"
    elif iec is not None:
        for key, v in (("k", k), ("A", A)):
            if v is not None:
                raise rd.error("an IEC class fixes the distribution (Rayleigh)", f"{pre}.{key}", v)
        try:
            aep.iec_class(iec, mean)
        except InputError as exc:
            key = "mean" if exc.field == "mean" else "iec_class"
            raise rd.error(exc.message, f"{pre}.{key}", exc.value) from None
        kind = "iec"
    else:
        given = [key for key, v in (("k", k), ("A", A), ("mean", mean)) if v is not None]
        if given:
            raise rd.error("name the distribution (weibull or rayleigh) these parameters "
                           "belong to", f"{pre}.distribution")
        kind = "turbine"
    e = EnergySpec(distribution=kind, k=k, A=A, mean=mean, iec_class=iec,
                   availability=availability, losses=losses)
    if kind != "turbine":
        try:
            e.build()
        except InputError as exc:
            raise rd.error(exc.message, f"{pre}.{exc.field or 'distribution'}",
                           exc.value) from None
    return e


def _read_surface(rd: _Reader, doc: Mapping) -> SurfaceSpec:
    t = rd.table(doc, "surface")
    rd.check_keys(t, _SURFACE_KEYS, "surface")
    d = SurfaceSpec()
    enabled = rd.boolean(t, "enabled", "surface", True)
    wind = rd.number(t, "wind", "surface", d.wind)
    rd.positive(wind, "surface.wind", "wind speed must be > 0 m/s")
    rd.at_most(wind, "surface.wind", limits.MAX_WIND, " m/s")
    grids = {}
    for list_key, range_key, default in (("tsr", "tsr_range", d.tsr),
                                         ("pitch_deg", "pitch_range", d.pitch_deg)):
        if list_key in t and range_key in t:
            raise rd.error(f"give {list_key} or {range_key}, not both", f"surface.{range_key}")
        if list_key in t:
            g, key = _read_numbers(rd, t, list_key, "surface"), list_key
        elif range_key in t:
            g, key = _read_range(rd, t, range_key, "surface"), range_key
        else:
            g, key = default, list_key
        where = f"surface.{key}"
        if list_key == "tsr" and g[0] <= 0:
            raise rd.error("tip-speed ratios must be > 0", where, g[0])
        if list_key == "tsr":
            rd.at_most(g[-1], where, limits.MAX_TSR)
        if list_key == "pitch_deg" and (g[0] < -90 or g[-1] > 90):
            raise rd.error("pitch must lie within ±90 deg", where, [g[0], g[-1]])
        # the ROSCO file keeps four significant digits of each grid value
        written = [float(f"{v:0.4}") for v in g]
        if np.any(np.diff(written) <= 0):
            raise rd.error("values that agree to four significant digits (the ROSCO file "
                           "keeps four)", where, list(g))
        grids[list_key] = tuple(g)
    return SurfaceSpec(enabled=enabled, wind=wind, tsr=grids["tsr"], pitch_deg=grids["pitch_deg"])


def _read_compile_switch(rd: _Reader, s: Mapping) -> None:
    """``[solver] compile = false``: CasADi's VM instead of compiled functions, for this process.

    A problem is run one per process (the CLI), so the switch is process-wide
    (:func:`rotoropt.compiled.set_enabled`).
    """
    if "compile" in s and not rd.boolean(s, "compile", "solver", True):
        from rotoropt import compiled

        compiled.set_enabled(False)


def _read_schedule_solver(rd: _Reader, doc: Mapping, kind: str) -> SolverSettings:
    s = rd.table(doc, "solver")
    keys = _SCHEDULE_SOLVER_KEYS if kind == "schedule" else _CODESIGN_SOLVER_KEYS
    for key in s:
        if key in ("a_max", "tie_break"):
            why = ("a_max is a control limit here: [control] a_max" if key == "a_max" else
                   "the schedule's tie-break is fixed (rotoropt.schedule.optimal.TIE_BREAK)")
            raise rd.error(f"not a [solver] key of a {kind} problem: {why}", f"solver.{key}")
    rd.check_keys(s, keys, "solver")
    _read_compile_switch(rd, s)
    # the schedule optimiser's defaults (rotoropt.schedule.optimal.ScheduleOptimizer) or the
    # design NLP's
    d = SolverSettings(max_iter=300, tol=1e-10) if kind == "schedule" else SolverSettings()
    max_iter = rd.integer(s, "max_iter", "solver", d.max_iter)
    if max_iter < 1:
        raise rd.error("max_iter must be >= 1", "solver.max_iter", max_iter)
    tol = rd.number(s, "tol", "solver", d.tol)
    rd.positive(tol, "solver.tol", "tol must be > 0")
    print_level = rd.integer(s, "print_level", "solver", d.print_level)
    if not 0 <= print_level <= 12:
        raise rd.error("print_level must lie in 0..12", "solver.print_level", print_level)
    return SolverSettings(max_iter=max_iter, tol=tol, print_level=print_level)


def _read_codesign_constraints(rd: _Reader, doc: Mapping,
                               design: DesignVariables) -> list[ConstraintSpec]:
    """[[constraints]] of a design+schedule problem: blade properties and loads at every
    wind speed."""
    for i, t in enumerate(rd.tables(doc, "constraints")):
        pre = f"constraints[{i}]"
        if "point" in t:
            raise rd.error("a design+schedule problem has no operating points: its load "
                           "constraints hold at every wind speed; remove 'point'",
                           f"{pre}.point", t["point"])
        kind = t.get("kind")
        if isinstance(kind, str) and kind in CONSTRAINT_KINDS and \
                kind not in CODESIGN_CONSTRAINT_KINDS:
            hint = {"thrust": "use [control] thrust_cap or peak_shaving",
                    "tip_speed": "use [control] max_tip_speed",
                    "power_max": "the rated power is [control] rated_power",
                    "pitch_monotonic": "the regulation branch is [control] branch"}.get(
                        kind, "the schedule sets it")
            raise rd.error(f"not a constraint of a design+schedule problem ({hint}); known: "
                           f"{', '.join(CODESIGN_CONSTRAINT_KINDS)}", f"{pre}.kind", kind)
        if "bound_fraction_of_unconstrained" in t:
            raise rd.error("bound_fraction_of_unconstrained is for design problems",
                           f"{pre}.bound_fraction_of_unconstrained")
        if "bound_fraction_of_reference" in t and kind in CODESIGN_CONSTRAINT_KINDS and \
                kind not in CODESIGN_REFERENCE_KINDS:
            raise rd.error(f"bound_fraction_of_reference is available for "
                           f"{', '.join(CODESIGN_REFERENCE_KINDS)}, not {kind}",
                           f"{pre}.bound_fraction_of_reference")
    return _read_constraints(rd, doc, 1, design, False)


def _read_design(rd: _Reader, doc: Mapping) -> DesignVariables:
    t = rd.table(doc, "design")
    rd.check_keys(t, _DESIGN_KEYS, "design")
    d = DesignVariables()
    chord_bounds = rd.pair(t, "chord_bounds", "design") or d.chord_bounds
    if chord_bounds[0] <= 0:
        raise rd.error("chord bounds must be > 0 m", "design.chord_bounds", list(chord_bounds))
    twist_bounds = rd.pair(t, "twist_bounds_deg", "design") or d.twist_bounds_deg
    if twist_bounds[0] < -90.0 or twist_bounds[1] > 90.0:
        raise rd.error("twist bounds must lie within ±90 deg", "design.twist_bounds_deg",
                       list(twist_bounds))
    return DesignVariables(
        chord_points=_control_points(rd, t, "chord_points", d.chord_points),
        twist_points=_control_points(rd, t, "twist_points", d.twist_points),
        chord_bounds=chord_bounds, twist_bounds_deg=twist_bounds,
        freeze_root_chord=rd.boolean(t, "freeze_root_chord", "design", d.freeze_root_chord),
        freeze_root_twist=rd.boolean(t, "freeze_root_twist", "design", d.freeze_root_twist),
    )


def _hub_height(rd: _Reader, t: Mapping) -> float | None:
    h = rd.number(t, "hub_height", "model")
    rd.positive(h, "model.hub_height", "hub height must be > 0 m")
    return h


def _read_model(rd: _Reader, doc: Mapping) -> ModelSpec:
    t = rd.table(doc, "model")
    rd.check_keys(t, _MODEL_KEYS, "model")
    d = ModelSpec()
    a_c = rd.number(t, "a_c", "model", d.a_c)
    if not 0.0 < a_c < 1.0:
        raise rd.error("a_c must lie in (0, 1)", "model.a_c", a_c)
    heavy = rd.boolean(t, "heavy_loading", "model", d.heavy_loading)
    if "a_c" in t and not heavy:
        raise rd.error("a_c has no effect with heavy_loading = false", "model.a_c", a_c)
    n_sec = rd.integer(t, "n_sectors", "model")
    if n_sec is not None and not 1 <= n_sec <= 360:
        raise rd.error("n_sectors must be a whole number in 1..360", "model.n_sectors", n_sec)
    yaw = rd.number(t, "yaw_deg", "model", 0.0)
    if abs(yaw) >= 90.0:
        raise rd.error("yaw must lie within ±90 deg", "model.yaw_deg", yaw)
    shear = rd.number(t, "shear_exponent", "model")
    if shear is not None and not -1.0 < shear < 1.0:
        raise rd.error("shear exponent must lie in (-1, 1)", "model.shear_exponent", shear)
    rho = rd.number(t, "rho", "model")
    rd.positive(rho, "model.rho", "air density must be > 0 kg/m^3")
    return ModelSpec(
        loss=rd.string(t, "loss", "model", d.loss, LOSSES),
        hub_loss=rd.boolean(t, "hub_loss", "model", d.hub_loss),
        momentum=rd.string(t, "momentum", "model", d.momentum, MOMENTUM),
        heavy_loading=heavy, a_c=a_c,
        drag_in_induction=rd.boolean(t, "drag_in_induction", "model", None),
        precone_closure=rd.string(t, "precone_closure", "model", None, PRECONE_CLOSURES),
        preset=rd.string(t, "preset", "model", d.preset, PRESETS),
        integration=rd.string(t, "integration", "model", None, INTEGRATIONS),
        hub_height=_hub_height(rd, t),
        wake_rotation=rd.boolean(t, "wake_rotation", "model", d.wake_rotation),
        cascade=rd.boolean(t, "cascade", "model", d.cascade),
        tilt=rd.boolean(t, "tilt", "model", d.tilt),
        shear=rd.boolean(t, "shear", "model", d.shear),
        precurve=rd.boolean(t, "precurve", "model", d.precurve),
        n_sectors=n_sec, yaw_deg=yaw, shear_exponent=shear, rho=rho,
    )


def _check_bound(rd: _Reader, kind: str, bound: float, where: str,
                 design: DesignVariables) -> None:
    unit = BOUND_UNITS.get(kind, "-")
    if kind in ("thrust", "root_flap_moment", "ct", "tip_speed", "max_chord", "min_chord",
                "chord_slope", "twist_slope", "solidity_max", "power_max") and not bound > 0:
        raise rd.error(f"a {kind} bound must be > 0 ({unit})", where, bound)
    if kind in ("power_min", "solidity_min") and not bound >= 0:
        raise rd.error(f"a {kind} bound must be >= 0 ({unit})", where, bound)
    if kind == "max_induction" and not 0.0 < bound < 1.0:
        raise rd.error("a max_induction bound must lie in (0, 1)", where, bound)
    if kind in ("solidity_max", "solidity_min") and bound > 1.0:
        raise rd.error("a solidity bound must be <= 1", where, bound)
    if kind == "stall_margin" and not -30.0 <= bound <= 30.0:
        raise rd.error("a stall margin must lie within ±30 deg", where, bound)
    lo, hi = design.chord_bounds
    if kind == "max_chord" and bound <= lo:
        raise rd.error(f"max_chord {bound:g} m is not above the lower chord bound {lo:g} m "
                       "(design.chord_bounds): no blade satisfies both", where, bound)
    if kind == "min_chord" and bound >= hi:
        raise rd.error(f"min_chord {bound:g} m is not below the upper chord bound {hi:g} m "
                       "(design.chord_bounds): no blade satisfies both", where, bound)


def _read_constraints(rd: _Reader, doc: Mapping, n_points: int, design: DesignVariables,
                      each_point: bool) -> list[ConstraintSpec]:
    out: list[ConstraintSpec] = []
    names: dict[str, str] = {}
    for i, t in enumerate(rd.tables(doc, "constraints")):
        pre = f"constraints[{i}]"
        rd.check_keys(t, _CONSTRAINT_KEYS, pre)
        if "kind" not in t:
            raise rd.error("missing key", f"{pre}.kind")
        kind = rd.string(t, "kind", pre, choices=CONSTRAINT_KINDS)
        point = rd.integer(t, "point", pre)
        if point is not None:
            if kind not in POINT_KINDS:
                raise rd.error(f"a {kind} constraint is a blade property and applies to no "
                               "operating point: remove 'point'", f"{pre}.point", point)
            if not 0 <= point < n_points:
                raise rd.error(f"names operating point {point}, but the problem has "
                               f"{n_points} (points[0]..points[{n_points - 1}])",
                               f"{pre}.point", point)
        given = [k for k in ("bound", "bound_fraction_of_reference",
                             "bound_fraction_of_unconstrained") if k in t]
        if kind == "pitch_monotonic" and each_point:
            raise rd.error("pitch_monotonic links several operating points; with "
                           "objective.each_point every design has one", f"{pre}.kind", kind)
        if kind in UNBOUNDED_KINDS:
            if given:
                raise rd.error(f"{kind} takes no bound", f"{pre}.{given[0]}")
        elif not given:
            raise rd.error("missing key: give bound, bound_fraction_of_reference or "
                           "bound_fraction_of_unconstrained", f"{pre}.bound")
        elif len(given) > 1:
            raise rd.error(f"give one of bound, bound_fraction_of_reference, "
                           f"bound_fraction_of_unconstrained (got {', '.join(given)})",
                           f"{pre}.{given[1]}")
        bound = fraction = None
        bound_from = "value"
        if given:
            key = given[0]
            where = f"{pre}.{key}"
            value = rd.number(t, key, pre)
            if key == "bound":
                _check_bound(rd, kind, value, where, design)
                bound = value
            else:
                bound_from = "reference" if key.endswith("reference") else "unconstrained"
                allowed = REFERENCE_KINDS if bound_from == "reference" else UNCONSTRAINED_KINDS
                if kind not in allowed:
                    raise rd.error(f"{key} is available for {', '.join(allowed)}, not {kind}",
                                   where, value)
                if not value > 0:
                    raise rd.error("the fraction must be > 0", where, value)
                fraction = value
                if kind in POINT_KINDS and point is None and n_points > 1 and not each_point:
                    raise rd.error(f"{key} of a load needs the operating point it is taken "
                                   "at: add 'point'", f"{pre}.point")
        default = kind.replace("_", " ")
        if point is not None and n_points > 1:
            default += f" (point {point})"
        name = rd.string(t, "name", pre, default)
        if not name.strip():
            raise rd.error("must not be empty", f"{pre}.name", name)
        if name in names:
            raise rd.error(f"two constraints are named '{name}' ({names[name]} and {pre}); "
                           "give each a distinct name", f"{pre}.name", name)
        names[name] = pre
        out.append(ConstraintSpec(kind=kind, name=name, bound=bound, bound_from=bound_from,
                                  fraction=fraction, point=point, key=pre))
    return out


def _resolve_turbine(rd: _Reader, spec: str, folder: Path) -> str | None:
    """A path for a file spec (relative to the problem file); None for a bundled name."""
    from rotoropt.formats.turbine import resolve_turbine

    looks_like_file = (Path(spec).suffix.lower() in (".yaml", ".yml", ".toml")
                       or "/" in spec or os.sep in spec)
    if looks_like_file:
        p = Path(spec)
        if not p.is_absolute():
            p = folder / p
        if not p.is_file():
            raise rd.error("turbine file not found (a path is relative to the problem file)",
                           "turbine", spec)
        return os.fspath(p)
    try:
        resolve_turbine(spec)
    except InputError as exc:
        raise rd.error(exc.message, "turbine", spec) from None
    return None


def problem_from_dict(doc: Mapping, *, source: str = "<problem>", folder: str | os.PathLike = ".",
                      default_name: str = "problem") -> Problem:
    """Check a parsed problem table (as :func:`load_problem` does for a file)."""
    rd = _Reader(source)
    if not isinstance(doc, Mapping):
        raise rd.error("a problem must be a table", "", doc)
    kind = rd.string(doc, "kind", "", "design", KINDS)
    known = KIND_KEYS[kind]
    for key in doc:
        if key not in known:
            others = [k for k in KINDS if key in KIND_KEYS[k]]
            if others:
                raise rd.error(f"[{key}] is not part of a kind = \"{kind}\" problem (it belongs "
                               f"to kind = {' or '.join(repr(k) for k in others)})", key)
    rd.check_keys(doc, known, "")
    if kind != "design":
        return _schedule_problem(rd, doc, kind, folder, default_name)
    name, description, turbine, n_stations, model, polars = _read_common(rd, doc, default_name)
    points, point_names = _read_points(rd, doc)
    design = _read_design(rd, doc)

    obj = rd.table(doc, "objective")
    if "objective" not in doc:
        raise rd.error(f"missing table [objective] (kind = {' | '.join(OBJECTIVES)})",
                       "objective")
    rd.check_keys(obj, _OBJECTIVE_KEYS, "objective")
    if "kind" not in obj:
        raise rd.error("missing key", "objective.kind")
    kind = rd.string(obj, "kind", "objective", choices=OBJECTIVES)
    each_point = rd.boolean(obj, "each_point", "objective", False)
    if not each_point and sum(p.weight for p in points) <= 0:
        raise rd.error("the operating-point weights sum to zero", "points[0].weight", 0.0)

    constraints = _read_constraints(rd, doc, len(points), design, each_point)
    if kind in ("min_thrust", "min_root_flap_moment"):
        designs = [[k] for k in range(len(points))] if each_point else [list(range(len(points)))]
        for pts in designs:
            has = any(c.kind == "power_min" and (c.point is None or c.point in pts)
                      for c in constraints)
            if not has:
                where = "" if len(designs) == 1 else f" (operating point {pts[0]})"
                raise rd.error(f"{kind} needs a power_min constraint{where}: without a required "
                               "power the least thrust is no power at all", "objective.kind",
                               kind)
    s = rd.table(doc, "solver")
    rd.check_keys(s, _SOLVER_KEYS, "solver")
    _read_compile_switch(rd, s)
    d = SolverSettings()
    max_iter = rd.integer(s, "max_iter", "solver", d.max_iter)
    if max_iter < 1:
        raise rd.error("max_iter must be >= 1", "solver.max_iter", max_iter)
    tol = rd.number(s, "tol", "solver", d.tol)
    rd.positive(tol, "solver.tol", "tol must be > 0")
    print_level = rd.integer(s, "print_level", "solver", d.print_level)
    if not 0 <= print_level <= 12:
        raise rd.error("print_level must lie in 0..12", "solver.print_level", print_level)
    tie_break = rd.number(s, "tie_break", "solver", d.tie_break)
    if tie_break < 0:
        raise rd.error("tie_break must be >= 0", "solver.tie_break", tie_break)
    a_max: float | None = d.a_max
    if "a_max" in s:
        if s["a_max"] is False:
            a_max = None
        else:
            a_max = rd.number(s, "a_max", "solver")
            if not 0.0 < a_max <= 1.0:
                raise rd.error("a_max must lie in (0, 1] (or false to switch it off)",
                               "solver.a_max", a_max)
    out = rd.table(doc, "output")
    rd.check_keys(out, _OUTPUT_KEYS, "output")
    figures = rd.boolean(out, "figures", "output", True)

    turbine_path = _resolve_turbine(rd, turbine, Path(folder))
    return Problem(
        name=name, source=source, turbine=turbine, points=tuple(points), objective=kind,
        design=design, constraints=tuple(constraints),
        solver=SolverSettings(max_iter=max_iter, tol=tol, print_level=print_level, a_max=a_max,
                              tie_break=tie_break),
        model=model, polars=tuple(polars.items()), each_point=each_point, figures=figures,
        description=description, n_stations=n_stations, turbine_path=turbine_path,
        point_names=tuple(point_names),
    )


def _read_common(rd: _Reader, doc: Mapping, default_name: str):
    """The keys every kind of problem has: name, description, turbine, n_stations, [model],
    [polars] (checked now, applied when the rotor is built)."""
    name = rd.string(doc, "name", "", default_name)
    if not _NAME.fullmatch(name):
        raise rd.error("a problem name may hold letters, digits, '_', '-' and '.' only (it "
                       "names the results folder)", "name", name)
    description = rd.string(doc, "description", "", "")
    if "turbine" not in doc:
        raise rd.error("missing key (a bundled turbine name or a turbine file)", "turbine")
    turbine = rd.string(doc, "turbine", "")
    n_stations = rd.integer(doc, "n_stations", "")
    if n_stations is not None and not 3 <= n_stations <= limits.MAX_STATIONS:
        raise rd.error(f"n_stations must lie in 3..{limits.MAX_STATIONS}", "n_stations",
                       n_stations)
    model = _read_model(rd, doc)
    polars = rd.table(doc, "polars")
    if polars:
        polar_options_from_table(polars, source=rd.source, prefix="polars")
    return name, description, turbine, n_stations, model, polars


def _schedule_problem(rd: _Reader, doc: Mapping, kind: str, folder, default_name: str) -> Problem:
    """The checked schedule or design+schedule problem."""
    name, description, turbine, n_stations, model, polars = _read_common(rd, doc, default_name)
    control = _read_control(rd, doc)
    wind = _read_wind(rd, doc, control)
    energy = _read_energy(rd, doc)
    surface = _read_surface(rd, doc)
    solver = _read_schedule_solver(rd, doc, kind)
    given = control.given()
    mode = "joint"
    constraints: list[ConstraintSpec] = []
    if kind == "schedule":
        sched = rd.table(doc, "schedule")
        rd.check_keys(sched, _SCHEDULE_KEYS, "schedule")
        mode = rd.string(sched, "mode", "schedule", "continuation", SCHEDULE_MODES)
        design = DesignVariables(chord_points=0, twist_points=0)
    else:
        design = _read_design(rd, doc)
        table = rd.table(doc, "design")
        if "freeze_root_twist" not in table:
            design = replace(design, freeze_root_twist=True)
        elif not design.freeze_root_twist and design.twist_points:
            raise rd.error("pitch and twist share a gauge (a constant added to the twist and "
                           "taken from every pitch leaves the rotor unchanged): with the twist "
                           "free the root twist must be held", "design.freeze_root_twist", False)
        if not (design.chord_points or design.twist_points):
            raise rd.error("a design+schedule problem needs chord or twist control points "
                           "(for the schedule alone: kind = \"schedule\", mode = \"joint\")",
                           "design.chord_points", 0)
        constraints = _read_codesign_constraints(rd, doc, design)
    if mode == "joint" and given.get("branch") == "stall":
        raise rd.error("the joint NLP keeps the feather branch only (rotoropt.schedule.codesign); use "
                       "[schedule] mode = \"continuation\" for the stall branch",
                       "control.branch", "stall")
    if mode == "joint" and wind.speeds is not None and len(wind.speeds) < 2:  # pragma: no cover
        raise rd.error("the joint NLP needs at least two wind speeds", "wind.speeds")
    out = rd.table(doc, "output")
    rd.check_keys(out, _OUTPUT_KEYS, "output")
    figures = rd.boolean(out, "figures", "output", True)
    turbine_path = _resolve_turbine(rd, turbine, Path(folder))
    return Problem(
        name=name, source=rd.source, turbine=turbine, points=(), objective="max_energy",
        design=design, constraints=tuple(constraints), solver=solver, model=model,
        polars=tuple(polars.items()), figures=figures, description=description,
        n_stations=n_stations, turbine_path=turbine_path, kind=kind, control=control,
        wind=wind, energy=energy, schedule_mode=mode, surface=surface,
    )


def load_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and check a problem file (format in the module docstring).

    Raises
    ------
    InputError
        Naming the file and the key, for an unreadable file, invalid TOML, an
        unknown key, a wrong type or unit, or an impossible combination.
    """
    p = Path(path)
    src = os.fspath(path)
    doc = read_toml(p, src, what="problem file")
    return problem_from_dict(doc, source=src, folder=p.resolve().parent, default_name=p.stem)
