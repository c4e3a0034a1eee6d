"""AeroDyn v13 / v15 polar readers, the v15 writer, the blade-file reader and the dispatcher.

The real files are the public reference data in ``../shared/data`` (tests skip
without it). Row counts and values are checked against a deliberately naive
parse of the same file written here, so a reader bug cannot hide in both.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_path

from rotoropt.errors import InputError
from rotoropt.formats.aerodyn_blade import AeroDynBladeTable, read_aerodyn_blade
from rotoropt.formats.aerodyn_polar import (
    read_aerodyn_polar,
    read_aerodyn_v13,
    read_aerodyn_v15,
    write_aerodyn_v15,
)
from rotoropt.formats.csvpolar import read_csv_polar
from rotoropt.formats.polarfile import read_polar_file
from rotoropt.polars.table import Airfoil, Polar

NREL_POLARS = ("Cylinder1", "Cylinder2", "DU21_A17", "DU25_A17", "DU30_A17", "DU35_A17",
               "DU40_A17", "NACA64_A17")
IEA_POLAR = "IEA-15-240-RWT_AeroDyn15_Polar_{:02d}.dat"


def _naive_v13_rows(path: Path) -> np.ndarray:
    """Rows of a one-table v13 file: the lines after 'Minimum CD value' up to EOT."""
    lines = path.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if "minimum cd value" in ln.lower()) + 1
    rows = []
    for ln in lines[start:]:
        if ln.strip().upper().startswith("EOT"):
            break
        rows.append([float(x) for x in ln.split()])
    return np.array(rows)


def _naive_v15_rows(path: Path) -> np.ndarray:
    """Rows of a one-table v15 file: NumAlf non-comment lines after the NumAlf line."""
    lines = path.read_text().splitlines()
    i = next(i for i, ln in enumerate(lines) if "NumAlf" in ln)
    n = int(lines[i].split()[0])
    body = [ln for ln in lines[i + 1:] if ln.strip() and not ln.lstrip().startswith("!")]
    return np.array([[float(x) for x in ln.split()] for ln in body[:n]])


# --------------------------------------------------------------------------- v13


@pytest.mark.shared
@pytest.mark.parametrize("stem", NREL_POLARS)
def test_v13_nrel5mw_polars_match_the_file(stem: str) -> None:
    path = shared_path("nrel5mw", "5MW_AFFiles", f"{stem}.dat")
    af = read_aerodyn_v13(path)
    assert af.name == stem
    assert af.relative_thickness is None
    assert len(af.polars) == 1
    p = af.polars[0]
    assert p.re == 1e6
    assert p.cm is not None
    ref = _naive_v13_rows(path)
    if stem == "DU25_A17":
        # The file repeats one row; the reader drops the repeat.
        ref = np.unique(ref, axis=0)
    if stem.startswith("Cylinder"):
        # the cylinder tables have 3 rows (-180, 0, 180 deg), read as they are
        assert ref.shape[0] == 3
    assert p.alpha_deg.size == ref.shape[0]
    np.testing.assert_array_equal(p.alpha_deg, ref[:, 0])
    np.testing.assert_array_equal(p.cl, ref[:, 1])
    np.testing.assert_array_equal(p.cd, ref[:, 2])
    np.testing.assert_array_equal(p.cm, ref[:, 3])
    assert p.alpha_deg[0] == -180.0 and p.alpha_deg[-1] == 180.0


@pytest.mark.shared
def test_v13_known_values() -> None:
    du21 = read_aerodyn_v13(shared_path("nrel5mw", "5MW_AFFiles", "DU21_A17.dat")).polars[0]
    # DU21_A17.dat line 95: "10.00    1.358   0.0255  -0.1103"
    i = int(np.flatnonzero(du21.alpha_deg == 10.0)[0])
    assert (du21.cl[i], du21.cd[i], du21.cm[i]) == (1.358, 0.0255, -0.1103)
    assert du21.alpha_deg.size == 140
    assert (du21.cl[0], du21.cd[0], du21.cm[0]) == (0.0, 0.0185, 0.0)


@pytest.mark.shared
def test_v13_du25_duplicate_row_dropped_with_note() -> None:
    path = shared_path("nrel5mw", "5MW_AFFiles", "DU25_A17.dat")
    af = read_aerodyn_v13(path)
    p = af.polars[0]
    assert p.alpha_deg.size == 140  # 141 rows in the file, one repeated
    assert np.count_nonzero(p.alpha_deg == -13.0) == 1
    i = int(np.flatnonzero(p.alpha_deg == -13.0)[0])
    assert (p.cl[i], p.cd[i], p.cm[i]) == (-0.985, 0.0567, -0.0243)
    assert len(af.notes) == 1
    assert "DU25_A17.dat" in af.notes[0] and "-13" in af.notes[0] and "line 57" in af.notes[0]


@pytest.mark.shared
def test_v13_du25_duplicate_row_refused_on_request() -> None:
    path = shared_path("nrel5mw", "5MW_AFFiles", "DU25_A17.dat")
    with pytest.raises(InputError) as err:
        read_aerodyn_v13(path, duplicates="error")
    assert "DU25_A17.dat" in str(err.value) and "line 57" in str(err.value)
    assert err.value.row == 57


V13_TWO_TABLES = """\
Two-table test airfoil
written for rotoropt's tests
third title line
   2        Number of airfoil tables in this file
   0.5     Reynolds numbers in millions
 0.0      Control setting
 10.0      Stall angle (deg)
 -2.0      Zero Cn angle of attack (deg)
 6.28      Cn slope for zero lift (dimensionless)
 1.2      Cn extrapolated to value at positive stall angle of attack
 -0.8      Cn at stall value for negative angle of attack
 0.00     Angle of attack for minimum CD (deg)
 0.0080   Minimum CD value
-180.00    0.000   0.0300   0.0000
 -10.00   -0.800   0.0150  -0.0100
   0.00    0.200   0.0080  -0.0500
  10.00    1.100   0.0200  -0.0600
 180.00    0.000   0.0300   0.0000
EOT
   2.0     Reynolds numbers in millions
 0.0      Control setting
 11.0      Stall angle (deg)
 -2.0      Zero Cn angle of attack (deg)
 6.28      Cn slope for zero lift (dimensionless)
 1.3      Cn extrapolated to value at positive stall angle of attack
 -0.8      Cn at stall value for negative angle of attack
 0.00     Angle of attack for minimum CD (deg)
 0.0070   Minimum CD value
-180.00    0.000   0.0280   0.0000
 -10.00   -0.850   0.0140  -0.0110
   0.00    0.220   0.0070  -0.0510
   5.00    0.750   0.0090  -0.0550
  10.00    1.200   0.0180  -0.0610
 180.00    0.000   0.0280   0.0000
EOT
"""


def test_v13_two_tables(tmp_path: Path) -> None:
    path = tmp_path / "two_tables.dat"
    path.write_text(V13_TWO_TABLES)
    af = read_aerodyn_v13(path)
    assert af.reynolds == (0.5e6, 2.0e6)
    low, high = af.polars
    assert low.alpha_deg.size == 5 and high.alpha_deg.size == 6
    assert high.cl[3] == 0.75 and low.cd[2] == 0.008
    assert "[table 2]" in high.source
    # Autodetection picks v13 for the same content.
    assert read_aerodyn_polar(path).reynolds == af.reynolds
    assert read_polar_file(path).reynolds == af.reynolds


def test_v13_last_table_may_end_without_eot(tmp_path: Path) -> None:
    path = tmp_path / "no_eot.dat"
    path.write_text(V13_TWO_TABLES.rsplit("EOT", 1)[0])
    assert read_aerodyn_v13(path).polars[1].alpha_deg.size == 6


def test_v13_two_title_lines(tmp_path: Path) -> None:
    # The v13 guide's layout: two title lines, not three as in the NREL 5-MW files.
    path = tmp_path / "two_titles.dat"
    path.write_text(V13_TWO_TABLES.replace("third title line\n", ""))
    assert read_aerodyn_v13(path).reynolds == (0.5e6, 2.0e6)


# --------------------------------------------------------------------------- v15


@pytest.mark.shared
@pytest.mark.parametrize("index", range(50))
def test_v15_iea15_polars_match_the_file(index: int) -> None:
    path = shared_path("iea15-openfast", "Airfoils", IEA_POLAR.format(index))
    af = read_aerodyn_v15(path)
    assert af.name == path.stem
    assert af.relative_thickness is None
    assert af.notes == ()
    assert len(af.polars) == 1
    p = af.polars[0]
    assert p.re == 3e6
    ref = _naive_v15_rows(path)
    assert ref.shape == (200, 4)
    np.testing.assert_array_equal(p.alpha_deg, ref[:, 0])
    np.testing.assert_array_equal(p.cl, ref[:, 1])
    np.testing.assert_array_equal(p.cd, ref[:, 2])
    np.testing.assert_array_equal(p.cm, ref[:, 3])
    assert p.is_full_range


@pytest.mark.shared
def test_v15_iea15_spot_values() -> None:
    p = read_aerodyn_v15(shared_path("iea15-openfast", "Airfoils", IEA_POLAR.format(10))).polars[0]
    # Polar_10 (with UA data): first two rows and the last one, from the file.
    assert (p.alpha_deg[0], p.cl[0], p.cd[0], p.cm[0]) == (-180.0, 0.0, 4.85365970495091e-02, 0.0)
    assert p.cl[1] == 1.05009764827302e-01 and p.cm[1] == 1.15784920512390e-01
    assert p.alpha_deg[-1] == 180.0 and p.cd[-1] == 4.85365970495091e-02
    # Polar_00 has no UA data (InclUAdata False): the reader must not skip anything.
    p0 = read_aerodyn_v15(shared_path("iea15-openfast", "Airfoils", IEA_POLAR.format(0))).polars[0]
    assert (p0.cl[0], p0.cd[0], p0.cm[0]) == (1e-4, 0.35, -1e-4)


@pytest.mark.shared
def test_v15_s809() -> None:
    path = shared_path("phase6", "S809.dat")
    af = read_aerodyn_v15(path)
    p = af.polars[0]
    assert af.name == "S809"
    assert p.re == 750000.0
    assert p.alpha_deg.size == 63
    assert (p.alpha_deg[0], p.cl[0], p.cd[0], p.cm[0]) == (-180.0, 0.0, 0.1748, 0.0)
    assert (p.alpha_deg[1], p.cl[1], p.cd[1], p.cm[1]) == (-170.0, 0.23, 0.2116, 0.4)
    assert (p.alpha_deg[-2], p.cl[-2], p.cd[-2], p.cm[-2]) == (170.0, -0.23, 0.2116, -0.5)
    np.testing.assert_array_equal(p.cd, _naive_v15_rows(path)[:, 2])


V15_INLINE = """\
! ------------ AirfoilInfo v1.01.x Input File ----------------------------------
! two tables, inline coordinates, UA data with Default values, lower-case keywords
! ------------------------------------------------------------------------------
1             interpord   ! linear
0.18          RelThickness ! t/c
1             NonDimArea
3             NumCoords   ! reference point + 2 shape points
! x-y coordinate of airfoil reference
0.25  0.0
! coordinates of the shape
1.0   0.0
0.5   0.05
"bl file.txt" BL_file
2             numtabs
! table 1
0.5           Re
0             UserProp
TRUE          InclUAdata
-2.0          alpha0
Default       T_f0
"DEFAULT"     UACutout
4             NumAlf
!  Alpha  Cl  Cd  Cm
-10.0  -0.8  0.015  -0.01  0.5
  0.0   0.2  0.008  -0.05  0.5
 10.0   1.1  0.020  -0.06  0.5
 20.0   0.9  0.100  -0.10  0.5
! table 2
1.5           Re
0             Ctrl
False         InclUAdata
4             NumAlf
Alpha  Cl  Cd
-10.0  -0.85  0.014
  0.0   0.22  0.007
 10.0   1.20  0.018
 20.0   0.95  0.090
"""


def test_v15_inline_coordinates_ua_and_two_tables(tmp_path: Path) -> None:
    path = tmp_path / "inline.dat"
    path.write_text(V15_INLINE)
    af = read_aerodyn_v15(path)
    assert af.relative_thickness == 0.18
    assert af.reynolds == (0.5e6, 1.5e6)
    t1, t2 = af.polars
    np.testing.assert_array_equal(t1.cl, [-0.8, 0.2, 1.1, 0.9])  # 5th column ignored
    assert t1.cm is not None and t2.cm is None  # 3-column table gives cm None
    np.testing.assert_array_equal(t2.cd, [0.014, 0.007, 0.018, 0.090])
    assert read_aerodyn_polar(path).reynolds == af.reynolds


def test_v15_crlf_and_tabs(tmp_path: Path) -> None:
    path = tmp_path / "crlf.dat"
    path.write_bytes(V15_INLINE.replace("  ", "\t").replace("\n", "\r\n").encode())
    assert read_aerodyn_v15(path).reynolds == (0.5e6, 1.5e6)


# --------------------------------------------------------------------------- writer


def _random_polar(rng: np.random.Generator, n: int, re: float, with_cm: bool) -> Polar:
    alpha = np.sort(rng.uniform(-180.0, 180.0, n))
    cm = rng.normal(size=n) if with_cm else None
    return Polar(alpha, rng.normal(size=n), rng.uniform(0.0, 2.0, n), cm, re=re)


def _assert_same(a: Airfoil, b: Airfoil) -> None:
    assert len(a.polars) == len(b.polars)
    for p, q in zip(a.polars, b.polars):
        assert p.re == q.re
        for col in ("alpha_deg", "cl", "cd"):
            assert np.array_equal(getattr(p, col), getattr(q, col)), col
        if p.cm is None:
            assert q.cm is None
        else:
            assert np.array_equal(p.cm, q.cm)


def test_write_read_round_trip_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    af = Airfoil("rt", (_random_polar(rng, 57, 1234567.0, True),))
    path = write_aerodyn_v15(af, tmp_path / "rt.dat", comment="round trip\nsecond line")
    back = read_aerodyn_v15(path)
    _assert_same(af, back)
    assert back.name == "rt"
    assert read_polar_file(path).polars[0].re == 1234567.0


def test_write_read_round_trip_two_tables_and_no_cm(tmp_path: Path) -> None:
    rng = np.random.default_rng(11)
    # float("6.10569418") * 1e6 != 6105694.18: the reader must scale Re exactly.
    af = Airfoil("two", (_random_polar(rng, 40, 6105694.18, False),
                         _random_polar(rng, 33, 7.77777e6, True)))
    path = write_aerodyn_v15(af, tmp_path / "two.dat")
    back = read_aerodyn_v15(path)
    _assert_same(af, back)
    assert back.polars[0].cm is None
    # 3-column table in the file.
    text = path.read_text().splitlines()
    first = text.index(next(ln for ln in text if "NumAlf" in ln)) + 3
    assert len(text[first].split()) == 3


@pytest.mark.shared
def test_write_read_round_trip_real_polar(tmp_path: Path) -> None:
    af = read_aerodyn_v13(shared_path("nrel5mw", "5MW_AFFiles", "DU40_A17.dat"))
    _assert_same(af, read_aerodyn_v15(write_aerodyn_v15(af, tmp_path / "du40.dat")))


def test_write_refuses_table_without_re(tmp_path: Path) -> None:
    af = Airfoil("nore", (Polar([-10.0, 0.0, 10.0, 20.0], [0, 0.2, 1.0, 0.8],
                                [0.01, 0.01, 0.02, 0.1]),))
    with pytest.raises(InputError, match="Reynolds"):
        write_aerodyn_v15(af, tmp_path / "nore.dat")


# --------------------------------------------------------------------------- blade files


@pytest.mark.shared
def test_blade_iea15() -> None:
    path = shared_path("iea15-openfast", "IEA-15-240-RWT_AeroDyn15_blade.dat")
    b = read_aerodyn_blade(path)
    assert isinstance(b, AeroDynBladeTable)
    assert b.n_nodes == 50
    assert b.span[0] == 0.0
    assert b.span[-1] == 1.169999315223028e02  # ~117 m from the root (hub radius 3.97 m)
    np.testing.assert_array_equal(b.af_id, np.arange(1, 51))
    assert b.af_id.dtype.kind == "i"
    assert b.chord[0] == 5.2 and b.twist_deg[0] == 1.559455301971172e01
    assert b.curve_ac[-1] == -3.998718787548573e00
    assert b.sweep_ac[-1] == -5.907701779748526e-02
    assert b.curve_angle_deg[0] == 9.291281525327398e-01
    assert b.notes == ()


@pytest.mark.shared
def test_blade_nrel5mw_against_node_table() -> None:
    b = read_aerodyn_blade(shared_path("nrel5mw", "NRELOffshrBsline5MW_AeroDyn_blade.dat"))
    assert b.n_nodes == 19
    # NumBlNds = 19 ends at 61.4999 m; a 20th row (61.5 m) after a comment is ignored
    # as AeroDyn ignores it, with a note.
    assert b.span[-1] == pytest.approx(61.5, abs=2e-4)
    assert b.span[-1] == 61.4999
    assert any("ignored" in n for n in b.notes)
    with shared_path("nrel5mw", "blade_ad15_nodes.csv").open() as f:
        ref = list(csv.DictReader(f))
    np.testing.assert_array_equal(b.span, [float(r["blade_span"]) for r in ref])
    np.testing.assert_array_equal(b.chord, [float(r["chord"]) for r in ref])
    np.testing.assert_array_equal(b.twist_deg, [float(r["twist_deg"]) for r in ref])
    order = ["Cylinder1", "Cylinder2", "DU40_A17", "DU35_A17", "DU30_A17", "DU25_A17",
             "DU21_A17", "NACA64_A17"]
    expected = [order.index(Path(r["airfoil_file"]).stem) + 1 for r in ref]
    np.testing.assert_array_equal(b.af_id, expected)
    assert not b.span.flags.writeable


# --------------------------------------------------------------------------- dispatcher


def test_read_polar_file_dispatch(tmp_path: Path) -> None:
    rows = "alpha_deg,cl,cd\n-10,-0.8,0.015\n0,0.2,0.008\n10,1.1,0.02\n20,0.9,0.1\n"
    (tmp_path / "a.csv").write_text(rows)
    (tmp_path / "a.txt").write_text("# CSV content under another extension\n" + rows)
    (tmp_path / "v15.dat").write_text(V15_INLINE)
    (tmp_path / "v13.dat").write_text(V13_TWO_TABLES)
    csv_af = read_polar_file(tmp_path / "a.csv", re=2e6)
    assert csv_af.reynolds == (2e6,) and csv_af.polars[0].cm is None
    assert read_polar_file(tmp_path / "a.txt").name == "a"
    np.testing.assert_array_equal(read_csv_polar(tmp_path / "a.csv").polars[0].cl,
                                  csv_af.polars[0].cl)
    assert read_polar_file(tmp_path / "v15.dat").reynolds == (0.5e6, 1.5e6)
    assert read_polar_file(tmp_path / "v13.dat", name="x").name == "x"


def test_read_polar_file_unknown_format(tmp_path: Path) -> None:
    path = tmp_path / "mystery.pol"
    path.write_text("XFOIL polar output\n  alpha    CL  CD\n  1.0 0.1 0.01\n")
    with pytest.raises(InputError, match="unknown polar format") as err:
        read_polar_file(path)
    assert "mystery.pol" in str(err.value)
    with pytest.raises(InputError, match="not an AeroDyn polar"):
        read_aerodyn_polar(path)


def test_read_polar_file_refuses_re_for_aerodyn(tmp_path: Path) -> None:
    path = tmp_path / "v15.dat"
    path.write_text(V15_INLINE)
    with pytest.raises(InputError, match="own Reynolds"):
        read_polar_file(path, re=1e6)
