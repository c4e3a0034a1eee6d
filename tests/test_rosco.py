"""ROSCO Cp/Ct/Cq performance tables: the exact layout, byte-identical round trips, clear errors."""

from __future__ import annotations

import datetime
import re

import numpy as np
import pytest

from rotoropt.analysis.operating import Surface
from rotoropt.errors import InputError
from rotoropt.formats.rosco import (
    RoscoTable,
    read_rosco_table,
    surface_to_rosco,
    write_rosco_table,
)

DATE = datetime.date(2019, 10, 30)
PITCH = np.array([-1.0, 0.0, 2.5])
TSR = np.array([3.0, 7.5])
CP = np.array([[0.089542, 0.094392, 0.099145], [0.441508, 0.447502, 0.413253]])
CT = np.array([[0.230643, 0.231358, 0.231931], [0.796203, 0.796020, 0.695605]])
CQ = np.array([[0.029847, 0.031464, 0.033048], [0.058868, 0.059667, 0.0551004]])

# The layout of ROSCO toolbox's write_rotor_performance, line by line ('   ' after every
# matrix value and pitch angle, '    ' after every TSR and the wind speed).
EXPECTED = [
    "# ----- Rotor performance tables for the Test_3MW wind turbine ----- ",
    "# ------------ Written on Oct-30-19 using rotoropt ------------ ",
    "",
    "# Pitch angle vector, 3 entries - x axis (matrix columns) (deg)",
    "-1.0   0.0   2.5   ",
    "# TSR vector, 2 entries - y axis (matrix rows) (-)",
    "3.0    7.5    ",
    "# Wind speed vector - z axis (m/s)",
    "11.4    ",
    "",
    "# Power coefficient",
    "",
    "0.089542   0.094392   0.099145   ",
    "0.441508   0.447502   0.413253   ",
    "",
    "",
    "#  Thrust coefficient",
    "",
    "0.230643   0.231358   0.231931   ",
    "0.796203   0.796020   0.695605   ",
    "",
    "",
    "# Torque coefficient",
    "",
    "0.029847   0.031464   0.033048   ",
    "0.058868   0.059667   0.055100   ",
    "",
]


def write_small(path, **kw):
    kw.setdefault("title", "Test_3MW")
    kw.setdefault("date", DATE)
    return write_rosco_table(path, PITCH, TSR, 11.4, CP, CT, CQ, **kw)


def test_layout_matches_rosco_line_by_line(tmp_path):
    path = tmp_path / "Cp_Ct_Cq.txt"
    write_small(path)
    text = path.read_bytes().decode("ascii")
    assert text.endswith("   \n\n")  # the last row, then ROSCO's closing blank line
    lines = text.split("\n")
    assert lines[-1] == ""  # after the final newline
    assert lines[:-1] == EXPECTED
    assert "\r" not in text


def test_line_positions_are_those_rosco_controller_reads(tmp_path):
    # ReadCpFile: skip 4, pitch, skip 1, TSR, skip 5, M rows of Cp, skip 4, Ct, skip 4, Cq
    path = tmp_path / "t.txt"
    write_small(path)
    lines = path.read_text().split("\n")
    m = TSR.size
    assert lines[4].split() == ["-1.0", "0.0", "2.5"]
    assert lines[6].split() == ["3.0", "7.5"]
    cp_at, ct_at = 7 + 5, 7 + 5 + m + 4
    cq_at = ct_at + m + 4
    assert [float(x) for x in lines[cp_at].split()] == list(CP[0])
    assert [float(x) for x in lines[ct_at].split()] == list(CT[0])
    assert [float(x) for x in lines[cq_at + m - 1].split()] == [0.058868, 0.059667, 0.055100]


def test_vectors_keep_four_significant_digits_like_rosco(tmp_path):
    path = tmp_path / "t.txt"
    pitch = [-12.3456, 0.123456, 12.345678, 90.0]
    tsr = [2.0, 10.25, 12.3456]
    m = np.zeros((3, 4))
    table = write_rosco_table(path, pitch, tsr, 10.59, m, m, m, date=DATE)
    lines = path.read_text().split("\n")
    assert lines[4] == "-12.35   0.1235   12.35   90.0   "
    assert lines[6] == "2.0    10.25    12.35    "
    assert lines[8] == "10.59    "
    np.testing.assert_array_equal(table.pitch_deg, [-12.35, 0.1235, 12.35, 90.0])
    np.testing.assert_array_equal(table.tsr, [2.0, 10.25, 12.35])


def test_round_trip_is_byte_identical(tmp_path):
    rng = np.random.default_rng(7)
    pitch = np.sort(rng.uniform(-5, 30, 9))
    tsr = np.sort(rng.uniform(1, 15, 6))
    cp, ct, cq = (rng.uniform(-0.5, 1.5, (6, 9)) for _ in range(3))
    cp[0, 0] = -1e-9  # written as -0.000000, which must survive
    first = tmp_path / "first.txt"
    second = tmp_path / "second.txt"
    written = write_rosco_table(first, pitch, tsr, 9.87654, cp, ct, cq, title="R", date=DATE)
    table = read_rosco_table(first)
    table.write(second)
    assert second.read_bytes() == first.read_bytes()
    # ...and a third generation from the second file too
    read_rosco_table(second).write(tmp_path / "third.txt")
    assert (tmp_path / "third.txt").read_bytes() == first.read_bytes()
    # values equal to the written precision
    for got, want in ((table.cp, cp), (table.ct, ct), (table.cq, cq)):
        assert np.max(np.abs(got - want)) <= 5e-7 + 1e-15
        np.testing.assert_array_equal(got, np.array([[float(f"{x:.6f}") for x in r] for r in want]))
    np.testing.assert_array_equal(table.pitch_deg, [float(f"{x:0.4}") for x in pitch])
    np.testing.assert_allclose(table.pitch_deg, pitch, rtol=5e-4)
    np.testing.assert_array_equal(table.tsr, [float(f"{x:0.4}") for x in tsr])
    assert table.wind == 9.877
    # the writer returns exactly what the reader gives
    for name in ("pitch_deg", "tsr", "cp", "ct", "cq"):
        np.testing.assert_array_equal(getattr(written, name), getattr(table, name))
    assert written.wind == table.wind and written.header == table.header


def test_read_gives_the_table_and_its_header(tmp_path):
    path = tmp_path / "t.txt"
    write_small(path)
    t = read_rosco_table(path)
    assert isinstance(t, RoscoTable)
    np.testing.assert_array_equal(t.pitch_deg, PITCH)
    np.testing.assert_array_equal(t.tsr, TSR)
    assert t.wind == 11.4
    np.testing.assert_array_equal(t.cp, CP)
    np.testing.assert_array_equal(t.ct, CT)
    np.testing.assert_array_equal(t.cq[1], [0.058868, 0.059667, 0.055100])
    assert t.cp.shape == (2, 3)
    assert t.header == (EXPECTED[0], EXPECTED[1])
    assert t.source == str(path)
    with pytest.raises(ValueError):
        t.cp[0, 0] = 1.0  # read-only arrays


def test_default_date_is_today_in_rosco_form(tmp_path):
    path = tmp_path / "t.txt"
    write_rosco_table(path, PITCH, TSR, 11.4, CP, CT, CQ)
    line2 = path.read_text().split("\n")[1]
    assert re.fullmatch(r"# -{12} Written on [A-Z][a-z]{2}-\d\d-\d\d using rotoropt -{12} ", line2)
    assert datetime.date.today().strftime("-%d-%y") in line2
    assert path.read_text().split("\n")[0] == (
        "# ----- Rotor performance tables for the rotoropt wind turbine ----- ")


def test_reads_a_file_in_rosco_toolbox_wording(tmp_path):
    # As the ROSCO toolbox writes it (its own second header line), CRLF ends of line, and
    # the older vector titles without the entry count.
    lines = list(EXPECTED)
    lines[1] = "# ------------ Written on Oct-30-19 using the ROSCO toolbox ------------ "
    lines[3] = "# Pitch angle vector - x axis (matrix columns) (deg)"
    lines[5] = "# TSR vector - y axis (matrix rows) (-)"
    path = tmp_path / "rosco.txt"
    path.write_bytes("\r\n".join(lines).encode() + b"\r\n")
    t = read_rosco_table(path)
    np.testing.assert_array_equal(t.cp, CP)
    assert t.header[1] == lines[1]
    # written back with the current titles, the header kept verbatim
    t.write(tmp_path / "again.txt")
    again = (tmp_path / "again.txt").read_text().split("\n")
    assert again[1] == lines[1]
    assert again[3] == EXPECTED[3]


def test_final_blank_line_may_be_missing(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("\n".join(EXPECTED[:-1]) + "\n")
    np.testing.assert_array_equal(read_rosco_table(path).cq[0], CQ[0])
    path.write_text("\n".join(EXPECTED[:-1]))  # no newline at all at the end
    np.testing.assert_array_equal(read_rosco_table(path).cq[0], CQ[0])


def test_surface_to_rosco(tmp_path):
    from rotors import synthetic_rotor

    from rotoropt.analysis.operating import BEMTModel, surface

    s = surface(BEMTModel(synthetic_rotor()), [4.0, 6.0, 8.0], [-1.0, 0.0, 2.0], 8.0)
    path = tmp_path / "Cp_Ct_Cq.txt"
    written = surface_to_rosco(s, path, title="synthetic", date=DATE)
    t = read_rosco_table(path)
    np.testing.assert_array_equal(t.tsr, s.tsr)
    np.testing.assert_array_equal(t.pitch_deg, s.pitch_deg)
    assert t.wind == 8.0
    for got, want in ((t.cp, s.cp), (t.ct, s.ct), (t.cq, s.cq)):
        np.testing.assert_allclose(got, want, rtol=0, atol=5e-7)
    np.testing.assert_array_equal(written.cp, t.cp)
    assert "synthetic wind turbine" in t.header[0]


def test_surface_with_unconverged_points_warns(tmp_path):
    conv = np.ones((2, 3), bool)
    conv[1, 2] = False
    s = Surface(tsr=TSR, pitch_deg=PITCH, wind=11.4, cp=CP, ct=CT, cq=CQ, converged=conv,
                windmill=conv, solve_time=0.0)
    with pytest.warns(UserWarning, match="1 of 6 surface points did not converge"):
        surface_to_rosco(s, tmp_path / "t.txt", date=DATE)
    assert (tmp_path / "t.txt").read_text().split("\n")[:-1][2:] == EXPECTED[2:]


# --------------------------------------------------------------------------- writer errors


@pytest.mark.parametrize("kw, match", [
    (dict(cp=np.zeros((3, 2))), "shape"),
    (dict(ct=np.where(CT > 0.7, np.nan, CT)), "finite: row 2"),
    (dict(pitch_deg=[0.0, -1.0, 2.5]), "strictly increasing"),
    (dict(pitch_deg=[0.0, 0.12341, 0.12344]), "4 significant digits"),
    (dict(tsr=[3.0, np.inf]), "finite"),
    (dict(wind=0.0), "wind speed"),
    (dict(title="Power test"), "Power"),
    (dict(title="two\nlines"), "single line"),
])
def test_writer_refuses_bad_tables(tmp_path, kw, match):
    args = dict(pitch_deg=PITCH, tsr=TSR, wind=11.4, cp=CP, ct=CT, cq=CQ)
    title = kw.pop("title", "T")
    args.update(kw)
    path = tmp_path / "t.txt"
    with pytest.raises(InputError, match=match):
        write_rosco_table(path, args["pitch_deg"], args["tsr"], args["wind"], args["cp"],
                          args["ct"], args["cq"], title=title, date=DATE)
    assert not path.exists()


# --------------------------------------------------------------------------- reader errors


def write_lines(tmp_path, lines, name="bad.txt"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def read_error(path) -> InputError:
    with pytest.raises(InputError) as exc:
        read_rosco_table(path)
    assert str(path) in str(exc.value)
    return exc.value


def edited(index, new):
    lines = list(EXPECTED)
    lines[index] = new
    return lines


def test_reader_error_missing_header(tmp_path):
    err = read_error(write_lines(tmp_path, EXPECTED[3:]))
    assert err.row == 1
    assert "header line 1" in err.message
    assert err.value == EXPECTED[3]
    err = read_error(write_lines(tmp_path, EXPECTED[:1] + EXPECTED[2:]))
    assert err.row == 2 and "header line 2" in err.message


def test_reader_error_missing_section_title(tmp_path):
    err = read_error(write_lines(tmp_path, edited(16, "# Some coefficient")))
    assert err.row == 17
    assert "thrust coefficient" in err.message
    err = read_error(write_lines(tmp_path, edited(3, "-1.0   0.0   2.5   ")))
    assert err.row == 4 and "pitch angle vector title" in err.message


def test_reader_error_announced_count_differs(tmp_path):
    path = write_lines(tmp_path, edited(3, EXPECTED[3].replace("3 entries", "4 entries")))
    err = read_error(path)
    assert err.row == 5
    assert "announces 4 entries" in err.message and "has 3" in err.message


def test_reader_error_row_with_too_few_values(tmp_path):
    err = read_error(write_lines(tmp_path, edited(19, "0.796203   0.796020   ")))
    assert err.row == 20
    assert "row 2 of the thrust coefficient table has 2 values, expected 3" in err.message
    assert err.field == "ct"


def test_reader_error_more_rows_than_tsr_entries(tmp_path):
    lines = EXPECTED[:14] + ["0.5   0.5   0.5   "] + EXPECTED[14:]
    err = read_error(write_lines(tmp_path, lines))
    assert err.row == 15
    assert "more rows than the TSR vector has entries" in err.message


def test_reader_error_fewer_rows_than_tsr_entries(tmp_path):
    lines = EXPECTED[:13] + EXPECTED[14:]  # second power row missing
    err = read_error(write_lines(tmp_path, lines))
    assert err.row == 14
    assert "row 2 of 2" in err.message and "power coefficient" in err.message


def test_reader_error_not_a_number(tmp_path):
    err = read_error(write_lines(tmp_path, edited(12, "0.089542   abc   0.099145   ")))
    assert err.row == 13
    assert err.value == "abc"
    assert "not a number" in str(err)
    assert f"{tmp_path / 'bad.txt'}, line 13" in str(err)


def test_reader_error_nan_value(tmp_path):
    err = read_error(write_lines(tmp_path, edited(24, "0.029847   nan   0.033048   ")))
    assert err.row == 25 and "finite" in err.message


def test_reader_error_vector_not_increasing(tmp_path):
    err = read_error(write_lines(tmp_path, edited(6, "7.5    3.0    ")))
    assert err.row == 7 and "strictly increasing" in err.message and err.field == "tsr"


def test_reader_error_two_wind_speeds(tmp_path):
    err = read_error(write_lines(tmp_path, edited(8, "11.4    12.0    ")))
    assert err.row == 9 and "one wind speed" in err.message


def test_reader_error_truncated_file(tmp_path):
    err = read_error(write_lines(tmp_path, EXPECTED[:20]))
    assert "file ends after line 20" in err.message
    assert "blank line" in err.message


def test_reader_error_content_after_the_tables(tmp_path):
    err = read_error(write_lines(tmp_path, EXPECTED + ["", "0.1 0.2 0.3"]))
    assert err.row == 29 and "after the torque coefficient table" in err.message


def test_reader_error_missing_or_empty_file(tmp_path):
    err = read_error(tmp_path / "none.txt")
    assert "not found" in err.message
    (tmp_path / "empty.txt").write_text("")
    assert "empty" in read_error(tmp_path / "empty.txt").message
