"""Running a study: the folder, the store, the chains of warm-started points, the figures.

:func:`run_study` checks the options, opens the results folder (one writer; the store
and the study definition outlive an interrupted run), reuses the stored points whose
key still matches, drives the chunks as chains of one-point tasks on an executor
(:mod:`rotoropt.study.executors`, tasks :func:`rotoropt.study.points.solve_study_point`),
stores every finished point as it arrives, and writes ``study.csv``, the figures and
``summary.json`` (:mod:`rotoropt.study.report`). The study file and its sweeps are
described in :mod:`rotoropt.study.spec`.

Order, continuation and parallel runs
-------------------------------------
A 1-D sweep is solved in the order of its values, a 2-D sweep in snake order (the
second parameter forward, then backward, ...), so consecutive points are neighbours.
The solve order is split into ``chunks`` contiguous pieces (default 1 for the
serial executor, ``workers`` otherwise); within a chunk each point is warm-started
from the last *good* (optimal or acceptable) point before it, the first point of a
chunk starts cold (``continuation=False``, ``--cold``: every point starts cold, for
comparison). Where the last two good points and the next lie on one line of swept
values, a design point first starts from the linear extrapolation of the two (primal
and dual, :func:`rotoropt.study.resolve.extrapolated_state`), and from the last one if
that does not end optimal; a chunk's points re-solve one problem with new bounds
(:class:`rotoropt.study.resolve.ResolvedProblem`). An infeasible or failed point is
recorded and the chunk goes on.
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
  flushed as the point finishes and fsynced about once a second and at the end (Ctrl-C
  is held back during the write); keyed by a
  hash of the point's complete problem table. A rerun reuses every stored point whose
  problem is unchanged (and its warm-start state), so a resumed study solves only the
  missing points and gives the same table as an uninterrupted one with the same chunks.
  The reader discards a truncated last line (and a run cuts it off before appending).
  ``fresh=True`` (``--fresh``) starts the store over. A Ctrl-C inside IPOPT (which
  CasADi turns into a stopped solve) is never stored as a failed point; with a
  process pool the workers ignore Ctrl-C and finish their current point, which is
  stored before the run stops.
* ``study.json`` — the study definition and its points (written at the start).
* ``study.csv`` — one row per point in sweep order (see :data:`rotoropt.study.spec.VOLATILE_COLUMNS`).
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
Point solvers are looked up by the problem's ``kind`` in
:data:`rotoropt.study.points.POINT_SOLVERS`
(``solver(problem, warm_state, anchor_start=True) -> record``):

* ``design`` (chord/twist design problems): the SAND solve with warm starts, as above;
* ``schedule`` and ``design+schedule``: :func:`rotoropt.runs.schedule.run_schedule_problem`
  with figures and the C_P surface off. The objective is the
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

import concurrent.futures as cf
import contextlib
import os
import time
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from rotoropt.errors import InputError, RotoroptError
from rotoropt.files.atomicfile import write_csv, write_json
from rotoropt.files.inputfile import tracking
from rotoropt.files.outfolder import open_folder, results_folder
from rotoropt.formats.turbine import load_turbine
from rotoropt.problem.reader import problem_from_dict
from rotoropt.runs.records import GOOD_STATUSES
from rotoropt.runtime import interrupts
from rotoropt.runtime.progress import StudyProgress
from rotoropt.study.executors import open_executor, require_dask
from rotoropt.study.points import (
    OBJECTIVE_UNITS,
    SCHEDULE_FRONTS,
    remember_inputs,
    solve_study_point,
)
from rotoropt.study.report import (
    bound_unit,
    constraint_report,
    describe_summary,
    front_data,
    study_summary,
    study_table,
)
from rotoropt.study.resolve import PREDICTOR_ORDER, extrapolation_weights
from rotoropt.study.spec import EXECUTORS, Study, StudyPoint, load_study
from rotoropt.study.store import PointStore, point_key, read_store

__all__ = ["StudyOutcome", "run_study"]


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
        ``serial``, ``process`` or ``dask`` (:data:`rotoropt.study.spec.EXECUTORS`).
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
        require_dask()
    if scheduler is not None and executor != "dask":
        raise InputError(f"a scheduler address is used by the dask executor only, not by "
                         f"'{executor}'", field="--scheduler" if cli else "scheduler",
                         value=scheduler)
    if scheduler is not None:
        _check_scheduler(scheduler, cli)
    out_dir = results_folder(out, study.name)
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
    cache: dict[tuple, dict[str, str]] = {}
    rotors, problems = {}, {}
    out = []
    for p in study.points:
        with tracking() as seen:
            prob = problem_from_dict(p.doc, source=study.base_source, folder=study.folder,
                                     default_name=p.doc.get("name", "problem"))
        problems[id(p.doc)] = (p.doc, prob)
        spec = (prob.turbine_spec, prob.n_stations)
        if spec not in cache:
            with tracking() as files:
                rotors[spec] = load_turbine(prob.turbine_spec, n_stations=prob.n_stations)
            cache[spec] = files
        out.append({**seen, **cache[spec]})
    remember_inputs(rotors, problems)  # a serial run uses these instead of reading again
    return out


def _run_in_folder(study: Study, folder, out_dir: Path, inputs, t0: float, *, workers,
                   executor, scheduler, progress, chunks, fresh, figures, continuation,
                   keep_failed, on_point) -> StudyOutcome:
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
            if rec["status"] not in GOOD_STATUSES and not keep_failed:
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

    def task_for(i: int, c: dict) -> dict:
        p = study.points[i]
        good = c["good"] if continuation else []
        warm = good[0] if good else None
        weights = None if len(good) < 2 else extrapolation_weights(
            [study.points[j].values for j, _ in good], p.values)
        return {"doc": p.doc, "source": study.base_source, "folder": study.folder,
                "kind": study.kind, "index": p.index, "ij": p.ij,
                "values": p.values, "key": key_of(p),
                "warm": None if warm is None else warm[1],
                "warm_from": None if warm is None else warm[0],
                "history": None if weights is None else [s for _, s in good[:len(weights)]],
                "weights": weights, "anchor_start": continuation}

    def advance(c: dict, i: int, rec: dict) -> None:
        # the last good points of the chain, newest first: the warm start and the
        # predictor's points
        if rec["status"] in GOOD_STATUSES and rec.get("state"):
            c["good"] = [(i, rec["state"])] + c["good"][:PREDICTOR_ORDER]
        c["pos"] += 1

    chains = [{"order": ch, "pos": 0, "good": []} for ch in layout]
    # the task function is module-level in rotoropt.study.points: process pools and Dask
    # pickle a reference to it, not a module's globals
    task_fn = solve_study_point

    def next_task(c: dict) -> dict | None:
        while c["pos"] < len(c["order"]):
            i = c["order"][c["pos"]]
            r = records[i]
            if r is None:
                return task_for(i, c)
            advance(c, i, r)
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
                + (f", objective {obj:.6g}" if obj is not None and rec["status"] in GOOD_STATUSES
                   else "") + f", {rec.get('iterations')} it, {rec.get('solve_time_s', 0):.2f} s")
        advance(c, i, rec)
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
                with contextlib.suppress(Exception):
                    store.sync()
                raise
        store.sync()
    except BrokenProcessPool as exc:
        done = sum(r is not None for r in records)
        raise RotoroptError(f"a worker process of the study died ({exc}); the {done} finished "
                            f"point(s) are stored in {store.path}: run again to resume") from None
    finally:
        if bar:
            bar.close()

    fronts = front_data(study, records)
    header, rows = study_table(study, records)
    write_csv(out_dir / "study.csv", header, rows)
    files = ["study.csv", "points.jsonl", "study.json"]
    do_fig = study.figures if figures is None else figures
    if do_fig:
        files += _figures(study, records, fronts, out_dir, messages)
    files.append("summary.json")
    summary = study_summary(study, records, fronts, out=out_dir, executor=executor, workers=workers,
                       chunks=len(layout), solved=solved, reused=reused,
                       wall=time.perf_counter() - t0, messages=messages, files=files)
    write_json(out_dir / "summary.json", summary)
    return StudyOutcome(study=study, out_dir=out_dir, status=summary["status"],
                        records=records, summary=summary, header=header, rows=rows,
                        solved=solved, reused=reused, messages=messages)


def _figures(study: Study, records, fronts, out: Path, messages: list[str]) -> list[str]:
    from rotoropt.plots import study as sp  # matplotlib only when figures are drawn

    files = []
    obj_unit = OBJECTIVE_UNITS[study.objective]
    first = study.sweeps[0]
    rep = next((constraint_report(r, study.front_constraint) for r in records if r and
                study.front_constraint and constraint_report(r, study.front_constraint)), None)
    if fronts and rep is not None:
        x_unit = bound_unit(rep)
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
            y = [r["objective"] if r and r["status"] in GOOD_STATUSES else float("nan") for r in records]
            sp.plot_objective(xs, y, [r["status"] if r else "not solved" for r in records],
                              out / "front.png", title=f"{study.name}: {study.objective}",
                              xlabel=first.label, ylabel=obj_unit)
            files.append("front.png")
    axis = next((a for a, s in enumerate(study.sweeps) if s.constraint ==
                 study.front_constraint or s.canonical in SCHEDULE_FRONTS), 0)
    sch = [(p.values[axis], r["schedule"]) for p, r in zip(study.points, records)
           if r and r["status"] in GOOD_STATUSES and r.get("schedule")]
    if sch and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v, _ in sch):
        sp.plot_schedules([(float(v), {k: np.asarray(x, float) for k, x in d.items()})
                           for v, d in sch], out / "schedules.png",
                          title=f"{study.name}: schedules along the sweep",
                          cbar_label=study.sweeps[axis].label)
        files.append("schedules.png")
    curves = []
    for p, r in zip(study.points, records):
        if r and r["status"] in GOOD_STATUSES and r.get("chord_m") and r.get("r_m"):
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
                if r and r["status"] in GOOD_STATUSES:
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
        if not r or r["status"] not in GOOD_STATUSES:
            continue
        for c in r.get("constraints", []):
            if c.get("shadow_price") and c.get("shadow_price_power") is not None:
                return float(c["shadow_price_power"]) / float(c["shadow_price"])
    return None
