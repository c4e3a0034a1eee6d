"""Schedule and design+schedule runs: problem file → solves → re-analysis → results on disk.

:func:`run_schedule_problem` runs a ``kind = "schedule"`` or ``"design+schedule"``
problem (:mod:`rotoropt.problem`; :func:`rotoropt.runs.design.run_problem` dispatches
here on the kind):

1. loads the turbine and builds the model (as a design run does), resolves the
   ``[control]`` limits (``from_turbine = true``: rated power, rotor-speed limits,
   fine pitch and cut-in/out from the turbine file, keys of the problem file on
   top), the wind speeds and the wind-speed distribution — every error here is an
   :class:`~rotoropt.errors.InputError` naming the problem file and the key, before
   anything is solved;
2. solves the schedule:

   * ``schedule``, ``mode = "continuation"``: one parametric IPOPT problem per wind
     speed, warm-started from its neighbour (:class:`rotoropt.schedule.optimal.ScheduleOptimizer`);
   * ``schedule``, ``mode = "joint"``: one NLP over all wind speeds maximising AEP
     (:func:`rotoropt.schedule.codesign.design_with_schedule` with the design frozen);
   * ``design+schedule``: chord/twist and the whole schedule in that one NLP;

   with ``peak_shaving`` the thrust cap is the fraction times the peak thrust of the
   unconstrained schedule (of the same blade; for design+schedule, of the
   reference blade), which is solved first;
3. re-analyses every point with the float solver (a mismatch fails the point:
   :meth:`ScheduleOptimizer.verify_points
   <rotoropt.schedule.optimal.ScheduleOptimizer.verify_points>`, one batch, for
   continuation, :func:`rotoropt.runs.verify.verify_design` for the NLPs), and for
   design+schedule analyses the optimised blade with a fresh model and re-solves
   its schedule by continuation (a check of the joint schedule, and the source of
   its tip-speed shadow prices);
4. computes the C_P/C_T/C_Q surface of the (optimised) blade and writes the results.

Results (``out_dir``, default ``results/<name>``), each file atomic; a previous
``summary.json`` is removed first and the new one written last:

* ``summary.json`` — overall status (``optimal`` only if every wind speed's solve is
  optimal and re-analysed), per-point status, AEP (Wh and GWh), the distribution,
  rated wind speed, maximum thrust, the thrust cap, shadow prices of the thrust cap
  and of the rotor-speed / tip-speed limit in W per N and W per (m/s) at every wind
  speed and as AEP prices (Wh per N, Wh per (m/s)): Σ_i price_i ∂AEP/∂P_i with the
  weights of :func:`rotoropt.schedule.codesign.energy_weights`;
* ``schedule.csv`` — one row per wind speed
  (:data:`~rotoropt.runs.schedulesummary.SCHEDULE_COLUMNS`, units in the names);
  ``schedule_unconstrained.csv`` (peak shaving) and ``schedule_reference.csv``
  (design+schedule: the reference blade on its own optimal schedule);
* ``Cp_Ct_Cq.txt`` — the surface as a ROSCO performance table;
* ``power_curve.png``, ``rotor_speed_pitch.png``, ``thrust.png``, ``cp_surface.png``;
* design+schedule: also the blade files and figures of a design run
  (``blade.csv`` at the most energetic wind speed below rated, ``blade_point1.csv`` at
  rated, ``blade_aerodyn15.dat``, ``blade_windio.yaml``, planform, induction,
  angle-of-attack and load figures) and the AEP against the reference blade.

Shadow prices mean: how much power (at one wind speed) or annual energy one more
newton of allowed thrust, or one more m/s of allowed tip speed, would give. The
tip-speed price is that of the binding upper rotor-speed limit (``max rotor speed``
or ``tip speed``), per m/s of tip speed Ω_max R.

The steps are public, as :class:`ScheduleRun` (``prepare``, ``solve``, ``verify``,
``write``); the joint NLP's points are read in :mod:`rotoropt.runs.schedulenlp`, the
summary and tables built in :mod:`rotoropt.runs.schedulesummary`.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rotoropt.analysis.operating import RPM, BEMTModel, surface
from rotoropt.analysis.results import RunOutcome
from rotoropt.errors import InputError
from rotoropt.files.atomicfile import write_csv, write_json
from rotoropt.files.outfolder import open_folder, results_folder
from rotoropt.nlp.records import DesignVariables, OperatingSpec, SolverSettings
from rotoropt.problem.reader import load_problem
from rotoropt.problem.records import Problem, turbine_metadata
from rotoropt.rotor import Rotor
from rotoropt.runs.designfiles import write_design
from rotoropt.runs.model import build_model
from rotoropt.runs.records import GOOD_STATUSES, DesignRecord
from rotoropt.runs.schedulenlp import nlp_points, verify_nlp
from rotoropt.runs.schedulesummary import (
    SCHEDULE_COLUMNS,
    aep_weights,
    annual_energy_of,
    csv_rows,
    describe_schedule_summary,
    schedule_record,
    schedule_summary,
    status_of,
)
from rotoropt.runs.verify import check_fresh_model
from rotoropt.runtime import interrupts
from rotoropt.runtime.progress import say
from rotoropt.schedule.codesign import design_with_schedule
from rotoropt.schedule.optimal import ControlSpec, Schedule, ScheduleOptimizer, omega_limits

__all__ = ["SCHEDULE_COLUMNS", "ScheduleOutcome", "ScheduleRun", "run_schedule_problem"]


@dataclass
class ScheduleOutcome(RunOutcome):
    """What :func:`run_schedule_problem` returns (the interface of
    :class:`~rotoropt.runs.design.DesignOutcome`)."""

    problem: Problem
    out_dir: Path
    status: str
    summary: dict
    schedule: Schedule | None = None
    unconstrained: Schedule | None = None
    reference: Schedule | None = None
    messages: list[str] = field(default_factory=list)

    def describe(self) -> str:
        return describe_schedule_summary(self.summary)


# --------------------------------------------------------------------------- helpers


def _counter(progress, label: str, what: str = "wind speeds"):
    """progress(done, total) → a text line at about every tenth of the sweep."""
    if progress is None:
        return None
    t0 = time.perf_counter()

    def report(done: int, total: int) -> None:
        step = max(1, math.ceil(total / 10))
        if done == total or done % step == 0:
            progress(f"{label}: {done}/{total} {what} ({time.perf_counter() - t0:.1f} s)")
    return report


def _wrap(exc: InputError, problem: Problem, field_: str | None = None) -> InputError:
    return InputError(exc.message, source=problem.source, field=field_ or exc.field,
                      value=exc.value)


def _optimizer(model: BEMTModel, spec: ControlSpec, problem: Problem) -> ScheduleOptimizer:
    try:
        return ScheduleOptimizer(model, spec, tol=problem.solver.tol,
                                 max_iter=problem.solver.max_iter)
    except InputError as exc:
        raise _wrap(exc, problem) from None


def _joint_solve(model, spec, winds, dist, variables, constraints, problem: Problem):
    """design_with_schedule with the problem's solver settings; InputErrors name the file."""
    s = problem.solver
    settings = SolverSettings(max_iter=s.max_iter, tol=s.tol, print_level=s.print_level,
                              a_max=spec.a_max)
    try:
        out = design_with_schedule(model, spec, winds, dist, variables=variables,
                                   constraints=constraints, settings=settings)
    except InputError as exc:
        raise _wrap(exc, problem, "wind" if exc.field == "winds" else None) from None
    return out


# --------------------------------------------------------------------------- the solves


def _prepare(problem: Problem, model: tuple | None = None):
    """Rotor, model, control, wind speeds, distribution: all input errors, before a solve
    (``model``: a (rotor, model) pair of :func:`~rotoropt.runs.model.build_model` to reuse)."""
    rotor, model = model if model is not None else build_model(problem)
    info = turbine_metadata(rotor)
    ctl = problem.control
    _, origin = ctl.resolve(info, problem.source)
    spec = ctl.spec(info, problem.source)
    _optimizer(model, spec, problem)  # the tip-speed limit against the minimum rotor speed
    winds = problem.wind.grid(spec.cut_in, spec.cut_out, problem.source)
    dist = problem.energy.build(info, problem.source)
    messages = []
    if winds[0] > spec.cut_in + 1e-9 or winds[-1] < spec.cut_out - 1e-9:
        messages.append(f"the wind speeds cover {winds[0]:g}..{winds[-1]:g} m/s of the "
                        f"operating range {spec.cut_in:g}..{spec.cut_out:g} m/s; the AEP counts "
                        "no energy outside them")
    if problem.kind == "design+schedule":
        n_int = int(model.interior.sum())
        if n_int < 4:
            raise InputError(f"the blade has {n_int} interior stations; a design needs >= 4",
                             source=problem.source, field="turbine", value=problem.turbine)
    return rotor, model, spec, origin, winds, dist, messages


def _run(opt: ScheduleOptimizer, winds, progress, label: str, thrust_cap=None) -> Schedule:
    """ScheduleOptimizer.run with progress lines (tip-speed prices are net of the
    tie-break's share, see :mod:`rotoropt.schedule.optimal`)."""
    sched = opt.run(winds, progress=_counter(progress, label), thrust_cap=thrust_cap)
    return sched


def _continuation(model, spec, winds, problem, progress):
    opt = _optimizer(model, spec, problem)
    cap, free = spec.thrust_cap, None
    if spec.peak_shaving is not None:
        free = _run(opt, winds, progress, "unconstrained schedule")
        cap = spec.peak_shaving * float(np.max(free.column("thrust")))
        say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x "
                       f"{np.max(free.column('thrust')):.6g} N = {cap:.6g} N")
    sched = _run(opt, winds, progress, "schedule", cap)
    return sched, free, cap


def _cap_spec(spec: ControlSpec, cap: float | None) -> ControlSpec:
    return replace(spec, thrust_cap=cap, peak_shaving=None)


def _joint(model, spec, winds, dist, weights, problem, progress):
    """Frozen design, one NLP over all wind speeds (peak shaving: two)."""
    frozen = DesignVariables(chord_points=0, twist_points=0)
    free = None
    cap = spec.thrust_cap
    if spec.peak_shaving is not None:
        say(progress, f"joint NLP without thrust cap ({winds.size} wind speeds)")
        r0 = _joint_solve(model, _cap_spec(spec, None), winds, dist, frozen, [], problem)
        free, _ = _schedule_of(model, spec, r0, winds, weights, None)
        cap = spec.peak_shaving * float(np.max([p.thrust for p in free.points]))
        say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x peak = {cap:.6g} N")
    say(progress, f"joint NLP ({winds.size} wind speeds, continuation start)")
    res = _joint_solve(model, _cap_spec(spec, cap), winds, dist, frozen, [], problem)
    sched, ver = _schedule_of(model, spec, res, winds, weights, cap)
    # the tip-speed prices of the NLP's Ω bounds are not reported by the SAND problem: take
    # those of the continuation solve of the same problem (its start), where it agrees
    cont = res.reference
    for p, c in zip(sched.points, cont.points):
        if abs(p.rpm - c.rpm) <= 1e-6 * max(1.0, c.rpm):
            p.tip_speed_price = c.tip_speed_price
    return sched, free, cap, res, ver


def _schedule_of(model, spec, res, winds, weights, cap) -> tuple[Schedule, dict]:
    """The joint NLP's points as a Schedule, each re-analysed; and the verification."""
    pts = nlp_points(model, spec, res.design, winds, res.weights, cap)
    ver = verify_nlp(model, res.design, pts)
    return Schedule(points=pts, spec=spec, thrust_cap=cap, solve_time=res.design.solve_time), ver


def _reference_bounds(problem: Problem, model: BEMTModel, ref: Schedule | None) -> list:
    """The design+schedule constraints with their bounds resolved."""
    out = []
    chord = model.rotor.blade.chord[model.interior]
    lo, hi = problem.design.chord_bounds
    for c in problem.constraints:
        if c.bound_from == "value":
            out.append(c.constraint())
            continue
        where = f"{c.key}.bound_fraction_of_reference"
        if c.kind in ("max_chord", "min_chord"):
            b = c.fraction * float(chord.max() if c.kind == "max_chord" else chord.min())
            if (c.kind == "max_chord" and b <= lo) or (c.kind == "min_chord" and b >= hi):
                raise InputError(f"{c.kind} = {b:g} m is not within the chord bounds "
                                 f"[{lo:g}, {hi:g}] m (design.chord_bounds)",
                                 source=problem.source, field=where, value=c.fraction)
        else:  # root_flap_moment: of the reference blade on its own optimal schedule
            b = c.fraction * float(np.max(np.abs(ref.column("root_flap_moment"))))
        out.append(c.constraint(b))
    return out


def _codesign(model, rotor, spec, winds, dist, weights, problem, progress, messages):
    """design+schedule: one NLP; the reference blade's schedule first when needed."""
    cap = spec.thrust_cap
    ref_free = None
    needs_ref = spec.peak_shaving is not None or any(
        c.bound_from == "reference" and c.kind == "root_flap_moment" for c in problem.constraints)
    if needs_ref:
        opt = _optimizer(model, spec, problem)
        ref_free = _run(opt, winds, progress, "reference blade, unconstrained")
        if spec.peak_shaving is not None:
            cap = spec.peak_shaving * float(np.max(ref_free.column("thrust")))
            say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x the reference "
                           f"blade's peak = {cap:.6g} N")
    cons = _reference_bounds(problem, model, ref_free)
    say(progress, f"design+schedule NLP ({winds.size} wind speeds, chord "
                   f"{problem.design.chord_points} + twist {problem.design.twist_points} "
                   "control points)")
    res = _joint_solve(model, _cap_spec(spec, cap), winds, dist, problem.design, cons, problem)
    d = res.design
    sched, ver = _schedule_of(model, spec, res, winds, weights, cap)
    if d.message:
        messages.append(d.message)
    return sched, ref_free, cap, res, ver


def _blade_points(sched: Schedule, weights: np.ndarray) -> tuple[list[int], list[str]]:
    """The wind speeds of a design+schedule's blade files: the most energetic below rated
    and the first at rated (labels for the files and figures)."""
    below = [k for k, p in enumerate(sched.points) if "rated power" not in p.active]
    ks = []
    if below:
        ks.append(max(below, key=lambda k: weights[k] * sched.points[k].power))
    rated = [k for k, p in enumerate(sched.points) if "rated power" in p.active]
    if rated and rated[0] not in ks:
        ks.append(rated[0])
    if not ks:
        ks = [0]
    labels = [("most energy below rated" if k in below else "rated") +
              f" (V = {sched.points[k].wind:g} m/s)" for k in ks]
    return ks, labels


# --------------------------------------------------------------------------- the run


class ScheduleRun:
    """A schedule or design+schedule problem through ``prepare`` → ``solve`` → ``verify`` →
    ``write`` (:func:`run_schedule_problem` runs them in order)."""

    def __init__(self, problem: Problem, *, progress: Callable[[str], None] | None = None,
                 published=None, t0: float | None = None) -> None:
        self.t0 = time.perf_counter() if t0 is None else t0  # the wall time counts from here
        self.problem = problem
        self.progress = progress
        self.published = published
        self.messages: list[str] = []
        # prepare(): the rotor, model, control limits, wind speeds, distribution, AEP weights
        self.rotor = self.model = self.spec = self.origin = None
        self.winds = self.dist = self.weights = None
        # solve(): the schedule, the unconstrained one (peak shaving), the thrust cap, the
        # joint NLP's result and its float re-analysis, the reference blade's schedule
        self.sched: Schedule | None = None
        self.cap: float | None = None
        self.solve_time = 0.0
        self.free = self.reference = self.codesign = self.verification = None
        # verify(): the blade of a design+schedule, checked; the model the surface uses
        self.surf_model: BEMTModel | None = None
        self.blade: DesignRecord | None = None
        self.labels: list[str] | None = None
        self.continuation_check: dict | None = None

    def prepare(self, *, model: tuple[Rotor, BEMTModel] | None = None) -> ScheduleRun:
        """Rotor, model, control limits, wind speeds, distribution and AEP weights; every
        input error of the problem, before a solve. ``model``: a (rotor, model) pair of
        :func:`~rotoropt.runs.model.build_model` to reuse (a study's cache: its built
        schedule problem is then re-solved, not built again)."""
        p = self.problem
        say(self.progress, f"{p.name}: loading {p.turbine}")
        (self.rotor, self.model, self.spec, self.origin, self.winds, self.dist,
         self.messages) = _prepare(p, model)
        self.weights = aep_weights(self.winds, self.dist, p, self.spec)
        return self

    def solve(self) -> None:
        """The schedule: continuation, the joint NLP, or design and schedule in one NLP."""
        problem, model, winds, progress = self.problem, self.model, self.winds, self.progress
        spec = self.spec
        mode = "design+schedule" if problem.kind == "design+schedule" else problem.schedule_mode
        what = "design and schedule" if mode == "design+schedule" else f"{mode} schedule"
        say(progress, f"{problem.name}: {what} over {winds.size} wind speeds "
                      f"({winds[0]:g}..{winds[-1]:g} m/s), {model.stations.s.size} inflow "
                      f"angles per point ({int(model.interior.sum())} stations x "
                      f"{model.n_sectors} sectors)")
        t_solve = time.perf_counter()
        if problem.kind == "schedule" and problem.schedule_mode == "continuation":
            self.sched, self.free, self.cap = _continuation(model, spec, winds, problem, progress)
        elif problem.kind == "schedule":
            self.sched, self.free, self.cap, self.codesign, self.verification = _joint(
                model, spec, winds, self.dist, self.weights, problem, progress)
        else:
            self.sched, self.free, self.cap, self.codesign, self.verification = _codesign(
                model, self.rotor, spec, winds, self.dist, self.weights, problem, progress,
                self.messages)
            self.reference = self.codesign.reference
        self.solve_time = time.perf_counter() - t_solve
        interrupts.check()  # a Ctrl-C that CasADi turned into a failed (or "optimal") solve

    def verify(self) -> None:
        """design+schedule: the optimised blade analysed with a fresh model at two wind
        speeds, and its schedule solved again by continuation (a check of the joint
        schedule and the source of its tip-speed prices). The points were re-analysed by
        the float solver in :meth:`solve`."""
        self.surf_model = self.model
        if not (self.problem.kind == "design+schedule" and self.codesign.design.chord.size):
            return
        self.blade, self.labels = self._check_blade()
        if self.blade.rotor is not None:
            self.surf_model = BEMTModel(self.blade.rotor, self.model.options)
        if self.blade.rotor is None or not self.blade.fresh_polars_identical:
            return
        spec, winds, cap = self.spec, self.winds, self.cap
        problem, sched = self.problem, self.sched
        check = _run(_optimizer(self.surf_model, _cap_spec(spec, cap), problem), winds,
                     self.progress, "optimised blade, continuation check", cap)
        aep_c = annual_energy_of(check.points, winds, self.dist, problem, spec)
        aep_j = annual_energy_of(sched.points, winds, self.dist, problem, spec)
        self.continuation_check = {"status": status_of(check), "aep_Wh": aep_c,
                                   "relative_difference_to_joint": aep_c / aep_j - 1.0}
        for p, c in zip(sched.points, check.points):
            if abs(p.rpm - c.rpm) <= 1e-5 * max(1.0, c.rpm):
                p.tip_speed_price = c.tip_speed_price
        if aep_c > aep_j * (1 + 1e-6):
            self.messages.append(f"the continuation schedule of the optimised blade gives "
                                 f"{aep_c / 1e9:.6f} GWh, more than the joint NLP's "
                                 f"{aep_j / 1e9:.6f} GWh: the joint schedule is a local optimum")

    def _check_blade(self) -> tuple[DesignRecord, list[str]]:
        """The design record of the blade at its two wind speeds, checked by a fresh model."""
        d, sched, model = self.codesign.design, self.sched, self.model
        ks, labels = _blade_points(sched, self.weights)
        sub = replace(d, rpm=d.rpm[ks], pitch_deg=d.pitch_deg[ks], cp=d.cp[ks],
                      phi=[d.phi[k] for k in ks])
        specs = [OperatingSpec(wind=sched.points[k].wind, rpm=float(d.rpm[k]),
                               pitch_deg=float(d.pitch_deg[k])) for k in ks]
        ref = self.reference
        refs = [model.solve(ref.points[k].wind, ref.points[k].rpm, ref.points[k].pitch_deg)
                for k in ks]
        rec = DesignRecord(label="design", point_indices=list(range(len(ks))), points=specs,
                           constraints=[], status=status_of(sched), result=sub, reference=refs)
        check_fresh_model(rec, self.rotor, model)
        self.messages.extend(rec.messages)
        if rec.status == "failed":
            for k in ks:
                p = sched.points[k]
                if p.status == "optimal":
                    p.status = "failed"
                    p.active.append("fresh-model analysis mismatch")
        return rec, labels

    def write(self, out: Path) -> ScheduleOutcome:
        """The files of the run into ``out`` (see the module docstring), ``summary.json`` last."""
        problem, rotor, model, spec = self.problem, self.rotor, self.model, self.spec
        winds, dist, weights, progress = self.winds, self.dist, self.weights, self.progress
        sched, free, reference, cap = self.sched, self.free, self.reference, self.cap
        messages = self.messages
        files = []
        blade = self.blade
        if blade is not None:
            if blade.status in GOOD_STATUSES:
                labelled = replace(problem, point_names=tuple(self.labels))
                write_design(blade, labelled, rotor, model, out)
            files += blade.files

        # the C_P / C_T / C_Q surface of the blade the schedule runs, and the ROSCO table
        surf = None
        sp = problem.surface
        if sp.enabled:
            say(progress, f"C_P surface: {len(sp.tsr)} x {len(sp.pitch_deg)} points at "
                          f"{sp.wind:g} m/s")
            surf = surface(self.surf_model, np.array(sp.tsr), np.array(sp.pitch_deg), sp.wind,
                           progress=_counter(progress, "C_P surface", "points"))
            from rotoropt.formats.rosco import surface_to_rosco

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                surface_to_rosco(surf, out / "Cp_Ct_Cq.txt", title=rotor.name)
            messages.extend(f"Cp_Ct_Cq.txt: {w.message}" for w in caught)
            files.append("Cp_Ct_Cq.txt")

        eff = spec.efficiency
        write_csv(out / "schedule.csv", list(SCHEDULE_COLUMNS), csv_rows(sched.points, weights, eff))
        files.append("schedule.csv")
        if free is not None:
            write_csv(out / "schedule_unconstrained.csv", list(SCHEDULE_COLUMNS),
                      csv_rows(free.points, weights, eff))
            files.append("schedule_unconstrained.csv")
        if reference is not None:
            write_csv(out / "schedule_reference.csv", list(SCHEDULE_COLUMNS),
                      csv_rows(reference.points, weights, eff))
            files.append("schedule_reference.csv")
        unsafe = None
        if problem.kind == "design+schedule" and spec.a_max is not None:
            # the design safeguard a <= a_max binds on the reference blade too; a fixed blade
            # is scheduled without it (iea15_pitch_schedule.toml): that baseline shows how much
            # of the gain is the design relieving a bound the reference blade does not need
            unsafe = _run(_optimizer(model, replace(_cap_spec(spec, cap), a_max=None), problem),
                          winds, progress, "reference blade without the induction safeguard",
                          cap)

        if problem.figures:
            files += _figures(problem, rotor, model, spec, sched, free, reference, cap, surf,
                              out, published=self.published)

        summary = schedule_summary(problem, rotor, model, spec, self.origin, winds, dist,
                                   weights, sched, free, reference, cap, self.codesign,
                                   self.verification, (blade, self.labels),
                                   self.continuation_check, surf, messages, self.solve_time,
                                   time.perf_counter() - self.t0)
        if unsafe is not None:
            rec_u = schedule_record(unsafe.points, winds, weights, dist, problem, spec, cap)
            rec_u["what"] = ("the reference blade on its own optimal schedule without the "
                             "induction safeguard a <= a_max (as a fixed blade is scheduled)")
            summary["reference_without_a_max"] = rec_u
            summary["aep_gain_over_reference_without_a_max"] = \
                summary["aep_Wh"] / rec_u["aep_Wh"] - 1.0
            if status_of(unsafe) != "optimal":
                summary["messages"].append("the reference blade's schedule without the "
                                           f"induction safeguard ended {status_of(unsafe)}")
        summary["files"] = ["summary.json"] + files
        write_json(out / "summary.json", summary)
        return ScheduleOutcome(problem=problem, out_dir=out, status=summary["status"],
                               summary=summary, schedule=sched, unconstrained=free,
                               reference=reference, messages=summary["messages"])


def run_schedule_problem(path_or_problem: str | os.PathLike[str] | Problem,
                         out_dir: str | os.PathLike[str] | None = None, *,
                         progress: Callable[[str], None] | None = None,
                         published=None, force: bool = False,
                         cli: bool = False,
                         model: tuple[Rotor, BEMTModel] | None = None) -> ScheduleOutcome:
    """Run a schedule or design+schedule problem end to end and write its results.

    Parameters
    ----------
    path_or_problem
        A problem file (``kind = "schedule"`` or ``"design+schedule"``) or a checked
        :class:`~rotoropt.problem.records.Problem`.
    out_dir
        Results folder; default ``results/<name>``, opened by
        :func:`rotoropt.files.outfolder.open_folder` (one writer; other files refused unless
        ``force``; ``cli`` names it ``--out`` in errors).
    progress
        Optional callable receiving one line of text per step (and about ten lines per
        sweep of wind speeds or surface points).
    model
        A (rotor, model) pair of :func:`~rotoropt.runs.model.build_model` for this problem
        to reuse (a study's per-process cache), so that its built schedule problem is
        re-solved rather than built again.

    Returns
    -------
    ScheduleOutcome
        ``status`` is ``optimal`` only if every wind speed's solve is optimal and its
        float re-analysis agrees; ``exit_code`` 0 then.

    Raises
    ------
    InputError
        Before anything is solved or written, for a bad problem file, turbine, control
        limit, wind grid or distribution (naming the problem file and the key).
    """
    t0 = time.perf_counter()
    problem = path_or_problem if isinstance(path_or_problem, Problem) else \
        load_problem(path_or_problem)
    if problem.kind not in ("schedule", "design+schedule"):
        raise InputError("not a schedule problem (kind = \"schedule\" or \"design+schedule\")",
                         source=problem.source, field="kind", value=problem.kind)
    run = ScheduleRun(problem, progress=progress, published=published, t0=t0).prepare(
        model=model)
    out = results_folder(out_dir, problem.name)
    with interrupts.handling(sigterm=False), \
            open_folder(out, force=force, field="--out" if cli else "out_dir"):
        run.solve()
        run.verify()
        return run.write(out)


def _figures(problem, rotor, model, spec, sched, free, reference, cap, surf, out, *,
             published=None) -> list[str]:
    from rotoropt.plots import schedule as sp

    others = []
    if free is not None:
        others.append(("unconstrained", free.points))
    if reference is not None:
        others.append(("reference blade", reference.points))
    name = problem.name
    sp.plot_power_curve(sched.points, out / "power_curve.png", rated_power=spec.rated_power /
                        spec.efficiency, others=others, title=f"{name}: power curve",
                        efficiency=spec.efficiency, published=published)
    om_lo, om_hi, _ = omega_limits(model, spec)
    sp.plot_speed_pitch(sched.points, out / "rotor_speed_pitch.png",
                        rpm_limits=(om_lo / RPM, om_hi / RPM),
                        pitch_limits=(spec.pitch_min_deg, spec.pitch_max_deg), others=others,
                        title=f"{name}: rotor speed and pitch schedule",
                        rotor_radius=model.rotor_radius, tip_radius=model.rotor.tip_radius,
                        max_tip_speed=spec.max_tip_speed,
                        published=published)
    sp.plot_thrust(sched.points, out / "thrust.png", cap=cap, others=others,
                   title=f"{name}: rotor thrust", published=published)
    files = ["power_curve.png", "rotor_speed_pitch.png", "thrust.png"]
    if surf is not None and surf.tsr.size >= 2 and surf.pitch_deg.size >= 2:
        what = "optimised blade" if problem.kind == "design+schedule" else "blade"
        sp.plot_cp_surface(surf, sched.points, out / "cp_surface.png",
                           title=f"{name}: $C_P$ of the {what} and the schedule's trajectory")
        files.append("cp_surface.png")
    return files
