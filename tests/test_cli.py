"""The command line: exit codes, one-line errors, JSON output, written tables and figures.

Most tests run ``main([...])`` in-process on a small synthetic turbine written to a
temporary folder (a TOML file with inline stations and an AeroDyn v15 polar that
covers only -20..25 deg, so the default Viterna extrapolation is exercised). One
test analyses the bundled IEA-15-240-RWT, one runs ``python -m rotoropt`` as a
subprocess.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotoropt import cli
from rotoropt.cli import analyze as cli_analyze
from rotoropt.cli import show as cli_show
from rotoropt.errors import SolverError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# --------------------------------------------------------------------------- test files

ALPHA = np.arange(-20.0, 25.0 + 1e-9, 1.0)


def _thin_rows():
    """A thin aerofoil up to a little past stall: lift slope ~2π, stall near 13°."""
    a = ALPHA
    w = 1.0 / (1.0 + np.exp((np.abs(a) - 13.0) / 2.0))
    cl = w * 0.95 * 2.0 * np.pi * np.radians(a) + (1.0 - w) * 1.2 * np.sign(a)
    cd = 0.008 + 0.0002 * a**2 * w + (1.0 - w) * (0.02 + 0.02 * np.clip(np.abs(a) - 10.0, 0, None))
    return [(float(x), float(y), float(z), -0.05) for x, y, z in zip(a, cl, cd)]


def write_v15(path: Path, rows) -> Path:
    head = [
        "! ------------ AirfoilInfo v1.01.x Input File ------------",
        "! synthetic thin aerofoil for the CLI tests",
        '"DEFAULT"   InterpOrd   ! interpolation',
        "1           NonDimArea  ! area",
        "0           NumCoords   ! none",
        '"unused"    BL_file     ! unused',
        "1           NumTabs     ! tables",
        "1.5         Re          ! millions",
        "0           UserProp    ! user property",
        "False       InclUAdata  ! no UA",
        f"{len(rows)}          NumAlf      ! rows",
        "!  Alpha  Cl  Cd  Cm",
    ]
    body = [f"{a:8.2f}  {cl:8.4f}  {cd:8.5f}  {cm:8.4f}" for a, cl, cd, cm in rows]
    path.write_text("\n".join(head + body) + "\n")
    return path


def write_small_turbine(folder: Path, n: int = 10) -> Path:
    """A 20 m three-bladed rotor with a near-optimal planform at TSR 7 (precone 2°, tilt 4°)."""
    R, Rh, B = 20.0, 1.0, 3
    t = (np.arange(n) + 0.5) / n
    s = Rh + (R - Rh) * np.sin(0.5 * np.pi * t)
    phi = np.arctan2(2.0 / 3.0, 7.0 * s / R)
    cl = 0.95 * 2 * np.pi * np.radians(6.0)
    chord = np.minimum(8 * np.pi * s * (1 - np.cos(phi)) / (B * cl), 0.08 * R)
    twist = np.degrees(phi) - 6.0

    def arr(x):
        return "[" + ", ".join(f"{v:.5f}" for v in x) + "]"

    write_v15(folder / "thin.dat", _thin_rows())
    toml = f"""name = "small test rotor"
[rotor]
blades = {B}
hub_radius = {Rh}
tip_radius = {R}
precone_deg = 2.0
tilt_deg = 4.0
hub_height = 30.0
[blade]
span = {arr(s)}
chord = {arr(chord)}
twist_deg = {arr(twist)}
airfoil = [{", ".join(['"thin"'] * n)}]
[[airfoils]]
name = "thin"
file = "thin.dat"
relative_thickness = 0.15
"""
    path = folder / "small.toml"
    path.write_text(toml)
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    turbine = write_small_turbine(folder)
    csv_polar = folder / "thin.csv"
    rows = _thin_rows()
    lines = ["# synthetic", "alpha_deg,cl,cd,cm"] + [f"{a:g},{b:.4f},{c:.5f},{d:g}"
                                                     for a, b, c, d in rows]
    # an exact duplicate row: the reader drops it with a note the summary must show
    lines.insert(5, lines[4])
    csv_polar.write_text("\n".join(lines) + "\n")
    return {"turbine": turbine, "v15": folder / "thin.dat", "csv": csv_polar, "dir": folder}


def station_table(out: str) -> list[str]:
    """The data rows of the station table `show` prints (after its header line)."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.split()[:2] == ["#", "span_m"])
    return [line for line in lines[start + 1:] if line.strip()]


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, out, err, expected_code=2):
    assert code == expected_code, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("rotoropt: error: "), err
    assert "Traceback" not in err
    assert out == ""


def assert_png(path: Path):
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE
    width = int.from_bytes(data[16:20], "big")
    height = int.from_bytes(data[20:24], "big")
    assert width > 600 and height > 400
    # nothing half-written left beside it
    assert not list(Path(path).parent.glob(f".{Path(path).name}.*"))


# --------------------------------------------------------------------------- analyze

REQUIRED_KEYS = ("converged", "power_W", "thrust_N", "torque_Nm", "CP", "CT", "CQ",
                 "root_flap_moment_Nm", "stations")
STATION_KEYS = ("r_m", "a", "a_prime", "phi_deg", "alpha_deg", "cl", "cd", "F")


def _no_nan(obj):
    if isinstance(obj, dict):
        return all(_no_nan(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_no_nan(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


def test_analyze_json_prints_one_object_with_the_required_keys_and_no_nan(files, capsys):
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 0, "--json")
    assert code == 0, err
    record = json.loads(out)  # fails on anything but exactly one JSON document
    assert isinstance(record, dict)
    for key in REQUIRED_KEYS:
        assert key in record
    n = len(record["stations"]["r_m"])
    assert n == 10
    for key in STATION_KEYS:
        assert len(record["stations"][key]) == n
    assert "NaN" not in out and "Infinity" not in out
    assert _no_nan(record)
    assert record["converged"] is True
    assert 0.2 < record["CP"] < 0.593
    assert record["power_W"] > 0 and record["thrust_N"] > 0
    # P = Ω Q
    omega = 30 * 2 * np.pi / 60
    assert record["power_W"] == pytest.approx(omega * record["torque_Nm"], rel=1e-9)


def test_analyze_prints_a_summary_and_a_station_table(files, capsys):
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 0)
    assert code == 0, err
    assert "small test rotor" in out
    assert "power" in out and "kW" in out
    assert "CP" in out
    header = next(line for line in out.splitlines() if line.strip().startswith("r_m"))
    for col in ("a", "a_prime", "alpha_deg", "cl", "region"):
        assert col in header.split()
    assert out.count("windmill") >= 10


def test_analyze_plot_writes_a_png(files, capsys, tmp_path):
    path = tmp_path / "sub" / "op.png"
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 1.5, "--plot", path)
    assert code == 0, err
    assert_png(path)
    assert str(path) in err


def test_model_preset_changes_the_closure_and_the_result(files, capsys):
    """CCBlade's conventions are the default; ``--model seed`` is the seed's reading."""
    args = ["analyze", files["turbine"], "--wind", 8, "--rpm", 30, "--pitch", 0, "--json"]
    _, out_seed, _ = run(capsys, *args, "--model", "seed")
    code, out_cc, err = run(capsys, *args)
    assert code == 0, err
    _, out_alias, _ = run(capsys, *args, "--model", "seed", "--ccblade-compatible")
    assert json.loads(out_alias)["CP"] == pytest.approx(json.loads(out_cc)["CP"], rel=1e-12)
    seed, cc = json.loads(out_seed), json.loads(out_cc)
    assert cc["model"]["preset"] == "ccblade" and seed["model"]["preset"] == "seed"
    assert cc["model"]["drag_in_induction"] is True
    assert cc["model"]["precone_closure"] == "ccblade"
    assert seed["model"]["drag_in_induction"] is False
    assert seed["model"]["precone_closure"] == "seed"
    assert cc["CP"] != pytest.approx(seed["CP"], rel=1e-6)


def test_model_switches_reach_the_model(files, capsys):
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 0, "--json", "--no-tilt", "--tip-loss", "none",
                         "--no-hub-loss", "--loss-model", "classical")
    assert code == 0, err
    rec = json.loads(out)
    assert rec["model"]["tilt_deg"] == 0.0
    assert rec["model"]["n_sectors"] == 1  # axisymmetric without tilt
    assert rec["model"]["momentum"] == "classical"
    assert all(f == pytest.approx(1.0) for f in rec["stations"]["F"])


def test_negative_pitch_and_yaw_are_values_not_options(files, capsys):
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", "-2.5", "--yaw", "-10", "--json")
    assert code == 0, err
    rec = json.loads(out)
    assert rec["pitch_deg"] == -2.5
    assert rec["model"]["yaw_deg"] == -10.0


@pytest.mark.parametrize(
    "argv",
    [
        ["--wind", "0", "--rpm", "30", "--pitch", "0"],
        ["--wind", "-1", "--rpm", "30", "--pitch", "0"],
        ["--wind", "nan", "--rpm", "30", "--pitch", "0"],
        ["--wind", "inf", "--rpm", "30", "--pitch", "0"],
        ["--wind", "8", "--rpm", "-1", "--pitch", "0"],
        ["--wind", "8", "--rpm", "30", "--pitch", "abc"],
        ["--wind", "8", "--rpm", "30", "--pitch", "0", "--frobnicate"],
        ["--wind", "8", "--rpm", "30"],
        ["--wind", "8", "--rpm", "30", "--pitch", "0", "--tip-loss", "glauert"],
        ["--wind", "8", "--rpm", "30", "--pitch", "0", "--plot", "figure.notanimage"],
    ],
    ids=["wind0", "wind-1", "wind-nan", "wind-inf", "rpm-neg", "pitch-abc", "unknown-option",
         "missing-pitch", "bad-choice", "bad-plot-type"],
)
def test_bad_analyze_input_is_one_line_and_exit_2(files, capsys, argv):
    code, out, err = run(capsys, "analyze", files["turbine"], *argv)
    assert_one_line_error(code, out, err)


def test_unknown_option_names_the_subcommand(files, capsys):
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 0, "--frobnicate")
    assert_one_line_error(code, out, err)
    assert "--frobnicate" in err and "rotoropt analyze --help" in err


def test_unknown_turbine_is_one_line_and_names_it(capsys):
    code, out, err = run(capsys, "analyze", "NO-SUCH-TURBINE", "--wind", 8, "--rpm", 7,
                         "--pitch", 0)
    assert_one_line_error(code, out, err)
    assert "NO-SUCH-TURBINE" in err and "IEA-15-240-RWT" in err


def test_broken_turbine_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[rotor]\nblades = 3\nhub_radious = 1.0\n')
    code, out, err = run(capsys, "show", bad)
    assert_one_line_error(code, out, err)
    assert "bad.toml" in err


def test_no_command_and_unknown_command_are_usage_errors(capsys):
    assert_one_line_error(*run(capsys))
    assert_one_line_error(*run(capsys, "optimise"))


def test_help_and_version_exit_0(capsys):
    for argv in (["--help"], ["analyze", "--help"], ["surface", "--help"], ["polar", "--help"],
                 ["show", "--help"]):
        code, out, _ = run(capsys, *argv)
        assert code == 0
        assert "usage: rotoropt" in out
    code, out, _ = run(capsys, "--version")
    assert code == 0 and "rotoropt" in out


def test_unexpected_errors_are_one_line_with_a_debug_hint(files, capsys, monkeypatch):
    def boom(args):
        raise RuntimeError("something broke\nacross lines")

    monkeypatch.setattr(cli_show, "cmd_show", boom)
    code, out, err = run(capsys, "show", files["turbine"])
    assert_one_line_error(code, out, err, expected_code=1)
    assert "RuntimeError" in err and "--debug" in err
    code, out, err = run(capsys, "show", files["turbine"], "--debug")
    assert code == 1
    assert "Traceback" in err


def test_solver_errors_exit_1(files, capsys, monkeypatch):
    def fail(args):
        raise SolverError("did not converge", status="Maximum_Iterations_Exceeded")

    monkeypatch.setattr(cli_analyze, "cmd_analyze", fail)
    code, out, err = run(capsys, "analyze", files["turbine"], "--wind", 8, "--rpm", 30,
                         "--pitch", 0)
    assert_one_line_error(code, out, err, expected_code=1)
    assert "Maximum_Iterations_Exceeded" in err


def test_iea15_rated_point_from_the_bundled_name(capsys):
    """10.59 m/s, 7.56 rpm, pitch 0 (λ = 9.00 on rotoropt's swept radius, 9.04 on R_tip):
    the published steady table of the IEA-15-240-RWT (WISDEM/CCBlade,
    ``performance_ccblade.dat``, see test_iea15_published.py) holds C_P = 0.46369 at
    λ = 9.00 (10.21 m/s, 7.2535 rpm, P = 13.764 MW), flat in λ near that optimum; the same
    C_P at 10.59 m/s is P = 13.764 MW (10.59/10.21)³ = 15.358 MW. Tolerance 1 %, as for the
    published region-2 point (measured +0.39 % in P, +0.37 % in C_P). The JSON is the API's
    result to the last digit."""
    code, out, err = run(capsys, "analyze", "IEA-15-240-RWT", "--wind", 10.59, "--rpm", 7.56,
                         "--pitch", 0, "--json")
    assert code == 0, err
    rec = json.loads(out)
    assert rec["converged"] is True and rec["windmill_state"] is True
    assert _no_nan(rec)
    published_cp, published_power = 0.46369, 1.3764e7 * (10.59 / 10.210) ** 3
    assert rec["power_W"] == pytest.approx(published_power, rel=0.01)
    assert rec["CP"] == pytest.approx(published_cp, rel=0.01)
    assert rec["power_W"] == pytest.approx(rec["torque_Nm"] * 7.56 * math.pi / 30, rel=1e-12)
    q = 0.5 * rec["model"]["rho"] * rec["model"]["swept_area_m2"] * 10.59**3
    assert rec["CP"] == pytest.approx(rec["power_W"] / q, rel=1e-12)
    import rotoropt as ro

    api = ro.BEMTModel(ro.load_turbine("IEA-15-240-RWT")).solve(10.59, 7.56, 0.0)
    assert (rec["power_W"], rec["thrust_N"], rec["CP"]) == (api.power, api.thrust, api.cp)
    assert len(rec["stations"]["r_m"]) == len(api.to_dict()["stations"]["r_m"]) > 20


# --------------------------------------------------------------------------- polar


def test_polar_summary_and_plot_of_a_limited_table(files, capsys, tmp_path):
    png = tmp_path / "polar.png"
    code, out, err = run(capsys, "polar", files["v15"], "--aspect-ratio", 12, "--plot", png)
    assert code == 0, err
    assert "thin" in out
    assert "AeroDyn v15" in out
    assert "Re = 1.5e+06" in out
    assert f"{ALPHA.size} rows" in out
    assert "-20 .. 25 deg" in out
    assert "Viterna" in out and "C_D,max = 1.326" in out  # 1.11 + 0.018 * 12
    assert "stall angle" in out and "C_L,max" in out and "C_D,min = 0.0080" in out and "at 0 deg" in out
    assert_png(png)


def test_polar_reports_the_readers_notes(files, capsys):
    code, out, err = run(capsys, "polar", files["csv"], "--extrapolation", "flat-plate",
                         "--smoothing", "1e-4")
    assert code == 0, err
    assert "CSV" in out and "flat-plate" in out
    assert "dropped duplicated row" in out
    assert "smoothing spline" in out


def test_polar_full_range_table_needs_no_extrapolation(tmp_path, capsys):
    a = np.arange(-180.0, 181.0, 5.0)
    r = np.radians(a)
    rows = [(float(x), float(2 * np.sin(t) * np.cos(t)), float(0.01 + 2 * np.sin(t) ** 2), 0.0)
            for x, t in zip(a, r)]
    path = write_v15(tmp_path / "plate.dat", rows)
    code, out, err = run(capsys, "polar", path, "--extrapolation", "none")
    assert code == 0, err
    assert "no extrapolation needed" in out


@pytest.mark.parametrize("case", ["missing", "malformed", "binary", "unknown-format",
                                  "no-extrapolation"])
def test_bad_polar_files_are_one_line_and_exit_2(files, tmp_path, capsys, case):
    extra = []
    if case == "missing":
        path = tmp_path / "nothing-here.dat"
    elif case == "malformed":
        rows = _thin_rows()
        path = write_v15(tmp_path / "bad.dat", rows)
        text = path.read_text().splitlines()
        text[15] = "   -17.00    abc   0.0500  -0.0500"
        path.write_text("\n".join(text) + "\n")
    elif case == "binary":
        path = tmp_path / "bin.dat"
        path.write_bytes(b"\x00\x01\x02binary\xff")
    elif case == "unknown-format":
        path = tmp_path / "notes.txt"
        path.write_text("this is not a polar\n1 2 3\n")
    else:
        path = files["v15"]
        extra = ["--extrapolation", "none"]
    code, out, err = run(capsys, "polar", path, *extra)
    assert_one_line_error(code, out, err)
    if case != "no-extrapolation":
        assert path.name in err
    if case == "malformed":
        assert "line 16" in err


# --------------------------------------------------------------------------- show


def test_show_prints_the_rotor_and_plots(files, capsys, tmp_path):
    png = tmp_path / "rotor.png"
    code, out, err = run(capsys, "show", files["turbine"], "--plot", png)
    assert code == 0, err
    assert "small test rotor" in out
    for text in ("blades      3", "hub radius  1.000 m", "tip radius  20.000 m", "precone",
                 "tilt", "hub height  30 m", "thin: t/c 15.0 %"):
        assert text in out
    table = station_table(out)
    assert len(table) == 10
    assert all(line.rstrip().endswith("thin") for line in table)
    assert_png(png)


def test_show_resampled_windio_rotor(capsys):
    code, out, err = run(capsys, "show", "IEA-15-240-RWT", "--stations", 12)
    assert code == 0, err
    table = station_table(out)
    assert len(table) == 12
    assert "SNL-FFA-W3-500" in out


# --------------------------------------------------------------------------- surface


def test_parse_range_includes_the_stop_on_the_grid():
    tsr = cli.parse_range("2:14:0.5")
    assert tsr.size == 25 and tsr[0] == 2.0 and tsr[-1] == 14.0
    assert list(cli.parse_range("-5:30:1"))[:2] == [-5.0, -4.0]
    assert cli.parse_range("-5:30:1").size == 36
    assert list(cli.parse_range("0:1:0.3")) == [0.0, 0.3, 0.6, 0.9]  # 1.0 is not on the grid
    assert cli.parse_range("0:1:0.1")[3] == 0.3
    assert cli.parse_range("0:1:0.1").size == 11
    assert list(cli.parse_range("3")) == [3.0]
    assert list(cli.parse_range("1,2.5,4")) == [1.0, 2.5, 4.0]
    assert list(cli.parse_range("4:6")) == [4.0, 5.0, 6.0]
    for bad in ("", "1:2:0", "1:2:-1", "3:1:1", "a:b:c", "1:2:3:4", "1,1", "nan:2:1", "1,x"):
        with pytest.raises(Exception) as info:
            cli.parse_range(bad)
        assert "ArgumentTypeError" in type(info.value).__name__


def _read_grid(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, np.array([[float(x) for x in r] for r in body])


def test_surface_writes_the_tables_and_the_figure(files, capsys, tmp_path):
    out_dir = tmp_path / "surf"
    code, out, err = run(capsys, "surface", files["turbine"], "--tsr", "4:8:2", "--pitch",
                         "-2:4:2", "--wind", 9, "--out", out_dir)
    assert code == 0, err
    for name in ("cp", "ct", "cq"):
        header, grid = _read_grid(out_dir / f"{name}.csv")
        assert header[0] == "tsr\\pitch_deg"
        assert [float(h) for h in header[1:]] == [-2.0, 0.0, 2.0, 4.0]
        assert grid.shape == (3, 5)
        assert list(grid[:, 0]) == [4.0, 6.0, 8.0]
        assert np.all(np.isfinite(grid))
    assert_png(out_dir / "surface.png")
    mask = os.umask(0o022)
    os.umask(mask)
    assert (out_dir / "cp.csv").stat().st_mode & 0o777 == 0o666 & ~mask
    _, cp = _read_grid(out_dir / "cp.csv")
    i, j = np.unravel_index(np.argmax(cp[:, 1:]), cp[:, 1:].shape)
    assert f"max C_P = {cp[i, j + 1]:.5f}" in out
    assert "surface 3x4" in err  # progress on stderr
    # λ = 6, θ = 0 solved alone gives the same C_P as the surface
    rpm = 6 * 9 / (20 * np.cos(np.radians(2.0))) * 60 / (2 * np.pi)
    code, js, _ = run(capsys, "analyze", files["turbine"], "--wind", 9, "--rpm", rpm,
                      "--pitch", 0, "--json")
    assert json.loads(js)["CP"] == pytest.approx(cp[1, 2], rel=1e-6)


def test_surface_bad_ranges_are_usage_errors(files, capsys, tmp_path):
    for rng in ("8:4:1", "4:8:0", "four:8:1"):
        code, out, err = run(capsys, "surface", files["turbine"], "--tsr", rng, "--pitch", 0,
                             "--out", tmp_path / "x")
        assert_one_line_error(code, out, err)
    code, out, err = run(capsys, "surface", files["turbine"], "--tsr", "-2:2:1", "--pitch", 0,
                         "--out", tmp_path / "x")
    assert_one_line_error(code, out, err)
    assert "tip-speed" in err
    assert not (tmp_path / "x").exists()


# --------------------------------------------------------------------------- console script


def test_python_m_rotoropt_runs_the_cli(files):
    proc = subprocess.run([sys.executable, "-m", "rotoropt", "--help"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0
    for cmd in ("polar", "show", "analyze", "surface"):
        assert cmd in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "rotoropt", "analyze", str(files["turbine"]),
                           "--wind", "0", "--rpm", "10", "--pitch", "0"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("rotoropt: error:")


def test_a_closed_stdout_does_not_stop_the_figure(files, tmp_path):
    """`rotoropt show ... | head -1`: the pipe closes early, the figure is still written."""
    png = tmp_path / "piped.png"
    proc = subprocess.Popen([sys.executable, "-m", "rotoropt", "show", str(files["turbine"]),
                             "--plot", str(png)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # before the child has printed anything (it is still importing)
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert_png(png)
