"""The text and YAML helpers every reader and writer of rotoropt.formats shares.

Each helper is written once (``formats/textfile.py``, ``formats/windio_yaml.py``) and
used by the AeroDyn, OpenFAST, ROSCO, CSV and windIO modules; these tests pin what the
files written through them look like and what the readers accept.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotoropt.errors import InputError
from rotoropt.formats.polarformat import check_duplicates, detect_polar_format
from rotoropt.formats.textfile import (
    BOOL_WORDS,
    ContentLines,
    is_integer,
    keyword_line,
    keyword_of,
    load_text,
    parse_int,
)
from rotoropt.formats.windio_yaml import plain


def test_keyword_line_pads_value_and_key_and_names_the_separator():
    # the OpenFAST layout (value 24, key 12, " - ") ...
    assert keyword_line("3", "NumBl", "Number of blades (-)") == (
        "3" + " " * 23 + " NumBl" + " " * 7 + " - Number of blades (-)")
    # ... and the AirfoilInfo one (key 11, " ! ")
    line = keyword_line('"DEFAULT"', "InterpOrd", "order", widths=(24, 11), mark="!")
    assert line == '"DEFAULT"' + " " * 15 + " InterpOrd   ! order"
    assert line.split() == ['"DEFAULT"', "InterpOrd", "!", "order"]
    # a value longer than its width is never cut
    assert keyword_line("1.2345678901234567e+300", "X", "t", widths=(4, 1)).startswith(
        "1.2345678901234567e+300 X - ")


@pytest.mark.parametrize("line, key", [
    ("1  NumTabs  ! tables", "numtabs"),
    ('"DEFAULT"  InterpOrd', "interpord"),
    ("-10.0  0.5  0.01", None),      # a data row
    ("1  inf  0.01", None),          # a number spelled out is not a keyword
    ("12", None),
])
def test_keyword_of_tells_keyword_lines_from_data_rows(line, key):
    assert keyword_of(line.split()) == key


def test_content_lines_skip_blanks_and_comments_and_keep_line_numbers(tmp_path):
    f = tmp_path / "a.dat"
    f.write_text("! head\n\n  1 NumTabs\n! c\n2 3 4\n")
    cur = ContentLines(load_text(f))
    assert cur.peek() == (3, "1 NumTabs")
    assert cur.next() == (3, "1 NumTabs")  # peek did not move the cursor
    assert cur.rest() == [5]
    assert cur.next() is None
    # without a comment prefix only blank lines are skipped
    assert ContentLines(load_text(f), comment=None).next() == (1, "! head")


def test_fortran_logicals_and_whole_numbers():
    assert {w for w, v in BOOL_WORDS.items() if v} == {"true", "t", ".true."}
    assert {w for w, v in BOOL_WORDS.items() if not v} == {"false", "f", ".false."}
    assert is_integer("200") and is_integer("-3") and not is_integer("200.0")
    with pytest.raises(InputError, match="whole number"):
        parse_int("2.0", source="f", row=3, field="NumAlf")


def test_duplicates_option_is_checked_once_for_every_reader():
    check_duplicates("drop")
    check_duplicates("error")
    with pytest.raises(InputError, match="duplicates must be 'drop' or 'error'"):
        check_duplicates("keep")


def test_polar_format_is_told_by_content(tmp_path):
    v15 = tmp_path / "a.dat"
    v15.write_text("! x\n1  NumTabs\n")
    csv = tmp_path / "b.txt"
    csv.write_text("# c\nalpha_deg, cl, cd\n0, 0.1, 0.01\n")
    v13 = tmp_path / "c.dat"
    v13.write_text("title\ntitle\n1  Number of airfoil tables\n")
    other = tmp_path / "d.dat"
    other.write_text("hello\n")
    assert [detect_polar_format(load_text(p)) for p in (v15, csv, v13, other)] == [
        "aerodyn15", "csv", "aerodyn13", None]


def test_plain_turns_numpy_into_python_and_keys_into_strings_on_request():
    data = {1: np.arange(2.0), "b": (np.float64(0.5), np.int64(3)), "c": {"d": None}}
    out = plain(data)
    assert out == {1: [0.0, 1.0], "b": [0.5, 3], "c": {"d": None}}
    assert type(out["b"][0]) is float and type(out["b"][1]) is int
    assert list(plain(data, string_keys=True)) == ["1", "b", "c"]
