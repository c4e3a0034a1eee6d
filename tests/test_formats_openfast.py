"""OpenFAST in and out (:mod:`rotoropt.formats.openfast`, :mod:`rotoropt.formats.openfast_writer`).

* Every rotor written as an AeroDyn 15 set (primary + blade + one polar per
  distinct station polar + ElastoDyn rotor lines) reads back with the same C_P:
  the bundled IEA-15 (thickness blends), the same with Snel's stall delay (the
  3-D correction is in the written tables), and the IEA-15 OpenFAST deck.
* The primary-file reader resolves ``ADBlFile(1)`` and ``AFNames`` relative to
  the primary file, takes the rotor from ElastoDyn (found beside it, or named by
  an ``.fst``), converts ElastoDyn's signs and gives the same rotor as a TOML
  file listing the same blade and polar files.
* Clear errors: no ElastoDyn file, a blade file given as the turbine, BlAFID
  beyond NumAFfiles.
"""

from __future__ import annotations

import dataclasses
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, shared_path

from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.bemt import Closure
from rotoropt.errors import InputError
from rotoropt.formats.openfast import find_elastodyn, read_aerodyn_primary
from rotoropt.formats.openfast_writer import station_polar_tables, write_openfast_set
from rotoropt.formats.turbine import load_turbine
from rotoropt.polars.options import PolarOptions

IEA15_TOML = REPO / "problems" / "turbines" / "IEA-15-240-RWT.toml"
POINTS = ((7.0, 5.5, 0.0), (10.6, 7.56, 0.0), (18.0, 7.56, 14.0))


def _cps(rotor, options=None):
    model = BEMTModel(rotor, options)
    out = model.solve_many(*np.array(POINTS).T)
    assert out.converged.all()
    return out.cp


def test_bundled_rotor_round_trips_through_aerodyn(tmp_path):
    rotor = load_turbine(IEA15_TOML)
    assert any(len(st) > 1 for st in rotor.blade.airfoils)  # blended stations
    files = write_openfast_set(rotor, tmp_path)
    assert files.primary.name == "IEA-15-240-RWT_AeroDyn15.dat"
    # blended stations differ from one another: far more polars than the 8 airfoils
    assert len(files.airfoils) > len(rotor.airfoils)
    back = load_turbine(files.primary)
    assert back.n_blades == rotor.n_blades
    for key in ("hub_radius", "tip_radius", "precone_deg", "tilt_deg", "hub_height"):
        assert getattr(back, key) == pytest.approx(getattr(rotor, key), rel=1e-15), key
    assert back.environment.rho == rotor.environment.rho
    assert back.environment.mu == pytest.approx(rotor.environment.mu, rel=1e-15)
    np.testing.assert_allclose(back.blade.span, rotor.blade.span, rtol=1e-15)
    assert np.array_equal(back.blade.chord, rotor.blade.chord)
    # the station t/c travels as RelThickness (the cascade correction uses it)
    assert np.array_equal(back.blade.relative_thickness, rotor.blade.relative_thickness)
    np.testing.assert_allclose(_cps(back), _cps(rotor), rtol=0, atol=1e-6)
    cascade = AnalysisOptions(closure=Closure(cascade=True))
    np.testing.assert_allclose(_cps(back, cascade), _cps(rotor, cascade), rtol=0, atol=1e-6)
    # the thickness blend is kept: the nearest-airfoil rotor differs by far more
    nearest = load_turbine(IEA15_TOML, airfoil_blend="nearest")
    assert np.max(np.abs(_cps(nearest) - _cps(rotor))) > 1e-4


@pytest.mark.slow
def test_stall_delay_is_written_into_the_tables(tmp_path):
    rotor = load_turbine(IEA15_TOML)
    from rotoropt.polars.stall_delay import Snel

    opts = PolarOptions(stall_delay=Snel())
    files = write_openfast_set(rotor, tmp_path, options=opts)
    back = load_turbine(files.primary)
    # read back with no correction: the written tables already carry it (Snel follows c/r
    # only, so its tables at the design TSR are the operating-point correction)
    with_delay = _cps(rotor, AnalysisOptions(polars=opts))
    np.testing.assert_allclose(_cps(back), with_delay, rtol=0, atol=1e-6)
    pre = dataclasses.replace(opts, stall_delay_form="preprocessed")
    np.testing.assert_allclose(_cps(rotor, AnalysisOptions(polars=pre)), with_delay, rtol=0,
                               atol=1e-6)
    assert np.max(np.abs(with_delay - _cps(rotor))) > 1e-5  # the correction matters here
    text = files.airfoils[-1].read_text()
    assert "stall delay Snel" in text and "do not apply them again" in text


def test_station_polars_shared_by_equal_stations(tmp_path):
    rotor = load_turbine(IEA15_TOML)
    tables = station_polar_tables(rotor)
    used = sorted(j for t in tables for j in t.stations)
    assert used == list(range(rotor.blade.n_stations))
    # blended stations get their own polar; the pure FFA-W3-211 tip stations share one
    assert len(tables) < rotor.blade.n_stations
    shared = [t for t in tables if len(t.stations) > 1]
    assert [t.label for t in shared] == ["FFA-W3-211"]
    assert all(len(rotor.blade.airfoils[j]) == 1 for j in shared[0].stations)
    # α nodes cover the full circle, so AeroDyn and the reader need no extrapolation
    assert tables[0].alpha_deg[0] == -180.0 and tables[0].alpha_deg[-1] == 180.0


# ----------------------------------------------------------------- the IEA-15 OpenFAST deck


def _deck(tmp_path: Path, *, elastodyn: bool = True, fst: bool = False) -> Path:
    """A primary file in tmp naming the shared IEA-15 blade and polar files, + ElastoDyn."""
    blade = shared_path("iea15-openfast", "IEA-15-240-RWT_AeroDyn15_blade.dat")
    polars = sorted((blade.parent / "Airfoils").glob("*_Polar_*.dat"))
    assert len(polars) == 50
    rel = [os.path.relpath(p, tmp_path) for p in polars]
    lines = [
        "------- AERODYN v15 for OpenFAST INPUT FILE ------",
        "IEA-15 deck for a test",
        "======  General Options  ======",
        "1   WakeMod   - BEMT",
        "======  Environmental Conditions  ======",
        "1.225   AirDens   - Air density (kg/m^3)",
        "1.464e-05   KinVisc   - Kinematic viscosity (m^2/s)",
        "======  BEMT  ======",
        "True   TipLoss   - Prandtl tip loss",
        "True   HubLoss   - Prandtl hub loss",
        "True   AIDrag    - drag in axial induction",
        "======  Airfoil Information  ======",
        "1   AFTabMod   - first table",
        "1   InCol_Alfa  - alpha column",
        "2   InCol_Cl    - cl column",
        "3   InCol_Cd    - cd column",
        "4   InCol_Cm    - cm column",
        "0   InCol_Cpmin - no Cpmin",
        "50   NumAFfiles   - Number of airfoil files used (-)",
        f'"{rel[0]}"    AFNames   - Airfoil file names (NumAFfiles lines) (quoted strings)',
        *[f'"{r}"' for r in rel[1:]],
        "======  Rotor/Blade Properties  ======",
        "True   UseBlCm   - pitching moment",
        f'"{os.path.relpath(blade, tmp_path)}"   ADBlFile(1)   - blade 1',
        f'"{os.path.relpath(blade, tmp_path)}"   ADBlFile(2)   - blade 2',
        f'"{os.path.relpath(blade, tmp_path)}"   ADBlFile(3)   - blade 3',
        "======  Outputs  ======",
        "              OutList   - outputs",
        '"RtAeroCp"',
        "END",
    ]
    primary = tmp_path / "IEA-15-240-RWT_AeroDyn15.dat"
    primary.write_text("\n".join(lines) + "\n")
    if elastodyn:
        (tmp_path / "IEA-15-240-RWT_ElastoDyn.dat").write_text(textwrap.dedent("""\
            ------- ELASTODYN v1.03.* INPUT FILE -------------------------------------------
            IEA 15 MW offshore reference model (rotor lines only, for a test)
            ---------------------- TURBINE CONFIGURATION -----------------------------------
                      3   NumBl       - Number of blades (-)
              120.96999   TipRad      - The distance from the rotor apex to the blade tip (meters)
                   3.97   HubRad      - The distance from the rotor apex to the blade root (meters)
                     -4   PreCone(1)  - Blade 1 cone angle (degrees)
                     -4   PreCone(2)  - Blade 2 cone angle (degrees)
                     -4   PreCone(3)  - Blade 3 cone angle (degrees)
              -12.0313   OverHang    - Distance from yaw axis to rotor apex (meters)
                     -6   ShftTilt    - Rotor shaft tilt angle (degrees)
                  4.349   Twr2Shft    - Vertical distance from the tower-top to the rotor shaft (meters)
                 144.386   TowerHt     - Height of tower above ground level (meters)
            """))
    if fst:
        (tmp_path / "IEA-15-240-RWT.fst").write_text(textwrap.dedent("""\
            ------- OpenFAST INPUT FILE -------------------------------------------
            a test deck
                  1   CompElast   - ElastoDyn
                  2   CompAero    - AeroDyn 15
                1.2   AirDens     - air density
            "IEA-15-240-RWT_ElastoDyn.dat"    EDFile   - ElastoDyn input file
            "IEA-15-240-RWT_AeroDyn15.dat"    AeroFile - AeroDyn input file
            """))
    return primary


def _toml_twin(tmp_path: Path) -> Path:
    """The same deck as a rotoropt TOML file (the existing aerodyn_blade reader)."""
    blade = shared_path("iea15-openfast", "IEA-15-240-RWT_AeroDyn15_blade.dat")
    polars = sorted((blade.parent / "Airfoils").glob("*_Polar_*.dat"))
    text = textwrap.dedent(f"""\
        [rotor]
        blades = 3
        hub_radius = 3.97
        tip_radius = 120.96999
        openfast_precone_deg = -4.0
        openfast_shaft_tilt_deg = -6.0
        [environment]
        rho = 1.225
        mu = {1.225 * 1.464e-05!r}
        [blade]
        aerodyn_blade = "{blade.as_posix()}"
        airfoil_files = [{", ".join(f'"{p.as_posix()}"' for p in polars)}]
        """)
    path = tmp_path / "twin.toml"
    path.write_text(text)
    return path


@pytest.mark.shared
def test_primary_file_reads_the_openfast_deck(tmp_path):
    primary = _deck(tmp_path)
    assert find_elastodyn(primary) == tmp_path / "IEA-15-240-RWT_ElastoDyn.dat"
    rotor = load_turbine(primary)
    assert rotor.n_blades == 3 and rotor.hub_radius == 3.97 and rotor.tip_radius == 120.96999
    assert rotor.precone_deg == 4.0 and rotor.tilt_deg == 6.0  # ElastoDyn's signs flipped
    # HubHt = TowerHt + Twr2Shft + OverHang sin(ShftTilt), as ElastoDyn computes it
    assert rotor.hub_height == pytest.approx(144.386 + 4.349 - 12.0313 * np.sin(np.radians(-6)))
    assert rotor.environment.mu == pytest.approx(1.225 * 1.464e-05, rel=1e-15)
    assert rotor.blade.n_stations == 50 and len(rotor.airfoils) == 50
    assert rotor.info["aerodyn"]["AIDrag"] == "True"
    # a second deck's ElastoDyn file in the folder: the one named like the AeroDyn file wins
    (tmp_path / "other_ElastoDyn.dat").write_text("2 NumBl\n50.0 TipRad\n1.0 HubRad\n")
    assert find_elastodyn(primary) == tmp_path / "IEA-15-240-RWT_ElastoDyn.dat"
    twin = load_turbine(_toml_twin(tmp_path))
    assert np.array_equal(rotor.blade.span, twin.blade.span)
    assert rotor.blade.airfoils == twin.blade.airfoils
    for name, af in twin.airfoils.items():
        assert np.array_equal(rotor.airfoils[name].polars[0].cl, af.polars[0].cl)
    np.testing.assert_allclose(_cps(rotor), _cps(twin), rtol=0, atol=1e-12)


@pytest.mark.shared
def test_read_deck_round_trips_and_fst_names_the_files(tmp_path):
    deck = tmp_path / "deck"
    deck.mkdir()
    _deck(deck, fst=True)
    rotor = load_turbine(deck / "IEA-15-240-RWT.fst")
    assert rotor.environment.rho == 1.225  # the AeroDyn file's, not the .fst's 1.2
    assert rotor.name == "IEA-15-240-RWT"
    files = write_openfast_set(rotor, tmp_path / "out")
    back = load_turbine(files.primary)
    np.testing.assert_allclose(_cps(back), _cps(rotor), rtol=0, atol=1e-6)


@pytest.mark.shared
def test_missing_elastodyn_is_a_clear_error(tmp_path):
    primary = _deck(tmp_path, elastodyn=False)
    with pytest.raises(InputError, match="no ElastoDyn file found") as err:
        load_turbine(primary)
    assert str(primary) in str(err.value)
    for name in ("a_ElastoDyn.dat", "b_ElastoDyn.dat"):
        (tmp_path / name).write_text("3 NumBl\n100.0 TipRad\n2.0 HubRad\n")
    with pytest.raises(InputError, match="several ElastoDyn files .*a_ElastoDyn.dat"):
        load_turbine(primary)
    # and an explicit one is used
    ed = tmp_path / "elsewhere"
    ed.mkdir()
    (ed / "rotor.dat").write_text("3 NumBl\n100.0 TipRad\n2.0 HubRad\n")
    with pytest.raises(InputError, match="outside"):
        read_aerodyn_primary(primary, elastodyn=ed / "rotor.dat")  # the blade is longer


@pytest.mark.shared
def test_blade_file_as_turbine_and_too_few_airfoils(tmp_path):
    blade = shared_path("iea15-openfast", "IEA-15-240-RWT_AeroDyn15_blade.dat")
    with pytest.raises(InputError, match="blade file; give the primary file"):
        load_turbine(blade)
    primary = _deck(tmp_path)
    text = primary.read_text().replace("50   NumAFfiles", "3   NumAFfiles")
    lines = text.splitlines()
    first = next(i for i, ln in enumerate(lines) if "AFNames" in ln)
    del lines[first + 3:first + 50]
    primary.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="BlAFID up to 50 but NumAFfiles is 3"):
        load_turbine(primary)
