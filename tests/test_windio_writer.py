"""windIO as an optional extra, and the full windIO turbine a design writes.

* Without the ``windIO`` package the bundled names resolve to the TOML files
  in ``problems/turbines`` and load (simulated by hiding the package).
* :func:`~rotoropt.formats.windio_writer.write_windio_turbine` keeps the input
  file and replaces chord and twist; the reader gives them back at the
  stations, and the windIO package's own validator accepts the file.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import yaml
from conftest import REPO

from rotoropt.errors import InputError
from rotoropt.formats import turbine as turbine_mod
from rotoropt.formats.windio import read_windio
from rotoropt.formats.windio_writer import (
    validate_windio,
    windio_available,
    windio_source,
    write_windio_turbine,
)


def test_bundled_turbines_work_without_windio(monkeypatch):
    real = importlib.util.find_spec

    def hide(name, *args, **kwargs):
        return None if name == "windIO" else real(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", hide)
    assert "IEA-15-240-RWT" in turbine_mod.list_bundled_turbines()
    path = turbine_mod.resolve_turbine("IEA-15-240-RWT")
    assert path == REPO / "problems" / "turbines" / "IEA-15-240-RWT.toml"
    rotor = turbine_mod.load_turbine("iea-15-240-rwt")
    assert rotor.n_blades == 3 and rotor.tip_radius == pytest.approx(120.97)
    with pytest.raises(InputError, match="not installed"):
        turbine_mod.windio_example_path("IEA-15-240-RWT")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    if not windio_available():
        pytest.skip("windIO not installed")
    rotor = turbine_mod.load_turbine("IEA-15-240-RWT")
    source = windio_source(rotor)
    assert source is not None and source.suffix == ".yaml"
    b = rotor.blade
    designed = rotor.with_blade(chord=b.chord * np.linspace(1.0, 0.9, b.n_stations),
                                twist_deg=b.twist_deg + np.linspace(0.5, -0.5, b.n_stations))
    path = tmp_path_factory.mktemp("windio") / "turbine.yaml"
    write_windio_turbine(designed, source, path, comment="a test\nof the writer")
    return dict(rotor=rotor, designed=designed, source=source, path=path)


def test_written_turbine_is_the_input_with_the_new_blade(written):
    back = read_windio(written["path"])
    d = written["designed"].blade
    np.testing.assert_allclose(back.blade.span, d.span, rtol=1e-15)
    assert np.array_equal(back.blade.chord, d.chord)
    assert np.array_equal(back.blade.twist_deg, d.twist_deg)
    # the same blends (the grid is found on the reference axis, to rounding)
    for got, want in zip(back.blade.airfoils, written["rotor"].blade.airfoils):
        assert [n for n, _ in got] == [n for n, _ in want]
        np.testing.assert_allclose([w for _, w in got], [w for _, w in want], atol=1e-12)
    doc = yaml.safe_load(written["path"].read_text())
    orig = yaml.safe_load(written["source"].read_text())
    assert doc.keys() == orig.keys()
    assert doc["components"]["tower"] == orig["components"]["tower"]
    assert doc["components"]["blade"]["structure"] == orig["components"]["blade"]["structure"]
    assert written["path"].read_text().startswith("# a test\n")


def test_toml_turbine_converted_from_windio_finds_its_source():
    if not windio_available():
        pytest.skip("windIO not installed")
    rotor = turbine_mod.load_turbine(REPO / "problems" / "turbines" / "IEA-15-240-RWT.toml")
    assert windio_source(rotor) == turbine_mod.windio_example_path("IEA-15-240-RWT")


@pytest.mark.slow
def test_windio_validator_accepts_the_written_turbine(written, tmp_path):
    validate_windio(written["path"])
    bad = yaml.safe_load(written["path"].read_text())
    bad["components"]["blade"]["outer_shape"]["chord"]["grid"] = "not a grid"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(InputError, match="windIO schema"):
        validate_windio(path)
