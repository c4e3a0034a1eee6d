"""Design runs end to end (:mod:`rotoropt.runs.design`): solve, verify, write, and the bundled problems.

A small synthetic rotor (12 design stations, the helpers of ``test_problem_file.py``)
is designed into ``tmp_path``; the files are read back (JSON, CSV, the AeroDyn blade
file through :func:`~rotoropt.formats.aerodyn_blade.read_aerodyn_blade`, the windIO YAML).
An interrupted write must leave no ``summary.json``; a corrupted NLP solution must be
caught by the float re-analysis. The bundled problems run with figures off.
"""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
import yaml
from conftest import REPO
from test_glauert import glauert_cp, glauert_design
from test_problem_file import base_problem, write_problem, write_turbine

from rotoropt.formats.aerodyn_blade import read_aerodyn_blade, write_aerodyn_blade
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp import spec as nlp
from rotoropt.problem.reader import load_problem
from rotoropt.runs import designfiles
from rotoropt.runs.design import run_problem
from rotoropt.runs.designfiles import BLADE_COLUMNS, windio_outer_shape_text
from rotoropt.runs.records import CP_TOLERANCE

FIGURES = ("planform.png", "induction.png", "alpha_stall.png", "loads.png")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """The base problem (max C_P, thrust <= 97 % of the reference blade's) with figures."""
    folder = tmp_path_factory.mktemp("small")
    write_turbine(folder)
    doc = base_problem()
    doc["output"]["figures"] = True
    path = write_problem(folder, doc)
    lines = []
    outcome = run_problem(path, folder / "out", progress=lines.append)
    return dict(outcome=outcome, out=folder / "out", folder=folder, progress=lines)


def test_small_design_is_optimal_verified_and_complete(small_run):
    o, out = small_run["outcome"], small_run["out"]
    assert o.status == "optimal", o.describe()
    assert o.exit_code == 0
    for name in ("summary.json", "blade.csv", "blade_aerodyn15.dat", "blade_windio.yaml",
                 *FIGURES):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*.tmp")), "temporary files left behind"
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "optimal" and s["solver_status"] == "Solve_Succeeded"
    assert s["iterations"] > 0 and s["solve_time_s"] > 0
    assert s["problem"] == "small" and s["turbine"] == "turbine.toml"
    assert set(s["files"]) >= {"summary.json", "blade.csv", "blade_aerodyn15.dat"}
    (p,), (ref,) = s["points"], s["reference"]
    for key in ("wind_m_s", "tsr", "rotor_speed_rpm", "pitch_deg", "CP", "CT", "power_W",
                "thrust_N", "root_flap_moment_Nm"):
        assert np.isfinite(p[key]) and np.isfinite(ref[key]), key
    assert p["tsr"] == pytest.approx(7.0, rel=1e-12)
    q = 0.5 * 1.225 * np.pi * 40.0**2 * 8.0**2
    assert p["CP"] == pytest.approx(p["power_W"] / (q * 8.0), rel=1e-12)
    assert p["CT"] == pytest.approx(p["thrust_N"] / q, rel=1e-12)
    # the thrust cap is 97 % of the reference blade's thrust, and it binds
    cons = {c["name"]: c for c in s["constraints"]}
    cap = cons["thrust cap"]
    assert cap["bound"] == pytest.approx(0.97 * ref["thrust_N"], rel=1e-12)
    assert cap["active"] and cap["satisfied"] and cap["shadow_price_power"] > 0
    assert p["thrust_N"] <= cap["bound"] * (1 + 1e-6)
    assert "W of power per N" in cap["description"]
    assert all(c["satisfied"] for c in s["constraints"])
    assert s["verification"]["passed"] and s["verification"]["delta_cp"] < CP_TOLERANCE
    v = s["verification"]["points"][0]
    assert v["all_windmill"] and abs(v["cp_fresh_model"] - p["CP"]) < CP_TOLERANCE
    # the text summary names the shadow price in words
    text = o.describe()
    assert "small: optimal" in text and "thrust cap:" in text and "W of power per N" in text
    assert any("solving" in line for line in small_run["progress"])


def test_written_design_reanalysed_independently_gives_the_summary(small_run):
    """blade.csv read back into the turbine (chord and twist as written, 10 significant
    digits) and analysed afresh with the public API at the problem's model (tilt and shear
    off) gives summary.json's numbers: Ω = λ V / R = 7 · 8 / 40 rad/s, C_P and C_T within
    1e-7 (what the CSV's rounding allows), P = C_P ½ρAV³ and T = C_T ½ρAV², P = Q Ω, and the
    written station columns a, φ, α are the fresh solution's."""
    import rotoropt as ro

    out, folder = small_run["out"], small_run["folder"]
    s = json.loads((out / "summary.json").read_text())
    (p,) = s["points"]
    assert p["rotor_speed_rpm"] == pytest.approx(7.0 * 8.0 / 40.0 * 30.0 / np.pi, rel=1e-12)
    with open(out / "blade.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    col = {k: np.array([float(r[k]) for r in rows]) for k in ("r_m", "chord_m", "twist_deg",
                                                              "a", "phi_deg", "alpha_deg")}
    base = ro.load_turbine(folder / "turbine.toml")
    np.testing.assert_allclose(col["r_m"], base.blade.span, rtol=1e-9)
    rotor = base.with_blade(chord=col["chord_m"], twist_deg=col["twist_deg"])
    model = ro.BEMTModel(rotor, ro.AnalysisOptions(tilt=False, shear=False))
    r = model.solve(8.0, p["rotor_speed_rpm"], 0.0)
    assert r.converged and r.windmill
    assert r.cp == pytest.approx(p["CP"], abs=1e-7)
    assert r.ct == pytest.approx(p["CT"], abs=1e-7)
    rho, A = rotor.environment.rho, np.pi * 40.0**2
    assert p["power_W"] == pytest.approx(p["CP"] * 0.5 * rho * A * 8.0**3, rel=1e-12)
    assert p["thrust_N"] == pytest.approx(p["CT"] * 0.5 * rho * A * 8.0**2, rel=1e-12)
    assert r.power == pytest.approx(r.torque * p["rotor_speed_rpm"] * np.pi / 30.0, rel=1e-13)
    assert r.power == pytest.approx(p["power_W"], rel=1e-6)
    st = r.to_dict()["stations"]
    inner = np.asarray(st["region"]) == "windmill"
    assert inner.sum() == 12
    np.testing.assert_allclose(col["a"][inner], np.asarray(st["a"])[inner], atol=1e-6)
    np.testing.assert_allclose(col["phi_deg"][inner], np.asarray(st["phi_deg"])[inner], atol=1e-5)
    np.testing.assert_allclose(col["alpha_deg"][inner], np.asarray(st["alpha_deg"])[inner],
                               atol=1e-5)
    # the reference blade (the turbine file as it is) gives the summary's reference point
    (ref,) = s["reference"]
    r0 = ro.BEMTModel(base, ro.AnalysisOptions(tilt=False, shear=False)).solve(
        8.0, p["rotor_speed_rpm"], 0.0)
    assert r0.cp == pytest.approx(ref["CP"], rel=1e-10)
    assert r0.thrust == pytest.approx(ref["thrust_N"], rel=1e-10)
    # and the design gains power at the binding thrust cap
    assert p["CP"] > ref["CP"] and p["thrust_N"] < ref["thrust_N"]


def test_blade_csv_holds_every_station(small_run):
    o, out = small_run["outcome"], small_run["out"]
    rotor = o.designs[0].rotor
    with open(out / "blade.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == BLADE_COLUMNS
    assert len(rows) == rotor.blade.n_stations == 14
    col = {k: np.array([float(r[k]) for r in rows]) for k in BLADE_COLUMNS if k != "region"}
    np.testing.assert_allclose(col["r_m"], rotor.blade.span, rtol=1e-9)
    np.testing.assert_allclose(col["chord_m"], rotor.blade.chord, rtol=1e-9)
    np.testing.assert_allclose(col["twist_deg"], rotor.blade.twist_deg, rtol=1e-9, atol=1e-9)
    res = o.designs[0].result
    np.testing.assert_allclose(col["chord_m"][1:-1], res.chord, rtol=1e-9)
    inner = slice(1, -1)
    assert [r["region"] for r in rows[inner]] == ["windmill"] * 12
    # a <= a_max = 0.5 (IPOPT may overstep its bounds by ~1e-8)
    assert np.all((col["a"][inner] > 0) & (col["a"][inner] < 0.5 + 1e-6))
    np.testing.assert_allclose(col["alpha_deg"],
                               np.degrees(o.designs[0].analyses[0].stations.alpha), rtol=1e-9)
    # stall margin = α_stall − α: one airfoil, so one stall angle, within the polar's range
    stall = (col["alpha_deg"] + col["stall_margin_deg"])[inner]
    np.testing.assert_allclose(stall, stall[0], rtol=1e-9)
    assert 10.0 < stall[0] < 20.0
    # the end stations keep the reference blade's end taper, scaled by the design's change
    # at the adjacent station (test_design_baselines.py checks the twist)
    b0 = load_turbine(small_run["folder"] / "turbine.toml").blade
    for end, near in ((0, 1), (-1, -2)):
        assert col["chord_m"][end] == pytest.approx(
            b0.chord[end] * col["chord_m"][near] / b0.chord[near], rel=1e-8)


def test_aerodyn_blade_file_reads_back_exactly(small_run):
    o, out = small_run["outcome"], small_run["out"]
    rotor = o.designs[0].rotor
    table = read_aerodyn_blade(out / "blade_aerodyn15.dat")
    b = rotor.blade
    assert table.n_nodes == b.n_stations
    assert np.array_equal(table.span, b.span - rotor.hub_radius)
    assert table.span[0] == 0.0 and table.span[-1] == rotor.tip_radius - rotor.hub_radius
    assert np.array_equal(table.chord, b.chord)
    assert np.array_equal(table.twist_deg, b.twist_deg)
    assert np.array_equal(table.curve_ac, b.precurve)
    assert np.array_equal(table.sweep_ac, b.presweep)
    assert np.all(table.af_id == 1)
    # one airfoil and no stall delay: every station has the same polar, so one file
    assert o.summary["designs"][0]["aerodyn_airfoils"] == ["design_AeroDyn15_Polar_01"]


def test_openfast_set_of_the_design_reproduces_its_fresh_analysis(small_run):
    """design_AeroDyn15.dat (+ its ElastoDyn rotor lines) read back gives blade.csv's C_P."""
    from rotoropt.analysis.operating import BEMTModel
    from rotoropt.formats.turbine import load_turbine
    from rotoropt.polars.options import PolarOptions

    o, out = small_run["outcome"], small_run["out"]
    for name in ("design_AeroDyn15.dat", "design_ElastoDyn_rotor.dat",
                 "Airfoils/design_AeroDyn15_Polar_01.dat"):
        assert (out / name).is_file() and name in o.summary["files"], name
    problem = load_problem(small_run["folder"] / "problem.toml")
    back = load_turbine(out / "design_AeroDyn15.dat")
    model = BEMTModel(back, problem.model.analysis_options(PolarOptions()))
    ref = o.designs[0].analyses[0]
    r = model.solve(ref.wind, ref.rotor_speed_rpm, ref.pitch_deg)
    assert abs(r.cp - ref.cp) < 1e-6


def test_windio_outer_shape_matches_the_blade(small_run):
    o, out = small_run["outcome"], small_run["out"]
    rotor = o.designs[0].rotor
    doc = yaml.safe_load((out / "blade_windio.yaml").read_text())
    shape = doc["components"]["blade"]["outer_shape"]
    grid = np.array(shape["chord"]["grid"])
    assert grid[0] == 0.0 and grid[-1] == 1.0 and np.all(np.diff(grid) > 0)
    np.testing.assert_allclose(grid * (rotor.tip_radius - rotor.hub_radius) + rotor.hub_radius,
                               rotor.blade.span, rtol=1e-14)
    assert np.array_equal(shape["chord"]["values"], rotor.blade.chord)
    assert np.array_equal(shape["twist"]["values"], rotor.blade.twist_deg)  # degrees (v2)
    assert doc["windIO_version"].startswith("2")


def test_aerodyn_writer_round_trip_with_curvature(tmp_path):
    n = 9
    span = np.linspace(0.0, 60.0, n) + np.r_[0, np.random.default_rng(1).uniform(0, 1, n - 1)]
    span = np.sort(span)
    crv = -1e-4 * span**2 / 3.0
    path = write_aerodyn_blade(tmp_path / "b.dat", bl_span=span, chord=np.linspace(4, 1, n) / 3,
                               twist_deg=np.linspace(13.1, -0.7, n) / 7, af_id=[1] * 4 + [2] * 5,
                               curve_ac=crv, sweep_ac=np.full(n, 0.1 / 3), title="test\nblade")
    t = read_aerodyn_blade(path)
    assert np.array_equal(t.span, span) and np.array_equal(t.curve_ac, crv)
    assert np.array_equal(t.chord, np.linspace(4, 1, n) / 3)
    assert np.array_equal(t.twist_deg, np.linspace(13.1, -0.7, n) / 7)
    assert np.array_equal(t.sweep_ac, np.full(n, 0.1 / 3))
    assert list(t.af_id) == [1] * 4 + [2] * 5
    np.testing.assert_allclose(t.curve_angle_deg, np.degrees(np.arctan(np.gradient(crv, span))),
                               rtol=1e-15)
    assert not t.notes


def test_interrupted_write_leaves_no_summary(tmp_path, monkeypatch):
    write_turbine(tmp_path)
    path = write_problem(tmp_path, base_problem())
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"status": "optimal"}')  # a previous run's result
    (out / ".rotoropt-manifest.json").write_text('{"tool": "rotoropt", "files": ["summary.json"]}')

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("interrupted while writing the blade file")

    monkeypatch.setattr(designfiles, "write_openfast_set", crash)
    with pytest.raises(KeyboardInterrupt):
        run_problem(path, out)
    # blade.csv was written before the interruption: removed, no partial result survives
    assert not (out / "blade.csv").exists()
    assert not (out / "summary.json").exists()
    assert not (out / ".rotoropt.lock").exists()
    assert not (out / "blade_aerodyn15.dat").exists()
    assert not list(out.glob(".*.tmp"))


def test_verification_catches_a_corrupted_solution(tmp_path, monkeypatch):
    write_turbine(tmp_path)
    path = write_problem(tmp_path, base_problem())
    solve = nlp.SANDProblem.solve

    def corrupted(self, *args, **kwargs):
        res = solve(self, *args, **kwargs)
        assert res.status == "optimal"
        res.phi = [phi + 1e-4 for phi in res.phi]  # off the BEMT root by 1e-4 rad
        return res

    monkeypatch.setattr(nlp.SANDProblem, "solve", corrupted)
    o = run_problem(path, tmp_path / "out")
    assert o.status == "failed" and o.exit_code != 0
    rec = o.designs[0]
    assert rec.result.solver_status == "Solve_Succeeded"  # IPOPT was happy; the check is not
    assert not rec.verification.passed and rec.verification.delta_cp > CP_TOLERANCE
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "failed" and not s["verification"]["passed"]
    assert any("verification failed" in m for m in s["messages"])
    # no optimal-looking blade next to a failed verdict
    assert not (tmp_path / "out" / "blade.csv").exists()
    assert not (tmp_path / "out" / "blade_aerodyn15.dat").exists()


def test_cap_from_the_unconstrained_optimum_and_infeasible_verdict(tmp_path):
    write_turbine(tmp_path)
    doc = base_problem()
    doc["constraints"][0] = {"kind": "thrust", "name": "thrust cap", "point": 0,
                             "bound_fraction_of_unconstrained": 0.9}
    o = run_problem(write_problem(tmp_path, doc), tmp_path / "capped")
    assert o.status == "optimal", o.describe()
    s = o.summary
    unc = s["unconstrained"]
    assert unc["status"] == "optimal"
    cap = next(c for c in s["constraints"] if c["name"] == "thrust cap")
    assert cap["bound"] == pytest.approx(0.9 * unc["thrust_N"][0], rel=1e-12)
    assert cap["active"] and cap["shadow_price"] > 0
    assert s["points"][0]["CP"] < unc["CP"][0]
    assert "unconstrained optimum" in cap["bound_source"]

    # a power floor no blade under a tiny thrust cap can give: infeasible, nothing written
    doc = base_problem()
    doc["constraints"] = [{"kind": "thrust", "bound": 1e3, "point": 0},
                          {"kind": "power_min", "bound_fraction_of_reference": 1.0, "point": 0}]
    doc["solver"]["max_iter"] = 150
    o = run_problem(write_problem(tmp_path, doc), tmp_path / "infeasible")
    assert o.status in ("infeasible", "failed") and o.exit_code != 0
    s = json.loads((tmp_path / "infeasible" / "summary.json").read_text())
    assert s["status"] == o.status and s["messages"]
    assert "thrust" in " ".join(s["messages"])
    assert not (tmp_path / "infeasible" / "blade.csv").exists()


def test_each_point_designs_go_to_their_own_folders(tmp_path):
    write_turbine(tmp_path)
    doc = base_problem()
    doc["points"] = [{"wind": 8.0, "tsr": 6.0}, {"wind": 8.0, "tsr": 8.0}]
    doc["constraints"] = [{"kind": "max_chord", "bound": 3.5}]
    doc["objective"]["each_point"] = True
    o = run_problem(write_problem(tmp_path, doc), tmp_path / "out")
    assert o.status == "optimal", o.describe()
    assert len(o.designs) == 2 and len(o.summary["designs"]) == 2
    for k in (0, 1):
        assert (tmp_path / "out" / f"point_{k}" / "blade.csv").is_file()
        assert (tmp_path / "out" / f"point_{k}" / "blade_aerodyn15.dat").is_file()
    assert [p["tsr"] for p in o.summary["points"]] == pytest.approx([6.0, 8.0])
    # two different blades, each at least as good as the reference at its own TSR
    assert not np.allclose(o.designs[0].result.chord, o.designs[1].result.chord)
    for p, r in zip(o.summary["points"], o.summary["reference"]):
        assert p["CP"] >= r["CP"] - 1e-9


# --------------------------------------------------------------------------- bundled problems


def test_bundled_glauert_problem_reaches_glauerts_optimum(tmp_path):
    """λ = 7.5 of problems/glauert_ideal.toml: C_P within 1e-7 below the exact optimum.

    The problem integrates by the composite Simpson rule over the 201 design stations;
    CCBlade's trapezoid rule lies 5.3e-6 above the exact integral on the same stations
    (airfoils/ideal/generate.py).
    """
    p = load_problem(REPO / "problems" / "glauert_ideal.toml")
    p = dataclasses.replace(p, points=(p.points[3],), point_names=(p.point_names[3],),
                            figures=False)
    o = run_problem(p, tmp_path / "glauert")
    assert o.status == "optimal", o.describe()
    cp = o.summary["points"][0]["CP"]
    assert 0.0 <= glauert_cp(7.5) - cp < 1e-7
    assert cp == pytest.approx(0.5808, abs=1e-4)
    res = o.designs[0].analyses[0].stations
    inner = res.region == "windmill"
    a_g, _, _ = glauert_design(7.5 * res.r[inner] / 50.0)
    np.testing.assert_allclose(res.a[inner], a_g, atol=1e-5)
    assert inner.sum() == 201


def test_bundled_iea15_problems_are_optimal(tmp_path):
    pytest.importorskip("windIO")
    p = load_problem(REPO / "problems" / "iea15_max_cp.toml")
    o = run_problem(dataclasses.replace(p, figures=False), tmp_path / "max_cp")
    assert o.status == "optimal", o.describe()
    s = o.summary
    assert s["points"][0]["CP"] >= s["reference"][0]["CP"]
    chord_cap = next(c for c in s["constraints"] if c["kind"] == "max_chord")
    assert chord_cap["bound"] == pytest.approx(5.764836827022541)
    assert chord_cap["satisfied"]
    # the full windIO turbine: the input file with the optimised chord and twist
    from rotoropt.formats.windio import read_windio

    back = read_windio(tmp_path / "max_cp" / "turbine_windio.yaml")
    designed = o.designs[0].rotor.blade
    np.testing.assert_allclose(back.blade.chord, designed.chord, rtol=1e-12)
    np.testing.assert_allclose(back.blade.twist_deg, designed.twist_deg, rtol=0, atol=1e-12)
    assert back.info["rated_power"] == o.designs[0].rotor.info["rated_power"]

    p = load_problem(REPO / "problems" / "iea15_thrust_capped.toml")
    o = run_problem(dataclasses.replace(p, figures=False), tmp_path / "capped")
    assert o.status == "optimal", o.describe()
    s2 = o.summary
    assert s2["unconstrained"]["CP"][0] == pytest.approx(s["points"][0]["CP"], abs=1e-7)
    cap = next(c for c in s2["constraints"] if c["kind"] == "thrust")
    assert cap["bound"] == pytest.approx(0.9 * s["points"][0]["thrust_N"], rel=1e-6)
    assert cap["active"] and s2["points"][0]["thrust_N"] <= cap["bound"] * (1 + 1e-6)
    assert all(c["satisfied"] for c in s2["constraints"])


def test_windio_text_is_plain_yaml():
    from rotors import synthetic_rotor

    rotor = synthetic_rotor(n_stations=5, with_end_stations=True)
    doc = yaml.safe_load(windio_outer_shape_text(rotor, comment="a\nb"))
    assert doc["components"]["blade"]["outer_shape"]["twist"]["values"] == \
        rotor.blade.twist_deg.tolist()
