"""A generated corpus of hostile input: every case is refused cleanly, in-process.

Each case runs ``rotoropt.cli.main(argv)`` (no subprocess: the suite stays fast) and
must give the documented exit status, exactly one line on stderr that starts
``rotoropt: error:`` and names the file and/or field concerned, no traceback, nothing
on stdout and nothing written (no ``--out`` folder, no ``--plot`` figure).

The categories follow issue 12's "Why": nonsense that used to be accepted (rotor
geometry, polars, AeroDyn node counts, options out of range, ``1_0``, ``--out ''``,
options an executor ignores), unexpected errors that must be input errors or name
the path (huge options, ``/dev/zero``, Dask addresses, read-only and full disks),
hangs and tracebacks (``--sectors 100000``, a FIFO, an overflowing range), and the
results-folder policy (a user's files in ``--out``, a second writer).
"""

from __future__ import annotations

import errno
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from test_cli import _thin_rows, write_small_turbine, write_v15
from test_problem_file import base_problem, dump_toml, write_turbine

from rotoropt import cli

RUN = ["--wind", "10", "--rpm", "30", "--pitch", "0"]


@dataclass(frozen=True)
class Case:
    id: str
    category: str
    argv: tuple  # "{d}" is replaced by the corpus folder, "{o}" by a fresh output path
    code: int
    words: tuple  # each must appear in the error line (case-insensitive)


def _turbine_edit(text: str, key: str, value: str) -> str:
    """Replace ``key = ...`` (first occurrence) or one element of a station list."""
    m = re.match(r"(\w+)\[(\d+)\]$", key)
    if m:
        name, i = m.group(1), int(m.group(2))
        line = re.search(rf"^{name} = \[(.*)\]$", text, re.M)
        vals = [v.strip() for v in line.group(1).split(",")]
        vals[i] = value
        return text.replace(line.group(0), f"{name} = [{', '.join(vals)}]")
    new, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
    assert n == 1, key
    return new


#: Turbine-file edits: (id, [(key, value) ...] or extra text, field words).
TURBINE_EDITS = [
    ("blades_100000", [("blades", "100000")], ("blades",)),
    ("blades_0", [("blades", "0")], ("blades",)),
    ("blades_21", [("blades", "21")], ("blades",)),
    ("blades_fraction", [("blades", "2.5")], ("blades",)),
    ("blades_negative", [("blades", "-3")], ("blades",)),
    ("chord_1e6", [("chord[3]", "1e6")], ("chord",)),
    ("chord_above_half_R", [("chord[0]", "11.0")], ("chord",)),
    ("chord_negative", [("chord[2]", "-0.5")], ("chord",)),
    ("chord_nan", [("chord[2]", "nan")], ("chord",)),
    ("twist_120", [("twist_deg[0]", "120.0")], ("twist",)),
    ("twist_minus_95", [("twist_deg[9]", "-95.0")], ("twist",)),
    ("twist_inf", [("twist_deg[4]", "inf")], ("twist",)),
    ("tip_gap_200", [("tip_radius", "200.0")], ("tip_radius",)),
    ("tip_gap_30", [("tip_radius", "30.0")], ("tip_radius",)),
    ("hub_beyond_first_station", [("hub_radius", "5.0")], ("span",)),
    ("hub_above_tip", [("hub_radius", "25.0")], ("hub_radius",)),
    ("precone_50", [("precone_deg", "50.0")], ("precone",)),
    ("tilt_60", [("tilt_deg", "60.0")], ("tilt",)),
    ("hub_height_1_with_shear", [("hub_height", "1.0")], ("hub_height",)),
    ("hub_height_19_with_shear", [("hub_height", "19.0")], ("hub_height",)),
    ("precurve_15", "precurve = [0, 0, 0, 0, 0, 0, 0, 0, 0, 15.0]\n", ("precurve",)),
    ("presweep_minus_11", "presweep = [0, 0, 0, 0, 0, 0, 0, 0, -11.0, 0]\n", ("presweep",)),
    ("thickness_1_5", "relative_thickness = [1.5, 0.3, 0.3, 0.3, 0.3, 0.2, 0.2, 0.2, 0.2, 0.2]\n",
     ("relative_thickness",)),
    ("thickness_zero", "relative_thickness = [0.3, 0.3, 0.3, 0.3, 0.3, 0.2, 0.2, 0.2, 0.2, 0.0]\n",
     ("relative_thickness",)),
    ("polars_smoothing_nan", "[polars]\nsmoothing = nan\n", ("smoothing",)),
    ("polars_smoothing_1e308", "[polars]\nsmoothing = 1e308\n", ("smoothing",)),
    ("polars_reynolds_negative", "[polars]\nreynolds_number = -5.0\n", ("reynolds_number",)),
    ("polars_reynolds_inf", "[polars]\nreynolds_number = inf\n", ("reynolds_number",)),
    ("polars_design_tsr_nan", "[polars]\ndesign_tsr = nan\n", ("design_tsr",)),
    ("polars_design_tsr_1e6", "[polars]\ndesign_tsr = 1e6\n", ("design_tsr",)),
    ("polars_design_wind_zero", "[polars]\ndesign_wind = 0.0\n", ("design_wind",)),
    ("polars_cd_max_nan", "[polars]\ncd_max = nan\n", ("cd_max",)),
]

#: Polar files: (id, file name, content maker or None for special files, field words).
_ALPHAS = [x / 10.0 for x in range(-30, 31)]  # -3..3: radians that look like a table


def _csv(rows, header="alpha_deg,cl,cd") -> str:
    return header + "\n" + "\n".join(",".join(f"{v:g}" for v in r) for r in rows) + "\n"


def _thin(edit=None):
    rows = [list(r[:3]) for r in _thin_rows()]
    if edit:
        edit(rows)
    return _csv(rows)


POLAR_FILES = [
    ("radians", "rad.csv", lambda: _csv([(a, 6.0 * a / (1 + a * a), 0.01 + 0.05 * a * a)
                                          for a in _ALPHAS]), ("alpha", "radians")),
    ("cl_1e6", "cl_big.csv", lambda: _thin(lambda r: r[20].__setitem__(1, 1e6)), ("cl",)),
    ("cl_minus_20", "cl_neg.csv", lambda: _thin(lambda r: r[3].__setitem__(1, -20.0)), ("cl",)),
    ("cd_100", "cd_big.csv", lambda: _thin(lambda r: r[10].__setitem__(2, 100.0)), ("cd",)),
    ("cd_negative", "cd_neg.csv", lambda: _thin(lambda r: r[10].__setitem__(2, -0.01)), ("cd",)),
    ("alpha_nan", "a_nan.csv", lambda: _thin(lambda r: r[5].__setitem__(0, float("nan"))),
     ("alpha",)),
    ("alpha_200", "a_200.csv", lambda: _thin(lambda r: r[-1].__setitem__(0, 200.0)), ("alpha",)),
    ("empty", "empty.csv", lambda: "", ("empty",)),
    ("binary", "binary.csv", lambda: "alpha_deg,cl,cd\n\x00\x01\x02\n", ("binary",)),
    ("dev_zero", "/dev/zero", None, ("device",)),
    ("fifo", "pipe.csv", None, ("fifo",)),
    ("directory", "adir.csv", None, ("directory",)),
    ("missing", "missing.csv", None, ("not found",)),
    ("huge", "huge.csv", None, ("larger than",)),
]


def _aerodyn_turbine(folder: Path, num_bl_nds: int) -> Path:
    """A TOML turbine on an AeroDyn blade file of 19 node rows whose NumBlNds is edited."""
    from rotoropt.formats.aerodyn_blade import write_aerodyn_blade

    n = 19
    span = [19.0 * k / (n - 1) for k in range(n)]
    blade = write_aerodyn_blade(folder / f"blade_{num_bl_nds}.dat", bl_span=span,
                                chord=[1.5 - 0.05 * k for k in range(n)],
                                twist_deg=[10.0 - 0.5 * k for k in range(n)], af_id=[1] * n)
    text = blade.read_text()
    text = re.sub(r"^\s*19\s+NumBlNds", f"{num_bl_nds:>10d}   NumBlNds", text, flags=re.M)
    assert f"{num_bl_nds}   NumBlNds" in text
    blade.write_text(text)
    path = folder / f"aerodyn_{num_bl_nds}.toml"
    path.write_text(f"""name = "aerodyn"
[rotor]
blades = 3
hub_radius = 1.0
hub_height = 40.0
[blade]
aerodyn_blade = "{blade.name}"
airfoil_files = ["thin.dat"]
""")
    return path


def _cases() -> list[Case]:
    cases: list[Case] = []
    add = cases.append
    # ---- nonsense rotors, through show, analyze and surface
    for cid, _, words in TURBINE_EDITS:
        f = f"{{d}}/t_{cid}.toml"
        add(Case(f"show-{cid}", "rotor", ("show", f, "--plot", "{o}.png"), 2,
                 (f"t_{cid}.toml",) + words))
        add(Case(f"analyze-{cid}", "rotor", ("analyze", f, *RUN, "--plot", "{o}.png"), 2,
                 (f"t_{cid}.toml",) + words))
        add(Case(f"surface-{cid}", "rotor", ("surface", f, "--tsr", "6", "--pitch", "0",
                                             "--out", "{o}"), 2, (f"t_{cid}.toml",) + words))
    # ---- AeroDyn node count below the rows present
    add(Case("aerodyn-numblnds-5-of-19", "rotor", ("analyze", "{d}/aerodyn_5.toml", *RUN), 2,
             ("blade_5.dat", "NumBlNds")))
    add(Case("aerodyn-numblnds-12-of-19", "rotor", ("show", "{d}/aerodyn_12.toml"), 2,
             ("blade_12.dat", "NumBlNds")))
    # ---- polar files, read alone and through a turbine
    for cid, name, _, words in POLAR_FILES:
        path = name if name.startswith("/") else f"{{d}}/{name}"
        shown = name if name.startswith("/") else Path(name).name
        add(Case(f"polar-{cid}", "polar", ("polar", path, "--plot", "{o}.png"), 2,
                 (shown,) + words))
        if not name.startswith("/"):
            add(Case(f"turbine-polar-{cid}", "polar", ("analyze", f"{{d}}/p_{cid}.toml", *RUN),
                     2, (shown,) + words))
    # ---- command-line options out of range, 1_0, empty --out
    bad_opts = [
        ("wind-1_0", ("--wind", "1_0"), ("--wind",)),
        ("wind-1e-300", ("--wind", "1e-300"), ("--wind",)),
        ("wind-1e200", ("--wind", "1e200"), ("--wind",)),
        ("wind-1e5", ("--wind", "1e5"), ("--wind",)),
        ("wind-nan", ("--wind", "nan"), ("--wind",)),
        ("wind-zero", ("--wind", "0"), ("--wind",)),
        ("rpm-1_0", ("--rpm", "1_0"), ("--rpm",)),
        ("rpm-1e4", ("--rpm", "1e4"), ("--rpm",)),
        ("rpm-1e308", ("--rpm", "1e308"), ("--rpm",)),
        ("rpm-negative", ("--rpm", "-5"), ("--rpm",)),
        ("rpm-tsr-too-high", ("--rpm", "1500"), ("--rpm", "tip-speed ratio")),
        ("pitch-1_0", ("--pitch", "1_0"), ("--pitch",)),
        ("pitch-200", ("--pitch", "200"), ("--pitch",)),
        ("yaw-95", ("--yaw", "95"), ("--yaw",)),
        ("yaw-1_0", ("--yaw", "1_0"), ("--yaw",)),
        ("sectors-100000", ("--sectors", "100000"), ("--sectors",)),
        ("sectors-361", ("--sectors", "361"), ("--sectors",)),
        ("sectors-zero", ("--sectors", "0"), ("--sectors",)),
        ("sectors-1_0", ("--sectors", "1_0"), ("--sectors",)),
        ("stations-100000", ("--stations", "100000"), ("--stations",)),
        ("stations-1001", ("--stations", "1001"), ("--stations",)),
        ("smoothing-1e308", ("--smoothing", "1e308"), ("--smoothing",)),
        ("smoothing-nan", ("--smoothing", "nan"), ("--smoothing",)),
        ("smoothing-negative", ("--smoothing", "-1"), ("--smoothing",)),
        ("smoothing-1_0", ("--smoothing", "1_0"), ("--smoothing",)),
        ("aspect-ratio-1e300", ("--aspect-ratio", "1e300"), ("--aspect-ratio",)),
        ("aspect-ratio-zero", ("--aspect-ratio", "0"), ("--aspect-ratio",)),
    ]
    for cid, opt, words in bad_opts:
        argv = ["analyze", "{d}/small.toml", *RUN, "--plot", "{o}.png"]
        # the last occurrence of an option wins in argparse: append the bad one
        add(Case(f"analyze-{cid}", "options", tuple(argv) + opt, 2, words))
    bad_grid = [
        ("tsr-1e6", ("--tsr", "1e6"), ("--tsr",)),
        ("tsr-negative", ("--tsr", "-1"), ("--tsr",)),
        ("tsr-overflow", ("--tsr", "-1e308:1e308:1e300"), ("--tsr",)),
        ("tsr-too-many", ("--tsr", "0:1e9:1e-3"), ("--tsr",)),
        ("tsr-backwards", ("--tsr", "5:1"), ("--tsr",)),
        ("tsr-1_0", ("--tsr", "1_0:2"), ("--tsr",)),
        ("tsr-nan", ("--tsr", "nan"), ("--tsr",)),
        ("pitch-1000", ("--pitch", "0:1000:100"), ("--pitch",)),
        ("wind-1e200", ("--wind", "1e200"), ("--wind",)),
        ("sectors-100000", ("--sectors", "100000"), ("--sectors",)),
        ("out-empty", ("--out", ""), ("--out",)),
        ("out-blank", ("--out", "  "), ("--out",)),
    ]
    for cid, opt, words in bad_grid:
        argv = ["surface", "{d}/small.toml", "--tsr", "6", "--pitch", "0", "--out", "{o}"]
        add(Case(f"surface-{cid}", "options", tuple(argv) + opt, 2, words))
    add(Case("run-out-empty", "options", ("run", "{d}/problem.toml", "--out", ""), 2,
             ("--out",)))
    add(Case("study-out-empty", "options", ("study", "{d}/study.toml", "--out", ""), 2,
             ("--out",)))
    add(Case("study-workers-serial", "options",
             ("study", "{d}/study.toml", "--out", "{o}", "--workers", "4"), 2, ("--workers",)))
    add(Case("study-scheduler-serial", "options",
             ("study", "{d}/study.toml", "--out", "{o}", "--scheduler", "tcp://127.0.0.1:8786"),
             2, ("--scheduler",)))
    add(Case("study-scheduler-process", "options",
             ("study", "{d}/study.toml", "--out", "{o}", "--executor", "process",
              "--scheduler", "tcp://127.0.0.1:8786"), 2, ("--scheduler",)))
    for cid, addr in (("no-port", "tcp://127.0.0.1"), ("empty-host", "tcp://:8786"),
                      ("port-99999", "127.0.0.1:99999"), ("garbage", "not an address"),
                      ("scheme", "http://127.0.0.1:8786")):
        add(Case(f"study-dask-{cid}", "options",
                 ("study", "{d}/study.toml", "--out", "{o}", "--executor", "dask",
                  "--scheduler", addr), 2, ("scheduler",)))
    # ---- problem files with bad model options
    for cid, words in (("smoothing_nan", ("smoothing",)), ("reynolds_negative",
                                                          ("reynolds_number",)),
                       ("design_tsr_nan", ("design_tsr",)), ("sectors_100000", ("n_sectors",)),
                       ("stations_100000", ("n_stations",)), ("point_wind_1e5", ("wind",)),
                       ("point_tsr_1e6", ("tsr",)), ("point_rpm_1e4", ("rpm",))):
        add(Case(f"run-{cid}", "problem", ("run", f"{{d}}/problem_{cid}.toml", "--out", "{o}"),
                 2, (f"problem_{cid}.toml",) + words))
    # ---- the results-folder policy
    add(Case("surface-foreign-files", "folder",
             ("surface", "{d}/small.toml", "--tsr", "6", "--pitch", "0", "--out", "{d}/user"),
             2, ("user", "--out", "--force")))
    add(Case("run-foreign-files", "folder", ("run", "{d}/problem.toml", "--out", "{d}/user", "--quiet"),
             2, ("user", "--out", "--force")))
    add(Case("study-foreign-files", "folder", ("study", "{d}/study.toml", "--out", "{d}/user"),
             2, ("user", "--out", "--force")))
    add(Case("surface-locked", "folder",
             ("surface", "{d}/small.toml", "--tsr", "6", "--pitch", "0", "--out", "{d}/locked"),
             2, ("locked", "another rotoropt run")))
    add(Case("run-locked", "folder", ("run", "{d}/problem.toml", "--out", "{d}/locked", "--quiet"),
             2, ("locked", "another rotoropt run")))
    add(Case("study-locked", "folder", ("study", "{d}/study.toml", "--out", "{d}/locked"),
             2, ("locked", "another rotoropt run")))
    add(Case("surface-out-is-a-file", "folder",
             ("surface", "{d}/small.toml", "--tsr", "6", "--pitch", "0", "--out",
              "{d}/small.toml"), 2, ("small.toml", "--out")))
    return cases


CASES = _cases()


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    small = write_small_turbine(d)
    text = small.read_text()
    for cid, edits, _ in TURBINE_EDITS:
        t = text
        if isinstance(edits, str):
            # a [polars] table goes at the end, a station list into [blade]
            t = text + edits if edits.startswith("[") else \
                t.replace("[[airfoils]]", edits + "[[airfoils]]", 1)
        else:
            for key, value in edits:
                t = _turbine_edit(t, key, value)
        if "hub_height" in cid:
            t += "[environment]\nshear_exponent = 0.2\n"
        (d / f"t_{cid}.toml").write_text(t)
    for cid, name, make, _ in POLAR_FILES:
        if name.startswith("/"):
            continue
        p = d / name
        if make is not None:
            p.write_text(make())
        elif cid == "fifo":
            os.mkfifo(p)
        elif cid == "directory":
            p.mkdir()
        elif cid == "huge":
            with open(p, "wb") as f:
                f.truncate(65 * 1024 * 1024)  # sparse: costs no disk
        (d / f"p_{cid}.toml").write_text(text.replace('file = "thin.dat"', f'file = "{name}"'))
    _aerodyn_turbine(d, 5)
    _aerodyn_turbine(d, 12)
    write_v15(d / "thin.dat", _thin_rows())
    write_turbine(d)  # turbine.toml + thin.csv for the problem files
    doc = base_problem()
    (d / "problem.toml").write_text(dump_toml(doc))
    for cid, table in (("smoothing_nan", {"polars": {"smoothing": float("nan")}}),
                       ("reynolds_negative", {"polars": {"reynolds_number": -5.0}}),
                       ("design_tsr_nan", {"polars": {"design_tsr": float("nan")}}),
                       ("sectors_100000", {"model": {**doc["model"], "n_sectors": 100000}}),
                       ("stations_100000", {"n_stations": 100000}),
                       ("point_wind_1e5", {"points": [{**doc["points"][0], "wind": 1e5}]}),
                       ("point_tsr_1e6", {"points": [{**doc["points"][0], "tsr": 1e6}]}),
                       ("point_rpm_1e4", {"points": [{"wind": 8.0, "rpm": 1e4,
                                                      "pitch_deg": 0.0}]})):
        (d / f"problem_{cid}.toml").write_text(dump_toml({**doc, **table}))
    (d / "base.toml").write_text(dump_toml({**doc, "name": "base"}))
    (d / "study.toml").write_text('name = "s"\nbase = "base.toml"\n[[sweep]]\nparameter = '
                                  '"constraints.thrust cap.bound_fraction_of_reference"\n'
                                  'values = [0.95, 0.9]\n')
    user = d / "user"
    user.mkdir()
    (user / "blade.csv").write_text("my own blade\n")
    (user / "loads.png").write_bytes(b"not really a png")
    locked = d / "locked"
    locked.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    (locked / ".rotoropt.lock").write_text(f'{{"pid": {holder.pid}, "host": "{os.uname().nodename}"}}')
    yield d
    holder.kill()
    holder.wait()


def _fill(a: str, d: Path, o: Path) -> str:
    return a.replace("{d}", str(d)).replace("{o}", str(o))


def _snapshot(d: Path) -> dict:
    out = {}
    for root, _dirs, files in os.walk(d):
        for f in files:
            p = Path(root) / f
            st = os.lstat(p)
            out[str(p)] = (st.st_size, st.st_mtime_ns)
    return out


def test_the_corpus_is_large_and_covers_every_category():
    assert len(CASES) >= 120
    assert {c.category for c in CASES} == {"rotor", "polar", "options", "problem", "folder"}
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_line_naming_the_file_or_field(corpus, case, capsys, tmp_path):
    out = tmp_path / "out"
    before = _snapshot(corpus)
    argv = [_fill(a, corpus, out) for a in case.argv]
    code = cli.main(argv)
    stdout, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == case.code, (code, err)
    assert len(lines) == 1 and lines[0].startswith("rotoropt: error: "), err
    assert "Traceback" not in err
    low = lines[0].lower()
    for w in case.words:
        assert w.lower() in low, (w, lines[0])
    assert stdout == ""
    assert not out.exists() and not Path(f"{out}.png").exists()
    assert _snapshot(corpus) == before, "the corpus folder changed"


# --------------------------------------------------------------------------- environment faults


@pytest.mark.parametrize("err", [errno.EROFS, errno.ENOSPC, errno.EACCES])
def test_a_refused_write_names_the_path_and_exits_1(corpus, tmp_path, capsys, monkeypatch, err):
    real = os.replace

    def refuse(src, dst, *a, **k):
        if str(dst).endswith(".csv"):
            raise OSError(err, os.strerror(err), str(src))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", refuse)
    out = tmp_path / "out"
    code = cli.main(["surface", str(corpus / "small.toml"), "--tsr", "6", "--pitch", "0",
                     "--out", str(out), "--quiet", "--no-plot"])
    _, stderr = capsys.readouterr()
    lines = stderr.strip().splitlines()
    assert code == 1 and len(lines) == 1, stderr
    assert str(out) in lines[0] and os.strerror(err) in lines[0]
    assert not list(out.glob("*.csv")), "no table may survive a failed run"
    assert not (out / ".rotoropt.lock").exists()


def test_an_out_folder_below_a_file_names_the_path(corpus, capsys):
    code = cli.main(["surface", str(corpus / "small.toml"), "--tsr", "6", "--pitch", "0",
                     "--out", str(corpus / "small.toml" / "sub"), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 1 and err.count("\n") == 1 and "small.toml" in err and "Traceback" not in err


def test_a_closed_stdout_exits_non_zero(corpus, tmp_path):
    proc = subprocess.run(f'"{sys.executable}" -m rotoropt show "{corpus / "small.toml"}" >&-',
                          shell=True, capture_output=False, stderr=subprocess.PIPE, text=True,
                          timeout=120)
    assert proc.returncode == 1 and "standard output is closed" in proc.stderr


# --------------------------------------------------------------------------- accepted and labels


def test_declared_radians_are_converted(tmp_path, capsys):
    p = tmp_path / "declared.csv"
    p.write_text(POLAR_FILES[0][2]().replace("alpha_deg", "alpha_rad"))
    assert cli.main(["polar", str(p)]) == 0
    out = capsys.readouterr().out
    assert "alpha -171.887 .. 171.887 deg" in out


def test_an_aerodyn_file_with_one_extra_node_row_is_read_with_a_note(tmp_path, capsys):
    # the NREL 5-MW blade file has one stray tip row after its NumBlNds rows: AeroDyn reads
    # NumBlNds rows; so does rotoropt, and says so
    from rotoropt.formats.aerodyn_blade import read_aerodyn_blade

    write_v15(tmp_path / "thin.dat", _thin_rows())
    path = _aerodyn_turbine(tmp_path, 18)
    table = read_aerodyn_blade(tmp_path / "blade_18.dat")
    assert table.span.size == 18 and any("ignored" in n for n in table.notes)
    assert path.is_file()


def test_windmill_branch_with_negative_thrust_is_labelled(corpus, capsys):
    code = cli.main(["analyze", str(corpus / "small.toml"), "--wind", "10", "--rpm", "30",
                     "--pitch", "30"])
    out = capsys.readouterr().out
    assert code == 0
    line = next(x for x in out.splitlines() if "converged" in x)
    cp = float(re.search(r"CP (-?[\d.]+)", out).group(1))
    ct = float(re.search(r"CT (-?[\d.]+)", out).group(1))
    if ct < 0 or cp < 0:
        assert "windmill state at every station" not in line
        assert "not a power-producing windmill state" in line
    else:  # pragma: no cover - depends on the closure; the text must then be the plain one
        assert "windmill state at every station" in line


def test_show_states_the_precone_sign_of_the_code(corpus, capsys):
    assert cli.main(["show", str(corpus / "small.toml")]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "precone" in x)
    assert "upwind" in line and "downwind" not in line
