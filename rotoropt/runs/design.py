"""Design runs end to end: problem file → SAND solve → independent check → results on disk.

:func:`run_problem` takes a problem file (:mod:`rotoropt.problem`) or a
:class:`~rotoropt.problem.records.Problem` and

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
   (:func:`~rotoropt.runs.verify.verify_design`): the optimised chord and twist go into the model's
   station data, :func:`rotoropt.runs.verify.float_reanalysis` finds every φ (float Newton,
   each root proven the one bracketing finds, the rest bracketed), and C_P
   follows from the float φ. If it differs from the NLP's C_P by more than
   ``1e-6`` (or a station has no windmill root) the design is ``failed``,
   never ``optimal``; ``optimal`` needs IPOPT's Solve_Succeeded *and* the check;
5. analyses the optimised rotor with a fresh model (the blade as a user would
   read it back) and writes the results.

The steps are public, as :class:`DesignRun` (``prepare``, ``solve``, ``verify``,
``write``): the study's point solver (:mod:`rotoropt.study.points`) and the
design+schedule run (:mod:`rotoropt.runs.schedule`) take the ones they need. The
verifier lives in :mod:`rotoropt.runs.verify`, the files of a design in
:mod:`rotoropt.runs.designfiles`, the summary in :mod:`rotoropt.runs.designsummary`.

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

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.results import OperatingPointResult, RunOutcome
from rotoropt.errors import InputError
from rotoropt.files.atomicfile import write_json
from rotoropt.files.outfolder import open_folder, results_folder
from rotoropt.nlp.records import Constraint, DesignResult, DesignVariables, OperatingSpec
from rotoropt.nlp.spec import SANDProblem
from rotoropt.problem.reader import load_problem
from rotoropt.problem.records import Problem
from rotoropt.rotor import Rotor
from rotoropt.runs.designfiles import write_design
from rotoropt.runs.designsummary import describe_summary, run_summary
from rotoropt.runs.model import build_model, reference_analyses, reference_speed
from rotoropt.runs.records import GOOD_STATUSES, DesignRecord
from rotoropt.runs.schedule import run_schedule_problem
from rotoropt.runs.verify import check_fresh_model, verify_design
from rotoropt.runtime import interrupts
from rotoropt.runtime.progress import say

__all__ = ["DesignOutcome", "DesignRun", "check_fixed_speed", "design_constraints",
           "resolve_reference_bounds", "run_problem"]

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


# --------------------------------------------------------------------------- preparing


def _load_value(kind: str, *, thrust: float, ct: float, flap: float, power: float,
                omega: float, R: float) -> float:
    """The constrained quantity; a tip speed is Ω times the blade tip radius ``R``."""
    return {"thrust": thrust, "ct": ct, "root_flap_moment": flap, "power_min": power,
            "power_max": power, "tip_speed": omega * R}[kind]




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
        say(progress, f"reference blade: optimising its operation at point(s) {where}")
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




def resolve_reference_bounds(problem: Problem, model: BEMTModel, refs) -> dict[int, dict]:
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




def check_fixed_speed(problem: Problem, model: BEMTModel, ref_bounds) -> None:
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
            speed = reference_speed(sp, R) * RPM * model.rotor.tip_radius
            if speed > bound * (1 + 1e-12):
                key = "bound" if c.bound_from == "value" else "bound_fraction_of_reference"
                raise InputError(f"points[{k}] has a fixed rotor speed with tip speed "
                                 f"{speed:.4g} m/s above the cap {bound:.4g} m/s; free it with "
                                 "tsr_bounds or raise the cap", source=problem.source,
                                 field=f"{c.key}.{key}", value=c.bound or c.fraction)




def design_constraints(problem: Problem, pts: list[int], ref_bounds, skip_unconstrained: bool,
                       unconstrained: DesignResult | None) -> tuple[list[Constraint], dict[str, str]]:
    """Constraints of the design over points ``pts`` (global indices), points renumbered.

    ``ref_bounds`` from :func:`resolve_reference_bounds`; a ``bound_fraction_of_unconstrained``
    cap takes its value from ``unconstrained`` (or is left out with
    ``skip_unconstrained``: the solve that sets it). Also returns, per constraint name,
    where its bound came from (:func:`~rotoropt.runs.designsummary.bound_source`).
    """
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




# --------------------------------------------------------------------------- the run


class DesignRun:
    """A design problem through its steps: ``prepare`` → ``solve`` → ``verify`` → ``write``.

    :func:`run_problem` runs them in order for every design of the problem (one, or one
    per point with ``each_point``); the study's point solver and the design+schedule
    run use the steps they need::

        run = DesignRun(problem).prepare()
        rec = run.solve(list(range(len(problem.points))), "design")
        run.verify(rec)                 # the float re-analysis and a fresh model
        run.write(rec, Path("out"))     # only an optimal or acceptable design
    """

    def __init__(self, problem: Problem, *,
                 progress: Callable[[str], None] | None = None) -> None:
        self.problem = problem
        self.progress = progress
        self.rotor: Rotor | None = None
        self.model: BEMTModel | None = None
        self.references: list[OperatingPointResult] = []
        self.reference_bounds: dict[int, dict] = {}
        self.messages: list[str] = []

    def prepare(self, *, model: tuple[Rotor, BEMTModel] | None = None,
                optimise_reference: bool = True,
                references: list[OperatingPointResult] | None = None) -> DesignRun:
        """Rotor and model, the reference blade's analyses and every bound they set.

        ``model``: a (rotor, model) pair of :func:`build_model` to reuse (a study's
        cache); ``references``: the reference blade's analyses at the problem's points on
        that model (:func:`~rotoropt.runs.model.reference_analyses`) to reuse; they are
        not changed here. ``optimise_reference``: where a point frees the tip-speed ratio or the
        pitch, re-optimise the reference blade's operation first (see the module
        docstring). Every :class:`~rotoropt.errors.InputError` is raised here, before
        a solve.
        """
        p = self.problem
        say(self.progress, f"{p.name}: loading {p.turbine}")
        self.rotor, self.model = model if model is not None else build_model(p)
        refs = list(references) if references is not None else reference_analyses(p, self.model)
        self.messages = _optimise_reference(p, self.model, refs, self.progress) \
            if optimise_reference else []
        self.reference_bounds = resolve_reference_bounds(p, self.model, refs)
        check_fixed_speed(p, self.model, self.reference_bounds)
        for k, r in enumerate(refs):
            if not (r.converged and r.windmill):
                self.messages.append(f"the reference blade is not fully in the windmill state "
                                     f"at point {k} ({len(r.failed_stations())} station(s))")
        self.references = refs
        return self

    def specs(self, pts: list[int]) -> list[OperatingSpec]:
        """The operating points of the design over ``pts`` (each weighs 1 with each_point)."""
        specs = [self.problem.points[k] for k in pts]
        if self.problem.each_point:
            specs = [replace(s, weight=1.0) for s in specs]
        return specs

    def constraints(self, pts: list[int], *, unconstrained: DesignResult | None = None,
                    skip_unconstrained: bool = False) -> tuple[list[Constraint], dict[str, str]]:
        """The constraints of the design over ``pts``: :func:`design_constraints`."""
        return design_constraints(self.problem, pts, self.reference_bounds, skip_unconstrained,
                                  unconstrained)

    def solve(self, pts: list[int], label: str) -> DesignRecord:
        """The SAND solve of the design over points ``pts`` (IPOPT's verdict, unchecked).

        A cap set from the unconstrained optimum solves (and verifies) that optimum
        first; if it fails, the record is ``failed`` without a result.
        """
        problem, model = self.problem, self.model
        specs = self.specs(pts)
        refs = [self.references[k] for k in pts]
        needs_unc = any(c.bound_from == "unconstrained" and (c.point is None or c.point in pts)
                        for c in problem.constraints)
        unconstrained = None
        messages: list[str] = []
        if needs_unc:
            cons0, _ = self.constraints(pts, skip_unconstrained=True)
            say(self.progress, f"{label}: solving without the caps set from the unconstrained "
                               "optimum")
            unconstrained = SANDProblem(model, specs, problem.design, problem.objective, cons0,
                                        problem.solver).solve()
            ver0 = verify_design(model, unconstrained, specs)
            if unconstrained.status != "optimal" or not ver0.passed:
                why = unconstrained.message or unconstrained.solver_status
                if not ver0.passed:
                    why += f"; {ver0.message}"
                rec = DesignRecord(label, pts, specs, cons0, "failed", result=None,
                                   unconstrained=unconstrained, reference=refs)
                rec.messages.append(f"the unconstrained solve that sets the "
                                    f"bound_fraction_of_unconstrained caps ended "
                                    f"{unconstrained.status} ({why}); the capped problem was "
                                    "not solved")
                return rec
            messages.append(f"unconstrained optimum: C_P = "
                            f"{', '.join(f'{x:.6f}' for x in unconstrained.cp)}"
                            f", thrust = {', '.join(f'{x:.6g} N' for x in unconstrained.thrust)}")
        cons, notes = self.constraints(pts, unconstrained=unconstrained)
        say(self.progress, f"{label}: solving ({len(specs)} point(s), {len(cons)} constraint(s))")
        res = SANDProblem(model, specs, problem.design, problem.objective, cons,
                          problem.solver).solve()
        if res.message:
            messages.append(res.message)
        return DesignRecord(label, pts, specs, cons, res.status, result=res,
                            unconstrained=unconstrained, reference=refs, messages=messages,
                            bound_notes=notes)

    def verify(self, rec: DesignRecord) -> None:
        """Check a solved design: the float re-analysis, then a fresh model of the optimum.

        A design IPOPT called optimal or acceptable that the float solver does not
        reproduce to :data:`~rotoropt.runs.records.CP_TOLERANCE` becomes ``failed``;
        a good one is analysed with a fresh model (:func:`~rotoropt.runs.verify.check_fresh_model`).
        """
        res = rec.result
        if res is None:
            return
        ver = verify_design(self.model, res, rec.points)
        status = res.status
        if status in GOOD_STATUSES and not ver.passed:
            status = "failed"
            rec.messages.append(f"verification failed: {ver.message}")
        elif not ver.passed and res.chord.size:
            rec.messages.append(f"verification of the last iterate: {ver.message}")
        if status != res.status:
            res.status = status
        rec.status = status
        rec.verification = ver
        interrupts.check()  # a Ctrl-C that CasADi turned into a failed solve
        if rec.status in GOOD_STATUSES:
            check_fresh_model(rec, self.rotor, self.model)

    def write(self, rec: DesignRecord, folder: Path) -> None:
        """Write an optimal or acceptable design's files into ``folder`` (others: none)."""
        if rec.status in GOOD_STATUSES:
            write_design(rec, self.problem, self.rotor, self.model, folder)

    def summary(self, records: list[DesignRecord], out_dir: Path, elapsed: float) -> dict:
        """The run's ``summary.json`` record (:func:`~rotoropt.runs.designsummary.run_summary`)."""
        return run_summary(self.problem, self.rotor, self.model, records, out_dir, elapsed,
                           self.messages)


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
        A problem file (TOML, :mod:`rotoropt.problem`) or a checked :class:`Problem`.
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
        return run_schedule_problem(problem, out_dir, progress=progress, published=published,
                                    force=force, cli=cli)
    if published is not None:
        raise InputError("a reference curve is drawn on schedule figures; this is a design "
                         "problem", source=problem.source, field="--reference")
    run = DesignRun(problem, progress=progress).prepare()
    out = results_folder(out_dir, problem.name)
    groups = problem.design_points()
    folders = [out] if len(groups) == 1 else [out / f"point_{g[0]}" for g in groups]
    # one writer; the files of an earlier run (its summary first, a point_k/ this run does
    # not make) are removed through the folder's manifest before anything is solved
    with open_folder(out, force=force, field="--out" if cli else "out_dir"):
        records = []
        for g, folder in zip(groups, folders):
            label = "design" if len(groups) == 1 else \
                f"point {g[0]} ({problem.point_names[g[0]]})"
            rec = run.solve(g, label)
            interrupts.check()  # a Ctrl-C that CasADi turned into a failed solve
            run.verify(rec)
            run.write(rec, folder)
            records.append(rec)
            say(progress, f"{label}: {rec.status}")
        summary = run.summary(records, out, time.perf_counter() - t0)
        summary["files"] = ["summary.json"] + [f for d in summary["designs"]
                                               for f in d.get("files", [])]
        write_json(out / "summary.json", summary)
    return DesignOutcome(problem=problem, out_dir=out, status=summary["status"],
                         designs=records, summary=summary, messages=summary["messages"])
