"""Schedule and design+schedule runs: problem file → solves → re-analysis → results on disk.

:func:`run_schedule_problem` runs a ``kind = "schedule"`` or ``"design+schedule"``
problem (:mod:`rotoropt.problem.problemfile`; :func:`rotoropt.runs.design.run_problem` dispatches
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
   :meth:`ScheduleOptimizer.verify <rotoropt.schedule.optimal.ScheduleOptimizer.verify>` for
   continuation, :func:`rotoropt.runs.design.verify_design` for the NLPs), and for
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
* ``schedule.csv`` — one row per wind speed (:data:`SCHEDULE_COLUMNS`, units in the
  names); ``schedule_unconstrained.csv`` (peak shaving) and
  ``schedule_reference.csv`` (design+schedule: the reference blade on its own
  optimal schedule);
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
from rotoropt.analysis.results import RunOutcome, write_csv, write_json
from rotoropt.errors import InputError
from rotoropt.files.outfolder import open_folder
from rotoropt.nlp.spec import DesignResult, DesignVariables, OperatingSpec, SolverSettings
from rotoropt.problem.problemfile import Problem, load_problem
from rotoropt.runs import design as dsg
from rotoropt.runs.design import _progress as _say
from rotoropt.runtime import interrupts
from rotoropt.schedule.aep import HOURS_PER_YEAR, annual_energy
from rotoropt.schedule.codesign import design_with_schedule, energy_weights
from rotoropt.schedule.optimal import (
    ControlSpec,
    Schedule,
    ScheduleOptimizer,
    SchedulePoint,
    control_region,
    omega_limits,
)

__all__ = ["SCHEDULE_COLUMNS", "SCHEDULE_FILES", "ScheduleOutcome", "run_schedule_problem"]

#: Columns of ``schedule.csv`` (units in the names).
SCHEDULE_COLUMNS = ("wind_m_s", "region", "status", "rotor_speed_rpm", "pitch_deg", "tsr",
                    "tip_speed_m_s", "power_W", "aerodynamic_power_W", "electrical_power_W",
                    "thrust_N", "torque_Nm",
                    "CP", "CT", "CQ", "root_flap_moment_Nm", "active_constraints",
                    "thrust_price_W_per_N", "tip_speed_price_W_per_m_s", "aep_weight_h",
                    "verified", "iterations")
#: Files a schedule run writes (removed from the folder before a run, so none is stale).
SCHEDULE_FILES = ("schedule.csv", "schedule_unconstrained.csv", "schedule_reference.csv",
                  "Cp_Ct_Cq.txt", "power_curve.png", "rotor_speed_pitch.png", "thrust.png",
                  "cp_surface.png")
#: Relative tolerance on Ω at its bounds (the 1e-6 tie-break holds Ω ~1e-5 inside under
#: IPOPT's barrier; as in :mod:`rotoropt.schedule.optimal`), and the pitch tolerance (rad).
_OMEGA_TOL = 1e-4
_PITCH_TOL = 1e-7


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


def _rated_wind(points, spec: ControlSpec) -> tuple[float | None, float | None]:
    """(first wind speed at rated power, estimate between the grid points).

    The estimate scales the last point below rated by the cube law,
    V_r = V_{k-1} (P_rated / P_{k-1})^(1/3), kept within [V_{k-1}, V_k].
    """
    for k, p in enumerate(points):
        if "rated power" in p.active:
            if k == 0 or points[k - 1].power <= 0:
                return p.wind, p.wind
            prev = points[k - 1]
            p_rated = spec.rated_power / spec.efficiency
            est = prev.wind * (p_rated / prev.power) ** (1.0 / 3.0)
            return p.wind, float(min(max(est, prev.wind), p.wind))
    return None, None


def _worst(statuses) -> str:
    return dsg._worst(statuses)


# --------------------------------------------------------------------------- NLP points


def _nlp_points(model: BEMTModel, spec: ControlSpec, res: DesignResult, winds: np.ndarray,
                nlp_weights: np.ndarray, thrust_cap: float | None) -> list[SchedulePoint]:
    """Schedule points of a joint NLP (design+schedule or frozen design).

    Activity of Ω and θ bounds by value (the tolerances of :mod:`rotoropt.schedule.optimal`),
    of the named constraints by their reports; the thrust cap's shadow price from the
    NLP's Wh per N at the point divided by the point's weight in the NLP's objective (h)
    → W per N.
    """
    R = model.rotor_radius
    om_lo, om_hi, tip = omega_limits(model, spec)
    th_lo, th_hi = math.radians(spec.pitch_min_deg), math.radians(spec.pitch_max_deg)
    reports = {}
    for rep in res.constraints:
        if rep.name.endswith("]") and "[point " in rep.name:
            base, k = rep.name[:-1].rsplit(" [point ", 1)
            reports.setdefault(int(k), []).append((base, rep))
        elif "[" in rep.name and "→" in rep.name:  # feather branch [k→k+1]
            base, pair = rep.name[:-1].rsplit(" [", 1)
            reports.setdefault(int(pair.split("→")[1]), []).append((base, rep))
    pts = []
    for k, V in enumerate(np.asarray(winds, float)):
        om = float(res.rpm[k]) * RPM
        th = math.radians(float(res.pitch_deg[k]))
        P, T = float(res.power[k]), float(res.thrust[k])
        active = []
        if om <= om_lo + _OMEGA_TOL * om_hi:
            active.append("min rotor speed")
        if om >= om_hi * (1 - _OMEGA_TOL):
            active.append("tip speed" if tip else "max rotor speed")
        if th <= th_lo + _PITCH_TOL:
            active.append("min pitch")
        if th >= th_hi - _PITCH_TOL:
            active.append("max pitch")
        price = 0.0
        for base, rep in reports.get(k, []):
            if not _binding(rep):
                continue
            if base == "rated power":
                active.append("rated power")
            elif base == "thrust cap":
                active.append("thrust cap")
                w = nlp_weights[k]
                price = abs(rep.shadow_price) / w if w > 0 else 0.0
            elif base.startswith("induction safeguard"):
                active.append("induction bound")
            else:
                active.append(base)
        pts.append(SchedulePoint(
            wind=float(V), status=res.status, solver_status=res.solver_status,
            iterations=res.iterations, rpm=om / RPM, pitch_deg=math.degrees(th),
            tsr=om * R / V, tip_speed=om * model.rotor.tip_radius, power=P, thrust=T,
            torque=P / om if om else 0.0,
            cp=float(res.cp[k]), ct=float(res.ct[k]),
            cq=float(model.coefficients(P, T, P / om, V)[2]) if om else 0.0,
            root_flap_moment=float(res.root_flap_moment[k]), region=control_region(active),
            active=active, thrust_price=price if thrust_cap is not None else 0.0,
            phi=np.asarray(res.phi[k], float) if k < len(res.phi) else None))
    return pts


def _binding(rep) -> bool:
    """A constraint report whose nearest row sits at its bound (relative 1e-6) or past it.

    The NLP's report also calls a constraint active when its multiplier exceeds 1e-8,
    which the barrier's μ/slack does at a finite slack (a max_chord 7 % below its bound,
    feather-branch pitch steps of 2°); such rows have no shadow price here.
    """
    return rep.violation > 0 or abs(rep.value - rep.bound) <= 1e-6 * max(1.0, abs(rep.bound))


def _nlp_constraints(d: DesignResult, scale: float) -> tuple[list[dict], list[dict]]:
    """(every binding constraint report, the same grouped by name over the wind speeds).

    The NLP's objective is Σ w_i P_i with the plain AEP weights of
    :func:`rotoropt.schedule.codesign.design_with_schedule`; ``scale`` (η × availability ×
    (1 − losses)) turns its Wh into Wh of this run's AEP.
    """
    rows, groups = [], {}
    for r in d.constraints:
        if not _binding(r):
            continue
        price = r.shadow_price * scale if d.status == "optimal" else 0.0
        rows.append(dict(r.as_dict(), shadow_price=price,
                         description=f"{r.name}: {price:.4g} {r.unit}"))
        base = r.name.split(" [", 1)[0]
        g = groups.setdefault(base, {"name": base, "kind": r.kind, "rows": 0,
                                     "shadow_price": 0.0, "shadow_price_unit": r.unit})
        g["rows"] += 1
        g["shadow_price"] += price
    return rows, list(groups.values())


def _verify_nlp(model: BEMTModel, res: DesignResult, pts: list[SchedulePoint]) -> dict:
    """Float re-analysis of every point of a joint NLP; a mismatch fails the point."""
    specs = [OperatingSpec(wind=p.wind, rpm=p.rpm, pitch_deg=p.pitch_deg) for p in pts]
    ver = dsg.verify_design(model, res, specs)
    for p, d in zip(pts, ver.points):
        p.verified = bool(d["all_windmill"] and d["delta_cp"] <= ver.tolerance)
        if not p.verified:
            why = ("re-analysis: a station has no windmill root" if not d["all_windmill"] else
                   f"re-analysis mismatch dCP={d['delta_cp']:.2e}")
            p.active.append(why)
            if p.status == "optimal":
                p.status = "failed"
    return ver.as_dict()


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


# --------------------------------------------------------------------------- records


def _aep(points, winds, dist, problem: Problem, spec: ControlSpec) -> float:
    e = problem.energy
    P = np.array([p.power for p in points], float) * spec.efficiency
    return float(annual_energy(winds, P, dist, availability=e.availability, losses=e.losses))


def _weights(winds, dist, problem: Problem, spec: ControlSpec) -> np.ndarray:
    """∂AEP/∂P_i (h) of the aerodynamic power (η, availability and losses included)."""
    e = problem.energy

    def energy(V, P, d):
        return annual_energy(V, np.asarray(P) * spec.efficiency, d,
                             availability=e.availability, losses=e.losses)
    return energy_weights(winds, dist, energy)


def _schedule_record(points, winds, weights, dist, problem, spec, thrust_cap) -> dict:
    """AEP, rated wind speed, peak thrust and shadow prices of one schedule."""
    aep = _aep(points, winds, dist, problem, spec)
    rated, rated_est = _rated_wind(points, spec)
    T = np.array([p.thrust for p in points])
    k = int(np.argmax(T))
    tp = np.array([p.thrust_price for p in points])
    sp = np.array([p.tip_speed_price for p in points])
    statuses = [p.status for p in points]
    return {
        "status": "optimal" if all(s == "optimal" for s in statuses) else _worst(statuses),
        "aep_Wh": aep, "aep_GWh": aep / 1e9,
        "capacity_factor": aep / (spec.rated_power * HOURS_PER_YEAR),
        "rated_wind_speed_m_s": rated, "rated_wind_speed_estimate_m_s": rated_est,
        "max_thrust_N": float(T[k]), "max_thrust_wind_m_s": float(points[k].wind),
        "thrust_cap_N": thrust_cap,
        "shadow_prices": {
            "thrust_cap": {
                "per_wind_W_per_N": tp.tolist(),
                "aep_Wh_per_N": float(np.sum(tp * weights)) if thrust_cap is not None else None,
                "meaning": "power (W) at each wind speed, and annual energy (Wh), per N of "
                           "thrust cap",
            },
            "tip_speed": {
                "per_wind_W_per_m_s": sp.tolist(),
                "aep_Wh_per_m_s": float(np.sum(sp * weights)),
                "meaning": "power (W) and annual energy (Wh) per m/s of allowed tip speed "
                           "(the binding upper rotor-speed limit, Omega_max R)",
            },
        },
    }


def _point_dict(p: SchedulePoint, w: float, eff: float) -> dict:
    d = p.row()
    d.update({"solver_status": p.solver_status, "verified": p.verified,
              "active_constraints": list(p.active), "aerodynamic_power_W": p.power,
              "electrical_power_W": p.power * eff,
              "thrust_price_W_per_N": p.thrust_price,
              "tip_speed_price_W_per_m_s": p.tip_speed_price, "aep_weight_h": float(w)})
    return d


def _csv_rows(points, weights, eff: float):
    rows = []
    for p, w in zip(points, weights):
        r = p.row()
        r.update({"aerodynamic_power_W": p.power, "electrical_power_W": p.power * eff,
                  "thrust_price_W_per_N": p.thrust_price,
                  "tip_speed_price_W_per_m_s": p.tip_speed_price, "aep_weight_h": float(w),
                  "verified": "yes" if p.verified else "no"})
        rows.append([r[c] for c in SCHEDULE_COLUMNS])
    return rows


def _spec_dict(spec: ControlSpec, origin: dict) -> dict:
    d = {k: getattr(spec, k) for k in spec.__dataclass_fields__}
    d["source_of_values"] = {k: origin.get(k, "default") for k in spec.__dataclass_fields__}
    return d


# --------------------------------------------------------------------------- the run


def _prepare(problem: Problem):
    """Rotor, model, control, wind speeds, distribution: all input errors, before a solve."""
    rotor, model, _ = dsg._prepare(problem)
    info = {**rotor.info, "control": rotor.control}  # the control section beside the metadata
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
        _say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x "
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
        _say(progress, f"joint NLP without thrust cap ({winds.size} wind speeds)")
        r0 = _joint_solve(model, _cap_spec(spec, None), winds, dist, frozen, [], problem)
        free, _ = _schedule_of(model, spec, r0, winds, weights, None)
        cap = spec.peak_shaving * float(np.max([p.thrust for p in free.points]))
        _say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x peak = {cap:.6g} N")
    _say(progress, f"joint NLP ({winds.size} wind speeds, continuation start)")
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
    pts = _nlp_points(model, spec, res.design, winds, res.weights, cap)
    ver = _verify_nlp(model, res.design, pts)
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
            _say(progress, f"peak shaving: thrust cap {spec.peak_shaving:g} x the reference "
                           f"blade's peak = {cap:.6g} N")
    cons = _reference_bounds(problem, model, ref_free)
    _say(progress, f"design+schedule NLP ({winds.size} wind speeds, chord "
                   f"{problem.design.chord_points} + twist {problem.design.twist_points} "
                   "control points)")
    res = _joint_solve(model, _cap_spec(spec, cap), winds, dist, problem.design, cons, problem)
    d = res.design
    sched, ver = _schedule_of(model, spec, res, winds, weights, cap)
    if d.message:
        messages.append(d.message)
    return sched, ref_free, cap, res, ver


def _blade_outputs(problem, rotor, model, spec, sched, reference, res, weights, out, messages):
    """The design run's blade files at two wind speeds; the fresh-model check."""
    d = res.design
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
    sub = replace(d, rpm=d.rpm[ks], pitch_deg=d.pitch_deg[ks], cp=d.cp[ks],
                  phi=[d.phi[k] for k in ks])
    specs = [OperatingSpec(wind=sched.points[k].wind, rpm=float(d.rpm[k]),
                           pitch_deg=float(d.pitch_deg[k])) for k in ks]
    refs = [model.solve(reference.points[k].wind, reference.points[k].rpm,
                        reference.points[k].pitch_deg) for k in ks]
    rec = dsg.DesignRecord(label="design", point_indices=list(range(len(ks))), points=specs,
                           constraints=[], status=_status_of(sched), result=sub,
                           reference=refs)
    dsg._analyse_optimum(rec, rotor, model)
    messages.extend(rec.messages)
    if rec.status == "failed":
        for k in ks:
            p = sched.points[k]
            if p.status == "optimal":
                p.status = "failed"
                p.active.append("fresh-model analysis mismatch")
    labelled = replace(problem, point_names=tuple(labels))
    if rec.status in ("optimal", "acceptable"):
        dsg._write_design(rec, labelled, rotor, model, out)
    return rec, labels


def _status_of(s: Schedule) -> str:
    st = [p.status for p in s.points]
    return "optimal" if all(x == "optimal" for x in st) else _worst(st)


def run_schedule_problem(path_or_problem: str | os.PathLike[str] | Problem,
                         out_dir: str | os.PathLike[str] | None = None, *,
                         progress: Callable[[str], None] | None = None,
                         published=None, force: bool = False,
                         cli: bool = False) -> ScheduleOutcome:
    """Run a schedule or design+schedule problem end to end and write its results.

    Parameters
    ----------
    path_or_problem
        A problem file (``kind = "schedule"`` or ``"design+schedule"``) or a checked
        :class:`~rotoropt.problem.problemfile.Problem`.
    out_dir
        Results folder; default ``results/<name>``, opened by
        :func:`rotoropt.files.outfolder.open_folder` (one writer; other files refused unless
        ``force``; ``cli`` names it ``--out`` in errors).
    progress
        Optional callable receiving one line of text per step (and about ten lines per
        sweep of wind speeds or surface points).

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
    _say(progress, f"{problem.name}: loading {problem.turbine}")
    rotor, model, spec, origin, winds, dist, messages = _prepare(problem)
    weights = _weights(winds, dist, problem, spec)

    out = Path(out_dir) if out_dir is not None else Path("results") / problem.name
    with interrupts.handling(sigterm=False), \
            open_folder(out, force=force, field="--out" if cli else "out_dir"):
        return _solve_and_write(problem, rotor, model, spec, origin, winds, dist, messages,
                                weights, out, progress, t0, published)


def _solve_and_write(problem, rotor, model, spec, origin, winds, dist, messages, weights, out,
                     progress, t0, published=None) -> ScheduleOutcome:

    mode = "design+schedule" if problem.kind == "design+schedule" else problem.schedule_mode
    what = "design and schedule" if mode == "design+schedule" else f"{mode} schedule"
    _say(progress, f"{problem.name}: {what} over {winds.size} wind speeds "
                   f"({winds[0]:g}..{winds[-1]:g} m/s), {model.stations.s.size} inflow angles "
                   f"per point ({int(model.interior.sum())} stations x {model.n_sectors} "
                   "sectors)")
    free = reference = codesign = verification = None
    t_solve = time.perf_counter()
    if problem.kind == "schedule" and problem.schedule_mode == "continuation":
        sched, free, cap = _continuation(model, spec, winds, problem, progress)
    elif problem.kind == "schedule":
        sched, free, cap, codesign, verification = _joint(model, spec, winds, dist, weights,
                                                          problem, progress)
    else:
        sched, free, cap, codesign, verification = _codesign(
            model, rotor, spec, winds, dist, weights, problem, progress, messages)
        reference = codesign.reference
    solve_time = time.perf_counter() - t_solve
    interrupts.check()  # a Ctrl-C that CasADi turned into a failed (or "optimal") solve

    files = []
    surf_model = model
    blade = labels = None
    if problem.kind == "design+schedule" and codesign.design.chord.size:
        rec, labels = _blade_outputs(problem, rotor, model, spec, sched, reference, codesign,
                                     weights, out, messages)
        files += rec.files
        blade = rec
        if rec.rotor is not None:
            surf_model = BEMTModel(rec.rotor, model.options)
    continuation_check = None
    if blade is not None and blade.rotor is not None and blade.fresh_polars_identical:
        # the optimised blade's schedule by continuation: a check of the joint schedule and
        # the source of its tip-speed prices
        check = _run(_optimizer(surf_model, _cap_spec(spec, cap), problem), winds, progress,
                     "optimised blade, continuation check", cap)
        aep_c = _aep(check.points, winds, dist, problem, spec)
        aep_j = _aep(sched.points, winds, dist, problem, spec)
        continuation_check = {"status": _status_of(check), "aep_Wh": aep_c,
                              "relative_difference_to_joint": aep_c / aep_j - 1.0}
        for p, c in zip(sched.points, check.points):
            if abs(p.rpm - c.rpm) <= 1e-5 * max(1.0, c.rpm):
                p.tip_speed_price = c.tip_speed_price
        if aep_c > aep_j * (1 + 1e-6):
            messages.append(f"the continuation schedule of the optimised blade gives "
                            f"{aep_c / 1e9:.6f} GWh, more than the joint NLP's "
                            f"{aep_j / 1e9:.6f} GWh: the joint schedule is a local optimum")

    # the C_P / C_T / C_Q surface of the blade the schedule runs, and the ROSCO table
    surf = None
    sp = problem.surface
    if sp.enabled:
        _say(progress, f"C_P surface: {len(sp.tsr)} x {len(sp.pitch_deg)} points at "
                       f"{sp.wind:g} m/s")
        surf = surface(surf_model, np.array(sp.tsr), np.array(sp.pitch_deg), sp.wind,
                       progress=_counter(progress, "C_P surface", "points"))
        from rotoropt.formats.rosco import surface_to_rosco

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            surface_to_rosco(surf, out / "Cp_Ct_Cq.txt", title=rotor.name)
        messages.extend(f"Cp_Ct_Cq.txt: {w.message}" for w in caught)
        files.append("Cp_Ct_Cq.txt")

    eff = spec.efficiency
    write_csv(out / "schedule.csv", list(SCHEDULE_COLUMNS), _csv_rows(sched.points, weights, eff))
    files.append("schedule.csv")
    if free is not None:
        write_csv(out / "schedule_unconstrained.csv", list(SCHEDULE_COLUMNS),
                  _csv_rows(free.points, weights, eff))
        files.append("schedule_unconstrained.csv")
    if reference is not None:
        write_csv(out / "schedule_reference.csv", list(SCHEDULE_COLUMNS),
                  _csv_rows(reference.points, weights, eff))
        files.append("schedule_reference.csv")
    unsafe = None
    if problem.kind == "design+schedule" and spec.a_max is not None:
        # the design safeguard a <= a_max binds on the reference blade too; a fixed blade is
        # scheduled without it (iea15_pitch_schedule.toml): that baseline shows how much of
        # the gain is the design relieving a bound the reference blade does not need
        unsafe = _run(_optimizer(model, replace(_cap_spec(spec, cap), a_max=None), problem),
                      winds, progress, "reference blade without the induction safeguard", cap)

    if problem.figures:
        files += _figures(problem, rotor, model, spec, sched, free, reference, cap, surf, out,
                          published=published)

    summary = _summary(problem, rotor, model, spec, origin, winds, dist, weights, sched, free,
                       reference, cap, codesign, verification, (blade, labels),
                       continuation_check, surf, messages, solve_time, time.perf_counter() - t0)
    if unsafe is not None:
        rec_u = _schedule_record(unsafe.points, winds, weights, dist, problem, spec, cap)
        rec_u["what"] = ("the reference blade on its own optimal schedule without the induction "
                         "safeguard a <= a_max (as a fixed blade is scheduled)")
        summary["reference_without_a_max"] = rec_u
        summary["aep_gain_over_reference_without_a_max"] = \
            summary["aep_Wh"] / rec_u["aep_Wh"] - 1.0
        if _status_of(unsafe) != "optimal":
            summary["messages"].append("the reference blade's schedule without the induction "
                                       f"safeguard ended {_status_of(unsafe)}")
    summary["files"] = ["summary.json"] + files
    write_json(out / "summary.json", summary)
    return ScheduleOutcome(problem=problem, out_dir=out, status=summary["status"],
                           summary=summary, schedule=sched, unconstrained=free,
                           reference=reference, messages=summary["messages"])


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


# --------------------------------------------------------------------------- summary


def _summary(problem, rotor, model, spec, origin, winds, dist, weights, sched, free, reference,
             cap, codesign, verification, blade_labels, continuation_check, surf, messages,
             solve_time, elapsed) -> dict:
    blade, labels = blade_labels
    m = problem.model
    eff = spec.efficiency
    info = rotor.info if isinstance(rotor.info, dict) else {}
    rec = _schedule_record(sched.points, winds, weights, dist, problem, spec, cap)
    status = rec["status"]
    mode = "joint" if problem.kind == "design+schedule" else problem.schedule_mode
    top = {
        "problem": problem.name, "description": problem.description,
        "problem_file": Path(problem.source).name, "kind": problem.kind,
        "schedule_mode": mode, "turbine": problem.turbine, "rotor": rotor.name,
        "rotor_radius_m": model.rotor_radius, "n_stations": rotor.blade.n_stations,
        "n_sectors": model.n_sectors,
        "model": {**{k: getattr(m, k) for k in m.__dataclass_fields__},
                  "n_sectors_used": model.n_sectors, "description": m.describe()},
        "control": _spec_dict(spec, origin),
        "wind_speeds_m_s": winds.tolist(),
        "distribution": problem.energy.describe(info),
        "status": status,
        "n_points": len(sched.points),
        "n_optimal": sum(p.status == "optimal" for p in sched.points),
        "solve_time_s": solve_time, "wall_time_s": elapsed,
    }
    top.update(rec)
    top["aep_weights_h"] = weights.tolist()
    top["thrust_cap_source"] = (
        None if cap is None else "given" if spec.peak_shaving is None else
        f"peak_shaving {spec.peak_shaving:g} x the unconstrained peak thrust"
        + (" of the reference blade" if problem.kind == "design+schedule" else ""))
    top["points"] = [_point_dict(p, w, eff) for p, w in zip(sched.points, weights)]
    if free is not None:
        fr = _schedule_record(free.points, winds, weights, dist, problem, spec, None)
        fr.pop("shadow_prices")
        fr["what"] = ("the reference blade's schedule without thrust cap"
                      if problem.kind == "design+schedule" else "the schedule without thrust cap")
        top["unconstrained"] = fr
        top["aep_change_from_unconstrained"] = rec["aep_Wh"] / fr["aep_Wh"] - 1.0
        if problem.kind != "design+schedule" and fr["status"] != "optimal":
            top["status"] = _worst([status, fr["status"]])
            messages.append("the unconstrained schedule that sets the peak-shaving cap is "
                            "not optimal at every wind speed")
    if codesign is not None:
        d = codesign.design
        nlp = {"status": d.status, "solver_status": d.solver_status, "iterations": d.iterations,
               "solve_time_s": d.solve_time, "objective_Wh": d.objective,
               "verification": verification}
        scale = float(np.sum(weights) / np.sum(codesign.weights))
        nlp["binding_constraints"], nlp["binding_summary"] = _nlp_constraints(d, scale)
        nlp["shadow_price_note"] = ("Wh of this run's AEP (efficiency, availability and "
                                    "losses applied) per unit of each bound")
        if d.message:
            nlp["message"] = d.message
        top["nlp"] = nlp
        cont = codesign.reference
        aep_cont = _aep(cont.points, winds, dist, problem, spec)
        if problem.kind == "schedule":
            top["continuation_aep_Wh"] = aep_cont
            top["joint_vs_continuation"] = rec["aep_Wh"] / aep_cont - 1.0
        if d.status != "optimal":
            top["status"] = _worst([top["status"], d.status])
    if reference is not None:
        ref = _schedule_record(reference.points, winds, weights, dist, problem, spec, cap)
        ref["what"] = "the reference blade on its own optimal schedule (continuation)"
        top["reference"] = ref
        top["aep_gain_over_reference"] = rec["aep_Wh"] / ref["aep_Wh"] - 1.0
    if blade is not None:
        res = codesign.design
        top["design"] = {
            "status": blade.status, "chord_m": res.chord, "twist_deg": res.twist_deg,
            "chord_points": problem.design.chord_points,
            "twist_points": problem.design.twist_points,
            "blade_files_at": [{"wind_m_s": sp.wind, "label": n} for sp, n in
                               zip(blade.points, labels or ())],
            "fresh_polars_identical": blade.fresh_polars_identical,
            "fresh_model_cp": [r.cp for r in blade.analyses],
        }
        if blade.status not in ("optimal",):
            top["status"] = _worst([top["status"], blade.status])
    if continuation_check is not None:
        top["continuation_check"] = continuation_check
    if surf is not None:
        ok = np.asarray(surf.converged, bool)
        cp = np.where(ok, surf.cp, -np.inf)
        i, j = np.unravel_index(int(np.argmax(cp)), cp.shape)
        top["surface"] = {"wind_m_s": surf.wind, "n_tsr": int(surf.tsr.size),
                          "n_pitch": int(surf.pitch_deg.size),
                          "not_converged": int(ok.size - ok.sum()),
                          "cp_max": float(surf.cp[i, j]), "tsr_at_cp_max": float(surf.tsr[i]),
                          "pitch_deg_at_cp_max": float(surf.pitch_deg[j]),
                          "solve_time_s": surf.solve_time}
    bad = [p for p in sched.points if p.status != "optimal"]
    for p in bad:
        messages.append(f"V = {p.wind:g} m/s: {p.status} ({p.solver_status}; "
                        f"{'; '.join(a for a in p.active if 're-analysis' in a) or 'see points'})")
    top["messages"] = list(messages)
    return dsg._finite(top)


def describe_schedule_summary(s: dict) -> str:
    """The short text summary of a schedule run (what the command line prints)."""
    lines = [f"{s['problem']}: {s['status']} ({s['kind']}, {s['schedule_mode']}, "
             f"{s['n_optimal']}/{s['n_points']} wind speeds optimal and re-analysed, "
             f"{s['solve_time_s']:.1f} s solve, {s['wall_time_s']:.1f} s in all)"]
    dist = s["distribution"]["text"]
    lines.append(f"  AEP {s['aep_GWh']:.4f} GWh ({dist}; capacity factor "
                 f"{100 * s['capacity_factor']:.1f} %)")
    if s.get("rated_wind_speed_m_s") is not None:
        lines.append(f"  rated power from {s['rated_wind_speed_m_s']:g} m/s on the grid "
                     f"(about {s['rated_wind_speed_estimate_m_s']:.2f} m/s)")
    else:
        lines.append("  rated power is not reached")
    lines.append(f"  max thrust {s['max_thrust_N'] / 1e6:.4f} MN at "
                 f"{s['max_thrust_wind_m_s']:g} m/s")
    prices = s["shadow_prices"]
    if s.get("thrust_cap_N") is not None:
        tp = prices["thrust_cap"]
        act = [(v, w) for v, w in zip(tp["per_wind_W_per_N"], s["wind_speeds_m_s"]) if v]
        peak = max(act) if act else (0.0, None)
        lines.append(f"  thrust cap {s['thrust_cap_N'] / 1e6:.4f} MN ({s['thrust_cap_source']}):"
                     f" active at {len(act)} wind speed(s); shadow price "
                     f"{tp['aep_Wh_per_N']:.4g} Wh of AEP per N"
                     + (f", up to {peak[0]:.4g} W per N at {peak[1]:g} m/s" if act else ""))
    if "unconstrained" in s:
        u = s["unconstrained"]
        lines.append(f"  without the cap: AEP {u['aep_GWh']:.4f} GWh, max thrust "
                     f"{u['max_thrust_N'] / 1e6:.4f} MN; the cap costs "
                     f"{-100 * s['aep_change_from_unconstrained']:.3f} % of AEP")
    tip = prices["tip_speed"]
    act = [(v, w) for v, w in zip(tip["per_wind_W_per_m_s"], s["wind_speeds_m_s"]) if v]
    if act:
        peak = max(act)
        lines.append(f"  rotor-speed/tip-speed limit: {tip['aep_Wh_per_m_s']:.4g} Wh of AEP per "
                     f"m/s of tip speed (up to {peak[0]:.4g} W per m/s at {peak[1]:g} m/s)")
    elif any(a in ("max rotor speed", "tip speed") for p in s["points"]
             for a in p["active_constraints"]):
        lines.append("  rotor-speed/tip-speed limit: shadow price 0 (it binds only where the "
                     "power is rated)")
    if "joint_vs_continuation" in s:
        lines.append(f"  joint NLP vs continuation: AEP differs by "
                     f"{100 * s['joint_vs_continuation']:.2e} %")
    if "reference" in s:
        r = s["reference"]
        lines.append(f"  reference blade on its own optimal schedule: AEP {r['aep_GWh']:.4f} GWh"
                     f"; the design gains {100 * s['aep_gain_over_reference']:.3f} %"
                     + (" (same problem, a <= a_max on both)"
                        if "reference_without_a_max" in s else ""))
    if "reference_without_a_max" in s:
        r = s["reference_without_a_max"]
        lines.append(f"  reference blade scheduled without a <= a_max: AEP {r['aep_GWh']:.4f} GWh"
                     f"; the design gains {100 * s['aep_gain_over_reference_without_a_max']:.3f}"
                     " %")
    if "nlp" in s:
        n = s["nlp"]
        parts = [f"{g['name']} ({g['rows']} row{'s' if g['rows'] > 1 else ''}: "
                 f"{g['shadow_price']:.4g} {g['shadow_price_unit']})"
                 for g in n.get("binding_summary", [])]
        lines.append(f"  NLP: {n['solver_status']}, {n['iterations']} iterations, "
                     f"{n['solve_time_s']:.1f} s; binding: " + ("; ".join(parts) or "none"))
    if "continuation_check" in s:
        c = s["continuation_check"]
        lines.append(f"  optimised blade re-scheduled by continuation: {c['status']}, AEP "
                     f"differs by {100 * c['relative_difference_to_joint']:.2e} %")
    for msg in s.get("messages", []):
        lines.append(f"  note: {msg}")
    return "\n".join(lines)
