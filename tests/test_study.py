"""Constraint studies (:mod:`rotoropt.study.spec`): sweeps, fronts, executors, resuming, infeasibility.

Every study here runs on the small synthetic turbine of ``test_problem_file.py`` (12
stations, one azimuth sector, ~0.05-0.1 s a solve): maximum C_P at TSR 7 with a chord
cap and a thrust cap swept as a fraction of the reference blade's thrust (the
ε-constraint front of C_P against thrust). The checks:

* the shadow price of the cap at each point equals the central finite-difference slope
  of the front from its neighbours within 1 % (the front is smooth and the spacing
  2.5 % of the reference thrust; the truncation error of the central difference is
  ~0.1 % here), and the front is monotone (a looser cap never gives less C_P);
* serial, a spawn process pool (2 workers) and a Dask LocalCluster on 127.0.0.1 (2
  workers; skipped if dask is missing) give the same statuses and objectives within
  1e-9 relative, every other number of the table within 1e-6 (IPOPT tol = 1e-9; the
  serial run is one chunk, so the pool's second chunk starts from another point); a
  serial run with the pool's two chunks gives identical numbers;
* a study interrupted after 3 points (KeyboardInterrupt from the ``on_point`` hook) and
  run again solves only the missing points and gives the same table; a truncated last
  line in the store is discarded;
* a sweep into infeasibility (a power floor with a tightening thrust cap) marks the
  points infeasible with the thrust cap and the power floor named, keeps the others,
  and ends ``partial`` with exit code 1;
* bad study files are refused before any solve, naming the study file and the key.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_problem_file import base_problem, dump_toml, write_turbine

from rotoropt.cli import study as study_cli
from rotoropt.errors import InputError
from rotoropt.nlp import spec as nlp
from rotoropt.study import spec as study
from rotoropt.study.driver import run_study
from rotoropt.study.paths import parse_path, resolve_path
from rotoropt.study.points import clear_cache
from rotoropt.study.report import read_table
from rotoropt.study.spec import VOLATILE_COLUMNS, load_study
from rotoropt.study.store import read_store

FRACTIONS = dict(start=0.9, stop=0.7, num=9)
PARAM = "constraints.thrust cap.bound_fraction_of_reference"


def _base_doc() -> dict:
    doc = base_problem()
    doc["name"] = "small_base"
    doc["constraints"] = [
        {"kind": "max_chord", "bound": 3.5},
        {"kind": "thrust", "name": "thrust cap", "point": 0, "bound_fraction_of_reference": 0.9},
    ]
    return doc


def _study_text(name: str = "cap", *, sweeps: list[dict] | None = None, extra: str = "",
                base: str = "base.toml") -> str:
    sweeps = sweeps or [dict(parameter=PARAM, **FRACTIONS)]
    parts = [f'name = "{name}"', f'base = "{base}"', extra]
    for s in sweeps:
        parts.append("[[sweep]]")
        parts += [f"{k} = {json.dumps(v)}" for k, v in s.items()]
    return "\n".join(parts) + "\n"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    write_turbine(d)
    (d / "base.toml").write_text(dump_toml(_base_doc()), encoding="utf-8")
    (d / "cap.toml").write_text(_study_text(), encoding="utf-8")
    return d


@pytest.fixture(scope="module")
def reference(folder):
    """The uninterrupted serial run of the 9-point thrust-cap study, with figures."""
    clear_cache()
    return run_study(folder / "cap.toml", folder / "ref")


def _rows(outcome_or_path):
    path = outcome_or_path if not hasattr(outcome_or_path, "out_dir") else \
        outcome_or_path.out_dir / "study.csv"
    return read_table(path)


def _same_table(a, b, *, rel: float = 0.0):
    """Equal rows except the volatile columns; numbers within ``rel`` if given."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            if k in VOLATILE_COLUMNS:
                continue
            if rel and ra[k] != rb[k]:
                try:
                    x, y = float(ra[k]), float(rb[k])
                except ValueError:
                    assert ra[k] == rb[k], (ra["index"], k)
                    continue
                assert math.isclose(x, y, rel_tol=rel, abs_tol=1e-12), (ra["index"], k, x, y)
            elif not rel:
                assert ra[k] == rb[k], (ra["index"], k, ra[k], rb[k])


def _same_objectives(a, b, rel: float = 1e-9):
    """Same statuses; objectives (C_P) equal within the solver tolerance."""
    assert [r["status"] for r in a] == [r["status"] for r in b]
    for ra, rb in zip(a, b):
        assert math.isclose(float(ra["objective_CP"]), float(rb["objective_CP"]), rel_tol=rel)


# --------------------------------------------------------------------------- paths


def test_parse_and_resolve_paths():
    assert parse_path("points[0].tsr") == [("key", "points"), ("index", 0), ("key", "tsr")]
    assert parse_path('constraints["a.b"].bound') == [("key", "constraints"), ("name", "a.b"),
                                                      ("key", "bound")]
    for bad in ("", "a..b", "a.", "a[x]", "a[0]b", '[0].a', 'a["b].c'):
        with pytest.raises(ValueError):
            parse_path(bad)
    doc = _base_doc()
    t = resolve_path(doc, "constraints.thrust cap.bound")  # by name, a key not yet given
    assert t.canonical == "constraints[1].bound" and not t.exists and t.array == "constraints"
    assert resolve_path(doc, "constraints.max chord.bound").canonical == "constraints[0].bound"
    assert resolve_path(doc, "points.design.tsr").canonical == "points[0].tsr"
    assert resolve_path(doc, "points.point 0.wind").exists
    for bad in ("constraints.nope.bound", "points[2].tsr", "model.tilt.x", "constraints[0]"):
        with pytest.raises(ValueError):
            resolve_path(doc, bad)


# --------------------------------------------------------------------------- input errors


@pytest.mark.parametrize("text, key, words", [
    (_study_text(extra="colour = 1"), "colour", "unknown key"),
    (_study_text(sweeps=[dict(parameter="constraints.thrust kap.bound", values=[1e5])]),
     "sweep[0].parameter", "no element named"),
    (_study_text(sweeps=[dict(parameter="points[1].tsr", values=[7.0])]),
     "sweep[0].parameter", "has 1 element"),
    (_study_text(sweeps=[dict(parameter="model.colour", values=[1])]),
     "sweep[0].parameter", "unknown key"),
    (_study_text(sweeps=[dict(parameter=PARAM, values=[0.9], nmu=3)]), "sweep[0].nmu",
     "unknown key"),
    (_study_text(sweeps=[dict(parameter="constraints.thrust cap.bound", values=[1e5, -1.0])]),
     "sweep[0].values[1]", "must be > 0"),
    (_study_text(sweeps=[dict(parameter=PARAM, start=0.9, stop=0.7, step=0.1)]),
     "sweep[0].step", "goes away"),
    (_study_text(sweeps=[dict(parameter=PARAM, start=0.9, stop=0.7)]), "sweep[0].num",
     "exactly one of num and step"),
    (_study_text(extra='[front]\nmethod = "weighted-sum"'), "front.method", "epsilon"),
    (_study_text(extra='[front]\nconstraint = "tip cap"'), "front.constraint", "no constraint"),
    (_study_text(extra='[set]\n"model.colour" = 1'), 'set."model.colour"', "unknown key"),
    (_study_text(base="missing.toml"), "base", "not found"),
    (_study_text(sweeps=[dict(parameter=PARAM, values=[0.9]), dict(parameter=PARAM,
                                                                   values=[0.8])]),
     "sweep[1].parameter", "swept twice"),
], ids=lambda v: v if isinstance(v, str) and len(v) < 40 else "")
def test_bad_study_files_are_refused_before_any_solve(folder, monkeypatch, text, key, words):
    def refuse(self, *a, **k):
        raise AssertionError("a solve started although the study is invalid")

    monkeypatch.setattr(nlp.SANDProblem, "solve", refuse)
    path = folder / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        run_study(path, folder / "bad_out")
    err = info.value
    assert err.field == key, str(err)
    assert err.source is not None and err.source.endswith("bad.toml"), str(err)
    assert words in str(err), str(err)
    assert not (folder / "bad_out").exists()


def test_set_and_add_constraints_change_the_base(folder):
    (folder / "set.toml").write_text(_study_text(
        extra='[set]\nmodel.n_sectors = 1\n"points[0].tsr" = 7.5\n'
              '[[add_constraints]]\nkind = "min_chord"\nbound = 0.3\n',
        sweeps=[dict(parameter="constraints.min chord.bound", values=[0.3, 0.4])]),
        encoding="utf-8")
    s = load_study(folder / "set.toml")
    assert [p.doc["points"][0]["tsr"] for p in s.points] == [7.5, 7.5]
    assert s.points[1].doc["constraints"][2] == {"kind": "min_chord", "bound": 0.4}
    assert s.points[0].doc["model"]["n_sectors"] == 1
    assert s.front_constraint == "min chord" and s.front_kind == "min_chord"
    # a bound replaces the fraction the base gives
    s2 = study.study_from_dict({"base": "base.toml", "sweep": [
        {"parameter": "constraints.thrust cap.bound", "values": [1e5]}]},
        source="x.toml", folder=folder)
    c = s2.points[0].doc["constraints"][1]
    assert c["bound"] == 1e5 and "bound_fraction_of_reference" not in c


# --------------------------------------------------------------------------- the front


def test_front_is_monotone_and_prices_are_its_slope(reference):
    o = reference
    assert o.status == "complete" and o.exit_code == 0, o.describe()
    assert o.solved == 9 and o.reused == 0
    rows = _rows(o)
    assert [r["status"] for r in rows] == ["optimal"] * 9
    assert all(r["verified"] == "True" for r in rows)
    # continuation: each point started from its predecessor
    assert [r["warm_start_from"] for r in rows] == [""] + [str(i) for i in range(8)]
    bound = np.array([float(r["thrust cap.bound_N"]) for r in rows])
    cp = np.array([float(r["objective_CP"]) for r in rows])
    price = np.array([float(r["thrust cap.shadow_price_CP_per_N"]) for r in rows])
    price_w = np.array([float(r["thrust cap.shadow_price_W_per_N"]) for r in rows])
    thrust = np.array([float(r["thrust_N"]) for r in rows])
    assert np.all(np.diff(bound) < 0)  # the sweep tightens the cap
    assert np.all(thrust <= bound * (1 + 1e-6))
    assert all(r["thrust cap.active"] == "True" for r in rows)
    # monotone: a looser cap never gives less C_P
    assert np.all(np.diff(cp) < 0)
    # the shadow price is the slope of the front: central differences within 1 %
    fd = (cp[2:] - cp[:-2]) / (bound[2:] - bound[:-2])
    assert np.all(price > 0)
    np.testing.assert_allclose(price[1:-1], fd, rtol=1e-2)
    # in W of power per N: times 1/2 rho A V^3
    q = 0.5 * 1.225 * np.pi * 40.0**2 * 8.0**3
    np.testing.assert_allclose(price_w, price * q, rtol=1e-9)
    s = json.loads((o.out_dir / "summary.json").read_text())
    chk = s["front"]["checks"]
    assert chk["monotone"] and chk["price_vs_fd_points"] == 7
    assert chk["price_vs_fd_max_rel_diff"] < 1e-2
    assert s["status"] == "complete" and s["counts"]["optimal"] == 9
    for name in ("study.csv", "points.jsonl", "study.json", "front.png", "blades.png",
                 "summary.json"):
        assert (o.out_dir / name).stat().st_size > 0, name
    assert not list(o.out_dir.glob(".*.tmp"))
    text = o.describe()
    assert "cap: complete" in text and "W of power per N" in text and "monotone" in text


# --------------------------------------------------------------------------- executors


def test_process_pool_gives_the_same_table(folder, reference):
    o = run_study(folder / "cap.toml", folder / "pool", workers=2, executor="process",
                  figures=False)
    assert o.status == "complete" and o.summary["chunks"] == 2
    rows = _rows(o)
    # the second chunk (points 4-8) starts cold at point 4 (serial: warm from point 3)
    assert o.study.chunks(2) == [[0, 1, 2, 3], [4, 5, 6, 7, 8]]
    assert rows[4]["warm_start_from"] == "" and rows[4]["started_from"] == "reference blade"
    assert _rows(reference)[4]["warm_start_from"] == "3"
    _same_table(_rows(reference), rows, rel=1e-6)
    _same_objectives(_rows(reference), rows)
    # same chunks in serial: the same NLPs from the same starts, the same numbers
    s2 = run_study(folder / "cap.toml", folder / "serial2", chunks=2, figures=False)
    _same_table(rows, _rows(s2))


def test_dask_local_cluster_gives_the_same_table(folder, reference):
    pytest.importorskip("dask.distributed", reason="dask is optional: pip install -e .[dask]")
    o = run_study(folder / "cap.toml", folder / "dask", workers=2, executor="dask",
                  figures=False)
    assert o.status == "complete" and o.summary["executor"] == "dask"
    _same_table(_rows(reference), _rows(o), rel=1e-6)
    _same_objectives(_rows(reference), _rows(o))
    workers = {r["worker"] for r in o.records}
    assert len(workers) >= 1 and all(":" in w for w in workers)


# --------------------------------------------------------------------------- resuming


def test_interrupted_study_resumes_without_recomputing(folder, reference, monkeypatch):
    out = folder / "resume"
    calls = []
    real = nlp.SANDProblem.solve

    def counting(self, *a, **k):
        calls.append(1)
        return real(self, *a, **k)

    monkeypatch.setattr(nlp.SANDProblem, "solve", counting)

    def stop_after_3(rec, n):
        if n == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(folder / "cap.toml", out, on_point=stop_after_3, figures=False)
    assert len(calls) == 3
    stored, notes = read_store(out / "points.jsonl")
    assert len(stored) == 3 and not notes
    assert not (out / "summary.json").exists() and not (out / "study.csv").exists()
    # an interrupted write: half a line at the end of the store
    with open(out / "points.jsonl", "ab") as f:
        f.write(b'{"v": 1, "key": "abc", "status": "opti')
    stored, notes = read_store(out / "points.jsonl")
    assert len(stored) == 3 and "truncated" in notes[0]
    calls.clear()
    o = run_study(folder / "cap.toml", out, figures=False)
    assert len(calls) == 6, "the first 3 points were solved again"
    assert o.solved == 6 and o.reused == 3 and o.status == "complete"
    lines = (out / "points.jsonl").read_bytes().split(b"\n")
    assert lines[-1] == b"" and all(json.loads(x) for x in lines[:-1])  # the half line is gone
    ref, got = _rows(reference), _rows(o)
    # the stored points come back as they were (solve times included) ...
    first = {r["index"]: r for r in stored.values()}
    assert [o.records[i]["solve_time_s"] for i in range(3)] == \
        [first[i]["solve_time_s"] for i in range(3)]
    # ... and the table is that of the uninterrupted run (identical here; BLAS may move the
    # last bits of a point solved again in another process)
    _same_table(ref, got, rel=1e-6)
    _same_objectives(ref, got)
    # the resumed point 3 was warm-started from the stored point 2, as in the first run
    assert got[3]["warm_start_from"] == ref[3]["warm_start_from"] == "2"
    # a third run solves nothing
    calls.clear()
    o3 = run_study(folder / "cap.toml", out, figures=False)
    assert not calls and o3.reused == 9
    assert _rows(o3) == got  # everything from the store: identical, times included


def test_ctrl_c_inside_ipopt_is_no_result(folder, monkeypatch):
    """CasADi catches a Ctrl-C inside IPOPT and returns a stopped solve: not a point result."""
    import os
    import signal

    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        pytest.skip("Ctrl-C does not have Python's default handler here")
    real = nlp.SANDProblem.solve
    calls = []

    def swallowing(self, *a, **k):
        calls.append(1)
        if len(calls) == 2:
            try:  # what CasADi does with a KeyboardInterrupt raised in IPOPT's callback
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(1000):
                    pass
            except KeyboardInterrupt:
                res = real(self, *a, **k)
                res.status, res.solver_status = "failed", "NonIpopt_Exception_Thrown"
                return res
        return real(self, *a, **k)

    monkeypatch.setattr(nlp.SANDProblem, "solve", swallowing)
    out = folder / "ctrl_c"
    with pytest.raises(KeyboardInterrupt):
        run_study(folder / "cap.toml", out, figures=False)
    stored, _ = read_store(out / "points.jsonl")
    assert [r["status"] for r in stored.values()] == ["optimal"]  # the stopped solve is not kept


# --------------------------------------------------------------------------- infeasibility


def test_sweep_into_infeasibility_marks_points_and_keeps_the_rest(folder):
    doc = _base_doc()
    # C_P 0.39 at 8 m/s: the caps at 0.70 and above allow it, those at 0.65 and below do not
    q = 0.5 * 1.225 * np.pi * 40.0**2 * 8.0**3
    doc["constraints"].append({"kind": "power_min", "name": "power floor", "point": 0,
                               "bound": 0.39 * q})
    (folder / "floor.toml").write_text(dump_toml(doc), encoding="utf-8")
    (folder / "infeasible.toml").write_text(_study_text(
        "infeasible", base="floor.toml",
        sweeps=[dict(parameter=PARAM, values=[0.8, 0.75, 0.7, 0.65, 0.6])]), encoding="utf-8")
    o = run_study(folder / "infeasible.toml", folder / "infeasible", figures=True)
    rows = _rows(o)
    assert [r["status"] for r in rows] == ["optimal"] * 3 + ["infeasible"] * 2
    named_any = set()
    for r in rows[3:]:
        named = set(r["violated"].split(";")) | set(r["active"].split(";"))
        assert "power floor" in named, r
        named_any |= named
        assert r["objective_CP"] == ""  # no value for a point without a design
    # one infeasible point names both sides of the conflict; the other may stop on its
    # iteration limit at an iterate that violates only the power floor (which one does
    # depends on IPOPT's path, down to the last bits of the derivatives)
    assert {"thrust cap", "power floor"} <= named_any
    for r in rows[:3]:
        assert float(r["CP"]) >= 0.39 - 1e-9 and r["power floor.active"] in ("True", "False")
    assert o.status == "partial" and o.exit_code == 1
    s = json.loads((o.out_dir / "summary.json").read_text())
    assert s["status"] == "partial" and s["exit_code"] == 1
    assert s["counts"] == {"optimal": 3, "acceptable": 0, "infeasible": 2, "failed": 0}
    assert [p["index"] for p in s["not_optimal"]] == [3, 4]
    assert all("power floor" in p["violated"] + p["active"] for p in s["not_optimal"])
    # the infeasible points are not a warm start: point 4 starts from point 2, the last good
    assert rows[4]["warm_start_from"] == "2"
    text = o.describe()
    assert "partial" in text and "2 infeasible" in text and "power floor" in text
    assert (o.out_dir / "front.png").is_file()


# --------------------------------------------------------------------------- 2-D and CLI


def test_two_dimensional_sweep_in_snake_order_with_contour(folder):
    (folder / "grid.toml").write_text(_study_text("grid", sweeps=[
        dict(parameter=PARAM, values=[0.9, 0.8]),
        dict(parameter="points[0].tsr", values=[6.5, 7.0, 7.5])]), encoding="utf-8")
    s = load_study(folder / "grid.toml")
    assert s.shape == (2, 3)
    assert [s.points[i].ij for i in s.order] == [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)]
    o = run_study(s, folder / "grid")
    assert o.status == "complete", o.describe()
    rows = _rows(o)
    assert [(r["i"], r["j"]) for r in rows] == [("0", "0"), ("0", "1"), ("0", "2"),
                                                 ("1", "0"), ("1", "1"), ("1", "2")]
    # (1, 2) follows (0, 2) in snake order
    assert rows[5]["warm_start_from"] == "2" and rows[3]["warm_start_from"] == "4"
    assert (o.out_dir / "contour.png").is_file() and (o.out_dir / "front.png").is_file()
    assert len(o.summary["front"]["points"]) == 6


def test_schedule_study_sweeps_the_thrust_cap(tmp_path):
    """A schedule problem (rotoropt.runs.schedule) along a thrust cap: AEP front, Wh per N.

    Runs unconditionally: the bundled IEA-15-240-RWT needs no optional package, and a
    schedule study that cannot import its own runner is a failure, not a skip."""
    sched = {"name": "sched", "kind": "schedule", "turbine": "IEA-15-240-RWT", "n_stations": 20,
             "model": {"tilt": False, "n_sectors": 1},
             "control": {"from_turbine": True, "thrust_cap": 2.0e6, "a_max": False},
             "wind": {"start": 6.0, "stop": 14.0, "step": 1.0}, "energy": {"iec_class": "I"},
             "surface": {"enabled": False}, "output": {"figures": False}}
    (tmp_path / "sched.toml").write_text(dump_toml(sched), encoding="utf-8")
    (tmp_path / "s.toml").write_text(_study_text("aep", base="sched.toml", sweeps=[
        dict(parameter="control.thrust_cap", values=[1.81e6, 1.80e6, 1.79e6])]),
        encoding="utf-8")
    s = load_study(tmp_path / "s.toml")
    assert s.kind == "schedule" and s.front_constraint == "thrust cap"
    o = run_study(s, tmp_path / "out")
    assert o.status == "complete", o.describe()
    rows = _rows(o)
    aep = [float(r["objective_Wh"]) for r in rows]
    assert aep[0] > aep[1] > aep[2]  # monotone in the cap
    caps = [1.81e6, 1.80e6, 1.79e6]
    assert [float(r["thrust cap.bound_N"]) for r in rows] == caps
    assert all(float(r["max_thrust_N"]) <= c * (1 + 1e-6) for r, c in zip(rows, caps))
    # the AEP price of the cap (Wh per N) is the slope of the front
    price = float(rows[1]["thrust cap.shadow_price_Wh_per_N"])
    fd = (aep[0] - aep[2]) / (caps[0] - caps[2])
    assert price > 0 and abs(price / fd - 1) < 0.02
    assert (o.out_dir / "front.png").is_file() and (o.out_dir / "schedules.png").is_file()


def test_command_line_helpers(folder, reference, capsys):
    import argparse
    import shutil

    out = folder / "cli"
    out.mkdir()
    shutil.copy(reference.out_dir / "points.jsonl", out / "points.jsonl")
    parser = argparse.ArgumentParser(prog="rotoropt")
    sub = parser.add_subparsers(dest="command")
    study_cli.add_study_parser(sub)
    args = parser.parse_args(["study", str(folder / "cap.toml"), "--out", str(out), "--quiet",
                              "--no-figures"])
    assert args.func is study_cli.cmd_study
    assert args.func(args) == 0  # everything reused from the copied store
    text = capsys.readouterr().out
    assert "cap: complete" in text and "9 reused" in text
    assert _rows(out / "study.csv") == _rows(reference)
    assert study_cli.main_study([str(folder / "nothing.toml")]) == 2
    assert "not found" in capsys.readouterr().err
