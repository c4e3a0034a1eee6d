"""Problem files (:mod:`rotoropt.problem`): every bad input is refused before any solve.

Each rejection test writes a small problem next to a small synthetic turbine, calls
:func:`rotoropt.runs.design.run_problem` and checks that the InputError names the problem
file and the key, that no results folder was created and that no SAND solve started.
The helpers here (``write_turbine``, ``base_problem``, ``write_problem``) are shared
with ``test_design_run.py``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from conftest import REPO
from rotors import synthetic_rotor

from rotoropt.errors import InputError
from rotoropt.formats.turbine_toml import write_turbine_toml
from rotoropt.nlp import spec as nlp
from rotoropt.problem.reader import load_problem, problem_from_dict
from rotoropt.problem.records import PER_STATION
from rotoropt.runs import design
from rotoropt.runs.design import run_problem

# --------------------------------------------------------------------------- helpers


def write_turbine(folder: Path, *, n_stations: int = 12) -> Path:
    """A three-bladed 40 m rotor on the synthetic thin-aerofoil polar, as a TOML turbine.

    Stations include the hub and tip (as AeroDyn blade files have them).
    """
    from rotors import thin_airfoil_polar

    polar = thin_airfoil_polar()
    csv_path = folder / "thin.csv"
    rows = ["alpha_deg, cl, cd"] + [f"{float(a)!r}, {float(c)!r}, {float(d)!r}"
                                    for a, c, d in zip(polar.alpha_deg, polar.cl, polar.cd)]
    csv_path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    rotor = synthetic_rotor(n_stations=n_stations, with_end_stations=True, design_tsr=7.0)
    path = folder / "turbine.toml"
    write_turbine_toml(rotor, path, airfoil_files={"thin": csv_path})
    return path


def base_problem() -> dict:
    """A valid problem on the synthetic turbine: max C_P at TSR 7, a thrust cap."""
    return {
        "name": "small",
        "turbine": "turbine.toml",
        "model": {"tilt": False, "shear": False},
        "points": [{"wind": 8.0, "tsr": 7.0, "pitch_deg": 0.0, "name": "design"}],
        "design": {"chord_points": 5, "twist_points": 5, "chord_bounds": [0.2, 6.0],
                   "twist_bounds_deg": [-10.0, 40.0], "freeze_root_chord": True},
        "objective": {"kind": "max_cp"},
        "constraints": [
            {"kind": "thrust", "name": "thrust cap", "point": 0,
             "bound_fraction_of_reference": 0.97},
            {"kind": "max_chord", "bound": 3.5},
        ],
        "solver": {"max_iter": 300, "tol": 1e-9},
        "output": {"figures": False},
    }


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def dump_toml(doc: dict) -> str:
    """Enough TOML for problem files: scalars, [tables] and [[arrays of tables]]."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                 and all(isinstance(x, dict) for x in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for t in v:
                lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in t.items()]
    return "\n".join(lines) + "\n"


def write_problem(folder: Path, doc: dict, name: str = "problem.toml") -> Path:
    path = folder / name
    path.write_text(dump_toml(doc), encoding="utf-8")
    return path


@pytest.fixture()
def turbine_dir(tmp_path):
    write_turbine(tmp_path)
    return tmp_path


@pytest.fixture()
def no_solve(monkeypatch):
    """Any SAND solve is a test failure: the rejections must come first."""
    def refuse(self, *args, **kwargs):
        raise AssertionError("a SAND solve started although the problem is invalid")

    monkeypatch.setattr(nlp.SANDProblem, "solve", refuse)


def _rejected(folder: Path, doc: dict, key: str, *, text: str | None = None) -> InputError:
    path = write_problem(folder, doc)
    out = folder / "out"
    with pytest.raises(InputError) as info:
        run_problem(path, out)
    err = info.value
    assert err.field == key, str(err)
    assert err.source is not None and Path(err.source).name == path.name, str(err)
    assert f"'{key}'" in str(err) and "problem.toml" in str(err)
    if text is not None:
        assert text in str(err), str(err)
    assert not out.exists(), "a results folder was created for a rejected problem"
    return err


# --------------------------------------------------------------------------- rejections


def _set(path, value):
    def change(doc):
        node = doc
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value
    return change


def _delete(path):
    def change(doc):
        node = doc
        for p in path[:-1]:
            node = node[p]
        del node[path[-1]]
    return change


def _add_constraint(**c):
    def change(doc):
        doc["constraints"].append(c)
    return change


CASES = {
    # unknown keys, at every level
    "unknown top-level key": (_set(["turbin"], "x"), "turbin"),
    "unknown model key": (_set(["model", "tip_loss"], "prandtl"), "model.tip_loss"),
    "unknown point key": (_set(["points", 0, "speed"], 8.0), "points[0].speed"),
    "unknown design key": (_set(["design", "chord_point"], 8), "design.chord_point"),
    "unknown objective key": (_set(["objective", "target"], 1.0), "objective.target"),
    "unknown constraint key": (_set(["constraints", 1, "bund"], 3.0), "constraints[1].bund"),
    "unknown solver key": (_set(["solver", "maxiter"], 10), "solver.maxiter"),
    "unknown output key": (_set(["output", "plots"], True), "output.plots"),
    "unknown polars key": (_set(["polars"], {"extrapolate": "viterna"}), "polars.extrapolate"),
    # wrong types
    "wind as a string": (_set(["points", 0, "wind"], "8"), "points[0].wind"),
    "bool as a number": (_set(["points", 0, "tsr"], True), "points[0].tsr"),
    "number as a bool": (_set(["design", "freeze_root_chord"], 1), "design.freeze_root_chord"),
    "fractional control points": (_set(["design", "chord_points"], 4.5), "design.chord_points"),
    "fractional max_iter": (_set(["solver", "max_iter"], 10.5), "solver.max_iter"),
    "string option": (_set(["model", "tilt"], "yes"), "model.tilt"),
    "unknown loss model": (_set(["model", "loss"], "glauert"), "model.loss"),
    "unknown objective": (_set(["objective", "kind"], "max_aep"), "objective.kind"),
    "unknown constraint kind": (_set(["constraints", 1, "kind"], "max_twist"),
                                "constraints[1].kind"),
    "bounds not a pair": (_set(["design", "chord_bounds"], [0.2]), "design.chord_bounds"),
    # wrong units / values
    "negative wind": (_set(["points", 0, "wind"], -8.0), "points[0].wind"),
    "zero tsr": (_set(["points", 0, "tsr"], 0.0), "points[0].tsr"),
    "pitch beyond 90 deg": (_set(["points", 0, "pitch_deg"], 120.0), "points[0].pitch_deg"),
    "reversed chord bounds": (_set(["design", "chord_bounds"], [6.0, 0.2]), "design.chord_bounds"),
    "reversed twist bounds": (_set(["design", "twist_bounds_deg"], [40.0, -10.0]),
                              "design.twist_bounds_deg"),
    "reversed tsr bounds": (_set(["points", 0, "tsr_bounds"], [9.0, 5.0]), "points[0].tsr_bounds"),
    "start outside tsr bounds": (_set(["points", 0, "tsr_bounds"], [8.0, 9.0]), "points[0].tsr"),
    "negative chord bound": (_set(["design", "chord_bounds"], [-1.0, 6.0]), "design.chord_bounds"),
    "negative thrust cap": (_set(["constraints", 0],
                                 {"kind": "thrust", "bound": -1e5, "point": 0}),
                            "constraints[0].bound"),
    "induction cap above 1": (_add_constraint(kind="max_induction", bound=1.5),
                              "constraints[2].bound"),
    "negative weight": (_set(["points", 0, "weight"], -1.0), "points[0].weight"),
    "zero tolerance": (_set(["solver", "tol"], 0.0), "solver.tol"),
    "a_max above 1": (_set(["solver", "a_max"], 1.5), "solver.a_max"),
    "a_c without heavy loading": (lambda d: d["model"].update(heavy_loading=False, a_c=0.3),
                                  "model.a_c"),
    "bad problem name": (_set(["name"], "../escape"), "name"),
    # impossible combinations
    "tsr and rpm": (_set(["points", 0, "rpm"], 10.0), "points[0].rpm"),
    "no rotor speed": (_delete(["points", 0, "tsr"]), "points[0].tsr"),
    "two control points": (_set(["design", "chord_points"], 2), "design.chord_points"),
    "min thrust without power": (_set(["objective", "kind"], "min_thrust"), "objective.kind"),
    "constraint on a missing point": (_set(["constraints", 0, "point"], 3),
                                      "constraints[0].point"),
    "point on a blade constraint": (_set(["constraints", 1, "point"], 0), "constraints[1].point"),
    "bound and fraction": (_set(["constraints", 0, "bound"], 1e5),
                           "constraints[0].bound_fraction_of_reference"),
    "no bound": (_add_constraint(kind="tip_speed"), "constraints[2].bound"),
    "bound on chord_monotonic": (_add_constraint(kind="chord_monotonic", bound=1.0),
                                 "constraints[2].bound"),
    "unconstrained fraction of a chord": (
        _add_constraint(kind="min_chord", bound_fraction_of_unconstrained=0.5),
        "constraints[2].bound_fraction_of_unconstrained"),
    "max chord below the chord bounds": (_set(["constraints", 1, "bound"], 0.1),
                                         "constraints[1].bound"),
    "duplicate constraint names": (_add_constraint(kind="max_chord", bound=4.0),
                                   "constraints[2].name"),
    "no objective": (_delete(["objective"]), "objective"),
    "no points": (_delete(["points"]), "points"),
    "missing turbine file": (_set(["turbine"], "nowhere.toml"), "turbine"),
    "unknown bundled turbine": (_set(["turbine"], "IEA-99-999-RWT"), "turbine"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_problem_is_rejected_before_any_solve(turbine_dir, no_solve, case):
    change, key = CASES[case]
    doc = copy.deepcopy(base_problem())
    change(doc)
    _rejected(turbine_dir, doc, key)


def test_fraction_of_a_load_needs_its_point_with_several_points(turbine_dir, no_solve):
    doc = base_problem()
    doc["points"].append({"wind": 8.0, "tsr": 8.0})
    del doc["constraints"][0]["point"]
    _rejected(turbine_dir, doc, "constraints[0].point", text="needs the operating point")


# rotor-dependent checks: after the turbine is read, still before the folder and the solve


def test_more_control_points_than_design_stations(turbine_dir, no_solve):
    doc = base_problem()
    doc["design"]["chord_points"] = 40  # the turbine has 12 design stations
    _rejected(turbine_dir, doc, "design.chord_points", text="12 design")


def test_reference_fraction_below_the_chord_bound(turbine_dir, no_solve):
    doc = base_problem()
    doc["constraints"][1] = {"kind": "max_chord", "bound_fraction_of_reference": 0.01}
    _rejected(turbine_dir, doc, "constraints[1].bound_fraction_of_reference")


def test_tip_speed_cap_with_a_fixed_rotor_speed(turbine_dir, no_solve):
    doc = base_problem()
    doc["constraints"].append({"kind": "tip_speed", "bound": 20.0})  # 7 x 8 m/s = 56 m/s
    _rejected(turbine_dir, doc, "constraints[2].bound", text="fixed rotor speed")


def test_invalid_toml_names_the_line(tmp_path, no_solve):
    path = tmp_path / "broken.toml"
    path.write_text('name = "x"\nturbine = \n', encoding="utf-8")
    with pytest.raises(InputError) as info:
        run_problem(path, tmp_path / "out")
    assert info.value.row == 2 and "broken.toml" in str(info.value)
    assert not (tmp_path / "out").exists()


def test_missing_problem_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_problem(tmp_path / "none.toml")


# --------------------------------------------------------------------------- accepted files


def test_valid_problem_is_read_with_its_values(turbine_dir):
    doc = base_problem()
    doc["design"]["twist_points"] = "per-station"
    doc["solver"]["a_max"] = False
    doc["polars"] = {"frictionless": True}
    p = load_problem(write_problem(turbine_dir, doc))
    assert p.name == "small" and p.objective == "max_cp" and not p.each_point
    assert p.points[0].wind == 8.0 and p.points[0].tsr == 7.0
    assert p.design.chord_points == 5 and p.design.twist_points == PER_STATION
    assert p.design.chord_bounds == (0.2, 6.0)
    assert p.solver.a_max is None and p.solver.max_iter == 300
    c0, c1 = p.constraints
    assert (c0.kind, c0.bound_from, c0.fraction, c0.point, c0.name) == \
        ("thrust", "reference", 0.97, 0, "thrust cap")
    assert (c1.kind, c1.bound, c1.bound_from, c1.name) == ("max_chord", 3.5, "value", "max chord")
    assert Path(p.turbine_path) == turbine_dir / "turbine.toml"
    assert p.polar_options(None).frictionless
    assert not p.model.analysis_options().tilt


def test_problem_from_dict_uses_the_same_checks():
    doc = base_problem()
    doc["turbine"] = "IEA-15-240-RWT"
    doc["points"][0]["wind"] = 0.0
    with pytest.raises(InputError) as info:
        problem_from_dict(doc, source="<test>")
    assert info.value.field == "points[0].wind"


@pytest.mark.parametrize("name", ["iea15_max_cp", "iea15_thrust_capped", "glauert_ideal"])
def test_bundled_problems_parse(name):
    if name.startswith("iea15"):
        pytest.importorskip("windIO")
    p = load_problem(REPO / "problems" / f"{name}.toml")
    assert p.name == name
    if name == "glauert_ideal":
        assert p.each_point and [s.tsr for s in p.points] == [1.0, 2.0, 5.0, 7.5, 10.0]
        assert p.polar_options(None).frictionless and not p.model.heavy_loading
        assert p.model.loss == "none" and not p.model.hub_loss
        assert p.design.twist_points == 0
    else:
        assert p.points[0].tsr == 9.0 and p.objective == "max_cp"
        kinds = {c.kind: c for c in p.constraints}
        assert kinds["max_chord"].bound_from == "reference" and kinds["max_chord"].fraction == 1.0
        if name == "iea15_thrust_capped":
            assert kinds["thrust"].bound_from == "unconstrained"
            assert kinds["thrust"].fraction == 0.9


def test_the_valid_base_problem_passes_every_check_and_reaches_the_solve(turbine_dir, no_solve):
    """The counterpart of the rejections above: the unchanged base problem is not refused,
    so each rejection is caused by its one change. It gets as far as the SAND solve (which
    the ``no_solve`` fixture turns into an AssertionError), with the problem's numbers."""
    seen = {}

    def record(self, *args, **kwargs):
        seen["points"] = [(sp.wind, sp.tsr, sp.pitch_deg) for sp in self.points]
        seen["variables"] = self.variables
        raise AssertionError("reached the SAND solve")

    path = write_problem(turbine_dir, base_problem())
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(nlp.SANDProblem, "solve", record)
        with pytest.raises(AssertionError, match="reached the SAND solve"):
            design.run_problem(path, turbine_dir / "out")
    assert seen["points"][-1] == (8.0, 7.0, 0.0)
    dv = seen["variables"]
    assert (dv.chord_points, dv.twist_points, dv.chord_bounds) == (5, 5, (0.2, 6.0))
    assert dv.freeze_root_chord
