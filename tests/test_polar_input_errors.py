"""Bad polar and blade files: every problem is one InputError naming file, line and field.

Each case writes a small broken file to ``tmp_path`` and checks that the
message names the file and the line / field / value concerned, so a user can
go straight to the mistake. The last tests cut and corrupt valid files line by
line to make sure nothing but an InputError ever escapes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from rotoropt.errors import InputError
from rotoropt.formats.aerodyn_blade import read_aerodyn_blade
from rotoropt.formats.aerodyn_polar import (
    read_aerodyn_polar,
    read_aerodyn_v13,
    read_aerodyn_v15,
)
from rotoropt.formats.csvpolar import read_csv_polar
from rotoropt.formats.polarfile import read_polar_file

ROWS = [
    "-20.0  -0.90  0.0800  -0.020",
    "-10.0  -0.80  0.0150  -0.010",
    "  0.0   0.20  0.0080  -0.050",
    " 10.0   1.10  0.0200  -0.060",
    " 20.0   0.90  0.1000  -0.100",
]


def v15(rows: list[str] = ROWS, *, numalf: int | None = None, numtabs: str | None = "1",
        extra_header: str = "") -> str:
    """A valid one-table v15 file; rows start on line 13."""
    n = len(rows) if numalf is None else numalf
    head = [
        "! ------------ AirfoilInfo v1.01.x Input File ------------",
        "! test file",
        '"DEFAULT"   InterpOrd   ! interpolation',
        "1           NonDimArea  ! area",
        "0           NumCoords   ! none",
        '"unused"    BL_file     ! unused',
    ]
    if numtabs is not None:
        head.append(f"{numtabs}           NumTabs     ! tables")
    head += [
        "3.0         Re          ! millions",
        "0           UserProp    ! user property",
        "False       InclUAdata  ! no UA" + extra_header,
        f"{n}           NumAlf      ! rows",
        "!  Alpha  Cl  Cd  Cm",
    ]
    assert numtabs is None or len(head) == 12
    return "\n".join(head + rows) + "\n"


FIRST_ROW_LINE = 13


def csv_text(rows: list[str] | None = None, header: str = "alpha_deg, cl, cd, cm") -> str:
    """A CSV polar (comment line, header on line 2, rows from line 3)."""
    body = [",".join(r.split()) for r in ROWS] if rows is None else rows
    return "# comment line\n" + header + "\n" + "\n".join(body) + "\n"


NODES = [
    "0.0   0.0  0.0  0.0  13.3  3.50  1  0.0",
    "10.0  0.0  0.0  0.0  10.0  4.00  2  0.0",
    "30.0  0.0  0.0  0.0   5.0  3.00  3  0.0",
    "61.5  0.0  0.0  0.0   0.1  1.40  3  0.0",
]


def blade(nodes: list[str] = NODES, *, numblnds: int | None = None,
          names: str = "BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID BlCb") -> str:
    """A valid AeroDyn blade file; node rows start on line 7."""
    n = len(nodes) if numblnds is None else numblnds
    head = [
        "------- AERODYN v15.00.* BLADE DEFINITION INPUT FILE -------",
        "test blade",
        "======  Blade Properties ======",
        f"{n}   NumBlNds  - Number of blade nodes used in the analysis (-)",
        names,
        "(m)  (m)  (m)  (deg)  (deg)  (m)  (-)  (-)",
    ]
    return "\n".join(head + nodes) + "\n"


def replace_row(i: int, new: str) -> list[str]:
    rows = list(ROWS)
    rows[i] = new
    return rows


def check(fn: Callable, path: Path, *needles: str, row: int | None = None,
          field: str | None = None) -> InputError:
    """Call fn(path), expect an InputError naming the file and every needle."""
    with pytest.raises(InputError) as err:
        fn(path)
    msg = str(err.value)
    assert path.name in msg, msg
    for needle in needles:
        assert needle in msg, f"{needle!r} not in {msg!r}"
    if row is not None:
        assert err.value.row == row, msg
        assert f"line {row}" in msg, msg
    if field is not None:
        assert err.value.field == field, msg
    return err.value


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# --------------------------------------------------------------------------- whole-file problems


def test_baseline_fixtures_are_valid(tmp_path: Path) -> None:
    # The broken files below are one change away from these, which must read.
    assert read_aerodyn_v15(write(tmp_path, "ok.dat", v15())).polars[0].alpha_deg.size == 5
    assert read_csv_polar(write(tmp_path, "ok.csv", csv_text())).polars[0].cm is not None
    assert read_aerodyn_blade(write(tmp_path, "okb.dat", blade())).n_nodes == 4


@pytest.mark.parametrize("reader", [read_aerodyn_v15, read_aerodyn_v13, read_aerodyn_polar,
                                    read_csv_polar, read_aerodyn_blade, read_polar_file])
def test_missing_file(tmp_path: Path, reader: Callable) -> None:
    check(reader, tmp_path / "nowhere.dat", "file not found")


@pytest.mark.parametrize("content", ["", "  \n\n \t\n"])
def test_empty_file(tmp_path: Path, content: str) -> None:
    path = write(tmp_path, "empty.dat", content)
    check(read_aerodyn_v15, path, "empty")
    check(read_aerodyn_blade, path, "empty")
    check(read_csv_polar, path, "empty")


def test_binary_file_with_nul_bytes(tmp_path: Path) -> None:
    path = write(tmp_path, "binary.dat", v15().encode()[:40] + b"\x00\x01\x02\xff" * 10)
    check(read_aerodyn_v15, path, "binary", row=1)
    check(read_polar_file, path, "binary")


def test_binary_file_undecodable(tmp_path: Path) -> None:
    path = write(tmp_path, "image.dat", b"\x89PNG\r\n\x1a\n\xff\xd8\xff\xe0" * 20)
    check(read_aerodyn_v13, path, "binary")
    check(read_aerodyn_blade, path, "binary")


def test_latin1_text_is_accepted_with_a_note(tmp_path: Path) -> None:
    path = write(tmp_path, "latin.dat", v15().replace("! test file", "! 10\xb0 stall")
                 .encode("latin-1"))
    af = read_aerodyn_v15(path)
    assert any("Latin-1" in n for n in af.notes)


def test_directory_instead_of_file(tmp_path: Path) -> None:
    d = tmp_path / "adir.dat"
    d.mkdir()
    check(read_aerodyn_v15, d, "directory")


# --------------------------------------------------------------------------- v15 keywords


def test_v15_missing_numtabs(tmp_path: Path) -> None:
    path = write(tmp_path, "no_numtabs.dat", v15(numtabs=None))
    check(read_aerodyn_v15, path, "NumTabs", row=7, field="NumTabs")


def test_v15_missing_numalf(tmp_path: Path) -> None:
    text = "\n".join(ln for ln in v15().splitlines() if "NumAlf" not in ln) + "\n"
    path = write(tmp_path, "no_numalf.dat", text)
    check(read_aerodyn_v15, path, "missing keyword NumAlf", row=FIRST_ROW_LINE - 1,
          field="NumAlf")


def test_v15_numalf_not_a_whole_number(tmp_path: Path) -> None:
    path = write(tmp_path, "numalf_float.dat", v15().replace("5           NumAlf", "5.5  NumAlf"))
    check(read_aerodyn_v15, path, "whole number", "'5.5'", row=11, field="NumAlf")


def test_v15_numtabs_zero(tmp_path: Path) -> None:
    path = write(tmp_path, "numtabs0.dat", v15(numtabs="0"))
    check(read_aerodyn_v15, path, ">= 1", row=7, field="NumTabs")


def test_v15_bad_reynolds(tmp_path: Path) -> None:
    path = write(tmp_path, "bad_re.dat", v15().replace("3.0         Re", "-3.0  Re"))
    check(read_aerodyn_v15, path, "positive", "'-3.0'", row=8, field="Re")
    path = write(tmp_path, "text_re.dat", v15().replace("3.0         Re", "three  Re"))
    check(read_aerodyn_v15, path, "not a number", "'three'", row=8, field="Re")


def test_v15_bad_incluadata(tmp_path: Path) -> None:
    path = write(tmp_path, "bad_ua.dat", v15().replace("False       InclUAdata", "Maybe  InclUAdata"))
    check(read_aerodyn_v15, path, "True or False", "'Maybe'", row=10, field="InclUAdata")


def test_v15_numcoords_rows_missing(tmp_path: Path) -> None:
    text = v15().replace("0           NumCoords", "4   NumCoords\n0.25 0.0\n1.0 0.0")
    path = write(tmp_path, "coords.dat", text)
    check(read_aerodyn_v15, path, "NumCoords = 4", "only 2 coordinate rows", field="NumCoords")


# --------------------------------------------------------------------------- v15 rows


def test_v15_non_numeric_value(tmp_path: Path) -> None:
    path = write(tmp_path, "text_value.dat", v15(replace_row(2, "0.0  0.2O  0.0080  -0.050")))
    check(read_aerodyn_v15, path, "not a number", "'0.2O'", row=FIRST_ROW_LINE + 2, field="cl")


def test_v15_too_few_rows_at_end_of_file(tmp_path: Path) -> None:
    path = write(tmp_path, "short.dat", v15(numalf=8))
    check(read_aerodyn_v15, path, "too few rows", "NumAlf = 8", "after 5", row=11,
          field="NumAlf")


def test_v15_too_few_rows_before_next_table(tmp_path: Path) -> None:
    table2 = ["1.0  Re", "0  UserProp", "False  InclUAdata", "5  NumAlf"] + ROWS
    path = write(tmp_path, "short2.dat", v15(numalf=7, numtabs="2") + "\n".join(table2) + "\n")
    check(read_aerodyn_v15, path, "too few rows", "line 18 starts new keywords", row=11)


def test_v15_more_rows_than_numalf_between_tables(tmp_path: Path) -> None:
    table2 = ["1.0  Re", "0  UserProp", "False  InclUAdata", "5  NumAlf"] + ROWS
    path = write(tmp_path, "long.dat", v15(numalf=4, numtabs="2") + "\n".join(table2) + "\n")
    check(read_aerodyn_v15, path, "more data rows than NumAlf in table 1",
          row=FIRST_ROW_LINE + 4, field="NumAlf")


def test_v15_nan_value(tmp_path: Path) -> None:
    path = write(tmp_path, "nan.dat", v15(replace_row(3, "10.0  1.10  NaN  -0.060")))
    check(read_aerodyn_v15, path, "not a finite number", row=FIRST_ROW_LINE + 3, field="cd")


def test_v15_alpha_decreasing(tmp_path: Path) -> None:
    path = write(tmp_path, "decreasing.dat", v15(replace_row(3, "-5.0  1.10  0.0200  -0.060")))
    check(read_aerodyn_v15, path, "not increasing", row=FIRST_ROW_LINE + 3, field="alpha")


def test_v15_duplicated_alpha_with_different_values(tmp_path: Path) -> None:
    # Even with duplicates="drop": only exact repeats may be dropped.
    path = write(tmp_path, "dup_alpha.dat", v15(replace_row(3, "0.0  0.25  0.0090  -0.050")))
    check(lambda p: read_aerodyn_v15(p, duplicates="drop"), path, "repeated",
          row=FIRST_ROW_LINE + 3, field="alpha")


def test_v15_exact_duplicate_refused_with_error_option(tmp_path: Path) -> None:
    rows = ROWS[:3] + [ROWS[2]] + ROWS[3:]
    path = write(tmp_path, "dup_row.dat", v15(rows))
    assert read_aerodyn_v15(path).polars[0].alpha_deg.size == 5
    check(lambda p: read_aerodyn_v15(p, duplicates="error"), path, "repeated",
          row=FIRST_ROW_LINE + 3)


def test_v15_wrong_column_count(tmp_path: Path) -> None:
    path = write(tmp_path, "columns.dat", v15(replace_row(2, "0.0  0.20  0.0080")))
    check(read_aerodyn_v15, path, "3 columns", "first row has 4", row=FIRST_ROW_LINE + 2,
          field="columns")


def test_v15_too_few_columns(tmp_path: Path) -> None:
    path = write(tmp_path, "two_cols.dat", v15([r.rsplit(None, 2)[0] for r in ROWS]))
    check(read_aerodyn_v15, path, "at least 3 columns", row=FIRST_ROW_LINE, field="columns")


def test_v15_negative_cd(tmp_path: Path) -> None:
    path = write(tmp_path, "neg_cd.dat", v15(replace_row(1, "-10.0  -0.80  -0.0150  -0.010")))
    check(read_aerodyn_v15, path, "cd is negative", "-0.015", row=FIRST_ROW_LINE + 1,
          field="cd")


def test_v15_duplicate_reynolds_between_tables(tmp_path: Path) -> None:
    table2 = ["3.0  Re", "1  UserProp", "False  InclUAdata", "5  NumAlf"] + ROWS
    path = write(tmp_path, "same_re.dat", v15(numtabs="2") + "\n".join(table2) + "\n")
    check(read_aerodyn_v15, path, "same Reynolds", "UserProp", "line 8", row=18, field="Re")


# --------------------------------------------------------------------------- v13

V13 = """\
title one
title two
title three
   1        Number of airfoil tables in this file
   1.0     Reynolds numbers in millions
 0.0      Control setting
 9.0      Stall angle (deg)
 -2.0      Zero Cn angle of attack (deg)
 6.28      Cn slope for zero lift (dimensionless)
 1.2      Cn extrapolated to value at positive stall angle of attack
 -0.8      Cn at stall value for negative angle of attack
 0.00     Angle of attack for minimum CD (deg)
 0.0080   Minimum CD value
""" + "\n".join(ROWS) + "\nEOT\n"  # rows start on line 14


def test_v13_missing_header_line(tmp_path: Path) -> None:
    text = V13.replace(" 9.0      Stall angle (deg)\n", "")
    path = write(tmp_path, "v13_header.dat", text)
    check(read_aerodyn_v13, path, "minimum Cd", row=13, field="minimum Cd")


def test_v13_missing_table_count_line(tmp_path: Path) -> None:
    path = write(tmp_path, "v13_count.dat", V13.replace("Number of airfoil tables", "stuff"))
    check(read_aerodyn_v13, path, "Number of airfoil tables")


def test_v13_missing_eot_between_tables(tmp_path: Path) -> None:
    body = V13.split("   1.0     Reynolds")[1].replace("EOT\n", "")
    text = V13.replace("   1        Number", "   2        Number").replace("EOT\n", "")
    text = text + "   2.0     Reynolds" + body
    path = write(tmp_path, "v13_eot.dat", text)
    check(read_aerodyn_v13, path, "EOT", "'Reynolds'", row=19, field="cl")


def test_v13_non_numeric_row(tmp_path: Path) -> None:
    path = write(tmp_path, "v13_text.dat", V13.replace("0.0080  -0.050", "0.0080  -O.050"))
    check(read_aerodyn_v13, path, "not a number", "'-O.050'", row=16, field="cm")


def test_v13_duplicate_row_error_option(tmp_path: Path) -> None:
    path = write(tmp_path, "v13_dup.dat", V13.replace(ROWS[1], ROWS[1] + "\n" + ROWS[1]))
    assert len(read_aerodyn_v13(path).notes) == 1
    check(lambda p: read_aerodyn_v13(p, duplicates="error"), path, "repeated", row=16)


# --------------------------------------------------------------------------- CSV


def test_csv_missing_cd_column(tmp_path: Path) -> None:
    path = write(tmp_path, "no_cd.csv", csv_text(header="alpha_deg, cl, cdrag, cm"))
    check(read_csv_polar, path, "missing column cd", row=2, field="cd")


def test_csv_missing_alpha_column(tmp_path: Path) -> None:
    path = write(tmp_path, "no_alpha.csv", csv_text(header="angle, cl, cd, cm"))
    check(read_csv_polar, path, "alpha_deg", row=2, field="alpha_deg")


def test_csv_non_numeric(tmp_path: Path) -> None:
    rows = ["-20,-0.9,0.08,-0.02", "-10,-0.8,0.015,-0.01", "0,0.2,n/a,-0.05",
            "10,1.1,0.02,-0.06"]
    path = write(tmp_path, "text.csv", csv_text(rows))
    check(read_csv_polar, path, "not a number", "'n/a'", row=5, field="cd")


def test_csv_wrong_field_count(tmp_path: Path) -> None:
    rows = ["-20,-0.9,0.08,-0.02", "-10,-0.8,0.015", "0,0.2,0.008,-0.05", "10,1.1,0.02,-0.06"]
    path = write(tmp_path, "fields.csv", csv_text(rows))
    check(read_csv_polar, path, "3 fields", "header names 4", row=4, field="columns")


def test_csv_empty_value(tmp_path: Path) -> None:
    rows = ["-20,-0.9,0.08,-0.02", "-10,,0.015,-0.01", "0,0.2,0.008,-0.05", "10,1.1,0.02,-0.06"]
    path = write(tmp_path, "blank.csv", csv_text(rows))
    check(read_csv_polar, path, "empty value", row=4, field="cl")


def test_csv_without_header(tmp_path: Path) -> None:
    path = write(tmp_path, "noheader.csv", "-20,-0.9,0.08\n-10,-0.8,0.015\n0,0.2,0.008\n")
    check(read_csv_polar, path, "header", row=1, field="header")


def test_csv_nan_and_decreasing(tmp_path: Path) -> None:
    rows = ["-20 -0.9 0.08", "-10 nan 0.015", "0 0.2 0.008", "10 1.1 0.02"]
    path = write(tmp_path, "nan.csv", csv_text(rows, header="alpha cl cd"))
    check(read_csv_polar, path, "not a finite number", row=4, field="cl")
    rows = ["-20 -0.9 0.08", "-10 -0.8 0.015", "-15 0.2 0.008", "10 1.1 0.02"]
    path = write(tmp_path, "order.csv", csv_text(rows, header="alpha cl cd"))
    check(read_csv_polar, path, "not increasing", row=5, field="alpha")


# --------------------------------------------------------------------------- blade files


@pytest.mark.parametrize("chord", ["0.0", "-1.2"])
def test_blade_chord_not_positive(tmp_path: Path, chord: str) -> None:
    nodes = list(NODES)
    nodes[2] = nodes[2].replace("3.00", chord)
    path = write(tmp_path, "chord.dat", blade(nodes))
    check(read_aerodyn_blade, path, "chord must be > 0", row=9, field="BlChord")


def test_blade_too_few_rows(tmp_path: Path) -> None:
    path = write(tmp_path, "few_nodes.dat", blade(numblnds=6))
    check(read_aerodyn_blade, path, "too few node rows", "NumBlNds = 6", "has 4", row=4,
          field="NumBlNds")


def test_blade_missing_chord_column(tmp_path: Path) -> None:
    names = "BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChrd BlAFID BlCb"
    path = write(tmp_path, "no_chord.dat", blade(names=names))
    check(read_aerodyn_blade, path, "missing column BlChord", row=5, field="BlChord")


def test_blade_af_id_zero(tmp_path: Path) -> None:
    nodes = list(NODES)
    nodes[0] = nodes[0].replace("3.50  1", "3.50  0")
    path = write(tmp_path, "afid0.dat", blade(nodes))
    check(read_aerodyn_blade, path, "BlAFID must be >= 1", row=7, field="BlAFID")


def test_blade_af_id_not_whole(tmp_path: Path) -> None:
    nodes = list(NODES)
    nodes[1] = nodes[1].replace("4.00  2", "4.00  2.5")
    path = write(tmp_path, "afid_float.dat", blade(nodes))
    check(read_aerodyn_blade, path, "whole number", "'2.5'", row=8, field="BlAFID")


def test_blade_missing_numblnds(tmp_path: Path) -> None:
    text = "\n".join(ln for ln in blade().splitlines() if "NumBlNds" not in ln) + "\n"
    path = write(tmp_path, "no_numblnds.dat", text)
    check(read_aerodyn_blade, path, "NumBlNds", row=4, field="NumBlNds")


def test_blade_non_numeric_and_nan(tmp_path: Path) -> None:
    nodes = list(NODES)
    nodes[1] = nodes[1].replace("10.0  0.0", "10.0  x")
    path = write(tmp_path, "text_node.dat", blade(nodes))
    check(read_aerodyn_blade, path, "not a number", "'x'", row=8, field="BlCrvAC")
    nodes = list(NODES)
    nodes[3] = nodes[3].replace("0.1  1.40", "nan  1.40")
    path = write(tmp_path, "nan_node.dat", blade(nodes))
    check(read_aerodyn_blade, path, "not a finite number", row=10, field="BlTwist")


def test_blade_short_row_and_span_order(tmp_path: Path) -> None:
    nodes = list(NODES)
    nodes[2] = "30.0  0.0  0.0  0.0   5.0  3.00  3"
    path = write(tmp_path, "short_row.dat", blade(nodes))
    check(read_aerodyn_blade, path, "7 columns", "header names 8", row=9, field="columns")
    nodes = list(NODES)
    nodes[2] = nodes[2].replace("30.0", "5.0", 1)
    path = write(tmp_path, "span_order.dat", blade(nodes))
    check(read_aerodyn_blade, path, "BlSpn must increase", row=9, field="BlSpn")


# --------------------------------------------------------------------------- dispatcher


def test_unknown_format(tmp_path: Path) -> None:
    path = write(tmp_path, "notes.txt", "just some\nfree text\nabout an airfoil\n")
    check(read_polar_file, path, "unknown polar format")


# --------------------------------------------------------------------------- nothing else escapes


def _only_input_errors(fn: Callable, path: Path, text: str) -> None:
    lines = text.splitlines(keepends=True)
    variants = ["".join(lines[:n]) for n in range(1, len(lines))]
    for i in range(len(lines)):
        # Drop a line, double a line, blank out the middle of a line.
        variants.append("".join(lines[:i] + lines[i + 1:]))
        variants.append("".join(lines[:i + 1] + lines[i:]))
        ln = lines[i]
        variants.append("".join(lines[:i] + [ln[: len(ln) // 2] + "?\n"] + lines[i + 1:]))
    for k, variant in enumerate(variants):
        path.write_text(variant)
        try:
            fn(path)
        except InputError as exc:
            assert path.name in str(exc), (k, variant, str(exc))


@pytest.mark.parametrize(
    "fn, text",
    [
        (read_aerodyn_v15, v15()),
        (read_aerodyn_v13, V13),
        (read_aerodyn_polar, v15()),
        (read_csv_polar, csv_text()),
        (read_aerodyn_blade, blade()),
        (read_polar_file, V13),
    ],
    ids=["v15", "v13", "autodetect", "csv", "blade", "dispatch"],
)
def test_truncated_and_corrupted_files_raise_only_input_error(
    tmp_path: Path, fn: Callable, text: str
) -> None:
    _only_input_errors(fn, tmp_path / "cut.dat", text)
