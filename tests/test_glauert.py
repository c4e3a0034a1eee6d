"""Glauert's optimum rotor: the ideal-rotor check every BEMT implementation must pass.

With C_D = 0, F = 1 (NoLoss), no heavy-loading correction and no precone, the
optimum annulus at local speed ratio λ_r has

    16 a³ − 24 a² + a (9 − 3 λ_r²) − 1 + λ_r² = 0,   a ∈ [1/4, 1/3],
    a' = (1 − 3a) / (4a − 1),

and the rotor's C_P = (8/λ²) ∫₀^λ a' (1 − a) λ_r³ dλ_r → 16/27 as λ → ∞.
"""

from __future__ import annotations

import numpy as np
import pytest
from rotors import linear_lift_polar, station_namespace
from scipy.integrate import quad
from scipy.optimize import brentq

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel
from rotoropt.bemt import Closure, NoLoss, StationContext, WilsonWalker, trapezoid_weights
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil
from rotoropt.rotor import Blade, Rotor

BETZ = 16.0 / 27.0
IDEAL = Closure(loss=NoLoss(), momentum=WilsonWalker(a_c=None))


def glauert_a(lam_r: float) -> float:
    """The root in [1/4, 1/3] of Glauert's cubic."""
    def f(a):
        return 16 * a**3 - 24 * a**2 + a * (9 - 3 * lam_r**2) - 1 + lam_r**2

    return brentq(f, 0.25, 1.0 / 3.0, xtol=1e-16, rtol=1e-15)


def glauert_ap(a):
    return (1 - 3 * a) / (4 * a - 1)


def glauert_cp(lam: float) -> float:
    """C_P = (8/λ²) ∫₀^λ a'(1 − a) λ_r³ dλ_r of the optimum rotor, by adaptive quadrature."""
    def integrand(x):
        a = glauert_a(x)
        return glauert_ap(a) * (1 - a) * x**3

    val, err = quad(integrand, 0.0, lam, epsabs=1e-13, epsrel=1e-12, limit=200)
    assert err < 1e-9
    return 8.0 / lam**2 * val


def glauert_design(lam_r):
    """a, a', φ of the optimum annulus at each λ_r."""
    a = np.array([glauert_a(x) for x in np.atleast_1d(lam_r)])
    ap = glauert_ap(a)
    phi = np.arctan((1 - a) / (np.atleast_1d(lam_r) * (1 + ap)))
    return a, ap, phi


# --------------------------------------------------------------------------- analytic optimum


def test_glauert_induction_goes_from_one_quarter_to_one_third():
    lam_r = np.concatenate([np.logspace(-3, 0, 20), np.linspace(1.5, 50, 30)])
    a, ap, _ = glauert_design(lam_r)
    assert np.all((a > 0.25) & (a < 1.0 / 3.0))
    assert np.all(np.diff(a) > 0)
    assert a[0] - 0.25 < 1e-3 and 1.0 / 3.0 - a[-1] < 1e-4
    # energy relation of the optimum annulus: a'(1 + a') λ_r² = a (1 − a)
    np.testing.assert_allclose(ap * (1 + ap) * lam_r**2, a * (1 - a), rtol=1e-9)


@pytest.mark.parametrize("lam, expected", [(5.0, 0.570387), (7.5, 0.580849)])
def test_glauert_power_coefficient_matches_the_published_values(lam, expected):
    assert glauert_cp(lam) == pytest.approx(expected, abs=6e-7)


def test_glauert_power_coefficient_increases_to_betz_and_never_exceeds_it():
    lams = np.array([0.5, 1, 2, 3, 5, 7.5, 10, 15, 20, 40, 100])
    cps = np.array([glauert_cp(x) for x in lams])
    assert np.all(np.diff(cps) > 0)
    assert np.all(cps < BETZ)
    assert BETZ - cps[-1] < 5e-4


# --------------------------------------------------------------------------- one station


@pytest.mark.parametrize("alpha_deg", [3.0, 7.0])
def test_station_state_reproduces_glauert_optimum_annulus(alpha_deg):
    """σ' C_L cos φ / (4 sin²φ) = a / (1 − a) at φ = atan((1 − a)/(λ_r (1 + a'))) is a root
    of the residual with exactly Glauert's a and a'."""
    lam_r = np.array([0.2, 0.5, 1.0, 2.0, 3.5, 5.0, 7.5, 10.0])
    a, ap, phi = glauert_design(lam_r)
    alpha_d = np.radians(alpha_deg)
    cl_d = 2 * np.pi * alpha_d
    k = a / (1 - a)
    sigma = 4 * k * np.sin(phi) ** 2 / (cl_d * np.cos(phi))
    B, R = 3, 1.0
    s = lam_r / lam_r.max() * 0.95 * R
    st = station_namespace(s=s, chord=sigma * 2 * np.pi * s / B, twist=phi - alpha_d, B=B, R=R,
                           R_hub=0.0)
    np.testing.assert_allclose(st.sigma, sigma, rtol=1e-14)

    def polar(alpha):
        return 2 * np.pi * alpha, 0.0 * alpha

    V = 7.0
    ctx = StationContext(st=st, polar=polar, closure=IDEAL, pitch=0.0, vx=np.full(s.size, V),
                         vy=V * lam_r)
    x = ctx.state(phi)
    assert np.all(np.abs(x.residual) < 1e-12)
    np.testing.assert_allclose(x.a, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x.ap, ap, rtol=1e-10)
    np.testing.assert_allclose(x.alpha, alpha_d, atol=1e-14)
    np.testing.assert_allclose(x.F, 1.0)
    # the bracketing solver finds that root (and no other windmill root above it)
    sol = reference.solve_phi(ctx)
    assert np.all(sol.region == reference.WINDMILL)
    np.testing.assert_allclose(sol.phi, phi, rtol=0, atol=1e-11)


# --------------------------------------------------------------------------- whole rotor

R_TIP, R_HUB, N_BLADES, DESIGN_TSR, WIND = 50.0, 0.5, 3, 7.5, 10.0
DESIGN_ALPHA = np.radians(6.0)
IDEAL_OPTIONS = AnalysisOptions(polars=PolarOptions(frictionless=True), closure=IDEAL)


def _ideal_span(n=60):
    """n stations in (R_hub, R) clustered toward the tip, the last 1e-6 R inside it."""
    t = np.arange(1, n + 1) / (n + 1)
    s = R_HUB + (R_TIP - R_HUB) * np.sin(0.5 * np.pi * t)
    s[-1] = R_TIP * (1 - 1e-6)
    return s


def _ideal_rotor(span, chord, twist_deg):
    airfoil = Airfoil("linear", (linear_lift_polar(),))
    blade = Blade(span=span, chord=chord, twist_deg=twist_deg,
                  airfoils=tuple((("linear", 1.0),) for _ in span), source="<glauert>")
    return Rotor(n_blades=N_BLADES, hub_radius=R_HUB, tip_radius=R_TIP, blade=blade,
                 airfoils={"linear": airfoil}, name="glauert", source="<glauert>")


@pytest.fixture(scope="module")
def glauert_blade():
    """A blade whose chord and twist realise Glauert's optimum at λ = 7.5, α = 6°."""
    s = _ideal_span()
    n = s.size
    # C_L at the design angle from the fitted spline the solver will use (not 2πα exactly)
    probe = BEMTModel(_ideal_rotor(s, np.ones(n), np.zeros(n)), IDEAL_OPTIONS)
    cl, cd = probe.polars.evaluate(np.full(n, DESIGN_ALPHA))
    assert np.all(cd == 0.0)
    assert cl[0] == pytest.approx(2 * np.pi * DESIGN_ALPHA, rel=1e-3)
    lam_r = DESIGN_TSR * s / R_TIP
    a, ap, phi = glauert_design(lam_r)
    k = a / (1 - a)
    sigma = 4 * k * np.sin(phi) ** 2 / (cl * np.cos(phi))
    rotor = _ideal_rotor(s, sigma * 2 * np.pi * s / N_BLADES, np.degrees(phi - DESIGN_ALPHA))
    return dict(model=BEMTModel(rotor, IDEAL_OPTIONS), a=a, ap=ap, phi=phi, lam_r=lam_r, s=s)


def test_designed_blade_solves_to_glauert_induction_at_design_tsr(glauert_blade):
    g = glauert_blade
    model = g["model"]
    omega = DESIGN_TSR * WIND / R_TIP
    r = model.solve(WIND, omega / RPM, 0.0)
    assert r.converged and r.windmill
    assert r.tsr == pytest.approx(DESIGN_TSR, rel=1e-14)
    np.testing.assert_allclose(r.phi_points, g["phi"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.stations.a, g["a"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(r.stations.ap, g["ap"], rtol=1e-6)
    np.testing.assert_allclose(r.stations.alpha, DESIGN_ALPHA, atol=1e-8)
    np.testing.assert_allclose(r.stations.cd, 0.0, atol=0)


def test_designed_blade_power_coefficient_is_glauerts(glauert_blade):
    """C_P of the solved blade against the analytic optimum.

    The solver integrates with the trapezoid rule over [R_hub, stations, R] with zero
    load at both end nodes. Given a exact at the stations, its C_P must equal the same
    trapezoid sum of the analytic integrand (8/λ²) a'(1 − a) λ_r³ to rounding (1e-10
    relative): that checks loads and integration. Against the exact integral
    0.580849 the differences are the trapezoid error on ~60 cosine-clustered nodes
    (O(h²), ~2e-5 here), the part 0 < r < R_hub left out (~6e-6: the integrand goes
    like λ_r² there) and the last panel to the zero-load tip node (the last station
    sits 1e-6 R inside the tip, < 1e-8): tolerance 1e-4.
    """
    g = glauert_blade
    model = g["model"]
    r = model.solve(WIND, DESIGN_TSR * WIND / R_TIP / RPM, 0.0)
    nodes = np.concatenate([[R_HUB], g["s"], [R_TIP]]) * DESIGN_TSR / R_TIP
    integrand = np.concatenate([[0.0], g["ap"] * (1 - g["a"]) * g["lam_r"] ** 3, [0.0]])
    cp_trapezoid = 8 / DESIGN_TSR**2 * (trapezoid_weights(nodes) @ integrand)
    assert r.cp == pytest.approx(cp_trapezoid, rel=1e-10)
    assert r.cp == pytest.approx(glauert_cp(DESIGN_TSR), abs=1e-4)
    assert r.cp == pytest.approx(0.580849, abs=1e-4)
    assert r.cp < BETZ


def test_ideal_rotor_power_never_exceeds_betz_in_a_tsr_sweep(glauert_blade):
    model = glauert_blade["model"]
    cps = []
    for lam in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 7.5, 8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0):
        r = model.solve(WIND, lam * WIND / R_TIP / RPM, 0.0)
        assert r.converged
        assert r.cp < BETZ, f"C_P = {r.cp} > 16/27 at TSR {lam}"
        if r.windmill:
            # no fixed blade beats the optimum rotor at its own TSR
            assert r.cp <= glauert_cp(lam) + 1e-4, lam
        cps.append(r.cp)
    assert max(cps) == pytest.approx(0.5808, abs=2e-3)
