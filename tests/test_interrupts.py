"""Ctrl-C and kill at several moments of real runs: no result is left, the rerun completes.

A handful of subprocesses (each costs the interpreter's start-up): a design run
(SIGINT as the solve starts, SIGTERM a moment later), a serial study and a
process-pool study (SIGTERM / SIGINT after the first stored point) and a schedule run
(SIGINT during the continuation over wind speeds). Each must exit 130 (SIGINT) or 143
(SIGTERM), print "interrupted", leave no summary.json, no table and no lock, keep the
study store consistent, and the next run must give the uninterrupted result. In-process
tests cover CasADi's own handling of Ctrl-C: a solve it stopped and reported as
failed (or, for a schedule, completed), and a RuntimeError from a mapped call that
mentions KeyboardInterrupt.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_problem_file import base_problem, dump_toml, write_turbine
from test_schedule_run import schedule_doc
from test_study import _same_objectives, _same_table

from rotoropt import cli
from rotoropt.nlp import spec as nlp
from rotoropt.runs import schedule as schedule_run
from rotoropt.runtime import interrupts
from rotoropt.study.driver import run_study
from rotoropt.study.points import clear_cache
from rotoropt.study.report import read_table
from rotoropt.study.store import read_store

SWEEP = ('[[sweep]]\nparameter = "constraints.thrust cap.bound_fraction_of_reference"\n'
         "values = [0.97, 0.95, 0.93, 0.91]\n[output]\nfigures = false\n")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("interrupts")
    write_turbine(d)
    (d / "problem.toml").write_text(dump_toml(base_problem()))
    doc = base_problem()
    doc["name"] = "base"
    (d / "base.toml").write_text(dump_toml(doc))
    (d / "study.toml").write_text(f'name = "s"\nbase = "base.toml"\n{SWEEP}')
    (d / "sched.toml").write_text(dump_toml(schedule_doc(surface={"enabled": False})))
    return d


@pytest.fixture(scope="module")
def reference(folder):
    """The uninterrupted design run and study, in-process."""
    assert cli.main(["run", str(folder / "problem.toml"), "--out", str(folder / "ref_run"),
                     "--quiet"]) == 0
    clear_cache()
    o = run_study(folder / "study.toml", folder / "ref_study")
    assert o.status == "complete"
    return {"run": json.loads((folder / "ref_run" / "summary.json").read_text()),
            "study": read_table(folder / "ref_study" / "study.csv")}


def _interrupt(argv, cwd: Path, *, sig: int, after: str | None = None,
               stored: Path | None = None, delay: float = 0.0):
    """Start ``rotoropt ARGV``, send ``sig`` ``delay`` s after a stderr line containing
    ``after`` or after the first record in the store ``stored`` (the progress bar is
    redrawn only every few seconds in a log, so a study is watched through its store);
    returns (exit status, stderr)."""
    proc = subprocess.Popen([sys.executable, "-m", "rotoropt", *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()

    def ready() -> bool:
        if after is not None and any(after in line for line in list(lines)):
            return True
        if stored is not None and stored.is_file():
            return stored.read_text(encoding="utf-8").count("\n") >= 1
        return False

    sent = False
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        if ready():
            time.sleep(delay)
            proc.send_signal(sig)
            sent = True
            break
        time.sleep(0.01)
    code = proc.wait(timeout=300)
    reader.join(timeout=10)
    proc.stdout.close()
    proc.stderr.close()
    assert sent, "".join(lines)
    return code, "".join(lines)


def _nothing_finished(out: Path, *tables: str) -> None:
    assert not (out / "summary.json").exists()
    for t in tables:
        assert not (out / t).exists(), t
    assert not (out / ".rotoropt.lock").exists()
    assert not list(out.glob(".*.tmp"))
    manifest = json.loads((out / ".rotoropt-manifest.json").read_text())
    assert manifest["status"] == "interrupted"


@pytest.mark.slow
# the small design solves in well under a second: the SIGTERM lands 20 ms into it
@pytest.mark.parametrize("sig, delay", [(signal.SIGINT, 0.0), (signal.SIGTERM, 0.02)],
                         ids=["sigint-as-ipopt-starts", "sigterm-during-the-solve"])
def test_interrupted_design_run_leaves_no_result_and_reruns(folder, reference, sig, delay,
                                                            capsys):
    out = folder / f"run_{int(sig)}"
    code, err = _interrupt(["run", "problem.toml", "--out", str(out)], folder,
                           after="solving", sig=sig, delay=delay)
    assert code == (130 if sig == signal.SIGINT else 143), err
    assert "interrupted" in err and "Traceback" not in err
    _nothing_finished(out, "blade.csv", "blade_aerodyn15.dat", "blade_windio.yaml")
    assert cli.main(["run", str(folder / "problem.toml"), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "optimal"
    assert s["objective_value"] == pytest.approx(reference["run"]["objective_value"], rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("executor, sig", [("serial", signal.SIGTERM),
                                           ("process", signal.SIGINT)])
def test_interrupted_study_keeps_its_store_and_resumes(folder, reference, executor, sig):
    out = folder / f"study_{executor}"
    extra = ["--executor", "process", "--workers", "2", "--chunks", "1"] \
        if executor == "process" else []
    code, err = _interrupt(["study", "study.toml", "--out", str(out), *extra], folder,
                           stored=out / "points.jsonl", sig=sig)
    assert code == (130 if sig == signal.SIGINT else 143), err
    assert "interrupted" in err and "Traceback" not in err
    _nothing_finished(out, "study.csv")
    stored, notes = read_store(out / "points.jsonl")
    assert 1 <= len(stored) < 4 and not notes, notes
    assert all(r["status"] == "optimal" for r in stored.values())
    clear_cache()
    o = run_study(folder / "study.toml", out)
    assert o.status == "complete" and o.reused == len(stored) and o.solved == 4 - len(stored)
    got = read_table(out / "study.csv")
    _same_table(reference["study"], got, rel=1e-6)
    _same_objectives(reference["study"], got)


@pytest.mark.slow
def test_interrupted_schedule_run_is_not_optimal(folder):
    out = folder / "sched_out"
    code, err = _interrupt(["run", "sched.toml", "--out", str(out)], folder,
                           after="wind speeds (", sig=signal.SIGINT)
    assert code == 130, err
    assert "optimal" not in err.split("interrupted")[-1]
    _nothing_finished(out, "schedule.csv")
    assert cli.main(["run", str(folder / "sched.toml"), "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "optimal"


# --------------------------------------------------------------------------- CasADi's handling


def _swallow_once(real):
    """What CasADi does with Ctrl-C inside IPOPT: the solve stops and says 'failed'."""
    calls = []

    def solve(self, *a, **k):
        calls.append(1)
        if len(calls) == 1:
            try:
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(10_000):
                    pass
            except KeyboardInterrupt:
                res = real(self, *a, **k)
                res.status, res.solver_status = "failed", "NonIpopt_Exception_Thrown"
                return res
        return real(self, *a, **k)

    return solve


def test_a_solve_casadi_stopped_is_an_interrupt_not_a_failure(folder, monkeypatch, capsys):
    monkeypatch.setattr(nlp.SANDProblem, "solve", _swallow_once(nlp.SANDProblem.solve))
    out = folder / "swallowed"
    code = cli.main(["run", str(folder / "problem.toml"), "--out", str(out), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 130 and "interrupted" in err
    _nothing_finished(out, "blade.csv")
    # the signal is forgotten once the command is over: a later run is not stopped by it
    assert interrupts.received() is None
    interrupts.check()


def test_a_mapped_call_that_reports_keyboardinterrupt_is_an_interrupt(folder, monkeypatch,
                                                                      capsys):
    def mapped(self, *a, **k):
        raise RuntimeError("Error in Function::call for 'F' [MXFunction]: KeyboardInterrupt")

    monkeypatch.setattr(nlp.SANDProblem, "solve", mapped)
    out = folder / "mapped"
    code = cli.main(["run", str(folder / "problem.toml"), "--out", str(out), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 130 and "interrupted" in err and "unexpected" not in err
    _nothing_finished(out, "blade.csv")


def test_a_schedule_that_swallowed_ctrl_c_is_not_reported_optimal(folder, monkeypatch, capsys):
    real = schedule_run._run

    def swallowing(*a, **k):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10_000):
                pass
        except KeyboardInterrupt:
            pass
        return real(*a, **k)  # runs to the end and says "optimal"

    monkeypatch.setattr(schedule_run, "_run", swallowing)
    out = folder / "sched_swallowed"
    code = cli.main(["run", str(folder / "sched.toml"), "--out", str(out), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 130 and "interrupted" in err
    _nothing_finished(out, "schedule.csv")


def test_an_interrupted_surface_writes_no_table(tmp_path, monkeypatch, capsys):
    from test_cli import write_small_turbine

    from rotoropt.analysis import operating

    turbine = write_small_turbine(tmp_path)
    real = operating.surface

    def interrupted(*a, **k):
        surf = real(*a, **k)
        os.kill(os.getpid(), signal.SIGTERM)  # after the solve, before the tables
        for _ in range(10_000):
            pass
        return surf  # pragma: no cover - the handler raised above

    monkeypatch.setattr(operating, "surface", interrupted)
    out = tmp_path / "surface"
    code = cli.main(["surface", str(turbine), "--tsr", "5:7", "--pitch", "0", "--out", str(out),
                     "--quiet"])
    _, err = capsys.readouterr()
    assert code == 143 and "interrupted" in err
    _nothing_finished(out, "cp.csv", "ct.csv", "cq.csv", "surface.png")
