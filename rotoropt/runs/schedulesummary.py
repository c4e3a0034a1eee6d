"""What a schedule run reports: AEP and shadow prices, ``schedule.csv`` rows, the summary.

:func:`schedule_record` gives the AEP, rated wind speed, peak thrust and the AEP
shadow prices of one schedule; :func:`csv_rows` the rows of ``schedule.csv``
(:data:`SCHEDULE_COLUMNS`); :func:`schedule_summary` the run's ``summary.json``;
:func:`describe_schedule_summary` its text for the terminal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotoropt.files.jsonsafe import json_safe
from rotoropt.problem.defaults import defaults_used
from rotoropt.problem.records import Problem, turbine_metadata
from rotoropt.runs.records import worst_status
from rotoropt.runs.schedulenlp import nlp_constraints
from rotoropt.schedule.aep import HOURS_PER_YEAR, annual_energy
from rotoropt.schedule.codesign import energy_weights
from rotoropt.schedule.optimal import ControlSpec, Schedule, SchedulePoint

__all__ = ["SCHEDULE_COLUMNS", "aep_weights", "annual_energy_of", "csv_rows",
           "describe_schedule_summary", "schedule_record", "schedule_summary", "status_of"]

#: Columns of ``schedule.csv`` (units in the names).
SCHEDULE_COLUMNS = ("wind_m_s", "region", "status", "rotor_speed_rpm", "pitch_deg", "tsr",
                    "tip_speed_m_s", "power_W", "aerodynamic_power_W", "electrical_power_W",
                    "thrust_N", "torque_Nm",
                    "CP", "CT", "CQ", "root_flap_moment_Nm", "active_constraints",
                    "thrust_price_W_per_N", "tip_speed_price_W_per_m_s", "aep_weight_h",
                    "verified", "iterations")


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


def annual_energy_of(points, winds, dist, problem: Problem, spec: ControlSpec) -> float:
    e = problem.energy
    P = np.array([p.power for p in points], float) * spec.efficiency
    return float(annual_energy(winds, P, dist, availability=e.availability, losses=e.losses))


def aep_weights(winds, dist, problem: Problem, spec: ControlSpec) -> np.ndarray:
    """∂AEP/∂P_i (h) of the aerodynamic power (η, availability and losses included)."""
    e = problem.energy

    def energy(V, P, d):
        return annual_energy(V, np.asarray(P) * spec.efficiency, d,
                             availability=e.availability, losses=e.losses)
    return energy_weights(winds, dist, energy)


def schedule_record(points, winds, weights, dist, problem, spec, thrust_cap) -> dict:
    """AEP, rated wind speed, peak thrust and shadow prices of one schedule."""
    aep = annual_energy_of(points, winds, dist, problem, spec)
    rated, rated_est = _rated_wind(points, spec)
    T = np.array([p.thrust for p in points])
    k = int(np.argmax(T))
    tp = np.array([p.thrust_price for p in points])
    sp = np.array([p.tip_speed_price for p in points])
    statuses = [p.status for p in points]
    return {
        "status": "optimal" if all(s == "optimal" for s in statuses) else worst_status(statuses),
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


def csv_rows(points, weights, eff: float):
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


def status_of(s: Schedule) -> str:
    st = [p.status for p in s.points]
    return "optimal" if all(x == "optimal" for x in st) else worst_status(st)


def schedule_summary(problem, rotor, model, spec, origin, winds, dist, weights, sched, free,
                     reference, cap, codesign, verification, blade_labels, continuation_check,
                     surf, messages, solve_time, elapsed) -> dict:
    """The run's ``summary.json`` record (JSON-safe; see :mod:`rotoropt.runs.schedule`)."""
    blade, labels = blade_labels
    m = problem.model
    eff = spec.efficiency
    info = turbine_metadata(rotor)
    rec = schedule_record(sched.points, winds, weights, dist, problem, spec, cap)
    status = rec["status"]
    mode = "joint" if problem.kind == "design+schedule" else problem.schedule_mode
    top = {
        "problem": problem.name, "description": problem.description,
        "problem_file": Path(problem.source).name, "kind": problem.kind,
        "schedule_mode": mode, "turbine": problem.turbine, "rotor": rotor.name,
        "defaults_used": defaults_used(problem, rotor),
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
        fr = schedule_record(free.points, winds, weights, dist, problem, spec, None)
        fr.pop("shadow_prices")
        fr["what"] = ("the reference blade's schedule without thrust cap"
                      if problem.kind == "design+schedule" else "the schedule without thrust cap")
        top["unconstrained"] = fr
        top["aep_change_from_unconstrained"] = rec["aep_Wh"] / fr["aep_Wh"] - 1.0
        if problem.kind != "design+schedule" and fr["status"] != "optimal":
            top["status"] = worst_status([status, fr["status"]])
            messages.append("the unconstrained schedule that sets the peak-shaving cap is "
                            "not optimal at every wind speed")
    if codesign is not None:
        d = codesign.design
        nlp = {"status": d.status, "solver_status": d.solver_status, "iterations": d.iterations,
               "solve_time_s": d.solve_time, "objective_Wh": d.objective,
               "verification": verification}
        scale = float(np.sum(weights) / np.sum(codesign.weights))
        nlp["binding_constraints"], nlp["binding_summary"] = nlp_constraints(d, scale)
        nlp["shadow_price_note"] = ("Wh of this run's AEP (efficiency, availability and "
                                    "losses applied) per unit of each bound")
        if d.message:
            nlp["message"] = d.message
        top["nlp"] = nlp
        cont = codesign.reference
        aep_cont = annual_energy_of(cont.points, winds, dist, problem, spec)
        if problem.kind == "schedule":
            top["continuation_aep_Wh"] = aep_cont
            top["joint_vs_continuation"] = rec["aep_Wh"] / aep_cont - 1.0
        if d.status != "optimal":
            top["status"] = worst_status([top["status"], d.status])
    if reference is not None:
        ref = schedule_record(reference.points, winds, weights, dist, problem, spec, cap)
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
            top["status"] = worst_status([top["status"], blade.status])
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
    return json_safe(top)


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
    lines += [f"  default: {d}" for d in s.get("defaults_used", [])]
    for msg in s.get("messages", []):
        lines.append(f"  note: {msg}")
    return "\n".join(lines)
