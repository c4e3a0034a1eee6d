"""The bundled IEA-15-240-RWT, default options, against the turbine's published numbers.

Published steady table (IEA-15-240-RWT documentation, computed with WISDEM/CCBlade):
region-2 point 10.20965 m/s, 7.253489 rpm, pitch 0 → aerodynamic C_P 0.46363; rated
wind speed 10.66 m/s; rated electrical power 15 MW. The environment (shear 0.12), tip-speed
limit (95 m/s) and generator efficiency (95.756 %) come from the bundled turbine file.

``PUBLISHED_TABLE`` holds rows of the turbine repository's
``performance/performance_ccblade.dat`` (IEAWindTask37/IEA-15-240-RWT): wind (m/s), rotor
speed (rpm), pitch (deg), aerodynamic power (W), thrust (N), aerodynamic C_P, C_T.
"""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest
from conftest import REPO

from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.bemt import SEED
from rotoropt.formats.turbine import load_turbine
from rotoropt.problem.reader import load_problem
from rotoropt.problem.records import WindSpec, turbine_metadata
from rotoropt.runs.schedule import run_schedule_problem

PUBLISHED_REGION2 = dict(wind=10.20965, rpm=7.253489, pitch=0.0, cp=0.46363)
PUBLISHED_RATED_WIND = 10.66
PUBLISHED_TABLE = {
    "region 2": [(7.5009, 5.3290, 0.0, 5.4581e6, 1.2175e6, 0.46369, 0.77583),
                 (10.210, 7.2535, 0.0, 1.3764e7, 2.2556e6, 0.46369, 0.77583)],
    "rated": [(10.659, 7.4992, 0.0, 1.5665e7, 2.4376e6, 0.46376, 0.76922)],
    "region 3": [(11.699, 7.4992, 5.4014, 1.5665e7, 1.7623e6, 0.35072, 0.46163),
                 (13.465, 7.4992, 9.1026, 1.5665e7, 1.4207e6, 0.23004, 0.28093),
                 (17.674, 7.4992, 15.058, 1.5665e7, 1.0451e6, 0.10172, 0.11995),
                 (25.0, 7.4992, 22.813, 1.5665e7, 7.7104e5, 0.035944, 0.044230)],
}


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
        assert rotor.info["generator_efficiency"] == 0.95756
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
    t = load_turbine(p.turbine)
    spec = p.control.spec(turbine_metadata(t), p.source)
    assert spec.max_tip_speed == 95.0 and spec.efficiency == pytest.approx(0.95756)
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
        assert float(r["electrical_power_W"]) == pytest.approx(0.95756 * float(r["power_W"]))
    elec = {float(r["wind_m_s"]): float(r["electrical_power_W"]) for r in rows}
    assert elec[11.0] == pytest.approx(15e6, rel=1e-6)
    assert elec[13.0] == pytest.approx(15e6, rel=1e-6)
    tip = np.array([float(r["tip_speed_m_s"]) for r in rows])
    assert np.all(tip <= 95.0 * (1 + 1e-4))
    # above rated the rotor turns at the published 7.4992 rpm: 95 m/s on the 120.97 m blade
    rpm = {float(r["wind_m_s"]): float(r["rotor_speed_rpm"]) for r in rows}
    assert rpm[13.0] == pytest.approx(7.4992, abs=2e-4)
    est = o.summary["rated_wind_speed_estimate_m_s"]
    assert est == pytest.approx(PUBLISHED_RATED_WIND, abs=0.05)


@pytest.mark.parametrize("region", list(PUBLISHED_TABLE))
def test_default_analysis_follows_the_published_table(iea15, region):
    """At the published (V, Ω, θ): region 2 and rated within 1 % in C_P and power and
    1.5 % in thrust; region 3 within 1 % up to 13.5 m/s. Higher up the power is steep in
    pitch, so there the stated tolerance is the pitch that gives the published power:
    within 0.3° (measured 0.2° at 25 m/s, where power at the published pitch is −4.3 %)."""
    model = BEMTModel(iea15)
    for V, rpm, pitch, P, T, cp, ct in PUBLISHED_TABLE[region]:
        r = model.solve(V, rpm, pitch)
        assert r.converged
        if V < 14.0:
            assert r.cp == pytest.approx(cp, rel=0.01), V
            assert r.power == pytest.approx(P, rel=0.01), V
            assert r.thrust == pytest.approx(T, rel=0.015), V
            assert r.ct == pytest.approx(ct, rel=0.015), V
            continue
        # secant on pitch for the published aerodynamic power
        th0, th1 = pitch, pitch - 0.5
        f0, f1 = r.power / P - 1.0, model.solve(V, rpm, th1).power / P - 1.0
        for _ in range(8):
            th0, th1, f0 = th1, th1 - f1 * (th1 - th0) / (f1 - f0), f1
            f1 = model.solve(V, rpm, th1).power / P - 1.0
            if abs(f1) < 1e-6:
                break
        assert abs(f1) < 1e-4
        assert abs(th1 - pitch) < 0.3, (V, th1, pitch)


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
