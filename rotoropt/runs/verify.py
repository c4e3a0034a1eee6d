"""The independent checks of a design: the float re-analysis and a fresh model.

:func:`verify_design` re-solves every operating point of a SAND result with the float
bracketing solver (:func:`rotoropt.analysis.reference.solve_phi`), independently of the
NLP; :func:`check_fresh_model` analyses the optimised rotor, as a user would read it
back, with a new :class:`~rotoropt.analysis.operating.BEMTModel`. A design is
``optimal`` only when IPOPT said Solve_Succeeded *and* both agree to
:data:`~rotoropt.runs.records.CP_TOLERANCE`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.bemt import solidity
from rotoropt.nlp.records import DesignResult, OperatingSpec
from rotoropt.rotor import Rotor
from rotoropt.runs.records import CP_TOLERANCE, DesignRecord, Verification

__all__ = ["check_fresh_model", "rotor_with_design", "verify_design"]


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


def rotor_with_design(rotor: Rotor, model: BEMTModel, chord, twist_deg) -> Rotor:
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


def check_fresh_model(rec: DesignRecord, rotor: Rotor, model: BEMTModel) -> None:
    """A fresh model of the optimised rotor, analysed at the design's operating points.

    The second check of an optimum (after :func:`verify_design`): ``rec.rotor`` becomes
    the optimised rotor (:func:`rotor_with_design`), ``rec.analyses`` its fresh
    analyses. With the same polars as the NLP's model, a C_P that differs by more than
    :data:`~rotoropt.runs.records.CP_TOLERANCE` (or a station off the windmill branch)
    fails the design; with refitted polars (Reynolds number, stall delay) it is a note.
    """
    res = rec.result
    rec.rotor = rotor_with_design(rotor, model, res.chord, res.twist_deg)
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
