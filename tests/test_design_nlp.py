"""Checks the SAND design NLP (:mod:`rotoropt.nlp.spec`) must pass.

1. Glauert's optimum by design: a drag-free, loss-free, light-loading rotor with one
   free chord per station and frozen twist reaches the analytic optimum rotor.
2. Constrained designs satisfy every constraint, and the optimised blade re-analysed
   by the Newton and the float bracketing solvers gives the NLP's C_P.
3. Infeasible problems are not reported optimal.
4. The NLP's derivatives: the reduced gradient d C_P / d(control points) through the
   BEMT solve, and the exact Jacobian of the NLP's own functions, against central
   finite differences.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from rotors import linear_lift_polar, nrel5mw_rotor, synthetic_rotor
from test_glauert import BETZ, IDEAL, glauert_cp, glauert_design

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel
from rotoropt.bemt import solidity, trapezoid_weights
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.sand import bspline_basis
from rotoropt.nlp.spec import SANDProblem
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil
from rotoropt.rotor import Blade, Rotor

# =========================================================================== 1. Glauert

GL_R, GL_HUB, GL_B, GL_WIND = 50.0, 0.1, 3, 10.0
GL_N = 100
GL_BLADE_TSR, GL_BLADE_ALPHA = 7.5, np.radians(8.0)
IDEAL_OPTIONS = AnalysisOptions(polars=PolarOptions(frictionless=True), closure=IDEAL)


def _glauert_span(n: int = GL_N) -> np.ndarray:
    """n stations in (R_hub, R) clustered toward the tip, the last 1e-6 R inside it."""
    t = np.arange(1, n + 1) / (n + 1)
    s = GL_HUB + (GL_R - GL_HUB) * np.sin(0.5 * np.pi * t)
    s[-1] = GL_R * (1 - 1e-6)
    return s


def _ideal_rotor(n: int = GL_N) -> Rotor:
    """One blade for every TSR: twist = Glauert's φ at λ = 7.5 minus 8°, chord the Betz
    planform (a = 1/3, no wake rotation) at λ = 7.5 for C_L = 2π·8° — a start, not the
    optimum: the optimiser has to find the chord at each station."""
    s = _glauert_span(n)
    lam_r = GL_BLADE_TSR * s / GL_R
    _, _, phi = glauert_design(lam_r)
    phi_betz = np.arctan2(2.0 / 3.0, lam_r)
    cl = 2 * np.pi * GL_BLADE_ALPHA
    chord = 8 * np.pi * s * (1 - np.cos(phi_betz)) / (GL_B * cl)
    airfoil = Airfoil("linear", (linear_lift_polar(),))
    blade = Blade(span=s, chord=chord, twist_deg=np.degrees(phi - GL_BLADE_ALPHA),
                  airfoils=tuple((("linear", 1.0),) for _ in s), source="<glauert design>")
    return Rotor(n_blades=GL_B, hub_radius=GL_HUB, tip_radius=GL_R, blade=blade,
                 airfoils={"linear": airfoil}, name="glauert design", source="<glauert design>")


def _per_station_chord(n: int) -> DesignVariables:
    """Chord free at every station (root too) within wide bounds, twist frozen."""
    return DesignVariables(chord_points=n, twist_points=0, chord_bounds=(1e-3, 100.0),
                           freeze_root_chord=False)


@pytest.fixture(scope="module")
def ideal_model():
    return BEMTModel(_ideal_rotor(), IDEAL_OPTIONS)


# λ = 2 takes ~200 IPOPT iterations, ~7 s with the dense NLP of the sparsity bug below
# (0.5 s without it); 7.5 and 5 take ~30
@pytest.mark.parametrize("tsr", [7.5, 5.0, 2.0])
def test_per_station_chord_design_reaches_glauerts_optimum(ideal_model, tsr):
    """max C_P with C_D = 0, F = 1, no heavy-loading correction, no cone/tilt, linear lift.

    With the twist frozen, c·C_L(α) at each station is free, and the power of each
    annulus depends only on its own station: the discrete optimum puts every station
    on Glauert's optimum annulus, whatever the twist (the twist is the λ = 7.5 blade's;
    α ends between 8° and 14° at λ = 5, 32° at λ = 2, all on the linear part of the
    polar, which blends into stall around 40°).

    References. The model integrates by the trapezoid rule over [R_hub, stations, R]
    with zero load at both end nodes, so the C_P it can reach is the *same trapezoid
    sum* of the analytic integrand (8/λ²) a'(1 − a) λ_r³ at the stations: that is the
    reference, |ΔC_P| < 1e-7 (observed < 1e-13). The exact integral from 0 to λ
    (0.580849 at 7.5, 0.570387 at 5) differs from that sum by the trapezoid error on
    100 tip-clustered nodes, +2.1e-5 (λ = 7.5), +2.2e-5 (λ = 5), +2.35e-5 (λ = 2), plus
    the zero-load tip node (−6e-7) and the disc 0 < r < R_hub left out (−5e-8):
    |ΔC_P| < 3e-5.
    """
    model = ideal_model
    n = model.n_interior
    res = SANDProblem(model, [OperatingSpec(wind=GL_WIND, tsr=tsr)], _per_station_chord(n),
                      objective="max_cp").solve()
    assert res.status == "optimal", res.solver_status
    s = model.rotor.blade.span
    lam_r = tsr * s / GL_R
    a_g, ap_g, phi_g = glauert_design(lam_r)

    nodes = np.concatenate([[GL_HUB], s, [GL_R]]) * tsr / GL_R
    integrand = np.concatenate([[0.0], ap_g * (1 - a_g) * lam_r**3, [0.0]])
    cp_trapezoid = 8 / tsr**2 * (trapezoid_weights(nodes) @ integrand)
    cp_exact = glauert_cp(tsr)
    assert abs(cp_trapezoid - cp_exact) < 3e-5  # the two references (see the docstring)
    assert res.cp[0] == pytest.approx(cp_trapezoid, abs=1e-7)
    assert res.cp[0] == pytest.approx(cp_exact, abs=3e-5)
    assert res.objective == pytest.approx(res.cp[0], abs=1e-12)
    assert res.cp[0] < BETZ
    assert not any(r.active for r in res.constraints)  # only the a <= a_max safeguard

    # the induction at every station is Glauert's a(λ_r), the root of
    # λ_r² = (1 − a)(4a − 1)²/(1 − 3a): the power of an annulus is stationary in a, so
    # IPOPT's tol 1e-9 leaves a within ~1e-7 (observed 8e-8 to 2e-7); tolerance 1e-6
    p = model.parameters(GL_WIND, tsr * GL_WIND / GL_R, 0.0, res.chord,
                         np.radians(model.rotor.blade.twist_deg))
    out = model.outputs_function.call({"phi": res.phi[0], "p": p})
    a = np.array(out["a"]).ravel()
    ap = np.array(out["ap"]).ravel()
    np.testing.assert_allclose(lam_r**2, (1 - a_g) * (4 * a_g - 1) ** 2 / (1 - 3 * a_g),
                               rtol=1e-9)
    np.testing.assert_allclose(a, a_g, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ap, ap_g, rtol=1e-5)
    np.testing.assert_allclose(res.phi[0], phi_g, rtol=0, atol=1e-6)
    assert np.all(np.abs(np.array(out["residual"])) < 1e-9)
    assert np.all(np.array(out["cd"]) == 0.0)
    # lifting stations below stall, and an interior optimum (no chord at its bounds)
    alpha = np.degrees(np.array(out["alpha"]).ravel())
    assert alpha.min() > 0 and alpha.max() < 35
    assert np.all(np.array(out["cl"]) > 0)
    assert np.all((res.chord > 2e-3) & (res.chord < 50.0))


def test_per_station_design_keeps_the_nlp_sparse():
    """Each residual depends on its own φ and chord: with one chord variable per station,
    the constraint Jacobian and the Lagrangian Hessian must stay O(n), not O(n²).

    At n = 40 stations (80 variables) 240 Jacobian and 160 Hessian non-zeros suffice;
    measured 3360 and 4840.
    """
    model = BEMTModel(_ideal_rotor(40), IDEAL_OPTIONS)
    prob = SANDProblem(model, [OperatingSpec(wind=GL_WIND, tsr=7.5)], _per_station_chord(40))
    x, f, g, _x0 = prob.nlp_expressions()
    jac = ca.jacobian(g, x)
    lag = f + ca.dot(ca.MX.sym("lam", g.shape[0]), g)
    hess = ca.hessian(lag, x)[0]
    assert jac.nnz() <= 8 * x.shape[0]
    assert hess.nnz() <= 8 * x.shape[0]


# =========================================================================== 2. constraints

WIND = 10.0


@dataclasses.dataclass
class Case:
    """A rotor, its model, the design operating point, design variables and the
    constraint kinds that make sense on it."""

    name: str
    model: BEMTModel
    tsr: float
    variables: DesignVariables
    kinds: tuple

    @property
    def omega(self) -> float:
        return self.tsr * WIND / self.model.rotor_radius

    def spec(self, free_tsr: bool = False) -> OperatingSpec:
        bounds = (self.tsr - 2.0, self.tsr + 2.0) if free_tsr else None
        return OperatingSpec(wind=WIND, tsr=self.tsr, tsr_bounds=bounds)


ALL_KINDS = ("thrust", "root_flap_moment", "max_chord", "chord_monotonic", "chord_slope",
             "twist_slope", "stall_margin", "max_induction", "tip_speed", "solidity_max")


def _synthetic_case() -> Case:
    model = BEMTModel(synthetic_rotor(n_stations=20))
    return Case("synthetic", model, 7.0,
                DesignVariables(chord_points=8, twist_points=8, freeze_root_chord=False),
                ALL_KINDS)


def _nrel5mw_case() -> Case:
    model = BEMTModel(nrel5mw_rotor(tilt_deg=0.0))  # skips when ../shared is absent
    # no stall margin: its cylinder root sections make it infeasible (xfail test below)
    kinds = tuple(k for k in ALL_KINDS if k != "stall_margin")
    return Case("NREL 5-MW", model, 7.55,
                DesignVariables(chord_points=7, twist_points=7, freeze_root_chord=False), kinds)


@pytest.fixture(scope="module", params=["synthetic", "nrel5mw"])
def case(request):
    return _synthetic_case() if request.param == "synthetic" else _nrel5mw_case()


@pytest.fixture(scope="module")
def unconstrained(case):
    res = SANDProblem(case.model, [case.spec()], case.variables).solve()
    assert res.status == "optimal", res.solver_status
    return res


@pytest.fixture(scope="module")
def unconstrained_free_tsr(case):
    res = SANDProblem(case.model, [case.spec(free_tsr=True)], case.variables).solve()
    assert res.status == "optimal", res.solver_status
    return res


def _optimised_rotor(model: BEMTModel, res) -> Rotor:
    """The reference rotor with the designed chord and twist at the interior stations."""
    b = model.rotor.blade
    chord = b.chord.copy()
    twist = b.twist_deg.copy()
    chord[model.interior] = res.chord
    twist[model.interior] = res.twist_deg
    return model.rotor.with_blade(chord=chord, twist_deg=twist)


def _reanalyse(model: BEMTModel, res):
    """Re-analyse the optimised blade on a freshly built model: Newton with its checks
    (BEMTModel.solve) and the float bracketing solver (reference.solve_phi)."""
    m2 = BEMTModel(_optimised_rotor(model, res), model.options)
    V, rpm, pitch = WIND, float(res.rpm[0]), float(res.pitch_deg[0])
    newton = m2.solve(V, rpm, pitch)
    omega, th = rpm * RPM, np.radians(pitch)
    bracket = reference.solve_phi(m2.numeric_context(V, omega, th))
    totals = [float(x) for x in m2.totals_function(bracket.phi, m2.parameters(V, omega, th))]
    q = 0.5 * m2.rho * m2.area * V**3
    return m2, newton, bracket, totals[2] / q


def _check_reanalysis(model, res):
    m2, newton, bracket, cp_bracket = _reanalyse(model, res)
    assert newton.converged and newton.windmill
    assert np.all(bracket.region == reference.WINDMILL)
    assert newton.cp == pytest.approx(res.cp[0], abs=1e-6)
    assert cp_bracket == pytest.approx(res.cp[0], abs=1e-6)
    # the NLP sits on the bracketing solver's (physical, largest-φ) root
    np.testing.assert_allclose(bracket.phi, res.phi[0], rtol=0, atol=1e-7)
    assert newton.thrust == pytest.approx(res.thrust[0], rel=1e-6)
    assert newton.root_flap_moment == pytest.approx(res.root_flap_moment[0], rel=1e-6)
    return m2, newton


def test_unconstrained_design_beats_the_reference_blade_and_reanalyses(case, unconstrained):
    ref = case.model.solve(WIND, case.omega / RPM, 0.0)
    assert ref.converged
    res = unconstrained
    assert res.cp[0] >= ref.cp - 1e-9
    assert res.cp[0] < BETZ
    assert res.rpm[0] == pytest.approx(case.omega / RPM, rel=1e-12)
    _check_reanalysis(case.model, res)


def _slopes(x, y):
    return np.diff(y) / np.diff(x)


def test_constrained_design_satisfies_every_constraint(case, unconstrained_free_tsr):
    """All constraint kinds at once (rotor speed free), with bounds tighter than the
    unconstrained design's; each is checked on the re-analysed optimised blade and the
    designed distributions, not only on the NLP's own report."""
    model = case.model
    u = unconstrained_free_tsr
    x = model.rotor.blade.span[model.interior]
    B = model.rotor.n_blades
    bounds = {
        "thrust": 0.9 * u.thrust[0],
        "root_flap_moment": 0.9 * u.root_flap_moment[0],
        "max_chord": 0.9 * u.chord.max(),
        "chord_monotonic": 0.0,
        "chord_slope": 0.8 * float(np.max(np.abs(_slopes(x, u.chord)))),
        "twist_slope": 0.8 * float(np.max(np.abs(_slopes(x, u.twist_deg)))),
        "stall_margin": 3.0,
        "max_induction": 0.4,
        "tip_speed": 0.97 * u.rpm[0] * RPM * model.rotor_radius,
        "solidity_max": 0.9 * float(np.max(solidity(B, u.chord, x))),
    }
    bounds = {k: b for k, b in bounds.items() if k in case.kinds}
    cons = [Constraint(k, b) for k, b in bounds.items()]
    res = SANDProblem(model, [case.spec(free_tsr=True)], case.variables, constraints=cons).solve()
    assert res.status == "optimal", res.solver_status
    assert res.cp[0] <= u.cp[0] + 1e-9
    m2, an = _check_reanalysis(model, res)

    tol = 1e-6
    assert an.thrust <= bounds["thrust"] * (1 + tol)
    assert an.root_flap_moment <= bounds["root_flap_moment"] * (1 + tol)
    assert res.chord.max() <= bounds["max_chord"] * (1 + tol)
    i_max = int(np.argmax(model.rotor.blade.chord[model.interior]))
    assert np.all(np.diff(res.chord[i_max:]) <= tol)
    assert np.all(np.abs(_slopes(x, res.chord)) <= bounds["chord_slope"] * (1 + tol))
    assert np.all(np.abs(_slopes(x, res.twist_deg)) <= bounds["twist_slope"] * (1 + tol))
    if "stall_margin" in bounds:
        alpha = an.stations.alpha[model.interior]
        stall = m2.polars.alpha_stall[model.interior]
        assert np.all(alpha <= stall - np.radians(bounds["stall_margin"]) + tol)
    assert np.all(an.stations.a[model.interior] <= bounds["max_induction"] + tol)
    assert res.rpm[0] * RPM * model.rotor_radius <= bounds["tip_speed"] * (1 + tol)
    assert np.all(solidity(B, res.chord, x) <= bounds["solidity_max"] * (1 + tol))

    # the reports agree: every row within its bound, and the design is shaped by them
    for rep in res.constraints:
        lower = "negative" in rep.name or rep.kind in ("stall_margin", "power_min", "min_chord",
                                                      "solidity_min")
        slack = rep.value - rep.bound if lower else rep.bound - rep.value
        assert slack >= -tol * max(1.0, abs(rep.bound)), rep
        assert np.isfinite(rep.shadow_price)
        if not rep.active:
            assert rep.shadow_price == 0.0
    assert sum(r.active for r in res.constraints) >= 4


def test_stall_margin_on_a_blade_with_cylinder_root_sections_is_feasible():
    case = _nrel5mw_case()
    assert np.all(np.degrees(case.model.polars.alpha_stall) > 0)
    res = SANDProblem(case.model, [case.spec()], case.variables,
                      constraints=[Constraint("stall_margin", 3.0)]).solve()
    assert res.status == "optimal"


@pytest.fixture(scope="module")
def synthetic():
    return _synthetic_case()


@pytest.mark.parametrize("which", ["tip speed, fixed-speed point", "twist slope, frozen twist"])
def test_constraint_on_a_fixed_quantity_is_reported_and_changes_nothing(synthetic, which):
    """A cap on a quantity the design cannot change (the tip speed of a fixed-speed point,
    the twist slope of a frozen twist) is accepted, not refused: the design is optimal,
    the report gives the fixed value in closed form (Ω R = λ V = 56 m/s; the reference
    blade's twist slope), the cap is inactive with a zero shadow price, and the optimum is
    the one without the cap (C_P within 1e-8, IPOPT tol 1e-9), which the capped solve
    started from keeps."""
    if which.startswith("tip"):
        # the fixed-speed point first: in the other order IPOPT wanders, with CCBlade's
        # closure, onto the heavy-loading branch of the fixed point and stops locally
        # infeasible (the problem without the cap solves in both orders)
        points = [OperatingSpec(wind=8.0, tsr=7.0),
                  OperatingSpec(wind=WIND, tsr=7.0, tsr_bounds=(5.0, 9.0))]
        cons, dv = [Constraint("tip_speed", 80.0)], synthetic.variables
    else:
        points = [OperatingSpec(wind=WIND, tsr=7.0)]
        cons = [Constraint("twist_slope", 100.0)]
        dv = DesignVariables(chord_points=8, twist_points=0)
    # the capped problem starts from the free optimum: the problem has neighbouring local
    # optima (IPOPT's path from the reference blade, which rounding can change, decides
    # which one a cold start reaches), and the claim is that the cap leaves this one optimal
    free = SANDProblem(synthetic.model, points, dv).solve()
    res = SANDProblem(synthetic.model, points, dv, constraints=cons).solve(initial=free)
    assert res.status == "optimal" and free.status == "optimal", (res.message, free.message)
    reports = {r.name: r for r in res.constraints if not r.name.startswith("induction")}
    if which.startswith("tip"):
        fixed = reports["tip speed [point 0]"]
        assert fixed.value == pytest.approx(7.0 * 8.0, rel=1e-12)
        assert not fixed.active and fixed.shadow_price == 0.0
        assert not reports["tip speed [point 1]"].active
    else:
        m = synthetic.model
        s = m.rotor.blade.span[m.interior]
        slope = np.diff(m.rotor.blade.twist_deg[m.interior]) / np.diff(s)  # deg/m
        assert reports["twist slope"].value == pytest.approx(slope.max(), rel=1e-9)
        assert reports["twist slope (negative)"].value == pytest.approx(slope.min(), rel=1e-9)
        np.testing.assert_allclose(res.twist_deg, m.rotor.blade.twist_deg[m.interior],
                                   rtol=0, atol=1e-12)
        assert not any(r.active for r in reports.values())
    np.testing.assert_allclose(res.cp, free.cp, rtol=1e-8)
    np.testing.assert_allclose(res.chord, free.chord, rtol=1e-5)


# =========================================================================== 3. infeasible


def _infeasible_constraints(kind, ref):
    if kind == "power-thrust far":  # IPOPT runs out of iterations
        return [Constraint("power_min", 5 * ref.power, name="minimum power"),
                Constraint("thrust", 0.2 * ref.thrust, name="thrust cap")]
    if kind == "power-thrust":  # IPOPT detects the infeasibility
        return [Constraint("power_min", 1.5 * ref.power, name="minimum power"),
                Constraint("thrust", 0.5 * ref.thrust, name="thrust cap")]
    return [Constraint("min_chord", 5.0, name="chord floor"),
            Constraint("max_chord", 4.0, name="chord cap")]


INFEASIBLE = ["power-thrust far", "power-thrust", "chord"]


@pytest.fixture(scope="module")
def infeasible_results(synthetic):
    ref = synthetic.model.solve(WIND, synthetic.omega / RPM, 0.0)
    out = {}
    for kind in INFEASIBLE:
        cons = _infeasible_constraints(kind, ref)
        out[kind] = (cons, SANDProblem(synthetic.model, [OperatingSpec(wind=WIND, tsr=7.0)],
                                       synthetic.variables, constraints=cons).solve())
    return out


@pytest.mark.parametrize("kind", INFEASIBLE)
def test_infeasible_design_is_not_reported_optimal(infeasible_results, kind):
    _, res = infeasible_results[kind]
    assert res.status != "optimal"
    assert not res.optimal
    assert res.solver_status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@pytest.mark.parametrize("kind", INFEASIBLE)
def test_infeasible_design_says_so_and_names_the_constraints(infeasible_results, kind):
    cons, res = infeasible_results[kind]
    if kind != "power-thrust far":
        assert res.status == "infeasible"
    else:
        assert res.status in ("infeasible", "failed")
    for c in cons:
        assert c.name in res.message


# =========================================================================== 4. gradients


def test_reduced_gradient_through_the_bemt_solve_matches_finite_differences(synthetic):
    """d C_P / d(chord and twist control points) from ``sensitivity_function`` (implicit
    function theorem through the Newton solve) chained with the B-spline basis, against
    central differences of C_P re-solved by the float bracketing solver (tol 1e-13 rad).

    Step h = 1e-5 of the control point's scale: truncation O(h²) ~ 1e-10, solver noise
    ~1e-13/h ~ 1e-8 relative; tolerance 1e-7 relative to the gradient's largest entry
    (observed 3e-10 for chord, 2e-9 for twist), 1e-6 for Ω and pitch (observed 9e-9).
    """
    model = synthetic.model
    x = model.rotor.blade.span[model.interior]
    A = bspline_basis(x, 8)
    b = model.rotor.blade
    ctrl_c, *_ = np.linalg.lstsq(A, b.chord[model.interior], rcond=None)
    ctrl_t, *_ = np.linalg.lstsq(A, np.radians(b.twist_deg[model.interior]), rcond=None)
    V, omega, pitch = WIND, synthetic.omega, np.radians(1.0)
    q = 0.5 * model.rho * model.area * V**3
    n = model.n_interior

    def params(cc, ct):
        return model.parameters(V, omega, pitch, A @ cc, A @ ct)

    def cp_bracketing(pp):
        """C_P with φ from the float bracketing solver at p = [V, Ω, θ, chord, twist]."""
        chord, twist = pp[3:3 + n], pp[3 + n:]
        st = dataclasses.replace(model.stations, chord=chord, twist=twist,
                                 sigma=solidity(model.rotor.n_blades, chord, model.stations.s))
        sol = reference.solve_phi(model.numeric_context(pp[0], pp[1], pp[2], st=st))
        assert np.all(sol.region == reference.WINDMILL)
        return float(model.totals_function(sol.phi, pp)[2]) / (0.5 * model.rho * model.area
                                                               * pp[0] ** 3)

    p0 = params(ctrl_c, ctrl_t)
    totals, jac = model.sensitivity_function(model.cold_guess(V, omega), p0)
    jac = np.array(jac)
    assert float(totals[2]) / q == pytest.approx(cp_bracketing(p0), abs=1e-12)
    grad_c = jac[2, 3:3 + n] @ A / q
    grad_t = jac[2, 3 + n:] @ A / q

    def fd(i, which):
        h = 1e-5 * (np.max(np.abs(ctrl_c)) if which == "c" else 1.0)
        e = np.zeros(A.shape[1])
        e[i] = h
        if which == "c":
            return (cp_bracketing(params(ctrl_c + e, ctrl_t))
                    - cp_bracketing(params(ctrl_c - e, ctrl_t))) / (2 * h)
        return (cp_bracketing(params(ctrl_c, ctrl_t + e))
                - cp_bracketing(params(ctrl_c, ctrl_t - e))) / (2 * h)

    fd_c = np.array([fd(i, "c") for i in range(A.shape[1])])
    fd_t = np.array([fd(i, "t") for i in range(A.shape[1])])
    np.testing.assert_allclose(grad_c, fd_c, rtol=0, atol=1e-7 * np.max(np.abs(fd_c)))
    np.testing.assert_allclose(grad_t, fd_t, rtol=0, atol=1e-7 * np.max(np.abs(fd_t)))
    # rotor speed and pitch (columns 1 and 2 of p); C_P at fixed V
    for col, dx in ((1, 1e-6), (2, 1e-5)):
        e = np.zeros_like(p0)
        e[col] = dx
        slope = (cp_bracketing(p0 + e) - cp_bracketing(p0 - e)) / (2 * dx)
        assert jac[2, col] / q == pytest.approx(slope, rel=1e-6)


def test_nlp_jacobian_matches_finite_differences_at_the_initial_point(synthetic):
    """The exact gradient of f and Jacobian of g (IPOPT's inputs) against central
    differences of the same expressions, at the NLP's initial point, on a problem with
    free rotor speed and pitch, two operating points and most constraint kinds."""
    model = synthetic.model
    cons = [Constraint("thrust", 2e5), Constraint("root_flap_moment", 1.5e6, point=1),
            Constraint("max_chord", 4.0), Constraint("chord_slope", 0.6),
            Constraint("twist_slope", 3.0), Constraint("stall_margin", 3.0),
            Constraint("max_induction", 0.4), Constraint("tip_speed", 80.0, point=0),
            Constraint("solidity_max", 0.3), Constraint("power_min", 1e5)]
    points = [OperatingSpec(wind=WIND, tsr=7.0, tsr_bounds=(5.0, 9.0), pitch_bounds=(-5, 10),
                            pitch_deg=1.0),
              OperatingSpec(wind=8.0, tsr=8.0, weight=0.5)]
    prob = SANDProblem(model, points, synthetic.variables, constraints=cons)
    x, f, g, x0 = prob.nlp_expressions()
    fg = ca.Function("nlp_functions", [x], [f, g])
    jac = ca.Function("nlp_derivatives", [x], [ca.gradient(f, x), ca.jacobian(g, x)])
    grad, J = (np.array(ca.densify(v)) for v in jac(x0))
    grad = grad.ravel()
    fd_g = np.zeros_like(J)
    fd_f = np.zeros_like(grad)
    for i in range(x0.size):
        h = 1e-6 * max(1.0, abs(x0[i]))
        e = np.zeros_like(x0)
        e[i] = h
        fp, gp = fg(x0 + e)
        fm, gm = fg(x0 - e)
        fd_f[i] = (float(fp) - float(fm)) / (2 * h)
        fd_g[:, i] = (np.array(gp) - np.array(gm)).ravel() / (2 * h)
    assert x0.size > 40 and J.shape[0] > x0.size
    # errors: truncation O(h²) and rounding ~1e-16/h ~ 1e-10 relative to each row's size
    # (observed 4e-10)
    np.testing.assert_allclose(grad, fd_f, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(grad))))
    row_scale = np.maximum(1.0, np.max(np.abs(J), axis=1, keepdims=True))
    assert np.all(np.abs(J - fd_g) <= 1e-8 * row_scale)
