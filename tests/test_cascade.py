"""The cascade correction Δα_c = Δα₁ + Δα₂ (A.57–A.59, bemt.cascade_correction), optional
(``Closure(cascade=True)``), against its formula and its limit as the solidity goes to 0.

Formula (``../shared/bemt-equations.md``, the reconstruction of the unreadable A.59):
Δα₁ = B A_a cos φ₀ / (2π r c) with A_a = 0.68 c t_max, i.e. Δα₁ = 0.68 σ (t/c) cos φ₀ with
σ = B c / (2π r); Δα₂ = ¼ [atan((1 − a) cos δ / (λ_r (1 + 2a'))) − atan((1 − a) cos δ / λ_r)];
φ₀ the inflow angle without swirl, tan φ₀ = tan φ (1 + a').
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from rotors import station_namespace, synthetic_rotor

import rotoropt as ro
from rotoropt.bemt import Closure, cascade_correction, station_state

CASCADE = ro.AnalysisOptions(closure=Closure(cascade=True))


def test_formula_in_terms_of_solidity_and_its_parts():
    B, r, c, tc = 3, np.array([5.0, 20.0, 38.0]), np.array([3.0, 2.0, 1.0]), 0.21
    phi0, a, ap = np.array([0.6, 0.2, 0.1]), np.array([0.2, 0.3, 0.33]), np.array([0.1, 0.02, 0.005])
    lam = np.array([1.5, 5.0, 9.0])
    sigma = B * c / (2 * np.pi * r)
    d1 = 0.68 * sigma * tc * np.cos(phi0)
    x = (1 - a) / lam
    d2 = 0.25 * (np.arctan(x / (1 + 2 * ap)) - np.arctan(x))
    got = cascade_correction(phi0, a, ap, lam, 1.0, B=B, r=r, chord=c, thickness=tc)
    np.testing.assert_allclose(got, d1 + d2, rtol=1e-14)
    assert np.all(d2 < 0) and np.all(d1 > 0)
    # no swirl: only the thickness term; no thickness: only the swirl term
    np.testing.assert_allclose(
        cascade_correction(phi0, a, 0.0 * ap, lam, 1.0, B=B, r=r, chord=c, thickness=tc), d1,
        rtol=1e-15)
    np.testing.assert_allclose(
        cascade_correction(phi0, a, ap, lam, 1.0, B=B, r=r, chord=c, thickness=0.0), d2,
        rtol=1e-15)
    # cos δ enters Δα₂ only, as (1 − a) cos δ
    cd = np.cos(np.radians(4.0))
    xd = (1 - a) * cd / lam
    np.testing.assert_allclose(
        cascade_correction(phi0, a, ap, lam, cd, B=B, r=r, chord=c, thickness=tc),
        d1 + 0.25 * (np.arctan(xd / (1 + 2 * ap)) - np.arctan(xd)), rtol=1e-14)
    # the same expression on CasADi symbols
    sym = ca.SX.sym("p", 3)
    f = ca.Function("casc", [sym], [cascade_correction(sym[0], sym[1], sym[2], 5.0, 1.0, B=B,
                                                       r=20.0, chord=2.0, thickness=tc)])
    assert float(f([0.2, 0.3, 0.02])) == pytest.approx(float(got[1]), rel=1e-14)


def test_station_state_adds_the_correction_to_the_angle_of_attack():
    """At a given φ the corrected α is the plain α plus Δα_c evaluated with the plain state's
    a and a' (A.55–A.56: α = φ − β − θ + Δα); λ_r = V_y / V_x."""
    st = station_namespace(s=[6.0, 15.0, 30.0], chord=[2.5, 2.0, 1.2], twist=np.radians(4.0),
                           R=40.0, R_hub=2.0, thickness=[0.35, 0.24, 0.18])

    def polar(alpha):
        return 2 * np.pi * alpha, 0.01 + 0.0 * alpha

    phi = np.radians([30.0, 14.0, 7.0])
    vx, vy = np.full(3, 8.0), 14.0 * np.pi / 30 * st.s
    kw = dict(st=st, polar=polar, pitch=np.radians(1.0), vx=vx, vy=vy)
    plain = station_state(phi, closure=Closure(), **kw)
    corr = station_state(phi, closure=Closure(cascade=True), **kw)
    phi0 = np.arctan(np.tan(phi) * (1 + plain.ap))
    d_alpha = cascade_correction(phi0, plain.a, plain.ap, vy / vx, 1.0, B=3, r=st.s,
                                 chord=st.chord, thickness=st.thickness)
    np.testing.assert_allclose(corr.alpha - plain.alpha, d_alpha, rtol=1e-12, atol=0)
    assert np.all(np.abs(d_alpha) > 1e-3)
    np.testing.assert_allclose(corr.cl, 2 * np.pi * corr.alpha, rtol=1e-14)
    # without the flag the correction is exactly absent
    np.testing.assert_array_equal(plain.alpha, phi - st.twist - np.radians(1.0))


@pytest.fixture(scope="module")
def thin_rotors():
    """The synthetic rotor (t/c 0.2 at every station) with its chord scaled by ε."""
    base = synthetic_rotor(n_stations=10)
    return {eps: base.with_blade(chord=eps * base.blade.chord,
                                 relative_thickness=np.full(base.blade.n_stations, 0.2))
            for eps in (1e-2, 1e-3)}


def test_correction_vanishes_linearly_as_the_solidity_goes_to_zero(thin_rotors):
    """Solved with and without the correction, the difference of α at every station tends
    to the formula evaluated at the solution (error O(σ): measured 1.6e-2 at ε = 1e-2,
    1.6e-3 at 1e-3), Δα/ε tends to a limit, and the power changes by O(ε) (measured
    1.47e-4 and 1.44e-5)."""
    V, rpm = 8.0, 14.0
    errors, dpow, scaled = [], [], []
    for eps, rotor in thin_rotors.items():
        r0 = ro.BEMTModel(rotor).solve(V, rpm, 0.0)
        r1 = ro.BEMTModel(rotor, CASCADE).solve(V, rpm, 0.0)
        assert r0.converged and r1.converged and r1.windmill
        s0, s1 = r0.to_dict()["stations"], r1.to_dict()["stations"]
        d_alpha = np.radians(np.asarray(s1["alpha_deg"]) - np.asarray(s0["alpha_deg"]))
        a, ap = np.asarray(s1["a"]), np.asarray(s1["a_prime"])
        phi = np.radians(s1["phi_deg"])
        s = rotor.blade.span
        predicted = cascade_correction(np.arctan(np.tan(phi) * (1 + ap)), a, ap,
                                       rpm * np.pi / 30 * s / V, 1.0, B=3, r=s,
                                       chord=rotor.blade.chord, thickness=0.2)
        errors.append(np.max(np.abs(d_alpha / predicted - 1)))
        dpow.append(r1.power / r0.power - 1)
        scaled.append(d_alpha / eps)
    assert errors[0] < 0.03 and errors[1] < 0.003
    assert 8.0 < errors[0] / errors[1] < 12.0
    # Δα/ε: within 1 % between ε = 1e-2 and 1e-3 but at the tip station, where the loss
    # factor (a' ~ σ/F) keeps ε = 1e-2 less linear (measured 5.2 %)
    np.testing.assert_allclose(scaled[1][:-1], scaled[0][:-1], rtol=0.01)
    np.testing.assert_allclose(scaled[1][-1], scaled[0][-1], rtol=0.06)
    assert dpow[0] > 0 and 8.0 < dpow[0] / dpow[1] < 12.0


def test_cascade_thickness_falls_back_to_the_airfoils_relative_thickness():
    rotor = synthetic_rotor(n_stations=10)  # airfoil t/c 0.12, blade t/c None
    assert rotor.blade.relative_thickness is None
    assert rotor.airfoils["thin"].relative_thickness == 0.12
    explicit = rotor.with_blade(relative_thickness=np.full(10, 0.12))
    a = ro.BEMTModel(rotor, CASCADE).solve(8.0, 14.0, 0.0)
    b = ro.BEMTModel(explicit, CASCADE).solve(8.0, 14.0, 0.0)
    assert a.power == pytest.approx(b.power, rel=1e-12)


def test_cascade_without_any_thickness_is_a_clear_error():
    rotor = synthetic_rotor(n_stations=10)
    thin = rotor.airfoils["thin"]
    bare = rotor.replace(airfoils={"thin": ro.Airfoil(name=thin.name, polars=thin.polars)})
    assert bare.station_thickness() is None
    with pytest.raises(ro.InputError, match="relative thickness"):
        ro.BEMTModel(bare, CASCADE)
    # without the correction the thickness is not needed
    assert ro.BEMTModel(bare).solve(8.0, 14.0, 0.0).converged
