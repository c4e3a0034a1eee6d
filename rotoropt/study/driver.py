"""Constraint studies: one problem file solved along a sweep of one or two of its parameters.

A study file names a base problem (:mod:`rotoropt.problem.problemfile`) and the parameter(s) to
sweep; every study point is that problem with the swept value(s) put in. The points
are solved by continuation (each warm-started from its neighbour,
:meth:`SANDProblem.solve(initial=...) <rotoropt.nlp.spec.SANDProblem.solve>`), checked
by the float re-analysis of :func:`rotoropt.runs.design.verify_design`, stored one by one
as they finish, and tabulated and drawn at the end.

Sweeping the bound of a cap *is* the **ε-constraint method** of multi-objective
optimisation: maximise the objective subject to "capped quantity ≤ ε" for a range of
ε; the optima trace the Pareto front of (objective, capped quantity). Unlike a
weighted sum of the two, it finds the points of a non-convex front too, and each
point's shadow price of the cap is the local slope dJ*/dε of the front (drawn as a
tangent in ``front.png``). ε-constraint is the only method (``[front] method``).

Study file
----------
.. code-block:: toml

    name = "iea15_thrust_cap_study"   # optional, default the file stem; names results/<name>
    description = "..."               # optional
    base = "iea15_max_cp.toml"        # the base problem file, relative to this file

    [set]                             # optional: change the base problem first.
    n_stations = 30                   # Keys are parameter paths (below); a TOML dotted
    model.n_sectors = 1               # key is the path of nested tables, a quoted key
    "points[0].tsr" = 9.0             # may hold indices or names

    [[add_constraints]]               # optional: constraints appended to the base
    kind = "thrust"                   # problem's [[constraints]] (same keys, checked the
    name = "thrust cap"               # same way)
    point = 0
    bound_fraction_of_unconstrained = 1.0

    [[sweep]]                         # one or two tables
    parameter = "constraints.thrust cap.bound_fraction_of_unconstrained"
    label = "thrust cap / unconstrained thrust"   # optional: table column and axis label
    values = [1.0, 0.95, 0.9]         # or: start = 1.0, stop = 0.6, and num = 21
                                      # (stop included) or step = -0.02 (stop included
                                      # when on the grid)

    [front]                           # optional
    constraint = "thrust cap"         # the capped quantity (default: the constraint the
                                      # first sweep's parameter belongs to)
    y = "objective"                   # objective | power (the vertical axis of front.png)
    method = "epsilon-constraint"     # the only method (see above)

    [output]                          # optional
    figures = true

**Parameter paths** lead into the base problem's tables: ``n_stations``,
``model.n_sectors``, ``points[0].tsr``, ``constraints[1].bound``. An element of an
array of tables can be named instead of numbered: ``constraints.thrust cap.bound``,
``constraints["thrust cap"].bound``, ``points.design point.wind`` (its ``name``, or
the default name problem.py gives it: the kind with spaces, ``point k``). Setting
``bound``, ``bound_fraction_of_reference`` or ``bound_fraction_of_unconstrained``
of a constraint replaces whichever of the three the base gives. A path must lead to
a key the base problem has or its table accepts; anything else (a typo, an index
out of range, an unknown constraint name) is an :class:`~rotoropt.errors.InputError`
naming the study file and the key (``sweep[0].parameter``), raised with every other
input error (every point's problem is checked by
:func:`~rotoropt.problem.problemfile.problem_from_dict`) before anything is solved.

A sweep over ``bound_fraction_of_unconstrained`` solves the problem without that
cap once per worker (cold, so every worker finds the same anchor) and sets each
point's cap from it; the table gives the cap in physical units. The first point of
each chunk then starts from that unconstrained optimum rather than from the
reference blade.

Order, continuation and parallel runs
-------------------------------------
A 1-D sweep is solved in the order of its values, a 2-D sweep in snake order (the
second parameter forward, then backward, ...), so consecutive points are neighbours.
The solve order is split into ``chunks`` contiguous pieces (default 1 for the
serial executor, ``workers`` otherwise); within a chunk each point is warm-started
from the last *good* (optimal or acceptable) point before it, the first point of a
chunk starts cold (``continuation=False``, ``--cold``: every point starts cold, for
comparison). An infeasible or failed point is recorded and the chunk goes on.
The parent process drives the chunks as chains of one-point tasks on a
:mod:`concurrent.futures` executor (``serial``, ``process``: a spawn-context
:class:`~concurrent.futures.ProcessPoolExecutor`, or ``dask``: a
:class:`dask.distributed.Client` on ``scheduler`` or a loopback ``LocalCluster``),
passing each result's warm-start state (control points, φ, pitch, tip-speed ratio:
plain arrays) on to the next task of the chain. CasADi objects do not pickle: a
worker builds the rotor, the BEMT model and (for an unconstrained anchor) its solve
from the point's problem table the first time it needs them and keeps them for the
next tasks (a per-process cache). The results do not depend on the executor, only
on the chunk layout: with the same chunks, serial, process-pool and Dask runs solve
the same NLPs from the same starting points (and give the same numbers, up to the
last bits BLAS may move between processes). With other chunks, a point at a chunk
boundary starts from elsewhere and may land within the solver tolerance of the
other run's value, or (the IEA-15 problem has nearby local optima, ~1e-6 in C_P
apart) on a neighbouring local optimum; ``started_from`` and ``warm_start_from`` in
the table say how each point was started.

Results (``results/<name>/``)
-----------------------------
* ``points.jsonl`` — the store: one JSON object per finished point, appended and
  fsynced as the point finishes (Ctrl-C is held back during the write); keyed by a
  hash of the point's complete problem table. A rerun reuses every stored point whose
  problem is unchanged (and its warm-start state), so a resumed study solves only the
  missing points and gives the same table as an uninterrupted one with the same chunks.
  The reader discards a truncated last line (and a run cuts it off before appending).
  ``fresh=True`` (``--fresh``) starts the store over. A Ctrl-C inside IPOPT (which
  CasADi turns into a stopped solve) is never stored as a failed point; with a
  process pool the workers ignore Ctrl-C and finish their current point, which is
  stored before the run stops.
* ``study.json`` — the study definition and its points (written at the start).
* ``study.csv`` — one row per point in sweep order (see :data:`VOLATILE_COLUMNS`).
* ``front.png`` (objective or power against the cap's bound, shadow prices as tangent
  segments, and the price against the finite-difference slope; without a cap on the
  axis, the objective against the swept value), ``blades.png`` (chord and twist of
  every point, coloured by the swept value), ``contour.png`` (2-D sweeps),
  ``schedules.png`` (schedule studies: power, thrust, rotor speed and pitch against
  the wind speed of every point).
* ``summary.json`` — written last (removed first): status, counts, the front and its
  checks (monotonicity, shadow price against the central finite-difference slope),
  the points that are not optimal with the constraints involved, times.

Status and exit code
--------------------
``complete`` when every point is optimal (exit code 0); ``partial`` when some are
not (acceptable, infeasible or failed: each is listed with the constraints
involved, the others are kept; exit code 1); ``failed`` when no point is optimal
(exit code 1). A study interrupted by Ctrl-C keeps its store and raises
:class:`KeyboardInterrupt` (the command line exits 130).

Problem kinds
-------------
Point solvers are looked up by the problem's ``kind`` in :data:`POINT_SOLVERS`
(``solver(problem, warm_state, anchor_start=True) -> record``, see
:func:`_design_point` for the record):

* ``design`` (chord/twist design problems): the SAND solve with warm starts, as above;
* ``schedule`` and ``design+schedule``: :func:`rotoropt.runs.schedule.run_schedule_problem`
  with figures and the C_P surface off (:func:`_schedule_point`). The objective is the
  AEP (Wh); the constraints of the table are the thrust cap and the tip-speed limit
  with their AEP shadow prices (Wh per N, Wh per m/s) and, for design+schedule, the
  NLP's binding constraints. Sweeping ``control.thrust_cap`` or
  ``control.peak_shaving`` makes the thrust cap the front's x axis
  (``control.rpm_max`` / ``control.max_tip_speed``: the tip-speed limit). The schedule
  run does its own continuation over the wind speeds; a study point starts it afresh
  (no warm start across the sweep), and a ``peak_shaving`` point solves its
  unconstrained schedule again (sweep ``control.thrust_cap`` to avoid that).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import importlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.errors import InputError, RotoroptError
from rotoropt.files.outfolder import open_folder
from rotoropt.runtime import interrupts
from rotoropt.runtime.progress import StudyProgress
from rotoropt.study.spec import (
    EXECUTORS,
    VOLATILE_COLUMNS,
    Study,
    StudyPoint,
    Sweep,
    load_study,
    study_from_dict,
)
from rotoropt.study.spec import GOOD as _GOOD
from rotoropt.study.spec import LOWER_KINDS as _LOWER_KINDS
from rotoropt.study.spec import OBJECTIVE_UNITS as _OBJECTIVE_UNITS
from rotoropt.study.store import STORE_VERSION, PointStore, point_key, read_store

__all__ = [
    "EXECUTORS",
    "POINT_SOLVERS",
    "VOLATILE_COLUMNS",
    "Study",
    "StudyOutcome",
    "StudyPoint",
    "Sweep",
    "add_study_parser",
    "cmd_study",
    "load_study",
    "main_study",
    "read_store",
    "read_table",
    "run_study",
    "solve_study_point",
    "study_from_dict",
]

# --------------------------------------------------------------------------- point solving
# (runs in the workers: everything here takes and returns plain data)

#: Per-process cache of rotors/models and unconstrained anchor solves.
_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 8
_CACHE_LOCK = threading.Lock()
#: Number of point solves this process ran (tests count them).
SOLVE_COUNT = 0
#: Continuation starts IPOPT from the neighbour's multipliers as well as its design.
WARM_DUAL = True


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


def clear_cache() -> None:
    """Forget this process's models and anchor solves (tests)."""
    with _CACHE_LOCK:
        _CACHE.clear()


def _initial_from_state(state: Mapping | None):
    """A DesignResult carrying only what SANDProblem's warm start reads."""
    if not state:
        return None
    from rotoropt.nlp.spec import DesignResult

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
    violated = [r.name for r in res.constraints
                if r.violation > 1e-6 * max(1.0, abs(r.bound))]
    active = [r.name for r in res.constraints if r.active and r.name not in violated]
    return violated, active


def _design_point(problem, warm_state: Mapping | None, *, anchor_start: bool = True) -> dict:
    """Solve one design study point; the JSON-ready record (without index and key).

    ``warm_state``: the neighbour's warm-start state (None: start from the unconstrained
    optimum if the point has one and ``anchor_start``, else from the reference blade).
    """
    global SOLVE_COUNT
    from rotoropt.analysis.operating import RPM
    from rotoropt.nlp.spec import SANDProblem
    from rotoropt.runs import design

    mkey = (problem.turbine_spec, problem.n_stations, problem.model, problem.polars,
            problem.design)
    rotor, model = _cached(("model", mkey), lambda: design._prepare(problem)[:2])
    R = model.rotor_radius
    specs = list(problem.points)
    refs = [model.solve(sp.wind, design._reference_speed(sp, R), sp.pitch_deg) for sp in specs]
    ref_bounds = design._resolve_reference_bounds(problem, model, refs)
    design._check_fixed_speed(problem, model, ref_bounds)
    pts = list(range(len(specs)))
    messages: list[str] = []
    unc = None
    unc_info = None
    needs_unc = any(c.bound_from == "unconstrained" for c in problem.constraints)
    if needs_unc:
        cons0, _ = design._design_constraints(problem, pts, ref_bounds, True, None)

        def anchor():
            global SOLVE_COUNT
            SOLVE_COUNT += 1
            r0 = SANDProblem(model, specs, problem.design, problem.objective, cons0,
                             problem.solver).solve()
            return r0, design.verify_design(model, r0, specs)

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
    cons, notes = design._design_constraints(problem, pts, ref_bounds, False, unc)
    initial = _initial_from_state(warm_state)
    started = "neighbour" if initial is not None else "reference blade"
    if initial is None and unc is not None and anchor_start:
        # the first point of a chunk: the unconstrained optimum is a closer start than the
        # reference blade (and the same in every worker)
        initial, started = unc, "unconstrained optimum"
    SOLVE_COUNT += 1
    prob = SANDProblem(model, specs, problem.design, problem.objective, cons, problem.solver)
    res = prob.solve(initial=initial, warm_dual=WARM_DUAL)
    if res.status != "optimal" and WARM_DUAL and initial is not None:
        # the neighbour's multipliers can mislead (another active set): primal start only
        spent = res.solve_time
        res = prob.solve(initial=initial)
        res.solve_time += spent
    ver = design.verify_design(model, res, specs)
    status = res.status
    if res.message:
        messages.append(res.message)
    if status in _GOOD and not ver.passed:
        status = "failed"
        messages.append(f"verification failed: {ver.message}")
    violated, active = _involved(res)
    rec: dict[str, Any] = {
        "status": status, "solver_status": res.solver_status, "iterations": res.iterations,
        "solve_time_s": res.solve_time, "build_time_s": res.build_time,
        "objective": res.objective, "objective_unit": _OBJECTIVE_UNITS[problem.objective],
        "verification": {"passed": bool(ver.passed), "delta_cp": ver.delta_cp,
                         "message": ver.message},
        "points": [{"wind_m_s": sp.wind, "tsr": float(res.rpm[k]) * RPM * R / sp.wind,
                    "rotor_speed_rpm": float(res.rpm[k]), "pitch_deg": float(res.pitch_deg[k]),
                    "CP": float(res.cp[k]), "CT": float(res.ct[k]),
                    "power_W": float(res.power[k]), "thrust_N": float(res.thrust[k]),
                    "root_flap_moment_Nm": float(res.root_flap_moment[k])}
                   for k, sp in enumerate(specs)],
        "constraints": [{**r.as_dict(), "satisfied": design._satisfied(r),
                         "bound_source": next((v for k2, v in notes.items()
                                               if r.name == k2 or r.name.startswith(k2 + " [")),
                                              "given")}
                        for r in res.constraints],
        "violated": violated, "active": active, "started_from": started,
        "message": "; ".join(messages),
        "r_m": [float(x) for x in rotor.blade.span[model.interior]],
        "chord_m": [float(x) for x in res.chord], "twist_deg": [float(x) for x in res.twist_deg],
    }
    if unc_info is not None:
        rec["unconstrained"] = unc_info
    if status in _GOOD:
        rec["state"] = _state_of(res)
    return rec


def _schedule_point(problem, warm_state: Mapping | None, *, anchor_start: bool = True) -> dict:
    """Solve one schedule / design+schedule study point with :mod:`rotoropt.runs.schedule`.

    The run does its own continuation over the wind speeds; a study point starts it
    afresh (``warm_state`` is not used). Figures and the C_P surface are switched off and
    the run's files go to a temporary folder; the record keeps the AEP, the thrust cap
    and rotor-speed limit with their AEP shadow prices (Wh per N, Wh per m/s), for
    design+schedule the NLP's binding constraints, and the schedule itself.
    """
    global SOLVE_COUNT
    import dataclasses
    import tempfile

    from rotoropt.analysis.operating import RPM
    from rotoropt.runs.schedule import run_schedule_problem

    surf = problem.surface
    p = dataclasses.replace(problem, figures=False, surface=None if surf is None else
                            dataclasses.replace(surf, enabled=False))
    SOLVE_COUNT += 1
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="rotoropt-study-") as tmp:
        o = run_schedule_problem(p, tmp)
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
_SCHEDULE_FRONTS = {"control.thrust_cap": ("thrust cap", "thrust"),
                    "control.peak_shaving": ("thrust cap", "thrust"),
                    "control.rpm_max": ("tip speed limit", "tip_speed"),
                    "control.max_tip_speed": ("tip speed limit", "tip_speed")}


def solve_study_point(task: Mapping) -> dict:
    """Solve one study point in this process (the function the executors run).

    ``task``: ``doc`` (the point's problem table), ``source`` and ``folder`` (of the base
    problem), ``kind``, ``index``, ``ij``, ``values``, ``key``, ``warm`` (the warm-start
    state of a neighbour, or None), ``warm_from`` (its index) and ``anchor_start``.
    Returns the record stored in points.jsonl.
    """
    from rotoropt.problem.problemfile import problem_from_dict
    from rotoropt.runs import design

    t0 = time.perf_counter()
    problem = problem_from_dict(task["doc"], source=task["source"], folder=task["folder"],
                                default_name=task["doc"].get("name", "problem"))
    solver = POINT_SOLVERS[task.get("kind", "design")]
    with _interrupt_watch() as hit:
        rec = solver(problem, task.get("warm"), anchor_start=task.get("anchor_start", True))
    if hit:
        # CasADi turns a Ctrl-C inside IPOPT into a stopped solve: that is no result
        raise KeyboardInterrupt
    interrupts.check()  # the same under the command line's SIGINT/SIGTERM handlers
    rec = design._finite(rec)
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


# --------------------------------------------------------------------------- the store


# --------------------------------------------------------------------------- executors


class SerialExecutor(cf.Executor):
    """Runs each task at submit, in this process (a KeyboardInterrupt propagates)."""

    def submit(self, fn, /, *args, **kwargs):
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the future like a pool does
            f.set_exception(exc)
        return f


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the parent (which stores what finished, then stops)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def open_executor(kind: str, workers: int, scheduler: str | None = None):
    """A concurrent.futures executor: serial, a spawn process pool or Dask distributed."""
    if kind == "serial":
        yield SerialExecutor()
        return
    if kind == "process":
        ctx = multiprocessing.get_context("spawn")
        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                    initializer=_ignore_sigint)
        try:
            yield ex
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
        return
    if kind == "dask":
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise InputError("the dask executor needs dask.distributed: pip install -e .[dask] "
                             "(or pip install dask distributed)", field="executor",
                             value=kind) from exc
        cluster = None
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (Exception, MemoryError) as exc:  # noqa: BLE001 - a refused connection,
                # a timeout, or a server that is not Dask's (its reply read as a 3 EiB frame)
                raise InputError(f"cannot reach the Dask scheduler ({_one_line(exc)[:200]})",
                                 field="scheduler", value=scheduler) from None
        else:
            # loopback only: scheduler, workers and the (status) HTTP server on 127.0.0.1
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0")
            client = Client(cluster)
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return
    raise InputError(f"unknown executor; known: {', '.join(EXECUTORS)}", field="executor",
                     value=kind)


# --------------------------------------------------------------------------- tables


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _unit_tag(unit: str) -> str:
    return {"N m": "Nm", "-": "", "m/s": "m_s", "m/m": "m_per_m", "deg/m": "deg_per_m",
            "rad": "rad"}.get(unit, unit.replace(" ", "_").replace("/", "_per_"))


def _bound_unit(rep: Mapping) -> str:
    u = rep.get("shadow_price_unit") or ""
    return u.split(" per ", 1)[1] if " per " in u else "-"


def _sweep_header(study: Study) -> list[str]:
    return [s.label for s in study.sweeps]


def _constraint_names(records: Sequence[Mapping | None]) -> list[tuple[str, str]]:
    """(name, bound unit) of every constraint report, in order of first appearance."""
    seen: dict[str, str] = {}
    for r in records:
        for c in (r or {}).get("constraints", []):
            seen.setdefault(c["name"], _bound_unit(c))
    return list(seen.items())


def study_table(study: Study, records: Sequence[Mapping | None]) -> tuple[list[str], list[list]]:
    """study.csv: header and rows (sweep order) from the records (None: not solved)."""
    obj_unit = _OBJECTIVE_UNITS[study.objective]
    obj_tag = _unit_tag(obj_unit)
    sched = study.kind != "design"
    n_op = 1 if sched else \
        (max((len((r or {}).get("points", [])) for r in records), default=1) or 1)
    point_cols = _TOTAL_COLUMNS if sched else ("CP", "CT", "power_W", "thrust_N",
                                               "root_flap_moment_Nm", "tsr",
                                               "rotor_speed_rpm", "pitch_deg")
    header = ["index"] + (["i", "j"] if len(study.sweeps) == 2 else []) + _sweep_header(study)
    header += ["status", "solver_status", "verified", "delta_cp", f"objective_{obj_tag}"]
    for k in range(n_op):
        header += [c if n_op == 1 else f"{c}.point{k}" for c in point_cols]
    cnames = _constraint_names(records)
    for name, unit in cnames:
        u = _unit_tag(unit)
        sfx = f"_{u}" if u else ""
        header += [f"{name}.value{sfx}", f"{name}.bound{sfx}", f"{name}.active",
                   f"{name}.shadow_price_{obj_tag}" + (f"_per_{u}" if u else "")]
        if study.objective == "max_cp":
            header.append(f"{name}.shadow_price_W" + (f"_per_{u}" if u else ""))
    header += ["iterations", "solve_time_s", "build_time_s", "warm_start_from", "started_from",
               "violated", "active", "message"]
    rows = []
    for p, r in zip(study.points, records):
        row: list[Any] = [p.index] + (list(p.ij) if len(study.sweeps) == 2 else []) + \
            list(p.values)
        if r is None:
            row += ["not solved"] + [""] * (len(header) - len(row) - 1)
            rows.append(row)
            continue
        good = r["status"] in _GOOD
        ver = r.get("verification") or {}
        row += [r["status"], r.get("solver_status", ""), ver.get("passed", ""),
                _num(ver.get("delta_cp")), _num(r.get("objective")) if good else ""]
        pts = [r.get("totals", {})] if sched else r.get("points", [])
        for k in range(n_op):
            pk = pts[k] if k < len(pts) else {}
            row += [(_num(pk.get(c)) if good else "") for c in point_cols]
        by = {c["name"]: c for c in r.get("constraints", [])}
        for name, _unit in cnames:
            c = by.get(name)
            if c is None:
                row += [""] * (5 if study.objective == "max_cp" else 4)
                continue
            row += [_num(c["value"]), _num(c["bound"]), bool(c["active"]),
                    _num(c["shadow_price"]) if good else ""]
            if study.objective == "max_cp":
                row.append(_num(c.get("shadow_price_power")) if good else "")
        row += [r.get("iterations", ""), _num(r.get("solve_time_s")), _num(r.get("build_time_s")),
                "" if r.get("warm_start_from") is None else r["warm_start_from"],
                r.get("started_from", ""), ";".join(r.get("violated", [])), ";".join(r.get("active", [])),
                r.get("message", "")]
        rows.append(row)
    return header, rows


#: study.csv columns of a schedule study point (instead of the operating-point columns).
_TOTAL_COLUMNS = ("aep_GWh", "capacity_factor", "rated_wind_speed_m_s", "max_thrust_N",
                  "max_thrust_wind_m_s", "max_root_flap_moment_Nm")


def _num(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v) if isinstance(v, (float, np.floating)) else int(v)
    return v


def read_table(path: str | os.PathLike) -> list[dict[str, str]]:
    """study.csv as a list of rows (column name → text)."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- the front


def _report(rec: Mapping, name: str) -> Mapping | None:
    for c in rec.get("constraints", []):
        if c["name"] == name or c["name"].startswith(name + " ["):
            return c
    return None


def front_data(study: Study, records: Sequence[Mapping | None]) -> list[dict]:
    """The ε-constraint fronts: one per line of the grid along the front constraint's sweep.

    Each: label, and per point index, status, x (the cap's bound, physical units), y
    (objective or power), slope (the shadow price in y per unit of x), fd (the central
    finite-difference slope of the front, where both neighbours and the point are good
    and the cap binding at all three), active (binding: at its bound within a relative
    1e-6).
    """
    name = study.front_constraint
    if name is None:
        return []
    axis = next((a for a, s in enumerate(study.sweeps) if s.constraint == name), 0)
    other = 1 - axis if len(study.sweeps) == 2 else None
    lines = []
    groups = range(len(study.sweeps[other].values)) if other is not None else [None]
    for g in groups:
        pts = [p for p in study.points if other is None or p.ij[other] == g]
        pts.sort(key=lambda p: p.ij[axis])
        line = {"label": "" if other is None else
                f"{study.sweeps[other].label} = {study.sweeps[other].values[g]!r}",
                "index": [], "status": [], "x": [], "y": [], "slope": [], "active": [],
                "swept": [], "price_W": []}
        for p in pts:
            r = records[p.index]
            rep = _report(r, name) if r else None
            good = bool(r) and r["status"] in _GOOD and rep is not None
            line["index"].append(p.index)
            line["status"].append(r["status"] if r else "not solved")
            line["swept"].append(p.values[axis])
            line["x"].append(float(rep["bound"]) if rep is not None else float("nan"))
            if good and study.front_y == "power":
                y = float(r["points"][0]["power_W"])
                slope = float(rep.get("shadow_price_power") or 0.0) \
                    if study.objective == "max_cp" else float(rep["shadow_price"])
            elif good:
                y = float(r["objective"])
                slope = float(rep["shadow_price"])
            else:
                y = slope = float("nan")
            if good and r["status"] != "optimal":
                slope = float("nan")  # IPOPT's multipliers are prices only at an optimum
            line["y"].append(y)
            line["slope"].append(slope)
            pw = rep.get("shadow_price_power") if good else None
            line["price_W"].append(float(pw) if pw is not None else float("nan"))
            # binding: at its bound (relative 1e-6) or past it; a multiplier of ~1e-8 at a
            # finite slack (IPOPT's barrier) makes a report "active" but not binding
            line["active"].append(bool(rep and rep["active"] and good and (
                (rep.get("violation") or 0.0) > 0
                or abs(rep["value"] - rep["bound"]) <= 1e-6 * max(1.0, abs(rep["bound"])))))
        x = np.array(line["x"])
        y = np.array(line["y"])
        fd = np.full(x.size, np.nan)
        act = np.array(line["active"], bool)
        for i in range(1, x.size - 1):
            ok = np.isfinite(y[i - 1:i + 2]).all() and act[i - 1:i + 2].all()
            if ok and x[i + 1] != x[i - 1]:
                fd[i] = (y[i + 1] - y[i - 1]) / (x[i + 1] - x[i - 1])
        line["fd"] = fd.tolist()
        lines.append(line)
    return lines


def _front_checks(study: Study, fronts: list[dict]) -> dict:
    """Monotonicity and shadow price against the finite-difference slope."""
    upper = study.front_kind not in _LOWER_KINDS
    worst_rel = 0.0
    worst_abs = 0.0
    n_cmp = 0
    mono = True
    viol = []
    for ln in fronts:
        x = np.array(ln["x"])
        y = np.array(ln["y"])
        ok = np.isfinite(x) & np.isfinite(y)
        order = np.argsort(x[ok])
        xs, ys = x[ok][order], y[ok][order]
        idx = np.array(ln["index"])[ok][order]
        tol = 1e-7 * max(1.0, float(np.nanmax(np.abs(ys)))) if ys.size else 0.0
        for a in range(ys.size - 1):
            d = ys[a + 1] - ys[a]
            if (upper and d < -tol) or (not upper and d > tol):
                mono = False
                viol.append({"points": [int(idx[a]), int(idx[a + 1])], "bounds": [xs[a], xs[a + 1]],
                             "values": [ys[a], ys[a + 1]]})
        s = np.array(ln["slope"])
        fd = np.array(ln["fd"])
        m = np.isfinite(fd) & np.isfinite(s)
        if m.any():
            rel = np.abs(s[m] - fd[m]) / np.maximum(np.abs(fd[m]), 1e-300)
            worst_rel = max(worst_rel, float(rel.max()))
            scale = float(np.nanmax(np.abs(s))) or 1.0
            worst_abs = max(worst_abs, float(np.max(np.abs(s[m] - fd[m]))) / scale)
            n_cmp += int(m.sum())
    return {"monotone": mono, "monotone_violations": viol,
            "direction": "a looser cap never lowers the optimum" if upper else
            "a lower bound: a larger bound never raises the optimum",
            "price_vs_fd_points": n_cmp,
            "price_vs_fd_max_rel_diff": worst_rel if n_cmp else None,
            "price_vs_fd_max_diff_per_max_price": worst_abs if n_cmp else None}


# --------------------------------------------------------------------------- the run


@dataclass
class StudyOutcome:
    """What :func:`run_study` returns."""

    study: Study
    out_dir: Path
    status: str
    records: list[dict | None]
    summary: dict
    header: list[str]
    rows: list[list]
    solved: int = 0
    reused: int = 0
    messages: list[str] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """0 when every point is optimal; 1 for a partial or failed study."""
        return 0 if self.status == "complete" else 1

    def describe(self) -> str:
        return describe_summary(self.summary)


def _fmt_bound(x: float, unit: str) -> str:
    if unit in ("N", "N m", "W") and abs(x) >= 1e3:
        for f, p in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
            if abs(x) >= f:
                return f"{x / f:.4g} {p}{unit}"
    return f"{x:.4g} {unit}"


def describe_summary(s: Mapping) -> str:
    """A few lines for the terminal."""
    c = s["counts"]
    lines = [f"{s['study']}: {s['status']} — {c['optimal']}/{s['n_points']} optimal"
             + (f", {c['acceptable']} acceptable" if c.get("acceptable") else "")
             + (f", {c['infeasible']} infeasible" if c.get("infeasible") else "")
             + (f", {c['failed']} failed" if c.get("failed") else "")
             + f" ({s['executor']}, {s['chunks']} chunk(s); {s['solved']} solved, "
             f"{s['reused']} reused from the store; {s['wall_time_s']:.1f} s, "
             f"{s['iterations_total']} IPOPT iterations)"]
    f = s.get("front")
    if f and f.get("points"):
        pts = [p for p in f["points"] if p.get("y") is not None]
        if pts:
            lo = min(pts, key=lambda p: p["x"])
            hi = max(pts, key=lambda p: p["x"])
            unit = f.get("x_unit", "")
            lines.append(f"  front ({f['method']}): {f['y_label']} {lo['y']:.6g} at "
                         f"{f['constraint']} = {_fmt_bound(lo['x'], unit)} ... {hi['y']:.6g} at "
                         f"{_fmt_bound(hi['x'], unit)}")
            pw = [p["shadow_price_W"] for p in pts if p.get("shadow_price_W") is not None]
            prices = [p["slope"] for p in pts if p.get("slope") is not None]
            if pw and f.get("y_unit") != "W":
                lines.append(f"  shadow price of {f['constraint']}: {min(pw):.4g} ... "
                             f"{max(pw):.4g} W of power per {unit}")
            elif prices:
                lines.append(f"  shadow price of {f['constraint']}: {min(prices):.4g} ... "
                             f"{max(prices):.4g} {f['slope_unit']}")
        chk = f.get("checks", {})
        mono = "yes" if chk.get("monotone") else "NO"
        fd = chk.get("price_vs_fd_max_rel_diff")
        lines.append(f"  monotone ({chk.get('direction', '')}): {mono}"
                     + (f"; shadow price vs finite-difference slope: max rel. diff "
                        f"{100 * fd:.2f} % over {chk['price_vs_fd_points']} points"
                        if fd is not None else ""))
    for p in s.get("not_optimal", []):
        vals = ", ".join(f"{k} = {v!r}" for k, v in p["values"].items())
        inv = p.get("violated") or []
        act = p.get("active") or []
        what = (f"violated: {', '.join(inv)}" if inv else "") + \
            ("; " if inv and act else "") + (f"active: {', '.join(act)}" if act else "")
        lines.append(f"  point {p['index']} ({vals}): {p['status']}"
                     + (f" — {what}" if what else "") )
    for m in s.get("messages", []):
        lines.append(f"  note: {m}")
    if s.get("files"):
        lines.append(f"  results: {s['out_dir']}/ ({', '.join(s['files'])})")
    return "\n".join(lines)


def _summary(study: Study, records, fronts, *, out: Path, executor: str, workers: int,
             chunks: int, solved: int, reused: int, wall: float, messages: list[str],
             files: list[str]) -> dict:
    from rotoropt.runs.design import _finite

    counts = {k: 0 for k in ("optimal", "acceptable", "infeasible", "failed")}
    for r in records:
        st = r["status"] if r else "failed"
        counts[st if st in counts else "failed"] += 1
    n = len(records)
    status = "complete" if counts["optimal"] == n else (
        "failed" if counts["optimal"] == 0 else "partial")
    not_opt = []
    for p, r in zip(study.points, records):
        if r and r["status"] == "optimal":
            continue
        not_opt.append({"index": p.index, "ij": list(p.ij),
                        "values": {s.label: v for s, v in zip(study.sweeps, p.values)},
                        "status": r["status"] if r else "not solved",
                        "solver_status": (r or {}).get("solver_status"),
                        "violated": (r or {}).get("violated", []),
                        "active": (r or {}).get("active", []),
                        "message": (r or {}).get("message", "")})
    front = None
    if fronts:
        checks = _front_checks(study, fronts)
        rep = next((_report(r, study.front_constraint) for r in records if r and
                    _report(r, study.front_constraint)), None)
        x_unit = _bound_unit(rep) if rep else ""
        obj_unit = _OBJECTIVE_UNITS[study.objective]
        if study.front_y == "power":
            y_label, y_unit = "power", "W"
        elif study.objective == "max_aep":
            y_label, y_unit = "AEP", "Wh"
        elif study.objective == "max_cp":
            y_label, y_unit = "C_P", "CP"
        else:
            y_label, y_unit = f"objective ({study.objective})", obj_unit
        pts = []
        for ln in fronts:
            for i in range(len(ln["x"])):
                pts.append({"index": ln["index"][i], "line": ln["label"],
                            "swept": ln["swept"][i], "status": ln["status"][i],
                            "x": ln["x"][i], "y": ln["y"][i], "slope": ln["slope"][i],
                            "fd_slope": ln["fd"][i], "active": ln["active"][i],
                            "shadow_price_W": ln["price_W"][i]})
        front = {"method": study.front_method, "constraint": study.front_constraint,
                 "x": f"bound of {study.front_constraint}", "x_unit": x_unit,
                 "y_label": y_label, "y_unit": y_unit,
                 "slope_unit": f"{y_unit} per {x_unit}", "points": pts, "checks": checks}
    good = [r for r in records if r]
    s = {
        "study": study.name, "description": study.description,
        "study_file": Path(study.source).name, "base_problem": study.base,
        "kind": study.kind, "objective": study.objective,
        "status": status, "exit_code": 0 if status == "complete" else 1,
        "n_points": n, "counts": counts, "solved": solved, "reused": reused,
        "sweeps": [{"parameter": sw.parameter, "path": sw.canonical, "label": sw.label,
                    "values": list(sw.values)} for sw in study.sweeps],
        "shape": list(study.shape),
        "executor": executor, "workers": workers, "chunks": chunks,
        "wall_time_s": wall,
        "solve_time_s_total": float(sum((r.get("solve_time_s") or 0.0) for r in good)),
        "iterations_total": int(sum(max(int(r.get("iterations") or 0), 0) for r in good)),
        "front": front, "not_optimal": not_opt,
        "messages": messages, "out_dir": os.fspath(out), "files": files,
    }
    anchors = [r["unconstrained"] for r in good if r.get("unconstrained")]
    if anchors:
        s["unconstrained"] = anchors[0]
        s["messages"] = list(s["messages"]) + _anchor_notes(study, records, anchors[0])
    return _finite(s)


def _anchor_notes(study: Study, records, anchor: Mapping) -> list[str]:
    """Points below the unconstrained optimum although it satisfies their cap.

    Such a point is a different (lower) local optimum of the capped problem: the
    unconstrained optimum is feasible there and better.
    """
    key = {"thrust": "thrust_N", "root_flap_moment": "root_flap_moment_Nm"}.get(
        study.front_kind or "")
    vals = anchor.get(key) if key else None
    if study.kind != "design" or not vals or len(vals) != 1 or anchor.get("objective") is None:
        return []
    a_val, a_obj = float(vals[0]), float(anchor["objective"])
    out = []
    for p, r in zip(study.points, records):
        rep = _report(r, study.front_constraint) if r and r["status"] in _GOOD else None
        if rep is None or r.get("objective") is None:
            continue
        gap = a_obj - float(r["objective"])
        if rep["bound"] >= a_val * (1 - 1e-9) and gap > 1e-7 * max(1.0, abs(a_obj)):
            out.append(f"point {p.index}: objective {float(r['objective']):.9g} is {gap:.2g} "
                       f"below the unconstrained optimum ({a_obj:.9g}), which satisfies this "
                       f"cap: IPOPT found another local optimum (started from "
                       f"{r.get('started_from', '?')})")
    return out


def run_study(path: str | os.PathLike | Study, out: str | os.PathLike | None = None,
              workers: int = 1, executor: str = "serial", scheduler: str | None = None,
              progress: bool | Callable[[str], None] | None = None, *,
              chunks: int | None = None, fresh: bool = False, figures: bool | None = None,
              continuation: bool = True,
              on_point: Callable[[dict, int], None] | None = None, force: bool = False,
              keep_failed: bool = False, cli: bool = False) -> StudyOutcome:
    """Run a study (file or :class:`Study`) and write its results.

    Parameters
    ----------
    path
        The study file (TOML, see the module docstring) or a checked :class:`Study`.
    out
        Results folder; default ``results/<name>`` under the current directory.
    workers
        Processes (``process``) or Dask workers of a local cluster (``dask``).
    executor
        ``serial``, ``process`` or ``dask`` (:data:`EXECUTORS`).
    scheduler
        A Dask scheduler address (``tcp://127.0.0.1:8786``); None starts a
        ``LocalCluster`` on 127.0.0.1 with ``workers`` single-threaded workers.
    progress
        True: a progress bar on stderr; a callable: one line of text per point; None
        or False: quiet.
    chunks
        Contiguous pieces of the solve order (default 1 for ``serial``, else
        ``workers``). The results depend on the chunks (each starts cold), not on the
        executor.
    fresh
        Discard the store and solve every point again.
    figures
        Override the study file's ``[output] figures``.
    continuation
        False: every point starts from the reference blade (no neighbour, no
        unconstrained optimum): cold starts, for comparison (``--cold``).
    on_point
        Called as ``on_point(record, n_stored)`` after each point is stored (tests
        interrupt a run from it).
    force
        Write into a folder holding files rotoropt did not write
        (:mod:`rotoropt.files.outfolder`; only rotoropt's own files are replaced).
    keep_failed
        Reuse stored points that were not optimal instead of solving them again.
    cli
        Name options as the command line spells them in errors.

    Raises
    ------
    InputError
        For a bad study file, base problem or option, before anything is solved.
    KeyboardInterrupt
        On Ctrl-C, after every finished point is stored.
    """
    t0 = time.perf_counter()
    study = path if isinstance(path, Study) else load_study(path)
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor; known: {', '.join(EXECUTORS)}", field="executor",
                         value=executor)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers must be a whole number >= 1", field="workers", value=workers)
    if chunks is None:
        chunks = 1 if executor == "serial" else workers
    if isinstance(chunks, bool) or not isinstance(chunks, int) or chunks < 1:
        raise InputError("chunks must be a whole number >= 1", field="chunks", value=chunks)
    if executor == "dask":
        try:
            import dask.distributed  # noqa: F401
        except ImportError as exc:
            raise InputError("the dask executor needs dask.distributed: pip install -e .[dask] "
                             "(or pip install dask distributed)", field="executor",
                             value=executor) from exc
    if scheduler is not None and executor != "dask":
        raise InputError(f"a scheduler address is used by the dask executor only, not by "
                         f"'{executor}'", field="--scheduler" if cli else "scheduler",
                         value=scheduler)
    if scheduler is not None:
        _check_scheduler(scheduler, cli)
    out_dir = Path(out) if out is not None else Path("results") / study.name
    inputs = _input_hashes(study)
    with interrupts.handling(sigterm=False), \
            open_folder(out_dir, force=force, keep=_STORE_FILES,
                        field="--out" if cli else "out") as folder:
        return _run_in_folder(study, folder, out_dir, inputs, t0, workers=workers,
                              executor=executor, scheduler=scheduler, progress=progress,
                              chunks=chunks, fresh=fresh, figures=figures,
                              continuation=continuation, keep_failed=keep_failed,
                              on_point=on_point)


#: The files of a study folder that outlive an interrupted run (the store, the definition).
_STORE_FILES = ("points.jsonl", "study.json", "points.set-aside.jsonl")


def _check_scheduler(address: str, cli: bool) -> None:
    """``tcp://host:port`` (or ``host:port``) with a port in 1..65535."""
    from urllib.parse import urlsplit

    field = "--scheduler" if cli else "scheduler"
    text = address if "://" in address else f"tcp://{address}"
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        port = None
        parts = None
    if parts is None or parts.scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or \
            not parts.hostname or port is None or not 0 < port < 65536:
        raise InputError("expected a Dask scheduler address tcp://HOST:PORT (port 1..65535)",
                         field=field, value=address)


def _input_hashes(study: Study) -> list[dict[str, str]]:
    """Per point: ``{file: sha256}`` of every turbine, polar and blade file it reads."""
    from rotoropt.files.inputfile import tracking
    from rotoropt.formats.turbine import load_turbine
    from rotoropt.problem.problemfile import problem_from_dict

    cache: dict[tuple, dict[str, str]] = {}
    out = []
    for p in study.points:
        with tracking() as seen:
            prob = problem_from_dict(p.doc, source=study.base_source, folder=study.folder,
                                     default_name=p.doc.get("name", "problem"))
        spec = (prob.turbine_spec, prob.n_stations)
        if spec not in cache:
            with tracking() as files:
                load_turbine(prob.turbine_spec, n_stations=prob.n_stations)
            cache[spec] = files
        out.append({**seen, **cache[spec]})
    return out


def _run_in_folder(study: Study, folder, out_dir: Path, inputs, t0: float, *, workers,
                   executor, scheduler, progress, chunks, fresh, figures, continuation,
                   keep_failed, on_point) -> StudyOutcome:
    from rotoropt.analysis.results import write_json

    store = PointStore(out_dir / "points.jsonl")
    if fresh:
        store.path.unlink(missing_ok=True)
    stored, notes = read_store(store.path)
    store.repair()
    messages = list(notes)

    # the store key: the point's table, the contents of the files it reads, the versions;
    # cold-start records are kept apart from continuation records of the same point
    keys = [point_key(study.kind, p.doc, inputs[p.index]) for p in study.points]

    def key_of(p: StudyPoint) -> str:
        return keys[p.index] if continuation else f"{keys[p.index]}:cold"

    by_key = {key_of(p): p for p in study.points}
    records: list[dict | None] = [None] * len(study.points)
    retried = 0
    for key, rec in stored.items():
        p = by_key.get(key)
        if p is not None:
            if rec["status"] not in _GOOD and not keep_failed:
                retried += 1  # a failure may be a bad warm start or an old bug: solve again
                continue
            rec = dict(rec)
            rec["index"] = p.index  # the grid may have grown around it
            records[p.index] = rec
    if retried:
        messages.append(f"{retried} stored point(s) that were not optimal are solved again "
                        "(--keep-failed keeps them)")
    current = set(keys)
    stale = sum(1 for k in stored if k.split(":")[0] not in current)
    if stale:
        messages.append(f"{stale} stored point(s) belong to another definition of the study or "
                        "to other contents of its turbine/polar files and were not used")
    reused = sum(r is not None for r in records)
    if store.path.exists():
        folder.note(store.path)
    write_json(out_dir / "study.json", {**study.definition(), "chunks": chunks,
                                        "executor": executor, "workers": workers,
                                        "continuation": continuation})

    layout = study.chunks(chunks)
    todo = sum(r is None for r in records)
    bar = None
    say = None
    if progress is True:
        bar = StudyProgress(study.name, todo)
    elif callable(progress):
        say = progress
    if say:
        say(f"{study.name}: {len(study.points)} points ({reused} in the store), {len(layout)} "
            f"chunk(s) on {executor}" + (f" with {workers} worker(s)" if executor != "serial"
                                         else ""))
    solved = 0
    n_stored = 0

    def task_for(i: int, warm: tuple[int, dict] | None) -> dict:
        p = study.points[i]
        return {"doc": p.doc, "source": study.base_source, "folder": study.folder,
                "kind": study.kind, "index": p.index, "ij": p.ij,
                "values": p.values, "key": key_of(p),
                "warm": None if warm is None or not continuation else warm[1],
                "warm_from": None if warm is None or not continuation else warm[0],
                "anchor_start": continuation}

    chains = [{"order": ch, "pos": 0, "warm": None} for ch in layout]
    # the task function by its importable name (not __main__'s copy under python -m), so
    # that process pools and Dask pickle a reference, not the module's globals
    task_fn = importlib.import_module("rotoropt.study.driver").solve_study_point

    def next_task(c: dict) -> dict | None:
        while c["pos"] < len(c["order"]):
            i = c["order"][c["pos"]]
            r = records[i]
            if r is None:
                return task_for(i, c["warm"])
            if r["status"] in _GOOD and r.get("state"):
                c["warm"] = (i, r["state"])
            c["pos"] += 1
        return None

    def finished(c: dict, rec: dict) -> None:
        nonlocal solved, n_stored
        i = rec["index"]
        records[i] = rec
        folder.note(store.path)
        store.append(rec)
        solved += 1
        n_stored += 1
        ok = rec["status"] == "optimal"
        if bar:
            bar.update(ok)
        if say:
            p = study.points[i]
            vals = ", ".join(f"{s.label} = {v!r}" for s, v in zip(study.sweeps, p.values))
            obj = rec.get("objective")
            say(f"point {i} ({vals}): {rec['status']}"
                + (f", objective {obj:.6g}" if obj is not None and rec["status"] in _GOOD
                   else "") + f", {rec.get('iterations')} it, {rec.get('solve_time_s', 0):.2f} s")
        if rec["status"] in _GOOD and rec.get("state"):
            c["warm"] = (i, rec["state"])
        c["pos"] += 1
        if on_point is not None:
            on_point(rec, n_stored)

    try:
        with open_executor(executor, workers, scheduler) as ex:
            active: dict[cf.Future, dict] = {}
            try:
                for c in chains:
                    t = next_task(c)
                    if t is not None:
                        active[ex.submit(task_fn, t)] = c
                while active:
                    done, _ = cf.wait(list(active), return_when=cf.FIRST_COMPLETED)
                    for f in done:
                        c = active.pop(f)
                        finished(c, f.result())
                        t = next_task(c)
                        if t is not None:
                            active[ex.submit(task_fn, t)] = c
            except BaseException:
                # store what is finished or still running (the workers finish their current
                # point; a second Ctrl-C stops waiting), drop what has not started
                for f in list(active):
                    f.cancel()
                running = [f for f in active if not f.cancelled()]
                with contextlib.suppress(BaseException):
                    cf.wait(running)
                for f in running:
                    if f.done() and not f.cancelled() and f.exception() is None:
                        with contextlib.suppress(Exception):
                            rec = f.result()
                            records[rec["index"]] = rec
                            store.append(rec, after_interrupt=True)
                raise
    except BrokenProcessPool as exc:
        done = sum(r is not None for r in records)
        raise RotoroptError(f"a worker process of the study died ({exc}); the {done} finished "
                            f"point(s) are stored in {store.path}: run again to resume") from None
    finally:
        if bar:
            bar.close()

    fronts = front_data(study, records)
    header, rows = study_table(study, records)
    from rotoropt.analysis.results import write_csv

    write_csv(out_dir / "study.csv", header, rows)
    files = ["study.csv", "points.jsonl", "study.json"]
    do_fig = study.figures if figures is None else figures
    if do_fig:
        files += _figures(study, records, fronts, out_dir, messages)
    files.append("summary.json")
    summary = _summary(study, records, fronts, out=out_dir, executor=executor, workers=workers,
                       chunks=len(layout), solved=solved, reused=reused,
                       wall=time.perf_counter() - t0, messages=messages, files=files)
    write_json(out_dir / "summary.json", summary)
    return StudyOutcome(study=study, out_dir=out_dir, status=summary["status"],
                        records=records, summary=summary, header=header, rows=rows,
                        solved=solved, reused=reused, messages=messages)


def _figures(study: Study, records, fronts, out: Path, messages: list[str]) -> list[str]:
    from rotoropt.plots import study as sp

    files = []
    obj_unit = _OBJECTIVE_UNITS[study.objective]
    first = study.sweeps[0]
    rep = next((_report(r, study.front_constraint) for r in records if r and
                study.front_constraint and _report(r, study.front_constraint)), None)
    if fronts and rep is not None:
        x_unit = _bound_unit(rep)
        x_scale, x_pre = _si_scale(fronts, x_unit)
        power = study.front_y == "power"
        y_label = "power at the design point (W)" if power else \
            ("C_P" if study.objective == "max_cp" else "AEP (Wh)" if study.objective ==
             "max_aep" else f"{study.objective} ({obj_unit})")
        y_unit = "W" if power else obj_unit
        w_per = _power_per_y(records) if study.objective == "max_cp" and not power else None
        if w_per:
            price_label = f"shadow price (W of power per {x_unit})"
            second = f"({y_unit} per {x_unit})"
        else:
            price_label = f"shadow price ({y_unit} per {x_unit})"
            second = None
        sp.plot_front(fronts, out / "front.png",
                      title=f"{study.name}: ε-constraint front; shadow price of "
                            f"{study.front_constraint} = local slope",
                      xlabel=f"{study.front_constraint}: bound ({x_pre}{x_unit})",
                      ylabel=y_label, price_label=price_label, x_scale=x_scale,
                      price_scale=w_per or 1.0, second_price_label=second)
        files.append("front.png")
    else:
        # no cap on the x axis: the objective against the first swept value
        xs = [p.values[0] for p in study.points]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs) \
                and len(study.sweeps) == 1:
            y = [r["objective"] if r and r["status"] in _GOOD else float("nan") for r in records]
            sp.plot_objective(xs, y, [r["status"] if r else "not solved" for r in records],
                              out / "front.png", title=f"{study.name}: {study.objective}",
                              xlabel=first.label, ylabel=obj_unit)
            files.append("front.png")
    axis = next((a for a, s in enumerate(study.sweeps) if s.constraint ==
                 study.front_constraint or s.canonical in _SCHEDULE_FRONTS), 0)
    sch = [(p.values[axis], r["schedule"]) for p, r in zip(study.points, records)
           if r and r["status"] in _GOOD and r.get("schedule")]
    if sch and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v, _ in sch):
        sp.plot_schedules([(float(v), {k: np.asarray(x, float) for k, x in d.items()})
                           for v, d in sch], out / "schedules.png",
                          title=f"{study.name}: schedules along the sweep",
                          cbar_label=study.sweeps[axis].label)
        files.append("schedules.png")
    curves = []
    for p, r in zip(study.points, records):
        if r and r["status"] in _GOOD and r.get("chord_m") and r.get("r_m"):
            curves.append((p.values, np.array(r["r_m"]), np.array(r["chord_m"]),
                           np.array(r["twist_deg"])))
    if curves:
        axis = next((a for a, s in enumerate(study.sweeps) if s.constraint ==
                     study.front_constraint), 0)
        vals = [c[0][axis] for c in curves]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)
        sp.plot_blades([(float(v) if numeric else i, r, c, t) for i, (v, (_, r, c, t))
                        in enumerate(zip(vals, curves))], out / "blades.png",
                       title=f"{study.name}: blade shapes along the sweep",
                       cbar_label=study.sweeps[axis].label if numeric else "point")
        files.append("blades.png")
    if len(study.sweeps) == 2:
        a, b = study.sweeps
        num = all(isinstance(v, (int, float)) and not isinstance(v, bool)
                  for v in (*a.values, *b.values))
        if num:
            Z = np.full(study.shape, np.nan)
            bad = np.zeros(study.shape, bool)
            for p, r in zip(study.points, records):
                if r and r["status"] in _GOOD:
                    Z[p.ij] = r["objective"]
                else:
                    bad[p.ij] = True
            sp.plot_contour(np.array(a.values, float), np.array(b.values, float), Z, bad,
                            out / "contour.png", title=f"{study.name}: {study.objective}",
                            xlabel=a.label, ylabel=b.label, zlabel=obj_unit)
            files.append("contour.png")
        else:
            messages.append("no contour map: a swept parameter is not numeric")
    return files


def _si_scale(fronts, unit: str) -> tuple[float, str]:
    """(scale, prefix) for an axis in N, N m or W: MN rather than 1e6 N."""
    xs = np.concatenate([np.asarray(f["x"], float) for f in fronts])
    xs = xs[np.isfinite(xs)]
    big = float(np.max(np.abs(xs))) if xs.size else 0.0
    if unit in ("N", "N m", "W"):
        for f, p in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
            if big >= f:
                return f, p
    return 1.0, ""


def _power_per_y(records) -> float | None:
    """W of power per unit of C_P objective (to label the price axis in W too)."""
    for r in records:
        if not r or r["status"] not in _GOOD:
            continue
        for c in r.get("constraints", []):
            if c.get("shadow_price") and c.get("shadow_price_power") is not None:
                return float(c["shadow_price_power"]) / float(c["shadow_price"])
    return None


# --------------------------------------------------------------------------- command line


def add_study_parser(subparsers, parents: Sequence[argparse.ArgumentParser] = ()):
    """Add ``study`` to an argparse subparsers object; returns the new parser."""
    p = subparsers.add_parser("study", parents=list(parents),
                              help="run a constraint study (a sweep of a problem)",
                              description=_DESCRIPTION)
    _add_study_arguments(p)
    p.set_defaults(func=cmd_study)
    return p


_DESCRIPTION = ("Solve a base problem along a sweep of one or two of its parameters (e.g. a "
                "cap's bound: the epsilon-constraint Pareto front), by continuation, "
                "optionally in parallel; write study.csv, figures and summary.json to --out "
                "(default results/NAME). A rerun resumes from the points stored in "
                "points.jsonl. Exit 0 only if every point is optimal, 1 if some are not.")


def _add_study_arguments(p: argparse.ArgumentParser) -> None:
    from rotoropt.cli import positive_int as _positive_int  # cli imports this module lazily

    p.add_argument("study", metavar="STUDY", help="study file (.toml)")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/NAME)")
    p.add_argument("--executor", choices=EXECUTORS, default="serial",
                   help="serial (default), process (a process pool) or dask (dask.distributed)")
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="worker processes (default 1 serial, else the CPU count, at most 8)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address (default: a local cluster on 127.0.0.1)")
    p.add_argument("--chunks", type=_positive_int, metavar="N",
                   help="contiguous pieces of the sweep, each started cold (default: workers)")
    p.add_argument("--fresh", action="store_true",
                   help="discard the stored points and solve everything again")
    p.add_argument("--cold", action="store_true",
                   help="no continuation: start every point from the reference blade (stored "
                        "apart from the continuation points)")
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that holds files rotoropt did not write (only "
                        "rotoropt's own files are replaced)")
    p.add_argument("--keep-failed", action="store_true",
                   help="reuse stored points that were not optimal (default: solve them again)")


def cmd_study(args) -> int:
    """Run ``rotoropt study`` from parsed arguments; returns the exit code."""
    from rotoropt.files.outfolder import check_out_arg

    check_out_arg(args.out)
    if args.executor == "serial" and args.workers is not None and args.workers != 1:
        raise InputError("the serial executor runs one point at a time; --workers needs "
                         "--executor process or dask", field="--workers", value=args.workers)
    workers = args.workers
    if workers is None:
        workers = 1 if args.executor == "serial" else max(1, min(os.cpu_count() or 1, 8))
    outcome = run_study(args.study, args.out, workers=workers, executor=args.executor,
                        scheduler=args.scheduler, progress=not args.quiet, chunks=args.chunks,
                        fresh=args.fresh, figures=False if args.no_figures else None,
                        continuation=not args.cold, force=args.force,
                        keep_failed=args.keep_failed, cli=True)
    try:
        print(outcome.describe(), flush=True)
    except BrokenPipeError:  # pragma: no cover
        pass
    return outcome.exit_code


def main_study(argv: Sequence[str] | None = None) -> int:
    """``python -m rotoropt.study.driver STUDY [options]``: 0 complete, 1 partial/failed, 2 input,
    130 interrupted."""
    parser = argparse.ArgumentParser(prog="python -m rotoropt.study.driver", description=_DESCRIPTION)
    _add_study_arguments(parser)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        with interrupts.handling():
            code = cmd_study(args)
            interrupts.check()
            return code
    except KeyboardInterrupt as exc:
        print("\nrotoropt study: interrupted (finished points are stored; run again to "
              "resume)", file=sys.stderr)
        return interrupts.exit_code(exc if isinstance(exc, interrupts.Interrupted) else None)
    except InputError as exc:
        print(f"rotoropt study: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except RotoroptError as exc:
        print(f"rotoropt study: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main_study())
