"""The records of a design problem and its result: plain numbers, no CasADi.

What :class:`~rotoropt.nlp.spec.SANDProblem` is asked (:class:`OperatingSpec`,
:class:`DesignVariables`, :class:`Constraint`, :class:`SolverSettings`) and what it
answers (:class:`DesignResult`, :class:`ConstraintReport`, :func:`ipopt_verdict`).
Problem files, studies and schedules build these; :mod:`rotoropt.nlp.sand` reads them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotoropt.errors import InputError

#: IPOPT statuses that mean "optimal": anything else is reported as not optimal.
OPTIMAL = ("Solve_Succeeded",)
ACCEPTABLE = ("Solved_To_Acceptable_Level",)
INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed",
              "Local_Infeasibility", "Error_In_Step_Computation")

#: Primal infeasibility of a stopped solve above which no feasible design was found.
INFEASIBLE_TOL = 1e-4


def ipopt_verdict(status: str) -> str:
    """rotoropt's verdict on an IPOPT return status: optimal only if IPOPT says so."""
    if status in OPTIMAL:
        return "optimal"
    if status in ACCEPTABLE:
        return "acceptable"
    if status in INFEASIBLE:
        return "infeasible"
    return "failed"


OBJECTIVES = ("max_cp", "max_power", "max_energy", "min_thrust", "min_root_flap_moment")
CONSTRAINT_KINDS = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "max_chord",
                    "min_chord",
                    "chord_monotonic", "chord_slope", "twist_slope", "stall_margin",
                    "max_induction", "tip_speed", "solidity_max", "solidity_min",
                    "pitch_monotonic")


@dataclass(frozen=True)
class OperatingSpec:
    """One design operating point.

    ``tsr`` or ``rpm`` fixes the rotor speed; ``tsr_bounds`` frees it.
    ``pitch_bounds`` frees the pitch (deg). ``weight`` weights the point in a
    multi-point objective.
    """

    wind: float = 10.0
    tsr: float | None = None
    rpm: float | None = None
    pitch_deg: float = 0.0
    tsr_bounds: tuple[float, float] | None = None
    pitch_bounds: tuple[float, float] | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.wind) and self.wind > 0):
            raise InputError("wind speed must be > 0 m/s", field="wind", value=self.wind)
        if self.tsr is None and self.rpm is None and self.tsr_bounds is None:
            raise InputError("an operating point needs tsr, rpm or tsr_bounds", field="tsr")
        if self.tsr is not None and self.rpm is not None:
            raise InputError("give tsr or rpm, not both", field="tsr/rpm",
                             value=(self.tsr, self.rpm))
        for nm in ("tsr_bounds", "pitch_bounds"):
            b = getattr(self, nm)
            if b is not None and not (len(b) == 2 and b[0] <= b[1]):
                raise InputError("bounds must be [low, high] with low <= high", field=nm, value=b)
        if self.weight < 0:
            raise InputError("weight must be >= 0", field="weight", value=self.weight)
        for nm in ("tsr", "rpm"):
            v = getattr(self, nm)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise InputError(f"{nm} must be > 0", field=nm, value=v)
        if self.tsr is not None and self.tsr_bounds is not None and not (
                self.tsr_bounds[0] <= self.tsr <= self.tsr_bounds[1]):
            raise InputError("tsr must lie within tsr_bounds", field="tsr", value=self.tsr)
        if self.pitch_bounds is not None and not (
                self.pitch_bounds[0] <= self.pitch_deg <= self.pitch_bounds[1]):
            raise InputError("pitch_deg must lie within pitch_bounds", field="pitch_deg",
                             value=self.pitch_deg)


@dataclass(frozen=True)
class DesignVariables:
    """Chord and twist as B-spline control points along the span.

    ``chord_points``/``twist_points``: number of control points (0 freezes the
    distribution; a value ≥ the station count puts one per station).
    Bounds are in m and deg. ``freeze_root_chord``/``freeze_root_twist`` hold the
    innermost control point at its reference value.
    """

    chord_points: int = 8
    twist_points: int = 8
    chord_bounds: tuple[float, float] = (0.05, 20.0)
    twist_bounds_deg: tuple[float, float] = (-20.0, 45.0)
    freeze_root_chord: bool = True
    freeze_root_twist: bool = False

    def __post_init__(self) -> None:
        for nm in ("chord_points", "twist_points"):
            v = getattr(self, nm)
            if not isinstance(v, (int, np.integer)) or v < 0 or v in (1, 2, 3):
                raise InputError("control points must be 0 (frozen) or >= 4", field=nm, value=v)
        if not (0 < self.chord_bounds[0] < self.chord_bounds[1]):
            raise InputError("chord bounds must satisfy 0 < low < high", field="chord_bounds",
                             value=self.chord_bounds)
        if not (self.twist_bounds_deg[0] < self.twist_bounds_deg[1]):
            raise InputError("twist bounds must satisfy low < high", field="twist_bounds_deg",
                             value=self.twist_bounds_deg)


GAUGE_MESSAGE = ("pitch and twist share a gauge: with the pitch free at every operating point "
                 "and every twist control point free, a constant added to the twist and taken "
                 "from every pitch leaves the rotor unchanged, so the optimum is not unique (the "
                 "pitch drifts to a bound); hold the root twist (freeze_root_twist = true) or "
                 "fix the pitch at one point")


def has_pitch_twist_gauge(points: list[OperatingSpec], variables: DesignVariables) -> bool:
    """True when twist + c, pitch_k − c (every k) is an exact symmetry of the problem.

    That is when the twist is designed with its root control point free and the pitch
    is a variable at every operating point (a clamped B-spline reproduces a constant
    shift exactly; one fixed pitch or one held control point pins the gauge).
    """
    return (bool(points) and variables.twist_points > 0 and not variables.freeze_root_twist
            and all(sp.pitch_bounds is not None for sp in points))


@dataclass(frozen=True)
class Constraint:
    """A named design constraint.

    kind
        One of :data:`CONSTRAINT_KINDS`. Caps are upper bounds (thrust N, ct,
        root_flap_moment N m, max_chord m, chord_slope and twist_slope per m of
        span (twist in deg/m), max_induction, tip_speed m/s, solidity_max);
        ``power_max`` (W, e.g. rated power) is an upper bound too;
        ``pitch_monotonic`` requires θ_{k+1} ≥ θ_k for the points from ``point`` on
        (the feather branch of a schedule);
        ``power_min`` (W), ``min_chord`` (m) and ``solidity_min`` are lower
        bounds; ``stall_margin`` (deg) requires α ≤ α_stall − margin at every
        station; ``chord_monotonic`` needs no bound.
    point
        The operating point (index) a load constraint applies to; ``None`` = all.
    """

    kind: str
    bound: float = 0.0
    point: int | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in CONSTRAINT_KINDS:
            raise InputError(f"unknown constraint kind; known: {', '.join(CONSTRAINT_KINDS)}",
                             field="constraints.kind", value=self.kind)
        if not np.isfinite(self.bound):
            raise InputError("bound must be finite", field=f"constraints.{self.kind}",
                             value=self.bound)
        if not self.name:
            object.__setattr__(self, "name", self.kind.replace("_", " "))


@dataclass(frozen=True)
class SolverSettings:
    """IPOPT settings and model safeguards.

    ``a_max`` bounds the axial induction at every station (the optimiser would
    otherwise farm the empirical heavy-loading law); ``tie_break`` adds
    ε Σ λ_k/λ_max,k to the objective so that degenerate optima (rated power)
    prefer the highest rotor speed, as in :mod:`rotoropt.schedule.optimal`.
    """

    max_iter: int = 500
    tol: float = 1e-9
    print_level: int = 0
    a_max: float | None = 0.5
    tie_break: float = 0.0


@dataclass
class ConstraintReport:
    name: str
    kind: str
    value: float
    bound: float
    active: bool
    shadow_price: float
    unit: str
    shadow_price_power: float | None = None
    power_unit: str | None = None
    violation: float = 0.0
    multiplier: float = 0.0
    #: the rows of the block as structured ids (kind, point, row); () for a fixed quantity
    ids: tuple = ()

    def as_dict(self) -> dict:
        d = {"name": self.name, "kind": self.kind, "value": self.value, "bound": self.bound,
             "active": self.active, "violation": self.violation,
             "shadow_price": self.shadow_price, "shadow_price_unit": self.unit}
        if self.shadow_price_power is not None:
            d["shadow_price_power"] = self.shadow_price_power
            d["shadow_price_power_unit"] = self.power_unit
        return d

    def describe(self) -> str:
        """'thrust: 0.83 W of power per N' style, for summaries."""
        if self.shadow_price_power is not None:
            return f"{self.name}: {self.shadow_price_power:.4g} {self.power_unit}"
        return f"{self.name}: {self.shadow_price:.4g} {self.unit}"


@dataclass
class DesignResult:
    """What a SAND solve returns. ``status`` is ``optimal`` only if IPOPT said so."""

    status: str
    solver_status: str
    iterations: int
    solve_time: float
    objective: float
    chord: np.ndarray
    twist_deg: np.ndarray
    pitch_deg: np.ndarray
    rpm: np.ndarray
    phi: list
    cp: np.ndarray
    ct: np.ndarray
    power: np.ndarray
    thrust: np.ndarray
    root_flap_moment: np.ndarray
    constraints: list = field(default_factory=list)
    chord_ctrl: np.ndarray | None = None
    twist_ctrl: np.ndarray | None = None
    tsr: np.ndarray | None = None
    build_time: float = 0.0
    message: str = ""
    #: IPOPT's primal point and multipliers, and the structure they belong to (warm starts)
    x: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    structure: str | None = None

    @property
    def optimal(self) -> bool:
        return self.status == "optimal"
