"""Shadow prices of the design NLP against finite differences of the optimum.

For a constraint G ≤ b the price reported by :class:`rotoropt.nlp.spec.ConstraintReport` is
dJ*/db (J the objective: C_P per unit of b, and for C_P objectives also W of power
per unit of b). Each check re-solves the design with the bound moved by ±δ and
compares the central difference (J*(b + δ) − J*(b − δ)) / 2δ with the price.

δ = 0.5 % of the bound: the optimum is smooth in b while the active set does not
change, so the central difference is O(δ²) accurate (observed 1e-6 relative), and
IPOPT's tol 1e-9 adds ~1e-9/(2δ·price) ≲ 1e-5 relative. Tolerance 1 %.
"""

from __future__ import annotations

import numpy as np
import pytest
from rotors import synthetic_rotor

from rotoropt.analysis.operating import BEMTModel
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.spec import SANDProblem

WIND, TSR = 10.0, 7.0
REL_STEP = 5e-3
TOL = 1e-2


@pytest.fixture(scope="module")
def model():
    return BEMTModel(synthetic_rotor(n_stations=20))


VARIABLES = DesignVariables(chord_points=8, twist_points=8, freeze_root_chord=False)


def _solve(model, constraints, objective="max_cp"):
    res = SANDProblem(model, [OperatingSpec(wind=WIND, tsr=TSR)], VARIABLES,
                      objective=objective, constraints=constraints).solve()
    assert res.status == "optimal", (res.solver_status, res.message)
    return res


def _report(res, name):
    (rep,) = [r for r in res.constraints if r.name == name]
    return rep


@pytest.fixture(scope="module")
def unconstrained(model):
    return _solve(model, [])


def _q(model):
    """½ ρ V³ A: W of power per unit C_P."""
    return 0.5 * model.rho * model.area * WIND**3


def _bound(kind, u):
    """A cap 10 % tighter than the unconstrained design's value."""
    return {"thrust": 0.9 * u.thrust[0], "root_flap_moment": 0.9 * u.root_flap_moment[0],
            "max_chord": 0.9 * u.chord.max()}[kind]


def _three(model, kind, bound, objective="max_cp"):
    """Optima at bound − δ, bound, bound + δ."""
    d = REL_STEP * abs(bound)
    out = [_solve(model, [Constraint(kind, b, name="cap")], objective)
           for b in (bound - d, bound, bound + d)]
    return d, out


@pytest.fixture(scope="module")
def caps(model, unconstrained):
    """The three solves of each cap, shared by the price and the sign checks."""
    return {k: _three(model, k, _bound(k, unconstrained))
            for k in ("thrust", "root_flap_moment", "max_chord")}


def _check_price(model, d, lo, mid, hi):
    rep = _report(mid, "cap")
    assert rep.active
    fd_cp = (hi.cp[0] - lo.cp[0]) / (2 * d)
    fd_power = (hi.power[0] - lo.power[0]) / (2 * d)
    assert fd_cp > 0
    assert rep.shadow_price == pytest.approx(fd_cp, rel=TOL)
    assert rep.shadow_price_power == pytest.approx(fd_power, rel=TOL)
    assert rep.shadow_price_power == pytest.approx(rep.shadow_price * _q(model), rel=1e-12)
    assert rep.unit.startswith("CP per") and rep.power_unit.startswith("W of power per")


@pytest.mark.parametrize("kind", ["thrust", "root_flap_moment"])
def test_active_load_cap_price_matches_central_difference(model, caps, kind):
    d, (lo, mid, hi) = caps[kind]
    assert _report(mid, "cap").value == pytest.approx(mid.thrust[0] if kind == "thrust"
                                                      else mid.root_flap_moment[0], rel=1e-8)
    _check_price(model, d, lo, mid, hi)


def test_active_max_chord_cap_price_matches_central_difference(model, caps):
    d, (lo, mid, hi) = caps["max_chord"]
    assert np.sum(np.isclose(mid.chord, _report(mid, "cap").bound, rtol=1e-6)) >= 2
    _check_price(model, d, lo, mid, hi)


@pytest.mark.parametrize("kind", ["thrust", "root_flap_moment", "max_chord"])
def test_loosening_an_upper_cap_never_lowers_the_optimum(caps, kind):
    _, (lo, mid, hi) = caps[kind]
    assert lo.cp[0] <= mid.cp[0] + 1e-10 <= hi.cp[0] + 2e-10
    for r in (lo, mid, hi):
        rep = _report(r, "cap")
        assert rep.active and rep.shadow_price > 0 and rep.shadow_price_power > 0
        assert rep.value <= rep.bound * (1 + 1e-7)


def test_max_power_objective_prices_in_watts(model, unconstrained):
    """Same thrust cap, objective max_power: the price is W per N directly."""
    bound = _bound("thrust", unconstrained)
    d, (lo, mid, hi) = _three(model, "thrust", bound, objective="max_power")
    rep = _report(mid, "cap")
    assert rep.active and rep.unit == "W per N" and rep.shadow_price_power is None
    assert mid.objective == pytest.approx(mid.power[0], rel=1e-8)
    assert rep.shadow_price == pytest.approx((hi.power[0] - lo.power[0]) / (2 * d), rel=TOL)


def test_lower_bound_price_of_a_min_thrust_design(model, unconstrained):
    """min thrust subject to P ≥ P_min: raising the floor raises the least thrust, so
    dT*/dP_min > 0 (N per W) although the constraint is a lower bound."""
    bound = 0.95 * unconstrained.power[0]
    d, (lo, mid, hi) = _three(model, "power_min", bound, objective="min_thrust")
    rep = _report(mid, "cap")
    assert rep.active and rep.unit == "N per W"
    assert mid.objective == pytest.approx(mid.thrust[0], rel=1e-8)
    assert lo.thrust[0] <= mid.thrust[0] <= hi.thrust[0]
    fd = (hi.thrust[0] - lo.thrust[0]) / (2 * d)
    assert fd > 0
    assert rep.shadow_price == pytest.approx(fd, rel=TOL)


def test_inactive_constraint_reports_zero(model, unconstrained):
    cap = 2.0 * unconstrained.thrust[0]
    res = _solve(model, [Constraint("thrust", cap, name="loose thrust cap")])
    rep = _report(res, "loose thrust cap")
    assert not rep.active
    assert rep.shadow_price == 0.0 and rep.shadow_price_power == 0.0
    assert rep.value == pytest.approx(res.thrust[0], rel=1e-8) and rep.value < cap
    assert res.cp[0] == pytest.approx(unconstrained.cp[0], abs=1e-8)
