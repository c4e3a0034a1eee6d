"""One writer per results folder; only rotoropt's own files are ever replaced or removed.

The two-writers test starts a real ``rotoropt study`` and, while it runs, a second
study into the same ``--out`` (refused, exit 2); the first one ends with a table and
a definition of the same points. The folder policy itself (:mod:`rotoropt.files.outfolder`)
is tested directly: stale locks, a user's files, ``--force``, stale ``point_k/``
folders of an earlier run, the manifest, an interrupted writer.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time

import pytest
from test_interrupts import SWEEP
from test_problem_file import base_problem, dump_toml, write_turbine

from rotoropt import cli
from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write_text
from rotoropt.files.outfolder import LOCK_NAME, MANIFEST_NAME, open_folder
from rotoropt.study.report import read_table


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


@pytest.mark.slow
def test_two_studies_into_one_folder(tmp_path, capsys):
    write_turbine(tmp_path)
    doc = base_problem()
    doc["name"] = "base"
    (tmp_path / "base.toml").write_text(dump_toml(doc))
    (tmp_path / "study.toml").write_text(f'name = "s"\nbase = "base.toml"\n{SWEEP}')
    (tmp_path / "other.toml").write_text(
        'name = "other"\nbase = "base.toml"\n[[sweep]]\nparameter = "constraints.thrust '
        'cap.bound_fraction_of_reference"\nvalues = [0.9, 0.8, 0.7]\n')
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "rotoropt", "study", "study.toml", "--out",
                              str(out), "--quiet"], cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (out / LOCK_NAME).exists():
        assert first.poll() is None, first.communicate()
        assert time.time() - t0 < 120
        time.sleep(0.05)
    code = cli.main(["study", str(tmp_path / "other.toml"), "--out", str(out), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1
    assert f"pid {first.pid}" in err and "another rotoropt run" in err and str(out) in err
    so, se = first.communicate(timeout=300)
    assert first.returncode == 0, se
    definition = json.loads((out / "study.json").read_text())
    assert definition["name"] == "s" and len(read_table(out / "study.csv")) == 4
    assert json.loads((out / "summary.json").read_text())["n_points"] == 4
    assert not (out / LOCK_NAME).exists()


def test_a_stale_lock_is_taken_over(tmp_path):
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": _dead_pid(),
                                                  "host": socket.gethostname()}))
    with open_folder(tmp_path) as folder:
        atomic_write_text(tmp_path / "a.csv", "x\n")
        lock = json.loads((tmp_path / LOCK_NAME).read_text())
        assert lock["pid"] == os.getpid()
    assert folder.written == ["a.csv"] and not (tmp_path / LOCK_NAME).exists()


def test_a_live_lock_refuses(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": holder.pid,
                                                      "host": socket.gethostname()}))
        with pytest.raises(InputError, match=f"pid {holder.pid}"):
            with open_folder(tmp_path):
                pass
        assert (tmp_path / LOCK_NAME).exists()  # someone else's: left alone
    finally:
        holder.kill()
        holder.wait()


def test_user_files_are_refused_and_kept_with_force(tmp_path):
    (tmp_path / "blade.csv").write_text("my own blade\n")
    (tmp_path / "loads.png").write_bytes(b"my figure")
    with pytest.raises(InputError, match="blade.csv") as info:
        with open_folder(tmp_path):
            pass
    assert "--force" in str(info.value)
    assert not (tmp_path / MANIFEST_NAME).exists() and not (tmp_path / LOCK_NAME).exists()
    with open_folder(tmp_path, force=True):
        atomic_write_text(tmp_path / "summary.json", "{}\n")
    assert (tmp_path / "blade.csv").read_text() == "my own blade\n"
    assert (tmp_path / "loads.png").read_bytes() == b"my figure"
    manifest = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert manifest["files"] == ["summary.json"] and manifest["status"] == "complete"


def test_an_earlier_runs_files_and_point_folders_go_through_the_manifest(tmp_path):
    with open_folder(tmp_path):
        for name in ("summary.json", "point_0/blade.csv", "point_1/blade.csv",
                     "point_2/blade.csv", "point_2/loads.png"):
            atomic_write_text(tmp_path / name, "old\n")
    (tmp_path / "point_2" / "notes.txt").write_text("mine\n")  # the user's, in an old folder
    with pytest.raises(InputError, match="notes.txt"):
        with open_folder(tmp_path):
            pass
    (tmp_path / "point_2" / "notes.txt").unlink()
    with open_folder(tmp_path):
        # before anything is written: nothing of the earlier run is left
        assert not (tmp_path / "summary.json").exists()
        assert not (tmp_path / "point_2").exists()
        atomic_write_text(tmp_path / "point_0" / "blade.csv", "new\n")
        atomic_write_text(tmp_path / "point_1" / "blade.csv", "new\n")
        atomic_write_text(tmp_path / "summary.json", "{}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == [MANIFEST_NAME, "point_0", "point_1",
                                                          "summary.json"]


def test_an_interrupted_writer_removes_what_it_wrote_but_the_store(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with open_folder(tmp_path, keep=("points.jsonl",)) as folder:
            atomic_write_text(tmp_path / "study.csv", "partial\n")
            (tmp_path / "points.jsonl").write_text("{}\n")
            folder.note(tmp_path / "points.jsonl")
            raise KeyboardInterrupt
    assert not (tmp_path / "study.csv").exists() and (tmp_path / "points.jsonl").exists()
    manifest = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert manifest["status"] == "interrupted" and manifest["files"] == ["points.jsonl"]
    assert not (tmp_path / LOCK_NAME).exists()


def test_design_run_refuses_a_folder_with_the_users_files(tmp_path, capsys):
    write_turbine(tmp_path)
    (tmp_path / "problem.toml").write_text(dump_toml(base_problem()))
    out = tmp_path / "out"
    out.mkdir()
    (out / "blade.csv").write_text("my own blade\n")
    code = cli.main(["run", str(tmp_path / "problem.toml"), "--out", str(out), "--quiet"])
    assert code == 2 and "--force" in capsys.readouterr().err
    assert (out / "blade.csv").read_text() == "my own blade\n"
    assert sorted(p.name for p in out.iterdir()) == ["blade.csv"]
