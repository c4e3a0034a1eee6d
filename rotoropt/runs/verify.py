"""The independent checks of a design: the float re-analysis and a fresh model.

:func:`verify_design` re-solves every operating point of a SAND result with the float
solver (:func:`float_reanalysis`: one batched float Newton, each root proven the one
bracketing finds, the rest bracketed), independently of the NLP; :func:`check_fresh_model`
analyses the optimised rotor, as a user would read it back, with a new
:class:`~rotoropt.analysis.operating.BEMTModel`. A design is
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

__all__ = ["check_fresh_model", "float_reanalysis", "rotor_with_design", "verify_design"]


def _station_data(model: BEMTModel, chord: np.ndarray, twist_deg: np.ndarray):
    """The model's station record with the interior chord/twist replaced (all sectors)."""
    st = model.stations
    nsec = model.n_sectors
    c = np.tile(np.asarray(chord, float), nsec)
    t = np.tile(np.radians(np.asarray(twist_deg, float)), nsec)
    return replace(st, chord=c, twist=t, sigma=solidity(st.B, c, st.s))


def float_reanalysis(model: BEMTModel, points: list[tuple[float, float, float]],
                     st=None, guess: list[np.ndarray] | None = None
                     ) -> tuple[list[np.ndarray], list[int]]:
    """The float roots of several operating points (V m/s, Ω rad/s, θ rad), in one batch.

    Independently of CasADi: every (point, station) φ at once by the float Newton of
    :func:`rotoropt.analysis.reference.newton_phi` from ``guess`` (per point; default the
    a = 1/3 inflow; a design's check starts from the NLP's φ, which saves the iterations
    but proves nothing by itself), each root accepted only when its float residual is
    below ``residual_tol`` and :func:`rotoropt.analysis.reference.largest_root_check`
    proves it the largest-φ windmill
    root on the bracketing solver's grid; every other station is bracketed by
    :func:`rotoropt.analysis.reference.solve_phi`. So the roots are those bracketing alone
    finds (to its tolerance), at the cost of a vectorised Newton. ``st`` replaces the
    model's station data (a designed blade). Returns per point φ and the number of its
    stations without a windmill root.
    """
    if not points:
        return [], []
    ctxs = [model.numeric_context(V, om, th, st=st) for V, om, th in points]
    m = ctxs[0].size
    k = len(ctxs)
    ctx = replace(ctxs[0].subset(np.tile(np.arange(m), k)),
                  vx=np.concatenate([c.vx for c in ctxs]), vy=np.concatenate([c.vy for c in ctxs]),
                  pitch=np.repeat(np.array([float(c.pitch) for c in ctxs]), m))
    tol = model.options.residual_tol
    g = None
    if guess is not None:
        g = np.concatenate([np.asarray(x, float).ravel() for x in guess])
        g = g if g.size == ctx.size else None
    # per station (one unknown per "point"): Newton, then the largest-root proof
    phi, ok = reference.batch_roots(ctx, g, 1, prefix=None, residual_tol=tol, tol=10 * tol)
    phi = phi.copy()
    windmill = ok.copy()
    if not ok.all():
        bad = np.flatnonzero(~ok)
        ref = reference.solve_phi(ctx.subset(bad))
        phi[bad] = ref.phi
        windmill[bad] = ref.region == reference.WINDMILL
    return list(phi.reshape(k, m)), [int(np.sum(~w)) for w in windmill.reshape(k, m)]


def verify_design(model: BEMTModel, result: DesignResult, points: list[OperatingSpec], *,
                  tol: float = CP_TOLERANCE) -> Verification:
    """Re-solve the design's operating points with the float solver, all in one batch.

    With the optimised chord and twist in the model's stations, :func:`float_reanalysis`
    finds every φ of every point independently of the NLP (the roots bracketing finds);
    the rotor totals at that φ (the model's ``totals_function``, same polars and
    quadrature) give C_P(float). The check compares it with the NLP's reported
    C_P and with the C_P of the NLP's own φ; it fails if either differs by more
    than ``tol`` or a station has no windmill root.
    """
    if result.chord.size == 0:
        return Verification(False, float("nan"), message="no design to verify")
    st = _station_data(model, result.chord, result.twist_deg)
    ops = [(sp.wind, float(result.rpm[k]) * RPM, math.radians(float(result.pitch_deg[k])))
           for k, sp in enumerate(points)]
    # Newton from the NLP's φ (one or two iterations); the proof of the branch and the
    # bracketing of what fails it do not depend on where it started
    phis, n_bad = float_reanalysis(model, ops, st, guess=[np.asarray(p, float)
                                                          for p in result.phi])
    per_point = []
    worst = 0.0
    problems = []
    for k, (V, omega, pitch) in enumerate(ops):
        phi_float, windmill = phis[k], n_bad[k] == 0
        p = model.parameters(V, omega, pitch, result.chord, np.radians(result.twist_deg))
        P_float = float(model.totals_function.call({"phi": phi_float, "p": p})["power"])
        phi_nlp = np.asarray(result.phi[k], float)
        P_nlp_phi = float(model.totals_function.call({"phi": phi_nlp, "p": p})["power"])
        cp_float = float(model.coefficients(P_float, 0.0, 0.0, V)[0])
        cp_phi = float(model.coefficients(P_nlp_phi, 0.0, 0.0, V)[0])
        cp_nlp = float(result.cp[k])
        d = max(abs(cp_nlp - cp_float), abs(cp_phi - cp_float))
        if not np.isfinite(d):
            d = float("inf")
        worst = max(worst, d)
        dphi = float(np.max(np.abs(phi_nlp - phi_float)))
        per_point.append({"cp_nlp": cp_nlp, "cp_float": cp_float, "cp_at_nlp_phi": cp_phi,
                          "delta_cp": d, "max_delta_phi_deg": math.degrees(dphi),
                          "all_windmill": windmill})
        if not windmill:
            problems.append(f"point {k}: {n_bad[k]} station(s) without a windmill root in the "
                            "float re-analysis")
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
