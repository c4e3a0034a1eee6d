"""The records of a checked problem file: what :func:`~rotoropt.problem.reader.load_problem`
returns and the runs use (frozen dataclasses, built from the validated tables of
:mod:`rotoropt.problem.schema`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from rotoropt.analysis.operating import AnalysisOptions
from rotoropt.bemt import Classical, Closure, NoLoss, Prandtl, WilsonWalker, Xu
from rotoropt.errors import InputError
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec, SolverSettings
from rotoropt.polars.options import PolarOptions
from rotoropt.rotor import Rotor
from rotoropt.sections import polar_options_from_table

__all__ = [
    "BOUND_UNITS",
    "BRANCHES",
    "CODESIGN_CONSTRAINT_KINDS",
    "CODESIGN_REFERENCE_KINDS",
    "DISTRIBUTIONS",
    "INTEGRATIONS",
    "KINDS",
    "LOSSES",
    "MOMENTUM",
    "PER_STATION",
    "POINT_KINDS",
    "PRECONE_CLOSURES",
    "PRESETS",
    "REFERENCE_KINDS",
    "SCHEDULE_MODES",
    "UNBOUNDED_KINDS",
    "UNCONSTRAINED_KINDS",
    "ConstraintSpec",
    "ControlInput",
    "EnergySpec",
    "ModelSpec",
    "Problem",
    "SurfaceSpec",
    "WindSpec",
    "control_spec_from_turbine",
    "turbine_metadata",
    "even_grid",
]

#: ``chord_points = "per-station"``: more control points than any blade has stations,
#: which :class:`~rotoropt.nlp.spec.DesignVariables` turns into one variable per station.
PER_STATION = 1_000_000

KINDS = ("design", "schedule", "design+schedule")
SCHEDULE_MODES = ("continuation", "joint")
DISTRIBUTIONS = ("weibull", "rayleigh")
BRANCHES = ("feather", "stall")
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

LOSSES = ("prandtl", "xu", "none")
MOMENTUM = ("wilson-walker", "classical")
PRECONE_CLOSURES = ("seed", "ccblade")
PRESETS = ("ccblade", "seed")
INTEGRATIONS = ("trapezoid", "simpson")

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
    #: The keys the file gave (``table.key``); the others hold their defaults
    #: (:func:`rotoropt.problem.defaults.defaults_used`).
    given: frozenset[str] = frozenset()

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


def even_grid(start: float, stop: float, step: float) -> np.ndarray:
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


def turbine_metadata(rotor: Rotor) -> dict:
    """What ``[control] from_turbine`` and ``[energy]`` read of a turbine: its plain metadata
    (``Rotor.info``: cut-in, cut-out, tip-speed limit, efficiencies, turbine class) with its
    windIO control section (``Rotor.control``) under ``"control"``."""
    info = dict(rotor.info) if isinstance(rotor.info, Mapping) else {}
    if rotor.control is not None:
        info["control"] = rotor.control
    return info


def control_spec_from_turbine(info: Mapping | None, *, source: str = "<turbine>", **overrides):
    """The :class:`~rotoropt.schedule.optimal.ControlSpec` of a turbine file's windIO control
    section (as ``[control] from_turbine = true``); ``overrides`` win over the file's values.

    The one mapping of windIO's control keys (``rated_power``, ``min_rotor_speed``,
    ``rated_rotor_speed``, ``fine_pitch``, ``max_pitch_limit``; the assembly's cut-in,
    cut-out, tip-speed limit and drivetrain efficiency) onto the schedule's limits.
    """
    return ControlInput(from_turbine=True, values=tuple(overrides.items())).spec(info, source)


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
            V = even_grid(start, stop, self.step)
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
    tsr: tuple[float, ...] = tuple(even_grid(*DEFAULT_TSR_RANGE).tolist())
    pitch_deg: tuple[float, ...] = tuple(even_grid(*DEFAULT_PITCH_RANGE).tolist())

