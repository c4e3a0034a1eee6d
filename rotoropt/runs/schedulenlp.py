"""The points of a joint schedule NLP: a schedule read off one SAND solve over all wind speeds.

The frozen-design joint schedule and the design+schedule run
(:func:`rotoropt.schedule.codesign.design_with_schedule`) give one
:class:`~rotoropt.nlp.spec.DesignResult` over every wind speed; :func:`nlp_points` turns
it into :class:`~rotoropt.schedule.optimal.SchedulePoint` records (active limits, the
thrust cap's shadow price per wind speed), :func:`verify_nlp` re-analyses every point
with the float solver, :func:`nlp_constraints` lists the binding constraints with
their AEP prices.
"""

from __future__ import annotations

import math

import numpy as np

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.nlp.records import ConstraintReport, DesignResult, OperatingSpec
from rotoropt.runs.verify import verify_design
from rotoropt.schedule.optimal import ControlSpec, SchedulePoint, control_region, omega_limits

__all__ = ["binding", "nlp_constraints", "nlp_points", "verify_nlp"]

#: Relative tolerance on Ω at its bounds (the 1e-6 tie-break holds Ω ~1e-5 inside under
#: IPOPT's barrier; as in :mod:`rotoropt.schedule.optimal`), and the pitch tolerance (rad).
_OMEGA_TOL = 1e-4
_PITCH_TOL = 1e-7


def nlp_points(model: BEMTModel, spec: ControlSpec, res: DesignResult, winds: np.ndarray,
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
            if not binding(rep):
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


def binding(rep: ConstraintReport) -> bool:
    """A constraint report whose nearest row sits at its bound (relative 1e-6) or past it.

    The NLP's report also calls a constraint active when its multiplier exceeds 1e-8,
    which the barrier's μ/slack does at a finite slack (a max_chord 7 % below its bound,
    feather-branch pitch steps of 2°); such rows have no shadow price here.
    """
    return rep.violation > 0 or abs(rep.value - rep.bound) <= 1e-6 * max(1.0, abs(rep.bound))


def nlp_constraints(d: DesignResult, scale: float) -> tuple[list[dict], list[dict]]:
    """(every binding constraint report, the same grouped by name over the wind speeds).

    The NLP's objective is Σ w_i P_i with the plain AEP weights of
    :func:`rotoropt.schedule.codesign.design_with_schedule`; ``scale`` (η × availability ×
    (1 − losses)) turns its Wh into Wh of this run's AEP.
    """
    rows, groups = [], {}
    for r in d.constraints:
        if not binding(r):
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


def verify_nlp(model: BEMTModel, res: DesignResult, pts: list[SchedulePoint]) -> dict:
    """Float re-analysis of every point of a joint NLP; a mismatch fails the point."""
    specs = [OperatingSpec(wind=p.wind, rpm=p.rpm, pitch_deg=p.pitch_deg) for p in pts]
    ver = verify_design(model, res, specs)
    for p, d in zip(pts, ver.points):
        p.verified = bool(d["all_windmill"] and d["delta_cp"] <= ver.tolerance)
        if not p.verified:
            why = ("re-analysis: a station has no windmill root" if not d["all_windmill"] else
                   f"re-analysis mismatch dCP={d['delta_cp']:.2e}")
            p.active.append(why)
            if p.status == "optimal":
                p.status = "failed"
    return ver.as_dict()
