"""`rotoropt run`: problem files from the command line, with clear failures."""

from __future__ import annotations

from rotoropt.cli import main


def test_run_missing_problem_file_is_one_clear_error(capsys, tmp_path):
    code = main(["run", str(tmp_path / "nope.toml")])
    err = capsys.readouterr().err
    assert code == 2
    assert "nope.toml" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_run_unknown_key_is_rejected_before_any_solve(capsys, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('name = "bad"\nturbine = "IEA-15-240-RWT"\ncolour = "red"\n')
    code = main(["run", str(p), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "colour" in err and "bad.toml" in err
    assert not (tmp_path / "out").exists()
