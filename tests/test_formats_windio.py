"""windIO v1/v2 reader: the IEA example turbines against their own YAML, a v1 fixture, errors.

The expected numbers come from the YAML files themselves, loaded here with
``yaml`` independently of the reader, so a change in the windIO package's
examples moves both sides.
"""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import yaml

from rotoropt.errors import InputError
from rotoropt.formats.windio import read_windio, windio_version

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _example(name: str) -> Path:
    spec = importlib.util.find_spec("windIO")
    if spec is None:
        pytest.skip("windIO not installed")
    path = Path(next(iter(spec.submodule_search_locations))) / "examples" / "turbine" / name
    if not path.is_file():
        pytest.skip(f"windIO has no {name}")
    return path


@pytest.fixture(scope="module")
def iea15_path() -> Path:
    return _example("IEA-15-240-RWT.yaml")


@pytest.fixture(scope="module")
def iea15_yaml(iea15_path) -> dict:
    with open(iea15_path, encoding="utf-8") as f:
        return yaml.load(f, Loader=_LOADER)


@pytest.fixture(scope="module")
def iea15(iea15_path):
    return read_windio(iea15_path)


def _write(tmp_path: Path, data: dict, name: str = "turbine.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- IEA turbines (v2)


@pytest.mark.parametrize("name", ["IEA-15-240-RWT.yaml", "IEA-22-280-RWT.yaml"])
def test_iea_stations_are_the_chord_grid_with_span_hub_radius_plus_z(name):
    path = _example(name)
    with open(path, encoding="utf-8") as f:
        doc = yaml.load(f, Loader=_LOADER)
    rotor = read_windio(path)
    shape = doc["components"]["blade"]["outer_shape"]
    z = doc["components"]["blade"]["reference_axis"]["z"]
    hub_r = doc["components"]["hub"]["diameter"] / 2
    assert doc["windIO_version"].startswith("2") and windio_version(doc) == 2
    assert rotor.blade.n_stations == len(shape["chord"]["grid"])
    np.testing.assert_array_equal(rotor.blade.chord, shape["chord"]["values"])
    assert rotor.hub_radius == hub_r
    assert rotor.blade.span[0] == hub_r
    # Tip = hub radius + z at the tip (CCBlade/WISDEM r = Rhub + z), not the arc length.
    assert rotor.tip_radius == pytest.approx(hub_r + z["values"][-1], abs=1e-12)
    assert rotor.blade.span[-1] == pytest.approx(rotor.tip_radius, abs=1e-12)
    arc = rotor.info["reference_axis_arc_length"]
    assert arc > z["values"][-1] + 0.1  # prebend makes the axis longer than z
    assert rotor.n_blades == doc["assembly"]["number_of_blades"]
    assert rotor.hub_height == doc["assembly"]["hub_height"]


def test_iea15_tip_radius_is_the_aerodyn_blade_length_and_its_cosine_the_file_diameter(iea15):
    # 120.97 m is R_hub + blade length along z (what the OpenFAST model uses);
    # the assembly's 241.35 m diameter is 2 R cos(cone), the schema's definition.
    assert iea15.tip_radius == pytest.approx(3.97 + 117.0, abs=1e-12)
    assert iea15.tip_radius * np.cos(iea15.precone) == pytest.approx(241.35064632 / 2,
                                                                      abs=1e-6)
    assert iea15.info["rotor_diameter"] == 241.35064632
    # the swept disc of every coefficient adds the prebend's share (CCBlade's rotorR):
    # R cos(cone) + precurve_tip sin(cone), the 4 m upwind prebend takes 0.28 m off
    assert iea15.rotor_radius == pytest.approx(
        241.35064632 / 2 + iea15.blade.precurve[-1] * np.sin(iea15.precone), abs=1e-6)
    assert iea15.blade.precurve[-1] == pytest.approx(-4.0)


def test_iea22_file_diameter_omits_the_cone_cosine():
    # What the real file exposed: IEA-22's rotor_diameter (284 m) is 2 (R_hub + z_tip),
    # without the cos(precone) its schema's definition asks for.
    rotor = read_windio(_example("IEA-22-280-RWT.yaml"))
    assert rotor.tip_radius == pytest.approx(4.2 + 137.8, abs=1e-9)
    assert 2 * rotor.tip_radius == pytest.approx(rotor.info["rotor_diameter"], abs=1e-9)
    assert 2 * rotor.rotor_radius < rotor.info["rotor_diameter"] - 0.5


def test_iea15_twist_in_degrees_at_the_twist_grid_points(iea15, iea15_yaml):
    twist = iea15_yaml["components"]["blade"]["outer_shape"]["twist"]
    grid = np.asarray(iea15.info["station_grid"])
    for g, v in zip(twist["grid"], twist["values"]):
        k = np.flatnonzero(grid == g)
        if k.size:
            assert iea15.blade.twist_deg[k[0]] == v
    assert iea15.blade.twist_deg[0] == pytest.approx(15.5946, abs=1e-4)  # degrees, not radians


def test_iea15_signs_precone_tilt_precurve(iea15, iea15_yaml):
    comp = iea15_yaml["components"]
    # Upwind rotor: CCBlade's precone and tilt are windIO's cone_angle and uptilt.
    assert iea15.precone_deg == comp["hub"]["cone_angle"] == 4.0
    assert iea15.tilt_deg == comp["drivetrain"]["outer_shape"]["uptilt"] == 6.0
    # Prebend toward the upwind side: x (and BlCrvAC) negative at the tip.
    assert iea15.blade.precurve[-1] == comp["blade"]["reference_axis"]["x"]["values"][-1] == -4.0
    np.testing.assert_array_equal(iea15.blade.presweep, 0.0)


@pytest.mark.parametrize("name", ["IEA-15-240-RWT.yaml", "IEA-22-280-RWT.yaml"])
def test_iea_airfoils_and_polars_as_many_as_the_file_defines(name):
    path = _example(name)
    with open(path, encoding="utf-8") as f:
        doc = yaml.load(f, Loader=_LOADER)
    rotor = read_windio(path)
    used = {a["name"] for a in doc["components"]["blade"]["outer_shape"]["airfoils"]}
    assert set(rotor.airfoils) == used
    by_name = {a["name"]: a for a in doc["airfoils"]}
    for nm, af in rotor.airfoils.items():
        sets = [p for p in by_name[nm]["polars"] if p["configuration"] == "default"]
        assert len(sets) == 1
        res = sorted(r["re"] for r in sets[0]["re_sets"])
        assert list(af.reynolds) == res
        assert af.relative_thickness == by_name[nm]["rthick"]


def test_iea15_polar_values_are_the_yaml_values(iea15, iea15_yaml):
    entry = next(a for a in iea15_yaml["airfoils"] if a["name"] == "FFA-W3-301")
    table = entry["polars"][0]["re_sets"][0]
    polar = iea15.airfoils["FFA-W3-301"].polars[0]
    np.testing.assert_array_equal(polar.alpha_deg, table["cl"]["grid"])
    np.testing.assert_array_equal(polar.cl, table["cl"]["values"])
    np.testing.assert_array_equal(polar.cd, table["cd"]["values"])
    np.testing.assert_array_equal(polar.cm, table["cm"]["values"])
    assert polar.re == table["re"]


def test_two_point_circular_polar_is_refined_without_changing_values(iea15):
    polar = iea15.airfoils["circular"].polars[0]
    assert polar.alpha_deg.size >= 4
    assert polar.alpha_deg[0] == -180.0 and polar.alpha_deg[-1] == 180.0
    np.testing.assert_array_equal(polar.cd, 0.35)
    assert any("refined" in n for n in iea15.info["notes"])


def test_station_weights_reproduce_station_thickness(iea15, iea15_yaml):
    tc = {a["name"]: a["rthick"] for a in iea15_yaml["airfoils"]}
    positions = iea15_yaml["components"]["blade"]["outer_shape"]["airfoils"]
    pos = sorted((a["spanwise_position"], a["name"]) for a in positions)
    blended = 0
    for g, t, st in zip(iea15.info["station_grid"], iea15.blade.relative_thickness,
                        iea15.blade.airfoils):
        assert sum(w for _, w in st) == pytest.approx(1.0, abs=1e-12)
        if len(st) == 2:
            blended += 1
            (na, wa), (nb, wb) = st
            # The two airfoils are the neighbouring positions around the station ...
            k = max(i for i, (p, _) in enumerate(pos) if p <= g)
            assert (na, nb) == (pos[k][1], pos[k + 1][1])
            # ... and the weights give back the station's relative thickness.
            assert wa * tc[na] + wb * tc[nb] == pytest.approx(t, abs=1e-9)
    assert blended > 30


def test_nearest_blend_keeps_the_larger_weight(iea15_path, iea15):
    nearest = read_windio(iea15_path, airfoil_blend="nearest")
    for st_near, st in zip(nearest.blade.airfoils, iea15.blade.airfoils):
        assert len(st_near) == 1
        assert st_near[0][0] == max(st, key=lambda x: x[1])[0]


def test_resampled_blade_keeps_root_and_tip(iea15_path, iea15):
    rotor = read_windio(iea15_path, n_stations=20)
    assert rotor.blade.n_stations == 20
    assert rotor.blade.span[0] == iea15.hub_radius
    assert rotor.blade.span[-1] == pytest.approx(iea15.tip_radius, abs=1e-12)
    # Between the file's points the chord is interpolated, not extrapolated.
    assert np.all(rotor.blade.chord <= iea15.blade.chord.max() + 1e-12)
    assert np.all(rotor.blade.chord >= iea15.blade.chord.min() - 1e-12)


@pytest.mark.parametrize("bad", [1, 0, 2.5, True, "10"])
def test_bad_n_stations_is_refused(iea15_path, bad):
    with pytest.raises(InputError, match="n_stations"):
        read_windio(iea15_path, n_stations=bad)


# --------------------------------------------------------------------------- windIO v1 fixture


def _v1_document() -> dict:
    """A small windIO v1 turbine: angles in radians, two airfoils, environment."""
    alpha_rad = np.radians([-180.0, -10.0, 0.0, 10.0, 180.0]).tolist()

    def polar(cl0: float) -> dict:
        return {
            "configuration": "Default",
            "re": 3.0e6,
            "c_l": {"grid": alpha_rad, "values": [0.0, cl0 - 1.1, cl0, cl0 + 1.1, 0.0]},
            "c_d": {"grid": alpha_rad, "values": [0.02, 0.02, 0.01, 0.02, 0.02]},
            "c_m": {"grid": alpha_rad, "values": [0.0, 0.0, -0.05, 0.0, 0.0]},
        }

    grid = [0.0, 0.25, 0.5, 0.75, 1.0]
    return {
        "name": "v1 test rotor",
        "assembly": {"number_of_blades": 3, "hub_height": 90.0, "rotor_orientation": "upwind",
                     "rated_power": 5.0e6},
        "components": {
            "blade": {"outer_shape_bem": {
                "airfoil_position": {"grid": [0.0, 1.0], "labels": ["thick", "thin"]},
                "chord": {"grid": grid, "values": [3.5, 4.5, 3.5, 2.5, 1.5]},
                "twist": {"grid": grid, "values": np.radians([13.3, 10.0, 5.0, 2.0, 0.1])
                          .tolist()},
                "pitch_axis": {"grid": [0.0, 1.0], "values": [0.5, 0.25]},
                "reference_axis": {
                    "x": {"grid": grid, "values": [0.0, 0.0, -0.5, -1.0, -2.0]},
                    "y": {"grid": [0.0, 1.0], "values": [0.0, 0.0]},
                    "z": {"grid": grid, "values": [0.0, 15.0, 30.0, 45.0, 60.0]},
                },
            }},
            "hub": {"diameter": 3.0, "cone_angle": float(np.radians(2.5))},
            "nacelle": {"drivetrain": {"uptilt": float(np.radians(5.0))}},
        },
        "airfoils": [
            {"name": "thick", "relative_thickness": 0.40, "polars": [polar(0.3)]},
            {"name": "thin", "relative_thickness": 0.18, "polars": [polar(0.5)]},
            {"name": "unused", "relative_thickness": 0.30, "polars": [{"configuration": "x"}]},
        ],
        "environment": {"air_density": 1.2, "air_dyn_viscosity": 1.8e-5, "shear_exp": 0.12},
    }


def test_v1_radians_become_degrees(tmp_path):
    doc = _v1_document()
    rotor = read_windio(_write(tmp_path, doc))
    assert rotor.info["windio_version"].startswith("1")
    np.testing.assert_allclose(rotor.blade.twist_deg, [13.3, 10.0, 5.0, 2.0, 0.1], atol=1e-12)
    assert rotor.precone_deg == pytest.approx(2.5, abs=1e-12)
    assert rotor.tilt_deg == pytest.approx(5.0, abs=1e-12)
    polar = rotor.airfoils["thin"].polars[0]
    np.testing.assert_allclose(polar.alpha_deg, [-180.0, -10.0, 0.0, 10.0, 180.0], atol=1e-12)
    assert polar.re == 3.0e6
    np.testing.assert_allclose(rotor.blade.span, 1.5 + np.array([0, 15, 30, 45, 60.0]))
    assert rotor.tip_radius == 61.5
    np.testing.assert_array_equal(rotor.blade.precurve, [0.0, 0.0, -0.5, -1.0, -2.0])
    env = rotor.environment
    assert (env.rho, env.mu, env.shear_exponent) == (1.2, 1.8e-5, 0.12)
    assert rotor.info["rated_power"] == 5.0e6
    # The airfoil nobody uses (with a broken polar) is not read.
    assert set(rotor.airfoils) == {"thick", "thin"}


def test_v1_station_thickness_interpolates_the_airfoils(tmp_path):
    rotor = read_windio(_write(tmp_path, _v1_document()))
    tc = rotor.blade.relative_thickness
    assert tc[0] == 0.40 and tc[-1] == 0.18
    mid = dict(rotor.blade.airfoils[2])
    assert mid["thick"] * 0.40 + mid["thin"] * 0.18 == pytest.approx(tc[2], abs=1e-12)


def test_v1_downwind_rotor_flips_cone_and_tilt(tmp_path):
    doc = _v1_document()
    doc["assembly"]["rotor_orientation"] = "Downwind"
    rotor = read_windio(_write(tmp_path, doc))
    assert rotor.precone_deg == pytest.approx(-2.5, abs=1e-12)
    assert rotor.tilt_deg == pytest.approx(-5.0, abs=1e-12)


def test_v1_twist_written_in_degrees_is_refused(tmp_path):
    doc = _v1_document()
    doc["components"]["blade"]["outer_shape_bem"]["twist"]["values"] = [13.3, 10, 5, 2, 0.1]
    path = _write(tmp_path, doc)
    with pytest.raises(InputError, match="radians") as err:
        read_windio(path)
    assert "turbine.yaml" in str(err.value)
    assert "components.blade.outer_shape_bem.twist.values" in str(err.value)


# --------------------------------------------------------------------------- errors (v2)


def _iea15_variant(iea15_yaml, tmp_path: Path, change) -> Path:
    doc = copy.deepcopy(iea15_yaml)
    change(doc)
    return _write(tmp_path, doc, "broken-iea15.yaml")


def _error(path: Path) -> str:
    with pytest.raises(InputError) as err:
        read_windio(path)
    text = str(err.value)
    assert path.name in text
    return text


def test_missing_chord_names_the_key_path(iea15_yaml, tmp_path):
    path = _iea15_variant(iea15_yaml, tmp_path,
                          lambda d: d["components"]["blade"]["outer_shape"].pop("chord"))
    text = _error(path)
    assert "components.blade.outer_shape.chord" in text and "missing" in text


def test_non_numeric_chord_names_the_entry(iea15_yaml, tmp_path):
    def change(d):
        d["components"]["blade"]["outer_shape"]["chord"]["values"][3] = "wide"

    text = _error(_iea15_variant(iea15_yaml, tmp_path, change))
    assert "components.blade.outer_shape.chord.values[3]" in text and "'wide'" in text


def test_zero_chord_is_refused(iea15_yaml, tmp_path):
    def change(d):
        d["components"]["blade"]["outer_shape"]["chord"]["values"][5] = 0.0

    text = _error(_iea15_variant(iea15_yaml, tmp_path, change))
    assert "chord.values[5]" in text and "> 0" in text


def test_unknown_airfoil_name_names_the_position(iea15_yaml, tmp_path):
    def change(d):
        d["components"]["blade"]["outer_shape"]["airfoils"][4]["name"] = "FFA-W3-999"

    text = _error(_iea15_variant(iea15_yaml, tmp_path, change))
    assert "components.blade.outer_shape.airfoils[4].name" in text
    assert "FFA-W3-999" in text and "FFA-W3-301" in text  # the known names are listed


def test_missing_hub_diameter_names_the_key(iea15_yaml, tmp_path):
    path = _iea15_variant(iea15_yaml, tmp_path, lambda d: d["components"]["hub"].pop("diameter"))
    assert "components.hub.diameter" in _error(path)


def test_negative_drag_in_a_polar_names_the_table(iea15_yaml, tmp_path):
    def change(d):
        af = next(a for a in d["airfoils"] if a["name"] == "FFA-W3-241")
        af["polars"][0]["re_sets"][0]["cd"]["values"][10] = -0.01

    text = _error(_iea15_variant(iea15_yaml, tmp_path, change))
    assert "polars[0].re_sets[0]" in text and "FFA-W3-241" in text and "cd" in text


def test_invalid_yaml_gives_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("windIO_version: '2.0'\ncomponents:\n  blade: [1, 2\n", encoding="utf-8")
    with pytest.raises(InputError, match="not valid YAML") as err:
        read_windio(path)
    assert "bad.yaml" in str(err.value) and "line" in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_windio(tmp_path / "nope.yaml")
