"""From airfoils to station polars: blending, corrections chosen in the turbine file."""

from __future__ import annotations

import numpy as np
import pytest

from rotoropt.errors import InputError
from rotoropt.formats.turbine_toml import read_turbine_toml
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.stall_delay import DuSelig
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Blade, Rotor
from rotoropt.sections import polar_options_from_table, station_polars


def _airfoil(name, scale, full=True):
    a = np.arange(-180.0, 181.0, 2.0) if full else np.arange(-20.0, 26.0, 1.0)
    r = np.radians(a)
    cl = np.where(np.abs(a) <= 14, scale * 0.1 * a, 1.0 * np.sin(2 * r))
    cd = 0.01 + 1.2 * np.sin(r) ** 2
    return Airfoil(name, (Polar(a, cl, cd, re=3e6, source=name),))


def _rotor(stations, full=True):
    span = np.linspace(8.0, 40.0, len(stations))
    blade = Blade(span=span, chord=np.full(span.size, 2.0), twist_deg=np.zeros(span.size),
                  airfoils=stations)
    afs = {"thick": _airfoil("thick", 0.8, full), "thin": _airfoil("thin", 1.0, full)}
    return Rotor(n_blades=3, hub_radius=1.5, tip_radius=41.0, blade=blade, airfoils=afs)


def test_blended_station_is_the_weighted_mean_of_its_airfoils():
    rotor = _rotor([(("thick", 1.0),), (("thick", 0.25), ("thin", 0.75)), (("thin", 1.0),)])
    st = station_polars(rotor)
    a = np.radians(np.full(3, 6.0))
    cl = st.cl(a)
    assert cl[1] == pytest.approx(0.25 * cl[0] + 0.75 * cl[2], abs=1e-12)
    nearest = station_polars(rotor, PolarOptions(blend="nearest"))
    assert nearest.cl(a)[1] == pytest.approx(cl[2], abs=1e-12)


def test_short_tables_need_an_extrapolation():
    rotor = _rotor([(("thin", 1.0),)] * 3, full=False)
    with pytest.raises(InputError, match="no extrapolation"):
        station_polars(rotor, PolarOptions(extrapolation="none"))
    for method in ("viterna", "flat-plate"):
        st = station_polars(rotor, PolarOptions(extrapolation=method))
        a = np.radians(np.linspace(-180, 180, 721))
        cl, cd = st.evaluate(np.tile(a, (3, 1)).T)
        assert np.all(np.isfinite(cl)) and np.all(cd > 0)


def test_stall_delay_raises_inboard_lift_in_stall_and_leaves_attached_flow():
    rotor = _rotor([(("thin", 1.0),)] * 5)
    plain = station_polars(rotor)
    # the tables corrected once (correction3D's form); the operating-point form is tested
    # in test_stall_delay_operating_point.py
    delayed = station_polars(rotor, PolarOptions(stall_delay=DuSelig(),
                                                 stall_delay_form="preprocessed"))
    stalled = np.radians(np.full(5, 20.0))
    attached = np.radians(np.full(5, 2.0))
    gain = delayed.cl(stalled) - plain.cl(stalled)
    assert gain[0] > 0.05  # inboard, c/r = 0.25: strong augmentation
    assert gain[0] > gain[-1] >= -1e-9  # weaker outboard
    assert np.max(np.abs(delayed.cl(attached) - plain.cl(attached))) < 0.02


def test_polars_table_of_a_turbine_file_is_read_and_checked(tmp_path):
    opts = polar_options_from_table({"extrapolation": "flat-plate", "stall_delay": "snel",
                                     "smoothing": 0})
    assert opts.extrapolation == "flat-plate" and opts.stall_delay is not None
    with pytest.raises(InputError, match="polars.extrapolaton"):
        polar_options_from_table({"extrapolaton": "viterna"}, source="t.toml")
    with pytest.raises(InputError, match="polars.stall_delay"):
        polar_options_from_table({"stall_delay": "himmelskamp"}, source="t.toml")
    with pytest.raises(InputError, match="polars.smoothing"):
        polar_options_from_table({"smoothing": "lots"}, source="t.toml")

    csv = tmp_path / "af.csv"
    a = np.arange(-20.0, 26.0, 1.0)
    csv.write_text("alpha_deg,cl,cd\n" + "".join(f"{x},{0.1 * x},{0.01 + 1e-4 * x * x}\n"
                                                   for x in a))
    toml = tmp_path / "t.toml"
    toml.write_text(
        'name = "t"\n[rotor]\nblades = 3\nhub_radius = 1.0\ntip_radius = 20.0\n'
        '[blade]\nspan = [2.0, 10.0, 19.0]\nchord = [1.0, 1.0, 0.5]\ntwist_deg = [5.0, 2.0, 0.0]\n'
        'airfoil = ["af", "af", "af"]\n[[airfoils]]\nname = "af"\nfile = "af.csv"\n'
        '[polars]\nextrapolation = "flat-plate"\n')
    rotor = read_turbine_toml(toml)
    assert rotor.polar_options.extrapolation == "flat-plate"
    assert "polar_options" not in rotor.info and rotor.control is None  # typed fields, not info
    # the turbine file's options reach the analysis unless the analysis gives its own
    from rotoropt.analysis.operating import AnalysisOptions, BEMTModel

    assert BEMTModel(rotor).polar_options.extrapolation == "flat-plate"
    own = PolarOptions(extrapolation="viterna")
    assert BEMTModel(rotor, AnalysisOptions(polars=own)).polar_options is own
    toml.write_text(toml.read_text() + 'bogus = 1\n')
    with pytest.raises(InputError, match=r"t\.toml.*polars\.bogus"):
        read_turbine_toml(toml)


def test_bundled_turbine_carries_its_control_section_as_a_field():
    from rotoropt.formats.turbine import load_turbine

    rotor = load_turbine("IEA-15-240-RWT")
    assert rotor.control["rated_power"] == pytest.approx(15.0e6)
    assert "control" not in rotor.info
