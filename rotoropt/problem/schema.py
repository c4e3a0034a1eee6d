"""The schema of a problem file: every table and key, its type, range, default, unit and
meaning, in one place.

The models here check a parsed TOML document (:func:`rotoropt.files.schema.validate`);
:mod:`rotoropt.problem.reader` adds the checks that need several tables at once and
builds the records of :mod:`rotoropt.problem.records`; :mod:`rotoropt.problem.docs`
writes ``docs/reference/problem-file.md`` from these declarations.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import model_validator

from rotoropt.analysis import limits
from rotoropt.files.schema import Bool, Int, Invalid, Num, Str, Table, checked, key
from rotoropt.nlp.records import CONSTRAINT_KINDS, OBJECTIVES
from rotoropt.problem.records import (
    BRANCHES,
    DEFAULT_PITCH_RANGE,
    DEFAULT_SURFACE_WIND,
    DEFAULT_TSR_RANGE,
    DEFAULT_WIND_STEP,
    DISTRIBUTIONS,
    INTEGRATIONS,
    LOSSES,
    MOMENTUM,
    PER_STATION,
    PRECONE_CLOSURES,
    PRESETS,
    SCHEDULE_MODES,
    even_grid,
)

__all__ = [
    "CodesignProblemFile",
    "ConstraintTable",
    "ControlTable",
    "DesignProblemFile",
    "DesignTable",
    "EnergyTable",
    "ModelTable",
    "ObjectiveTable",
    "OutputTable",
    "PointTable",
    "ProblemFile",
    "ScheduleProblemFile",
    "ScheduleTable",
    "SolverTable",
    "SurfaceTable",
    "WindTable",
    "problem_model",
]

NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


# --------------------------------------------------------------------------- value shapes


def _numbers(value: Any) -> list[float]:
    if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                          for v in value):
        raise Invalid("must be a list of numbers")
    out = [float(v) for v in value]
    if not all(abs(v) < float("inf") for v in out):
        raise Invalid("must be finite numbers")
    return out


def _pair(value: Any) -> tuple[float, float]:
    """[lo, hi] with lo < hi."""
    if not isinstance(value, list) or len(value) != 2:
        raise Invalid("must be two numbers [low, high]")
    try:
        lo, hi = _numbers(value)
    except Invalid as exc:
        raise Invalid("must be two numbers [low, high]" if "list" in exc.message
                      else exc.message) from None
    if lo >= hi:
        raise Invalid("bounds are reversed: need [low, high] with low < high")
    return lo, hi


def _increasing(value: Any) -> tuple[float, ...]:
    out = _numbers(value)
    if len(out) < 2:
        raise Invalid("needs at least two values")
    for i in range(len(out) - 1):
        if out[i + 1] <= out[i]:
            raise Invalid(f"must be strictly increasing (entries {i} and {i + 1}: {out[i]:g}, "
                          f"{out[i + 1]:g})")
    return tuple(out)


def _range(value: Any) -> tuple[float, ...]:
    """``[start, stop, step]`` → the grid start..stop (both included)."""
    if not isinstance(value, list) or len(value) != 3:
        raise Invalid("must be [start, stop, step]")
    try:
        start, stop, step = _numbers(value)
    except Invalid as exc:
        raise Invalid("must be [start, stop, step]" if "list" in exc.message
                      else exc.message) from None
    if not step > 0:
        raise Invalid("the step must be > 0")
    if not start < stop:
        raise Invalid("need start < stop")
    g = even_grid(start, stop, step)
    if g is None:
        raise Invalid("stop - start is not a whole number of steps")
    return tuple(g.tolist())


def _control_points(value: Any) -> int:
    if value == "per-station":
        return PER_STATION
    if isinstance(value, bool) or not isinstance(value, int):
        raise Invalid('must be a whole number (0 frozen, >= 4) or "per-station"')
    if value < 0 or value in (1, 2, 3):
        raise Invalid("control points must be 0 (frozen) or >= 4 (a cubic B-spline)")
    return value


def _a_max(value: Any) -> float | None:
    if value is False:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not abs(value) < float("inf"):
        raise Invalid("must be a number in (0, 1] or false")
    if not 0.0 < value <= 1.0:
        raise Invalid("a_max must lie in (0, 1] (or false to switch it off)")
    return float(value)


def _name(value: Any) -> str:
    if not isinstance(value, str):
        raise Invalid("must be a string")
    if not NAME.fullmatch(value):
        raise Invalid("a problem name may hold letters, digits, '_', '-' and '.' only (it "
                      "names the results folder)")
    return value


Pair = Annotated[Any, checked(_pair)]
Increasing = Annotated[Any, checked(_increasing)]
Range = Annotated[Any, checked(_range)]
ControlPoints = Annotated[Any, checked(_control_points)]
AMax = Annotated[Any, checked(_a_max)]
Name = Annotated[Any, checked(_name)]


# --------------------------------------------------------------------------- tables


class ModelTable(Table):
    """``[model]``: the BEMT closure and what of the turbine the analysis includes."""

    preset: Literal[PRESETS] = key(
        "ccblade", "Model preset: `ccblade` (CCBlade/WISDEM/AeroDyn conventions) or `seed` (the "
        "seed's reading); sets the defaults of drag_in_induction, precone_closure and "
        "integration", example="seed")
    loss: Literal[LOSSES] = key("prandtl", "Tip-loss model", example="xu")
    hub_loss: Bool = key(True, "Hub loss of the same model as the tip loss", example=False)
    momentum: Literal[MOMENTUM] = key(
        "wilson-walker", "Momentum balance: Wilson-Walker (linear heavy-loading branch) or "
        "classical (Glauert/Buhl)", example="classical")
    heavy_loading: Bool = key(True, "Heavy-loading correction above a_c (false: pure momentum)",
                              example=False)
    a_c: Num = key(0.4, "Onset of the heavy-loading correction (axial induction)", unit="-",
                   example=0.3, gt=0.0, lt=1.0)
    drag_in_induction: Bool | None = key(
        None, "Include drag in the induction equations", default_text="the preset's "
        "(ccblade: true, seed: false)", example=False)
    precone_closure: Literal[PRECONE_CLOSURES] | None = key(
        None, "How precone enters the closure", default_text="the preset's", example="seed")
    integration: Literal[INTEGRATIONS] | None = key(
        None, "Spanwise integration rule of the loads", default_text="the preset's "
        "(trapezoid)", example="simpson")
    wake_rotation: Bool = key(True, "Tangential induction a' (false: a' = 0)", example=False)
    cascade: Bool = key(False, "Cascade (solidity) correction of the polars", example=True)
    tilt: Bool = key(True, "Shaft tilt of the turbine file", example=False)
    shear: Bool = key(True, "Wind shear (power law with the shear exponent)", example=False)
    precurve: Bool = key(True, "Prebend and presweep of the blade", example=False)
    n_sectors: Int | None = key(
        None, "Azimuth sectors averaged per revolution", default_text="1 when axisymmetric, "
        "4 otherwise", example=4, ge=1, le=limits.MAX_SECTORS)
    yaw_deg: Num = key(0.0, "Yaw misalignment", unit="deg", example=5.0, gt=-90.0, lt=90.0)
    shear_exponent: Num | None = key(
        None, "Power-law shear exponent (overrides the turbine file's)",
        default_text="the turbine file's", example=0.14, gt=-1.0, lt=1.0)
    rho: Num | None = key(None, "Air density (overrides the turbine file's)", unit="kg/m^3",
                          default_text="the turbine file's", example=1.225, gt=0.0)
    hub_height: Num | None = key(None, "Hub height for the shear profile (overrides the "
                                 "turbine file's)", unit="m", default_text="the turbine file's",
                                 example=150.0, gt=0.0)

    @model_validator(mode="after")
    def _a_c_needs_heavy_loading(self):
        if "a_c" in self.model_fields_set and not self.heavy_loading:
            raise Invalid("a_c has no effect with heavy_loading = false", "a_c", self.a_c)
        return self


class PointTable(Table):
    """``[[points]]``: one operating point of a design problem."""

    wind: Num = key(..., "Hub-height wind speed", unit="m/s", example=10.0, gt=0.0,
                    le=limits.MAX_WIND, missing="the hub-height wind speed, m/s")
    tsr: Num | None = key(None, "Tip-speed ratio (give tsr, rpm or tsr_bounds)", unit="-",
                          example=9.0, gt=0.0, le=limits.MAX_TSR)
    rpm: Num | None = key(None, "Rotor speed (instead of tsr)", unit="rpm", example=7.5,
                          gt=0.0, le=limits.MAX_RPM)
    tsr_bounds: Pair | None = key(None, "Frees the tip-speed ratio within [low, high]; tsr is "
                                  "then the start", kind="[number, number]", unit="-",
                                  example=[7.0, 11.0])
    pitch_deg: Num = key(0.0, "Blade pitch (the start when pitch_bounds is given)", unit="deg",
                         example=0.0, ge=-90.0, le=90.0)
    pitch_bounds: Pair | None = key(None, "Frees the pitch within [low, high]",
                                    kind="[number, number]", unit="deg", example=[-5.0, 5.0])
    weight: Num = key(1.0, "Weight in a multi-point objective (hours for max_energy)", unit="-",
                      example=2.0, ge=0.0)
    name: Str | None = key(None, "Label in tables and reports", default_text='"point k"',
                           example="design point")

    @model_validator(mode="after")
    def _speed_and_bounds(self):
        if self.tsr is not None and self.rpm is not None:
            raise Invalid("give tsr or rpm, not both", "rpm", self.rpm)
        if self.tsr is None and self.rpm is None and self.tsr_bounds is None:
            raise Invalid("an operating point needs tsr, rpm or tsr_bounds", "tsr")
        b = self.tsr_bounds
        if b is not None:
            if b[0] <= 0:
                raise Invalid("tip-speed ratio bounds must be > 0", "tsr_bounds", list(b))
            if self.tsr is not None and not b[0] <= self.tsr <= b[1]:
                raise Invalid("the starting tsr lies outside tsr_bounds", "tsr", self.tsr)
        b = self.pitch_bounds
        if b is not None:
            if b[0] < -90.0 or b[1] > 90.0:
                raise Invalid("pitch bounds must lie within ±90 deg", "pitch_bounds", list(b))
            if not b[0] <= self.pitch_deg <= b[1]:
                raise Invalid("the starting pitch_deg lies outside pitch_bounds", "pitch_deg",
                              self.pitch_deg)
        return self


class DesignTable(Table):
    """``[design]``: the free chord and twist (cubic B-splines over the span)."""

    chord_points: ControlPoints = key(
        8, "Chord control points: 0 frozen, >= 4, or \"per-station\"",
        kind='integer or "per-station"', example=6)
    twist_points: ControlPoints = key(
        8, "Twist control points: 0 frozen, >= 4, or \"per-station\"",
        kind='integer or "per-station"', example="per-station")
    chord_bounds: Pair = key((0.05, 20.0), "Chord bounds [low, high], low > 0",
                             kind="[number, number]", unit="m", example=[0.3, 10.0])
    twist_bounds_deg: Pair = key((-20.0, 45.0), "Twist bounds [low, high] within ±90 deg",
                                 kind="[number, number]", unit="deg", example=[-10.0, 30.0])
    freeze_root_chord: Bool = key(True, "Hold the root chord at the turbine's", example=False)
    freeze_root_twist: Bool = key(False, "Hold the root twist at the turbine's",
                                  default_text="`false` (design+schedule: `true`)",
                                  example=True)

    @model_validator(mode="after")
    def _bounds(self):
        if self.chord_bounds[0] <= 0:
            raise Invalid("chord bounds must be > 0 m", "chord_bounds", list(self.chord_bounds))
        lo, hi = self.twist_bounds_deg
        if lo < -90.0 or hi > 90.0:
            raise Invalid("twist bounds must lie within ±90 deg", "twist_bounds_deg", [lo, hi])
        return self


class ObjectiveTable(Table):
    """``[objective]``: what a design problem optimises."""

    kind: Literal[OBJECTIVES] = key(
        ..., "The objective (max_energy: weights of the points in hours; min_thrust and "
        "min_root_flap_moment need a power_min constraint)", example="max_cp")
    each_point: Bool = key(False, "One design per operating point (a sweep) instead of one "
                           "blade for the weighted sum over the points", example=True)


class ConstraintTable(Table):
    """``[[constraints]]``: one constraint (bound units: see the kinds below)."""

    kind: Literal[CONSTRAINT_KINDS] = key(..., "The constrained quantity", example="thrust")
    bound: Num | None = key(None, "The bound, in the kind's unit (one of bound, "
                            "bound_fraction_of_reference, bound_fraction_of_unconstrained)",
                            unit="kind's", example=2.0e6)
    bound_fraction_of_reference: Num | None = key(
        None, "The bound as this fraction of the reference blade's value at the point",
        unit="-", example=0.9)
    bound_fraction_of_unconstrained: Num | None = key(
        None, "The bound as this fraction of the value of the design solved without this "
        "constraint (two solves; thrust, ct, root_flap_moment)", unit="-", example=0.9)
    point: Int | None = key(None, "The operating point a load constraint applies to (index "
                            "into [[points]])", default_text="every point", example=0)
    name: Str | None = key(None, "Label in reports", default_text="the kind with spaces "
                           "(+ the point)", example="thrust cap")


class SolverTable(Table):
    """``[solver]`` of a design problem: IPOPT settings and the induction safeguard."""

    max_iter: Int = key(500, "IPOPT iteration limit", example=1000, ge=1)
    tol: Num = key(1e-9, "IPOPT tolerance", example=1e-8, gt=0.0)
    a_max: AMax = key(0.5, "Axial induction bound a <= a_max at every station (the "
                      "constraint \"induction safeguard\"); false switches it off",
                      kind="number or false", unit="-", example=0.45)
    print_level: Int = key(0, "IPOPT print level", example=5, ge=0, le=12)
    tie_break: Num = key(0.0, "Small penalty that picks one of equal optima (see "
                         "rotoropt.nlp.spec.SolverSettings)", example=1e-6, ge=0.0)
    compile: Bool = key(True, "Compile the CasADi functions (false: CasADi's virtual "
                        "machine, for this process)", example=False)


class ScheduleSolverTable(Table):
    """``[solver]`` of a schedule problem."""

    max_iter: Int = key(300, "IPOPT iteration limit per NLP", example=500, ge=1)
    tol: Num = key(1e-10, "IPOPT tolerance", example=1e-9, gt=0.0)
    compile: Bool = key(True, "Compile the CasADi functions", example=False)


class CodesignSolverTable(Table):
    """``[solver]`` of a design+schedule problem."""

    max_iter: Int = key(500, "IPOPT iteration limit", example=1000, ge=1)
    tol: Num = key(1e-9, "IPOPT tolerance", example=1e-8, gt=0.0)
    print_level: Int = key(0, "IPOPT print level", example=5, ge=0, le=12)
    compile: Bool = key(True, "Compile the CasADi functions", example=False)


class OutputTable(Table):
    """``[output]``."""

    figures: Bool = key(True, "Write the figures (matplotlib) with the tables", example=False)


class ControlTable(Table):
    """``[control]``: what the controller of a schedule may do. With ``from_turbine`` the
    turbine file's windIO control section gives the values these keys do not."""

    from_turbine: Bool = key(
        False, "Take rated power, rotor-speed limits (min_rotor_speed, rated_rotor_speed), "
        "fine pitch, max_pitch_limit and tip-speed limit of the windIO control section, "
        "cut-in/out of the assembly and the drivetrain efficiency; keys given here win",
        example=True)
    rated_power: Num | None = key(
        None, "Rated power (electrical when efficiency < 1)", unit="W",
        default_text="required without from_turbine", example=15.0e6, gt=0.0)
    efficiency: Num | None = key(
        None, "Drivetrain efficiency: P_aero x efficiency <= rated_power", unit="-",
        default_text="`1.0`, or gearbox x generator efficiency of the turbine file",
        example=0.96, gt=0.0, le=1.0)
    rpm_min: Num | None = key(None, "Minimum rotor speed", unit="rpm",
                              default_text="required without from_turbine", example=5.0, ge=0.0)
    rpm_max: Num | None = key(None, "Maximum (rated) rotor speed", unit="rpm",
                              default_text="required without from_turbine", example=7.56,
                              gt=0.0)
    max_tip_speed: Num | None = key(None, "Tip-speed limit", unit="m/s",
                                    default_text="none, or the turbine file's", example=95.0,
                                    gt=0.0)
    cut_in: Num | None = key(None, "Cut-in wind speed", unit="m/s",
                             default_text="`3.0`, or the turbine file's", example=3.0, gt=0.0)
    cut_out: Num | None = key(None, "Cut-out wind speed", unit="m/s",
                              default_text="`25.0`, or the turbine file's", example=25.0,
                              gt=0.0)
    pitch_min_deg: Num | None = key(None, "Lowest pitch (the fine pitch of the feather "
                                    "branch)", unit="deg",
                                    default_text="`-5.0`, or the fine pitch", example=0.0,
                                    ge=-90.0, le=90.0)
    pitch_max_deg: Num | None = key(None, "Highest pitch", unit="deg",
                                    default_text="`45.0`, or max_pitch_limit", example=45.0,
                                    ge=-90.0, le=90.0)
    branch: Literal[BRANCHES] | None = key(
        None, "Regulation above rated: feather, or stall (continuation mode only)",
        default_text='`"feather"`', example="stall")
    thrust_cap: Num | None = key(None, "Thrust limit at every wind speed", unit="N",
                                 example=1.6e6, gt=0.0)
    peak_shaving: Num | None = key(
        None, "Thrust cap as this fraction of the unconstrained schedule's peak thrust "
        "(design+schedule: the reference blade's)", unit="-", example=0.8, gt=0.0, le=1.0)
    a_max: AMax = key(0.5, "Axial induction bound at every station; false: none",
                      kind="number or false", unit="-", example=False)

    def values(self) -> dict[str, Any]:
        """The keys the file gave (a_max = false as None), from_turbine aside."""
        return {k: getattr(self, k) for k in type(self).model_fields
                if k in self.model_fields_set and k != "from_turbine"}

    @model_validator(mode="after")
    def _combinations(self):
        v = self.values()
        if not self.from_turbine:
            for k in ("rated_power", "rpm_min", "rpm_max"):
                if k not in v:
                    raise Invalid("missing key (or from_turbine = true to take the turbine "
                                  "file's control section)", k)
        for lo, hi, strict in (("rpm_min", "rpm_max", False), ("cut_in", "cut_out", True),
                               ("pitch_min_deg", "pitch_max_deg", True)):
            if lo in v and hi in v:
                if (v[lo] >= v[hi]) if strict else (v[lo] > v[hi]):
                    raise Invalid(f"{lo} = {v[lo]:g} must be "
                                  f"{'below' if strict else 'at most'} {hi} = {v[hi]:g}", hi,
                                  v[hi])
        if "thrust_cap" in v and "peak_shaving" in v:
            raise Invalid("give thrust_cap (N) or peak_shaving (a fraction of the "
                          "unconstrained peak thrust), not both", "peak_shaving",
                          v["peak_shaving"])
        return self


class WindTable(Table):
    """``[wind]``: the wind speeds of the schedule: start..stop by step, or a list."""

    start: Num | None = key(None, "First wind speed", unit="m/s", default_text="the cut-in",
                            example=3.0, gt=0.0)
    stop: Num | None = key(None, "Last wind speed (stop - start a whole number of steps)",
                           unit="m/s", default_text="the cut-out", example=25.0, gt=0.0,
                           le=limits.MAX_WIND)
    step: Num = key(DEFAULT_WIND_STEP, "Wind-speed step", unit="m/s", example=1.0, gt=0.0)
    speeds: Increasing | None = key(None, "The wind speeds, strictly increasing (instead of "
                                    "start/stop/step)", kind="array of numbers", unit="m/s",
                                    example=[4.0, 6.0, 8.0, 10.0])

    @model_validator(mode="after")
    def _one_way(self):
        if self.speeds is not None:
            other = [k for k in ("start", "stop", "step") if k in self.model_fields_set]
            if other:
                raise Invalid("give speeds or start/stop/step, not both", other[0])
            if self.speeds[0] <= 0:
                raise Invalid("wind speeds must be > 0 m/s", "speeds", self.speeds[0])
        elif self.start is not None and self.stop is not None and not self.start < self.stop:
            raise Invalid(f"stop must be above start ({self.start:g} m/s)", "stop", self.stop)
        return self


class EnergyTable(Table):
    """``[energy]``: the wind-speed distribution of the AEP and its loss factors."""

    distribution: Literal[DISTRIBUTIONS] | None = key(
        None, "weibull (k, and A or mean) or rayleigh (mean)",
        default_text="the IEC class of the turbine file", example="weibull")
    k: Num | None = key(None, "Weibull shape factor", unit="-", example=2.0, gt=0.0)
    A: Num | None = key(None, "Weibull scale factor", unit="m/s", example=10.0, gt=0.0)
    mean: Num | None = key(None, "Mean wind speed at hub height", unit="m/s", example=9.0,
                           gt=0.0)
    iec_class: Str | None = key(None, "IEC 61400-1 class (Rayleigh, mean 0.2 V_ref): I, II, "
                                "III, IV, or S with mean (instead of distribution)",
                                example="I")
    availability: Num = key(1.0, "Availability factor", unit="-", example=0.97, ge=0.0, le=1.0)
    losses: Num = key(0.0, "Loss factor", unit="-", example=0.05, ge=0.0, lt=1.0)

    def kind(self) -> str:
        if self.distribution is not None:
            return self.distribution
        return "iec" if self.iec_class is not None else "turbine"

    @model_validator(mode="after")
    def _parameters(self):
        from rotoropt.errors import InputError
        from rotoropt.schedule import aep

        k, A, mean, iec = self.k, self.A, self.mean, self.iec_class
        if self.distribution is not None and iec is not None:
            raise Invalid("give distribution or iec_class, not both", "iec_class", iec)
        if self.distribution == "weibull":
            if k is None:
                raise Invalid("a Weibull distribution needs the shape factor k", "k")
            if (A is None) == (mean is None):
                raise Invalid("a Weibull distribution needs the scale factor A or the mean "
                              "wind speed (one of them)", "mean" if A is not None else "A")
        elif self.distribution == "rayleigh":
            for name, v in (("k", k), ("A", A)):
                if v is not None:
                    raise Invalid("a Rayleigh distribution takes the mean only (it is the "
                                  "Weibull with k = 2)", name, v)
            if mean is None:
                raise Invalid("a Rayleigh distribution needs the mean wind speed", "mean")
        elif iec is not None:
            for name, v in (("k", k), ("A", A)):
                if v is not None:
                    raise Invalid("an IEC class fixes the distribution (Rayleigh)", name, v)
            try:
                aep.iec_class(iec, mean)
            except InputError as exc:
                raise Invalid(exc.message, "mean" if exc.field == "mean" else "iec_class",
                              exc.value) from None
        elif any(v is not None for v in (k, A, mean)):
            raise Invalid("name the distribution (weibull or rayleigh) these parameters "
                          "belong to", "distribution")
        return self


class ScheduleTable(Table):
    """``[schedule]`` (kind = "schedule" only)."""

    mode: Literal[SCHEDULE_MODES] = key(
        "continuation", "continuation: one NLP per wind speed, warm-started; joint: one NLP "
        "over all wind speeds", example="joint")


class SurfaceTable(Table):
    """``[surface]``: the C_P/C_T/C_Q grid of ``Cp_Ct_Cq.txt`` and ``cp_surface.png``."""

    enabled: Bool = key(True, "Compute and write the surface", example=False)
    wind: Num = key(DEFAULT_SURFACE_WIND, "Wind speed of the surface", unit="m/s",
                    example=10.0, gt=0.0, le=limits.MAX_WIND)
    tsr: Increasing | None = key(None, "Tip-speed ratios (instead of tsr_range)",
                                 kind="array of numbers", unit="-", example=[4.0, 6.0, 8.0])
    tsr_range: Range | None = key(None, "[start, stop, step] of the tip-speed ratios",
                                  kind="[number, number, number]", unit="-",
                                  default_text=f"`{list(DEFAULT_TSR_RANGE)}`",
                                  example=[2.0, 12.0, 0.5])
    pitch_deg: Increasing | None = key(None, "Pitch angles (instead of pitch_range)",
                                       kind="array of numbers", unit="deg",
                                       example=[0.0, 5.0, 10.0])
    pitch_range: Range | None = key(None, "[start, stop, step] of the pitch angles",
                                    kind="[number, number, number]", unit="deg",
                                    default_text=f"`{list(DEFAULT_PITCH_RANGE)}`",
                                    example=[-5.0, 30.0, 1.0])


# --------------------------------------------------------------------------- files


_CONTROL_HINT = "from_turbine = true, or rated_power, rpm_min and rpm_max"


class ProblemFile(Table):
    """The keys every problem file has."""

    kind: Literal["design", "schedule", "design+schedule"] = key(
        "design", "design: chord/twist at operating points; schedule: rotor speed and pitch "
        "over the wind speeds of the given blade; design+schedule: both, maximum AEP",
        example="schedule")
    name: Name | None = key(None, "Names the results folder (letters, digits, _ - .)",
                            kind="string", default_text="the file stem", example="iea15_max_cp")
    description: Str = key("", "Free text", example="IEA-15 at its design point")
    turbine: Str = key(..., "A bundled turbine name, or a windIO .yaml or rotoropt .toml "
                       "file (relative to the problem file)",
                       missing="a bundled turbine name or a turbine file",
                       example="IEA-15-240-RWT")
    n_stations: Int | None = key(None, "Resample the blade to this many stations (windIO "
                                 "turbines)", default_text="the file's", example=30, ge=3,
                                 le=limits.MAX_STATIONS)
    model: ModelTable = key(default_factory=ModelTable,
                            doc="BEMT closure and analysis options ([model] below)")
    polars: dict[str, Any] = key(default_factory=dict, doc="Keys of a turbine file's [polars] "
                                 "table, applied on top of the turbine's own")
    output: OutputTable = key(default_factory=OutputTable, doc="[output] below")


class DesignProblemFile(ProblemFile):
    """``kind = "design"``."""

    points: list[PointTable] = key(..., "The operating points, at least one ([[points]])",
                                   min_length=1,
                                   missing="a design needs at least one operating point")
    objective: ObjectiveTable = key(..., "[objective] below",
                                    missing=f"kind = {' | '.join(OBJECTIVES)}")
    design: DesignTable = key(default_factory=DesignTable, doc="[design] below")
    constraints: list[ConstraintTable] = key(default_factory=list,
                                             doc="Zero or more [[constraints]]")
    solver: SolverTable = key(default_factory=SolverTable, doc="[solver] below")


class ScheduleProblemFile(ProblemFile):
    """``kind = "schedule"``."""

    control: ControlTable = key(..., "[control] below (required)", missing=_CONTROL_HINT)
    wind: WindTable = key(default_factory=WindTable, doc="[wind] below")
    energy: EnergyTable = key(default_factory=EnergyTable, doc="[energy] below")
    schedule: ScheduleTable = key(default_factory=ScheduleTable, doc="[schedule] below")
    surface: SurfaceTable = key(default_factory=SurfaceTable, doc="[surface] below")
    solver: ScheduleSolverTable = key(default_factory=ScheduleSolverTable,
                                      doc="[solver]: max_iter, tol, compile")


class CodesignProblemFile(ProblemFile):
    """``kind = "design+schedule"``."""

    control: ControlTable = key(..., "[control] as for a schedule (required)",
                                missing=_CONTROL_HINT)
    wind: WindTable = key(default_factory=WindTable, doc="[wind] as for a schedule")
    energy: EnergyTable = key(default_factory=EnergyTable, doc="[energy] as for a schedule")
    surface: SurfaceTable = key(default_factory=SurfaceTable, doc="[surface] as for a schedule")
    design: DesignTable = key(default_factory=DesignTable,
                              doc="[design] as for a design (root twist held by default)")
    constraints: list[ConstraintTable] = key(default_factory=list,
                                             doc="Blade and load constraints at every wind speed")
    solver: CodesignSolverTable = key(default_factory=CodesignSolverTable,
                                      doc="[solver]: max_iter, tol, print_level, compile")


_MODELS = {"design": DesignProblemFile, "schedule": ScheduleProblemFile,
           "design+schedule": CodesignProblemFile}


def problem_model(kind: str) -> type[ProblemFile]:
    """The schema of a problem kind."""
    return _MODELS[kind]
