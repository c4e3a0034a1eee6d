"""Schedule problem files and runs (:mod:`rotoropt.runs.schedule` through
:func:`rotoropt.runs.design.run_problem`): parsing, results on disk, peak shaving, the joint
NLP against continuation, and design+schedule against the reference blade.

Every run uses the IEA-15-240-RWT from the windIO example resampled to 12 stations
(10 interior), without tilt and shear (one azimuth sector), on a 3..25 m/s grid by
2 m/s (12 wind speeds) and a small C_P surface, so each run takes one to a few
seconds. The limits come from the turbine file (``from_turbine = true``).
"""

from __future__ import annotations

import copy
import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from test_problem_file import write_problem, write_turbine

from rotoropt.analysis import operating
from rotoropt.cli import main
from rotoropt.errors import InputError
from rotoropt.formats.rosco import read_rosco_table
from rotoropt.nlp import spec as nlp
from rotoropt.problem.reader import load_problem
from rotoropt.runs import schedule as schedule_run
from rotoropt.runs.design import run_problem
from rotoropt.runs.schedule import SCHEDULE_COLUMNS
from rotoropt.schedule import optimal as schedule
from rotoropt.schedule.aep import annual_energy, iec_class

pytest.importorskip("windIO")

WINDS = np.arange(3.0, 25.0 + 1e-9, 2.0)
TSR = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]
PITCH = [-2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
#: Joint NLP and continuation solve the same per-wind-speed problems (the frozen blade makes
#: them separable but for the feather-branch rows): their AEPs agree to IPOPT's tolerance.
#: Seen: 3e-10 relative; allowed 1e-6.
JOINT_AEP_RTOL = 1e-6


def schedule_doc(**tables) -> dict:
    """A valid schedule problem; ``tables`` replace or add top-level entries."""
    doc = {
        "name": "sched",
        "kind": "schedule",
        "turbine": "IEA-15-240-RWT",
        "n_stations": 12,
        "model": {"tilt": False, "shear": False},
        "control": {"from_turbine": True},
        "wind": {"start": 3.0, "stop": 25.0, "step": 2.0},
        "energy": {"iec_class": "I"},
        "surface": {"wind": 8.0, "tsr": TSR, "pitch_deg": PITCH},
        "output": {"figures": False},
    }
    doc.update(copy.deepcopy(tables))
    return doc


def codesign_doc(**tables) -> dict:
    doc = schedule_doc(name="codesign", kind="design+schedule",
                       design={"chord_points": 5, "twist_points": 5, "chord_bounds": [0.3, 10.0]},
                       constraints=[{"kind": "max_chord", "bound_fraction_of_reference": 1.0}],
                       surface={"enabled": False})
    doc.update(copy.deepcopy(tables))
    return doc


def _run(folder: Path, doc: dict, name: str = "problem.toml", progress=None):
    path = write_problem(folder, doc, name)
    return run_problem(path, folder / f"out_{doc['name']}", progress=progress)


def _run_nlp(folder: Path, doc: dict):
    """A joint or design+schedule run (its start is the reference schedule, clipped into the
    bounds: IPOPT returns it up to its 1e-8 bound relaxation outside them)."""
    return _run(folder, doc)


def _csv(path: Path) -> tuple[list[str], list[dict]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    return header, rows


# --------------------------------------------------------------------------- parsing


@pytest.fixture()
def no_solve(monkeypatch):
    """Any schedule, SAND or surface solve is a test failure: rejections come first."""
    def refuse(*args, **kwargs):
        raise AssertionError("a solve started although the problem is invalid")

    monkeypatch.setattr(schedule.ScheduleOptimizer, "solve_point", refuse)
    monkeypatch.setattr(nlp.SANDProblem, "solve", refuse)
    monkeypatch.setattr(schedule_run, "surface", refuse)
    monkeypatch.setattr(operating, "surface", refuse)


def _change(doc: dict, path: str, value) -> dict:
    """doc with ``a.b`` set to value (value ``...`` deletes it); ``a`` alone sets a table."""
    doc = copy.deepcopy(doc)
    node = doc
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    if value is Ellipsis:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return doc


S, C = schedule_doc(), codesign_doc()
EXPLICIT = {"rated_power": 5e6, "rpm_min": 6.0, "rpm_max": 12.0}
REJECTIONS = {
    # unknown keys and tables that belong to other kinds
    "unknown kind": (_change(S, "kind", "operation"), "kind"),
    "unknown control key": (_change(S, "control.rated_pwr", 1e6), "control.rated_pwr"),
    "unknown wind key": (_change(S, "wind.end", 25.0), "wind.end"),
    "design table in a schedule": (_change(S, "design", {"chord_points": 4}), "design"),
    "points in a schedule": (_change(S, "points", [{"wind": 8.0, "tsr": 9.0}]), "points"),
    "objective in design+schedule": (_change(C, "objective", {"kind": "max_cp"}), "objective"),
    "schedule table in design+schedule": (_change(C, "schedule", {"mode": "joint"}), "schedule"),
    "control table in a design": (dict(_change(S, "kind", "design"), points=[]), "control"),
    "missing control": (_change(S, "control", ...), "control"),
    # types and ranges
    "rated power as text": (_change(S, "control.rated_power", "15 MW"), "control.rated_power"),
    "negative rated power": (_change(S, "control.rated_power", -1.0), "control.rated_power"),
    "efficiency above 1": (_change(S, "control.efficiency", 1.2), "control.efficiency"),
    "unknown branch": (_change(S, "control.branch", "pitch"), "control.branch"),
    "peak shaving above 1": (_change(S, "control.peak_shaving", 1.5), "control.peak_shaving"),
    "a_max zero": (_change(S, "control.a_max", 0.0), "control.a_max"),
    "solver a_max": (_change(S, "solver", {"a_max": 0.5}), "solver.a_max"),
    "unknown mode": (_change(S, "schedule", {"mode": "sweep"}), "schedule.mode"),
    # impossible combinations
    "thrust cap and peak shaving": (_change(_change(S, "control.thrust_cap", 1e6),
                                            "control.peak_shaving", 0.8), "control.peak_shaving"),
    "rpm_min above rpm_max": (_change(S, "control", dict(EXPLICIT, rpm_min=13.0)),
                              "control.rpm_max"),
    "cut-in at cut-out": (_change(S, "control", dict(EXPLICIT, cut_in=12.0, cut_out=12.0)),
                          "control.cut_out"),
    "no rated power without from_turbine": (_change(S, "control", {"rpm_min": 5.0,
                                                                    "rpm_max": 8.0}),
                                            "control.rated_power"),
    "joint on the stall branch": (_change(_change(S, "control.branch", "stall"), "schedule",
                                          {"mode": "joint"}), "control.branch"),
    "stall branch in design+schedule": (_change(C, "control.branch", "stall"), "control.branch"),
    # wind speeds
    "step not dividing the range": (_change(S, "wind.step", 1.5), "wind.step"),
    "speeds and start": (_change(S, "wind", {"speeds": [4.0, 6.0], "start": 4.0}), "wind.start"),
    "speeds not increasing": (_change(S, "wind", {"speeds": [4.0, 8.0, 6.0]}), "wind.speeds"),
    "one wind speed": (_change(S, "wind", {"speeds": [8.0]}), "wind.speeds"),
    "wind below cut-in": (_change(_change(S, "control", EXPLICIT), "wind.start", 1.0),
                          "wind.start"),
    "wind above cut-out": (_change(_change(S, "control", dict(EXPLICIT, cut_out=20.0)),
                                   "wind.stop", 25.0), "wind.stop"),
    # distributions
    "weibull without k": (_change(S, "energy", {"distribution": "weibull", "A": 9.0}), "energy.k"),
    "weibull with A and mean": (_change(S, "energy", {"distribution": "weibull", "k": 2.0,
                                                      "A": 9.0, "mean": 8.0}), "energy.mean"),
    "rayleigh with k": (_change(S, "energy", {"distribution": "rayleigh", "mean": 8.0,
                                              "k": 2.0}), "energy.k"),
    "distribution and class": (_change(S, "energy", {"distribution": "rayleigh", "mean": 8.0,
                                                     "iec_class": "I"}), "energy.iec_class"),
    "unknown class": (_change(S, "energy", {"iec_class": "V"}), "energy.iec_class"),
    "class I with a mean": (_change(S, "energy", {"iec_class": "I", "mean": 8.0}),
                            "energy.mean"),
    "parameters without a distribution": (_change(S, "energy", {"mean": 8.0}),
                                          "energy.distribution"),
    "availability above 1": (_change(S, "energy.availability", 1.5), "energy.availability"),
    # surface
    "tsr list and range": (_change(S, "surface.tsr_range", [2.0, 10.0, 1.0]),
                           "surface.tsr_range"),
    "pitch range of two numbers": (_change(_change(S, "surface.pitch_deg", ...),
                                           "surface.pitch_range", [-5.0, 30.0]),
                                   "surface.pitch_range"),
    "tsr equal to four digits": (_change(S, "surface.tsr", [5.0, 5.00001, 6.0]), "surface.tsr"),
    # design+schedule
    "free root twist": (_change(C, "design.freeze_root_twist", False),
                        "design.freeze_root_twist"),
    "frozen design": (_change(C, "design", {"chord_points": 0, "twist_points": 0}),
                      "design.chord_points"),
    "constraint at a point": (_change(C, "constraints", [{"kind": "max_chord", "bound": 5.0,
                                                          "point": 0}]), "constraints[0].point"),
    "thrust constraint": (_change(C, "constraints", [{"kind": "thrust", "bound": 1e6}]),
                          "constraints[0].kind"),
    "fraction of the unconstrained": (_change(C, "constraints", [
        {"kind": "root_flap_moment", "bound_fraction_of_unconstrained": 0.9}]),
        "constraints[0].bound_fraction_of_unconstrained"),
    # limits that meet the turbine file's only when the run loads it (before any solve)
    "rpm_min above the file's rated speed": (_change(S, "control.rpm_min", 8.0),
                                             "control.rpm_min"),
    "tip speed below the minimum rotor speed": (_change(S, "control.max_tip_speed", 50.0),
                                                "control.max_tip_speed"),
    "wind beyond the file's cut-out": (_change(S, "wind.stop", 27.0), "wind.stop"),
}


@pytest.mark.parametrize("case", list(REJECTIONS))
def test_bad_schedule_problem_is_rejected_before_any_solve(tmp_path, no_solve, case):
    doc, key = REJECTIONS[case]
    path = write_problem(tmp_path, doc)
    out = tmp_path / "out"
    with pytest.raises(InputError) as info:
        run_problem(path, out)
    err = info.value
    assert err.field == key, str(err)
    assert err.source is not None and Path(err.source).name == "problem.toml", str(err)
    assert f"'{key}'" in str(err)
    assert not out.exists(), "a results folder was created for a rejected problem"


def test_from_turbine_needs_a_control_section(tmp_path, no_solve):
    write_turbine(tmp_path)  # a rotoropt TOML turbine: no windIO control section
    doc = schedule_doc(turbine="turbine.toml", n_stations=None)
    del doc["n_stations"]
    with pytest.raises(InputError) as info:
        run_problem(write_problem(tmp_path, doc), tmp_path / "out")
    assert info.value.field == "control.from_turbine"
    assert not (tmp_path / "out").exists()


def test_schedule_problem_is_read_with_its_values(tmp_path):
    doc = schedule_doc(control={"from_turbine": True, "peak_shaving": 0.8, "a_max": False,
                                "max_tip_speed": 90.0},
                       wind={"speeds": [3.0, 5.0, 8.0, 25.0]},
                       energy={"distribution": "weibull", "k": 2.2, "mean": 9.0,
                               "availability": 0.97, "losses": 0.05},
                       schedule={"mode": "joint"}, surface={"tsr_range": [2.0, 14.5, 0.5]})
    p = load_problem(write_problem(tmp_path, doc))
    assert p.kind == "schedule" and p.schedule_mode == "joint" and not p.points
    assert p.control.from_turbine
    assert p.control.given() == {"peak_shaving": 0.8, "a_max": None, "max_tip_speed": 90.0}
    assert p.wind.grid(3.0, 25.0, "x").tolist() == [3.0, 5.0, 8.0, 25.0]
    assert (p.energy.distribution, p.energy.k, p.energy.mean) == ("weibull", 2.2, 9.0)
    assert p.surface.tsr[0] == 2.0 and p.surface.tsr[-1] == 14.5 and len(p.surface.tsr) == 26
    assert p.surface.pitch_deg == tuple(float(x) for x in range(-5, 31))  # the default
    assert p.solver.max_iter == 300 and p.solver.tol == 1e-10  # the schedule optimiser's
    # the default wind grid is cut-in..cut-out by 0.5 m/s
    p2 = load_problem(write_problem(tmp_path, schedule_doc(wind={}), "p2.toml"))
    assert np.allclose(p2.wind.grid(3.0, 25.0, "x"), np.arange(3.0, 25.01, 0.5))


@pytest.mark.parametrize("name", ["iea15_pitch_schedule", "iea15_peak_shaving",
                                  "iea15_aep_design"])
def test_bundled_schedule_problems_parse(name):
    p = load_problem(REPO / "problems" / f"{name}.toml")
    assert p.name == name and p.control.from_turbine
    # the IEA-15 limits come from its windIO file, not retyped
    assert not {"rated_power", "rpm_min", "rpm_max", "cut_in", "cut_out"} & set(p.control.given())
    if name == "iea15_aep_design":
        assert p.kind == "design+schedule"
        assert (p.design.chord_points, p.design.twist_points) == (6, 6)
        assert p.design.freeze_root_twist
        (c,) = p.constraints
        assert (c.kind, c.bound_from, c.fraction) == ("max_chord", "reference", 1.0)
        assert (p.wind.start, p.wind.stop, p.wind.step) == (3.0, 25.0, 2.0)
    else:
        assert p.kind == "schedule" and p.schedule_mode == "continuation"
        assert p.control.given().get("peak_shaving") == (0.8 if "peak" in name else None)


# --------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def schedule_run_(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sched")
    lines: list[str] = []
    outcome = _run(folder, schedule_doc(output={"figures": True}), progress=lines.append)
    return dict(outcome=outcome, out=outcome.out_dir, progress=lines)


def test_schedule_run_is_optimal_and_complete(schedule_run_):
    o, out = schedule_run_["outcome"], schedule_run_["out"]
    assert o.status == "optimal" and o.exit_code == 0, o.describe()
    for name in ("summary.json", "schedule.csv", "Cp_Ct_Cq.txt", "power_curve.png",
                 "rotor_speed_pitch.png", "thrust.png", "cp_surface.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*.tmp")), "temporary files left behind"
    s = json.loads((out / "summary.json").read_text())
    assert set(s["files"]) == {p.name for p in out.iterdir() if p.name != ".rotoropt-manifest.json"}
    manifest = json.loads((out / ".rotoropt-manifest.json").read_text())
    assert manifest["status"] == "complete" and set(manifest["files"]) == set(s["files"])
    assert s["kind"] == "schedule" and s["schedule_mode"] == "continuation"
    assert s["status"] == "optimal" and s["n_optimal"] == s["n_points"] == WINDS.size
    assert all(p["status"] == "optimal" and p["verified"] for p in s["points"])
    # the limits from the windIO control section, and where each came from
    c = s["control"]
    assert c["rated_power"] == 15e6 and c["cut_in"] == 3.0 and c["cut_out"] == 25.0
    assert c["rpm_min"] == pytest.approx(5.0, abs=1e-4)
    assert c["rpm_max"] == pytest.approx(7.56, abs=1e-3) and c["pitch_min_deg"] == 0.0
    assert c["source_of_values"]["rated_power"] == "turbine file"
    assert c["source_of_values"]["branch"] == "default"
    # AEP of the (electrical) power curve with the class I distribution, in Wh and GWh; the
    # bundled turbine file states the generator efficiency (95.756 %), so electrical < aero
    assert c["efficiency"] == pytest.approx(0.95756)
    assert c["source_of_values"]["efficiency"] == "turbine file"
    P = np.array([p["electrical_power_W"] for p in s["points"]])
    assert s["aep_Wh"] == pytest.approx(annual_energy(WINDS, P, iec_class("I")), rel=1e-12)
    assert s["aep_GWh"] == pytest.approx(s["aep_Wh"] / 1e9, rel=1e-12)
    assert s["distribution"]["mean_m_s"] == 10.0
    assert 9.5 <= s["rated_wind_speed_estimate_m_s"] <= s["rated_wind_speed_m_s"] <= 12.0
    T = [p["thrust_N"] for p in s["points"]]
    assert s["max_thrust_N"] == max(T) and s["thrust_cap_N"] is None
    assert s["shadow_prices"]["thrust_cap"]["aep_Wh_per_N"] is None
    # Ω at its limit only where the power is rated: the tie-break's share is no price
    assert s["shadow_prices"]["tip_speed"]["aep_Wh_per_m_s"] == 0.0
    assert "AEP" in o.describe() and "GWh" in o.describe()
    assert any("schedule:" in line and f"/{WINDS.size}" in line
               for line in schedule_run_["progress"])


def test_schedule_csv_has_a_row_per_wind_speed_with_units(schedule_run_):
    header, rows = _csv(schedule_run_["out"] / "schedule.csv")
    assert tuple(header) == SCHEDULE_COLUMNS
    for name in ("wind_m_s", "rotor_speed_rpm", "pitch_deg", "tip_speed_m_s", "power_W",
                 "thrust_N", "torque_Nm", "root_flap_moment_Nm"):
        assert name in header
    assert [float(r["wind_m_s"]) for r in rows] == WINDS.tolist()
    s = schedule_run_["outcome"].summary
    R = s["rotor_radius_m"]
    for r, p in zip(rows, s["points"]):
        V, rpm = float(r["wind_m_s"]), float(r["rotor_speed_rpm"])
        assert float(r["tsr"]) == pytest.approx(rpm * math.pi / 30 * R / V, rel=1e-8)
        assert float(r["power_W"]) == pytest.approx(p["power_W"], rel=1e-9)
        assert float(r["torque_Nm"]) * rpm * math.pi / 30 == pytest.approx(float(r["power_W"]),
                                                                           rel=1e-8)
        assert r["verified"] == "yes" and r["status"] == "optimal"
    regions = [r["region"] for r in rows]
    assert regions[0] == "1.5" and regions[-1] == "3" and "2" in regions
    assert "rated power" in rows[-1]["active_constraints"]


def test_schedule_csv_reanalysed_independently(schedule_run_):
    """Every row of schedule.csv re-analysed afresh with the public API (the bundled turbine
    at 12 stations, tilt and shear off, as the problem says) at its wind, rotor speed and
    pitch gives the row's aerodynamic power, thrust and torque (1e-6: the verification's
    tolerance), and the rows obey the physical identities P = Q Ω, C_P = P / (½ρAV³),
    C_T = T / (½ρAV²), λ = Ω R / V, tip speed = Ω R_tip; the electrical power is the aerodynamic
    power times the generator efficiency and never exceeds the rated 15 MW."""
    import rotoropt as ro

    header, rows = _csv(schedule_run_["out"] / "schedule.csv")
    s = json.loads((schedule_run_["out"] / "summary.json").read_text())
    rotor = ro.load_turbine("IEA-15-240-RWT", n_stations=12)
    model = ro.BEMTModel(rotor, ro.AnalysisOptions(tilt=False, shear=False))
    R, A, rho = model.rotor_radius, rotor.swept_area, rotor.environment.rho
    assert s["rotor_radius_m"] == pytest.approx(R, rel=1e-14)
    eff = s["control"]["efficiency"]
    for row in rows:
        V, rpm, pitch = (float(row[k]) for k in ("wind_m_s", "rotor_speed_rpm", "pitch_deg"))
        P, T, Q = (float(row[k]) for k in ("aerodynamic_power_W", "thrust_N", "torque_Nm"))
        omega = rpm * math.pi / 30.0
        r = model.solve(V, rpm, pitch)
        assert r.converged and r.windmill, V
        assert r.power == pytest.approx(P, rel=1e-6), V
        assert r.thrust == pytest.approx(T, rel=1e-6), V
        assert r.torque == pytest.approx(Q, rel=1e-6), V
        assert P == pytest.approx(Q * omega, rel=1e-8)
        assert float(row["CP"]) == pytest.approx(P / (0.5 * rho * A * V**3), rel=1e-8)
        assert float(row["CT"]) == pytest.approx(T / (0.5 * rho * A * V**2), rel=1e-8)
        assert float(row["tsr"]) == pytest.approx(omega * R / V, rel=1e-8)
        # WISDEM's convention: the blade tip radius, not the swept radius R (precone, prebend)
        assert float(row["tip_speed_m_s"]) == pytest.approx(omega * rotor.tip_radius, rel=1e-8)
        assert float(row["electrical_power_W"]) == pytest.approx(eff * P, rel=1e-8)
        assert float(row["electrical_power_W"]) <= 15e6 * (1 + 1e-6)
    # above rated the electrical power is the rated 15 MW
    rated = [float(r["electrical_power_W"]) for r in rows if r["region"] == "3"]
    assert rated and np.allclose(rated, 15e6, rtol=1e-6)


def test_rosco_table_reads_back(schedule_run_):
    t = read_rosco_table(schedule_run_["out"] / "Cp_Ct_Cq.txt")
    assert t.tsr.tolist() == TSR and t.pitch_deg.tolist() == PITCH and t.wind == 8.0
    assert t.cp.shape == (len(TSR), len(PITCH))
    i, j = np.unravel_index(np.argmax(t.cp), t.cp.shape)
    s = schedule_run_["outcome"].summary
    assert t.cp[i, j] == pytest.approx(s["surface"]["cp_max"], abs=1e-6)
    # the schedule's region-2 C_P is the surface's maximum, up to the grid spacing
    cp2 = max(p["CP"] for p in s["points"])
    assert cp2 >= t.cp.max() - 1e-6


def test_cli_runs_a_schedule_problem(tmp_path, capsys):
    path = write_problem(tmp_path, schedule_doc(surface={"enabled": False}))
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 0
    assert "sched: optimal" in capsys.readouterr().out
    assert not (tmp_path / "out" / "Cp_Ct_Cq.txt").exists()


def test_a_failed_reanalysis_fails_the_run(tmp_path, monkeypatch):
    verify = schedule.ScheduleOptimizer.verify_points

    def broken(self, pts, tol=1e-6):
        verify(self, pts, tol)
        for pt in pts:
            if pt.wind == 9.0:
                self._fail(pt, "re-analysis mismatch dCP=1e-3 (test)")

    monkeypatch.setattr(schedule.ScheduleOptimizer, "verify_points", broken)
    o = _run(tmp_path, schedule_doc(surface={"enabled": False}))
    assert o.status == "failed" and o.exit_code == 1
    bad = [p for p in o.summary["points"] if p["status"] != "optimal"]
    assert [p["wind_m_s"] for p in bad] == [9.0]
    assert (tmp_path / "out_sched" / "summary.json").is_file()


# --------------------------------------------------------------------------- thrust caps


@pytest.fixture(scope="module")
def peak(tmp_path_factory):
    folder = tmp_path_factory.mktemp("peak")
    doc = schedule_doc(name="peak", control={"from_turbine": True, "peak_shaving": 0.8},
                       surface={"enabled": False})
    return _run(folder, doc)


def test_peak_shaving_caps_thrust_and_costs_energy(peak):
    s = peak.summary
    assert peak.status == "optimal", peak.describe()
    u = s["unconstrained"]
    assert s["thrust_cap_N"] == pytest.approx(0.8 * u["max_thrust_N"], rel=1e-12)
    T = np.array([p["thrust_N"] for p in s["points"]])
    assert np.all(T <= s["thrust_cap_N"] * (1 + 1e-6))
    assert s["aep_Wh"] < u["aep_Wh"] and s["aep_change_from_unconstrained"] < 0
    assert s["rated_wind_speed_m_s"] > u["rated_wind_speed_m_s"]
    prices = s["shadow_prices"]["thrust_cap"]
    capped = [p for p in s["points"] if "thrust cap" in p["active_constraints"]]
    assert capped and all(p["thrust_price_W_per_N"] > 0 for p in capped)
    w = np.array(s["aep_weights_h"])
    assert prices["aep_Wh_per_N"] == pytest.approx(
        float(np.dot(prices["per_wind_W_per_N"], w)), rel=1e-12)
    assert (peak.out_dir / "schedule_unconstrained.csv").is_file()


def test_thrust_cap_aep_price_is_the_slope_of_the_aep(tmp_path, peak):
    """Wh per N from the multipliers against a finite difference of two capped runs."""
    cap = peak.summary["thrust_cap_N"]
    aep = []
    for k, c in enumerate((cap * 0.995, cap * 1.005)):
        doc = schedule_doc(name=f"cap{k}", control={"from_turbine": True, "thrust_cap": c},
                           surface={"enabled": False})
        aep.append(_run(tmp_path, doc, f"cap{k}.toml").summary["aep_Wh"])
    slope = (aep[1] - aep[0]) / (0.01 * cap)
    assert peak.summary["shadow_prices"]["thrust_cap"]["aep_Wh_per_N"] == \
        pytest.approx(slope, rel=0.02)


# --------------------------------------------------------------------------- joint NLPs


def test_joint_schedule_agrees_with_continuation(tmp_path, schedule_run_):
    o = _run_nlp(tmp_path, schedule_doc(name="joint", schedule={"mode": "joint"},
                                        surface={"enabled": False}))
    s, c = o.summary, schedule_run_["outcome"].summary
    assert o.status == "optimal", o.describe()
    assert s["nlp"]["solver_status"] == "Solve_Succeeded" and s["nlp"]["verification"]["passed"]
    assert s["aep_Wh"] == pytest.approx(c["aep_Wh"], rel=JOINT_AEP_RTOL)
    assert abs(s["joint_vs_continuation"]) < JOINT_AEP_RTOL
    for p, q in zip(s["points"], c["points"]):
        assert p["region"] == q["region"]
        assert p["power_W"] == pytest.approx(q["power_W"], rel=1e-5, abs=1.0)


def test_design_with_schedule_beats_the_reference_blade(tmp_path, schedule_run_):
    o = _run_nlp(tmp_path, codesign_doc())
    s = o.summary
    assert o.status == "optimal", o.describe()
    assert s["kind"] == "design+schedule"
    assert s["aep_Wh"] >= s["reference"]["aep_Wh"] and s["aep_gain_over_reference"] >= 0
    # the baseline is the reference blade on the same schedule problem: what kind =
    # "schedule" gives with the same model, control, wind grid and energy tables
    same = schedule_run_["outcome"].summary
    assert s["reference"]["aep_Wh"] == pytest.approx(same["aep_Wh"], rel=1e-8)
    # and without the design's induction safeguard, as a fixed blade is scheduled
    free = _run(tmp_path, schedule_doc(name="no_a_max", control={"from_turbine": True,
                                                                  "a_max": False},
                                       surface={"enabled": False})).summary
    u = s["reference_without_a_max"]
    assert u["aep_Wh"] == pytest.approx(free["aep_Wh"], rel=1e-8)
    assert u["aep_Wh"] >= s["reference"]["aep_Wh"] * (1 - 1e-9)  # one bound fewer
    assert s["aep_gain_over_reference_without_a_max"] == pytest.approx(
        s["aep_Wh"] / u["aep_Wh"] - 1.0, rel=1e-12)
    assert "without a <= a_max" in o.describe()
    assert s["reference"]["status"] == "optimal"
    # the optimised blade re-scheduled by continuation finds the joint NLP's AEP
    assert abs(s["continuation_check"]["relative_difference_to_joint"]) < 1e-6
    assert s["design"]["fresh_polars_identical"]
    for name in ("blade.csv", "blade_aerodyn15.dat", "blade_windio.yaml", "schedule.csv",
                 "schedule_reference.csv"):
        assert (o.out_dir / name).is_file(), name
    # max_chord = 1.0 x the reference blade's largest (interior) chord
    from rotoropt.formats.turbine import load_turbine

    ref = load_turbine("IEA-15-240-RWT", n_stations=12).blade.chord[1:-1]
    assert max(s["design"]["chord_m"]) <= ref.max() * (1 + 1e-6)
