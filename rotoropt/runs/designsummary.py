"""What a design run reports: the ``summary.json`` record and its text for the terminal.

:func:`run_summary` builds the summary of a run's designs (points, the reference
blade at the same points, each constraint's value, bound, activity and shadow price
in words, the verification); :func:`describe_summary` gives the few lines the command
line prints. :func:`satisfied` and :func:`bound_source` are shared with the study's
point records (:mod:`rotoropt.study.points`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.results import OperatingPointResult
from rotoropt.files.jsonsafe import json_safe
from rotoropt.nlp.records import ConstraintReport, DesignResult, OperatingSpec
from rotoropt.problem.defaults import defaults_used
from rotoropt.problem.records import Problem
from rotoropt.rotor import Rotor
from rotoropt.runs.records import DesignRecord, worst_status

__all__ = ["bound_source", "describe_summary", "run_summary", "satisfied"]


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
            c["satisfied"] = satisfied(rep)
            c["bound_source"] = bound_source(rec.bound_notes, rep.name)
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


def satisfied(rep: ConstraintReport) -> bool:
    """The constraint's worst row lies within a relative 1e-6 of its bound."""
    return rep.violation <= 1e-6 * max(1.0, abs(rep.bound))


def bound_source(notes: Mapping[str, str], name: str) -> str:
    """Where the bound of constraint report ``name`` came from (``given`` by default).

    ``notes`` are the constraint names' notes of
    :meth:`rotoropt.runs.design.DesignRun.constraints`; a report of one row of a
    constraint is named ``<name> [<row>]``.
    """
    return next((v for k, v in notes.items() if name == k or name.startswith(k + " [")),
                "given")


def run_summary(problem: Problem, rotor: Rotor, model: BEMTModel, records: list[DesignRecord],
                out_dir: Path, elapsed: float, messages: list[str]) -> dict:
    """The run's ``summary.json`` (JSON-safe): the problem, the model, every design."""
    designs = [_design_summary(r, problem, model, out_dir) for r in records]
    status = worst_status(r.status for r in records)
    first = designs[0]
    m = problem.model
    top = {
        "problem": problem.name,
        "description": problem.description,
        "problem_file": Path(problem.source).name,
        "turbine": problem.turbine,
        "rotor": rotor.name,
        "defaults_used": defaults_used(problem, rotor),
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
    return json_safe(top)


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
    lines += [f"  default: {d}" for d in summary.get("defaults_used", [])]
    for msg in summary.get("messages", []):
        lines.append(f"  note: {msg}")
    return "\n".join(lines)
