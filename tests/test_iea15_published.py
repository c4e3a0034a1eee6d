"""The bundled IEA-15-240-RWT, default options, against the turbine's published numbers.

Published steady table (IEA-15-240-RWT documentation, computed with WISDEM/CCBlade):
region-2 point 10.20965 m/s, 7.253489 rpm, pitch 0 → aerodynamic C_P 0.46363; rated
wind speed 10.66 m/s; rated electrical power 15 MW. The environment (shear 0.12), tip-speed
limit (95 m/s) and generator efficiency (96.55 %) come from the bundled turbine file.
"""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest
from conftest import REPO

from rotoropt.bemt import SEED
from rotoropt.formats.turbine import load_turbine
from rotoropt.operating import AnalysisOptions, BEMTModel
from rotoropt.problem import WindSpec, load_problem
from rotoropt.schedule_run import run_schedule_problem

PUBLISHED_REGION2 = dict(wind=10.20965, rpm=7.253489, pitch=0.0, cp=0.46363)
PUBLISHED_RATED_WIND = 10.66


@pytest.fixture(scope="module")
def iea15():
    pytest.importorskip("windIO")
    return load_turbine("IEA-15-240-RWT")


def test_bundled_turbine_carries_the_repository_environment_and_control(iea15):
    bundled = load_turbine(REPO / "problems" / "turbines" / "IEA-15-240-RWT.toml")
    for rotor in (iea15, bundled):
        assert rotor.environment.shear_exponent == 0.12
        assert (rotor.environment.rho, rotor.environment.mu) == (1.225, 1.81206e-5)
        assert rotor.info["max_tip_speed"] == 95.0
        assert rotor.info["generator_efficiency"] == 0.9655
        assert "IEA-15-240-RWT" in rotor.info["environment_source"]


def test_default_analysis_at_the_published_region2_point(iea15):
    model = BEMTModel(iea15)
    assert model.n_sectors == 4 and model.shear == 0.12  # CCBlade's default sectors
    p = PUBLISHED_REGION2
    r = model.solve(p["wind"], p["rpm"], p["pitch"])
    assert r.converged
    # measured +0.40 % (the remaining difference: polar fits and station grid)
    assert r.cp == pytest.approx(p["cp"], rel=0.01)
    q = 0.5 * 1.225 * p["wind"] ** 3 * iea15.swept_area
    assert r.power == pytest.approx(p["cp"] * q, rel=0.01)
    # the seed's reading (its precone closure, drag-free induction): 0.4 points higher,
    # outside the 1 % the default meets (measured +1.28 %)
    seed = BEMTModel(iea15, AnalysisOptions(closure=SEED.closure)).solve(
        p["wind"], p["rpm"], p["pitch"])
    assert seed.cp > r.cp + 0.003 and seed.cp > 1.01 * p["cp"]


@pytest.mark.slow
def test_bundled_schedule_reaches_the_published_rated_point(tmp_path):
    pytest.importorskip("windIO")
    p = load_problem(REPO / "problems" / "iea15_pitch_schedule.toml")
    spec = p.control.spec(load_turbine(p.turbine).info, p.source)
    assert spec.max_tip_speed == 95.0 and spec.efficiency == pytest.approx(0.9655)
    # region 2, the last point below rated and two above (the whole curve is the bundled run)
    p = dataclasses.replace(p, wind=WindSpec(speeds=(8.0, 10.5, 11.0, 13.0)), figures=False,
                            surface=dataclasses.replace(p.surface, enabled=False))
    o = run_schedule_problem(p, tmp_path / "sched")
    assert o.status == "optimal", o.describe()
    rows = list(csv.DictReader(open(tmp_path / "sched" / "schedule.csv", newline="")))
    cp = {float(r["wind_m_s"]): float(r["CP"]) for r in rows}
    assert cp[8.0] == pytest.approx(PUBLISHED_REGION2["cp"], rel=0.01)
    for r in rows:
        assert float(r["aerodynamic_power_W"]) == float(r["power_W"])
        assert float(r["electrical_power_W"]) == pytest.approx(0.9655 * float(r["power_W"]))
    elec = {float(r["wind_m_s"]): float(r["electrical_power_W"]) for r in rows}
    assert elec[11.0] == pytest.approx(15e6, rel=1e-6)
    assert elec[13.0] == pytest.approx(15e6, rel=1e-6)
    tip = np.array([float(r["tip_speed_m_s"]) for r in rows])
    assert np.all(tip <= 95.0 * (1 + 1e-4))
    est = o.summary["rated_wind_speed_estimate_m_s"]
    assert est == pytest.approx(PUBLISHED_RATED_WIND, abs=0.05)


def test_one_swept_area_for_show_coefficients_and_tables(iea15, capsys):
    from rotoropt.cli import main

    area = iea15.swept_area
    assert area == pytest.approx(np.pi * (120.97 * np.cos(np.radians(4.0))
                                          - 4.0 * np.sin(np.radians(4.0))) ** 2)
    for opts in (AnalysisOptions(), AnalysisOptions(precurve=False, tilt=False, shear=False)):
        assert BEMTModel(iea15, opts).area == area
    assert main(["show", "IEA-15-240-RWT"]) == 0
    assert f"{area:.6g} m^2" in capsys.readouterr().out
    assert main(["analyze", "IEA-15-240-RWT", "--wind", "8", "--rpm", "6", "--pitch", "0",
                 "--json", "--no-shear"]) == 0
    import json

    rec = json.loads(capsys.readouterr().out)
    assert rec["model"]["swept_area_m2"] == pytest.approx(area)
    q = 0.5 * 1.225 * 8.0**3 * area
    assert rec["CP"] == pytest.approx(rec["power_W"] / q, rel=1e-12)


def test_stall_delay_from_the_command_line(iea15, capsys):
    import json

    from rotoropt.cli import main

    args = ["analyze", "IEA-15-240-RWT", "--wind", "20", "--rpm", "5", "--pitch", "0",
            "--json", "--no-tilt", "--no-shear"]
    out = {}
    for name in ("none", "du-selig", "du-selig-eggers", "snel"):
        assert main(args + ["--stall-delay", name]) == 0
        out[name] = json.loads(capsys.readouterr().out)
        assert out[name]["model"]["stall_delay"] == name
    assert out["du-selig"]["CP"] > out["none"]["CP"] + 1e-3  # stalled inboard sections gain
    assert out["du-selig-eggers"]["CP"] < out["du-selig"]["CP"]  # Eggers' drag
    assert main(args + ["--stall-delay", "du-selig", "--stall-delay-form", "preprocessed"]) == 0
    pre = json.loads(capsys.readouterr().out)
    assert pre["model"]["stall_delay_form"] == "preprocessed"
    assert pre["CP"] != pytest.approx(out["du-selig"]["CP"], rel=1e-6)
    assert main(args + ["--shear", "1.5"]) == 2
