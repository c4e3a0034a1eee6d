"""The public steps of a design run (:class:`rotoropt.runs.design.DesignRun`) and the shared
pieces under every run: the JSON sanitiser, the atomic writer's bookkeeping mode, the
default results folder.

The steps run by hand must give what :func:`rotoropt.runs.design.run_problem` gives (the
study's point solver and the design+schedule run rely on it), and nothing is written
before ``write``.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from test_problem_file import base_problem, write_problem, write_turbine

from rotoropt.files.atomicfile import atomic_write_text, register_hook
from rotoropt.files.jsonsafe import json_safe
from rotoropt.files.outfolder import results_folder
from rotoropt.problem.reader import load_problem
from rotoropt.runs.design import DesignRun, run_problem
from rotoropt.runs.records import worst_status
from rotoropt.runtime import interrupts


def test_json_safe_turns_nan_and_numpy_into_plain_json():
    data = {"a": np.float64(0.5), "b": float("nan"), "c": [np.int64(3), np.inf, -np.inf],
            "d": np.array([[1.0, np.nan]]), "e": (np.bool_(True), None, "x")}
    out = json_safe(data)
    assert out == {"a": 0.5, "b": None, "c": [3, None, None], "d": [[1.0, None]],
                   "e": [True, None, "x"]}
    assert type(out["a"]) is float and type(out["c"][0]) is int and type(out["e"][0]) is bool
    json.dumps(out, allow_nan=False)  # raises if anything non-finite were left


def test_worst_status_orders_the_verdicts():
    assert worst_status(["optimal", "acceptable"]) == "acceptable"
    assert worst_status(["optimal", "failed", "infeasible"]) == "failed"
    assert worst_status(["optimal", "something else"]) == "something else"
    assert worst_status([]) == "failed"


def test_results_folder_default(tmp_path):
    assert results_folder(None, "abc") == Path("results") / "abc"
    assert results_folder(tmp_path, "abc") == tmp_path


def test_bookkeeping_writes_survive_an_interrupt_and_skip_the_hooks(tmp_path):
    seen = []
    register_hook(seen.append)
    try:
        with interrupts.handling():
            with pytest.raises(KeyboardInterrupt):  # a Ctrl-C that arrived earlier
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)
            assert interrupts.received() == signal.SIGINT
            with pytest.raises(interrupts.Interrupted):
                atomic_write_text(tmp_path / "result.txt", "x")
            assert not (tmp_path / "result.txt").exists()
            atomic_write_text(tmp_path / "manifest.json", "{}", bookkeeping=True)
            atomic_write_text(tmp_path / "other.json", "[]")  # still refused afterwards
    except interrupts.Interrupted:
        pass
    finally:
        register_hook(seen.append, remove=True)
    assert not (tmp_path / "other.json").exists()
    assert (tmp_path / "manifest.json").read_text() == "{}"
    assert seen == []  # neither write announced itself: one refused, one bookkeeping
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("steps")
    write_turbine(d)
    write_problem(d, base_problem())
    return d


def test_the_steps_by_hand_give_the_run(folder):
    problem = load_problem(folder / "problem.toml")
    before = sorted(p.name for p in folder.iterdir())
    run = DesignRun(problem).prepare()
    rec = run.solve([0], "design")
    # solve gives IPOPT's verdict alone; verify adds the float check and the fresh model
    assert rec.verification is None and rec.analyses == []
    run.verify(rec)
    assert rec.status == "optimal" and rec.verification.passed
    assert rec.rotor is not None and len(rec.analyses) == 1
    assert abs(rec.analyses[0].cp - float(rec.result.cp[0])) <= 1e-6
    assert sorted(p.name for p in folder.iterdir()) == before  # nothing written before write()

    outcome = run_problem(problem, folder / "out")
    s = outcome.summary
    assert s["status"] == "optimal"
    assert math.isclose(s["points"][0]["CP"], float(rec.result.cp[0]), rel_tol=0, abs_tol=1e-9)
    np.testing.assert_allclose(s["designs"][0]["chord_m"], rec.result.chord, rtol=0, atol=1e-9)
    # the reference blade's bounds: the thrust cap is 97 % of the reference thrust
    (cap,) = [c for c in rec.constraints if c.name == "thrust cap"]
    assert math.isclose(cap.bound, 0.97 * run.references[0].thrust, rel_tol=1e-12)

    out = folder / "by_hand"
    out.mkdir()
    run.write(rec, out)
    assert set(rec.files) >= {"blade.csv", "blade_aerodyn15.dat", "blade_windio.yaml"}
    assert all((out / f).is_file() for f in rec.files)
