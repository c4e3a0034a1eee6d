"""Tests of the rotational-augmentation (stall-delay) corrections."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_path
from rotors import read_aerodyn_rows

from rotoropt.errors import InputError
from rotoropt.polars.stall_delay import (
    DuSelig,
    NoStallDelay,
    RotatingStation,
    Snel,
    du_selig_correction,
    du_selig_factors,
    potential_lift_line,
    snel_correction,
)
from rotoropt.polars.table import Polar

SLOPE = 2.0 * np.pi
ALPHA0_DEG = -2.0


def stalled_polar() -> Polar:
    """Exactly linear lift (2π, α_0 = −2°) up to 10°, then a plateau and a drop.

    Drag has its minimum at −3°, below C_D(0), to exercise the ΔC_D ≥ 0 clip.
    """
    a = np.arange(-20.0, 90.0 + 1e-9, 1.0)
    lin = SLOPE * np.radians(a - ALPHA0_DEG)
    cl = np.where(a <= 10.0, lin, SLOPE * np.radians(12.0) - 0.02 * (a - 10.0))
    cd = 0.01 + 0.0003 * (a + 3.0) ** 2
    cd = np.where(a > 10.0, cd + 0.02 * (a - 10.0), cd)
    return Polar(a, cl, cd, source="stalled")


def rows(polar: Polar, lo: float, hi: float) -> np.ndarray:
    return (polar.alpha_deg >= lo) & (polar.alpha_deg <= hi)


# --------------------------------------------------------------------------- lift line


def test_potential_lift_line_recovers_slope_and_zero_lift_angle():
    m, a0 = potential_lift_line(stalled_polar())
    assert m == pytest.approx(SLOPE, rel=1e-10)
    assert np.degrees(a0) == pytest.approx(ALPHA0_DEG, abs=1e-9)
    m2, a02 = potential_lift_line(stalled_polar(), lift_slope=5.0)
    assert m2 == 5.0 and np.isfinite(a02)


def test_potential_lift_line_needs_the_window_covered():
    polar = Polar([-2.0, 12.0, 14.0, 16.0], [0.0, 1.1, 1.2, 1.1], [0.02] * 4)
    with pytest.raises(InputError, match="must cover"):
        potential_lift_line(polar)


def test_potential_lift_line_samples_a_coarse_table_at_the_window_ends():
    a = np.array([-20.0, -10.0, 0.0, 10.0, 20.0])
    polar = Polar(a, 0.1 * (a + 2.0), np.full(5, 0.01))  # only one row in −5…5°
    m, a0 = potential_lift_line(polar)
    assert m == pytest.approx(0.1 * 180.0 / np.pi)
    assert np.degrees(a0) == pytest.approx(-2.0)


# --------------------------------------------------------------------------- Du-Selig factors


def test_du_selig_factors_by_hand():
    # c/r = 0.2, r/R = 0.25, Λ = 1: exponents 4 and 2
    # f_L = (1.6·0.2/0.1267 · (1 − 0.0016)/(1 + 0.0016) − 1)/(2π) = 1.517582/(2π)
    # f_D = (1.6·0.2/0.1267 · (1 − 0.04)/(1 + 0.04) − 1)/(2π)     = 1.331370/(2π)
    f_l, f_d = du_selig_factors(0.2, 0.25, 1.0)
    assert f_l == pytest.approx(1.517582 / (2 * np.pi), rel=1e-6)
    assert f_d == pytest.approx(1.331370 / (2 * np.pi), rel=1e-6)


def test_du_selig_raw_factors_go_negative_outboard_and_are_clipped_by_default():
    f_l, f_d = du_selig_factors(0.05, 0.8, 1.0)
    assert f_l < 0.0 and f_d < 0.0
    station = RotatingStation(0.8, 0.05, lam=1.0)
    assert DuSelig().factors(stalled_polar(), station) == (0.0, 0.0)
    raw = DuSelig(clip_negative=False).factors(stalled_polar(), station)
    assert raw[0] == pytest.approx(f_l, rel=1e-9)


def test_lambda_from_tip_speed_ratio():
    assert RotatingStation(0.5, 0.1, tsr=7.0).Lambda == pytest.approx(7.0 / np.sqrt(50.0))
    assert RotatingStation(0.5, 0.1, lam=0.9).Lambda == 0.9
    with pytest.raises(InputError):
        RotatingStation(0.5, 0.1).Lambda  # noqa: B018
    with pytest.raises(InputError):
        RotatingStation(0.5, 0.1, tsr=7.0, lam=0.9)
    with pytest.raises(InputError):
        RotatingStation(1.5, 0.1)
    with pytest.raises(InputError):
        RotatingStation(0.5, -0.1)


# --------------------------------------------------------------------------- both models

MODELS = [
    pytest.param(Snel(), id="snel"),
    pytest.param(DuSelig(), id="du-selig"),
]


@pytest.mark.parametrize("model", MODELS)
def test_no_change_for_vanishing_chord(model):
    polar = stalled_polar()
    out = model.apply(polar, RotatingStation(0.3, 1e-9, tsr=7.0))
    np.testing.assert_allclose(out.cl, polar.cl, atol=1e-12)
    np.testing.assert_allclose(out.cd, polar.cd, atol=1e-12)
    np.testing.assert_array_equal(out.alpha_deg, polar.alpha_deg)


@pytest.mark.parametrize("model", MODELS)
def test_lift_rises_in_the_stalled_region_for_a_wide_inboard_chord(model):
    polar = stalled_polar()
    out = model.apply(polar, RotatingStation(0.25, 0.2, tsr=7.0))
    stalled = rows(polar, 12.0, 40.0)
    assert np.all(out.cl[stalled] - polar.cl[stalled] > 0.01)


@pytest.mark.parametrize("model", MODELS)
def test_correction_fades_to_zero_at_high_alpha_and_is_absent_below_alpha0(model):
    polar = stalled_polar()
    out = model.apply(polar, RotatingStation(0.25, 0.2, tsr=7.0))
    dcl = out.cl - polar.cl
    high = rows(polar, 50.0, 90.0)
    np.testing.assert_array_equal(out.cl[high], polar.cl[high])
    np.testing.assert_array_equal(out.cd[high], polar.cd[high])
    below = polar.alpha_deg < ALPHA0_DEG
    np.testing.assert_array_equal(out.cl[below], polar.cl[below])
    np.testing.assert_array_equal(out.cd[below], polar.cd[below])
    # full up to 30°, then shrinking smoothly: the increment at 45° is a fraction of 30°'s
    i30, i40, i45 = (int(np.flatnonzero(polar.alpha_deg == x)[0]) for x in (30.0, 40.0, 45.0))
    gap = SLOPE * np.radians(polar.alpha_deg - ALPHA0_DEG) - polar.cl
    assert dcl[i30] / gap[i30] > dcl[i40] / gap[i40] > dcl[i45] / gap[i45] > 0.0
    assert dcl[i40] / gap[i40] == pytest.approx(0.5 * dcl[i30] / gap[i30], rel=1e-9)


@pytest.mark.parametrize("model", MODELS)
def test_no_lift_change_where_2d_lift_equals_potential_lift(model):
    polar = stalled_polar()
    out = model.apply(polar, RotatingStation(0.25, 0.2, tsr=7.0))
    attached = rows(polar, ALPHA0_DEG, 10.0)
    np.testing.assert_allclose(out.cl[attached], polar.cl[attached], atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_drag_never_decreases(model):
    polar = stalled_polar()
    for r, c in [(0.2, 0.25), (0.25, 0.2), (0.5, 0.1), (0.9, 0.03)]:
        out = model.apply(polar, RotatingStation(r, c, tsr=7.0))
        assert np.all(out.cd - polar.cd >= 0.0)


def test_du_selig_drag_increment_formula_and_clip():
    polar = stalled_polar()
    station = RotatingStation(0.25, 0.2, lam=1.0)
    out = DuSelig().apply(polar, station)
    _, f_d = du_selig_factors(0.2, 0.25, 1.0)
    cd0 = 0.01 + 0.0003 * 9.0  # C_D at α = 0
    i = int(np.flatnonzero(polar.alpha_deg == 20.0)[0])
    assert out.cd[i] - polar.cd[i] == pytest.approx(f_d * (polar.cd[i] - cd0), rel=1e-9)
    # at −2° C_D < C_D0, so the raw increment f_D (C_D − C_D0) would be negative: clipped
    j = int(np.flatnonzero(polar.alpha_deg == -2.0)[0])
    assert polar.cd[j] < cd0 and out.cd[j] == polar.cd[j]


def test_snel_lift_increment_formula_and_no_drag_change():
    polar = stalled_polar()
    out = snel_correction(polar, r_over_R=0.3, chord_over_r=0.15)
    i = int(np.flatnonzero(polar.alpha_deg == 20.0)[0])
    pot = SLOPE * np.radians(22.0)
    assert out.cl[i] - polar.cl[i] == pytest.approx(3 * 0.15**2 * (pot - polar.cl[i]), rel=1e-9)
    np.testing.assert_array_equal(out.cd, polar.cd)


def test_function_forms_match_objects():
    polar = stalled_polar()
    a = du_selig_correction(polar, r_over_R=0.3, chord_over_r=0.15, tsr=6.0)
    b = DuSelig().apply(polar, RotatingStation(0.3, 0.15, tsr=6.0))
    np.testing.assert_array_equal(a.cl, b.cl)
    c = snel_correction(polar, r_over_R=0.3, chord_over_r=0.15, alpha_zero_deg=60.0)
    d = Snel(alpha_zero_deg=60.0).apply(polar, RotatingStation(0.3, 0.15))
    np.testing.assert_array_equal(c.cl, d.cl)
    assert NoStallDelay().apply(polar, RotatingStation(0.3, 0.15)) is polar


def test_apply_takes_station_fields_as_keywords():
    polar = stalled_polar()
    for model in (Snel(), DuSelig()):
        a = model.apply(polar, r_over_R=0.3, chord_over_r=0.15, tsr=6.0)
        b = model.apply(polar, RotatingStation(0.3, 0.15, tsr=6.0))
        np.testing.assert_array_equal(a.cl, b.cl)
        np.testing.assert_array_equal(a.cd, b.cd)
        with pytest.raises(InputError, match="not both"):
            model.apply(polar, RotatingStation(0.3, 0.15, tsr=6.0), tsr=6.0)


@pytest.mark.parametrize("model", MODELS)
def test_cylinder_is_left_unchanged(model):
    a = np.array([-180.0, -90.0, 0.0, 90.0, 180.0])  # as coarse as the 5-MW Cylinder files
    cylinder = Polar(a, np.zeros_like(a), np.full_like(a, 0.5), source="cylinder")
    out = model.apply(cylinder, RotatingStation(0.05, 2.0, tsr=7.0))
    np.testing.assert_array_equal(out.cl, cylinder.cl)
    np.testing.assert_array_equal(out.cd, cylinder.cd)
    assert "not applied" in out.source


def test_du_selig_needs_tip_speed_ratio():
    with pytest.raises(InputError, match="tip-speed ratio"):
        du_selig_correction(stalled_polar(), r_over_R=0.3, chord_over_r=0.15)


@pytest.mark.shared
def test_du_selig_on_du40_data():
    t = read_aerodyn_rows(shared_path("nrel5mw", "5MW_AFFiles", "DU40_A17.dat"))
    polar = Polar(t[:, 0], t[:, 1], t[:, 2], t[:, 3], source="DU40_A17.dat")
    # NREL 5-MW root-side DU40 station: r ≈ 15.85 m of 63 m, chord 4.56 m, λ = 7
    station = RotatingStation(15.85 / 63.0, 4.557 / 15.85, tsr=7.0)
    out = DuSelig().apply(polar, station)
    assert out.is_full_range and out.cm is not None
    d_cl = out.cl - polar.cl
    d_cd = out.cd - polar.cd
    assert np.all(d_cd >= 0.0)
    untouched = (polar.alpha_deg < -10.0) | (polar.alpha_deg >= 50.0)
    np.testing.assert_array_equal(d_cl[untouched], 0.0)
    # once the 2-D lift falls below the line fitted on −5…5° (here from ~14°), lift rises
    assert np.all(d_cl[rows(polar, 15.0, 45.0)] > 0.0)
