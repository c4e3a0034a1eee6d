"""The BEMT equations of ``rotoropt.bemt`` checked against their defining properties.

Heavy loading (A.44, A.45), the two loss/momentum models (A.35–A.39), the swirl
closure (A.74/A.76), the drag switch in the closure, yaw/sector averaging of the
kinematics (A.11, A.16) and the tip-loss factors (A.41–A.43).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import station_namespace, synthetic_rotor

from rotoropt.analysis import reference
from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.bemt import (
    SEED,
    Classical,
    Closure,
    NoLoss,
    Prandtl,
    StationContext,
    WilsonWalker,
    Xu,
    prandtl,
    station_state,
    wind_components,
)

F_VALUES = (0.2, 0.35, 0.5, 0.75, 0.9, 1.0)
MODELS = (WilsonWalker(a_c=0.4), Classical(a_c=0.4), WilsonWalker(a_c=0.3), Classical(a_c=0.25))


def _model_id(m):
    return f"{type(m).__name__}(a_c={m.a_c})"


def _one_sided_quadratic(fun, x0, h, side):
    """Value and slope at x0 of the quadratic through fun at x0 + side·(1, 2, 3)·h.

    Exact for a quadratic branch (both branches of C_T(a) are quadratics), so the
    one-sided limits at a_c come out to rounding error rather than O(h).
    """
    x = x0 + side * h * np.array([1.0, 2.0, 3.0])
    c = np.polyfit(x - x0, fun(x), 2)
    return c[2], c[1]


# --------------------------------------------------------------------------- heavy loading


@pytest.mark.parametrize("model", MODELS, ids=_model_id)
@pytest.mark.parametrize("F", F_VALUES)
def test_heavy_loading_thrust_is_c1_at_a_c(model, F):
    ac = model.a_c
    h = 1e-3

    def ct(a):
        return model.thrust_coefficient(np.asarray(a, float), F)

    v_left, d_left = _one_sided_quadratic(ct, ac, h, -1.0)
    v_right, d_right = _one_sided_quadratic(ct, ac, h, +1.0)
    assert abs(v_left - v_right) < 1e-9
    assert abs(d_left - d_right) < 1e-9
    # the value at a_c itself is the light-loading one (no jump at the switch point)
    assert abs(float(ct(ac)) - v_left) < 1e-12


@pytest.mark.parametrize("model", MODELS, ids=_model_id)
@pytest.mark.parametrize("F", F_VALUES)
def test_heavy_loading_thrust_reaches_two_at_a_equal_one(model, F):
    assert float(model.thrust_coefficient(1.0, F)) == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("model", MODELS, ids=_model_id)
@pytest.mark.parametrize("F", F_VALUES)
def test_axial_induction_inverts_the_momentum_balance_on_both_branches(model, F):
    a = np.linspace(-0.5, 0.99, 301)
    assert np.any(a < model.a_c) and np.any(a > model.a_c)
    ct = model.thrust_coefficient(a, F)
    k = ct / (4.0 * F * (1.0 - a) ** 2)  # element side: C_T = 4 F k (1 − a)²
    assert np.all(np.diff(k) > 0), "k(a) must be monotonic for a unique inverse"
    a_back = model.axial_induction(k, F)
    np.testing.assert_allclose(a_back, a, rtol=0, atol=1e-10)
    inv = model.one_minus_a_inverse(k, F)
    np.testing.assert_allclose(inv, 1.0 / (1.0 - a), rtol=1e-9)
    # the branch switch sits where a reaches a_c
    assert float(model.axial_induction(model.k_switch(F), F)) == pytest.approx(model.a_c, abs=1e-12)


@pytest.mark.parametrize("F", F_VALUES)
def test_wilson_walker_heavy_quadratic_is_buhls_at_a_c_04(F):
    ww = WilsonWalker(a_c=0.4)
    a = np.linspace(0.41, 1.0, 60)
    buhl = 8.0 / 9.0 + (4.0 * F - 40.0 / 9.0) * a + (50.0 / 9.0 - 4.0 * F) * a**2
    np.testing.assert_allclose(ww.thrust_coefficient(a, F), buhl, rtol=0, atol=1e-12)


def test_no_heavy_loading_correction_is_pure_momentum():
    a = np.linspace(-0.5, 0.99, 50)
    for F in F_VALUES:
        np.testing.assert_allclose(WilsonWalker(a_c=None).thrust_coefficient(a, F),
                                   4 * a * F * (1 - a), atol=1e-14)
        np.testing.assert_allclose(Classical(a_c=None).thrust_coefficient(a, F),
                                   4 * a * F * (1 - a * F), atol=1e-14)
        k = np.linspace(0.0, 50.0, 40)
        np.testing.assert_allclose(WilsonWalker(a_c=None).axial_induction(k, F), k / (1 + k),
                                   atol=1e-14)


# --------------------------------------------------------------------------- Classical vs WW


def _stalled_station_case(loss):
    """Several stations (one in heavy loading) of a synthetic blade at fixed φ."""
    st = station_namespace(s=[0.3, 0.5, 0.7, 0.9, 0.97], chord=[0.12, 0.09, 0.07, 0.1, 0.05],
                           twist=np.radians([12.0, 6.0, 3.0, 0.0, -1.0]), R=1.0, R_hub=0.1,
                           cone=np.radians(3.0))

    def polar(alpha):
        return 2 * np.pi * np.sin(alpha) * np.cos(alpha), 0.01 + 0.05 * np.sin(alpha) ** 2

    vx = np.full(5, 8.0 * np.cos(np.radians(3.0)))
    vy = 8.0 * 7.0 * st.s * np.cos(np.radians(3.0))
    return st, polar, vx, vy


@pytest.mark.parametrize("a_c", [0.4, None])
def test_classical_and_wilson_walker_agree_when_F_is_one(a_c):
    ww, cl = WilsonWalker(a_c=a_c), Classical(a_c=a_c)
    a = np.linspace(-0.5, 0.99, 200)
    np.testing.assert_allclose(ww.thrust_coefficient(a, 1.0), cl.thrust_coefficient(a, 1.0),
                               rtol=0, atol=1e-12)
    k = np.linspace(-0.3, 40.0, 400)
    a_ww, a_cl = ww.axial_induction(k, 1.0), cl.axial_induction(k, 1.0)
    np.testing.assert_allclose(a_ww, a_cl, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ww.one_minus_a_inverse(k, 1.0), cl.one_minus_a_inverse(k, 1.0),
                               rtol=1e-10)
    kp = np.linspace(-0.2, 0.5, 400)
    np.testing.assert_allclose(ww.swirl_fraction(kp, a_ww, 1.0), cl.swirl_fraction(kp, a_cl, 1.0),
                               rtol=0, atol=1e-14)
    # the whole station with F = 1 (NoLoss) over a sweep of φ
    st, polar, vx, vy = _stalled_station_case(NoLoss())
    for phi0 in np.radians([2.0, 5.0, 10.0, 25.0, 60.0]):
        phi = np.full(5, phi0)
        s1 = station_state(phi, st=st, polar=polar, pitch=0.0, vx=vx, vy=vy,
                           closure=Closure(momentum=ww, loss=NoLoss()))
        s2 = station_state(phi, st=st, polar=polar, pitch=0.0, vx=vx, vy=vy,
                           closure=Closure(momentum=cl, loss=NoLoss()))
        for name in ("residual", "a", "ap", "k", "kp", "W"):
            np.testing.assert_allclose(getattr(s1, name), getattr(s2, name), rtol=1e-10,
                                       atol=1e-12, err_msg=name)


def test_classical_and_wilson_walker_differ_when_F_is_below_one():
    ww, cl = WilsonWalker(), Classical()
    a = np.linspace(0.05, 0.95, 50)
    for F in (0.3, 0.6, 0.9):
        assert np.all(np.abs(ww.thrust_coefficient(a, F) - cl.thrust_coefficient(a, F)) > 1e-4)
        k = np.linspace(0.05, 5.0, 50)
        assert np.all(np.abs(ww.axial_induction(k, F) - cl.axial_induction(k, F)) > 1e-5)
        aa = ww.axial_induction(k, F)
        assert np.all(np.abs(ww.swirl_fraction(0.1, aa, F) - cl.swirl_fraction(0.1, aa, F)) > 1e-5)
    st, polar, vx, vy = _stalled_station_case(Prandtl())
    phi = np.full(5, np.radians(8.0))
    s1 = station_state(phi, st=st, polar=polar, pitch=0.0, vx=vx, vy=vy,
                       closure=Closure(momentum=ww, loss=Prandtl()))
    s2 = station_state(phi, st=st, polar=polar, pitch=0.0, vx=vx, vy=vy,
                       closure=Closure(momentum=cl, loss=Prandtl()))
    tipward = s1.F < 0.95
    assert tipward.sum() >= 2
    assert np.all(np.abs(s1.a - s2.a)[tipward] > 1e-3)


# --------------------------------------------------------------------------- swirl closure


def _light_loading_station(sigma_scale, cone_deg, loss):
    """Stations whose drag-free closure is in light loading."""
    s = np.array([0.35, 0.55, 0.75, 0.9])
    chord = sigma_scale * np.array([0.10, 0.07, 0.05, 0.04])
    st = station_namespace(s=s, chord=chord, twist=np.radians([10.0, 5.0, 2.0, 0.5]), R=1.0,
                           R_hub=0.1, cone=np.radians(cone_deg))

    def polar(alpha):
        return 2 * np.pi * alpha, 0.0 * alpha  # thin aerofoil, no drag

    return st, polar, Closure(momentum=WilsonWalker(), loss=loss)


@pytest.mark.parametrize("cone_deg", [0.0, 2.5, 6.0])
@pytest.mark.parametrize("sigma_scale", [0.5, 1.0])
@pytest.mark.parametrize("model", [WilsonWalker(), Classical()], ids=_model_id)
@pytest.mark.parametrize("loss", [NoLoss(), Prandtl()], ids=["NoLoss", "Prandtl"])
def test_swirl_closure_reduces_to_a76_in_light_loading(cone_deg, sigma_scale, model, loss):
    """Tangential balance = A.76 (a' = a tan φ/(λ_r cos δ)), A.74 (a' = aF tan φ/(λ_r cos δ)).

    In this code's k-form with the seed's precone closure, k carries cos δ and k' carries
    1/cos δ, so without drag k'/k = tan²φ / cos²δ at *any* φ and, in light loading,
    a'/(1 + a') = a tan²φ / ((1 − a) cos²δ) (Wilson–Walker; ×F for the classical model).
    At a root of the residual, tan φ = (1 − a) cos δ / (λ_r (1 + a')) with
    λ_r = Ω s cos δ / V (A.13, A.16), which turns that into A.76 / A.74.
    """
    st, polar, _ = _light_loading_station(sigma_scale, cone_deg, loss)
    # the seed's reading (its precone closure, drag-free induction): A.76 is its equation
    closure = dataclasses.replace(SEED.closure, momentum=model, loss=loss)
    delta = np.radians(cone_deg)
    V, omega = 8.0, 7.0 * 8.0  # λ = 7 at s = R = 1 (rotor-plane λ_r below)
    vx = np.full(st.s.size, V * np.cos(delta))
    vy = omega * st.s * np.cos(delta)
    lam_r = omega * st.s * np.cos(delta) / V
    # identity at arbitrary φ (light loading checked)
    for phi0 in np.radians([4.0, 7.0, 12.0]):
        phi = np.full(st.s.size, phi0)
        x = station_state(phi, st=st, polar=polar, closure=closure, pitch=0.0, vx=vx, vy=vy)
        np.testing.assert_allclose(x.kp / x.k, np.tan(phi) ** 2 / np.cos(delta) ** 2, rtol=1e-12)
        light = x.k <= model.k_switch(x.F)
        frac = x.ap / (1 + x.ap)
        fF = x.F if isinstance(model, Classical) else 1.0
        expect = fF * x.a * np.tan(phi) ** 2 / ((1 - x.a) * np.cos(delta) ** 2)
        np.testing.assert_allclose(frac[light], np.broadcast_to(expect, frac.shape)[light],
                                   rtol=1e-12)
    # at the solution: A.76 / A.74 exactly
    ctx = StationContext(st=st, polar=polar, closure=closure, pitch=0.0, vx=vx, vy=vy)
    sol = reference.solve_phi(ctx)
    assert np.all(sol.region == reference.WINDMILL)
    x = ctx.state(sol.phi)
    assert np.all(np.abs(x.residual) < 1e-12)
    assert np.all(x.a < model.a_c), "case meant to be in light loading"
    np.testing.assert_allclose(np.tan(sol.phi), (1 - x.a) * np.cos(delta) / (lam_r * (1 + x.ap)),
                               rtol=1e-10)
    fF = x.F if isinstance(model, Classical) else 1.0
    a76 = fF * x.a * np.tan(sol.phi) / (lam_r * np.cos(delta))
    np.testing.assert_allclose(x.ap, a76, rtol=1e-10)


def test_swirl_closure_departs_from_a76_in_heavy_loading():
    """Above a_c the tangential balance is used, not A.76 (which is wrong there)."""
    st, polar, closure = _light_loading_station(6.0, 0.0, NoLoss())
    vx = np.full(st.s.size, 8.0)
    vy = 56.0 * st.s
    ctx = StationContext(st=st, polar=polar, closure=closure, pitch=0.0, vx=vx, vy=vy)
    sol = reference.solve_phi(ctx)
    x = ctx.state(sol.phi)
    heavy = x.a > 0.45
    assert heavy.any()
    lam_r = vy / vx
    a76 = x.a * np.tan(sol.phi) / lam_r
    # the tangential balance a'/(1+a') = σ' C_L / (4 F cos φ) holds everywhere
    np.testing.assert_allclose(x.ap / (1 + x.ap), st.sigma * x.cl / (4 * x.F * np.cos(sol.phi)),
                               rtol=1e-12)
    assert np.all(np.abs(x.ap[heavy] / a76[heavy] - 1.0) > 0.02)


# --------------------------------------------------------------------------- drag switch


@pytest.mark.parametrize("model", [WilsonWalker(), Classical()], ids=_model_id)
@pytest.mark.parametrize("loss", [NoLoss(), Prandtl(), Xu()], ids=["NoLoss", "Prandtl", "Xu"])
def test_drag_closure_with_zero_drag_equals_drag_free_closure(model, loss):
    st, _, _ = _light_loading_station(3.0, 2.5, loss)

    def polar(alpha):
        return 2 * np.pi * np.sin(alpha) * np.cos(alpha), 0.0 * alpha

    vx = np.full(st.s.size, 9.0)
    vy = 60.0 * st.s
    phi = np.radians(np.linspace(-29.0, 119.0, 38))[:, None] + 0 * st.s  # avoids 0 and 90°
    kw = dict(st=st, polar=polar, pitch=0.02, vx=vx, vy=vy)
    for row in phi:
        on = station_state(row, closure=Closure(momentum=model, loss=loss, drag_in_induction=True),
                           **kw)
        off = station_state(row, closure=Closure(momentum=model, loss=loss), **kw)
        for name in ("residual", "a", "ap", "k", "kp", "W", "F"):
            np.testing.assert_array_equal(getattr(on, name), getattr(off, name), err_msg=name)


def test_drag_closure_with_zero_drag_equals_drag_free_closure_in_the_solver():
    from rotoropt.polars.options import PolarOptions

    rotor = synthetic_rotor(n_stations=12, precone_deg=2.5)
    res = []
    for drag in (True, False):
        opts = AnalysisOptions(polars=PolarOptions(frictionless=True),
                               closure=Closure(drag_in_induction=drag))
        res.append(BEMTModel(rotor, opts).solve(8.0, 14.0, 0.0))
    assert res[0].power == pytest.approx(res[1].power, rel=1e-12)
    assert res[0].thrust == pytest.approx(res[1].thrust, rel=1e-12)
    np.testing.assert_allclose(res[0].phi_points, res[1].phi_points, rtol=0, atol=1e-12)
    # ... and with drag the switch does change the solution
    dr = [BEMTModel(rotor, AnalysisOptions(closure=Closure(drag_in_induction=d))).solve(8.0, 14.0, 0.0)
          for d in (True, False)]
    assert abs(dr[0].power / dr[1].power - 1.0) > 1e-5


# --------------------------------------------------------------------------- yaw and sectors


def test_wind_components_at_zero_yaw_are_the_axisymmetric_ones():
    s = np.linspace(2.0, 40.0, 7)
    delta = np.radians(2.5)
    geo = dict(x_az=-s * np.sin(delta), y_az=0 * s, z_az=s * np.cos(delta), cone=np.full(7, delta))
    for psi in np.radians([0.0, 33.0, 90.0, 200.0]):
        vx, vy = wind_components(10.0, 1.2, psi, **geo)
        np.testing.assert_allclose(vx, 10.0 * np.cos(delta), rtol=1e-15)
        np.testing.assert_allclose(vy, 1.2 * s * np.cos(delta), rtol=1e-15)
        vx1, vy1 = wind_components(10.0, 1.2, psi, yaw=1e-12, **geo)
        np.testing.assert_allclose(vx1, vx, rtol=0, atol=1e-10)
        np.testing.assert_allclose(vy1, vy, rtol=0, atol=1e-10)
        # A.11 in the exact form: Vx = V (cos γ cos δ + sin γ sin ψ sin δ), Vy = Ω r − V sin γ cos ψ
        g = np.radians(20.0)
        vx2, vy2 = wind_components(10.0, 1.2, psi, yaw=g, **geo)
        np.testing.assert_allclose(
            vx2, 10.0 * (np.cos(g) * np.cos(delta) + np.sin(g) * np.sin(psi) * np.sin(delta)),
            rtol=1e-14)
        np.testing.assert_allclose(vy2, 1.2 * s * np.cos(delta) - 10.0 * np.sin(g) * np.cos(psi),
                                   rtol=1e-13)


def test_yawed_path_at_zero_yaw_equals_zero_yaw_path():
    rotor = synthetic_rotor(n_stations=14, precone_deg=2.5)
    V, rpm, pitch = 8.0, 14.0, 1.0
    base = BEMTModel(rotor, AnalysisOptions()).solve(V, rpm, pitch)
    explicit = BEMTModel(rotor, AnalysisOptions(yaw_deg=0.0)).solve(V, rpm, pitch)
    assert explicit.power == base.power and explicit.thrust == base.thrust
    tiny = BEMTModel(rotor, AnalysisOptions(yaw_deg=1e-9))  # yawed: 4 sectors by default
    assert tiny.n_sectors == 4
    r = tiny.solve(V, rpm, pitch)
    for name in ("power", "thrust", "torque", "root_flap_moment"):
        assert getattr(r, name) == pytest.approx(getattr(base, name), rel=1e-10), name
    np.testing.assert_allclose(r.stations.a, base.stations.a, rtol=0, atol=1e-10)


def test_sector_averaging_of_axisymmetric_inflow_equals_one_sector():
    rotor = synthetic_rotor(n_stations=14, precone_deg=2.5)
    one = BEMTModel(rotor, AnalysisOptions(n_sectors=1))
    four = BEMTModel(rotor, AnalysisOptions(n_sectors=4))
    assert (one.n_sectors, four.n_sectors) == (1, 4)
    for V, rpm, pitch in ((8.0, 14.0, 0.0), (12.0, 16.0, 8.0), (5.0, 6.0, -2.0)):
        r1, r4 = one.solve(V, rpm, pitch), four.solve(V, rpm, pitch)
        for name in ("power", "thrust", "torque", "root_flap_moment", "cp", "ct"):
            assert getattr(r4, name) == pytest.approx(getattr(r1, name), rel=1e-10, abs=1e-10), name
        for key in ("a", "ap", "phi", "Np", "Tp", "flap_moment"):
            np.testing.assert_allclose(getattr(r4.stations, key), getattr(r1.stations, key),
                                       rtol=1e-10, atol=1e-10)
    # and the sectors do see yaw when there is some
    r_yaw = BEMTModel(rotor, AnalysisOptions(yaw_deg=20.0, n_sectors=4)).solve(8.0, 14.0, 0.0)
    assert r_yaw.power < 0.97 * one.solve(8.0, 14.0, 0.0).power


# --------------------------------------------------------------------------- tip loss


def test_prandtl_factor_is_between_zero_and_one_and_vanishes_at_the_tip():
    B, R, Rh = 3, 63.0, 1.5
    s = np.linspace(Rh + 1e-3, R - 1e-3, 400)
    for phi in np.radians([-20.0, 1.0, 5.0, 15.0, 45.0, 90.0, 150.0]):
        F = Prandtl().factor(B, s, R, Rh, phi)
        assert np.all((F > 0.0) & (F <= 1.0))  # = 1 to rounding where exp(−f) underflows
        assert np.all(np.isfinite(F))
        assert np.all(F[s > 0.9 * R] < 1.0)
    # F → 0 at both ends, exactly 0 at s = R
    assert float(Prandtl().factor(B, R, R, Rh, np.radians(8.0))) == 0.0
    tip = Prandtl(hub=False).factor(B, R - np.logspace(-1, -8, 8), R, Rh, np.radians(8.0))
    assert np.all(np.diff(tip) < 0) and tip[-1] < 1e-3
    # negative inflow: same factor as positive (|sin φ|)
    np.testing.assert_allclose(Prandtl().factor(B, s, R, Rh, -0.1), Prandtl().factor(B, s, R, Rh, 0.1))


def test_prandtl_factor_is_smooth_where_the_seed_cuts_off_at_f_7():
    """No jump at f = 7 (the seed's cut-off): value and slope continuous there."""
    B, R, phi = 3, 63.0, np.radians(6.0)
    s7 = R / (1.0 + 14.0 * np.sin(phi) / B)  # f_tip = B (R − s) / (2 s sin φ) = 7
    f = B * (R - s7) / (2 * s7 * np.sin(phi))
    assert f == pytest.approx(7.0)
    h = 1e-4
    s = s7 + h * np.arange(-3, 4)
    F = prandtl(B, R - s, s, phi)
    assert np.all(F < 1.0)
    d1 = np.diff(F) / h
    # the slope varies smoothly: second differences tiny compared with a jump of 1 − F(7)
    assert np.max(np.abs(np.diff(d1))) * h < 1e-9
    assert 1.0 - F[3] > 5e-4  # not cut off to 1


def test_xu_tip_factor_continuous_at_07R_unless_published():
    B, R, Rh = 3, 63.0, 1.5
    phi = np.radians(8.0)
    eps = 1e-4
    x = np.array([0.7 - eps, 0.7 + eps]) * R
    sharp = dict(span_width=1e-7)
    cont = Xu(**sharp).tip_factor(B, x, R, Rh, phi)
    pub = Xu(published=True, **sharp).tip_factor(B, x, R, Rh, phi)
    assert abs(cont[1] - cont[0]) < 1e-3
    assert abs(pub[1] - pub[0]) > 0.15
    # default blend: continuous form has no step bigger than its local slope explains
    xs = np.linspace(0.6, 0.8, 2001) * R
    Fd = Xu().tip_factor(B, xs, R, Rh, phi)
    assert np.max(np.abs(np.diff(Fd))) < 1e-3
    Fp = Xu(published=True).tip_factor(B, xs, R, Rh, phi)
    assert Fp[xs < 0.66 * R].min() - Fp[xs > 0.74 * R].max() > 0.15
    # outboard pre-stall form ½ (F_tip^0.85 + 0.5)
    ft = prandtl(B, R - 0.9 * R, 0.9 * R, phi)
    assert float(Xu().tip_factor(B, 0.9 * R, R, Rh, phi)) == pytest.approx(
        0.5 * (ft**0.85 + 0.5), rel=1e-8)


def test_xu_post_stall_factor_is_08_outboard_of_08R_and_1_inboard():
    B, R, Rh = 3, 63.0, 1.5
    phi = np.radians(30.0)
    a_s = np.radians(14.0)
    stalled = a_s + np.radians(10.0)
    xu = Xu()
    # (the switch at 0.8R is a logistic blend of width 0.01 R: 1e-8 at 0.9R)
    outboard = xu.tip_factor(B, np.array([0.9, 0.95, 0.99]) * R, R, Rh, phi, stalled, a_s)
    np.testing.assert_allclose(outboard, 0.8, atol=1e-7)
    inboard = xu.tip_factor(B, np.array([0.3, 0.5, 0.7]) * R, R, Rh, phi, stalled, a_s)
    np.testing.assert_allclose(inboard, 1.0, atol=1e-7)
    # pre-stall at the same stations is the Prandtl-based form, not 0.8
    attached = xu.tip_factor(B, 0.9 * R, R, Rh, phi, a_s - np.radians(10.0), a_s)
    assert abs(float(attached) - 0.8) > 0.02
    # factor() multiplies in Prandtl's hub factor
    full = xu.factor(B, 0.9 * R, R, Rh, phi, stalled, a_s)
    hub = Prandtl().hub_factor(B, 0.9 * R, R, Rh, phi)
    assert float(full) == pytest.approx(0.8 * float(hub), abs=1e-7)
