"""3-D stall delay at the operating point: factor f(c/r, λ_r) × increments fitted once.

The factor values are checked against the papers' formulas evaluated by hand
(Du & Selig 1998; Snel et al. 1994; Eggers et al. 2003), the operating-point form
against the preprocessed (correction3D) form at the same tip-speed ratio, its
limits, its derivatives through the BEMT solve against finite differences, and the
Phase VI rotor from 5 to 25 m/s with every option.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from rotors import (
    PHASE6_PITCH_DEG,
    PHASE6_RPM,
    PHASE6_TIP_RADIUS,
    phase6_rotor,
    synthetic_rotor,
)

from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.stall_delay import (
    DuSelig,
    DuSeligEggers,
    Snel,
    du_selig_bracket,
    du_selig_factors,
    eggers_drag_ratio,
)
from rotoropt.polars.table import Polar
from rotoropt.sections import stall_delay_model, station_polars

OPTIONS = ("none", "snel", "du-selig", "du-selig-eggers")


# ----------------------------------------------------------------- paper formulas


def test_du_selig_factor_matches_the_paper_by_hand():
    # Du & Selig (1998): f_L = 1/(2π) [1.6 (c/r)/0.1267 (1 − (c/r)^(R/(Λ r)))/(1 + (c/r)^(R/(Λ r))) − 1]
    # at c/r = 0.3, r/R = 0.3, λ = 7: Λ = 7/√50 = 0.989949, exponent 3.367175,
    # (c/r)^e = 0.0173530, bracket 3.659236; drag exponent 1.683588, bracket 2.906536
    f_l, f_d = du_selig_factors(0.3, 0.3, 7.0 / math.sqrt(50.0))
    assert f_l == pytest.approx(2.659236 / (2 * math.pi), rel=1e-6)
    assert f_d == pytest.approx(1.906536 / (2 * math.pi), rel=1e-6)
    # the operating-point form takes the local speed ratio λ_r = λ r/R = 2.1
    g_l, g_d = du_selig_bracket(0.3, 2.1, 0.3)
    assert g_l == pytest.approx(2.659236, rel=1e-6)
    assert g_d == pytest.approx(1.906536, rel=1e-6)
    assert DuSeligEggers().operating_factors(chord_over_r=0.3, lambda_r=2.1, r_over_R=0.3) \
        == pytest.approx((2.659236, 2.659236), rel=1e-6)


def test_snel_and_eggers_by_hand():
    # Snel et al. (1994): ΔC_L = 3 (c/r)² (C_L,pot − C_L,2D)
    f_l, f_d = Snel().operating_factors(chord_over_r=0.3, lambda_r=2.1, r_over_R=0.3)
    assert (f_l, f_d) == pytest.approx((0.27, 0.0), abs=1e-15)
    # Eggers et al. (2003): ΔC_D/ΔC_L = (sin α − 0.12 cos α)/(cos α + 0.12 sin α); 20° → 0.233760
    assert eggers_drag_ratio(np.radians(20.0)) == pytest.approx(0.2337604, rel=1e-6)
    assert eggers_drag_ratio(np.arctan(0.12)) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("model", [Snel(), DuSelig(), DuSeligEggers()],
                         ids=["snel", "du-selig", "du-selig-eggers"])
def test_factor_vanishes_as_the_chord_vanishes(model):
    for lam_r in (0.5, 3.0, 50.0):
        for cr in (1e-4, 1e-8):
            f_l, f_d = model.operating_factors(chord_over_r=cr, lambda_r=lam_r, r_over_R=0.5)
            assert abs(f_l) < 1e-6 and abs(f_d) < 1e-6


def test_du_selig_factor_is_finite_at_a_root_cylinder_and_a_parked_rotor():
    for cr in (0.8, 1.3, 3.0):
        for lam_r in (0.0, 1e-9, 0.05, 10.0):
            g = du_selig_bracket(cr, lam_r, 0.05)
            assert np.all(np.isfinite(g))


# ------------------------------------------------------------- in the solver


def _thin_rotor():
    return synthetic_rotor(n_stations=12, tip_radius=40.0, hub_radius=2.0, design_tsr=6.0)


@pytest.mark.parametrize("name", ["snel", "du-selig", "du-selig-eggers"])
def test_operating_point_form_equals_the_preprocessed_tables_at_their_tsr(name):
    """At the design tip-speed ratio (axisymmetric, no cone: λ_r = λ r/R) the factor the
    residual evaluates is the one the preprocessed tables used: same C_L, C_D per station."""
    rotor = _thin_rotor()
    tsr = 5.0
    delay = stall_delay_model(name)
    live = BEMTModel(rotor, AnalysisOptions(polars=PolarOptions(stall_delay=delay)))
    pre = BEMTModel(rotor, AnalysisOptions(polars=PolarOptions(
        stall_delay=delay, stall_delay_form="preprocessed", design_tsr=tsr)))
    V = 12.0
    r1 = live.solve(V, tsr * V / live.rotor_radius / RPM, -2.0)
    r2 = pre.solve(V, tsr * V / pre.rotor_radius / RPM, -2.0)
    assert r1.converged and r2.converged
    assert np.max(r1.stations.alpha) > np.radians(15.0)  # inboard sections are stalled
    np.testing.assert_allclose(r1.stations.cl, r2.stations.cl, atol=2e-3)
    np.testing.assert_allclose(r1.stations.cd, r2.stations.cd, atol=2e-3)
    assert r1.power == pytest.approx(r2.power, rel=2e-3)


def test_stall_delay_follows_the_rotor_speed_and_the_chord():
    rotor = _thin_rotor()
    model = BEMTModel(rotor, AnalysisOptions(polars=PolarOptions(stall_delay=DuSelig())))
    plain = BEMTModel(rotor)
    st = model.stations
    alpha = np.radians(np.full(st.s.size, 20.0))
    cl_2d, _ = plain._np_polar(alpha)

    def cl_at(omega, chord_scale):
        ctx = model.numeric_context(10.0, omega, 0.0)
        import dataclasses

        stc = dataclasses.replace(st, chord=st.chord * chord_scale)
        phi = alpha + stc.twist
        return dataclasses.replace(ctx, st=stc).state(phi).cl

    slow, fast = cl_at(0.5, 1.0), cl_at(5.0, 1.0)
    assert np.all(slow >= cl_2d - 1e-12) and np.all(fast >= cl_2d - 1e-12)
    assert np.any(np.abs(fast - slow) > 1e-2)  # λ_r moves the augmentation
    thin = cl_at(2.0, 1e-6)
    np.testing.assert_allclose(thin, cl_2d, atol=1e-8)  # c/r → 0: the 2-D polar


@pytest.mark.parametrize("name", ["snel", "du-selig-eggers"])
def test_derivatives_through_the_stall_delay_match_finite_differences(name):
    rotor = _thin_rotor()
    model = BEMTModel(rotor, AnalysisOptions(polars=PolarOptions(
        stall_delay=stall_delay_model(name))))
    V, tsr, pitch = 14.0, 4.0, np.radians(-1.0)
    omega = tsr * V / model.rotor_radius
    p0 = model.parameters(V, omega, pitch)
    res = model.solve(V, omega / RPM, np.degrees(pitch))
    assert res.converged
    phi0 = np.asarray(res.phi_points)
    tot, jac = (np.array(x) for x in model.sensitivity_function(phi0, p0))
    power = lambda p: float(model.totals_function(model.rootfinder(phi0, p), p)[2])  # noqa: E731
    assert float(tot[2, 0]) == pytest.approx(power(p0), rel=1e-9)
    n = model.n_interior
    # rotor speed (λ_r of every station) and two chords (c/r), central differences
    for k in (1, 3 + 1, 3 + n // 3):
        h = 1e-6 * max(1.0, abs(p0[k]))
        e = np.zeros_like(p0)
        e[k] = h
        fd = (power(p0 + e) - power(p0 - e)) / (2 * h)
        assert float(jac[2, k]) == pytest.approx(fd, rel=2e-5, abs=1e-6 * abs(float(tot[2, 0])))


def test_casadi_and_numpy_station_polars_agree():
    rotor = _thin_rotor()
    table = station_polars(rotor, PolarOptions(stall_delay=DuSeligEggers()))
    a = np.radians(np.linspace(-10, 40, table.n_sections))
    num = table.increments(a)
    sym = table.casadi_polar().increments(ca.DM(a))
    np.testing.assert_allclose(np.array(sym[0]).ravel(), num[0], atol=1e-14)
    np.testing.assert_allclose(np.array(sym[1]).ravel(), num[1], atol=1e-14)
    assert np.max(np.abs(num[0])) > 0.01


# -------------------------------------------------------------------- Phase VI


def _phase6_torque(name: str, form: str = "operating-point"):
    rotor = phase6_rotor()
    omega = PHASE6_RPM * RPM
    polars = PolarOptions(stall_delay=stall_delay_model(name), stall_delay_form=form,
                          design_tsr=omega * PHASE6_TIP_RADIUS / 10.0, design_wind=10.0)
    model = BEMTModel(rotor, AnalysisOptions(polars=polars))
    V = np.arange(5.0, 25.01, 1.0)
    out = model.solve_many(V, np.full(V.size, PHASE6_RPM), np.full(V.size, PHASE6_PITCH_DEG))
    return V, out


@pytest.mark.shared
@pytest.mark.parametrize("name", OPTIONS)
def test_phase6_runs_5_to_25_ms_with_every_stall_delay(name):
    V, out = _phase6_torque(name)
    assert np.all(out.converged) and np.all(np.isfinite(out.torque))
    _, none = _phase6_torque("none")
    if name == "none":
        return
    # attached flow (5 m/s) is untouched; stalled inboard sections (> 12 m/s) gain torque
    assert out.torque[0] == pytest.approx(none.torque[0], rel=5e-3)
    assert np.all(out.torque[V >= 12] > none.torque[V >= 12] + 100.0)


@pytest.mark.shared
def test_phase6_du_selig_at_the_operating_point_differs_from_the_fixed_tsr_tables():
    """The issue's observation: using the actual λ_r moves stalled torque at 20–25 m/s."""
    V, live = _phase6_torque("du-selig")
    _, pre = _phase6_torque("du-selig", "preprocessed")
    rel = (live.torque - pre.torque) / np.abs(pre.torque)
    assert np.all(np.abs(rel[V <= 7]) < 1e-2)  # near the tables' tip-speed ratio: alike
    assert np.max(np.abs(rel[V >= 20])) > 0.05


# ----------------------------------------------------------- against WISDEM (optional)


@pytest.mark.parametrize("ours, drag", [(DuSelig(), "None"), (DuSeligEggers(), "Eggers")],
                         ids=["du-selig", "du-selig-eggers"])
def test_preprocessed_form_matches_wisdem_correction3d(ours, drag):
    """AirfoilPrep's / WISDEM's ``Polar.correction3D`` (PyPI ``wisdem``; skipped without it)
    on the same table and station: same lift (and Eggers drag) where both apply in full
    (0..25°: WISDEM fades from 25° to 45°, rotoropt from 30° to 50°) and WISDEM's
    ±0.25 bound on ΔC_L does not bind."""
    ccpolar = pytest.importorskip("wisdem.ccblade.Polar")
    a = np.arange(-20.0, 40.1, 1.0)
    r = np.radians(a)
    cl = np.where(a <= 12, 0.11 * a + 0.25, 1.57 + 0.3 * np.sin(2 * r) - 0.02 * (a - 12))
    cd = 0.008 + 0.02 * (np.abs(a) / 10) ** 2
    cd = np.where(a > 12, cd + 0.03 * (a - 12), cd)
    station = dict(r_over_R=0.3, chord_over_r=0.12, tsr=7.0)
    theirs = ccpolar.Polar(Re=1e6, alpha=a, cl=cl, cd=cd, cm=np.zeros_like(a),
                           radians=False).correction3D(
        station["r_over_R"], station["chord_over_r"], station["tsr"], lift_method="DuSelig",
        drag_method=drag, alpha_max_corr=30, alpha_linear_min=-5, alpha_linear_max=5)
    mine = ours.apply(Polar(a, cl, cd, re=1e6, source="test"), **station)
    sel = (a >= 0) & (a <= 25)
    assert np.max(np.abs(mine.cl - cl)[sel]) > 0.05  # a real correction ...
    assert np.max(np.abs(mine.cl - cl)[sel]) < 0.25  # ... below WISDEM's bound
    np.testing.assert_allclose(mine.cl[sel], np.asarray(theirs.cl)[sel], atol=1e-9)
    if drag == "Eggers":
        np.testing.assert_allclose(mine.cd[sel], np.asarray(theirs.cd)[sel], atol=1e-9)
