"""The study store is a cache keyed by everything a point depends on, checked on read.

Editing the polar file or the turbine file a study's problem reads changes every
point's key: the points are solved again (never "0 solved, 2 reused"). A store line
with a garbled warm-start state, a non-finite number or another store version is set
aside with a note and its point recomputed; a failed point is solved again unless
``keep_failed``.
"""

from __future__ import annotations

import json
import shutil

import pytest
from test_problem_file import base_problem, dump_toml, write_turbine

from rotoropt.study.driver import run_study
from rotoropt.study.points import clear_cache
from rotoropt.study.store import SET_ASIDE_NAME, check_record, read_store

STUDY = ('name = "s"\nbase = "base.toml"\n[[sweep]]\nparameter = "constraints.thrust cap.'
         'bound_fraction_of_reference"\nvalues = [0.97, 0.94]\n[output]\nfigures = false\n')


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A folder with the study solved once (the store keys name files, not folders)."""
    d = tmp_path_factory.mktemp("stale")
    write_turbine(d)
    doc = base_problem()
    doc["name"] = "base"
    (d / "base.toml").write_text(dump_toml(doc))
    (d / "s.toml").write_text(STUDY)
    clear_cache()
    first = run_study(d / "s.toml", d / "out")
    assert first.solved == 2 and first.status == "complete"
    return d


@pytest.fixture()
def folder(solved, tmp_path):
    shutil.copytree(solved, tmp_path / "copy")
    return tmp_path / "copy"


def _run(folder, **kw):
    clear_cache()
    return run_study(folder / "s.toml", folder / "out", **kw)


def _lines(folder):
    return [json.loads(x) for x in (folder / "out" / "points.jsonl").read_text().splitlines()]


def _rewrite(folder, records):
    (folder / "out" / "points.jsonl").write_text(
        "".join(json.dumps(r) + "\n" for r in records))


def test_an_unchanged_study_reuses_every_point(folder):
    o = _run(folder)
    assert o.solved == 0 and o.reused == 2


def test_an_edited_polar_file_recomputes_every_point(folder):
    before = {r["index"]: r["objective"] for r in _lines(folder)}
    polar = folder / "thin.csv"
    rows = polar.read_text().splitlines()
    # drag up by 20 % (the table stays valid): a different rotor
    out = [rows[0]]
    for line in rows[1:]:
        a, cl, cd = (float(x) for x in line.split(","))
        out.append(f"{a!r}, {cl!r}, {1.2 * cd!r}")
    polar.write_text("\n".join(out) + "\n")
    o = _run(folder)
    assert o.solved == 2 and o.reused == 0
    assert any("other contents of its turbine/polar files" in m for m in o.messages)
    after = {r["index"]: r["objective"] for r in o.records}
    assert all(after[i] < before[i] for i in before)  # more drag, less C_P


def test_an_edited_turbine_file_recomputes_every_point(folder):
    turbine = folder / "turbine.toml"
    text = turbine.read_text()
    assert "hub_height" in text or "[rotor]" in text
    turbine.write_text(text.replace("[rotor]\n", "[rotor]\n# edited\n", 1).replace(
        "blades = 3", "blades = 2"))
    o = _run(folder)
    assert o.solved == 2 and o.reused == 0


def test_a_garbled_warm_start_is_set_aside_and_recomputed(folder):
    recs = _lines(folder)
    recs[0]["state"]["phi"] = "garbage"
    _rewrite(folder, recs)
    o = _run(folder)
    assert o.solved == 1 and o.reused == 1 and o.status == "complete"
    assert any("set aside line 1" in m and "bad phi" in m for m in o.messages)
    aside = (folder / "out" / SET_ASIDE_NAME).read_text().splitlines()
    assert len(aside) == 1 and json.loads(aside[0])["state"]["phi"] == "garbage"
    # the store itself holds only good records again
    assert all(check_record(r) is None for r in _lines(folder))


@pytest.mark.parametrize("edit, why", [
    (lambda r: r.update(v=1), "store version"),
    (lambda r: r.update(status="great"), "unknown status"),
    (lambda r: r.update(objective="0.5"), "objective is not a number"),
    (lambda r: r.update(index=-1), "bad index"),
    (lambda r: r["points"][0].update(CP=float("nan")), "non-finite number"),
    (lambda r: r["state"].update(pitch_deg=[0.0, 1.0, 2.0]), "bad pitch_deg"),
])
def test_bad_records_are_set_aside(folder, edit, why):
    recs = _lines(folder)
    edit(recs[1])
    (folder / "out" / "points.jsonl").write_text(
        "".join(json.dumps(r, allow_nan=True) + "\n" for r in recs))
    stored, notes = read_store(folder / "out" / "points.jsonl")
    assert len(stored) == 1 and len(notes) == 1 and why in notes[0], notes


def test_failed_points_are_retried_unless_kept(folder):
    recs = _lines(folder)
    recs[1]["status"] = "failed"
    recs[1].pop("state", None)
    _rewrite(folder, recs)
    kept = _run(folder, keep_failed=True)
    assert kept.solved == 0 and kept.status == "partial"
    o = _run(folder)
    assert o.solved == 1 and o.reused == 1 and o.status == "complete"
    assert any("solved again" in m for m in o.messages)
