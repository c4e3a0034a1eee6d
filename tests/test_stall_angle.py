"""The stall angle: the angle of maximum C_L in the attached range, with window and override."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_path
from rotors import synthetic_rotor, thin_airfoil_polar

from rotoropt.errors import InputError
from rotoropt.formats.aerodyn_polar import read_aerodyn_polar
from rotoropt.polars.fit import STALL_SEARCH_DEG, SplineTable
from rotoropt.polars.options import PolarOptions
from rotoropt.sections import polar_options_from_table, station_polars


@pytest.mark.shared
def test_s809_stall_angle_is_its_maximum_lift_not_the_first_peak():
    polar = read_aerodyn_polar(shared_path("phase6", "S809.dat")).polars[0]
    fit = SplineTable.from_polar(polar)
    a = np.degrees(fit.alpha_stall[0])
    # S809 (OSU, Re 0.75 M): a first local C_L maximum near 7.2 deg, C_L,max 1.009 near 14.3 deg
    assert 13.5 < a < 14.8
    grid = np.radians(np.linspace(*STALL_SEARCH_DEG, 3001))
    cl = fit.cl(grid, np.zeros(grid.size, int))
    assert fit.cl(np.radians([a]), np.array([0]))[0] == pytest.approx(cl.max(), abs=1e-6)
    # a narrower window moves it inside the window
    import dataclasses

    early = dataclasses.replace(fit, stall_search_deg=(0.0, 8.0), alpha_stall=None)
    assert np.degrees(early.alpha_stall[0]) <= 8.0


def test_window_and_per_airfoil_override_from_a_polars_table():
    rotor = synthetic_rotor(n_stations=6, polar=thin_airfoil_polar(stall_deg=14.0))
    base = station_polars(rotor)
    grid = np.radians(np.linspace(0.0, 30.0, 6001))
    cl = base.cl(grid, np.zeros(grid.size, int))
    assert np.degrees(base.alpha_stall[0]) == pytest.approx(np.degrees(grid[np.argmax(cl)]),
                                                           abs=0.01)
    opts = polar_options_from_table({"stall_angle_deg": {"thin": 11.0},
                                     "stall_search_deg": [0.0, 20.0]})
    assert opts.stall_angle_deg == (("thin", 11.0),) and opts.stall_search_deg == (0.0, 20.0)
    over = station_polars(rotor, opts)
    np.testing.assert_allclose(np.degrees(over.alpha_stall), 11.0)
    win = station_polars(rotor, PolarOptions(stall_search_deg=(0.0, 8.0)))
    np.testing.assert_allclose(np.degrees(win.alpha_stall), 8.0, atol=1e-9)
    with pytest.raises(InputError, match="no airfoil 'nope'"):
        station_polars(rotor, PolarOptions(stall_angle_deg=(("nope", 10.0),)))
    with pytest.raises(InputError, match="stall_search_deg"):
        PolarOptions(stall_search_deg=(20.0, 10.0))
