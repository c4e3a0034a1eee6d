"""IPOPT's derivatives of the SAND problem, taken through the lifted station chord and twist.

:meth:`rotoropt.nlp.sand.BuiltProblem.derivative_functions` writes the constraint
Jacobian and the Lagrangian Hessian with respect to w = (x, station chord, station
twist) and chains them through the constant B-spline basis. They must equal
CasADi's automatic derivatives with respect to x (to rounding: the same terms summed in
another order), and a solve with them must reach the optimum the automatic ones reach.

Tolerances. The functions agree to 1e-12 relative (observed ≲ 2e-15). The two solves
take the same IPOPT steps up to rounding, which moves the iterates in the last bits and
can change the number of iterations by one or two; both stop within IPOPT's tol = 1e-9
of the same optimum, so C_P agrees to 1e-9, the design to 1e-6 and the shadow prices to
1e-5 relative (observed ~1e-10, 1e-8 and 1e-7).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from rotors import synthetic_rotor

from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp import sand
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.spec import SANDProblem


def _dense(v) -> np.ndarray:
    return np.array(ca.densify(v), float)


@pytest.fixture(scope="module")
def synthetic_model():
    return BEMTModel(synthetic_rotor(n_stations=16))


def _many_constraints(model) -> SANDProblem:
    """Two points, free λ and θ at the first, chord and twist free, every coupling kind:
    the root flap moment (ξ couples the root twist and the pitch with every station),
    thrust, slopes, stall margin, induction, solidity, power."""
    cons = [Constraint("thrust", 2.0e5), Constraint("root_flap_moment", 2.0e6),
            Constraint("max_chord", 4.0), Constraint("chord_slope", 0.6),
            Constraint("twist_slope", 3.0), Constraint("stall_margin", 3.0),
            Constraint("max_induction", 0.4), Constraint("tip_speed", 80.0, point=0),
            Constraint("solidity_max", 0.3), Constraint("power_min", 1e5)]
    points = [OperatingSpec(wind=10.0, tsr=7.0, tsr_bounds=(5.0, 9.0), pitch_bounds=(-5, 10),
                            pitch_deg=1.0),
              OperatingSpec(wind=8.0, tsr=8.0, weight=0.5)]
    dv = DesignVariables(chord_points=6, twist_points=6, freeze_root_twist=True)
    return SANDProblem(model, points, dv, objective="min_root_flap_moment", constraints=cons)


def test_lifted_derivatives_equal_casadis_automatic_ones(synthetic_model):
    prob = _many_constraints(synthetic_model)
    b = prob.built()
    a = prob.arguments(b)
    lifted = b.solver(lifted=True)
    auto = b.solver(lifted=False)
    rng = np.random.default_rng(1)
    x = a.x0 * (1.0 + 1e-2 * rng.standard_normal(a.x0.size))
    lam = rng.standard_normal(b.g.shape[0])
    for name in ("nlp_grad_f", "nlp_jac_g", "nlp_hess_l"):
        args = [x, b.parameters(a.p)] + ([0.7, lam] if name == "nlp_hess_l" else [])
        mine = lifted.get_function(name)(*args)
        ref = auto.get_function(name)(*args)
        mine, ref = (mine if isinstance(mine, (list, tuple)) else [mine],
                     ref if isinstance(ref, (list, tuple)) else [ref])
        for u, v in zip(mine, ref):
            u, v = _dense(u), _dense(v)
            assert u.shape == v.shape, name
            assert np.all(np.isfinite(u)), name
            np.testing.assert_allclose(u, v, rtol=0, atol=1e-12 * max(1.0, np.abs(v).max()),
                                       err_msg=name)


def _same_optimum(a, b):
    assert a.status == b.status == "optimal", (a.message, b.message)
    np.testing.assert_allclose(a.cp, b.cp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.chord, b.chord, rtol=0, atol=1e-6)
    np.testing.assert_allclose(a.twist_deg, b.twist_deg, rtol=0, atol=1e-6)
    np.testing.assert_allclose([r.shadow_price for r in a.constraints],
                               [r.shadow_price for r in b.constraints], rtol=1e-5, atol=1e-12)
    assert [r.active for r in a.constraints] == [r.active for r in b.constraints]


def _solve(prob, lifted, monkeypatch):
    with monkeypatch.context() as mp:
        mp.setattr(sand, "LIFTED_DERIVATIVES", lifted)
        return prob.solve()


def test_iea15_design_with_lifted_derivatives_reaches_the_same_optimum(monkeypatch):
    """The benchmark's design (8 + 8 control points, chord cap, thrust ≤ 0.8 × reference)
    on the bundled IEA-15-240-RWT, one sector."""
    rotor = load_turbine("IEA-15-240-RWT").replace(precone_deg=0.0, tilt_deg=0.0)
    model = BEMTModel(rotor, AnalysisOptions(tilt=False, shear=False, precurve=False,
                                             n_sectors=1))
    rpm = 9.0 * 10.0 / model.rotor_radius * 30.0 / np.pi
    T0 = model.solve(10.0, rpm, 0.0).thrust
    prob = SANDProblem(model, [OperatingSpec(10.0, tsr=9.0)],
                       DesignVariables(chord_points=8, twist_points=8),
                       constraints=[Constraint("max_chord", float(rotor.blade.chord.max())),
                                    Constraint("thrust", 0.8 * T0, name="thrust cap")])
    new = _solve(prob, True, monkeypatch)
    old = _solve(prob, False, monkeypatch)
    _same_optimum(new, old)
    assert any(r.active for r in new.constraints if r.name == "thrust cap")


def test_schedule_with_lifted_derivatives_is_the_same_schedule(monkeypatch):
    """A frozen blade (the schedule's problem): nothing is lifted, and the schedule is the
    same with either set of functions."""
    from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
    from rotoropt.schedule.optimal import ScheduleOptimizer

    rotor = load_turbine("IEA-15-240-RWT")
    model = BEMTModel(rotor, AnalysisOptions(tilt=False, shear=False, n_sectors=1))
    spec = control_spec_from_turbine(turbine_metadata(rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None)
    winds = np.array([5.0, 9.0, 12.0, 18.0])
    out = {}
    for lifted in (True, False):
        with monkeypatch.context() as mp:
            mp.setattr(sand, "LIFTED_DERIVATIVES", lifted)
            sand.clear_built()
            out[lifted] = ScheduleOptimizer(model, spec).run(winds)
    assert out[True].ok and out[False].ok
    for col in ("power", "thrust", "rpm", "pitch_deg"):
        np.testing.assert_allclose(out[True].column(col), out[False].column(col), rtol=1e-8,
                                   atol=1e-9, err_msg=col)
