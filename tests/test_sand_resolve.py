"""One SAND problem, built once per model and structure, re-solved with new numbers.

Wind speed, tip-speed ratio, pitch, design-variable bounds and constraint bounds are
numbers passed to the built problem (:class:`rotoropt.nlp.spec.BuiltProblem`); re-solving it
must give the same optimum as a problem built afresh, and a primal-dual warm start from
a neighbouring optimum must reach the same optimum too.
"""

from __future__ import annotations

import numpy as np
import pytest
from rotors import synthetic_rotor

from rotoropt.analysis.operating import BEMTModel
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.sand import clear_built
from rotoropt.nlp.spec import SANDProblem


@pytest.fixture(scope="module")
def model():
    return BEMTModel(synthetic_rotor(n_stations=20))


def _problem(model, wind, tsr, cap, max_chord=20.0, free_pitch=False):
    # pitch and twist share a gauge: with the pitch free, the root twist is held
    dv = DesignVariables(chord_points=8, twist_points=8, chord_bounds=(0.05, max_chord),
                         freeze_root_twist=free_pitch)
    sp = OperatingSpec(wind=wind, tsr=tsr, tsr_bounds=(tsr - 1.5, tsr + 1.5),
                       pitch_bounds=(-3.0, 3.0) if free_pitch else None)
    return SANDProblem(model, [sp], dv, constraints=[Constraint("thrust", cap, name="cap")])


def _same(a, b, tol):
    assert a.status == b.status == "optimal"
    assert abs(a.cp[0] - b.cp[0]) <= tol
    np.testing.assert_allclose(a.chord, b.chord, rtol=0, atol=1e3 * tol)
    np.testing.assert_allclose(a.twist_deg, b.twist_deg, rtol=0, atol=1e3 * tol)
    np.testing.assert_allclose(a.tsr, b.tsr, rtol=0, atol=1e3 * tol)
    pa = [r.shadow_price for r in a.constraints]
    pb = [r.shadow_price for r in b.constraints]
    np.testing.assert_allclose(pa, pb, rtol=1e4 * tol, atol=1e3 * tol)


@pytest.mark.parametrize("free_pitch", [False, True])
def test_resolving_with_new_numbers_equals_building_afresh(model, free_pitch):
    clear_built()
    first = _problem(model, 10.0, 7.0, 3.0e5, free_pitch=free_pitch)
    r1 = first.solve()
    assert r1.status == "optimal", r1.message
    cap = 0.9 * r1.thrust[0]
    # new wind speed, tip-speed ratio and its bounds, chord bound and thrust cap
    second = _problem(model, 9.0, 7.5, cap * 0.81, max_chord=3.5, free_pitch=free_pitch)
    built = first.built()
    assert second.built() is built  # the same built problem, not a new one
    again = second.solve()
    assert again.build_time < 0.5 * r1.build_time or r1.build_time < 0.05
    clear_built()
    fresh_problem = _problem(model, 9.0, 7.5, cap * 0.81, max_chord=3.5, free_pitch=free_pitch)
    assert fresh_problem.built() is not built
    fresh = fresh_problem.solve()
    # the same NLP from the same start: the same IPOPT run
    assert again.iterations == fresh.iterations
    _same(again, fresh, 1e-12)
    assert any(r.active for r in fresh.constraints if r.name == "cap")
    # the same problem warm-started (primal and dual) from the first optimum
    warm = second.solve(initial=r1, warm_dual=True)
    _same(warm, fresh, 1e-7)


def test_constraint_rows_carry_structured_ids(model):
    prob = _problem(model, 10.0, 7.0, 3.0e5)
    b = prob.built()
    assert len(b.row_ids) == b.g.shape[0]
    kinds = {k for k, _pt, _r in b.row_ids}
    assert {"bemt", "bound", "max_induction", "thrust"} <= kinds
    assert list(b.rows("thrust", 0)) == [i for i, rid in enumerate(b.row_ids)
                                         if rid == ("thrust", 0, 0)]
    res = prob.solve()
    (cap,) = [r for r in res.constraints if r.name == "cap"]
    assert cap.ids == (("thrust", 0, 0),)
