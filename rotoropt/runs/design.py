"""Design runs end to end: problem file → SAND solve → independent check → results on disk.

:func:`run_problem` takes a problem file (:mod:`rotoropt.problem.problemfile`) or a
:class:`~rotoropt.problem.problemfile.Problem` and

1. loads the turbine, builds the :class:`~rotoropt.analysis.operating.BEMTModel` and
   analyses the reference blade at every operating point. Where a point frees the
   tip-speed ratio or the pitch, the reference blade's operation is optimised on the
   same problem first (same objective, weights, solver settings and operating
   constraints with given bounds; the blade frozen), so the gains compare like with
   like; if its starting values do better (they violate a constraint of the problem,
   e.g. a ≤ a_max), they stay the baseline. Free pitch at every point with every
   twist control point free is refused: pitch and twist share a gauge (twist + c,
   pitch − c leaves the rotor unchanged); hold the root twist or fix one pitch;
2. resolves every constraint's bound (given, a fraction of the reference blade's
   value, or a fraction of the unconstrained optimum's — the latter solves the
   problem once without those constraints first);
3. solves the :class:`~rotoropt.nlp.spec.SANDProblem` (one design, or one per point
   with ``[objective] each_point = true``);
4. re-analyses the optimum with the independent float solver
   (:func:`verify_design`): the optimised chord and twist go into the model's
   station data, :func:`rotoropt.analysis.reference.solve_phi` brackets every φ, and C_P
   follows from the float φ. If it differs from the NLP's C_P by more than
   ``1e-6`` (or a station has no windmill root) the design is ``failed``,
   never ``optimal``; ``optimal`` needs IPOPT's Solve_Succeeded *and* the check;
5. analyses the optimised rotor with a fresh model (the blade as a user would
   read it back) and writes the results.

Results (``out_dir``, default ``results/<name>``), each file written atomically
(temporary file + rename). A previous ``summary.json`` is removed before
anything else and the new one is written last, so an interrupted run never
leaves a complete-looking result:

* ``summary.json`` — status, solver status, iterations, solve time, objective;
  per point wind, tsr, rotor speed, pitch, C_P, C_T, power, thrust, root flap
  moment, and the reference blade's values at the same points; each
  constraint's value, bound, activity and shadow price (in the objective's
  unit and, for a C_P objective, in W of power); the verification;
* ``blade.csv`` — per station (end stations included) at the first operating
  point: r_m, chord_m, twist_deg, a, a_prime, phi_deg, alpha_deg, cl, cd, F,
  stall_margin_deg (α_stall − α of the fitted polar), Np_N_m, Tp_N_m, region
  (``blade_point<k>.csv`` for the other points of a multi-point design), from a
  fresh analysis of the optimised rotor. The end stations (hub and tip nodes)
  carry no load and are not designed; they continue the design (twist linearly
  through the two nearest stations, chord with the reference's end taper scaled by
  the design's change next to it), so exported blades have no kink there;
* the optimised rotor as OpenFAST files
  (:func:`~rotoropt.formats.openfast_writer.write_openfast_set`):
  ``blade_aerodyn15.dat`` (AeroDyn v15 blade), ``design_AeroDyn15.dat``
  (AeroDyn v15 primary file), ``Airfoils/design_AeroDyn15_Polar_NN.dat`` (one
  polar per distinct station polar, blends and 3-D corrections included) and
  ``design_ElastoDyn_rotor.dat`` (the ElastoDyn rotor lines); reading
  ``design_AeroDyn15.dat`` back gives the fresh analysis's C_P;
* ``blade_windio.yaml`` — windIO v2 ``outer_shape`` chord and twist (deg);
* ``turbine_windio.yaml`` — when the turbine was read from a windIO file: that
  whole file with the blade's chord and twist replaced
  (:func:`~rotoropt.formats.windio_writer.write_windio_turbine`);
* ``planform.png``, ``induction.png``, ``alpha_stall.png``, ``loads.png``.

Designs, blade files and figures are written only for an ``optimal`` or
``acceptable`` design; a failed or infeasible one leaves ``summary.json``
with its verdict and message alone. With ``each_point`` the files of design k
go to ``point_<k>/`` and ``summary.json`` lists every design.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.results import (
    OperatingPointResult,
    RunOutcome,
    atomic_write_text,
    write_csv,
    write_json,
)
from rotoropt.bemt import solidity
from rotoropt.errors import InputError
from rotoropt.files.outfolder import open_folder
from rotoropt.formats.openfast_writer import write_openfast_set
from rotoropt.formats.turbine import load_turbine
from rotoropt.formats.windio_writer import windio_source, write_windio_turbine
from rotoropt.nlp.spec import (
    GAUGE_MESSAGE,
    Constraint,
    DesignResult,
    DesignVariables,
    OperatingSpec,
    SANDProblem,
    has_pitch_twist_gauge,
)
from rotoropt.problem.problemfile import Problem, load_problem
from rotoropt.rotor import Rotor
from rotoropt.runtime import interrupts
from rotoropt.sections import PolarOptions, blade_aspect_ratio

__all__ = ["CP_TOLERANCE", "DesignOutcome", "DesignRecord", "Verification", "run_problem",
           "verify_design", "windio_outer_shape_text"]

#: Largest |C_P(NLP) − C_P(float solver)| a design may show and still be optimal.
CP_TOLERANCE = 1e-6
#: Verdicts from best to worst; a run's status is its worst design's.
STATUS_ORDER = ("optimal", "acceptable", "infeasible", "failed")
BLADE_COLUMNS = ("r_m", "chord_m", "twist_deg", "a", "a_prime", "phi_deg", "alpha_deg", "cl",
                 "cd", "F", "stall_margin_deg", "Np_N_m", "Tp_N_m", "region")


# --------------------------------------------------------------------------- records


@dataclass
class Verification:
    """The float re-analysis of a design (see :func:`verify_design`)."""

    passed: bool
    delta_cp: float
    points: list[dict] = field(default_factory=list)
    message: str = ""
    tolerance: float = CP_TOLERANCE

    def as_dict(self) -> dict:
        return {"passed": self.passed, "delta_cp": self.delta_cp, "tolerance": self.tolerance,
                "points": self.points, "message": self.message}


@dataclass
class DesignRecord:
    """One SAND design of a run, its check and what was written for it."""

    label: str
    point_indices: list[int]
    points: list[OperatingSpec]
    constraints: list[Constraint]
    status: str
    result: DesignResult | None = None
    verification: Verification | None = None
    unconstrained: DesignResult | None = None
    rotor: Rotor | None = None
    analyses: list[OperatingPointResult] = field(default_factory=list)
    reference: list[OperatingPointResult] = field(default_factory=list)
    folder: Path | None = None
    files: list[str] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    bound_notes: dict[str, str] = field(default_factory=dict)
    aerodyn_airfoils: tuple[str, ...] = ()
    fresh_polars_identical: bool | None = None


@dataclass
class DesignOutcome(RunOutcome):
    """What :func:`run_problem` returns."""

    problem: Problem
    out_dir: Path
    status: str
    designs: list[DesignRecord]
    summary: dict
    messages: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """A few lines for the terminal, shadow prices in words."""
        return describe_summary(self.summary)


def _progress(progress, text: str) -> None:
    if progress is not None:
        progress(text)


# --------------------------------------------------------------------------- verification


def _station_data(model: BEMTModel, chord: np.ndarray, twist_deg: np.ndarray):
    """The model's station record with the interior chord/twist replaced (all sectors)."""
    st = model.stations
    nsec = model.n_sectors
    c = np.tile(np.asarray(chord, float), nsec)
    t = np.tile(np.radians(np.asarray(twist_deg, float)), nsec)
    return replace(st, chord=c, twist=t, sigma=solidity(st.B, c, st.s))


def verify_design(model: BEMTModel, result: DesignResult, points: list[OperatingSpec], *,
                  tol: float = CP_TOLERANCE) -> Verification:
    """Re-solve the design's operating points with the float bracketing solver.

    For each point, with the optimised chord and twist in the model's stations,
    :func:`rotoropt.analysis.reference.solve_phi` finds every φ independently of the NLP;
    the rotor totals at that φ (the model's ``totals_function``, same polars and
    quadrature) give C_P(float). The check compares it with the NLP's reported
    C_P and with the C_P of the NLP's own φ; it fails if either differs by more
    than ``tol`` or a station has no windmill root.
    """
    if result.chord.size == 0:
        return Verification(False, float("nan"), message="no design to verify")
    st = _station_data(model, result.chord, result.twist_deg)
    per_point = []
    worst = 0.0
    problems = []
    for k, sp in enumerate(points):
        V = sp.wind
        omega = float(result.rpm[k]) * RPM
        pitch = math.radians(float(result.pitch_deg[k]))
        ctx = model.numeric_context(V, omega, pitch, st=st)
        sol = reference.solve_phi(ctx)
        windmill = bool(np.all(sol.region == reference.WINDMILL))
        p = model.parameters(V, omega, pitch, result.chord, np.radians(result.twist_deg))
        P_float = float(model.totals_function.call({"phi": sol.phi, "p": p})["power"])
        phi_nlp = np.asarray(result.phi[k], float)
        P_nlp_phi = float(model.totals_function.call({"phi": phi_nlp, "p": p})["power"])
        cp_float = float(model.coefficients(P_float, 0.0, 0.0, V)[0])
        cp_phi = float(model.coefficients(P_nlp_phi, 0.0, 0.0, V)[0])
        cp_nlp = float(result.cp[k])
        d = max(abs(cp_nlp - cp_float), abs(cp_phi - cp_float))
        if not np.isfinite(d):
            d = float("inf")
        worst = max(worst, d)
        dphi = float(np.max(np.abs(np.asarray(result.phi[k]) - sol.phi)))
        per_point.append({"cp_nlp": cp_nlp, "cp_float": cp_float, "cp_at_nlp_phi": cp_phi,
                          "delta_cp": d, "max_delta_phi_deg": math.degrees(dphi),
                          "all_windmill": windmill})
        if not windmill:
            bad = int(np.sum(sol.region != reference.WINDMILL))
            problems.append(f"point {k}: {bad} station(s) without a windmill root in the float "
                            "re-analysis")
        if d > tol:
            problems.append(f"point {k}: C_P(NLP) = {cp_nlp:.9f} but the float re-analysis "
                            f"gives {cp_float:.9f} (|dC_P| = {d:.2e} > {tol:g})")
    passed = not problems
    msg = "; ".join(problems) if problems else (f"float re-analysis agrees: |dC_P| = "
                                                f"{worst:.1e} <= {tol:g}")
    return Verification(passed, worst, per_point, msg, tol)


# --------------------------------------------------------------------------- helpers


def _reference_speed(sp: OperatingSpec, R: float) -> float:
    """The point's rotor speed (rpm) for the reference analysis (free tsr: the start)."""
    if sp.rpm is not None:
        return float(sp.rpm)
    lam = sp.tsr if sp.tsr is not None else 0.5 * (sp.tsr_bounds[0] + sp.tsr_bounds[1])
    return float(lam) * sp.wind / R / RPM


def _load_value(kind: str, *, thrust: float, ct: float, flap: float, power: float,
                omega: float, R: float) -> float:
    """The constrained quantity; a tip speed is Ω times the blade tip radius ``R``."""
    return {"thrust": thrust, "ct": ct, "root_flap_moment": flap, "power_min": power,
            "power_max": power, "tip_speed": omega * R}[kind]


def _rotor_with_design(rotor: Rotor, model: BEMTModel, chord, twist_deg) -> Rotor:
    """The rotor with the designed chord and twist at the interior stations.

    The end stations (hub and tip nodes) carry no load, so the NLP does not design them;
    keeping the reference values there would leave a kink in the exported blade where the
    design moved the adjacent station (e.g. a designed −6° next to the reference's −1.2°
    tip twist). End treatment: the twist continues the design linearly through the two
    nearest interior stations (no change of slope), and the chord keeps the reference
    blade's end taper, scaled by the design's change at the nearest interior station
    (c_end = c_ref,end · c_design/c_ref there), so it stays positive.
    """
    b = rotor.blade
    c = b.chord.copy()
    t = b.twist_deg.copy()
    idx = np.flatnonzero(model.interior)
    c[idx] = chord
    t[idx] = twist_deg
    s = b.span
    if idx.size >= 2:
        for end in [j for j in np.flatnonzero(~model.interior) if j < idx[0] or j > idx[-1]]:
            near, other = (idx[0], idx[1]) if end < idx[0] else (idx[-1], idx[-2])
            slope = (t[near] - t[other]) / (s[near] - s[other])
            t[end] = t[near] + slope * (s[end] - s[near])
            if b.chord[near] > 0:
                c[end] = b.chord[end] * c[near] / b.chord[near]
    return rotor.with_blade(chord=c, twist_deg=t)


def _finite(obj):
    """JSON-safe: NaN/inf → None, numpy scalars → Python numbers."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def _worst(statuses) -> str:
    statuses = list(statuses)
    if not statuses:
        return "failed"
    return max(statuses, key=lambda s: STATUS_ORDER.index(s) if s in STATUS_ORDER else 99)


def windio_outer_shape_text(rotor: Rotor, *, comment: str = "") -> str:
    """The blade's chord and twist as windIO v2 ``outer_shape`` arrays (YAML text).

    ``grid`` is the non-dimensional span (s − R_hub)/(R − R_hub) (windIO uses the
    arc length along the reference axis; the two agree for a straight blade), twist
    in degrees (windIO v2; v1 used radians).
    """
    b = rotor.blade
    grid = (b.span - rotor.hub_radius) / (rotor.tip_radius - rotor.hub_radius)

    def arr(x):
        return "[" + ", ".join(repr(float(v)) for v in x) + "]"

    lines = [f"# {c}" if c else "#" for c in comment.splitlines()]
    lines += [
        "# windIO v2 outer-shape arrays of the blade (not a complete turbine file):",
        "# grid = (span - hub radius) / (tip radius - hub radius); twist in degrees.",
        "windIO_version: '2.0'",
        f"name: {json.dumps(rotor.name)}",
        "components:",
        "    blade:",
        "        outer_shape:",
        "            chord:",
        f"                grid: {arr(grid)}",
        f"                values: {arr(b.chord)}",
        "            twist:",
        f"                grid: {arr(grid)}",
        f"                values: {arr(b.twist_deg)}",
    ]
    return "\n".join(lines) + "\n"


def _blade_rows(rotor: Rotor, res: OperatingPointResult, alpha_stall: np.ndarray):
    s = res.stations
    b = rotor.blade
    rows = []
    for i in range(b.n_stations):
        rows.append([float(s.r[i]), float(b.chord[i]), float(b.twist_deg[i]),
                     float(s.a[i]), float(s.ap[i]), math.degrees(s.phi[i]),
                     math.degrees(s.alpha[i]), float(s.cl[i]), float(s.cd[i]),
                     float(s.F[i]), math.degrees(alpha_stall[i] - s.alpha[i]),
                     float(s.Np[i]), float(s.Tp[i]), str(s.region[i])])
    return rows


# --------------------------------------------------------------------------- the run


def _prepare(problem: Problem):
    """Rotor, model and reference analyses; everything that can fail before a solve."""
    try:
        rotor = load_turbine(problem.turbine_spec, n_stations=problem.n_stations)
    except InputError as exc:
        if exc.source is None:
            raise InputError(exc.message, source=problem.source, field="turbine",
                             value=exc.value) from None
        raise
    base = rotor.polar_options
    polars = problem.polar_options(base if isinstance(base, PolarOptions) else None)
    polars = polars or PolarOptions()
    # Pin Viterna's aspect ratio to the reference blade's, so that the fresh model of
    # the optimised blade extrapolates its polars exactly as the NLP's model did.
    if polars.aspect_ratio is None:
        polars = replace(polars, aspect_ratio=blade_aspect_ratio(rotor))
    options = problem.model.analysis_options(polars)
    model = BEMTModel(rotor, options)
    n_int = int(model.interior.sum())
    d = problem.design
    for key, n in (("chord_points", d.chord_points), ("twist_points", d.twist_points)):
        if 0 < n < 1_000_000 and n > n_int:
            raise InputError(f"{n} control points but the blade has only {n_int} design "
                             "(interior) stations; use at most that many or \"per-station\"",
                             source=problem.source, field=f"design.{key}", value=n)
    if (d.chord_points or d.twist_points) and n_int < 4:
        raise InputError(f"the blade has {n_int} interior stations; a design needs >= 4",
                         source=problem.source, field="turbine", value=problem.turbine)
    if has_pitch_twist_gauge(problem.points, d):
        raise InputError(GAUGE_MESSAGE, source=problem.source, field="design.freeze_root_twist",
                         value=False)
    R = model.rotor_radius
    refs = []
    for sp in problem.points:
        refs.append(model.solve(sp.wind, _reference_speed(sp, R), sp.pitch_deg))
    return rotor, model, refs


#: constraints that bind the operation of a frozen blade (the rest constrain the blade only)
_OPERATING_KINDS = ("thrust", "ct", "root_flap_moment", "power_min", "power_max", "stall_margin",
                    "max_induction", "tip_speed", "pitch_monotonic")


def _free_operation(sp: OperatingSpec) -> bool:
    return sp.tsr_bounds is not None or sp.pitch_bounds is not None


def _objective_value(kind: str, results, specs) -> float:
    """The objective of ``kind`` on float analyses (larger is better)."""
    w = [sp.weight for sp in specs]
    if kind == "max_cp":
        return sum(wi * r.cp for wi, r in zip(w, results))
    if kind in ("max_power", "max_energy"):
        return sum(wi * r.power for wi, r in zip(w, results))
    if kind == "min_thrust":
        return -sum(wi * r.thrust for wi, r in zip(w, results))
    return -sum(wi * r.root_flap_moment for wi, r in zip(w, results))


def _optimise_reference(problem: Problem, model: BEMTModel, refs, progress) -> list[str]:
    """The reference blade re-optimised on the design's free operating variables.

    Where a design point frees the tip-speed ratio or the pitch, the design is compared
    with the reference blade at *its* best rotor speed and pitch on the same problem (same
    objective, weights, solver settings and the operating constraints with given bounds),
    not at the design's starting values: otherwise the reported gain includes what
    re-scheduling the reference blade alone would give. ``refs`` is updated in place (the
    float solver's analysis at the optimum); the messages say what was done.
    """
    messages: list[str] = []
    frozen = DesignVariables(chord_points=0, twist_points=0)
    for g in problem.design_points():
        if not any(_free_operation(problem.points[k]) for k in g):
            continue
        specs = [problem.points[k] for k in g]
        if problem.each_point:
            specs = [replace(sp, weight=1.0) for sp in specs]
        cons = []
        for c in problem.constraints:
            if c.kind not in _OPERATING_KINDS or c.bound_from != "value":
                continue
            if c.point is not None and c.point not in g:
                continue
            cons.append(c.constraint(point=None if c.point is None else g.index(c.point)))
        where = ", ".join(str(k) for k in g)
        _progress(progress, f"reference blade: optimising its operation at point(s) {where}")
        res = SANDProblem(model, specs, frozen, problem.objective, cons, problem.solver).solve()
        if res.status != "optimal":
            messages.append(f"the reference blade's operation at point(s) {where} could not be "
                            f"optimised ({res.status}: {res.message or res.solver_status}); it "
                            "is reported at the design's starting tip-speed ratio and pitch, "
                            "so the gain over it includes re-operating the reference blade")
            continue
        start = [refs[k] for k in g]
        best = [model.solve(sp.wind, float(res.rpm[i]), float(res.pitch_deg[i]))
                for i, sp in enumerate(specs)]
        if _objective_value(problem.objective, start, specs) > \
                _objective_value(problem.objective, best, specs):
            # the starting values violate a constraint of the problem (typically the
            # induction safeguard a <= a_max) and do better without it: keep the better
            # baseline, so that the gain is never overstated
            messages.append(f"the reference blade's operation at point(s) {where} re-optimised "
                            "under the problem's constraints does worse than at the starting "
                            "values (which violate one of them); the gains are against the "
                            "starting values")
            continue
        start_cp = [r.cp for r in start]
        for i, k in enumerate(g):
            refs[k] = best[i]
        messages.append(
            f"reference blade re-optimised on the design's free operating variables at point(s) "
            f"{where}: " + ", ".join(f"TSR {res.tsr[i]:.4f}, pitch {res.pitch_deg[i]:.3f} deg"
                                     for i in range(len(g)))
            + "; C_P " + ", ".join(f"{refs[k].cp:.6f}" for k in g)
            + " against " + ", ".join(f"{x:.6f}" for x in start_cp)
            + " at the starting values (the gains are against the re-optimised reference)")
    return messages


def _resolve_reference_bounds(problem: Problem, model: BEMTModel, refs) -> dict[int, dict]:
    """Per constraint (index): {point k or None: bound} for bound_fraction_of_reference."""
    out: dict[int, dict] = {}
    idx = model.interior
    chord = model.rotor.blade.chord[idx]
    lo, hi = problem.design.chord_bounds
    for i, c in enumerate(problem.constraints):
        if c.bound_from != "reference":
            continue
        where = f"{c.key}.bound_fraction_of_reference"
        if c.kind in ("max_chord", "min_chord"):
            value = float(chord.max() if c.kind == "max_chord" else chord.min())
            bound = c.fraction * value
            if c.kind == "max_chord" and bound <= lo:
                raise InputError(f"max_chord = {bound:g} m is not above the lower chord bound "
                                 f"{lo:g} m (design.chord_bounds)", source=problem.source,
                                 field=where, value=c.fraction)
            if c.kind == "min_chord" and bound >= hi:
                raise InputError(f"min_chord = {bound:g} m is not below the upper chord bound "
                                 f"{hi:g} m (design.chord_bounds)", source=problem.source,
                                 field=where, value=c.fraction)
            out[i] = {None: bound}
            continue
        ks = [c.point] if c.point is not None else list(range(len(problem.points)))
        vals = {}
        for k in ks:
            r = refs[k]
            if not r.converged:
                raise InputError("the reference blade has no converged analysis at this "
                                 "point, so no reference value to take a fraction of",
                                 source=problem.source, field=where, value=c.fraction)
            vals[k] = c.fraction * _load_value(
                c.kind, thrust=r.thrust, ct=r.ct, flap=r.root_flap_moment, power=r.power,
                omega=r.rotor_speed_rpm * RPM, R=model.rotor.tip_radius)
        out[i] = vals
    return out


def _check_fixed_speed(problem: Problem, model: BEMTModel, ref_bounds) -> None:
    """A tip-speed cap on a point whose rotor speed is fixed cannot be met by design."""
    R = model.rotor_radius
    for i, c in enumerate(problem.constraints):
        if c.kind != "tip_speed" or c.bound_from == "unconstrained":
            continue
        ks = [c.point] if c.point is not None else range(len(problem.points))
        for k in ks:
            sp = problem.points[k]
            if sp.tsr_bounds is not None:
                continue
            bound = c.bound if c.bound_from == "value" else ref_bounds[i][k]
            speed = _reference_speed(sp, R) * RPM * model.rotor.tip_radius
            if speed > bound * (1 + 1e-12):
                key = "bound" if c.bound_from == "value" else "bound_fraction_of_reference"
                raise InputError(f"points[{k}] has a fixed rotor speed with tip speed "
                                 f"{speed:.4g} m/s above the cap {bound:.4g} m/s; free it with "
                                 "tsr_bounds or raise the cap", source=problem.source,
                                 field=f"{c.key}.{key}", value=c.bound or c.fraction)


def _design_constraints(problem: Problem, pts: list[int], ref_bounds, skip_unconstrained: bool,
                        unconstrained: DesignResult | None):
    """Constraints of the design over points ``pts`` (global indices), points renumbered."""
    out: list[Constraint] = []
    notes: dict[str, str] = {}
    for i, c in enumerate(problem.constraints):
        if c.point is not None and c.point not in pts:
            continue
        local = None if c.point is None else pts.index(c.point)
        if c.bound_from == "value":
            out.append(c.constraint(point=local))
            notes[c.name] = "given"
        elif c.bound_from == "reference":
            vals = ref_bounds[i]
            key = None if None in vals else (c.point if c.point is not None else pts[0])
            out.append(c.constraint(vals[key], point=local))
            notes[c.name] = c.describe_bound()
        else:
            if skip_unconstrained:
                continue
            k = local if local is not None else 0
            r = unconstrained
            value = _load_value(c.kind, thrust=float(r.thrust[k]), ct=float(r.ct[k]),
                                flap=float(r.root_flap_moment[k]), power=float(r.power[k]),
                                omega=float(r.rpm[k]) * RPM, R=0.0)
            out.append(c.constraint(c.fraction * value, point=local))
            notes[c.name] = f"{c.describe_bound()} ({value:.6g})"
    return out, notes


def _solve_design(problem: Problem, model: BEMTModel, rotor: Rotor, pts: list[int], refs,
                  ref_bounds, label: str, progress) -> DesignRecord:
    specs = [problem.points[k] for k in pts]
    if problem.each_point:
        specs = [replace(s, weight=1.0) for s in specs]
    needs_unc = any(c.bound_from == "unconstrained" and (c.point is None or c.point in pts)
                    for c in problem.constraints)
    unconstrained = None
    messages: list[str] = []
    if needs_unc:
        cons0, _ = _design_constraints(problem, pts, ref_bounds, True, None)
        _progress(progress, f"{label}: solving without the caps set from the unconstrained "
                            "optimum")
        unconstrained = SANDProblem(model, specs, problem.design, problem.objective, cons0,
                                    problem.solver).solve()
        ver0 = verify_design(model, unconstrained, specs)
        if unconstrained.status != "optimal" or not ver0.passed:
            why = unconstrained.message or unconstrained.solver_status
            if not ver0.passed:
                why += f"; {ver0.message}"
            rec = DesignRecord(label, pts, specs, cons0, "failed", result=None,
                               unconstrained=unconstrained, reference=[refs[k] for k in pts])
            rec.messages.append(f"the unconstrained solve that sets the "
                                f"bound_fraction_of_unconstrained caps ended "
                                f"{unconstrained.status} ({why}); the capped problem was not "
                                "solved")
            return rec
        messages.append(f"unconstrained optimum: C_P = {', '.join(f'{x:.6f}' for x in unconstrained.cp)}"
                        f", thrust = {', '.join(f'{x:.6g} N' for x in unconstrained.thrust)}")
    cons, notes = _design_constraints(problem, pts, ref_bounds, False, unconstrained)
    _progress(progress, f"{label}: solving ({len(specs)} point(s), {len(cons)} constraint(s))")
    res = SANDProblem(model, specs, problem.design, problem.objective, cons,
                      problem.solver).solve()
    ver = verify_design(model, res, specs)
    status = res.status
    if res.message:
        messages.append(res.message)
    if status in ("optimal", "acceptable") and not ver.passed:
        status = "failed"
        messages.append(f"verification failed: {ver.message}")
    elif not ver.passed and res.chord.size:
        messages.append(f"verification of the last iterate: {ver.message}")
    if status != res.status:
        res.status = status
    rec = DesignRecord(label, pts, specs, cons, status, result=res, verification=ver,
                       unconstrained=unconstrained, reference=[refs[k] for k in pts],
                       messages=messages, bound_notes=notes)
    return rec


def _analyse_optimum(rec: DesignRecord, rotor: Rotor, model: BEMTModel) -> None:
    """A fresh model of the optimised rotor, analysed at the design's operating points."""
    res = rec.result
    rec.rotor = _rotor_with_design(rotor, model, res.chord, res.twist_deg)
    fresh = BEMTModel(rec.rotor, model.options)
    same_polars = (np.array_equal(fresh.polars.cl_coef, model.polars.cl_coef)
                   and np.array_equal(fresh.polars.logcd_coef, model.polars.logcd_coef)
                   and fresh.polars.drag_factor == model.polars.drag_factor)
    for k, sp in enumerate(rec.points):
        r = fresh.solve(sp.wind, float(res.rpm[k]), float(res.pitch_deg[k]))
        rec.analyses.append(r)
        d = abs(r.cp - float(res.cp[k]))
        if rec.verification is not None and k < len(rec.verification.points):
            rec.verification.points[k]["cp_fresh_model"] = r.cp
        if d > CP_TOLERANCE or not (r.converged and r.windmill):
            if same_polars:
                rec.status = "failed"
                res.status = "failed"
                rec.messages.append(f"verification failed: a fresh model of the optimised rotor "
                                    f"gives C_P = {r.cp:.9f} at point {k} (NLP {res.cp[k]:.9f})")
                if rec.verification is not None:
                    rec.verification.passed = False
            else:
                rec.messages.append(
                    f"point {k}: the polars refitted for the optimised chord (Reynolds number, "
                    f"stall delay) give C_P = {r.cp:.6f} against {res.cp[k]:.6f} with the "
                    "reference blade's polars the design was optimised with")
    rec.fresh_polars_identical = same_polars


def _write_design(rec: DesignRecord, problem: Problem, rotor: Rotor, model: BEMTModel,
                  folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rec.folder = folder
    opt = rec.rotor
    alpha_stall = model.polars.alpha_stall
    for k, res in enumerate(rec.analyses):
        name = "blade.csv" if k == 0 else f"blade_point{k}.csv"
        write_csv(folder / name, list(BLADE_COLUMNS), _blade_rows(opt, res, alpha_stall))
        rec.files.append(name)
    # the station polars a fresh analysis of the optimised rotor uses (blade.csv's)
    of = write_openfast_set(opt, folder, stem="design", options=model.polar_options,
                            closure=model.options.closure, blade_file="blade_aerodyn15.dat",
                            title=f"{problem.name}: {rotor.name}, optimised by rotoropt")
    rec.files += [of.blade.name, of.primary.name, of.elastodyn.name]
    rec.files += [f"Airfoils/{p.name}" for p in of.airfoils]
    rec.aerodyn_airfoils = tuple(p.stem for p in of.airfoils)
    atomic_write_text(folder / "blade_windio.yaml", windio_outer_shape_text(
        opt, comment=f"{problem.name}: optimised blade of {rotor.name} (rotoropt)"))
    rec.files.append("blade_windio.yaml")
    source = windio_source(rotor)
    if source is not None:
        write_windio_turbine(opt, source, folder / "turbine_windio.yaml",
                             comment=f"{problem.name}: {rotor.name} with the blade optimised "
                                     f"by rotoropt (chord and twist replaced)")
        rec.files.append("turbine_windio.yaml")
    if problem.figures:
        from rotoropt.plots import design as dp

        b0, b1 = rotor.blade, opt.blade
        labels = [problem.point_names[k] for k in rec.point_indices]
        dv = problem.design
        dp.plot_planform(b0.span, b0.chord, b1.chord, b0.twist_deg, b1.twist_deg,
                         folder / "planform.png", title=f"{problem.name}: planform",
                         interior=model.interior, chord_points=dv.chord_points,
                         twist_points=dv.twist_points, chord_bounds=dv.chord_bounds,
                         twist_bounds_deg=dv.twist_bounds_deg)
        dp.plot_induction(rec.analyses, folder / "induction.png", reference=rec.reference,
                          labels=labels, title=f"{problem.name}: induction")
        dp.plot_alpha_stall(rec.analyses, np.degrees(alpha_stall), folder / "alpha_stall.png",
                            reference=rec.reference, labels=labels,
                            title=f"{problem.name}: angle of attack and stall angle")
        dp.plot_spanwise_loads(rec.analyses, folder / "loads.png", reference=rec.reference,
                               labels=labels, title=f"{problem.name}: spanwise loads")
        rec.files += ["planform.png", "induction.png", "alpha_stall.png", "loads.png"]


def _point_record(sp: OperatingSpec, name: str, res: DesignResult, k: int, R: float) -> dict:
    return {"name": name, "wind_m_s": sp.wind,
            "tsr": float(res.rpm[k]) * RPM * R / sp.wind,
            "rotor_speed_rpm": float(res.rpm[k]), "pitch_deg": float(res.pitch_deg[k]),
            "weight": sp.weight, "CP": float(res.cp[k]), "CT": float(res.ct[k]),
            "power_W": float(res.power[k]), "thrust_N": float(res.thrust[k]),
            "root_flap_moment_Nm": float(res.root_flap_moment[k])}


def _reference_record(name: str, r: OperatingPointResult) -> dict:
    return {"name": name, "wind_m_s": r.wind, "tsr": r.tsr, "rotor_speed_rpm": r.rotor_speed_rpm,
            "pitch_deg": r.pitch_deg, "CP": r.cp, "CT": r.ct, "power_W": r.power,
            "thrust_N": r.thrust, "root_flap_moment_Nm": r.root_flap_moment,
            "converged": r.converged, "windmill_state": r.windmill}


def _short(result: DesignResult | None) -> dict | None:
    if result is None:
        return None
    return {"status": result.status, "solver_status": result.solver_status,
            "iterations": result.iterations, "solve_time_s": result.solve_time,
            "objective": result.objective, "CP": result.cp, "CT": result.ct,
            "power_W": result.power, "thrust_N": result.thrust,
            "root_flap_moment_Nm": result.root_flap_moment, "message": result.message}


def _design_summary(rec: DesignRecord, problem: Problem, model: BEMTModel, out_dir: Path) -> dict:
    R = model.rotor_radius
    names = [problem.point_names[k] for k in rec.point_indices]
    res = rec.result
    d = {"label": rec.label, "status": rec.status, "points_index": rec.point_indices,
         "reference": [_reference_record(n, r) for n, r in zip(names, rec.reference)],
         "messages": rec.messages}
    if res is not None:
        cons = []
        for rep in res.constraints:
            c = rep.as_dict()
            c["satisfied"] = _satisfied(rep)
            c["bound_source"] = next((v for k, v in rec.bound_notes.items()
                                      if rep.name == k or rep.name.startswith(k + " [")),
                                     "given")
            c["description"] = _price_text(rep) if rep.active else f"{rep.name}: inactive"
            cons.append(c)
        d.update({
            "solver_status": res.solver_status, "iterations": res.iterations,
            "solve_time_s": res.solve_time, "objective": problem.objective,
            "objective_value": res.objective,
            "points": [_point_record(sp, n, res, k, R)
                       for k, (sp, n) in enumerate(zip(rec.points, names))],
            "constraints": cons,
            "verification": rec.verification.as_dict() if rec.verification else None,
            "chord_m": res.chord, "twist_deg": res.twist_deg,
        })
    else:
        d.update({"solver_status": None, "iterations": None, "solve_time_s": None,
                  "objective": problem.objective, "objective_value": None, "points": [],
                  "constraints": [], "verification": None})
    if rec.unconstrained is not None:
        d["unconstrained"] = _short(rec.unconstrained)
    if rec.folder is not None:
        rel = rec.folder.relative_to(out_dir).as_posix() if rec.folder != out_dir else ""
        d["files"] = [f"{rel}/{f}" if rel else f for f in rec.files]
        if rec.aerodyn_airfoils:
            d["aerodyn_airfoils"] = list(rec.aerodyn_airfoils)
    return d


_DIMENSIONLESS = {"max_induction": "a", "ct": "C_T", "solidity_max": "solidity",
                  "solidity_min": "solidity"}


def _price_text(rep) -> str:
    """'thrust cap: 2.33 W of power per N' (a dimensionless bound: 'per unit of a')."""
    text = rep.describe()
    if text.endswith(" per -"):
        text = text[:-1] + f"unit of {_DIMENSIONLESS.get(rep.kind, rep.kind)}"
    return text


def _satisfied(rep) -> bool:
    """The constraint's worst row lies within a relative 1e-6 of its bound."""
    return rep.violation <= 1e-6 * max(1.0, abs(rep.bound))


def _summary(problem: Problem, rotor: Rotor, model: BEMTModel, records: list[DesignRecord],
             out_dir: Path, elapsed: float, messages: list[str]) -> dict:
    designs = [_design_summary(r, problem, model, out_dir) for r in records]
    status = _worst(r.status for r in records)
    first = designs[0]
    m = problem.model
    top = {
        "problem": problem.name,
        "description": problem.description,
        "problem_file": Path(problem.source).name,
        "turbine": problem.turbine,
        "rotor": rotor.name,
        "n_stations": rotor.blade.n_stations,
        "design_stations": int(model.interior.sum()),
        "model": {**{k: getattr(m, k) for k in m.__dataclass_fields__},
                  "n_sectors_used": model.n_sectors,
                  "description": m.describe()},
        "polars": {k: (v if isinstance(v, (bool, int, float, str)) or v is None else repr(v))
                   for k, v in vars(model.polar_options).items()},
        "objective": problem.objective,
        "each_point": problem.each_point,
        "status": status,
        "wall_time_s": elapsed,
    }
    if len(designs) == 1:
        for key in ("solver_status", "iterations", "solve_time_s", "objective_value", "points",
                    "reference", "constraints", "verification"):
            top[key] = first.get(key)
        if "unconstrained" in first:
            top["unconstrained"] = first["unconstrained"]
    else:
        top["solver_status"] = [d.get("solver_status") for d in designs]
        top["iterations"] = sum((d.get("iterations") or 0) for d in designs)
        top["solve_time_s"] = sum((d.get("solve_time_s") or 0.0) for d in designs)
        top["objective_value"] = [d.get("objective_value") for d in designs]
        top["points"] = [p for d in designs for p in d["points"]]
        top["reference"] = [p for d in designs for p in d["reference"]]
        top["verification"] = {"passed": all((d.get("verification") or {}).get("passed", False)
                                             for d in designs),
                               "delta_cp": max(((d.get("verification") or {}).get("delta_cp")
                                                or 0.0) for d in designs)}
    top["messages"] = messages + [f"{r.label}: {msg}" for r in records for msg in r.messages]
    top["designs"] = designs
    return _finite(top)


def describe_summary(summary: dict) -> str:
    """The short text summary of a run (what the command line prints)."""
    lines = []
    it = summary.get("iterations")
    st = summary.get("solve_time_s")
    solver = summary.get("solver_status")
    solver = ", ".join(str(s) for s in solver) if isinstance(solver, list) else solver
    head = f"{summary['problem']}: {summary['status']}"
    head += f" (IPOPT {solver}, {it} iterations, {st:.2f} s)" if st is not None else ""
    lines.append(head)
    for d in summary["designs"]:
        prefix = f"  [{d['label']}] " if len(summary["designs"]) > 1 else "  "
        ver = d.get("verification")
        if ver:
            lines.append(f"{prefix}check against the float solver: "
                         f"{'passed' if ver['passed'] else 'FAILED'}, |dC_P| = "
                         f"{ver['delta_cp'] if ver['delta_cp'] is not None else float('nan'):.1e}")
        refs = d.get("reference", [])
        for k, p in enumerate(d.get("points", [])):
            ref = refs[k] if k < len(refs) else {}
            ref_cp = ref.get("CP")
            lines.append(
                f"{prefix}{p['name']}: V = {p['wind_m_s']:g} m/s, TSR {p['tsr']:.3f}, pitch "
                f"{p['pitch_deg']:.2f} deg: C_P = {p['CP']:.5f}"
                + (f" (reference blade {ref_cp:.5f})" if ref_cp is not None else "")
                + f", C_T = {p['CT']:.4f}, P = {p['power_W'] / 1e6:.4f} MW, "
                f"T = {p['thrust_N'] / 1e3:.1f} kN")
        cons = d.get("constraints", [])
        active = [c for c in cons if c["active"]]
        if active:
            lines.append(prefix + "shadow prices: " + "; ".join(c["description"] for c in active))
        idle = [c["name"] for c in cons if not c["active"]]
        if idle:
            lines.append(prefix + "inactive: " + ", ".join(idle))
    for msg in summary.get("messages", []):
        lines.append(f"  note: {msg}")
    return "\n".join(lines)


def run_problem(path_or_problem: str | os.PathLike[str] | Problem,
                out_dir: str | os.PathLike[str] | None = None, *,
                progress: Callable[[str], None] | None = None,
                published=None, force: bool = False, cli: bool = False) -> DesignOutcome:
    """Run a problem end to end and write its results.

    A ``kind = "schedule"`` or ``"design+schedule"`` problem goes to
    :func:`rotoropt.runs.schedule.run_schedule_problem` (which returns a
    :class:`~rotoropt.runs.schedule.ScheduleOutcome` with the same ``status``,
    ``summary``, ``describe()`` and ``exit_code``); the rest of this docstring is
    about design problems.

    Parameters
    ----------
    path_or_problem
        A problem file (TOML, :mod:`rotoropt.problem.problemfile`) or a checked :class:`Problem`.
    out_dir
        Results folder; default ``results/<name>`` under the current directory. It is
        opened by :func:`rotoropt.files.outfolder.open_folder`: one writer at a time, files
        rotoropt did not write are refused unless ``force``.
    progress
        Optional callable receiving one line of text per step.
    published
        Schedule problems only: a published curve
        (:class:`~rotoropt.plots.schedule.ReferenceCurve`) to draw on the figures.
    force
        Write into a folder that holds other files (only rotoropt's own are replaced).
    cli
        Name the folder ``--out`` in errors (the command line).

    Returns
    -------
    DesignOutcome
        ``status`` (``optimal`` only when IPOPT said Solve_Succeeded and the float
        re-analysis agreed), the designs, the summary dict (as written to
        ``summary.json``); ``describe()`` gives the text summary, ``exit_code`` 0
        for optimal.

    Raises
    ------
    InputError
        Before anything is solved or written, for a bad problem file, turbine or a
        bound that cannot be resolved.
    """
    with interrupts.handling(sigterm=False):
        return _run_problem(path_or_problem, out_dir, progress=progress, published=published,
                            force=force, cli=cli)


def _run_problem(path_or_problem, out_dir, *, progress, published, force: bool,
                 cli: bool) -> DesignOutcome:
    t0 = time.perf_counter()
    problem = path_or_problem if isinstance(path_or_problem, Problem) else \
        load_problem(path_or_problem)
    if problem.kind != "design":
        # schedule and design+schedule problems (rotoropt.runs.schedule)
        from rotoropt.runs.schedule import run_schedule_problem

        return run_schedule_problem(problem, out_dir, progress=progress, published=published,
                                    force=force, cli=cli)
    if published is not None:
        raise InputError("a reference curve is drawn on schedule figures; this is a design "
                         "problem", source=problem.source, field="--reference")
    _progress(progress, f"{problem.name}: loading {problem.turbine}")
    rotor, model, refs = _prepare(problem)
    messages: list[str] = _optimise_reference(problem, model, refs, progress)
    ref_bounds = _resolve_reference_bounds(problem, model, refs)
    _check_fixed_speed(problem, model, ref_bounds)
    for k, r in enumerate(refs):
        if not (r.converged and r.windmill):
            messages.append(f"the reference blade is not fully in the windmill state at point "
                            f"{k} ({len(r.failed_stations())} station(s))")

    out = Path(out_dir) if out_dir is not None else Path("results") / problem.name
    groups = problem.design_points()
    folders = [out] if len(groups) == 1 else [out / f"point_{g[0]}" for g in groups]
    # one writer; the files of an earlier run (its summary first, a point_k/ this run does
    # not make) are removed through the folder's manifest before anything is solved
    with open_folder(out, force=force, field="--out" if cli else "out_dir"):
        records = []
        for g, folder in zip(groups, folders):
            label = "design" if len(groups) == 1 else \
                f"point {g[0]} ({problem.point_names[g[0]]})"
            rec = _solve_design(problem, model, rotor, g, refs, ref_bounds, label, progress)
            interrupts.check()  # a Ctrl-C that CasADi turned into a failed solve
            if rec.result is not None and rec.status in ("optimal", "acceptable"):
                _analyse_optimum(rec, rotor, model)
            if rec.status in ("optimal", "acceptable"):
                _write_design(rec, problem, rotor, model, folder)
            records.append(rec)
            _progress(progress, f"{label}: {rec.status}")
        summary = _summary(problem, rotor, model, records, out, time.perf_counter() - t0,
                           messages)
        summary["files"] = ["summary.json"] + [f for d in summary["designs"]
                                               for f in d.get("files", [])]
        write_json(out / "summary.json", summary)
    outcome = DesignOutcome(problem=problem, out_dir=out, status=summary["status"],
                            designs=records, summary=summary, messages=summary["messages"])
    return outcome
