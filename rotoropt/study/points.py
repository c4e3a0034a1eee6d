"""The study's point solvers: one study point's problem solved in a worker, plain data out.

:func:`solve_study_point` is what the executors run (:mod:`rotoropt.study.executors`):
it builds the point's :class:`~rotoropt.problem.records.Problem` from its table,
solves it by the solver of its kind (:data:`POINT_SOLVERS`) and returns the
JSON-ready record stored in ``points.jsonl``. A design point is warm-started from its
neighbour's state (control points, φ, pitch, IPOPT's multipliers) through the public
steps of :class:`rotoropt.runs.design.DesignRun`; a schedule point runs
:func:`rotoropt.runs.schedule.run_schedule_problem` with figures off. CasADi objects
do not pickle, so each worker process keeps its rotors, models and unconstrained
anchor solves in a small cache (:func:`clear_cache` forgets them).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import tempfile
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from rotoropt.analysis.operating import RPM
from rotoropt.files.jsonsafe import json_safe
from rotoropt.nlp.records import DesignResult
from rotoropt.nlp.spec import SANDProblem
from rotoropt.problem.reader import problem_from_dict
from rotoropt.runs.design import DesignRun
from rotoropt.runs.designsummary import bound_source, satisfied
from rotoropt.runs.model import build_model, reference_analyses
from rotoropt.runs.records import GOOD_STATUSES
from rotoropt.runs.schedule import run_schedule_problem
from rotoropt.runs.verify import verify_design
from rotoropt.runtime import interrupts
from rotoropt.study.resolve import ResolvedProblem, numbers_key, predicted_state
from rotoropt.study.store import STORE_VERSION

__all__ = ["OBJECTIVE_UNITS", "POINT_SOLVERS", "SCHEDULE_FRONTS", "WARM_DUAL", "clear_cache",
           "PREDICT", "remember_inputs", "solve_study_point"]

#: The unit of each objective's value (the study table's objective column).
OBJECTIVE_UNITS = {"max_cp": "CP", "max_power": "W", "max_energy": "Wh", "min_thrust": "N",
                   "min_root_flap_moment": "N m", "max_aep": "Wh"}

#: Per-process cache of rotors/models and unconstrained anchor solves.
_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 8
_CACHE_LOCK = threading.Lock()
#: Continuation starts IPOPT from the neighbour's multipliers as well as its design.
WARM_DUAL = True
#: Continuation first tries the linear extrapolation of the last two neighbours
#: (:func:`rotoropt.study.resolve.extrapolated_state`).
PREDICT = True


def _cached(key, make):
    key = (threading.get_ident(), key)
    with _CACHE_LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    value = make()
    with _CACHE_LOCK:
        _CACHE[key] = value
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return value


#: What the study driver read in this process to hash the points' files: the turbines by
#: (turbine spec, stations) and the points' problems by the id of their table: a serial
#: study builds its models and problems from them instead of reading the files again
#: (replaced by every run, see :func:`remember_inputs`).
_LOADED: dict = {}
_PARSED: dict = {}


def remember_inputs(rotors: Mapping, problems: Mapping) -> None:
    """What this run read: ``{(turbine spec, n_stations): Rotor}`` and ``{id(doc): (doc,
    Problem)}`` (the last run's are forgotten)."""
    _LOADED.clear()
    _LOADED.update(rotors)
    _PARSED.clear()
    _PARSED.update(problems)


def clear_cache() -> None:
    """Forget this process's models and anchor solves (tests)."""
    with _CACHE_LOCK:
        _CACHE.clear()
    _LOADED.clear()
    _PARSED.clear()


def _initial_from_state(state: Mapping | None):
    """A DesignResult carrying only what SANDProblem's warm start reads."""
    if not state:
        return None
    z = np.array([])

    def arr(k):
        v = state.get(k)
        return None if v is None else np.asarray(v, float)

    return DesignResult(status="optimal", solver_status="", iterations=0, solve_time=0.0,
                        objective=float("nan"), chord=z, twist_deg=z,
                        pitch_deg=np.asarray(state["pitch_deg"], float), rpm=z,
                        phi=[np.asarray(p, float) for p in state["phi"]], cp=z, ct=z,
                        power=z, thrust=z, root_flap_moment=z, chord_ctrl=arr("chord_ctrl"),
                        twist_ctrl=arr("twist_ctrl"), tsr=arr("tsr"),
                        x=arr("x"), lam_x=arr("lam_x"), lam_g=arr("lam_g"),
                        structure=state.get("structure"))


def _state_of(res) -> dict:
    def lst(a):
        return None if a is None else [float(x) for x in np.asarray(a).ravel()]

    return {"chord_ctrl": lst(res.chord_ctrl), "twist_ctrl": lst(res.twist_ctrl),
            "phi": [lst(p) for p in res.phi], "pitch_deg": lst(res.pitch_deg),
            "tsr": lst(res.tsr),
            # IPOPT's multipliers: the next point starts from them too (primal-dual warm start)
            "lam_x": lst(res.lam_x), "lam_g": lst(res.lam_g), "structure": res.structure}


def _involved(res) -> tuple[list[str], list[str]]:
    """(violated, active) constraint names of a result."""
    violated = [r.name for r in res.constraints if not satisfied(r)]
    active = [r.name for r in res.constraints if r.active and r.name not in violated]
    return violated, active


def _design_point(problem, warm_state: Mapping | None, *, anchor_start: bool = True,
                  predicted: Mapping | None = None) -> dict:
    """Solve one design study point; the JSON-ready record (without index and key).

    ``warm_state``: the neighbour's warm-start state (None: start from the unconstrained
    optimum if the point has one and ``anchor_start``, else from the reference blade).
    ``predicted``: the extrapolated state of the last two neighbours (tried first).
    """
    mkey = (problem.turbine_spec, problem.n_stations, problem.model, problem.polars,
            problem.design)
    rotor_model = _cached(("model", mkey), lambda: build_model(
        problem, rotor=_LOADED.get((problem.turbine_spec, problem.n_stations))))
    specs = list(problem.points)
    # the reference blade's analyses depend on the model and the points only
    refs = _cached(("references", mkey, tuple(specs)),
                   lambda: reference_analyses(problem, rotor_model[1]))
    run = DesignRun(problem).prepare(model=rotor_model, optimise_reference=False,
                                     references=refs)
    rotor, model = run.rotor, run.model
    R = model.rotor_radius
    pts = list(range(len(specs)))
    messages: list[str] = []
    unc = None
    unc_info = None
    needs_unc = any(c.bound_from == "unconstrained" for c in problem.constraints)
    if needs_unc:
        cons0, _ = run.constraints(pts, skip_unconstrained=True)

        def anchor():
            r0 = SANDProblem(model, specs, problem.design, problem.objective, cons0,
                             problem.solver).solve()
            return r0, verify_design(model, r0, specs)

        ukey = ("anchor", mkey, tuple(specs), problem.objective, tuple(cons0), problem.solver)
        unc, ver0 = _cached(ukey, anchor)
        unc_info = {"status": unc.status, "solver_status": unc.solver_status,
                    "iterations": unc.iterations, "objective": unc.objective,
                    "CP": unc.cp, "power_W": unc.power, "thrust_N": unc.thrust,
                    "root_flap_moment_Nm": unc.root_flap_moment,
                    "verified": bool(ver0.passed)}
        if unc.status != "optimal" or not ver0.passed:
            why = unc.message or unc.solver_status
            if not ver0.passed:
                why += f"; {ver0.message}"
            return {"status": "failed", "solver_status": unc.solver_status,
                    "iterations": 0, "solve_time_s": 0.0, "build_time_s": 0.0,
                    "message": f"the unconstrained solve that sets the "
                               f"bound_fraction_of_unconstrained caps ended {unc.status} "
                               f"({why})", "violated": [], "active": [],
                    "unconstrained": unc_info}
    cons, notes = run.constraints(pts, unconstrained=unc)
    initial = _initial_from_state(warm_state)
    started = "neighbour" if initial is not None else "reference blade"
    if predicted is not None:
        # the linear extrapolation of the last two solutions; the neighbour's own state is
        # the fallback when the predicted start does not end optimal
        started = {2: "neighbours (linear extrapolation)",
                   3: "neighbours (quadratic extrapolation)"}.get(
            predicted.get("predicted_from"), "neighbours (extrapolation)")
    if initial is None and unc is not None and anchor_start:
        # the first point of a chunk: the unconstrained optimum is a closer start than the
        # reference blade (and the same in every worker)
        initial, started = unc, "unconstrained optimum"
    # one problem per model, points and constraint kinds, re-solved with each point's bounds
    # (the reference-blade start and scales are computed once; the built problem and the
    # IPOPT solver are shared anyway)
    pkey = ("problem", mkey, tuple(specs), problem.objective, problem.solver,
            numbers_key(cons))
    prob = _cached(pkey, lambda: ResolvedProblem(model, specs, problem.design, problem.objective,
                                                 cons, problem.solver).prime())
    prob = prob.with_constraints(cons)
    first = _initial_from_state(predicted) if predicted is not None else initial
    earlier: list[str] = []
    res = prob.solve(initial=first, warm_dual=WARM_DUAL)
    if res.status != "optimal" and WARM_DUAL and initial is not None:
        # the (predicted) multipliers can mislead (another active set), and a predicted
        # start can overshoot a change of the active set: the neighbour's design only
        spent = res.solve_time
        earlier = sum(_involved(res), [])
        res = prob.solve(initial=initial)
        res.solve_time += spent
        started = "neighbour"
    ver = verify_design(model, res, specs)
    status = res.status
    if res.message:
        messages.append(res.message)
    if status in GOOD_STATUSES and not ver.passed:
        status = "failed"
        messages.append(f"verification failed: {ver.message}")
    violated, active = _involved(res)
    if status not in GOOD_STATUSES:
        # a point without a result: the constraints the first attempt ran into are part of
        # the conflict too (an iterate stopped at the iteration limit may show one side only)
        active += [n for n in dict.fromkeys(earlier) if n not in violated + active]
    rec: dict[str, Any] = {
        "status": status, "solver_status": res.solver_status, "iterations": res.iterations,
        "solve_time_s": res.solve_time, "build_time_s": res.build_time,
        "objective": res.objective, "objective_unit": OBJECTIVE_UNITS[problem.objective],
        "verification": {"passed": bool(ver.passed), "delta_cp": ver.delta_cp,
                         "message": ver.message},
        "points": [{"wind_m_s": sp.wind, "tsr": float(res.rpm[k]) * RPM * R / sp.wind,
                    "rotor_speed_rpm": float(res.rpm[k]), "pitch_deg": float(res.pitch_deg[k]),
                    "CP": float(res.cp[k]), "CT": float(res.ct[k]),
                    "power_W": float(res.power[k]), "thrust_N": float(res.thrust[k]),
                    "root_flap_moment_Nm": float(res.root_flap_moment[k])}
                   for k, sp in enumerate(specs)],
        "constraints": [{**r.as_dict(), "satisfied": satisfied(r),
                         "bound_source": bound_source(notes, r.name)}
                        for r in res.constraints],
        "violated": violated, "active": active, "started_from": started,
        "message": "; ".join(messages),
        "r_m": [float(x) for x in rotor.blade.span[model.interior]],
        "chord_m": [float(x) for x in res.chord], "twist_deg": [float(x) for x in res.twist_deg],
    }
    if unc_info is not None:
        rec["unconstrained"] = unc_info
    if status in GOOD_STATUSES:
        rec["state"] = _state_of(res)
    return rec


def _schedule_point(problem, warm_state: Mapping | None, *, anchor_start: bool = True,
                    predicted: Mapping | None = None) -> dict:
    """Solve one schedule / design+schedule study point with :mod:`rotoropt.runs.schedule`.

    The run does its own continuation over the wind speeds; a study point starts it
    afresh (``warm_state`` and ``predicted`` are not used). Figures and the C_P surface are
    switched off and
    the run's files go to a temporary folder; the record keeps the AEP, the thrust cap
    and rotor-speed limit with their AEP shadow prices (Wh per N, Wh per m/s), for
    design+schedule the NLP's binding constraints, and the schedule itself.
    """
    surf = problem.surface
    p = dataclasses.replace(problem, figures=False, surface=None if surf is None else
                            dataclasses.replace(surf, enabled=False))
    t0 = time.perf_counter()
    # one model per process and model inputs: the schedule's built problem and IPOPT solver
    # are kept with it (rotoropt.nlp.sand.built_problem), so each point re-solves them
    mkey = (problem.turbine_spec, problem.n_stations, problem.model, problem.polars,
            problem.design)
    rotor_model = _cached(("model", mkey), lambda: build_model(
        problem, rotor=_LOADED.get((problem.turbine_spec, problem.n_stations))))
    with tempfile.TemporaryDirectory(prefix="rotoropt-study-") as tmp:
        o = run_schedule_problem(p, tmp, model=rotor_model)
    s = o.summary
    pts = s.get("points", [])
    status = s["status"]
    prices = s.get("shadow_prices", {})
    cons = []
    cap = s.get("thrust_cap_N")
    if cap is not None:
        tp = prices.get("thrust_cap", {})
        per = [v for v in tp.get("per_wind_W_per_N", []) if v]
        T = float(s["max_thrust_N"])
        cons.append({"name": "thrust cap", "kind": "thrust", "value": T, "bound": float(cap),
                     "active": bool(per) or T >= cap * (1 - 1e-6),
                     "violation": max(0.0, T - cap),
                     "shadow_price": (tp.get("aep_Wh_per_N") or 0.0) if status == "optimal"
                     else 0.0, "shadow_price_unit": "Wh per N",
                     "satisfied": T <= cap * (1 + 1e-6), "bound_source":
                     s.get("thrust_cap_source") or "given"})
    ctrl = s.get("control", {})
    R = float(s.get("rotor_radius_m") or 0.0)
    limits = [x for x in ((ctrl.get("rpm_max") or 0.0) * RPM * R, ctrl.get("max_tip_speed"))
              if x]
    if limits and pts:
        tip = prices.get("tip_speed", {})
        v = max(float(q.get("tip_speed_m_s") or 0.0) for q in pts)
        b = float(min(limits))
        cons.append({"name": "tip speed limit", "kind": "tip_speed", "value": v, "bound": b,
                     "active": v >= b * (1 - 1e-4),
                     "violation": max(0.0, v - b), "shadow_price":
                     (tip.get("aep_Wh_per_m_s") or 0.0) if status == "optimal" else 0.0,
                     "shadow_price_unit": "Wh per m/s", "satisfied": v <= b * (1 + 1e-6),
                     "bound_source": "rpm_max x R or max_tip_speed"})
    nlp = s.get("nlp")
    if nlp:
        for g in nlp.get("binding_summary", []):
            cons.append({"name": g["name"], "kind": g.get("kind", ""), "value": float("nan"),
                         "bound": float("nan"), "active": True, "violation": 0.0,
                         "shadow_price": g["shadow_price"],
                         "shadow_price_unit": g["shadow_price_unit"], "satisfied": True,
                         "bound_source": "given"})
    bad = [q for q in pts if q.get("status") != "optimal"]
    iters = sum(max(int(q.get("iterations") or 0), 0) for q in pts)
    if nlp:
        iters += max(int(nlp.get("iterations") or 0), 0)
    rec: dict[str, Any] = {
        "status": status,
        "solver_status": nlp["solver_status"] if nlp else
        f"{s.get('n_optimal', 0)}/{s.get('n_points', 0)} wind speeds optimal",
        "iterations": iters, "solve_time_s": float(s.get("solve_time_s") or 0.0),
        "build_time_s": 0.0, "objective": float(s["aep_Wh"]), "objective_unit": "Wh",
        "verification": {"passed": all(bool(q.get("verified")) for q in pts),
                         "delta_cp": None, "message": ""},
        "totals": {"aep_GWh": s.get("aep_GWh"), "capacity_factor": s.get("capacity_factor"),
                   "rated_wind_speed_m_s": s.get("rated_wind_speed_estimate_m_s"),
                   "max_thrust_N": s.get("max_thrust_N"),
                   "max_thrust_wind_m_s": s.get("max_thrust_wind_m_s"),
                   "max_root_flap_moment_Nm": max((float(q.get("root_flap_moment_Nm") or 0.0)
                                                   for q in pts), default=None)},
        "constraints": cons,
        "violated": [c["name"] for c in cons if c["violation"] > 1e-6 * max(1.0, c["bound"])],
        "active": [c["name"] for c in cons if c["active"]],
        "started_from": "schedule run (its own continuation over wind speeds)",
        "message": "; ".join([f"V = {q['wind_m_s']:g} m/s: {q['status']}" for q in bad]
                             + list(s.get("messages", []))),
        "schedule": {k: [q.get(k) for q in pts] for k in
                     ("wind_m_s", "power_W", "thrust_N", "rotor_speed_rpm", "pitch_deg")},
        "wall_time_inner_s": time.perf_counter() - t0,
    }
    if "unconstrained" in s:
        u = s["unconstrained"]
        rec["unconstrained"] = {"status": u.get("status"), "objective": u.get("aep_Wh"),
                                "max_thrust_N": u.get("max_thrust_N")}
    d = s.get("design")
    if d and d.get("chord_m"):
        rec["chord_m"], rec["twist_deg"] = d["chord_m"], d["twist_deg"]
    return rec


#: Point solvers by problem kind: ``solver(problem, warm_state, anchor_start=True) -> record``.
POINT_SOLVERS: dict[str, Callable] = {"design": _design_point, "schedule": _schedule_point,
                                      "design+schedule": _schedule_point}
#: The capped quantity a schedule study's sweep of a [control] key moves.
SCHEDULE_FRONTS = {"control.thrust_cap": ("thrust cap", "thrust"),
                    "control.peak_shaving": ("thrust cap", "thrust"),
                    "control.rpm_max": ("tip speed limit", "tip_speed"),
                    "control.max_tip_speed": ("tip speed limit", "tip_speed")}


def solve_study_point(task: Mapping) -> dict:
    """Solve one study point in this process (the function the executors run).

    ``task``: ``doc`` (the point's problem table), ``source`` and ``folder`` (of the base
    problem), ``kind``, ``index``, ``ij``, ``values``, ``key``, ``warm`` (the warm-start
    state of a neighbour, or None), ``warm_from`` (its index), ``anchor_start``, and
    optionally ``before`` (the state of the good point before the neighbour) and ``step``
    (the step to this point over the step between the two: the extrapolation's t).
    Returns the record stored in points.jsonl.
    """
    t0 = time.perf_counter()
    known = _PARSED.get(id(task["doc"]))
    if known is not None and known[0] is task["doc"]:
        problem = known[1]  # the driver read this very table (a serial run)
    else:
        problem = problem_from_dict(task["doc"], source=task["source"], folder=task["folder"],
                                    default_name=task["doc"].get("name", "problem"))
    solver = POINT_SOLVERS[task.get("kind", "design")]
    predicted = None
    if PREDICT and task.get("warm") and task.get("history") and task.get("weights"):
        predicted = predicted_state(task["history"], task["weights"])
        if predicted is not None:
            predicted["predicted_from"] = len(task["weights"])
    with _interrupt_watch() as hit:
        rec = solver(problem, task.get("warm"), anchor_start=task.get("anchor_start", True),
                     predicted=predicted)
    if hit:
        # CasADi turns a Ctrl-C inside IPOPT into a stopped solve: that is no result
        raise KeyboardInterrupt
    interrupts.check()  # the same under the command line's SIGINT/SIGTERM handlers
    rec = json_safe(rec)
    rec.update({"v": STORE_VERSION, "key": task["key"], "index": task["index"],
                "ij": list(task["ij"]), "values": list(task["values"]),
                "warm_start_from": task.get("warm_from"),
                "wall_time_s": time.perf_counter() - t0,
                "worker": f"{os.uname().nodename if hasattr(os, 'uname') else ''}:{os.getpid()}"})
    return rec


@contextlib.contextmanager
def _interrupt_watch():
    """Note a Ctrl-C during the block (and raise it as usual); yields a list, non-empty if hit.

    CasADi catches the KeyboardInterrupt raised inside IPOPT's callbacks and returns a
    stopped solve ("NonIpopt_Exception_Thrown", or an infeasible verdict): the caller
    must not take that for a result. Only in the main thread, and only where Ctrl-C has
    Python's default handler (pool workers ignore it).
    """
    hit: list[int] = []
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield hit
        return

    def handler(signum, frame):
        hit.append(signum)
        signal.default_int_handler(signum, frame)

    signal.signal(signal.SIGINT, handler)
    try:
        yield hit
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
