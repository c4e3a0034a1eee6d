"""`rotoropt run --reference CSV`: a published curve drawn on the schedule figures."""

from __future__ import annotations

import pytest
from conftest import REPO
from test_problem_file import write_problem
from test_schedule_run import schedule_doc

from rotoropt.cli import main
from rotoropt.plots import schedule as schedule_plots

REF = "U_mps,rotor_speed_rpm,pitch_deg,ref_P_kW,ref_T_kN\n5,5.0,0,1500,600\n9,7.0,0,9000,1500\n"


def test_reference_reaches_every_schedule_figure(tmp_path, monkeypatch, capsys):
    seen = {}
    for name in ("plot_power_curve", "plot_speed_pitch", "plot_thrust"):
        orig = getattr(schedule_plots, name)

        def spy(*a, _orig=orig, _name=name, **kw):
            seen[_name] = kw.get("published")
            return _orig(*a, **kw)

        monkeypatch.setattr(schedule_plots, name, spy)
    csv = tmp_path / "published.csv"
    csv.write_text(REF)
    path = write_problem(tmp_path, schedule_doc(surface={"enabled": False},
                                                output={"figures": True}))
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet",
                 "--reference", str(csv)])
    assert code == 0, capsys.readouterr().err
    assert set(seen) == {"plot_power_curve", "plot_speed_pitch", "plot_thrust"}
    assert all(v is not None and v.label == "published" for v in seen.values())
    assert (tmp_path / "out" / "power_curve.png").stat().st_size > 10_000


@pytest.mark.parametrize("problem,text,match", [
    ("iea15_max_cp.toml", REF, "design problem"),
    ("iea15_pitch_schedule.toml", "wind_m_s,P\n5,1\n", "has no unit"),
])
def test_reference_errors_are_one_line_before_any_solve(tmp_path, capsys, problem, text, match):
    csv = tmp_path / "ref.csv"
    csv.write_text(text)
    code = main(["run", str(REPO / "problems" / problem), "--out", str(tmp_path / "out"),
                 "--reference", str(csv)])
    err = capsys.readouterr().err
    assert code == 2 and match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
