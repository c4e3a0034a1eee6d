"""``rotoropt analyze --table`` / ``--tsr`` and ``rotoropt surface --rosco``.

* A V/Ω/θ table is solved in one process by the batch solve, and every row
  equals the single-point ``analyze`` of the same point; the NREL 5-MW schedule
  of ``../shared/data`` gives CCBlade's published power (its test's tolerance).
* Header spellings and units (rad/s, rad, tip-speed ratio) are understood;
  bad tables are one-line errors naming file, line and column (exit 2).
* ``--tsr`` is ``--rpm = TSR V / R``; ``surface --rosco`` writes a file that
  reads back with the surface's coefficients.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import shared_path
from test_cli import assert_one_line_error, run, write_small_turbine

from rotoropt.formats.operating_table import TOTALS_COLUMNS, read_operating_table
from rotoropt.formats.rosco import read_rosco_table


@pytest.fixture(scope="module")
def turbine(tmp_path_factory):
    return write_small_turbine(tmp_path_factory.mktemp("batch"))


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_table_rows_equal_single_points(turbine, tmp_path, capsys):
    table = tmp_path / "ops.csv"
    table.write_text("Wind Speed (m/s),Rotor Speed [rad/s],Pitch (deg),note\n"
                     "6,2.1,0,a\n# a comment line\n9,3.0,1.5,b\n12,3.2,6,c\n")
    out = tmp_path / "totals.csv"
    code, _, err = run(capsys, "analyze", turbine, "--table", table, "--out", out)
    assert code == 0, err
    assert "wind <- 'Wind Speed (m/s)'" in err
    rows = _rows(out)
    assert list(rows[0]) == list(TOTALS_COLUMNS)
    assert [r["row"] for r in rows] == ["2", "4", "5"]  # lines of the table
    for r, (v, om, p) in zip(rows, ((6, 2.1, 0), (9, 3.0, 1.5), (12, 3.2, 6))):
        rpm = om * 30 / math.pi
        assert float(r["rotor_speed_rpm"]) == pytest.approx(rpm, rel=1e-9)
        code, text, err = run(capsys, "analyze", turbine, "--wind", v, "--rpm", repr(rpm),
                              "--pitch", p, "--json")
        assert code == 0, err
        one = json.loads(text)
        # the same names as the single-point JSON
        for key in ("power_W", "thrust_N", "torque_Nm", "root_flap_moment_Nm", "CP", "CT"):
            assert float(r[key]) == pytest.approx(one[key], rel=1e-8), key
        assert r["converged"] == "True"


def test_tsr_is_an_alternative_to_rpm(turbine, capsys):
    code, text, err = run(capsys, "analyze", turbine, "--wind", 8, "--tsr", 7, "--pitch", 0,
                          "--json")
    assert code == 0, err
    by_tsr = json.loads(text)
    assert by_tsr["tsr"] == pytest.approx(7.0, rel=1e-12)
    code, text, _ = run(capsys, "analyze", turbine, "--wind", 8, "--rpm",
                        repr(by_tsr["rotor_speed_rpm"]), "--pitch", 0, "--json")
    assert json.loads(text)["power_W"] == pytest.approx(by_tsr["power_W"], rel=1e-12)
    assert_one_line_error(*run(capsys, "analyze", turbine, "--wind", 8, "--tsr", 7, "--rpm", 9,
                               "--pitch", 0))
    code, out, err = run(capsys, "analyze", turbine, "--wind", 8, "--pitch", 0)
    assert_one_line_error(code, out, err)
    assert "--rpm or --tsr" in err


def test_tsr_table_in_json(turbine, tmp_path, capsys):
    table = tmp_path / "ops.csv"
    table.write_text("v_m_s,lambda,theta_rad\n8,7,0\n10,6,0.05\n")
    code, text, err = run(capsys, "analyze", turbine, "--table", table, "--json")
    assert code == 0, err
    doc = json.loads(text)
    assert doc["columns_read"] == {"wind": "v_m_s", "tsr": "lambda", "pitch": "theta_rad"}
    p = doc["points"]
    assert [q["tsr"] for q in p] == pytest.approx([7.0, 6.0], rel=1e-12)
    assert p[1]["pitch_deg"] == pytest.approx(math.degrees(0.05))
    code, text, _ = run(capsys, "analyze", turbine, "--wind", 8, "--tsr", 7, "--pitch", 0,
                        "--json")
    assert p[0]["power_W"] == pytest.approx(json.loads(text)["power_W"], rel=1e-8)


@pytest.mark.parametrize("content, message", [
    ("wind,pitch\n8,0\n", "neither rotor speed and tip-speed ratio"),
    ("wind,rpm,tsr,pitch\n8,10,7,0\n", "both rotor speed and tip-speed ratio"),
    ("rpm,pitch\n8,0\n", "no wind column"),
    ("wind_m_s,rpm,pitch_deg\n8,10,0\n8,x,0\n", "line 3, field 'rpm': not a number"),
    ("wind_m_s,rpm,pitch_deg\n0,10,0\n", "line 2, field 'wind_m_s': must be > 0"),
    ("wind_m_s,rpm,pitch_deg\n", "no rows"),
])
def test_bad_tables_are_one_line_errors(turbine, tmp_path, capsys, content, message):
    table = tmp_path / "ops.csv"
    table.write_text(content)
    code, out, err = run(capsys, "analyze", turbine, "--table", table)
    assert_one_line_error(code, out, err)
    assert message in err and "ops.csv" in err


def test_table_excludes_single_point_options(turbine, tmp_path, capsys):
    table = tmp_path / "ops.csv"
    table.write_text("wind,rpm,pitch\n8,10,0\n")
    code, out, err = run(capsys, "analyze", turbine, "--table", table, "--wind", 8)
    assert_one_line_error(code, out, err)
    assert "--wind cannot be combined" in err


@pytest.mark.shared
def test_nrel5mw_schedule_matches_ccblade(tmp_path, capsys):
    sched = shared_path("nrel5mw", "operating_schedule.csv")
    d = sched.parent
    files = ", ".join(f'"{(d / "5MW_AFFiles" / f"{n}.dat").as_posix()}"' for n in (
        "Cylinder1", "Cylinder2", "DU40_A17", "DU35_A17", "DU30_A17", "DU25_A17", "DU21_A17",
        "NACA64_A17"))
    turbine = tmp_path / "nrel5mw.toml"
    turbine.write_text(
        "[rotor]\nblades = 3\nhub_radius = 1.5\ntip_radius = 63.0\nprecone_deg = 2.5\n"
        "tilt_deg = 5.0\nhub_height = 90.0\n[blade]\n"
        f'aerodyn_blade = "{(d / "NRELOffshrBsline5MW_AeroDyn_blade.dat").as_posix()}"\n'
        f"airfoil_files = [{files}]\n")
    table = read_operating_table(sched)
    assert table.columns == {"wind": "U_mps", "rpm": "rotor_speed_rpm", "pitch": "pitch_deg"}
    out = tmp_path / "totals.csv"
    code, _, err = run(capsys, "analyze", turbine, "--table", sched, "--out", out,
                       "--ccblade-compatible")
    assert code == 0, err
    rows = _rows(out)
    ref = _rows(sched)
    assert len(rows) == len(ref) == 23
    for r, q in zip(rows, ref):
        assert float(r["wind_m_s"]) == float(q["U_mps"])
        if float(q["U_mps"]) < 15:  # what CCBlade's test asserts, with its tolerance
            assert abs(float(r["power_W"]) / 1e3 - float(q["ref_P_kW"])) < 200.0


def test_surface_writes_a_rosco_table(turbine, tmp_path, capsys):
    out = tmp_path / "surf"
    rosco = tmp_path / "Cp_Ct_Cq.txt"
    code, text, err = run(capsys, "surface", turbine, "--tsr", "4:8:2", "--pitch", "-1:2:1",
                          "--out", out, "--no-plot", "--quiet", "--rosco", rosco)
    assert code == 0, err
    assert f"wrote {rosco}" in text
    table = read_rosco_table(rosco)
    assert np.array_equal(table.tsr, [4.0, 6.0, 8.0])
    assert np.array_equal(table.pitch_deg, [-1.0, 0.0, 1.0, 2.0])
    with open(out / "cp.csv", newline="") as fh:
        cp = np.array([[float(x) for x in r[1:]] for r in list(csv.reader(fh))[1:]])
    np.testing.assert_allclose(table.cp, cp, atol=5e-7)
    code, o, e = run(capsys, "surface", turbine, "--tsr", "8,4", "--pitch", "0", "--out", out,
                     "--no-plot", "--quiet", "--rosco", rosco)
    assert_one_line_error(code, o, e)
    assert "increasing" in e
