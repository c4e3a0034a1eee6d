"""TOML turbine files, name resolution and the bundled turbines.

Every error test checks that the message names the TOML file and the key.
"""

from __future__ import annotations

import csv
import dataclasses
import filecmp
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, shared_path

from rotoropt.bundle import write_bundled_turbine
from rotoropt.errors import InputError
from rotoropt.formats.turbine import list_bundled_turbines, load_turbine, resolve_turbine
from rotoropt.formats.turbine_toml import read_turbine_toml
from rotoropt.formats.windio import read_windio
from rotoropt.formats.windio_examples import REPOSITORY_DATA
from rotoropt.rotor import Environment

NREL_AIRFOILS = ["Cylinder1", "Cylinder2", "DU40_A17", "DU35_A17", "DU30_A17", "DU25_A17",
                 "DU21_A17", "NACA64_A17"]  # BlAFID order of the OpenFAST 5-MW model


def _q(path: Path) -> str:
    """A TOML literal string (no escapes) for a path computed at test time."""
    return "'" + path.as_posix() + "'"


def _nrel_toml(tmp_path: Path, rotor_extra: str = "precone_deg = 2.5\ntilt_deg = 5.0") -> Path:
    blade = shared_path("nrel5mw", "NRELOffshrBsline5MW_AeroDyn_blade.dat")
    folder = shared_path("nrel5mw", "5MW_AFFiles")
    files = ", ".join(_q(folder / f"{n}.dat") for n in NREL_AIRFOILS)
    text = f"""
name = "NREL 5-MW"
[rotor]
blades = 3
hub_radius = 1.5
tip_radius = 63.0
{rotor_extra}
hub_height = 90.0
[environment]
rho = 1.225
mu = 1.81206e-5
[blade]
aerodyn_blade = {_q(blade)}
airfoil_files = [{files}]
"""
    path = tmp_path / "nrel5mw.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_nrel5mw_from_aerodyn_blade_file(tmp_path):
    rotor = load_turbine(_nrel_toml(tmp_path))
    nodes_csv = shared_path("nrel5mw", "blade_ad15_nodes.csv")
    with open(nodes_csv, newline="", encoding="utf-8") as f:
        nodes = list(csv.DictReader(f))
    assert rotor.name == "NREL 5-MW"
    assert rotor.blade.n_stations == len(nodes) == 19
    np.testing.assert_allclose(rotor.blade.span, [float(r["r"]) for r in nodes], atol=1e-4)
    np.testing.assert_allclose(rotor.blade.chord, [float(r["chord"]) for r in nodes])
    np.testing.assert_allclose(rotor.blade.twist_deg, [float(r["twist_deg"]) for r in nodes])
    assert [st[0][0] for st in rotor.blade.airfoils] == \
        [Path(r["airfoil_file"]).stem for r in nodes]
    assert (rotor.n_blades, rotor.hub_radius, rotor.tip_radius) == (3, 1.5, 63.0)
    assert (rotor.precone_deg, rotor.tilt_deg, rotor.hub_height) == (2.5, 5.0, 90.0)
    assert rotor.environment.rho == 1.225 and rotor.environment.shear_exponent == 0.0
    assert set(rotor.airfoils) == set(NREL_AIRFOILS)
    assert all(af.reynolds == (1.0e6,) for af in rotor.airfoils.values())
    # BlCrvAC is taken as precurve with its sign (AeroDyn: positive downwind).
    assert rotor.blade.precurve[4] == pytest.approx(-1.0909141e-01)
    assert rotor.blade.presweep[4] == pytest.approx(-4.6120149e-01)


def test_openfast_signs_are_negated(tmp_path):
    extra = "openfast_precone_deg = -2.5\nopenfast_shaft_tilt_deg = -5.0"
    rotor = load_turbine(_nrel_toml(tmp_path, extra))
    assert (rotor.precone_deg, rotor.tilt_deg) == (2.5, 5.0)


def test_precone_given_twice_is_refused(tmp_path):
    path = _nrel_toml(tmp_path, "precone_deg = 2.5\nopenfast_precone_deg = -2.5")
    text = _error(path)
    assert "rotor.openfast_precone_deg" in text and "not both" in text


# --------------------------------------------------------------------------- inline stations

_POLAR = "alpha_deg, cl, cd, cm\n-180, 0, 0.02, 0\n-10, -0.8, 0.012, -0.05\n" \
         "0, {cl0}, 0.008, -0.05\n10, 1.2, 0.015, -0.05\n180, 0, 0.02, 0\n"

_INLINE = """\
name = "inline rotor"
[rotor]
blades = 3
hub_radius = 2.0
tip_radius = 40.0
precone_deg = 3.0
[blade]
span = [2.0, 10.0, 25.0, 40.0]
chord = [2.0, 3.0, 2.0, 0.5]
twist_deg = [15.0, 10.0, 3.0, 0.0]
relative_thickness = [0.40, 0.33, 0.25, 0.21]
airfoil = ["thick", {thick = 0.6, thin = 0.4}, "thin", "thin"]
[[airfoils]]
name = "thick"
file = "polars/thick.csv"
relative_thickness = 0.40
[[airfoils]]
name = "thin"
file = "polars/thin.csv"
"""


def _inline(tmp_path: Path, text: str = _INLINE, *, replace: tuple[str, str] | None = None
            ) -> Path:
    (tmp_path / "polars").mkdir(exist_ok=True)
    (tmp_path / "polars" / "thick.csv").write_text(_POLAR.format(cl0=0.2), encoding="utf-8")
    (tmp_path / "polars" / "thin.csv").write_text(_POLAR.format(cl0=0.4), encoding="utf-8")
    if replace is not None:
        assert replace[0] in text, replace[0]
        text = text.replace(*replace)
    path = tmp_path / "inline.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _error(path: Path, **kwargs) -> str:
    with pytest.raises(InputError) as err:
        read_turbine_toml(path, **kwargs)
    text = str(err.value)
    assert path.name in text, text
    return text


def test_inline_stations_and_blend(tmp_path):
    rotor = read_turbine_toml(_inline(tmp_path))
    np.testing.assert_array_equal(rotor.blade.span, [2.0, 10.0, 25.0, 40.0])
    np.testing.assert_array_equal(rotor.blade.twist_deg, [15.0, 10.0, 3.0, 0.0])
    assert rotor.blade.airfoils[1] == (("thick", 0.6), ("thin", 0.4))
    assert rotor.airfoils["thick"].relative_thickness == 0.40
    assert rotor.airfoils["thin"].polars[0].cl[2] == 0.4
    assert rotor.precone_deg == 3.0 and rotor.tilt_deg == 0.0
    np.testing.assert_array_equal(rotor.blade.precurve, 0.0)
    nearest = read_turbine_toml(_inline(tmp_path), airfoil_blend="nearest")
    assert nearest.blade.airfoils[1] == (("thick", 1.0),)


def test_tip_radius_defaults_to_the_last_station(tmp_path):
    rotor = read_turbine_toml(_inline(tmp_path, replace=("tip_radius = 40.0\n", "")))
    assert rotor.tip_radius == 40.0


@pytest.mark.parametrize(
    "old, new, key",
    [
        ('name = "inline rotor"', 'name = "inline rotor"\ntip_radius = 40.0', "tip_radius"),
        ("tip_radius = 40.0", "tip_radious = 40.0", "rotor.tip_radious"),
        ("chord = [", "chords = [", "blade.chords"),
        ("[blade]", "[environment]\nair_density = 1.2\n[blade]", "environment.air_density"),
        ('file = "polars/thin.csv"', 'file = "polars/thin.csv"\nre = 1e6', "airfoils[1].re"),
    ],
)
def test_unknown_keys_are_refused(tmp_path, old, new, key):
    text = _error(_inline(tmp_path, replace=(old, new)))
    assert f"unknown key '{key}'" in text and "known:" in text


def test_unknown_rotor_key_lists_the_known_ones(tmp_path):
    text = _error(_inline(tmp_path, replace=("tip_radius = 40.0", "tip_radious = 40.0")))
    assert "tip_radius" in text.split("known:")[1]


@pytest.mark.parametrize(
    "old, new, key, value",
    [
        ("blades = 3", 'blades = "three"', "rotor.blades", "'three'"),
        ("blades = 3", "blades = 2.5", "rotor.blades", "2.5"),
        ("hub_radius = 2.0", 'hub_radius = "2.0"', "rotor.hub_radius", "'2.0'"),
        ("chord = [2.0, 3.0", 'chord = [2.0, "x"', "blade.chord[1]", "'x'"),
        ("precone_deg = 3.0", "precone_deg = true", "rotor.precone_deg", "True"),
        ("[blade]", "blade = 5\n[other]", "blade", "5"),
    ],
)
def test_wrong_types_name_key_and_value(tmp_path, old, new, key, value):
    if new.startswith("blade = 5"):
        # A [blade] that is not a table: rewrite the whole file around it.
        text = _error(_inline(tmp_path, text='blade = 5\n[rotor]\nblades = 3\nhub_radius = 1.0\n'))
    else:
        text = _error(_inline(tmp_path, replace=(old, new)))
    assert key in text and value in text


def test_missing_required_keys(tmp_path):
    assert "rotor.hub_radius" in _error(_inline(tmp_path, replace=("hub_radius = 2.0\n", "")))
    assert "rotor.blades" in _error(_inline(tmp_path, replace=("blades = 3\n", "")))
    assert "blade.twist_deg" in _error(_inline(
        tmp_path, replace=("twist_deg = [15.0, 10.0, 3.0, 0.0]\n", "")))
    text = _error(_inline(tmp_path, text="name = 'x'\n[blade]\nspan = [1.0, 2.0]\n"))
    assert "[rotor]" in text


def test_missing_files_name_the_key(tmp_path):
    text = _error(_inline(tmp_path, replace=("polars/thin.csv", "polars/thinner.csv")))
    assert "airfoils[1].file" in text and "thinner.csv" in text and "not found" in text
    path = tmp_path / "ad.toml"
    path.write_text("[rotor]\nblades = 3\nhub_radius = 1.5\n[blade]\n"
                    "aerodyn_blade = 'no_such_blade.dat'\nairfoil_files = ['a.dat']\n",
                    encoding="utf-8")
    text = _error(path)
    assert "blade.aerodyn_blade" in text and "no_such_blade.dat" in text


def test_zero_chord_is_refused(tmp_path):
    text = _error(_inline(tmp_path, replace=("chord = [2.0, 3.0", "chord = [2.0, 0.0")))
    assert "blade.chord" in text and "> 0" in text and "0.0" in text


def test_hub_radius_not_below_tip_radius(tmp_path):
    text = _error(_inline(tmp_path, replace=("hub_radius = 2.0", "hub_radius = 40.0")))
    assert "rotor.hub_radius" in text and "40.0" in text


def test_station_outside_hub_and_tip(tmp_path):
    text = _error(_inline(tmp_path, replace=("span = [2.0,", "span = [1.0,")))
    assert "blade.span" in text and "outside" in text and "1.0" in text
    text = _error(_inline(tmp_path, replace=("tip_radius = 40.0", "tip_radius = 39.0")))
    assert "blade.span" in text and "40.0" in text


def test_span_not_increasing(tmp_path):
    text = _error(_inline(tmp_path, replace=("10.0, 25.0, 40.0]", "25.0, 10.0, 40.0]")))
    assert "blade.span" in text and "strictly increasing" in text and "10.0" in text


def test_airfoil_no_polar_defines(tmp_path):
    text = _error(_inline(tmp_path, replace=('"thin", "thin"]', '"thin", "DU99"]')))
    assert "blade.airfoil[3]" in text and "DU99" in text and "no polar defines" in text


def test_blend_weights_must_sum_to_one(tmp_path):
    text = _error(_inline(tmp_path, replace=("thin = 0.4}", "thin = 0.5}")))
    assert "blade.airfoil[1]" in text and "sum to 1" in text


def test_station_count_mismatch(tmp_path):
    text = _error(_inline(tmp_path, replace=("0.25, 0.21]", "0.25]")))
    assert "blade.relative_thickness" in text and "3 values" in text


def test_inline_and_aerodyn_blade_cannot_be_mixed(tmp_path):
    text = _error(_inline(tmp_path, replace=("[blade]", "[blade]\naerodyn_blade = 'x.dat'")))
    assert "blade.span" in text and "aerodyn_blade" in text


def test_invalid_toml_gives_the_line(tmp_path):
    text = _error(_inline(tmp_path, replace=("blades = 3", "blades = = 3")))
    assert "not valid TOML" in text and "line 3" in text


def test_n_stations_is_refused_for_toml(tmp_path):
    with pytest.raises(InputError, match="n_stations"):
        load_turbine(_inline(tmp_path), n_stations=10)


# --------------------------------------------------------------------------- names and bundle


def test_bundled_names_are_case_insensitive_and_listed():
    names = list_bundled_turbines()
    assert "IEA-15-240-RWT" in names and "IEA-22-280-RWT" in names
    assert resolve_turbine("iea-15-240-rwt").name == "IEA-15-240-RWT.yaml"
    rotor = load_turbine("Iea-22-280-Rwt")
    assert rotor.tip_radius == pytest.approx(142.0)


def test_unknown_name_lists_the_known_names():
    with pytest.raises(InputError) as err:
        load_turbine("IEA-10-198-RWT")
    text = str(err.value)
    assert "IEA-10-198-RWT" in text and "IEA-15-240-RWT" in text and "IEA-22-280-RWT" in text


def test_unknown_file_type(tmp_path):
    path = tmp_path / "rotor.json"
    path.write_text("{}", encoding="utf-8")
    with pytest.raises(InputError, match="unknown turbine file type"):
        load_turbine(path)


def _assert_same_rotor(a, b):
    for f in ("span", "chord", "twist_deg", "precurve", "presweep", "relative_thickness"):
        np.testing.assert_array_equal(getattr(a.blade, f), getattr(b.blade, f), err_msg=f)
    assert a.blade.airfoils == b.blade.airfoils
    for f in ("n_blades", "hub_radius", "tip_radius", "precone_deg", "tilt_deg", "hub_height",
              "environment", "name"):
        assert getattr(a, f) == getattr(b, f), f
    assert set(a.airfoils) == set(b.airfoils)
    for name, af in a.airfoils.items():
        other = b.airfoils[name]
        assert af.relative_thickness == other.relative_thickness
        assert af.reynolds == other.reynolds
        for p, q in zip(af.polars, other.polars):
            for col in ("alpha_deg", "cl", "cd", "cm"):
                np.testing.assert_array_equal(getattr(p, col), getattr(q, col),
                                              err_msg=f"{name} {col}")


@pytest.mark.parametrize("name", ["IEA-15-240-RWT", "IEA-22-280-RWT"])
def test_bundled_toml_equals_the_windio_file(name):
    toml = REPO / "problems" / "turbines" / f"{name}.toml"
    assert toml.is_file(), "run `python -m rotoropt.bundle`"
    from_toml = load_turbine(f"problems/turbines/{name}.toml" if Path.cwd() == REPO else toml)
    windio = read_windio(resolve_turbine(name))
    extra = REPOSITORY_DATA.get(name)
    if extra is not None and extra.environment:
        # the windio example has no environment block: the converter writes the turbine
        # repository's (shear 0.12, rho, mu) and says so in the file
        env = Environment(**dict(extra.environment))
        assert windio.environment != env and from_toml.environment == env
        assert "shear_exp" in from_toml.info["environment_source"]
        windio = dataclasses.replace(windio, environment=env)
    _assert_same_rotor(windio, from_toml)
    assert from_toml.info["converted_from"].endswith(f"{name}.yaml")


def test_bundled_files_are_up_to_date(tmp_path):
    # Regenerating into a scratch copy of the layout must give the committed bytes:
    # a change to a reader or writer without rerunning the bundle command fails here.
    name = "IEA-15-240-RWT"
    written = write_bundled_turbine(name, tmp_path / "airfoils", tmp_path / "problems" / "turbines")
    for path in written:
        committed = REPO / path.relative_to(tmp_path)
        assert committed.is_file(), committed
        assert filecmp.cmp(path, committed, shallow=False), f"{committed} is stale"
    _assert_same_rotor(read_turbine_toml(written[-1]), load_turbine(name))
