"""The example scripts in docs/ run (fast settings) and say what they computed."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import REPO

from rotoropt.formats.rosco import read_rosco_table


def _run(args, tmp_path):
    return subprocess.run([sys.executable, *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)


@pytest.mark.slow
def test_turbine_to_schedule_to_rosco_example_runs(tmp_path):
    out = tmp_path / "ex"
    p = _run([str(REPO / "docs" / "example_turbine_to_rosco.py"), "--fast", "--out", str(out)],
             tmp_path)
    assert p.returncode == 0, p.stderr
    assert "AEP" in p.stdout and "Cp_Ct_Cq.txt" in p.stdout
    table = read_rosco_table(out / "Cp_Ct_Cq.txt")
    assert 0.45 < table.cp.max() < 0.5
    for name in ("operating_point.png", "power_curve.png", "rotor_speed_pitch.png",
                 "surface.png"):
        assert (out / name).stat().st_size > 10_000, name


@pytest.mark.slow
def test_openmdao_example_runs(tmp_path):
    pytest.importorskip("openmdao")
    p = _run([str(REPO / "docs" / "example_openmdao_twist.py"), "--stations", "12"], tmp_path)
    assert p.returncode == 0, p.stderr
    assert "SLSQP converged" in p.stdout
