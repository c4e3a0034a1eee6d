"""The input-file schemas (problem, turbine, study): one strict reader, documented keys,
the generated reference pages, the bundled files, and the defaults a run reports."""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import pytest

from rotoropt.errors import InputError
from rotoropt.files.schema import validate
from rotoropt.formats.turbine_schema import TurbineFile
from rotoropt.formats.turbine_toml import read_turbine_toml
from rotoropt.problem import docs
from rotoropt.problem.defaults import defaults_used
from rotoropt.problem.reader import load_problem, problem_from_dict
from rotoropt.problem.records import control_spec_from_turbine
from rotoropt.problem.schema import problem_model
from rotoropt.problem.study_schema import StudyFile
from rotoropt.study.spec import load_study

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[1]
PROBLEMS = sorted((REPO / "problems").glob("*.toml"))
TURBINES = sorted((REPO / "problems" / "turbines").glob("*.toml"))


def _doc(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------- documentation


def test_every_key_has_a_meaning_and_an_example():
    assert docs.undocumented() == []


def test_undocumented_key_is_caught(monkeypatch):
    """The completeness check can fail: a key without a description is reported."""
    from rotoropt.problem import schema as ps

    info = copy.copy(ps.OutputTable.model_fields["figures"])
    info.description = ""
    monkeypatch.setitem(ps.OutputTable.model_fields, "figures", info)
    assert "OutputTable.figures" in docs.undocumented()


@pytest.mark.parametrize("name", list(docs.PAGES))
def test_committed_reference_pages_are_the_generated_ones(name):
    path = REPO / "docs" / "reference" / name
    assert path.is_file(), f"{path} missing: run python -m rotoropt.problem.docs"
    assert path.read_text(encoding="utf-8") == docs.pages()[name], \
        f"{name} is out of date: run python -m rotoropt.problem.docs"


def test_docs_check_mode_reports_a_stale_page(tmp_path):
    assert docs.main(["--out", str(tmp_path)]) == 0
    assert docs.main(["--out", str(tmp_path), "--check"]) == 0
    (tmp_path / "study-file.md").write_text("old\n", encoding="utf-8")
    assert docs.main(["--out", str(tmp_path), "--check"]) == 1


def test_reference_pages_name_the_keys_users_look_for():
    text = "".join(docs.pages().values())
    for key in ("max_tip_speed", "efficiency", "a_max", "shear_exponent", "aerodyn_blade",
                "airfoil_files", "pitch_bounds", "bound_fraction_of_unconstrained",
                "stall_delay", "parameter"):
        assert f"| {key} |" in text, key


# --------------------------------------------------------------------------- bundled files


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name)
def test_bundled_problem_and_study_files_validate(path):
    doc = _doc(path)
    if "base" in doc:
        validate(StudyFile, doc, source=path.name)
        study = load_study(path)
        assert study.points
    else:
        validate(problem_model(doc.get("kind", "design")), doc, source=path.name)
        assert load_problem(path).name == path.stem


@pytest.mark.parametrize("path", TURBINES, ids=lambda p: p.name)
def test_bundled_turbine_files_validate(path):
    validate(TurbineFile, _doc(path), source=path.name)
    rotor = read_turbine_toml(path)
    assert rotor.blade.n_stations >= 2


# --------------------------------------------------------------------------- error quality

DESIGN = {"turbine": "IEA-15-240-RWT", "points": [{"wind": 8.0, "tsr": 9.0}],
          "objective": {"kind": "max_cp"}}
SCHEDULE = {"kind": "schedule", "turbine": "IEA-15-240-RWT",
            "control": {"rated_power": 15e6, "rpm_min": 5.0, "rpm_max": 7.56}}


def _with(base, path, value):
    doc = copy.deepcopy(base)
    node = doc
    for p in path[:-1]:
        node = node.setdefault(p, {}) if isinstance(p, str) else node[p]
    node[path[-1]] = value
    return doc


@pytest.mark.parametrize("doc, key, words, value", [
    (_with(DESIGN, ["model", "shear_exponant"], 0.2), "model.shear_exponant",
     "did you mean 'shear_exponent'", None),
    (_with(DESIGN, ["control"], {}), "control", "belongs to kind", None),
    (_with(SCHEDULE, ["control", "max_tip_speed"], "95"), "control.max_tip_speed",
     "must be a number", "'95'"),
    (_with(SCHEDULE, ["control", "max_tip_speed"], -95.0), "control.max_tip_speed",
     "must be > 0 m/s", "-95.0"),
    (_with(SCHEDULE, ["control", "efficiency"], 1.2), "control.efficiency", "<= 1", "1.2"),
    (_with(SCHEDULE, ["control", "a_max"], True), "control.a_max", "or false", "True"),
    (_with(DESIGN, ["points", 0, "tsr"], float("nan")), "points[0].tsr", "finite", "nan"),
    (_with(DESIGN, ["solver", "max_iter"], 1.0), "solver.max_iter", "whole number", "1.0"),
    (_with(DESIGN, ["model", "hub_loss"], 1), "model.hub_loss", "true or false", "1"),
    (_with(DESIGN, ["objective", "kind"], "max_aep"), "objective.kind", "must be one of",
     "'max_aep'"),
    ({k: v for k, v in DESIGN.items() if k != "turbine"}, "turbine", "missing key", None),
    ({k: v for k, v in DESIGN.items() if k != "objective"}, "objective",
     "missing table [objective]", None),
    (_with(DESIGN, ["points"], []), "points", "at least 1", "[]"),
    (_with(SCHEDULE, ["control", "rpm_min"], 8.0), "control.rpm_max", "at most", "7.56"),
], ids=lambda v: v if isinstance(v, str) and "." in v or v in ("control", "turbine",
                                                               "objective", "points") else "")
def test_problem_errors_name_file_key_and_value(doc, key, words, value):
    with pytest.raises(InputError) as info:
        problem_from_dict(doc, source="p.toml")
    err = info.value
    assert err.field == key and err.source == "p.toml", str(err)
    assert words in str(err), str(err)
    assert f"'{key}'" in str(err)
    if value is not None:
        assert f"(got {value})" in str(err), str(err)
    assert str(err).count("\n") == 0


def test_study_errors_use_the_same_reader():
    with pytest.raises(InputError) as info:
        validate(StudyFile, {"base": "b.toml", "sweep": [{"parameter": "x", "valeus": [1]}]},
                 source="s.toml")
    assert info.value.field == "sweep[0].valeus"
    assert "did you mean 'values'" in str(info.value)
    with pytest.raises(InputError) as info:
        validate(StudyFile, {"base": "b.toml", "sweep": [{"parameter": "x", "values": [1, 1]}]},
                 source="s.toml")
    assert info.value.field == "sweep[0].values[1]" and "repeats values[0]" in str(info.value)
    with pytest.raises(InputError) as info:
        validate(StudyFile, {"base": "b.toml", "sweep": [{"parameter": "x", "values": [1]}] * 3},
                 source="s.toml")
    assert info.value.field == "sweep"


def test_turbine_errors_use_the_same_reader():
    doc = {"rotor": {"blades": 3, "hub_radius": 1.0, "tilt_deg": 5.0,
                     "openfast_shaft_tilt_deg": -5.0}, "blade": {}}
    with pytest.raises(InputError) as info:
        validate(TurbineFile, doc, source="t.toml")
    assert info.value.field == "rotor.openfast_shaft_tilt_deg" and "not both" in str(info.value)
    doc["rotor"] = {"blades": 0, "hub_radius": 1.0}
    with pytest.raises(InputError) as info:
        validate(TurbineFile, doc, source="t.toml")
    assert info.value.field == "rotor.blades" and "(got 0)" in str(info.value)


def test_a_schema_default_is_the_record_default():
    """Values the file leaves out come from the schema and reach the records unchanged."""
    p = problem_from_dict(copy.deepcopy(DESIGN), source="p.toml")
    assert p.solver.a_max == 0.5 and p.solver.max_iter == 500 and p.solver.tol == 1e-9
    assert p.design.chord_points == 8 and p.design.chord_bounds == (0.05, 20.0)
    assert p.model.preset == "ccblade" and p.model.a_c == 0.4 and p.points[0].pitch_deg == 0.0
    s = problem_from_dict(copy.deepcopy(SCHEDULE), source="p.toml")
    assert s.solver.max_iter == 300 and s.solver.tol == 1e-10 and s.schedule_mode == "continuation"
    assert s.control.spec(None, "p.toml").a_max == 0.5


# --------------------------------------------------------------------------- defaults


def test_defaults_used_names_each_result_changing_default():
    lines = defaults_used(problem_from_dict(copy.deepcopy(DESIGN), source="p.toml"))
    text = "\n".join(lines)
    assert "[solver] a_max = 0.5 (default" in text
    assert '[model] preset = "ccblade" (default' in text
    assert "[model] rho" in text and "[model] shear_exponent" in text
    doc = _with(_with(_with(DESIGN, ["solver", "a_max"], 0.4), ["model", "preset"], "seed"),
                ["model", "rho"], 1.2)
    doc["model"]["shear"] = False
    text = "\n".join(defaults_used(problem_from_dict(doc, source="p.toml")))
    assert "a_max" not in text and "preset" not in text and "rho" not in text
    assert "shear_exponent" not in text  # no shear: its exponent changes nothing


class _Rotor:
    """What defaults_used reads of a rotor."""

    def __init__(self, info):
        from rotoropt.rotor import Environment

        self.info = info
        self.environment = Environment(rho=1.225, shear_exponent=0.12)


IEA_INFO = {"control": {"rated_power": 15e6, "min_rotor_speed": 5.0, "rated_rotor_speed": 7.56,
                        "fine_pitch": 0.0, "max_pitch_limit": 90.0},
            "cut_in_wind_speed": 3.0, "cut_out_wind_speed": 25.0, "max_tip_speed": 95.0,
            "gearbox_efficiency": None, "generator_efficiency": 0.95756}


def test_defaults_used_of_a_schedule_gives_the_turbine_files_values():
    doc = {"kind": "schedule", "turbine": "IEA-15-240-RWT", "control": {"from_turbine": True}}
    p = problem_from_dict(doc, source="p.toml")
    text = "\n".join(defaults_used(p, _Rotor(IEA_INFO)))
    assert "[control] a_max = 0.5 (default" in text
    assert "[control] efficiency = 0.95756 (the turbine file's" in text
    assert "[control] max_tip_speed = 95 (the turbine file's" in text
    assert "[model] shear_exponent = 0.12 (the turbine file's" in text
    doc["control"].update(efficiency=1.0, a_max=False)
    text = "\n".join(defaults_used(problem_from_dict(doc, source="p.toml"), _Rotor(IEA_INFO)))
    assert "efficiency" not in text and "a_max" not in text
    manual = {"kind": "schedule", "turbine": "IEA-15-240-RWT",
              "control": {"rated_power": 15e6, "rpm_min": 5.0, "rpm_max": 7.56}}
    text = "\n".join(defaults_used(problem_from_dict(manual, source="p.toml")))
    assert "[control] efficiency = 1 (default" in text
    assert "[control] max_tip_speed = none (default" in text


# --------------------------------------------------------------------------- windIO control


def test_control_spec_from_turbine_maps_the_windio_control_section():
    spec = control_spec_from_turbine(IEA_INFO)
    assert (spec.rated_power, spec.rpm_min, spec.rpm_max) == (15e6, 5.0, 7.56)
    assert (spec.pitch_min_deg, spec.pitch_max_deg, spec.cut_in, spec.cut_out) == \
        (0.0, 90.0, 3.0, 25.0)
    assert spec.max_tip_speed == 95.0 and spec.efficiency == 0.95756 and spec.a_max == 0.5
    over = control_spec_from_turbine(IEA_INFO, efficiency=1.0, max_tip_speed=None, a_max=None,
                                     cut_in=4.0)
    assert over.efficiency == 1.0 and over.max_tip_speed is None and over.a_max is None
    assert over.cut_in == 4.0
    with pytest.raises(InputError, match="rpm_max"):
        control_spec_from_turbine({"control": {"rated_power": 1e6, "min_rotor_speed": 5.0}})


def test_run_help_points_to_the_problem_file_reference(capsys):
    from rotoropt.cli import main

    try:
        code = main(["run", "--help"])
    except SystemExit as exc:
        code = exc.code
    assert code == 0
    assert "docs/reference/problem-file.md" in capsys.readouterr().out
