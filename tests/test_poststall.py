"""Tests of the aspect-ratio, Viterna and flat-plate corrections (A.60–A.70)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_path
from rotors import read_aerodyn_rows

from rotoropt.errors import InputError
from rotoropt.polars.poststall import (
    aspect_ratio_correction,
    flat_plate_cn90,
    flat_plate_coefficients,
    flat_plate_extrapolate,
    viterna_cd_max,
    viterna_coefficients,
    viterna_extrapolate,
)
from rotoropt.polars.table import Polar

DENSE = np.arange(-180.0, 180.0 + 1e-9, 0.1)


def synthetic_polar(alpha_lo: float = -10.0, alpha_hi: float = 20.0) -> Polar:
    """A cambered section: linear lift to 12°, gentle drop after, quadratic drag."""
    a = np.arange(alpha_lo, alpha_hi + 1e-9, 1.0)
    lin = 2.0 * np.pi * np.radians(a + 2.0)
    cl = np.where(a < 12.0, lin, 2.0 * np.pi * np.radians(14.0) - 0.05 * (a - 12.0))
    cl = np.where(a < -8.0, 2.0 * np.pi * np.radians(-6.0) + 0.02 * (a + 8.0), cl)
    cd = 0.008 + 0.0004 * a**2
    return Polar(a, cl, cd, source="synthetic")


def sample(polar: Polar, x):
    return np.interp(x, polar.alpha_deg, polar.cl), np.interp(x, polar.alpha_deg, polar.cd)


def max_jump(polar: Polar) -> tuple[float, float]:
    cl, cd = sample(polar, DENSE)
    return float(np.max(np.abs(np.diff(cl)))), float(np.max(np.abs(np.diff(cd))))


# --------------------------------------------------------------------------- Viterna law


def test_viterna_law_meets_stall_point_and_cd_max_at_90():
    a_s = np.radians(14.0)
    cl, cd = viterna_coefficients(np.array([a_s, np.pi / 2]), 1.3, 0.12, a_s, 1.5)
    np.testing.assert_allclose(cl, [1.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(cd, [0.12, 1.5], atol=1e-12)


def test_viterna_law_matches_hand_evaluation_of_a63_to_a66():
    # K_L, K_D and the coefficients at 40° with α_s = 15°, typed out from A.63-A.66.
    a_s, a = np.radians(15.0), np.radians(40.0)
    cl_s, cd_s, cdmax = 1.2, 0.1, 1.416
    k_l = (cl_s - cdmax * np.sin(a_s) * np.cos(a_s)) * np.sin(a_s) / np.cos(a_s) ** 2
    k_d = (cd_s - cdmax * np.sin(a_s) ** 2) / np.cos(a_s)
    cl, cd = viterna_coefficients(a, cl_s, cd_s, a_s, cdmax)
    assert cl == pytest.approx(cdmax / 2 * np.sin(2 * a) + k_l * np.cos(a) ** 2 / np.sin(a))
    assert cd == pytest.approx(cdmax * np.sin(a) ** 2 + k_d * np.cos(a))
    # and the numbers themselves, so a shared slip in both expressions is caught
    assert k_l == pytest.approx(0.234682, rel=1e-5)
    assert cl == pytest.approx(0.911493, rel=1e-5)
    assert cd == pytest.approx(0.589138, rel=1e-5)


def test_cd_max_from_aspect_ratio_a67():
    assert viterna_cd_max(17.0) == pytest.approx(1.416)
    assert viterna_cd_max(50.0) == pytest.approx(2.01)
    assert viterna_cd_max(80.0) == 2.01
    assert viterna_cd_max(None) == 2.01


# --------------------------------------------------------------------------- Viterna table


@pytest.fixture
def viterna17():
    polar = synthetic_polar()
    return polar, viterna_extrapolate(polar, aspect_ratio=17.0)


def test_viterna_output_spans_full_circle_and_is_periodic(viterna17):
    _, ext = viterna17
    assert ext.alpha_deg[0] == -180.0 and ext.alpha_deg[-1] == 180.0
    assert ext.is_full_range
    assert ext.cl[0] == pytest.approx(0.0, abs=1e-12)
    assert ext.cl[-1] == pytest.approx(0.0, abs=1e-12)
    assert ext.cd[0] == pytest.approx(ext.cd[-1])


def test_viterna_default_stall_angle_is_max_lift_and_meets_data(viterna17):
    polar, ext = viterna17
    i_s = int(np.argmax(polar.cl))
    a_s = polar.alpha_deg[i_s]
    assert a_s == 12.0
    cl, cd = sample(ext, a_s)
    assert cl == pytest.approx(polar.cl[i_s]) and cd == pytest.approx(polar.cd[i_s])
    # approaching α_s from above along the model gives the same values
    cl_up, cd_up = viterna_coefficients(np.radians(a_s + 1e-6), polar.cl[i_s], polar.cd[i_s],
                                        np.radians(a_s), viterna_cd_max(17.0))
    assert cl_up == pytest.approx(polar.cl[i_s], abs=1e-4)
    assert cd_up == pytest.approx(polar.cd[i_s], abs=1e-4)
    # every data row up to α_s is kept exactly
    for a, c, d in zip(polar.alpha_deg, polar.cl, polar.cd, strict=True):
        if a <= a_s:
            j = int(np.flatnonzero(ext.alpha_deg == a)[0])
            assert ext.cl[j] == c and ext.cd[j] == d


def test_viterna_is_continuous_on_a_tenth_degree_grid(viterna17):
    _, ext = viterna17
    jump_cl, jump_cd = max_jump(ext)
    assert jump_cl < 0.02 and jump_cd < 0.01


def test_viterna_cd_at_90_is_cd_max_from_aspect_ratio(viterna17):
    _, ext = viterna17
    _, cd = sample(ext, np.array([-90.0, 90.0]))
    np.testing.assert_allclose(cd, 1.11 + 0.018 * 17.0, rtol=1e-12)
    assert np.max(ext.cd) == pytest.approx(1.416)


def test_viterna_drag_is_mirrored_about_90_and_about_0(viterna17):
    _, ext = viterna17
    x = np.linspace(0.0, 78.0, 157)
    _, d_lo = sample(ext, 90.0 - x)
    _, d_hi = sample(ext, 90.0 + x)
    np.testing.assert_allclose(d_hi, d_lo, atol=1e-3)
    y = np.linspace(20.0, 180.0, 321)  # outside the data and the bridge (−20…−10°)
    _, d_pos = sample(ext, y)
    _, d_neg = sample(ext, -y)
    np.testing.assert_allclose(d_neg, d_pos, atol=1e-3)


def test_viterna_lift_is_reflected_and_reduced(viterna17):
    polar, ext = viterna17
    x = np.linspace(12.0, 90.0, 79)
    l_fwd, _ = sample(ext, x)
    l_back, _ = sample(ext, 180.0 - x)
    np.testing.assert_allclose(l_back, -0.7 * l_fwd, atol=2e-3)
    x = np.linspace(20.0, 90.0, 71)
    l_neg, _ = sample(ext, -x)
    np.testing.assert_allclose(l_neg, -0.7 * sample(ext, x)[0], atol=2e-3)
    # linear to zero lift at 180°
    l_end, _ = sample(ext, np.array([174.0, 177.0]))
    np.testing.assert_allclose(l_end, -0.7 * np.max(polar.cl) * np.array([6.0, 3.0]) / 12.0,
                               atol=1e-9)


def test_viterna_stays_continuous_when_data_reach_below_minus_alpha_s():
    # CCBlade's extrapolate jumps here (reflected branch starts at the data end)
    polar = synthetic_polar(alpha_lo=-30.0, alpha_hi=20.0)
    ext = viterna_extrapolate(polar, aspect_ratio=10.0)
    jump_cl, jump_cd = max_jump(ext)
    assert jump_cl < 0.02 and jump_cd < 0.01
    # data down to −30° are kept
    assert np.interp(-30.0, ext.alpha_deg, ext.cl) == pytest.approx(polar.cl[0])


def test_viterna_cd_max_overrides_aspect_ratio_and_is_checked():
    polar = synthetic_polar()
    ext = viterna_extrapolate(polar, aspect_ratio=17.0, cd_max=1.8)
    assert sample(ext, 90.0)[1] == pytest.approx(1.8)
    with pytest.raises(InputError, match="cd_max"):
        viterna_extrapolate(polar, cd_max=0.01)


def test_viterna_explicit_stall_angle_between_rows():
    polar = synthetic_polar()
    ext = viterna_extrapolate(polar, aspect_ratio=17.0, alpha_stall_deg=15.5)
    assert 15.5 in ext.alpha_deg
    assert sample(ext, 15.5)[0] == pytest.approx(np.interp(15.5, polar.alpha_deg, polar.cl))
    assert max(max_jump(ext)) < 0.02


def test_viterna_rejects_bad_stall_angle():
    with pytest.raises(InputError):
        viterna_extrapolate(synthetic_polar(), alpha_stall_deg=95.0)
    with pytest.raises(InputError):
        viterna_extrapolate(synthetic_polar(), alpha_stall_deg=25.0)  # beyond the data


def test_viterna_returns_full_range_input_unchanged_unless_forced():
    polar = viterna_extrapolate(synthetic_polar(), aspect_ratio=17.0)
    again = viterna_extrapolate(polar, aspect_ratio=5.0)
    np.testing.assert_array_equal(again.cl, polar.cl)
    np.testing.assert_array_equal(again.alpha_deg, polar.alpha_deg)
    assert "not applied" in again.source
    forced = viterna_extrapolate(polar, aspect_ratio=5.0, force=True)
    assert sample(forced, 90.0)[1] == pytest.approx(1.11 + 0.018 * 5.0)


@pytest.mark.shared
def test_viterna_on_du21_data_cut_to_the_attached_range():
    t = read_aerodyn_rows(shared_path("nrel5mw", "5MW_AFFiles", "DU21_A17.dat"))
    keep = (t[:, 0] >= -20.0) & (t[:, 0] <= 25.0)
    polar = Polar(t[keep, 0], t[keep, 1], t[keep, 2], source="DU21_A17.dat")
    ext = viterna_extrapolate(polar, aspect_ratio=17.0)
    assert ext.is_full_range
    assert max(max_jump(ext)) < 0.03
    assert sample(ext, 90.0)[1] == pytest.approx(1.416)
    # stall angle found at the DU21 lift peak, 9° (C_L = 1.403)
    assert sample(ext, 9.0)[0] == pytest.approx(1.403)
    assert "alpha_s=9 deg" in ext.source


# --------------------------------------------------------------------------- flat plate


def test_flat_plate_cn90_limits_a70():
    assert flat_plate_cn90(1.0) == pytest.approx(1.98, abs=1e-15)
    assert flat_plate_cn90(3.0) == pytest.approx(1.98, abs=1e-15)
    assert flat_plate_cn90(0.5) == pytest.approx(1.17, abs=1e-15)
    assert flat_plate_cn90(0.2) == pytest.approx(1.17, abs=1e-15)
    # A.70.b as printed, mid-range (normalisation changes it by < 1e-5)
    F = 0.8
    raw = 1.98 - 0.81 * np.tanh(12.22 * (1 - F) / (2 * F))
    assert flat_plate_cn90(F) == pytest.approx(raw, abs=1e-5)


def test_flat_plate_cn90_is_continuous_and_monotone_in_F():
    F = np.linspace(0.3, 1.3, 100001)
    cn = flat_plate_cn90(F)
    assert np.max(np.abs(np.diff(cn))) < 1e-3
    assert np.all(np.diff(cn) >= -1e-15)


def test_flat_plate_normal_force_is_hoerner_law():
    alpha = np.radians(np.array([10.0, 30.0, 60.0, 90.0, 120.0]))
    cl, cd = flat_plate_coefficients(alpha, 1.0)
    cn = cl * np.cos(alpha) + cd * np.sin(alpha)
    hoerner = 1.0 / (0.222 + 0.283 / np.sin(alpha))
    np.testing.assert_allclose(cn, hoerner, rtol=1.1e-4)
    assert cn[3] == pytest.approx(1.98, abs=1e-12)
    # the tangential force of a flat plate is zero: C_L, C_D are C_N resolved
    np.testing.assert_allclose(cl * np.sin(alpha) - cd * np.cos(alpha), 0.0, atol=1e-12)


def test_flat_plate_scales_with_tip_loss_and_is_symmetric():
    alpha = np.radians(np.linspace(-180.0, 180.0, 721))
    cl1, cd1 = flat_plate_coefficients(alpha, 1.0)
    cl5, cd5 = flat_plate_coefficients(alpha, 0.4)
    np.testing.assert_allclose(cd5, cd1 * 1.17 / 1.98, atol=1e-12)
    assert np.all(cd1 >= 0.0)
    np.testing.assert_allclose(cd1, cd1[::-1], atol=1e-12)   # even
    np.testing.assert_allclose(cl1, -cl1[::-1], atol=1e-12)  # odd
    assert cl1[630] < 0.0 < cl1[420]  # 135° (trailing edge first) versus 30°


def test_flat_plate_extrapolate_keeps_data_and_blends_continuously():
    polar = synthetic_polar()
    ext = flat_plate_extrapolate(polar, tip_loss_F=1.0, blend_deg=10.0)
    assert ext.alpha_deg[0] == -180.0 and ext.alpha_deg[-1] == 180.0
    for a, c, d in zip(polar.alpha_deg, polar.cl, polar.cd, strict=True):
        j = int(np.flatnonzero(ext.alpha_deg == a)[0])
        assert ext.cl[j] == c and ext.cd[j] == d
    jump_cl, jump_cd = max_jump(ext)
    assert jump_cl < 0.02 and jump_cd < 0.02
    # pure plate law beyond the blend windows
    x = np.array([-120.0, -30.0, 35.0, 90.0, 150.0])
    cl, cd = flat_plate_coefficients(np.radians(x), 1.0)
    np.testing.assert_allclose(sample(ext, x)[1][[0, 3, 4]], cd[[0, 3, 4]], atol=5e-3)
    assert sample(ext, 90.0)[1] == pytest.approx(1.98)


def test_flat_plate_extrapolate_uses_reduced_cn90():
    ext = flat_plate_extrapolate(synthetic_polar(), tip_loss_F=0.5)
    assert sample(ext, 90.0)[1] == pytest.approx(1.17)
    assert sample(ext, -90.0)[1] == pytest.approx(1.17)


def test_flat_plate_returns_full_range_input_unchanged_unless_forced():
    full = flat_plate_extrapolate(synthetic_polar())
    same = flat_plate_extrapolate(full, tip_loss_F=0.5)
    np.testing.assert_array_equal(same.cd, full.cd)
    forced = flat_plate_extrapolate(full, tip_loss_F=0.5, force=True)
    assert sample(forced, 90.0)[1] == pytest.approx(1.17)


# --------------------------------------------------------------------------- aspect ratio


def test_aspect_ratio_increments_a61_a62():
    polar = synthetic_polar()
    ar = 8.0
    out = aspect_ratio_correction(polar, ar, alpha_max_deg=15.0, fade_deg=10.0)
    i = int(np.flatnonzero(polar.alpha_deg == 6.0)[0])
    cl = polar.cl[i]
    assert out.cl[i] == cl                                              # A.60
    assert out.cd[i] - polar.cd[i] == pytest.approx(cl**2 / (np.pi * ar), rel=1e-12)  # A.61
    assert np.radians(out.alpha_deg[i] - polar.alpha_deg[i]) == pytest.approx(
        cl / (np.pi * ar), rel=1e-12)                                   # A.62, radians
    # by hand: C_L = 2π·(8° in rad) = 0.87730, so ΔC_D = 0.030623 and Δα = 2·8°/AR = 2°
    assert out.cd[i] - polar.cd[i] == pytest.approx(0.030623, rel=1e-4)
    assert out.alpha_deg[i] - polar.alpha_deg[i] == pytest.approx(2.0, rel=1e-9)


def test_aspect_ratio_correction_fades_out_beyond_stall():
    polar = synthetic_polar(alpha_lo=-30.0, alpha_hi=30.0)
    out = aspect_ratio_correction(polar, 8.0, alpha_max_deg=15.0, fade_deg=10.0)
    far = np.abs(polar.alpha_deg) >= 25.0
    np.testing.assert_array_equal(out.cd[far], polar.cd[far])
    np.testing.assert_array_equal(out.alpha_deg[far], polar.alpha_deg[far])
    mid = np.abs(polar.alpha_deg) == 20.0  # half-way: smoothstep weight 1/2
    np.testing.assert_allclose(out.cd[mid] - polar.cd[mid],
                               0.5 * polar.cl[mid] ** 2 / (8.0 * np.pi), rtol=1e-12)


def test_aspect_ratio_correction_refuses_to_fold_the_table():
    a = np.array([-4.0, 0.0, 4.0, 8.0, 8.5, 12.0])
    cl = np.array([-0.2, 0.2, 0.6, 1.4, 0.2, 0.3])  # abrupt lift loss within 0.5°
    polar = Polar(a, cl, np.full(6, 0.01), source="folding")
    with pytest.raises(InputError, match="folds"):
        aspect_ratio_correction(polar, 1.0)
    aspect_ratio_correction(polar, 50.0)  # a large AR is fine


def test_aspect_ratio_must_be_positive():
    with pytest.raises(InputError):
        aspect_ratio_correction(synthetic_polar(), 0.0)
